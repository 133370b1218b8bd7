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
    m = t()
    m.header.stamp = ns_to_stamp(stamp_ns)
    return m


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
