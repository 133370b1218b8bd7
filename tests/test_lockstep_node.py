"""LockstepNode (autoflight_common.ros.node_base) in-process: its trigger inputs."""
import pytest

from autoflight_common.ros.node_base import LockstepNode
from autoflight_common.ros.time import ns_to_stamp
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

pytestmark = pytest.mark.graph


class _Bumpless(LockstepNode):
    """Steps on odom + act; drops act after its first step (as the inner loop does)."""

    def __init__(self, **kwargs):
        self.steps = []
        super().__init__('lockstep_test_node', {'odom': (Odometry, '/t/odom'),
                                                'act': (JointState, '/t/act')}, **kwargs)

    def on_step(self, stamp_ns, msgs):
        self.steps.append((stamp_ns, sorted(msgs)))
        self.drop_trigger('act')


def _msg(t, stamp_ns):
    """A message as a lockstep node takes it: serialized."""
    from rclpy.serialization import serialize_message
    m = t()
    m.header.stamp = ns_to_stamp(stamp_ns)
    return serialize_message(m)


def test_a_dropped_trigger_message_still_queued_is_ignored(rclpy_context):
    """A message the executor took for a trigger before drop_trigger destroyed its subscription
    (seen with EventsExecutor when a node is restarted) is ignored, not a KeyError."""
    node = _Bumpless(context=rclpy_context)
    try:
        node._on_msg('act', _msg(JointState, 0))
        node._on_msg('odom', _msg(Odometry, 0))
        assert node.steps == [(0, ['act', 'odom'])]
        assert node._trigger_keys == ['odom']
        node._on_msg('act', _msg(JointState, 10_000_000))      # the queued one: ignored
        node._on_msg('odom', _msg(Odometry, 10_000_000))
        assert node.steps[-1] == (10_000_000, ['odom'])        # steps on odom alone
    finally:
        node.destroy_node()


class _Waiter(LockstepNode):
    """Steps on odom and an optional mode command (as the autopilot with modes)."""

    def __init__(self, **kwargs):
        super().__init__('lockstep_wait_node', {'odom': (Odometry, '/t/odom'),
                                                'mode': (JointState, '/t/mode')},
                         optional=('mode',), **kwargs)

    def on_step(self, stamp_ns, msgs):
        pass


class _FakeLog:
    def __init__(self):
        self.lines = []

    def warning(self, m):
        self.lines.append(m)

    info = debug = error = warning


def _until(cond, timeout_s=5.0):
    import time
    deadline = time.monotonic() + timeout_s
    while not cond():
        assert time.monotonic() < deadline, 'discovery did not happen'
        time.sleep(0.02)


def test_a_long_wait_is_said_once_with_the_missing_inputs_and_their_publishers(rclpy_context):
    """After wait_log_s (5 s) of wall time on one stamp: one line naming the stamp, the inputs
    there, and each missing one with its topic and whether it has a publisher at all."""
    node = _Waiter(context=rclpy_context)
    _pub = node.create_publisher(Odometry, '/t/odom', 10)
    try:
        _until(lambda: node._subs[0].get_publisher_count() == 1)
        log = _FakeLog()
        node.get_logger = lambda: log
        t0 = node._wait[1]
        assert node.wait_message(t0 + 4.9) is None
        node._on_wait_check(t0 + 5.5)               # nothing has come yet
        assert log.lines == ['waiting 6 s for the first input: nothing yet; missing odom '
                             '(/t/odom: 1 publisher), mode (/t/mode: no publisher)']
        node._on_wait_check(t0 + 9.0)
        assert len(log.lines) == 1                  # once per wait
        node._sync.put('odom', 0, Odometry())       # stamp 0 waits for the mode command
        node._on_wait_check(t0 + 10.0)              # a new wait begins
        node._on_wait_check(t0 + 14.0)
        assert len(log.lines) == 1
        node._on_wait_check(t0 + 15.0)
        assert log.lines[1] == ('waiting 5 s for stamp t=0.00 s: have odom; missing mode '
                                '(/t/mode: no publisher)')
        node._on_wait_check(t0 + 60.0)
        assert len(log.lines) == 2
        node._sync.put('mode', 0, JointState())     # complete: idle, nothing is waited for
        node._on_wait_check(t0 + 100.0)
        node._on_wait_check(t0 + 200.0)
        assert len(log.lines) == 2
        assert node.wait_log_s == 5.0 and node._wait_timer is not None
    finally:
        node.destroy_node()


def test_the_plant_says_which_part_of_its_start_and_step_is_missing(rclpy_context):
    """The plant's start condition (a state subscriber, an /actuator_cmd publisher, each ack's
    publisher) and a stamp's step (the command, the acks): what is missing, said once."""
    import time
    from rclpy.parameter import Parameter
    from autoflight_bringup import config
    from autoflight_common.params import flatten
    from plant_sim_node.node import PlantSimNode
    params = config.load_node_params(config.aircraft_files('da42'), 'plant_sim_node')
    params['wait_for_acks'] = ['/t/ack']
    node = PlantSimNode(context=rclpy_context,
                        parameter_overrides=[Parameter(k, value=v) for k, v in flatten(params).items()])
    try:
        assert node.start_missing() == [
            'a subscriber of /plant/odom (0 of min_state_subscribers 1)',
            'a publisher of /actuator_cmd (the inner loop: no publisher)',
            'a publisher of the ack /t/ack (wait_for_acks: no publisher)']
        log = _FakeLog()
        node.get_logger = lambda: log
        node._t_created -= 6.0
        node._on_timer()
        node._on_timer()
        assert log.lines == ['not started after 6 s: waiting for ' + '; '.join(node.start_missing())]
        node.create_subscription(Odometry, '/plant/odom', lambda m: None, 10)
        node.create_publisher(JointState, '/actuator_cmd', 10)
        _until(lambda: len(node.start_missing()) == 1)
        # started, the state of t=0 published 6 s ago and re-sent since: neither command nor ack
        node.started = True
        node._stamp_pub = (node.stamp_ns, time.monotonic() - 6.0)
        node.last_pub_wall = time.monotonic()
        node._on_timer()
        node._on_timer()
        assert log.lines[1:] == [
            'waiting 6 s at t=0.00 s (the state is re-sent every 0.5 s) for the command '
            '(/actuator_cmd: 1 publisher); the ack (/t/ack: no publisher)']
    finally:
        node.destroy_node()


class _Emitter(LockstepNode):
    """Steps on odom + act and emits one output per step (cached for repeats)."""

    def __init__(self, **kwargs):
        super().__init__('lockstep_repeat_node', {'odom': (Odometry, '/t/odom'),
                                                  'act': (JointState, '/t/act')}, **kwargs)
        self.out = self.create_publisher(JointState, '/t/out', 10)

    def on_step(self, stamp_ns, msgs):
        self.emit(self.out, msgs['odom'])


class _CountingPub:
    def __init__(self):
        self.sent = []

    def publish(self, m):
        self.sent.append(m)


def test_inputs_re_sent_together_are_answered_once(rclpy_context, monkeypatch):
    """A re-sent state reaches a node as several repeated inputs of its last stamp: the node
    re-sends its outputs for the first of them, not for each (each node doing so multiplied
    along the chain into a flood that kept a graph waiting at its first stamp), and again for
    the next re-send, REPEAT_HOLDOFF_S later."""
    from autoflight_common.ros import node_base
    clock = [100.0]
    monkeypatch.setattr(node_base.time, 'monotonic', lambda: clock[0])
    node = _Emitter(context=rclpy_context)
    try:
        node.out = pub = _CountingPub()
        node._on_msg('odom', _msg(Odometry, 0))
        node._on_msg('act', _msg(JointState, 0))
        assert len(pub.sent) == 1                               # the step's output
        node._on_msg('odom', _msg(Odometry, 0))                 # the re-sent state ...
        node._on_msg('act', _msg(JointState, 0))                # ... and what follows it
        node._on_msg('odom', _msg(Odometry, 0))
        assert len(pub.sent) == 2 and pub.sent[1] == pub.sent[0]
        clock[0] += 1.5 * node_base.REPEAT_HOLDOFF_S            # the next re-send
        node._on_msg('act', _msg(JointState, 0))
        assert len(pub.sent) == 3
        node._on_msg('odom', _msg(Odometry, 10_000_000))        # the next stamp steps at once
        node._on_msg('act', _msg(JointState, 10_000_000))
        node._on_msg('odom', _msg(Odometry, 10_000_000))        # and its first repeat is answered
        assert len(pub.sent) == 5
    finally:
        node.destroy_node()
