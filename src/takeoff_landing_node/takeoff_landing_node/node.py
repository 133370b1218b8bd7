"""takeoff_landing_node: the automatic takeoff and landing as a lockstep node (core in
runway.py, profile.py, phases.py, ground.py; per-step logic in step.py, shared with the headless
loop).

Lockstep trigger (to be declared as ``NODES['takeoff_landing_node']`` in
autoflight_common.registry by the integration): /plant/odom, /plant/imu, /plant/air_data,
/plant/actuators (the strut compressions: weight on wheels) and, with ``modes: true``, the mode
command /autoflight/mode_cmd (optional) -> the trajectory on traj_gen's interface (output
``traj``: /traj_gen/trajectory's names plus ``phase``; ``active`` 1 while this module's
trajectory is to be flown) and the ground/high-lift overrides (output ``ground_cmd``:
ACTUATOR_NAMES + GROUND_ACTUATOR_NAMES, NaN: not overridden).  Until the registry entry exists
this module cannot be run (``NODES`` raises KeyError).
"""
from autoflight_common.registry import NODES
from autoflight_common.ros.node_base import StepNode, main_of


class TakeoffLandingNode(StepNode):
    SPEC = NODES['takeoff_landing_node']


main = main_of(TakeoffLandingNode)

if __name__ == '__main__':
    raise SystemExit(main())
