# Scheduled auto-flight mode changes (issue: system automation): heading hold off the plan,
# a flight level change, altitude hold, and back to the plan from where the aircraft is.
name: events_short
airspeed_kt: 90
waypoints:
  - {north_m: 0, east_m: 0, alt_m: 1000}
  - {north_m: 5000, east_m: 0, alt_m: 1000}
  - {north_m: 5000, east_m: 4000, alt_m: 1000}
events:
  - {t_s: 10, mode: heading_hold, heading_deg: 45}
  - {t_s: 40, mode: flight_level_change, alt_m: 1150}
  - {t_s: 90, mode: altitude_hold}
  - {t_s: 100, mode: waypoint_nav}
