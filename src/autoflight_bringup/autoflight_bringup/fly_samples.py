"""The topics an ``autoflight fly`` run logs, and the decoding of their messages.

The lockstep topics (:data:`LOG_TOPICS`) stay serialized until a stamp's sample is complete:
:func:`fly_sample` decodes it into the data model (the supervisor's samples and a bag's alike).
The latched and collected topics (planned path, status, timing diagnostics, mode transitions)
are decoded by the other functions here. No ROS node, no file: see ``flight_log.py`` for what
becomes of a sample and ``fly_report.py`` for the results.
"""
import json

import numpy as np

from autoflight_common import codec, registry, wire
from autoflight_common.ros.messages import topic_type

#: the logged topics: sample key -> registry topic key
LOG_KEYS = {'odom': 'odom', 'imu': 'imu', 'air': 'air', 'act': 'act', 'traj': 'traj', 'u': 'u',
            'il': 'il_cmd', 'cmd': 'actuator_cmd', 'mode': 'mode_cmd', 'u_ap': 'u_ap', 'thr': 'thr'}
#: the plant's topics are required for a sample; the others may stay away (a dead node)
OPTIONAL_TOPICS = ('traj', 'u', 'il', 'cmd', 'mode', 'u_ap', 'thr', 'tl')
#: the outer loops' topics: on the outer grid only (outer_rate_hz), held in between
OUTER_TOPICS = ('traj', 'u', 'il', 'mode', 'u_ap', 'thr', 'tl')
MODE_TOPIC = registry.topic('mode')
#: the navigation solution, logged next to the truth when the flight flies on it (`--sensors
#: nominal|degraded`): the estimate the controllers saw, its wind and its health
NAV_LOG_KEYS = {'nav_odom': 'nav_odom', 'nav_imu': 'nav_imu', 'nav_air': 'nav_air',
                'nav_health': 'nav_health'}


#: the takeoff and landing module's trajectory, logged when it runs (a plan with `takeoff:` or
#: `landing:`): the deviations of the timeseries are of the trajectory flown, its or traj_gen's
TL_LOG_KEYS = {'tl': 'tl_traj'}


def log_keys(sensing=False, takeoff_landing=False):
    """The logged topics of a run (sample key -> registry topic key): LOG_KEYS, with the
    sensors and the navigation (``sensing``) NAV_LOG_KEYS, with takeoff_landing_node
    TL_LOG_KEYS."""
    out = dict(LOG_KEYS, **NAV_LOG_KEYS) if sensing else dict(LOG_KEYS)
    return dict(out, **TL_LOG_KEYS) if takeoff_landing else out


def log_topics(sensing=False, takeoff_landing=False):
    """sample key -> (message type, topic name) of :func:`log_keys`."""
    return {k: (topic_type(t), registry.topic(t))
            for k, t in log_keys(sensing, takeoff_landing).items()}


#: the logged topics of a flight on the truth: sample key -> (message type, topic name)
LOG_TOPICS = log_topics()


LATCHED = {k: (topic_type(k), registry.topic(k)) for k in ('path', 'status', 'timing')}
#: the run's description (JSON), latched into the bag: what ``autoflight report`` starts from
RUN_INFO_TOPIC = registry.topic('run_info')


def fly_sample(m, last=None, held=()):
    """The data-model sample of one stamp from the serialized messages of LOG_TOPICS (the
    supervisor's, or a bag's); an optional topic missing from ``m`` (a dead node) takes its
    value from ``last`` (the previous sample), or NaN.  ``held``: the topics not published at
    this stamp (an outer loop's between its stamps): their values are the last ones too."""
    last = last or {}
    air, wind = codec.cdr_to_air_data(m['air'])
    act = codec.cdr_to_named(m['act'])[1]
    d = {'state': codec.cdr_to_state(m['odom'], m['imu']), 'air': air, 'wind_ned': wind,
         'act': wire.wire_to_actuators(act), 'struts': wire.wire_to_struts(act)}
    traj = None                      # the trajectory counts as flown when this stamp says so
    if 'traj' in m:
        try:
            traj = codec.cdr_to_trajectory(m['traj'])
        except ValueError:
            pass
    if 'tl' in m:                    # the takeoff and landing module's, flown while active
        try:
            tl = codec.cdr_to_trajectory(m['tl'])
            if tl[1]['active']:
                traj = tl
        except ValueError:
            pass
    d['traj'] = traj[0] if traj is not None else last.get('traj')
    d['traj_active'] = traj is not None and traj[1]['active']
    if 'traj' in held:
        d['traj_active'] = last.get('traj_active', False)
    conv = {'u': codec.cdr_to_vector3, 'cmd': codec.cdr_to_actuators,
            'mode': codec.cdr_to_mode_cmd, 'u_ap': codec.cdr_to_vector3,
            'thr': codec.cdr_to_autothrust_cmd}
    d['il'], d['il_sel'] = last.get('il'), last.get('il_sel')
    if 'il' in m:
        try:
            d['il'], d['il_sel'] = codec.cdr_to_inner_loop_cmd(m['il'])
        except ValueError:
            pass
    for k, f in conv.items():
        d[k] = last.get(k)
        if k in m:
            try:
                d[k] = f(m[k])
            except ValueError:
                pass
    d['missing'] = [k for k in ('traj', 'il') + tuple(conv) if k not in m and k not in held]
    if 'nav_odom' in m:
        d['nav'] = nav_sample(m)
    return d


def nav_sample(m):
    """The navigation solution of one stamp (the nav_* messages of a sample): its state, air
    data, wind estimate and health ({name: value})."""
    nav_air, nav_wind = codec.cdr_to_air_data(m['nav_air'])
    return {'state': codec.cdr_to_state(m['nav_odom'], m['nav_imu']), 'air': nav_air,
            'wind_ned': nav_wind,
            'health': codec.cdr_to_named(m['nav_health'])[1] if 'nav_health' in m else {}}


def mode_qos():
    """The QoS of the mode transitions (MODE_TOPIC)."""
    from autoflight_common.ros import qos
    return qos.MODE


def mode_history_from_msgs(msgs, rejected=False):
    """mode_history [{t_s, mode, reason}] from the /autoflight/mode messages (the
    transitions), or with ``rejected`` the rejected requests [{t_s, request, reason}]."""
    out = []
    for m in msgs:
        try:
            d = json.loads(m.data)
        except (ValueError, AttributeError):
            continue
        if 'mode' in d and not rejected:
            out.append({'t_s': d.get('t_s'), 'mode': d['mode'], 'reason': d.get('reason', '')})
        elif rejected and ('rejected' in d or 'request' in d):
            out.append({'t_s': d.get('t_s'), 'request': d.get('request', d.get('rejected')),
                        'reason': d.get('reason', '')})
    return out


def diag_values(msg):
    """{key: value} of a DiagnosticArray's values (JSON decoded where they are JSON), e.g. the
    plant's timing; {} without a message."""
    if msg is None:
        return {}
    out = {}
    for st in msg.status:
        for kv in st.values:
            try:
                out[kv.key] = json.loads(kv.value)
            except ValueError:
                out[kv.key] = kv.value
    return out


def planned_from_status(status_msg):
    """The trajectory generator's ``planned`` geometry (turn and loiter radii) from its status
    (DiagnosticArray); {} without one."""
    if status_msg is None:
        return {}
    for st in status_msg.status:
        for kv in st.values:
            if kv.key == 'planned':
                try:
                    return json.loads(kv.value)
                except ValueError:
                    return {}
    return {}


def path_points(path_msg):
    """The planned path's points (N, 3) [NED m] of a nav_msgs/Path (none: (0, 3))."""
    if path_msg is None:
        return np.zeros((0, 3))
    return np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z] for p in path_msg.poses])

