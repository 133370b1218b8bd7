"""The registry's topics as ROS: message classes, QoS, publishers, and the typed messages of
the non-lockstep outputs of a step (planned path, status, mode transitions, diagnostics).
The lockstep topics travel serialized (``autoflight_common.codec``)."""
import importlib
import json

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from std_msgs.msg import String

from ..codec import NED_FRAME
from ..registry import TOPICS
from . import qos
from .time import ns_to_stamp

_CLASSES = {}


def msg_class(type_name):
    """The message class of 'pkg/msg/Type'."""
    c = _CLASSES.get(type_name)
    if c is None:
        pkg, _, name = type_name.split('/')
        c = _CLASSES[type_name] = getattr(importlib.import_module(f'{pkg}.msg'), name)
    return c


def topic_type(key):
    return msg_class(TOPICS[key].type)


def create_publisher(node, key):
    """A publisher of the registry topic ``key`` with its type and QoS."""
    t = TOPICS[key]
    return node.create_publisher(msg_class(t.type), t.name, qos.PROFILES[t.qos])


def path_msg(stamp_ns, points):
    """nav_msgs/Path of the planned path's points (n, e, d) [m]."""
    path = Path()
    path.header.stamp = ns_to_stamp(stamp_ns)
    path.header.frame_id = NED_FRAME
    for n, e, d in points:
        ps = PoseStamped()
        ps.header = path.header
        ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = float(n), float(e), float(d)
        ps.pose.orientation.w = 1.0
        path.poses.append(ps)
    return path


def traj_status_msg(stamp_ns, s):
    """/traj_gen/status of TrajGenStep.status()."""
    st = DiagnosticStatus()
    st.name = 'traj_gen_node'
    st.hardware_id = s['plan']
    st.level = DiagnosticStatus.WARN if s['warned'] else DiagnosticStatus.OK
    st.message = f'segment {s["segment"]} {s["segment_kind"]}' + (' (complete)' if s['complete'] else '')
    st.values = [KeyValue(key='planned', value=s['planned']),
                 KeyValue(key='segment', value=str(s['segment'])),
                 KeyValue(key='segment_kind', value=s['segment_kind']),
                 KeyValue(key='complete', value=str(s['complete']).lower()),
                 KeyValue(key='warnings', value=s['warnings'])]
    if 'waypoint' in s:             # the plan's next waypoint (index; -1: none left)
        st.values.append(KeyValue(key='waypoint', value=str(s['waypoint'])))
    arr = DiagnosticArray()
    arr.header.stamp = ns_to_stamp(stamp_ns)
    arr.status = [st]
    return arr


def mode_event_msg(stamp_ns, event):
    """/autoflight/mode: a transition or a rejected request as JSON."""
    return String(data=json.dumps(event, default=str))


_LEVEL = {'OK': DiagnosticStatus.OK, 'WARN': DiagnosticStatus.WARN, 'ERROR': DiagnosticStatus.ERROR}


def automation_diag_msg(stamp_ns, d):
    """/diagnostics of SystemAutomationStep: one status per monitored signal, and the mode."""
    arr = DiagnosticArray()
    arr.header.stamp = ns_to_stamp(stamp_ns)
    for name, lv, reason in d['signals']:
        arr.status.append(DiagnosticStatus(level=_LEVEL[lv], name=f'system_automation: {name}',
                                           message=reason or 'ok', hardware_id='autoflight'))
    arr.status.append(DiagnosticStatus(
        level=DiagnosticStatus.WARN if d['failsafe'] else DiagnosticStatus.OK,
        name='system_automation: mode', message=d['mode'], hardware_id='autoflight',
        values=[KeyValue(key='mode', value=d['mode']), KeyValue(key='reason', value=d['reason'])]))
    return arr


def json_msg(stamp_ns, value):
    """A std_msgs/String of a JSON value (e.g. traj_gen/plan_ack)."""
    return String(data=json.dumps(value, default=str))


def plain_value(msg):
    """The plain value of a typed message an observer takes (``node_base.ObserverNode``):
    NavSatFix -> (lat_deg, lon_deg, alt_m), String -> its text, DiagnosticArray -> {key: value}
    of its first status (and 'name', 'message'), anything else: the message itself."""
    name = type(msg).__name__
    if name == 'NavSatFix':
        return (msg.latitude, msg.longitude, msg.altitude)
    if name == 'String':
        return msg.data
    if name == 'DiagnosticArray':
        if not msg.status:
            return {}
        st = msg.status[0]
        return dict({kv.key: kv.value for kv in st.values}, name=st.name, message=st.message)
    return msg


#: registry topic key -> typed message of a step's non-serialized output value
TYPED_OUTPUTS = {'path': path_msg, 'status': traj_status_msg, 'mode': mode_event_msg,
                 'diagnostics': automation_diag_msg, 'plan_ack': json_msg,
                 'plan_request': json_msg, 'mode_request': json_msg}
