"""cmd_transform_node: eqs. (4)-(10) between the outer loops and the inner loop (core in
transform.py, per-step logic in step.py, shared with the headless loop).

Lockstep trigger: /plant/odom and the outer loop's /traj_ctrl/u_ol_nrm_K of the same stamp
-> /inner_loop/cmd (phi_cmd_rad, nz_cmd).  With ``modes: true`` (default) also the mode command
/autoflight/mode_cmd and the autopilot's /autopilot/u_ol_nrm_K, and the command is selected per
the mode's laws (step.py); the trajectory controller's and the mode command are optional then
(a dead node: the autopilot's backup, the last mode).
"""
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from autoflight_common import codec
from autoflight_common.ros import qos
from autoflight_common.modes import ModeCommand
from autoflight_common.ros.node_base import AUTOPILOT_U_TOPIC, MODE_CMD_TOPIC, LockstepNode, run_node, uses_modes
from autoflight_common.wire import INNER_LOOP_CMD_NAMES  # noqa: F401 - re-exported

from .step import CmdTransformStep


TRIGGERS = {
    'odom': (Odometry, '/plant/odom'),
    'u': (Vector3Stamped, '/traj_ctrl/u_ol_nrm_K'),
}


def _triggers(params):
    if uses_modes(params):
        return (dict(TRIGGERS, mode=(JointState, MODE_CMD_TOPIC),
                     u_ap=(Vector3Stamped, AUTOPILOT_U_TOPIC)), ('u', 'mode'))
    return TRIGGERS, ()


class CmdTransformNode(LockstepNode):
    OUTER = True                            # at outer_rate_hz (docs/architecture.md)

    def __init__(self, **kwargs):
        self._mode_cmd = ModeCommand()
        super().__init__('cmd_transform_node', _triggers, **kwargs)
        self.pub = self.create_publisher(JointState, '/inner_loop/cmd', qos.STREAM)

    def configure(self, params):
        if getattr(self, 'core', None) is None:
            self.core = CmdTransformStep(params, log_error=lambda m: self.get_logger().error(m))
        else:
            self.core.configure(params)

    def on_step(self, stamp_ns, m):
        u = codec.cdr_to_vector3(m['u']) if 'u' in m else None
        source = 'traj_ctrl'
        if 'u_ap' in m:
            if 'mode' in m:
                try:
                    self._mode_cmd = codec.cdr_to_mode_cmd(m['mode'])
                except ValueError as e:
                    self.get_logger().error(f'{e}; keeping the last mode command')
            u = self.core.select(self._mode_cmd, u, codec.cdr_to_vector3(m['u_ap']))
            source = self.core.source
        phi_cmd, nz_cmd = self.core.step(codec.cdr_to_odom_state(m['odom']), u)
        self.emit(self.pub, codec.inner_loop_cmd_to_cdr(phi_cmd, nz_cmd, stamp_ns, u, source))


def main(args=None):
    return run_node(CmdTransformNode, args=args, name='cmd_transform_node')


if __name__ == '__main__':
    raise SystemExit(main())
