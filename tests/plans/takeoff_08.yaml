# A takeoff from the synthetic runway 08 of circuit.yaml to the route (tests/test_takeoff_landing.py).
name: takeoff_08
airspeed_kt: 90
origin: {lat_deg: 48.25, lon_deg: 11.65, alt_m: 500}
takeoff:
  runway: {north_m: 0, east_m: 0, elevation_m: 500, heading_deg: 80, length_m: 1500, width_m: 30}
  handover_height_m: 120
  flaps: APP
waypoints:
  - {north_m: 521, east_m: 2954, alt_m: 830}
  - {north_m: 1042, east_m: 5909, alt_m: 830}
