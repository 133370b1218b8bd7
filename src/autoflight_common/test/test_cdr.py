"""The hand-written CDR codecs and rclpy's serialization read each other's bytes exactly.

(rclpy's buffers carry uninitialised padding and a few trailing bytes, so the comparison is of
the messages, not of the bytes.)"""
import math
import struct

from hypothesis import given, settings, strategies as st
from rclpy.serialization import deserialize_message, serialize_message
from geometry_msgs.msg import TwistWithCovarianceStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import (FluidPressure, Imu, JointState, MagneticField, NavSatFix,
                             NavSatStatus, Temperature)
from std_msgs.msg import Header

from autoflight_common import cdr

floats = st.floats(allow_nan=False, width=64)
frames = st.text(alphabet='abcdefghijklmnopqrstuvwxyz_/', max_size=17)
nfloats = st.floats(allow_nan=True, width=64)   # NaN included: it must survive bit-exact
stamps = st.integers(min_value=0, max_value=2**31 * cdr.NS - 1)


def _stamp(m, ns):
    m.header.stamp.sec, m.header.stamp.nanosec = ns // cdr.NS, ns % cdr.NS


@settings(max_examples=150, deadline=None)
@given(stamps, frames)
def test_header(ns, frame):
    m = Header(frame_id=frame)
    m.stamp.sec, m.stamp.nanosec = ns // cdr.NS, ns % cdr.NS
    b = cdr.encode_header(ns, frame)
    assert deserialize_message(b, type(m)) == m
    assert cdr.decode_header(b) == (ns, frame) == cdr.decode_header(serialize_message(m))
    assert cdr.decode_stamp(b) == ns


@settings(max_examples=300, deadline=None)
@given(stamps, frames, st.lists(st.text(alphabet='abcxyz_019', max_size=13), max_size=12),
       st.data())
def test_named_vector(ns, frame, names, data):
    values = data.draw(st.lists(floats, min_size=len(names), max_size=len(names)))
    m = JointState(name=names, position=values)
    m.header.frame_id = frame
    _stamp(m, ns)
    ref = serialize_message(m)
    b = cdr.encode_named(ns, frame, names, values)
    assert deserialize_message(b, JointState) == m
    st_, fr, nm, vals = cdr.decode_named(ref)
    assert (st_, fr, list(nm), vals) == (ns, frame, names, values)


def test_named_vector_of_a_typed_publisher_with_velocity_and_effort():
    m = JointState(name=['a', 'bb'], position=[1.0, 2.0], velocity=[3.0], effort=[4.0, 5.0])
    st_, fr, nm, vals = cdr.decode_named(serialize_message(m))
    assert nm == ('a', 'bb') and vals == [1.0, 2.0]


def test_nan_survives():
    b = cdr.encode_named(5, 'x', ('a',), [math.nan])
    assert math.isnan(deserialize_message(b, JointState).position[0])


@settings(max_examples=150, deadline=None)
@given(stamps, frames, st.lists(floats, min_size=3, max_size=3))
def test_vector3(ns, frame, v):
    m = Vector3Stamped()
    m.header.frame_id = frame
    _stamp(m, ns)
    m.vector.x, m.vector.y, m.vector.z = v
    b = cdr.encode_vector3(ns, frame, v)
    assert deserialize_message(b, type(m)) == m
    assert cdr.decode_vector3(b) == (ns, frame, tuple(v)) == cdr.decode_vector3(serialize_message(m))


@settings(max_examples=150, deadline=None)
@given(stamps, frames, frames, st.lists(floats, min_size=16, max_size=16))
def test_odometry(ns, frame, child, v):
    m = Odometry(child_frame_id=child)
    m.header.frame_id = frame
    _stamp(m, ns)
    p, o, tl, ta = m.pose.pose.position, m.pose.pose.orientation, m.twist.twist.linear, m.twist.twist.angular
    p.x, p.y, p.z = v[0:3]
    o.w, o.x, o.y, o.z = v[3:7]
    tl.x, tl.y, tl.z = v[7:10]
    ta.x, ta.y, ta.z = v[10:13]
    b = cdr.encode_odometry(ns, frame, child, v[0:3], v[3:7], v[7:10], v[10:13])
    assert deserialize_message(b, type(m)) == m
    assert cdr.decode_odometry(b) == (ns, frame, child, tuple(v[0:3]), tuple(v[3:7]),
                                      tuple(v[7:10]), tuple(v[10:13]))
    assert cdr.decode_odometry(serialize_message(m)) == cdr.decode_odometry(b)


@settings(max_examples=150, deadline=None)
@given(stamps, frames, st.lists(floats, min_size=10, max_size=10))
def test_imu(ns, frame, v):
    m = Imu()
    m.header.frame_id = frame
    _stamp(m, ns)
    q, av, la = m.orientation, m.angular_velocity, m.linear_acceleration
    q.w, q.x, q.y, q.z = v[0:4]
    av.x, av.y, av.z = v[4:7]
    la.x, la.y, la.z = v[7:10]
    b = cdr.encode_imu(ns, frame, v[0:4], v[4:7], v[7:10])
    assert deserialize_message(b, type(m)) == m
    assert cdr.decode_imu(b) == (ns, frame, tuple(v[0:4]), tuple(v[4:7]), tuple(v[7:10]))
    assert cdr.decode_imu(serialize_message(m)) == cdr.decode_imu(b)


# --------------------------------------------------------------------------- covariances, sensors

def _bits(v):
    """A value with every float replaced by its bit pattern (NaN == NaN, -0.0 != 0.0)."""
    if isinstance(v, float):
        return struct.pack('<d', v)
    if isinstance(v, (tuple, list)):
        return tuple(_bits(x) for x in v)
    try:
        return tuple(_bits(x) for x in v.tolist())   # array.array / numpy of a message field
    except AttributeError:
        return v


def _v3(v):
    return (v.x, v.y, v.z)


def _same(a, b):
    return _bits(a) == _bits(b)


def test_covariances_none_are_the_old_bytes():
    assert (cdr.encode_imu(7, 'b', (1.0, 0, 0, 0), (1, 2, 3), (4, 5, 6), None, None, None)
            == cdr.encode_imu(7, 'b', (1.0, 0, 0, 0), (1, 2, 3), (4, 5, 6)))
    assert (cdr.encode_odometry(7, 'n', 'b', (1, 2, 3), (1.0, 0, 0, 0), (4, 5, 6), (7, 8, 9))
            == cdr.encode_odometry(7, 'n', 'b', (1, 2, 3), (1.0, 0, 0, 0), (4, 5, 6), (7, 8, 9),
                                   pose_cov=None, twist_cov=None))


@settings(max_examples=150, deadline=None)
@given(stamps, frames, st.lists(floats, min_size=10, max_size=10),
       st.lists(nfloats, min_size=27, max_size=27))
def test_imu_covariances(ns, frame, v, c):
    m = Imu()
    m.header.frame_id = frame
    _stamp(m, ns)
    q, av, la = m.orientation, m.angular_velocity, m.linear_acceleration
    q.w, q.x, q.y, q.z = v[0:4]
    av.x, av.y, av.z = v[4:7]
    la.x, la.y, la.z = v[7:10]
    m.orientation_covariance, m.angular_velocity_covariance = c[0:9], c[9:18]
    m.linear_acceleration_covariance = c[18:27]
    b = cdr.encode_imu(ns, frame, v[0:4], v[4:7], v[7:10], c[0:9], c[9:18], c[18:27])
    want = (ns, frame, tuple(v[0:4]), tuple(v[4:7]), tuple(v[7:10]),
            tuple(c[0:9]), tuple(c[9:18]), tuple(c[18:27]))
    r = deserialize_message(b, Imu)
    assert _same((r.header.frame_id, r.orientation_covariance, r.angular_velocity_covariance,
                  r.linear_acceleration_covariance), (frame, c[0:9], c[9:18], c[18:27]))
    assert _same(cdr.decode_imu_cov(b), want)
    assert _same(cdr.decode_imu_cov(serialize_message(m)), want)
    assert cdr.decode_imu(b) == want[:5]


@settings(max_examples=150, deadline=None)
@given(stamps, frames, frames, st.lists(floats, min_size=13, max_size=13),
       st.lists(nfloats, min_size=72, max_size=72))
def test_odometry_covariances(ns, frame, child, v, c):
    m = Odometry(child_frame_id=child)
    m.header.frame_id = frame
    _stamp(m, ns)
    p, o, tl, ta = m.pose.pose.position, m.pose.pose.orientation, m.twist.twist.linear, m.twist.twist.angular
    p.x, p.y, p.z = v[0:3]
    o.w, o.x, o.y, o.z = v[3:7]
    tl.x, tl.y, tl.z = v[7:10]
    ta.x, ta.y, ta.z = v[10:13]
    m.pose.covariance, m.twist.covariance = c[0:36], c[36:72]
    b = cdr.encode_odometry(ns, frame, child, v[0:3], v[3:7], v[7:10], v[10:13],
                            pose_cov=c[0:36], twist_cov=c[36:72])
    want = (ns, frame, child, tuple(v[0:3]), tuple(v[3:7]), tuple(v[7:10]), tuple(v[10:13]),
            tuple(c[0:36]), tuple(c[36:72]))
    r = deserialize_message(b, Odometry)
    assert _same((r.child_frame_id, r.pose.covariance, r.twist.covariance),
                 (child, c[0:36], c[36:72]))
    assert _same(cdr.decode_odometry_cov(b), want)
    assert _same(cdr.decode_odometry_cov(serialize_message(m)), want)
    assert cdr.decode_odometry(b) == want[:7]


@settings(max_examples=200, deadline=None)
@given(stamps, frames, st.sampled_from([-1, 0, 1, 2]), st.sampled_from([0, 1, 2, 4, 8, 15]),
       st.lists(nfloats, min_size=12, max_size=12), st.sampled_from([0, 1, 2, 3]))
def test_navsatfix(ns, frame, status, service, v, cov_type):
    m = NavSatFix(status=NavSatStatus(status=status, service=service),
                  latitude=v[0], longitude=v[1], altitude=v[2], position_covariance=v[3:12],
                  position_covariance_type=cov_type)
    m.header.frame_id = frame
    _stamp(m, ns)
    b = cdr.encode_navsatfix(ns, frame, status, service, v[0], v[1], v[2], v[3:12], cov_type)
    want = (ns, frame, status, service, v[0], v[1], v[2], tuple(v[3:12]), cov_type)
    r = deserialize_message(b, NavSatFix)
    assert _same((r.header.frame_id, r.status.status, r.status.service, r.latitude,
                  r.longitude, r.altitude, r.position_covariance, r.position_covariance_type),
                 want[1:])
    assert _same(cdr.decode_navsatfix(b), want)
    assert _same(cdr.decode_navsatfix(serialize_message(m)), want)


@settings(max_examples=150, deadline=None)
@given(stamps, frames, st.lists(nfloats, min_size=42, max_size=42))
def test_twist_with_covariance(ns, frame, v):
    m = TwistWithCovarianceStamped()
    m.header.frame_id = frame
    _stamp(m, ns)
    tw = m.twist.twist
    tw.linear.x, tw.linear.y, tw.linear.z = v[0:3]
    tw.angular.x, tw.angular.y, tw.angular.z = v[3:6]
    m.twist.covariance = v[6:42]
    b = cdr.encode_twist_cov(ns, frame, v[0:3], v[3:6], v[6:42])
    want = (ns, frame, tuple(v[0:3]), tuple(v[3:6]), tuple(v[6:42]))
    r = deserialize_message(b, TwistWithCovarianceStamped)
    assert _same((r.header.frame_id, _v3(r.twist.twist.linear), _v3(r.twist.twist.angular),
                  r.twist.covariance), want[1:])
    assert _same(cdr.decode_twist_cov(b), want)
    assert _same(cdr.decode_twist_cov(serialize_message(m)), want)


@settings(max_examples=150, deadline=None)
@given(stamps, frames, nfloats, nfloats)
def test_fluid_pressure_and_temperature(ns, frame, x, var):
    m = FluidPressure(fluid_pressure=x, variance=var)
    m.header.frame_id = frame
    _stamp(m, ns)
    b = cdr.encode_fluid_pressure(ns, frame, x, var)
    r = deserialize_message(b, FluidPressure)
    assert _same((r.header.frame_id, r.fluid_pressure, r.variance), (frame, x, var))
    assert _same(cdr.decode_fluid_pressure(b), (ns, frame, x, var))
    assert _same(cdr.decode_fluid_pressure(serialize_message(m)), (ns, frame, x, var))
    m = Temperature(temperature=x, variance=var)
    m.header.frame_id = frame
    _stamp(m, ns)
    b = cdr.encode_temperature(ns, frame, x, var)
    r = deserialize_message(b, Temperature)
    assert _same((r.header.frame_id, r.temperature, r.variance), (frame, x, var))
    assert _same(cdr.decode_temperature(b), (ns, frame, x, var))
    assert _same(cdr.decode_temperature(serialize_message(m)), (ns, frame, x, var))


@settings(max_examples=150, deadline=None)
@given(stamps, frames, st.lists(nfloats, min_size=12, max_size=12))
def test_magnetic_field(ns, frame, v):
    m = MagneticField(magnetic_field_covariance=v[3:12])
    m.header.frame_id = frame
    _stamp(m, ns)
    m.magnetic_field.x, m.magnetic_field.y, m.magnetic_field.z = v[0:3]
    b = cdr.encode_magnetic_field(ns, frame, v[0:3], v[3:12])
    want = (ns, frame, tuple(v[0:3]), tuple(v[3:12]))
    r = deserialize_message(b, MagneticField)
    assert _same((r.header.frame_id, _v3(r.magnetic_field), r.magnetic_field_covariance),
                 want[1:])
    assert _same(cdr.decode_magnetic_field(b), want)
    assert _same(cdr.decode_magnetic_field(serialize_message(m)), want)


def test_sensor_nan_survives_bit_exact():
    nan = float('nan')
    b = cdr.encode_navsatfix(1, 'gnss', -1, 1, nan, nan, nan, (nan,) * 9, 0)
    r = deserialize_message(b, NavSatFix)
    assert r.status.status == -1 and math.isnan(r.latitude) and math.isnan(r.altitude)
    assert all(math.isnan(x) for x in cdr.decode_navsatfix(b)[7])


def test_codec_sensor_wrappers_round_trip():
    from autoflight_common import codec
    ns = 12_340_000_000
    T = codec.wire.stamp_s(ns)
    b = codec.imu_meas_to_cdr(ns, (0.1, -0.2, 0.3), (1.0, 2.0, -9.8), 1e-6, 4e-4)
    assert codec.cdr_to_imu_meas(b) == (T, (0.1, -0.2, 0.3), (1.0, 2.0, -9.8))
    m = deserialize_message(b, Imu)
    assert m.header.frame_id == 'base_link_frd' and m.orientation_covariance[0] == -1.0
    assert list(m.angular_velocity_covariance[[0, 4, 8]]) == [1e-6] * 3
    assert list(m.linear_acceleration_covariance[[0, 4, 8]]) == [4e-4] * 3
    b = codec.gnss_fix_to_cdr(ns, codec.GNSS_FIX, 48.25, 11.65, 512.5, (1.0, 2.0, 9.0))
    assert codec.cdr_to_gnss_fix(b) == (T, 0, 48.25, 11.65, 512.5, (1.0, 2.0, 9.0))
    m = deserialize_message(b, NavSatFix)
    assert (m.header.frame_id, m.status.service, m.position_covariance_type) == (
        'gnss', NavSatStatus.SERVICE_GPS, NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN)
    nan = float('nan')
    t, status, lat, lon, alt, var = codec.cdr_to_gnss_fix(
        codec.gnss_fix_to_cdr(ns, codec.GNSS_NO_FIX, nan, nan, nan, (nan,) * 3))
    assert status == NavSatStatus.STATUS_NO_FIX == -1 and math.isnan(lat) and math.isnan(alt)
    b = codec.gnss_vel_to_cdr(ns, (50.0, -3.0, 1.5), (0.01, 0.01, 0.04))
    assert codec.cdr_to_gnss_vel(b) == (T, (50.0, -3.0, 1.5), (0.01, 0.01, 0.04))
    assert deserialize_message(b, TwistWithCovarianceStamped).header.frame_id == 'ned'
    assert codec.cdr_to_pressure(codec.pressure_to_cdr(ns, 95000.5, 4.0)) == (T, 95000.5, 4.0)
    b = codec.temperature_to_cdr(ns, 288.15, 0.25)
    assert deserialize_message(b, Temperature).temperature == 15.0
    t, tk, var = codec.cdr_to_temperature(b)
    assert (t, var) == (T, 0.25) and abs(tk - 288.15) < 1e-12
    b = codec.mag_to_cdr(ns, (2.1e-5, 1e-6, 4.4e-5), 1e-14)
    assert codec.cdr_to_mag(b) == (T, (2.1e-5, 1e-6, 4.4e-5), 1e-14)
    cov = tuple(float(i) for i in range(36))
    b = codec.twist_cov_to_cdr(ns, 'x', (1.0, 2.0, 3.0), (4.0, 5.0, 6.0), cov)
    assert codec.cdr_to_twist_cov(b) == (T, 'x', (1.0, 2.0, 3.0), (4.0, 5.0, 6.0), cov)
    assert codec.cdr_to_twist_cov(b) is codec.cdr_to_twist_cov(b)     # the _same_bytes memo


def test_the_decode_memo_keeps_the_last_few_messages_by_identity():
    """The truth and the estimate read alternately through one decoder (the headless loop with
    the navigation) are each decoded once; an equal but other bytes object is decoded again."""
    from autoflight_common import codec
    calls = []

    @codec._same_bytes
    def dec(data):
        calls.append(data)
        return [data]

    a, b = b'\x00\x01\x00\x00truth', b'\x00\x01\x00\x00estimate'
    ra, rb = dec(a), dec(b)
    for _ in range(3):
        assert dec(a) is ra and dec(b) is rb
    assert len(calls) == 2
    others = [bytes(bytearray(b'\x00\x01\x00\x00x%d' % i)) for i in range(codec.SAME_BYTES_KEPT)]
    for o in others:                     # as many newer messages as the memo keeps: a is gone
        dec(o)
    assert dec(a) is not ra and len(calls) == 3 + codec.SAME_BYTES_KEPT
    c = bytes(bytearray(a))              # equal bytes, another object (another message)
    assert c == a and c is not a
    dec(c)
    assert len(calls) == 4 + codec.SAME_BYTES_KEPT
