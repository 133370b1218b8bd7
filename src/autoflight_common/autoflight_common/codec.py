"""The data model <-> serialized standard messages of every topic, in one place (ROS-free).

``*_to_cdr`` give the bytes a node publishes (``autoflight_common.cdr``: exactly the CDR of the
standard message, so typed ROS tools read it), ``cdr_to_*`` the data-model values a consumer
reads from them.  The arithmetic between the two is ``autoflight_common.wire`` (e.g. the
velocity travels in body axes).  The nodes, the supervisor, ``autoflight report`` (the bag's
bytes) and the headless loop (which passes every value through ``x_to_cdr`` then ``cdr_to_x``,
as a topic would) all call these functions, so they see identical floats.
"""
from . import cdr, wire
from .modes import MODE_CMD_NAMES, mode_cmd_from_dict, mode_cmd_values

NED_FRAME = 'ned'
BODY_FRAME = 'base_link_frd'
KINEMATIC_FRAME = 'kinematic'
TRAJECTORY_FRAME = 'trajectory'

decode_stamp = cdr.decode_stamp


def _same_bytes(fn):
    """Decode once per message: the last result is returned again for the same bytes objects
    (identity), e.g. the plant's state that several steps of the headless loop read.  Decoded
    values are never changed by their consumers."""
    memo = [None, None, None]

    def decode(data, data2=None):
        if data is memo[0] and data2 is memo[1]:
            return memo[2]
        r = fn(data) if data2 is None else fn(data, data2)
        memo[0], memo[1], memo[2] = data, data2, r
        return r
    decode.__doc__, decode.__name__, decode.__wrapped__ = fn.__doc__, fn.__name__, fn
    return decode


def stamp_s(data):
    """Seconds of a message's header stamp, as every consumer computes them."""
    return wire.stamp_s(cdr.decode_stamp(data))


# --------------------------------------------------------------------------- aircraft state

def state_to_cdr(state, stamp_ns):
    """(nav_msgs/Odometry, sensor_msgs/Imu) of an AircraftState."""
    pos, quat, v_b, omega, f_b = wire.state_to_wire(state)
    return (cdr.encode_odometry(stamp_ns, NED_FRAME, BODY_FRAME, pos, quat, v_b, omega),
            cdr.encode_imu(stamp_ns, BODY_FRAME, quat, omega, f_b))


@_same_bytes
def cdr_to_state(odom, imu):
    """AircraftState from the plant's Odometry and Imu of one stamp."""
    st, _, _, pos, quat, v_b, _ = cdr.decode_odometry(odom)
    _, _, _, omega, f_b = cdr.decode_imu(imu)
    return wire.wire_to_state(wire.stamp_s(st), pos, quat, v_b, omega, f_b)


@_same_bytes
def cdr_to_odom_state(odom):
    """AircraftState from Odometry alone (specific force unknown: NaN)."""
    st, _, _, pos, quat, v_b, omega = cdr.decode_odometry(odom)
    return wire.wire_to_state(wire.stamp_s(st), pos, quat, v_b, omega, wire.NAN3)


# --------------------------------------------------------------------------- named vectors

def named_to_cdr(stamp_ns, frame_id, names, values):
    names, values = wire.named_vector(names, values)
    return cdr.encode_named(stamp_ns, frame_id, names, values)


def cdr_to_named(data):
    """(stamp_s, {name: value}) of a named vector (ValueError when malformed)."""
    st, _, names, values = cdr.decode_named(data)
    return wire.stamp_s(st), wire.named_dict(names, values)


def air_data_to_cdr(air, stamp_ns, wind_ned=None):
    return cdr.encode_named(stamp_ns, BODY_FRAME, *wire.air_data_to_wire(air, wind_ned))


@_same_bytes
def cdr_to_air_data(data):
    """(AirData, wind estimate NED) of /plant/air_data."""
    t, d = cdr_to_named(data)
    return wire.wire_to_air_data(t, d), wire.wire_wind_ned(d)


def actuators_to_cdr(act, stamp_ns):
    return cdr.encode_named(stamp_ns, BODY_FRAME, *wire.actuators_to_wire(act))


@_same_bytes
def cdr_to_actuators(data):
    return wire.wire_to_actuators(cdr_to_named(data)[1])


def inner_loop_cmd_to_cdr(phi_cmd, nz_cmd, stamp_ns, u=None, source=None):
    return cdr.encode_named(stamp_ns, BODY_FRAME,
                            *wire.inner_loop_cmd_to_wire(phi_cmd, nz_cmd, u, source))


@_same_bytes
def cdr_to_inner_loop_cmd(data):
    """((phi_cmd_rad, nz_cmd), selection or None) of /inner_loop/cmd."""
    d = cdr_to_named(data)[1]
    return wire.wire_to_inner_loop_cmd(d), wire.wire_to_inner_loop_selection(d)


def autothrust_cmd_to_cdr(throttle, cas_cmd_mps, stamp_ns):
    return cdr.encode_named(stamp_ns, BODY_FRAME, *wire.autothrust_cmd_to_wire(throttle, cas_cmd_mps))


@_same_bytes
def cdr_to_autothrust_cmd(data):
    return wire.wire_to_autothrust_cmd(cdr_to_named(data)[1])


def trajectory_to_cdr(td, stamp_ns, footpoint_speed=wire.NAN, active=True,
                      airspeed_cmd_mps=wire.NAN):
    return cdr.encode_named(stamp_ns, TRAJECTORY_FRAME,
                            *wire.trajectory_to_wire(td, footpoint_speed, active,
                                                     airspeed_cmd_mps))


@_same_bytes
def cdr_to_trajectory(data):
    """(TrajectoryData, extras) of /traj_gen/trajectory (ValueError when malformed)."""
    t, d = cdr_to_named(data)
    return wire.wire_to_trajectory(t, d)


def mode_cmd_to_cdr(mc, stamp_ns):
    return named_to_cdr(stamp_ns, '', MODE_CMD_NAMES, mode_cmd_values(mc))


@_same_bytes
def cdr_to_mode_cmd(data):
    return mode_cmd_from_dict(cdr_to_named(data)[1])


# --------------------------------------------------------------------------- 3-vectors

def vector3_to_cdr(stamp_ns, frame_id, v):
    return cdr.encode_vector3(stamp_ns, frame_id, wire.vector3_to_wire(v))


def cdr_to_vector3(data):
    """The vector of a Vector3Stamped as a numpy array (what the cores take)."""
    return wire.wire_to_vector3(cdr.decode_vector3(data)[2])
