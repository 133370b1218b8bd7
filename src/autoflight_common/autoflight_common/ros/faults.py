"""Applies a node's injected nan/freeze/drop faults to the messages it publishes.

``FaultFilter(schedule).filter(topic, msg, t_s)`` returns the message to publish (the original,
a NaN copy, or the frozen copy with the new header) or None (dropped).  The ROS-free schedule
is ``autoflight_common.faults.FaultSchedule``.
"""
import copy
import math

_FLOAT_TYPES = ('double', 'float')
_FLOAT_SEQ = ('sequence<double>', 'sequence<float>')


def nan_copy(msg):
    """A copy of ``msg`` with every floating-point field NaN, except the header (stamp and
    frame stay valid so the lockstep goes on) and the names of a named vector."""
    out = copy.deepcopy(msg)
    _nan_fill(out)
    return out


def _nan_fill(m):
    for name, typ in m.get_fields_and_field_types().items():
        if name == 'header':
            continue
        v = getattr(m, name)
        if typ in _FLOAT_TYPES:
            setattr(m, name, math.nan)
        elif typ in _FLOAT_SEQ or (typ.startswith(_FLOAT_TYPES) and typ.endswith(']')):
            setattr(m, name, [math.nan] * len(v))
        elif hasattr(v, 'get_fields_and_field_types'):
            _nan_fill(v)
        elif isinstance(v, list) and v and hasattr(v[0], 'get_fields_and_field_types'):
            for e in v:
                _nan_fill(e)


class FaultFilter:
    """``publish(pub, msg, t_s)`` publishes through the faults; :meth:`filter` gives the message
    that would be published (None: dropped)."""

    def __init__(self, schedule):
        self.schedule = schedule
        self._last = {}                 # topic -> last message published before a freeze
        self.counts = {'drop': 0, 'nan': 0, 'freeze': 0}

    def filter(self, topic, msg, t_s, msg_type=None):
        """``msg`` may be serialized (bytes, then ``msg_type`` is its class): a faulty copy is
        then made of the deserialized message (faults are rare; the healthy path stays raw)."""
        act = self.schedule.action(t_s, topic) if self.schedule else None
        if act in ('nan', 'freeze') and isinstance(msg, (bytes, bytearray)):
            from rclpy.serialization import deserialize_message
            msg = deserialize_message(bytes(msg), msg_type)
            last = self._last.get(topic)
            if isinstance(last, (bytes, bytearray)):
                self._last[topic] = deserialize_message(bytes(last), msg_type)
        if act is None:
            if self.schedule:
                self._last[topic] = msg
            return msg
        self.counts[act] += 1
        if act == 'drop':
            return None
        if act == 'nan':
            return nan_copy(msg)
        last = self._last.get(topic)
        if last is None:
            return msg                  # nothing to repeat yet
        out = copy.deepcopy(last)
        if hasattr(msg, 'header'):
            out.header = msg.header
        return out

    def publish(self, publisher, msg, t_s):
        """Publish ``msg`` (stamped ``t_s``) through the faults; returns what was published
        (None when dropped)."""
        if self.schedule:
            msg = self.filter(publisher.topic_name, msg, t_s, publisher.msg_type)
            if msg is None:
                return None
        publisher.publish(msg)
        return msg
