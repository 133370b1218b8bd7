# A short plan with a turn and a climb for the fault-injection test (issue: system automation).
name: fault_climb
airspeed_kt: 90
waypoints:
  - {north_m: 0, east_m: 0, alt_m: 1000}
  - {north_m: 2500, east_m: 0, alt_m: 1000}
  - {north_m: 2500, east_m: 3000, alt_m: 1150}
