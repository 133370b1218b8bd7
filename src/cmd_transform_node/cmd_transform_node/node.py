"""cmd_transform_node: eqs. (4)-(10) between the outer loops and the inner loop as a lockstep
node (core in transform.py, per-step logic in step.py, shared with the headless loop; inputs,
outputs and rate in autoflight_common.registry).

Lockstep trigger: /plant/odom and the outer loop's /traj_ctrl/u_ol_nrm_K of the same stamp
-> /inner_loop/cmd (phi_cmd_rad, nz_cmd).  With ``modes: true`` (default) also the mode command
/autoflight/mode_cmd and the autopilot's /autopilot/u_ol_nrm_K, and the command is selected per
the mode's laws (step.py); the trajectory controller's and the mode command are optional then
(a dead node: the autopilot's backup, the last mode).
"""
from autoflight_common.registry import NODES
from autoflight_common.ros.node_base import StepNode, main_of


class CmdTransformNode(StepNode):
    SPEC = NODES['cmd_transform_node']


main = main_of(CmdTransformNode)

if __name__ == '__main__':
    raise SystemExit(main())
