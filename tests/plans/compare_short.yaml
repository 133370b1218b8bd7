# The compare runner's test plan: short_turn_climb at half its size (one 120 deg fly-by, a climb,
# half a loiter turn), so its seven flights on Dask take ~110 s of simulated time each instead of ~190 s.
name: compare_short
airspeed_kt: 90
waypoints:
  - {north_m: 0, east_m: 0, alt_m: 1000}
  - {north_m: 1500, east_m: 0, alt_m: 1000}
  - {north_m: 750, east_m: 1300, alt_m: 1050}
  - {north_m: -250, east_m: 1600, alt_m: 1050, type: loiter, turns: 0.5}
