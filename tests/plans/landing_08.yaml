# A landing on the synthetic runway 08 of circuit.yaml, started trimmed on the extended centre
# line 7.5 km before the threshold at the FAF's height: the route's last leg is the final, the
# module captures the approach, lands and stops (tests/test_takeoff_landing.py).
name: landing_08
airspeed_kt: 90
origin: {lat_deg: 48.25, lon_deg: 11.65, alt_m: 500}
landing:
  runway: {north_m: 0, east_m: 0, elevation_m: 500, heading_deg: 80, length_m: 1500, width_m: 30}
  glide_path_deg: 3
  final_approach_fix_m: 6000
  flaps: LDG
waypoints:
  - {north_m: -1302, east_m: -7386, alt_m: 831}     # 7.5 km before the threshold
  - {north_m: -1215, east_m: -6894, alt_m: 831}     # 7 km
