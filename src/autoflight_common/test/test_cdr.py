"""The hand-written CDR codecs and rclpy's serialization read each other's bytes exactly.

(rclpy's buffers carry uninitialised padding and a few trailing bytes, so the comparison is of
the messages, not of the bytes.)"""
import math

from hypothesis import given, settings, strategies as st
from rclpy.serialization import deserialize_message, serialize_message
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Header

from autoflight_common import cdr

floats = st.floats(allow_nan=False, width=64)
frames = st.text(alphabet='abcdefghijklmnopqrstuvwxyz_/', max_size=17)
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
