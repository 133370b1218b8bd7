"""The results of an ``autoflight fly`` run: ``metrics.json``, ``timeseries.csv`` and ``plots/``.

:func:`finalize` writes them from a flight log (live, at the end of ``run_fly``); :func:`report`
(``autoflight report``) rebuilds the flight log from a bag alone and writes them again.
"""
import json
import math
import os

from autoflight_common import codec
from autoflight_common.lockstep import period_ns

from . import landing_metrics, metrics, outputs
from .flight_log import FLY_COLUMNS, FailureLimits, FlightLog, mode_wait_s
from .fly_plots import plot_fly
from .fly_samples import (LATCHED, LOG_TOPICS, MODE_TOPIC, OPTIONAL_TOPICS, RUN_INFO_TOPIC,
                          diag_values, log_topics, mode_history_from_msgs, path_points,
                          planned_from_status)


def finalize(out_dir, log, res, latest, error=None, plots=True):
    """metrics.json, timeseries.csv and plots of a flight log (live or rebuilt from a bag);
    ``plots=False``: no plots/."""
    planned = latest['planned'] if 'planned' in latest else planned_from_status(latest.get('status'))
    path_pts = latest['path_pts'] if 'path_pts' in latest else path_points(latest.get('path'))
    res = dict(res)
    timing = diag_values(latest.get('timing'))
    if timing:                                  # --clock realtime: the plant's own measurement
        res.update(latency_ms=timing.get('latency_ms'), deadline_misses=timing.get('deadline_misses'),
                   plant_steps=timing.get('steps'),
                   deadline_miss_t_s=timing.get('deadline_miss_t_s', []),
                   deadline_miss_tick_late_ms=timing.get('deadline_miss_tick_late_ms', []),
                   deadline_miss_answer_ms=timing.get('deadline_miss_answer_ms', []),
                   tick_late_max_ms=timing.get('tick_late_max_ms'))
    res['completed'] = bool(log.complete) and error is None and log.failure is None
    res['failure'] = error or log.failure
    full = log.full
    res.update(metrics.flight_metrics(full) if full['t_s'] else {})
    res.update(landing_metrics.flight_takeoff_landing(full, res.get('runways')))
    nav = metrics.navigation_metrics(full) if full['t_s'] else None
    if nav is not None:                         # flown on the navigation solution (--sensors)
        res['navigation'] = nav
    res['planned'] = dict(res.get('planned') or {}, turn_radii_m=planned.get('turn_radii_m', []),
                          loiter_radius_m=planned.get('loiter_radius_m'),
                          loiter_radii_m=planned.get('loiter_radii_m', []))
    # the plan's warnings (a mission file's translation, --adapt, steep legs), appended
    warns = list(res['planned'].get('warnings') or [])
    res['planned']['warnings'] = warns + [w for w in res.pop('plan_warnings', None) or []
                                          if w not in warns]
    res['loiter_last_circle_mean_abs_dev_lat_m'] = metrics.last_circle_mean_abs(
        full['t_s'], full['dev_lat_m'], full['chi_ref_deg'], full['segment_kind'])
    res['mode_history'] = latest.get('mode_history') or []
    res['rejected_requests'] = latest.get('rejected_requests') or []
    if latest.get('replans'):
        res['replans'] = latest['replans']
    if getattr(log, 'missing', None):
        res['samples_missing_topics'] = dict(log.missing)
    res['mode_time_s'] = mode_times(full)
    outputs.write_csv(os.path.join(out_dir, 'timeseries.csv'), log.rows, FLY_COLUMNS)
    outputs.write_json(os.path.join(out_dir, 'metrics.json'), res)
    if not plots:
        return res
    try:
        plot_fly(log.rows, path_pts, os.path.join(out_dir, 'plots'), res)
    except Exception as e:
        res['plot_error'] = str(e)
        outputs.write_json(os.path.join(out_dir, 'metrics.json'), res)
    return res


def mode_times(full):
    """Sim time spent in each mode [s]."""
    t, modes = full.get('t_s', []), full.get('mode', [])
    out = {}
    for i in range(1, len(t)):
        out[modes[i - 1]] = out.get(modes[i - 1], 0.0) + (t[i] - t[i - 1])
    return {k: round(v, 3) for k, v in out.items()}


def grid_rate_hz(stamps_ns):
    """The rate [Hz] of the lockstep grid sorted stamps [ns] are on (the plant's ``rate_hz``:
    one stamp a step): 1 / the smallest step between two of them; None with fewer than two."""
    steps = [b - a for a, b in zip(stamps_ns, stamps_ns[1:]) if b > a]
    return 1e9 / min(steps) if steps else None


def report(bag_dir, out_dir):
    """``autoflight report``: rebuild metrics.json, timeseries.csv and plots from a bag alone.
    The samples' rate is that of the bag's stamps (the plant's ``rate_hz`` of the run)."""
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message
    from . import bag as bagmod
    from .recorder_node import import_message
    meta = bagmod.read_metadata(bag_dir)            # raises BagError (a ValueError) when unreadable
    files = bagmod.mcap_files(bag_dir, meta)
    info, latest = None, {}
    # (the navigation's topics too, where the run flew on it: --sensors)
    topic_keys = {topic: key for key, (_, topic) in log_topics(True, True).items()}
    latched_keys = {topic: key for key, (_, topic) in LATCHED.items()}
    per_stamp = {}
    mode_msgs = []
    types = {}

    def typed(schema, data):                # the few non-lockstep messages
        if schema.name not in types:
            types[schema.name] = import_message(schema.name)
        return deserialize_message(data, types[schema.name])

    known = set(topic_keys) | set(latched_keys) | {RUN_INFO_TOPIC, MODE_TOPIC}
    relative = {}

    def rel(topic):                         # the name in the graph's namespace (fly --namespace)
        r = relative.get(topic)
        if r is None:
            parts = topic.strip('/').split('/')
            r = next(('/'.join(parts[i:]) for i in range(len(parts)) if '/'.join(parts[i:]) in known),
                     topic)
            relative[topic] = r
        return r

    for f in files:
        with open(f, 'rb') as fh:
            # the lockstep topics stay serialized: fly_sample decodes them (as the supervisor)
            for schema, channel, m in make_reader(fh).iter_messages():
                topic = rel(channel.topic)
                if topic == RUN_INFO_TOPIC:
                    info = json.loads(typed(schema, m.data).data)
                elif topic == MODE_TOPIC:
                    mode_msgs.append(typed(schema, m.data))
                elif topic in latched_keys:
                    latest[latched_keys[topic]] = typed(schema, m.data)
                elif topic in topic_keys:
                    per_stamp.setdefault(codec.decode_stamp(m.data), {})[topic_keys[topic]] = m.data
    if info is None:
        raise ValueError(f'{bag_dir}: not a bag of `autoflight fly` (no {RUN_INFO_TOPIC})')
    need = set(LOG_TOPICS) - set(OPTIONAL_TOPICS)
    stamps = [st for st in sorted(per_stamp) if set(per_stamp[st]) >= need]
    # the outer loops' grid; a bag without it: every stamp (outer_rate_hz absent: rate_hz)
    outer_ns = period_ns(info['outer_rate_hz']) if 'outer_rate_hz' in info else 0
    # the ground of the run (a bag without it: sea level + 30 m, as flown then)
    limits = FailureLimits(ground_alt_m=float(info.get('ground_alt_m', 0.0)),
                           min_height_agl_m=float(info.get('min_height_agl_m', 30.0)))
    log = FlightLog(info.get('log_rate_hz', 20.0), t_max=float(info.get('max_sim_s') or math.inf),
                    outer_period_ns=outer_ns, rate_hz=grid_rate_hz(stamps),  # None: the default
                    limits=limits,
                    mode_wait_s=mode_wait_s(info.get('clock')))
    latest['mode_history'] = mode_history_from_msgs(mode_msgs)
    latest['rejected_requests'] = mode_history_from_msgs(mode_msgs, rejected=True)
    for st in stamps:
        log.on_sample(st, per_stamp[st])
    if not log.full['t_s']:
        raise ValueError(f'{bag_dir}: no complete sample of the logged topics')
    res = dict(info, sim_time_s=log.t, samples=len(log.full['t_s']), rebuilt_from_bag=os.path.abspath(bag_dir))
    os.makedirs(out_dir, exist_ok=True)
    return finalize(out_dir, log, res, latest)
