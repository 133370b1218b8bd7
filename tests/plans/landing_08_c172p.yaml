# A short landing of the Cessna 172P (--aircraft c172p) on the synthetic runway 08 of
# circuit.yaml: started trimmed on the extended centre line 2.5 km before the threshold at the
# FAF's height (2 km, 120 m above the runway), the module captures the approach, lands and stops
# (tests/test_takeoff_landing_c172p.py).  C172P POH speeds (approx.): approach 65 KIAS flaps 30.
name: landing_08_c172p
airspeed_kt: 65
origin: {lat_deg: 48.25, lon_deg: 11.65, alt_m: 500}
landing:
  runway: {north_m: 0, east_m: 0, elevation_m: 500, heading_deg: 80, length_m: 1500, width_m: 30}
  glide_path_deg: 3
  approach_airspeed_kt: 65
  final_approach_fix_m: 2000
  flaps: LDG
waypoints:
  - {north_m: -434.1, east_m: -2462.0, alt_m: 620}     # 2.5 km before the threshold
  - {north_m: -399.4, east_m: -2265.1, alt_m: 620}     # 2.3 km
