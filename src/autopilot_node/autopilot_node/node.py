"""autopilot_node: the auto-flight system (autothrust and the auto-flight modes' laws) as a
lockstep node (per-step logic in step.py, shared with the headless loop; inputs, outputs and
rate in autoflight_common.registry).

Lockstep trigger: /plant/odom, /plant/imu (flight-path feedforward, measured specific force),
/plant/air_data, /plant/actuators (for a bumpless start of the autothrust from the current lever
position) and, with ``modes: true`` (default), the mode command /autoflight/mode_cmd (optional:
the last one is kept when system automation is silent)
-> /autothrust/cmd (throttle, cas_cmd_mps), and with modes also /autopilot/u_ol_nrm_K (the
autopilot's outer-loop command, eq. 3) and /autopilot/gamma_limits (x = gamma_min, y =
gamma_max [rad], the energy protection's permissible flight-path angles) stamped for the
*next* stamp, so the trajectory controller applies them without waiting a hop.
"""
from autoflight_common.registry import NODES
from autoflight_common.ros.node_base import StepNode, main_of


class AutopilotNode(StepNode):
    SPEC = NODES['autopilot_node']


main = main_of(AutopilotNode)

if __name__ == '__main__':
    raise SystemExit(main())
