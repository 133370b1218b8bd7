"""traj_ctrl_node: thin ROS 2 wrapper of the trajectory controller (cores in ndi.py,
baselines.py; per-step logic in step.py, shared with the headless loop).

Lockstep trigger: /plant/odom, /plant/imu (measured Delta f_x,K), /plant/air_data (airspeed and
wind estimate, used by the baseline laws) and /traj_gen/trajectory of the same stamp, and with
``modes: true`` (default) the energy protection's /autopilot/gamma_limits (optional: the
configured limits alone when the autopilot is silent)
-> /traj_ctrl/u_ol_nrm_K (eq. 3, kinematic frame; x = NaN: not controlled here).
"""
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu, JointState

from autoflight_common import codec
from autoflight_common.codec import KINEMATIC_FRAME
from autoflight_common.ros import qos
from autoflight_common.ros.node_base import GAMMA_LIMITS_TOPIC, LockstepNode, run_node, uses_modes

from .step import VARIANTS, TrajCtrlStep, make_controller  # noqa: F401 - re-exported

TRIGGERS = {
    'odom': (Odometry, '/plant/odom'),
    'imu': (Imu, '/plant/imu'),
    'air': (JointState, '/plant/air_data'),
    'traj': (JointState, '/traj_gen/trajectory'),
}




def _triggers(params):
    if uses_modes(params):
        return dict(TRIGGERS, gl=(Vector3Stamped, GAMMA_LIMITS_TOPIC)), ('gl',)
    return TRIGGERS, ()


class TrajCtrlNode(LockstepNode):
    OUTER = True                            # at outer_rate_hz (docs/architecture.md)

    def __init__(self, **kwargs):
        super().__init__('traj_ctrl_node', _triggers, **kwargs)
        self.pub = self.create_publisher(Vector3Stamped, '/traj_ctrl/u_ol_nrm_K', qos.STREAM)

    def configure(self, params):
        if getattr(self, 'core', None) is None:
            self.core = TrajCtrlStep(params, log_error=lambda m: self.get_logger().error(m))
        else:
            self.core.configure(params)

    def on_step(self, stamp_ns, m):
        s = codec.cdr_to_state(m['odom'], m['imu'])
        air = wind = None
        try:
            traj, extra = codec.cdr_to_trajectory(m['traj'])
            if self.core.needs_air:
                air, wind = codec.cdr_to_air_data(m['air'])
        except ValueError as e:
            traj, extra = e, None           # rejected by the step like an invalid input
        gl = tuple(codec.cdr_to_vector3(m['gl'])[:2]) if 'gl' in m else None
        u = self.core.step(stamp_ns, s, air, wind, traj, extra, gl)
        self.emit(self.pub, codec.vector3_to_cdr(stamp_ns, KINEMATIC_FRAME, u))


def main(args=None):
    return run_node(TrajCtrlNode, args=args, name='traj_ctrl_node')


if __name__ == '__main__':
    raise SystemExit(main())
