"""Graph-level tests of the bag recorder: real DDS topics, the recorder in-process and as a process.

Every bag is checked with independent readers: ``rosbags`` (metadata.yaml + MCAP, every message
deserialized) and ``mcap`` with the ``mcap_ros2`` decoder.
"""
import os
import signal
import subprocess
import sys
import threading
import time

import pytest
import rclpy
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from autoflight_bringup import bag
from autoflight_bringup.recorder_node import RecorderNode
from autoflight_common.ros import qos
from autoflight_common.ros.time import ns_to_stamp

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

pytestmark = pytest.mark.graph

GRAPH_TOPICS = {          # topic -> (type, QoS as the graph offers it)
    '/plant/odom': (Odometry, qos.STREAM),
    '/plant/imu': (Imu, qos.STREAM),
    '/plant/air_data': (JointState, qos.STREAM),
    '/clock': (Clock, qos.CLOCK),
    '/plant/wind': (Vector3Stamped, qos.STREAM),
}


def _executor(context):
    from rclpy.experimental import EventsExecutor
    return EventsExecutor(context=context)


class InProcessRecorder:
    """A RecorderNode with its own context, spun by an EventsExecutor in a thread.

    node_factory(context) makes the node instead (e.g. fly's own recorder)."""

    def __init__(self, out_dir, topics=None, node_factory=None, **kwargs):
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        if node_factory is not None:
            self.node = node_factory(self.context)
        else:
            self.node = RecorderNode(topics, str(out_dir), context=self.context, **kwargs)
        self.executor = _executor(self.context)
        self.executor.add_node(self.node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        while not self._stop.is_set() and rclpy.ok(context=self.context):
            self.executor.spin_once(timeout_sec=0.05)

    def wait_counts(self, expected, timeout_s=10.0):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            c = self.node.writer.counts()
            if all(c.get(t, 0) >= n for t, n in expected.items()):
                return c
            time.sleep(0.02)
        return self.node.writer.counts()

    def stop(self):
        self._stop.set()
        self._thread.join(timeout=5.0)
        self.executor.remove_node(self.node)
        self.node.destroy_node()          # closes the bag
        self.executor.shutdown()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture
def pub_node(rclpy_context):
    node = rclpy.create_node('recorder_test_publisher', context=rclpy_context)
    yield node
    node.destroy_node()


def wait_matched(pubs, timeout_s=15.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if all(p.get_subscription_count() > 0 for p in pubs):
            return
        time.sleep(0.01)
    raise AssertionError('the recorder did not subscribe to '
                         f'{[p.topic_name for p in pubs if p.get_subscription_count() == 0]}')


def make_msg(msg_type, i):
    stamp = ns_to_stamp(i * 10_000_000)
    if msg_type is Clock:
        return Clock(clock=stamp)
    m = msg_type()
    m.header.stamp = stamp
    if msg_type is Odometry:
        m.pose.pose.position.x = float(i)
    elif msg_type is Imu:
        m.angular_velocity.x = float(i)
    elif msg_type is JointState:
        m.name = ['tas_mps', 'alpha_rad']
        m.position = [float(i), 0.5]
    elif msg_type is Vector3Stamped:
        m.vector.x = float(i)
    return m


def index_of(topic, m):
    """The publish index i encoded by make_msg, read back from a rosbags-decoded message."""
    if topic == '/clock':
        return m.clock.sec * 100 + m.clock.nanosec // 10_000_000
    return m.header.stamp.sec * 100 + m.header.stamp.nanosec // 10_000_000


def check_bag(out_dir, expected, types=None):
    """Every message present, in order, decodable by two independent readers; counts agree."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    info = bag.read_metadata(out_dir)
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    meta = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    for topic, n in expected.items():
        assert meta[topic]['message_count'] == n, topic
        md = meta[topic]['topic_metadata']
        assert md['serialization_format'] == 'cdr'
        assert md['type_description_hash'].startswith('RIHS01_')
        assert md['offered_qos_profiles'][0]['reliability'] == 'reliable'
        if types:
            assert md['type'] == types[topic]
    assert info['message_count'] == sum(t['message_count'] for t in meta.values())
    assert bag.verify(out_dir) == []

    ts = get_typestore(Stores.ROS2_JAZZY)
    got = {t: [] for t in expected}
    with Reader(out_dir) as reader:
        conns = [c for c in reader.connections if c.topic in expected]
        for conn, _, raw in reader.messages(connections=conns):
            got[conn.topic].append(index_of(conn.topic, ts.deserialize_cdr(raw, conn.msgtype)))
    for topic, n in expected.items():
        assert sorted(got[topic]) == list(range(n)), f'{topic}: lost or duplicated messages'

    path = os.path.join(out_dir, info['relative_file_paths'][0])
    counts = dict.fromkeys(expected, 0)
    with open(path, 'rb') as f:
        for _, channel, _, msg in make_reader(
                f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
                topics=list(expected)):
            counts[channel.topic] += 1
            assert msg is not None
    assert counts == expected


@pytest.mark.serial
def test_records_graph_topics_at_100_hz(tmp_path, rclpy_context, pub_node):
    """All topics by default: topics appearing after the start are found and fully recorded."""
    out = tmp_path / 'graph_bag'
    rec = InProcessRecorder(out)
    try:
        pubs = {t: pub_node.create_publisher(mt, t, q) for t, (mt, q) in GRAPH_TOPICS.items()}
        wait_matched(pubs.values())
        n = 200                                        # 2 s at 100 Hz
        t0 = time.monotonic()
        for i in range(n):
            for topic, (mt, _) in GRAPH_TOPICS.items():
                pubs[topic].publish(make_msg(mt, i))
            delay = t0 + (i + 1) * 0.01 - time.monotonic()
            if delay > 0:
                time.sleep(delay)
        for p in pubs.values():
            assert p.wait_for_all_acked(Duration(seconds=5))
        counts = rec.wait_counts(dict.fromkeys(GRAPH_TOPICS, n))
        assert all(counts[t] == n for t in GRAPH_TOPICS), counts
    finally:
        rec.stop()
    check_bag(out, dict.fromkeys(GRAPH_TOPICS, n), types={
        '/plant/odom': 'nav_msgs/msg/Odometry', '/plant/imu': 'sensor_msgs/msg/Imu',
        '/plant/air_data': 'sensor_msgs/msg/JointState', '/clock': 'rosgraph_msgs/msg/Clock',
        '/plant/wind': 'geometry_msgs/msg/Vector3Stamped'})
    info = bag.read_metadata(out)
    dur_s = info['duration']['nanoseconds'] * 1e-9
    assert 1.9 < dur_s < 4.0
    odom_qos = next(t for t in info['topics_with_message_count']
                    if t['topic_metadata']['name'] == '/plant/odom')
    assert odom_qos['topic_metadata']['offered_qos_profiles'][0]['durability'] == 'volatile'


BURST_PUBLISHER = r"""
import sys, time
import rclpy
from rclpy.duration import Duration
from rclpy.serialization import serialize_message
from geometry_msgs.msg import Vector3Stamped
from sensor_msgs.msg import Imu
from autoflight_common.ros import qos
from autoflight_common.ros.time import ns_to_stamp
n, rate = int(sys.argv[1]), float(sys.argv[2])
rclpy.init()
node = rclpy.create_node('burst_publisher')
pubs = [node.create_publisher(Vector3Stamped, '/burst', qos.STREAM),
        node.create_publisher(Imu, '/burst_imu', qos.STREAM)]
data = []
for t in (Vector3Stamped, Imu):
    m = t()
    rows = []
    for i in range(n):
        m.header.stamp = ns_to_stamp(i * 10_000_000)
        rows.append(serialize_message(m))
    data.append(rows)
deadline = time.monotonic() + 20
while any(p.get_subscription_count() == 0 for p in pubs):
    if time.monotonic() > deadline:
        sys.exit('no subscriber')
    time.sleep(0.01)
t0 = time.monotonic()
batch = 20                                   # publish in 2 ms batches, sleep in between
for i in range(n):
    pubs[0].publish(data[0][i])
    pubs[1].publish(data[1][i])
    if (i + 1) % batch == 0:
        delay = t0 + (i + 1) / rate - time.monotonic()
        if delay > 0:
            time.sleep(delay)
elapsed = time.monotonic() - t0
ok = all(p.wait_for_all_acked(Duration(seconds=10)) for p in pubs)
print(f'{2 * n / elapsed:.0f} {int(ok)}', flush=True)
node.destroy_node()
rclpy.shutdown()
"""


@pytest.mark.serial
def test_burst_nothing_lost(tmp_path, rclpy_context, pub_node):
    """Two topics at AUTOFLIGHT_BURST_RATE_HZ each for 1.5 s from another process: nothing lost.

    The suite uses 2500 msgs/s per topic (robust on a loaded 2-core CI machine); `make bench`
    runs this test at 10 000 msgs/s per topic (20 000 msgs/s), the recorder's target.
    """
    out = tmp_path / 'burst_bag'
    rec = InProcessRecorder(out, topics=['/burst', 'burst_imu'])
    per_topic = int(os.environ.get('AUTOFLIGHT_BURST_RATE_HZ', '2500'))
    n = int(1.5 * per_topic)
    try:
        other = pub_node.create_publisher(Vector3Stamped, '/not_recorded', qos.STREAM)
        res = subprocess.run([sys.executable, '-c', BURST_PUBLISHER, str(n), str(per_topic)],
                             capture_output=True, text=True, timeout=60,
                             env=dict(os.environ, PYTHONUNBUFFERED='1'))
        assert res.returncode == 0, res.stderr
        rate, acked = res.stdout.split()
        counts = rec.wait_counts({'/burst': n, '/burst_imu': n})
        print(f'burst: {rate} msgs/s published, recorded {counts}')
        assert acked == '1'
        assert float(rate) > 0.9 * 2 * per_topic, f'the publisher reached only {rate} msgs/s'
        assert other.get_subscription_count() == 0     # only the topics asked for
    finally:
        rec.stop()
    check_bag(out, {'/burst': n, '/burst_imu': n})


def test_use_sim_time_log_time(tmp_path, rclpy_context, pub_node):
    """--use-sim-time: log time is the /clock time at receipt."""
    out = tmp_path / 'sim_bag'
    rec = InProcessRecorder(out, topics=['/plant/wind'], use_sim_time_log=True)
    try:
        clock = pub_node.create_publisher(Clock, '/clock', qos.CLOCK)
        wind = pub_node.create_publisher(Vector3Stamped, '/plant/wind', qos.STREAM)
        wait_matched([clock, wind])
        sim_ns = 1234 * 1_000_000_000
        deadline = time.monotonic() + 10.0
        while rec.node.get_clock().now().nanoseconds != sim_ns:
            assert time.monotonic() < deadline, 'the recorder never saw /clock'
            clock.publish(Clock(clock=Time(sec=1234)))
            time.sleep(0.02)
        for i in range(10):
            wind.publish(make_msg(Vector3Stamped, i))
        rec.wait_counts({'/plant/wind': 10})
    finally:
        rec.stop()
    check_bag(out, {'/plant/wind': 10})
    info = bag.read_metadata(out)
    assert info['starting_time']['nanoseconds_since_epoch'] == sim_ns
    assert info['duration']['nanoseconds'] == 0


def _recorder_cmd(out, topics):
    return [sys.executable, '-m', 'autoflight_bringup.recorder_node', '--out', str(out), *topics]


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_recorder_process_stopped_by_signal_leaves_a_complete_bag(tmp_path, rclpy_context,
                                                                  pub_node, sig):
    out = tmp_path / 'proc_bag'
    pubs = {'/plant/imu': pub_node.create_publisher(Imu, '/plant/imu', qos.STREAM),
            '/plant/odom': pub_node.create_publisher(Odometry, '/plant/odom', qos.STREAM),
            '/latched': pub_node.create_publisher(
                JointState, '/latched', QoSProfile(
                    history=HistoryPolicy.KEEP_LAST, depth=1,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.TRANSIENT_LOCAL))}
    pubs['/latched'].publish(make_msg(JointState, 0))     # before the recorder exists
    env = dict(os.environ, PYTHONUNBUFFERED='1')
    proc = subprocess.Popen(_recorder_cmd(out, list(pubs)), env=env, stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True)
    try:
        wait_matched(pubs.values(), timeout_s=20.0)
        n = 500                                        # 1 s at 500 Hz
        t0 = time.monotonic()
        for i in range(n):
            pubs['/plant/imu'].publish(make_msg(Imu, i))
            pubs['/plant/odom'].publish(make_msg(Odometry, i))
            delay = t0 + (i + 1) / 500.0 - time.monotonic()
            if delay > 0:
                time.sleep(delay)
        for p in pubs.values():
            assert p.wait_for_all_acked(Duration(seconds=10))
        # periodic metadata.yaml is there while recording
        assert (out / 'metadata.yaml').is_file()
        proc.send_signal(sig)
        log, _ = proc.communicate(timeout=20)
        assert proc.returncode == 0, log.decode(errors='replace')
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=5)
    check_bag(out, {'/plant/imu': n, '/plant/odom': n, '/latched': 1})
    latched = next(t for t in bag.read_metadata(out)['topics_with_message_count']
                   if t['topic_metadata']['name'] == '/latched')
    assert latched['topic_metadata']['offered_qos_profiles'][0]['durability'] == \
        'transient_local'
    res = subprocess.run([sys.executable, '-m', 'autoflight_bringup.bag', str(out)],
                         capture_output=True, text=True, timeout=30)
    assert res.returncode == 0, res.stderr
    assert 'Topic: /plant/imu | Type: sensor_msgs/msg/Imu | Count: 500' in res.stdout


def test_record_main_rejects_bad_input(tmp_path):
    from autoflight_bringup.recorder_node import record_main
    (tmp_path / 'full').mkdir()
    (tmp_path / 'full' / 'x').write_text('')
    assert record_main(['--out', str(tmp_path / 'full')]) == 2
    assert record_main([]) == 2


def test_header_stamp_of_a_serialized_message():
    """The start-up gate reads stamps from the raw CDR, in either byte order."""
    import struct
    from rclpy.serialization import serialize_message
    from autoflight_bringup.recorder_node import header_stamp_ns
    for mt in (Odometry, Imu, JointState, Vector3Stamped):
        m = make_msg(mt, 1234)
        m.header.frame_id = 'map'
        assert header_stamp_ns(serialize_message(m)) == 12_340_000_000
    big_endian = b'\x00\x00\x00\x00' + struct.pack('>iI', 7, 5) + b'\x00' * 8
    assert header_stamp_ns(big_endian) == 7_000_000_005


def test_tracked_stamps_are_the_newest_recorded(tmp_path, rclpy_context, pub_node):
    """track_stamps(): the newest header stamp in the bag per topic, and on_written after each
    message written, for the fly runner's ack gate."""
    rec = InProcessRecorder(tmp_path / 'tracked', topics=['/plant/odom', '/plant/air_data'])
    written = []
    try:
        rec.node.track_stamps(['/plant/odom', 'plant/air_data'])
        assert rec.node.newest_stamp == {'/plant/odom': None, '/plant/air_data': None}
        rec.node.on_written = lambda: written.append(1)
        pubs = {t: pub_node.create_publisher(GRAPH_TOPICS[t][0], t, qos.STREAM)
                for t in ('/plant/odom', '/plant/air_data')}
        wait_matched(pubs.values())
        for i in range(30):
            for t, p in pubs.items():
                if t == '/plant/odom' or i % 2 == 0:
                    p.publish(make_msg(GRAPH_TOPICS[t][0], i))
        pubs['/plant/odom'].publish(make_msg(Odometry, 3))      # a late re-send of stamp 3
        rec.wait_counts({'/plant/odom': 31, '/plant/air_data': 15})
        assert rec.node.newest_stamp == {'/plant/odom': 290_000_000,
                                         '/plant/air_data': 280_000_000}
        assert len(written) == 46
    finally:
        rec.stop()


def test_the_fly_ack_gate_waits_until_the_bag_has_the_stamp(tmp_path, rclpy_context, pub_node):
    """A publisher can reach the supervisor before it has matched the recorder (at start-up, or
    a node restarted after a kill): the gate stays shut for a stamp (the plant re-sends it)
    until the bag has that stamp on every topic the supervisor has it on."""
    from autoflight_bringup import fly_experiment as fx
    harness = InProcessRecorder(None, node_factory=lambda ctx: fx._recorder(
        str(tmp_path / 'bag'), {'plan': 'test'}, ctx))
    rec = harness.node
    try:
        topics = {'/' + t: mt for mt, t in fx.LOG_TOPICS.values()}    # (the root namespace)
        topics.update({'/clock': Clock, '/autothrust/cmd': JointState})
        logged = ['/' + t for _, t in fx.LOG_TOPICS.values()]

        def publish_and_wait(stamp, skip=()):
            before = rec.counts()
            for t, p in pubs.items():
                if t not in skip:
                    p.publish(make_msg(topics[t], stamp))
            deadline = time.monotonic() + 10.0
            while time.monotonic() < deadline and any(
                    rec.counts().get(t, 0) <= before.get(t, 0) for t in pubs if t not in skip):
                time.sleep(0.02)

        pubs = {}
        assert not rec.gate.ready(0, logged)             # no publishers, nothing recorded
        pubs.update({t: pub_node.create_publisher(mt, t, qos.STREAM if t != '/clock' else qos.CLOCK)
                     for t, mt in topics.items()})
        wait_matched(pubs.values())
        late = '/autoflight/mode_cmd'          # e.g. its first message went out before the match
        publish_and_wait(0, skip=[late])
        assert not rec.gate.ready(0, logged)             # mode_cmd's stamp 0 is not in the bag
        assert rec.gate.ready(0, [t for t in logged if t != late])
        publish_and_wait(0, skip=[t for t in pubs if t != late])     # the re-sent first stamp
        assert rec.gate.ready(0, logged)
        # later: a restarted node's first answer reached only the supervisor
        publish_and_wait(10, skip=['/traj_ctrl/u_ol_nrm_K'])
        assert not rec.gate.ready(100_000_000, logged)
        assert rec.gate.ready(100_000_000, [t for t in logged if t != '/traj_ctrl/u_ol_nrm_K'])
        publish_and_wait(10, skip=[t for t in pubs if t != '/traj_ctrl/u_ol_nrm_K'])
        assert rec.gate.ready(100_000_000, logged)
        assert rec.gate.ready(50_000_000, logged)        # an older (re-sent) stamp
    finally:
        harness.stop()


def test_the_supervisor_withholds_its_ack_until_the_gate_opens(rclpy_context):
    """Supervisor: a complete sample the gate refuses is acknowledged when retry_ack() finds the
    gate open (the recorder calls it after each message written), once."""
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Header
    from autoflight_bringup.graph import ACK_TOPIC, AckGate, Supervisor
    sup = Supervisor({'odom': (Odometry, '/plant/odom')}, lambda *a: None, context=rclpy_context)
    acks, allowed, asked = [], set(), []
    try:
        sub = sup.create_subscription(Header, ACK_TOPIC, acks.append, qos.STREAM)

        class Gate(AckGate):
            def ready(self, st, tps):
                asked.append((st, tuple(tps)))
                return st in allowed
        sup.add_gate(Gate())
        ex = _executor(rclpy_context)
        ex.add_node(sup)
        sup._on_msg('odom', serialize_message(make_msg(Odometry, 2)))  # as taken: serialized
        assert asked == [(20_000_000, ('/plant/odom',))]
        sup.retry_ack()
        for _ in range(10):
            ex.spin_once(timeout_sec=0.02)
        assert acks == []
        allowed.add(20_000_000)
        sup.retry_ack()
        sup.retry_ack()                                  # nothing pending any more
        deadline = time.monotonic() + 5.0
        while not acks and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
        assert [a.stamp.nanosec for a in acks] == [20_000_000]
        assert len(asked) == 3
        sup.stopped = True
        sup._on_msg('odom', serialize_message(make_msg(Odometry, 3)))       # the run is over: no ack, not asked
        assert len(asked) == 3
        sup.destroy_subscription(sub)
        ex.remove_node(sup)
        ex.shutdown()
    finally:
        sup.destroy_node()
