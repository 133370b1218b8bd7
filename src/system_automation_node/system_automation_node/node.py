"""system_automation_node: input monitoring and the auto-flight mode logic as a thin ROS 2
wrapper (monitor.py, modes.py; per-step logic in step.py, shared with the headless loop).

Lockstep trigger: /plant/odom, /plant/imu, /plant/air_data, and (optional: a dead or silent
publisher shows as stale data, never as a stalled graph) /traj_gen/trajectory and
/traj_ctrl/u_ol_nrm_K of the same stamp k
-> /autoflight/mode_cmd stamped k+1 (the mode and targets the consumers apply at k+1),
   /autoflight/mode (std_msgs/String, JSON ``{t_s, mode, previous, reason}``, every transition
   and every rejected request, reliable, transient local, depth 100),
   /diagnostics (diagnostic_msgs/DiagnosticArray: one status per monitored signal, on change
   and once per simulated second).
Operator requests: std_msgs/String on /autoflight/mode_request, a JSON (or YAML) mapping
``{mode, heading_deg, alt_m, airspeed_kt}``, applied at the next step.
"""
import json

import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String

from autoflight_common import codec
from autoflight_common.ros import qos
from autoflight_common.ros.node_base import MODE_CMD_TOPIC, LockstepNode, run_node
from autoflight_common.ros.time import ns_to_stamp

from .step import SystemAutomationStep

TRIGGERS = {
    'odom': (Odometry, '/plant/odom'),
    'imu': (Imu, '/plant/imu'),
    'air': (JointState, '/plant/air_data'),
    'traj': (JointState, '/traj_gen/trajectory'),
    'u': (Vector3Stamped, '/traj_ctrl/u_ol_nrm_K'),
}
MODE_TOPIC = '/autoflight/mode'
MODE_REQUEST_TOPIC = '/autoflight/mode_request'
#: every transition must reach the log and late joiners
MODE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)
_LEVEL = {'OK': DiagnosticStatus.OK, 'WARN': DiagnosticStatus.WARN, 'ERROR': DiagnosticStatus.ERROR}


class SystemAutomationNode(LockstepNode):
    OUTER = True                            # at outer_rate_hz (docs/architecture.md)

    def __init__(self, **kwargs):
        self._next_diag_ns = 0
        self._initial = None                # the first stamp's mode command
        super().__init__('system_automation_node', TRIGGERS, optional=('traj', 'u'), **kwargs)
        self.pub_cmd = self.create_publisher(JointState, MODE_CMD_TOPIC, qos.STREAM)
        self.pub_mode = self.create_publisher(String, MODE_TOPIC, MODE_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', qos.STREAM)
        self.create_subscription(String, MODE_REQUEST_TOPIC, self._on_request, qos.STREAM)
        # the first stamp's mode command goes out as soon as the plant's first state does
        self._first_sub = self.create_subscription(Odometry, '/plant/odom', self._on_first_odom,
                                                   qos.STREAM, raw=True)

    def _on_first_odom(self, msg):
        if self.core.started:
            return
        self._send_initial(codec.decode_stamp(msg))

    def _send_initial(self, stamp_ns):
        self._initial = codec.mode_cmd_to_cdr(self.core.initial_command(), stamp_ns)
        self.pub_cmd.publish(self._initial)

    def configure(self, params):
        if getattr(self, 'core', None) is None:
            self.core = SystemAutomationStep(params,
                                             log_error=lambda m: self.get_logger().error(m),
                                             log_info=lambda m: self.get_logger().info(m))
        else:
            self.core.configure(params)

    def _on_request(self, msg):
        try:
            req = yaml.safe_load(msg.data)
        except yaml.YAMLError as e:
            req = None
            reason = f'not JSON/YAML: {e}'.splitlines()[0]
        else:
            reason = None if isinstance(req, dict) else f'not a mapping: {msg.data!r}'
        if reason:
            self.get_logger().error(f'mode request rejected: {reason}')
            self.pub_mode.publish(String(data=json.dumps({'rejected': msg.data, 'reason': reason})))
            return
        self.core.request(req)

    def on_step(self, stamp_ns, m):
        t = stamp_ns * 1e-9
        if self._first_sub is not None:
            # the first stamp's command is re-sent with this step's outputs while the plant
            # re-sends the first state (a late subscriber, e.g. the recorder, gets it too)
            if self._initial is None:       # the step's trigger came before _on_first_odom
                self._send_initial(stamp_ns)
            self.repeat_with_step(self.pub_cmd, self._initial)
        state = codec.cdr_to_state(m['odom'], m['imu'])
        air = codec.cdr_to_air_data(m['air'])[0]
        traj = u = active = None
        if 'traj' in m:
            try:
                traj, extra = codec.cdr_to_trajectory(m['traj'])
                active = extra['active']
            except ValueError as e:
                traj = e
        if 'u' in m:
            u = codec.cdr_to_vector3(m['u'])
        mc = self.core.step(t, state, air, traj, u, active)
        if self._first_sub is not None:     # (not from its own callback)
            self.destroy_subscription(self._first_sub)
            self._first_sub = None
        self.emit(self.pub_cmd, codec.mode_cmd_to_cdr(mc, stamp_ns + self.core.dt_ns))
        for tr in self.core.new_transitions:
            self.pub_mode.publish(String(data=json.dumps(tr)))
        for rj in self.core.rejections:
            self.pub_mode.publish(String(data=json.dumps(rj, default=str)))
        if self.core.status_changed or stamp_ns >= self._next_diag_ns:
            self._next_diag_ns = stamp_ns + 1_000_000_000
            self._publish_status(stamp_ns)

    def _publish_status(self, stamp_ns):
        arr = DiagnosticArray()
        arr.header.stamp = ns_to_stamp(stamp_ns)
        mode = self.core.machine.mode
        for name, lv, reason in self.core.status():
            st = DiagnosticStatus(level=_LEVEL[lv], name=f'system_automation: {name}',
                                  message=reason or 'ok', hardware_id='autoflight')
            arr.status.append(st)
        arr.status.append(DiagnosticStatus(
            level=DiagnosticStatus.WARN if self.core.in_failsafe else DiagnosticStatus.OK,
            name='system_automation: mode', message=mode, hardware_id='autoflight',
            values=[KeyValue(key='mode', value=mode),
                    KeyValue(key='reason', value=self.core.machine.transitions[-1]['reason'])]))
        self.pub_diag.publish(arr)


def main(args=None):
    return run_node(SystemAutomationNode, args=args, name='system_automation_node')


if __name__ == '__main__':
    raise SystemExit(main())
