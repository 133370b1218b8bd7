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


#: the decodes each decoder keeps (the newest first): a sample of the headless loop reads, e.g.,
#: the plant's true state and the navigation's estimate through the same decoder
SAME_BYTES_KEPT = 4


def _same_bytes(fn):
    """Decode once per message: the result is returned again for the same bytes objects
    (identity) among the last SAME_BYTES_KEPT decoded, e.g. the plant's state that several
    steps of the headless loop read.  Decoded values are never changed by their consumers."""
    memo = []                       # [(data, data2, result)], the newest first

    def decode(data, data2=None):
        for e in memo:
            if e[0] is data and e[1] is data2:
                return e[2]
        r = fn(data) if data2 is None else fn(data, data2)
        memo.insert(0, (data, data2, r))
        if len(memo) > SAME_BYTES_KEPT:
            memo.pop()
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


def actuators_to_cdr(act, stamp_ns, struts_m=None):
    return cdr.encode_named(stamp_ns, BODY_FRAME, *wire.actuators_to_wire(act, struts_m))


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


def held_mode_cmd(msgs, last, log_error):
    """The mode command of a stamp's inputs (``msgs['mode']``), or ``last`` when there is none
    (system automation silent, an outer stamp without one) or it is unreadable (logged): the
    hold every consumer of /autoflight/mode_cmd applies."""
    if 'mode' not in msgs:
        return last
    try:
        return cdr_to_mode_cmd(msgs['mode'])
    except ValueError as e:
        log_error(f'{e}; keeping the last mode command')
        return last


# --------------------------------------------------------------------------- 3-vectors

def vector3_to_cdr(stamp_ns, frame_id, v):
    return cdr.encode_vector3(stamp_ns, frame_id, wire.vector3_to_wire(v))


def cdr_to_vector3(data):
    """The vector of a Vector3Stamped as a numpy array (what the cores take)."""
    return wire.wire_to_vector3(cdr.decode_vector3(data)[2])


# --------------------------------------------------------------------------- sensor measurements
# (sensors_node -> navigation_node).  Covariances are diagonal; the forms returned are plain
# floats and tuples of floats, the message's float64 unchanged.

GNSS_FRAME = 'gnss'
#: sensor_msgs/NavSatStatus.status
GNSS_NO_FIX, GNSS_FIX = -1, 0
_SERVICE_GPS = 1                  # NavSatStatus.SERVICE_GPS
_COV_DIAGONAL_KNOWN = 2           # NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN
_ZERO_C = 273.15                  # K at 0 degC (sensor_msgs/Temperature is in degC)
#: REP 145: element 0 of a covariance = -1 says "no estimate" (the IMU gives no orientation)
_NO_ORIENTATION = (-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
_NO_QUAT = (0.0, 0.0, 0.0, 0.0)


def _diag3(a, b, c):
    return (a, 0.0, 0.0, 0.0, b, 0.0, 0.0, 0.0, c)


def imu_meas_to_cdr(stamp_ns, gyro, accel, gyro_var, accel_var):
    """sensor_msgs/Imu of an IMU measurement in body axes (frame base_link_frd): gyro [rad/s],
    specific force [m/s^2], their variances per axis (scalars, diagonal covariances); no
    orientation (orientation_covariance[0] = -1, REP 145; the quaternion is zeros)."""
    gv, av = float(gyro_var), float(accel_var)
    return cdr.encode_imu(stamp_ns, BODY_FRAME, _NO_QUAT, gyro, accel, _NO_ORIENTATION,
                          _diag3(gv, gv, gv), _diag3(av, av, av))


@_same_bytes
def cdr_to_imu_meas(data):
    """(t_s, gyro3 [rad/s], accel3 [m/s^2]) of an IMU measurement (tuples of floats)."""
    st, _, _, gyro, accel = cdr.decode_imu(data)
    return wire.stamp_s(st), gyro, accel


def gnss_fix_to_cdr(stamp_ns, status, lat_deg, lon_deg, alt_m, var_enu3):
    """sensor_msgs/NavSatFix of a GNSS fix (frame 'gnss', service GPS): status GNSS_FIX (0) or
    GNSS_NO_FIX (-1); altitude [m] (above the ellipsoid, as NavSatFix specifies); the position
    variances (east, north, up) [m^2] as a DIAGONAL_KNOWN covariance in ENU (NavSatFix)."""
    return cdr.encode_navsatfix(stamp_ns, GNSS_FRAME, int(status), _SERVICE_GPS,
                                float(lat_deg), float(lon_deg), float(alt_m),
                                _diag3(float(var_enu3[0]), float(var_enu3[1]),
                                       float(var_enu3[2])), _COV_DIAGONAL_KNOWN)


@_same_bytes
def cdr_to_gnss_fix(data):
    """(t_s, status, lat_deg, lon_deg, alt_m, var_enu3) of a NavSatFix (var_enu3: the diagonal
    of its ENU covariance [m^2])."""
    st, _, status, _, lat, lon, alt, cov, _ = cdr.decode_navsatfix(data)
    return wire.stamp_s(st), status, lat, lon, alt, (cov[0], cov[4], cov[8])


def gnss_vel_to_cdr(stamp_ns, vel_ned3, var3):
    """geometry_msgs/TwistWithCovarianceStamped of a GNSS velocity (frame 'ned'): linear = the
    velocity NED [m/s], its variances per axis [m^2/s^2] on the diagonal; angular not measured
    (zeros, variances -1 as REP 145 marks "no estimate")."""
    c = [0.0] * 36
    c[0], c[7], c[14] = float(var3[0]), float(var3[1]), float(var3[2])
    c[21] = c[28] = c[35] = -1.0
    return cdr.encode_twist_cov(stamp_ns, NED_FRAME, vel_ned3, (0.0, 0.0, 0.0), c)


@_same_bytes
def cdr_to_gnss_vel(data):
    """(t_s, vel_ned3 [m/s], var3 [m^2/s^2]) of a GNSS velocity."""
    st, _, lin, _, cov = cdr.decode_twist_cov(data)
    return wire.stamp_s(st), lin, (cov[0], cov[7], cov[14])


def pressure_to_cdr(stamp_ns, pressure_pa, var):
    """sensor_msgs/FluidPressure [Pa], variance [Pa^2] (frame base_link_frd)."""
    return cdr.encode_fluid_pressure(stamp_ns, BODY_FRAME, float(pressure_pa), float(var))


@_same_bytes
def cdr_to_pressure(data):
    """(t_s, pressure_pa, var_pa2) of a FluidPressure."""
    st, _, p, var = cdr.decode_fluid_pressure(data)
    return wire.stamp_s(st), p, var


def temperature_to_cdr(stamp_ns, temperature_k, var):
    """sensor_msgs/Temperature of a temperature [K] (the message holds degC: T - 273.15),
    variance [K^2 = degC^2] (frame base_link_frd)."""
    return cdr.encode_temperature(stamp_ns, BODY_FRAME, float(temperature_k) - _ZERO_C,
                                  float(var))


@_same_bytes
def cdr_to_temperature(data):
    """(t_s, temperature_k, var) of a Temperature (degC + 273.15)."""
    st, _, t_c, var = cdr.decode_temperature(data)
    return wire.stamp_s(st), t_c + _ZERO_C, var


def mag_to_cdr(stamp_ns, field_b_T3, var):
    """sensor_msgs/MagneticField in body axes (frame base_link_frd) [T], variance per axis
    [T^2] (a scalar: diagonal covariance)."""
    v = float(var)
    return cdr.encode_magnetic_field(stamp_ns, BODY_FRAME, field_b_T3, _diag3(v, v, v))


@_same_bytes
def cdr_to_mag(data):
    """(t_s, field_b_T3 [T], var [T^2], the covariance's first diagonal element)."""
    st, _, field, cov = cdr.decode_magnetic_field(data)
    return wire.stamp_s(st), field, cov[0]


def twist_cov_to_cdr(stamp_ns, frame_id, lin3, ang3, cov36):
    """geometry_msgs/TwistWithCovarianceStamped (cov36 row-major)."""
    return cdr.encode_twist_cov(stamp_ns, frame_id, lin3, ang3, cov36)


@_same_bytes
def cdr_to_twist_cov(data):
    """(t_s, frame_id, lin3, ang3, cov36) of a TwistWithCovarianceStamped."""
    st, frame, lin, ang, cov = cdr.decode_twist_cov(data)
    return wire.stamp_s(st), frame, lin, ang, cov
