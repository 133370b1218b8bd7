"""inner_loop_node: thin ROS 2 wrapper of the gain-scheduled inner loop (core in control.py,
per-step logic in step.py, shared with the headless loop).

Lockstep trigger: the plant's state (odom, imu, air data, actuator positions) and the
inner-loop command and autothrust command of the same stamp -> /actuator_cmd.
"""
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu, JointState

from autoflight_common import codec
from autoflight_common.ros import qos
from autoflight_common.ros.node_base import OUTER_RATE, LockstepNode, run_node

from .step import InnerLoopStep

TRIGGERS = {
    'odom': (Odometry, '/plant/odom'),
    'imu': (Imu, '/plant/imu'),
    'air': (JointState, '/plant/air_data'),
    'act': (JointState, '/plant/actuators'),
    'cmd': (JointState, '/inner_loop/cmd', OUTER_RATE),       # outer loops: on their grid,
    'thr': (JointState, '/autothrust/cmd', OUTER_RATE),       # held in between
}


class InnerLoopNode(LockstepNode):
    """The inner-loop and autothrust commands are optional inputs: when their publisher dies
    the last ones are held (the aircraft stays stabilised on them)."""

    def __init__(self, **kwargs):
        self._last_cmd = (0.0, 1.0)
        self._last_thr = float('nan')
        super().__init__('inner_loop_node', TRIGGERS, optional=('cmd', 'thr'), **kwargs)
        self.pub = self.create_publisher(JointState, '/actuator_cmd', qos.STREAM)

    def configure(self, params):
        if getattr(self, 'core', None) is None:
            self.core = InnerLoopStep(params, log_error=lambda m: self.get_logger().error(m))
        else:
            self.core.configure(params)

    def on_step(self, stamp_ns, m):
        state = codec.cdr_to_state(m['odom'], m['imu'])
        air = codec.cdr_to_air_data(m['air'])[0]
        if 'cmd' in m:
            self._last_cmd = codec.cdr_to_inner_loop_cmd(m['cmd'])[0]
        if 'thr' in m:
            self._last_thr = codec.cdr_to_autothrust_cmd(m['thr'])[0]
        phi_cmd, nz_cmd = self._last_cmd
        throttle = self._last_thr
        act = codec.cdr_to_actuators(m['act']) if 'act' in m else None
        out = self.core.step(state, air, act, phi_cmd, nz_cmd, throttle)
        if 'act' in m and not self.core.needs_reset:
            self.drop_trigger('act')        # only needed for the bumpless start
        self.emit(self.pub, codec.actuators_to_cdr(out, stamp_ns))


def main(args=None):
    return run_node(InnerLoopNode, args=args, name='inner_loop_node')


if __name__ == '__main__':
    raise SystemExit(main())
