"""traj_gen_node: thin ROS 2 wrapper of the waypoint trajectory generation (core in
generator.py, per-step logic in step.py, shared with the headless loop).

Lockstep trigger: /plant/odom and /plant/air_data (TAS and the wind estimate for planning)
and, with ``modes: true`` (default), the mode command /autoflight/mode_cmd (optional: the last
one is kept when system automation is silent) of the same stamp -> /traj_gen/trajectory (the
controller interface of Sect. 2.1; ``active`` 0 while the mode suspends it).
The planned path is published latched on /traj_gen/path whenever planning adds to it, and the
planned radii, segment and warnings on /traj_gen/status (diagnostic_msgs).
"""
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import JointState

from autoflight_common import codec
from autoflight_common.codec import NED_FRAME
from autoflight_common.ros import qos
from autoflight_common.ros.node_base import MODE_CMD_TOPIC, LockstepNode, run_node, uses_modes
from autoflight_common.ros.time import ns_to_stamp

from .step import TrajGenStep, generator_config  # noqa: F401 - generator_config re-exported

TRIGGERS = {
    'odom': (Odometry, '/plant/odom'),
    'air': (JointState, '/plant/air_data'),
}


def _triggers(params):
    if uses_modes(params):
        return dict(TRIGGERS, mode=(JointState, MODE_CMD_TOPIC)), ('mode',)
    return TRIGGERS, ()


class TrajGenNode(LockstepNode):
    OUTER = True                            # at outer_rate_hz (docs/architecture.md)

    def __init__(self, **kwargs):
        self._mode_cmd = None
        super().__init__('traj_gen_node', _triggers, **kwargs)
        self.pub_traj = self.create_publisher(JointState, '/traj_gen/trajectory', qos.STREAM)
        self.pub_path = self.create_publisher(Path, '/traj_gen/path', qos.LATCHED)
        self.pub_status = self.create_publisher(DiagnosticArray, '/traj_gen/status', qos.LATCHED)

    def configure(self, params):
        if getattr(self, "gen_step", None) is None:
            self.gen_step = TrajGenStep(params)
        else:
            self.gen_step.configure(params)

    @property
    def core(self):
        return self.gen_step.core

    @property
    def plan(self):
        return self.gen_step.plan

    def on_step(self, stamp_ns, m):
        air, wind = codec.cdr_to_air_data(m['air'])
        if 'mode' in m:
            try:
                self._mode_cmd = codec.cdr_to_mode_cmd(m['mode'])
            except ValueError as e:
                self.get_logger().error(f'{e}; keeping the last mode command')
        td, fs = self.gen_step.step(stamp_ns, codec.cdr_to_odom_state(m['odom']), air, wind,
                                    self._mode_cmd)
        self.emit(self.pub_traj, codec.trajectory_to_cdr(td, stamp_ns, fs, self.gen_step.active))
        if self.gen_step.path_changed:
            self._publish_path(stamp_ns)
        if self.gen_step.status_changed:
            self._publish_status(stamp_ns, td)

    def _publish_path(self, stamp_ns):
        path = Path()
        path.header.stamp = ns_to_stamp(stamp_ns)
        path.header.frame_id = NED_FRAME
        for n, e, d in self.gen_step.path_points(ds_m=25.0):
            ps = PoseStamped()
            ps.header = path.header
            ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = float(n), float(e), float(d)
            ps.pose.orientation.w = 1.0
            path.poses.append(ps)
        self.pub_path.publish(path)

    def _publish_status(self, stamp_ns, td):
        st = DiagnosticStatus()
        st.name = 'traj_gen_node'
        st.hardware_id = self.plan.name or 'plan'
        st.level = DiagnosticStatus.WARN if self.core.warnings else DiagnosticStatus.OK
        st.message = f'segment {td.segment} {td.segment_kind}' + (' (complete)' if td.complete else '')
        st.values = [KeyValue(key='planned', value=self.gen_step.planned_json()),
                     KeyValue(key='segment', value=str(td.segment)),
                     KeyValue(key='segment_kind', value=td.segment_kind),
                     KeyValue(key='complete', value=str(bool(td.complete)).lower()),
                     KeyValue(key='warnings', value=self.gen_step.warnings_json())]
        arr = DiagnosticArray()
        arr.header.stamp = ns_to_stamp(stamp_ns)
        arr.status = [st]
        self.pub_status.publish(arr)


def main(args=None):
    return run_node(TrajGenNode, args=args, name='traj_gen_node')


if __name__ == '__main__':
    raise SystemExit(main())
