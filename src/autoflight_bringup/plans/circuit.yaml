# A circuit: takeoff from runway 08, a left-hand pattern, and a landing to a full stop on the
# same runway (issue 18; docs/takeoff_landing.md, docs/flight_plans.md#takeoff-and-landing).
# The runway is synthetic (not survey data): 1500 m x 30 m at the plan origin, 500 m MSL,
# heading 080 deg true.  takeoff_landing_node flies the ground roll, rotation and climb-out to
# the handover height, the route (traj_gen) the pattern from where the aircraft is, and the
# module the final approach from the capture on the extended centre line to the stop.  The
# route's last two waypoints (the FAF and a point on the glide path) come from landing:.
name: circuit
airspeed_kt: 90
origin: {lat_deg: 48.25, lon_deg: 11.65, alt_m: 500}
takeoff:
  runway: &rwy08 {north_m: 0, east_m: 0, elevation_m: 500, heading_deg: 80, length_m: 1500, width_m: 30}
  handover_height_m: 120
  flaps: APP                    # the DA42's take-off flap setting (T/O = APP)
landing:
  runway: *rwy08
  glide_path_deg: 3
  final_approach_fix_m: 6000
  flaps: LDG
# the pattern (left traffic) at 330 m above the runway, about the FAF's height on the glide path
waypoints:
  - {north_m: 521, east_m: 2954, alt_m: 830}                   # upwind, 3 km past the threshold
  - {north_m: 3475, east_m: 2433, alt_m: 830, type: fly_by}    # crosswind (3 km left of the runway)
  - {north_m: 1392, east_m: -9384, alt_m: 830, type: fly_by}   # downwind end, 9 km before the threshold
