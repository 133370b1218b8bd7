# A circuit for the Cessna 172P (autoflight fly ... --aircraft c172p): takeoff from the synthetic
# runway 08 of circuit.yaml, a left-hand pattern sized for the c172p's speed, and a landing to a
# full stop on the same runway (docs/takeoff_landing.md#jsbsim-c172p).  The runway is synthetic
# (not survey data): 1500 m x 30 m at the plan origin, 500 m MSL, heading 080 deg true.
# Speeds: C172P POH figures (approximate): rotate 55 KIAS, V_y 74 KIAS, approach 65 KIAS
# flaps 30; takeoff flaps 10 (lever 1/3 of the c172p's 0..30 deg).
name: circuit_c172p
airspeed_kt: 75
origin: {lat_deg: 48.25, lon_deg: 11.65, alt_m: 500}
takeoff:
  runway: &rwy08 {north_m: 0, east_m: 0, elevation_m: 500, heading_deg: 80, length_m: 1500, width_m: 30}
  rotation_airspeed_kt: 55
  climb_airspeed_kt: 74
  handover_height_m: 120
  flaps: 0.333                  # 10 deg
landing:
  runway: *rwy08
  glide_path_deg: 3
  approach_airspeed_kt: 65
  climb_airspeed_kt: 74
  final_approach_fix_m: 3500    # glide path height there ~198 m: the pattern's height
  flaps: LDG                    # 30 deg
  go_around_flaps: 0.666        # 20 deg
# the pattern (left traffic) at 200 m above the runway, about the FAF's height on the glide path
waypoints:
  - {north_m: 521, east_m: 2954, alt_m: 700}                   # upwind, 3 km past the threshold
  - {north_m: 2491, east_m: 2607, alt_m: 700, type: fly_by}    # crosswind (2 km left of the runway)
  - {north_m: 1015, east_m: -5763, alt_m: 700, type: fly_by}   # downwind end, 5.5 km before the threshold
