"""Conversions between the ROS-free data model (autoflight_common.state) and standard messages.

Every topic of the graph uses standard message types (docs/interfaces.md):

* ``nav_msgs/Odometry``   pose in ``ned``, twist in ``base_link_frd`` (REP 105 style)
* ``sensor_msgs/Imu``     body rates and specific force in ``base_link_frd``
* ``sensor_msgs/JointState`` as a *named, stamped vector* for air data, actuator
  commands/positions, inner-loop and autothrust commands, trajectory data
* ``geometry_msgs/Vector3Stamped`` for the normalized curvature command u_ol,nrm,K
"""
import math

from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu, JointState

from .. import wire
from ..state import ActuatorCommand, AircraftState, AirData, TrajectoryData
from ..wire import TRAJ_EXTRA, TRAJ_NAMES, WIND_NAMES  # noqa: F401 - re-exported
from .time import ns_to_stamp, stamp_to_ns

NED_FRAME = 'ned'
BODY_FRAME = 'base_link_frd'
KINEMATIC_FRAME = 'kinematic'
TRAJECTORY_FRAME = 'trajectory'


def named(stamp_ns, frame_id, names, values):
    """A JointState used as a named stamped vector (values in ``position``)."""
    m = JointState()
    m.header.stamp = ns_to_stamp(stamp_ns)
    m.header.frame_id = frame_id
    names, values = wire.named_vector(names, values)
    m.name = list(names)
    m.position = values
    return m


def named_values(msg):
    """dict name -> value of a named JointState; raises ValueError on a malformed message."""
    return wire.named_dict(msg.name, msg.position)


def msg_stamp_s(msg):
    return wire.stamp_s(stamp_to_ns(msg.header.stamp))


def state_to_msgs(state: AircraftState, stamp_ns):
    """(Odometry, Imu) for an AircraftState."""
    st = ns_to_stamp(stamp_ns)
    pos, (w, x, y, z), v_b, omega, f_b = wire.state_to_wire(state)
    od = Odometry()
    od.header.stamp = st
    od.header.frame_id = NED_FRAME
    od.child_frame_id = BODY_FRAME
    p = od.pose.pose.position
    p.x, p.y, p.z = pos
    q = od.pose.pose.orientation
    q.w, q.x, q.y, q.z = w, x, y, z
    tl = od.twist.twist.linear
    tl.x, tl.y, tl.z = v_b
    ta = od.twist.twist.angular
    ta.x, ta.y, ta.z = omega
    imu = Imu()
    imu.header.stamp = st
    imu.header.frame_id = BODY_FRAME
    qi = imu.orientation
    qi.w, qi.x, qi.y, qi.z = w, x, y, z
    av = imu.angular_velocity
    av.x, av.y, av.z = omega
    la = imu.linear_acceleration
    la.x, la.y, la.z = f_b
    return od, imu


def msgs_to_state(od: Odometry, imu: Imu) -> AircraftState:
    """AircraftState from the plant's Odometry and Imu of the same stamp."""
    q = od.pose.pose.orientation
    tl = od.twist.twist.linear
    p = od.pose.pose.position
    av = imu.angular_velocity
    la = imu.linear_acceleration
    return wire.wire_to_state(msg_stamp_s(od), (p.x, p.y, p.z), (q.w, q.x, q.y, q.z),
                              (tl.x, tl.y, tl.z), (av.x, av.y, av.z), (la.x, la.y, la.z))


def msg_to_odom_state(od: Odometry) -> AircraftState:
    """AircraftState from Odometry alone (specific force unknown: NaN)."""
    q = od.pose.pose.orientation
    tl = od.twist.twist.linear
    p = od.pose.pose.position
    ta = od.twist.twist.angular
    return wire.wire_to_state(msg_stamp_s(od), (p.x, p.y, p.z), (q.w, q.x, q.y, q.z),
                              (tl.x, tl.y, tl.z), (ta.x, ta.y, ta.z), wire.NAN3)


def air_data_to_msg(air: AirData, stamp_ns, wind_ned=None):
    """Air data, with the wind estimate (NED, m/s) appended when given."""
    return named(stamp_ns, BODY_FRAME, *wire.air_data_to_wire(air, wind_ned))


def msg_wind_ned(msg):
    """The wind estimate carried by an air-data message (zeros when it carries none)."""
    return wire.wire_wind_ned(named_values(msg))


def msg_to_air_data(msg) -> AirData:
    return wire.wire_to_air_data(msg_stamp_s(msg), named_values(msg))


def actuators_to_msg(cmd: ActuatorCommand, stamp_ns):
    return named(stamp_ns, BODY_FRAME, *wire.actuators_to_wire(cmd))


def msg_to_actuators(msg) -> ActuatorCommand:
    return wire.wire_to_actuators(named_values(msg))


def inner_loop_cmd_to_msg(phi_cmd, nz_cmd, stamp_ns, u=None, source=None):
    return named(stamp_ns, BODY_FRAME, *wire.inner_loop_cmd_to_wire(phi_cmd, nz_cmd, u, source))


def msg_to_inner_loop_cmd(msg):
    """(phi_cmd_rad, nz_cmd) of /inner_loop/cmd (NaN for a missing component)."""
    return wire.wire_to_inner_loop_cmd(named_values(msg))


def msg_to_inner_loop_selection(msg):
    """(u_ol_nrm_K, source) /inner_loop/cmd says was transformed, or None."""
    return wire.wire_to_inner_loop_selection(named_values(msg))


def autothrust_cmd_to_msg(throttle, cas_cmd_mps, stamp_ns):
    return named(stamp_ns, BODY_FRAME, *wire.autothrust_cmd_to_wire(throttle, cas_cmd_mps))


def msg_to_autothrust_cmd(msg):
    """(throttle, cas_cmd_mps) of /autothrust/cmd (NaN for a missing component)."""
    return wire.wire_to_autothrust_cmd(named_values(msg))


def vector3(stamp_ns, frame_id, v):
    m = Vector3Stamped()
    m.header.stamp = ns_to_stamp(stamp_ns)
    m.header.frame_id = frame_id
    m.vector.x, m.vector.y, m.vector.z = wire.vector3_to_wire(v)
    return m


def vector3_values(msg):
    return wire.wire_to_vector3((msg.vector.x, msg.vector.y, msg.vector.z))


def all_finite(values):
    return all(math.isfinite(v) for v in values)


def trajectory_to_msg(td: TrajectoryData, stamp_ns, footpoint_speed=float('nan'), active=True):
    """TrajectoryData as a named vector on /traj_gen/trajectory (frame 'trajectory')."""
    return named(stamp_ns, TRAJECTORY_FRAME, *wire.trajectory_to_wire(td, footpoint_speed, active))


def mode_cmd_to_msg(mc, stamp_ns):
    """The per-step /autoflight/mode_cmd named vector (autoflight_common.modes)."""
    from ..modes import MODE_CMD_NAMES, mode_cmd_values
    return named(stamp_ns, '', MODE_CMD_NAMES, mode_cmd_values(mc))


def msg_to_mode_cmd(msg):
    from ..modes import mode_cmd_from_dict
    return mode_cmd_from_dict(named_values(msg))


def msg_to_trajectory(msg):
    """(TrajectoryData, extras dict) from a /traj_gen/trajectory message."""
    return wire.wire_to_trajectory(msg_stamp_s(msg), named_values(msg))
