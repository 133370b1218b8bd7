"""step_command_node: publishes the step experiment's inner-loop command in lockstep
(per-step logic: step_command.StepCommandStep, shared with the headless loop)."""
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu

from autoflight_common import codec
from autoflight_common.ros import qos
from autoflight_common.ros.node_base import LockstepNode, run_node
from autoflight_common.wire import INNER_LOOP_CMD_NAMES  # noqa: F401 - re-exported
from sensor_msgs.msg import JointState

from .step_command import StepCommandStep


class StepCommandNode(LockstepNode):
    OUTER = True                            # at outer_rate_hz (docs/architecture.md)

    def __init__(self, **kwargs):
        super().__init__('step_command_node', {'odom': (Odometry, '/plant/odom'),
                                               'imu': (Imu, '/plant/imu')}, **kwargs)
        self.pub = self.create_publisher(JointState, '/inner_loop/cmd', qos.STREAM)

    def configure(self, params):
        if getattr(self, 'core', None) is None:
            self.core = StepCommandStep(params)
        else:
            self.core.configure(params)

    def on_step(self, stamp_ns, msgs):
        phi_cmd, nz_cmd = self.core.step(stamp_ns, codec.cdr_to_state(msgs['odom'], msgs['imu']))
        self.emit(self.pub, codec.inner_loop_cmd_to_cdr(phi_cmd, nz_cmd, stamp_ns))


def main(args=None):
    return run_node(StepCommandNode, args=args, name='step_command_node')


if __name__ == '__main__':
    raise SystemExit(main())
