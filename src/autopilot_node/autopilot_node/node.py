"""autopilot_node: the auto-flight system (autothrust and the auto-flight modes' laws) as a thin
ROS 2 wrapper (per-step logic in step.py, shared with the headless loop).

Lockstep trigger: /plant/odom, /plant/imu (flight-path feedforward, measured specific force),
/plant/air_data, /plant/actuators (for a bumpless start of the autothrust from the current lever
position) and, with ``modes: true`` (default), the mode command /autoflight/mode_cmd (optional:
the last one is kept when system automation is silent)
-> /autothrust/cmd (throttle, cas_cmd_mps), and with modes also /autopilot/u_ol_nrm_K (the
autopilot's outer-loop command, eq. 3) and /autopilot/gamma_limits (x = gamma_min, y =
gamma_max [rad], the energy protection's permissible flight-path angles) stamped for the
*next* stamp, so the trajectory controller applies them without waiting a hop.
"""
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu, JointState

from autoflight_common.modes import ModeCommand
from autoflight_common import codec
from autoflight_common.codec import KINEMATIC_FRAME
from autoflight_common.ros import qos
from autoflight_common.ros.node_base import (AUTOPILOT_U_TOPIC, GAMMA_LIMITS_TOPIC, MODE_CMD_TOPIC,
                                             LockstepNode, run_node, uses_modes)

from .step import AutopilotStep

TRIGGERS = {
    'odom': (Odometry, '/plant/odom'),
    'imu': (Imu, '/plant/imu'),
    'air': (JointState, '/plant/air_data'),
    'act': (JointState, '/plant/actuators'),
}


def _triggers(params):
    if uses_modes(params):
        return dict(TRIGGERS, mode=(JointState, MODE_CMD_TOPIC)), ('mode',)
    return TRIGGERS, ()


class AutopilotNode(LockstepNode):
    OUTER = True                            # at outer_rate_hz (docs/architecture.md)

    def __init__(self, **kwargs):
        self._mode_cmd = ModeCommand()
        self._first = True
        super().__init__('autopilot_node', _triggers, **kwargs)
        self.pub = self.create_publisher(JointState, '/autothrust/cmd', qos.STREAM)
        if self.core.modes:
            self.pub_u = self.create_publisher(Vector3Stamped, AUTOPILOT_U_TOPIC, qos.STREAM)
            self.pub_gl = self.create_publisher(Vector3Stamped, GAMMA_LIMITS_TOPIC, qos.STREAM)

    def configure(self, params):
        if getattr(self, 'core', None) is None:
            self.core = AutopilotStep(params, log_error=lambda m: self.get_logger().error(m))
        else:
            self.core.configure(params)

    def on_step(self, stamp_ns, m):
        air = codec.cdr_to_air_data(m['air'])[0]
        act = None
        if self.core.needs_reset and 'act' in m:
            act = codec.cdr_to_actuators(m['act'])
            self.drop_trigger('act')        # only needed for the bumpless start
        state = codec.cdr_to_state(m['odom'], m['imu'])
        if not self.core.modes:
            th, cas_cmd = self.core.step(state, air, act)
            self.emit(self.pub, codec.autothrust_cmd_to_cdr(th, cas_cmd, stamp_ns))
            return
        if 'mode' in m:
            try:
                self._mode_cmd = codec.cdr_to_mode_cmd(m['mode'])
            except ValueError as e:
                self.get_logger().error(f'{e}; keeping the last mode command')
        if self._first:                     # the trajectory controller's limits for this stamp
            self.emit(self.pub_gl, codec.vector3_to_cdr(stamp_ns, KINEMATIC_FRAME,
                                                        (*self.core.gamma_limits, float('nan'))))
            self._first = False
        th, cas_cmd, u, gl = self.core.step_modes(state, air, act, self._mode_cmd)
        self.emit(self.pub, codec.autothrust_cmd_to_cdr(th, cas_cmd, stamp_ns))
        self.emit(self.pub_u, codec.vector3_to_cdr(stamp_ns, KINEMATIC_FRAME, u))
        self.emit(self.pub_gl, codec.vector3_to_cdr(stamp_ns + self.core.dt_ns, KINEMATIC_FRAME,
                                                    (gl[0], gl[1], float('nan'))))


def main(args=None):
    return run_node(AutopilotNode, args=args, name='autopilot_node')


if __name__ == '__main__':
    raise SystemExit(main())
