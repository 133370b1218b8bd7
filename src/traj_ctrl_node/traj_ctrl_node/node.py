"""traj_ctrl_node: the trajectory controller as a lockstep node (cores in ndi.py, baselines.py;
per-step logic in step.py, shared with the headless loop; inputs, outputs and rate in
autoflight_common.registry).

Lockstep trigger: /plant/odom, /plant/imu (measured Delta f_x,K), /plant/air_data (airspeed and
wind estimate, used by the baseline laws) and /traj_gen/trajectory of the same stamp, and with
``modes: true`` (default) the energy protection's /autopilot/gamma_limits (optional: the
configured limits alone when the autopilot is silent)
-> /traj_ctrl/u_ol_nrm_K (eq. 3, kinematic frame; x = NaN: not controlled here).
"""
from autoflight_common.registry import NODES
from autoflight_common.ros.node_base import StepNode, main_of


class TrajCtrlNode(StepNode):
    SPEC = NODES['traj_ctrl_node']


main = main_of(TrajCtrlNode)

if __name__ == '__main__':
    raise SystemExit(main())
