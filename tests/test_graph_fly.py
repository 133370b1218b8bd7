"""Closed-loop flight of a short plan through the node graph, and the fly command's contract."""
import csv
import json
import math
import os
import subprocess
import sys

import pytest

from autoflight_bringup.fly_experiment import FLY_COLUMNS, run_fly

pytestmark = pytest.mark.graph
HERE = os.path.dirname(os.path.abspath(__file__))
PLAN = os.path.join(HERE, 'plans', 'short_turn_climb.yaml')
CONTRACT = ['t_s', 'north_m', 'east_m', 'alt_m', 'ref_north_m', 'ref_east_m', 'ref_alt_m',
            'dev_lat_m', 'dev_vert_m', 'chi_deg', 'chi_ref_deg', 'gamma_deg', 'gamma_ref_deg',
            'phi_deg', 'phi_cmd_deg', 'nz', 'nz_cmd', 'airspeed_kt', 'groundspeed_kt', 'throttle',
            'segment', 'mode']


@pytest.fixture(scope='module')
def flown(tmp_path_factory):
    from autoflight_bringup import graph
    out = tmp_path_factory.mktemp('fly')
    sups = []
    orig = graph.Supervisor

    class Seen(orig):                   # the run's supervisor, for the checks of its feed
        def __init__(self, *a, **kw):
            super().__init__(*a, **kw)
            sups.append((self, kw.get('tap')))
    graph.Supervisor = Seen
    try:
        res = run_fly(PLAN, str(out), controller='ndi', wind_kt=15.0, wind_from_deg=250.0,
                      nodes='single')
    finally:
        graph.Supervisor = orig
    res['_supervisors'] = sups
    return out, res


def _rows(path):
    with open(path, newline='') as f:
        return list(csv.DictReader(f))


@pytest.mark.slow
def test_short_plan_is_flown_within_bounds(flown):
    out, res = flown
    assert res['completed'], res.get('failure')
    assert res['lateral_deviation_m']['max_abs'] <= 10.0
    assert res['lateral_deviation_m']['rms'] <= 2.0
    assert res['vertical_deviation_m']['max_abs'] <= 5.0
    assert res['envelope']['max_bank_deg'] <= 35.0
    assert 80.0 <= res['envelope']['min_airspeed_kt'] and res['envelope']['max_airspeed_kt'] <= 100.0
    kinds = {s['kind'] for s in res['segments']}
    assert {'leg', 'clothoid_in', 'arc', 'clothoid_out', 'loiter'} <= kinds
    assert res['planned']['turn_radii_m'] and res['planned']['loiter_radius_m'] > 300.0


@pytest.mark.slow
def test_outputs_follow_the_contract(flown):
    out, res = flown
    rows = _rows(out / 'timeseries.csv')
    assert CONTRACT == FLY_COLUMNS[:len(CONTRACT)] and set(CONTRACT) <= set(rows[0])
    t = [float(r['t_s']) for r in rows]
    assert min(b - a for a, b in zip(t, t[1:])) > 0 and max(b - a for a, b in zip(t, t[1:])) <= 0.1 + 1e-9
    m = json.loads((out / 'metrics.json').read_text())
    for key in ('plan', 'controller', 'plant', 'wind', 'completed', 'sim_time_s', 'wall_time_s',
                'realtime_factor', 'lateral_deviation_m', 'vertical_deviation_m', 'segments',
                'planned', 'envelope'):
        assert key in m
    assert m['wind'] == {'speed_kt': 15.0, 'from_deg': 250.0, 'turbulence': 'none', 'seed': 0}
    for p in ('path.png', 'deviations.png', 'course_commands.png'):
        assert (out / 'plots' / p).stat().st_size > 10_000


@pytest.mark.slow
def test_reported_deviations_agree_with_positions(flown):
    """dev_lat/dev_vert are the footpoint offsets in T: they agree with the logged positions."""
    out, _ = flown
    for r in _rows(out / 'timeseries.csv')[::20]:
        dn = float(r['north_m']) - float(r['ref_north_m'])
        de = float(r['east_m']) - float(r['ref_east_m'])
        chi, gam = math.radians(float(r['chi_ref_deg'])), math.radians(float(r['gamma_ref_deg']))
        dd = -(float(r['alt_m']) - float(r['ref_alt_m']))
        dy = -math.sin(chi) * dn + math.cos(chi) * de
        dz = math.sin(gam) * (math.cos(chi) * dn + math.sin(chi) * de) + math.cos(gam) * dd
        assert float(r['dev_lat_m']) == pytest.approx(dy, abs=0.05)
        assert float(r['dev_vert_m']) == pytest.approx(dz, abs=0.05)


def _autoflight(*args, cwd=None):
    return subprocess.run([sys.executable, '-m', 'autoflight_bringup.cli', *args],
                          capture_output=True, text=True, timeout=120, cwd=cwd)


@pytest.mark.parametrize('text,field', [
    ('', 'empty'),
    ('waypoints: [', 'YAML'),
    ('waypoints:\n  - {north_m: 0, east_m: 0, alt_m: 1000}\n', 'waypoints'),
    ('waypoints:\n  - {north_m: 0, east_m: 0, alt_m: 1000}\n  - {north_m: .nan, east_m: 0, alt_m: 1000}\n',
     'waypoints[1].north_m'),
    ('airspeed_kt: 40\nwaypoints:\n  - {north_m: 0, east_m: 0, alt_m: 1000}\n  - {north_m: 5000, east_m: 0, alt_m: 1000}\n',
     'airspeed_kt'),
    ('waypoints:\n  - {north_m: 0, east_m: 0, alt_m: 1000}\n  - {north_m: 500, east_m: 0, alt_m: 1000}\n'
     '  - {north_m: 500, east_m: 500, alt_m: 1000}\n', 'too short'),
    ('- 1\n- 2\n', 'mapping'),
    ('waypoints:\n  - {north_m: 0, east_m: 0, alt_m: 1000}\n  - {north_m: 0, east_m: 0, alt_m: 1000}\n',
     'waypoints[1]'),
    ('waypoints:\n  - {north_m: 0, east_m: 0, alt_m: 1000}\n  - {north_m: ten, east_m: 0, alt_m: 1000}\n',
     'waypoints[1].north_m'),
    ('waypoints:\n  - {north_m: 0, east_m: 0, alt_m: 1000}\n  - {north_m: 5000, east_m: 0, alt_m: 1000, type: hover}\n',
     'waypoints[1].type'),
    ('origin: {lat_deg: 48, lon_deg: 11, alt_m: 500}\nwaypoints:\n  - {lat_deg: 48, lon_deg: 11, alt_m: 1000}\n'
     '  - {lat_deg: 95, lon_deg: 11, alt_m: 1000}\n', 'waypoints[1].lat_deg'),
    ('waypoints:\n  - {north_m: 0, east_m: 0, alt_m: 1000}\n  - {north_m: 5000, east_m: 0, alt_m: 99999}\n',
     'waypoints[1].alt_m'),
    ('waypoints:\n  - {north_m: 0, east_m: 0, alt_m: 1000}\n  - {north_m: 5000, east_m: 0, alt_m: 1000, type: loiter, radius_m: -5}\n',
     'waypoints[1].radius_m'),
    ('waypoints:\n  - {north_m: 0, east_m: 0, alt_m: 1000}\n  - {north_m: 5000, east_m: 0, alt_m: 1000}\n'
     'events:\n  - {t_s: 10, mode: barrel_roll}\n', 'events[0].mode'),
])
def test_bad_plan_exits_2_and_keeps_results(tmp_path, text, field):
    plan = tmp_path / 'bad.yaml'
    plan.write_text(text)
    out = tmp_path / 'results'
    out.mkdir()
    (out / 'keep.txt').write_text('earlier results')
    r = _autoflight('fly', str(plan), '--out', str(out), '--nodes', 'single')
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert 'Traceback' not in r.stderr and field in lines[min(1, len(lines) - 1)], r.stderr
    # one problem: one line; several (the short legs): a heading line, then one per problem
    assert len(lines) == 1 or (lines[0].endswith(f'{len(lines) - 1} problems:') and
                               all(line.startswith('autoflight: error:   ') for line in lines[1:])), r.stderr
    assert sorted(os.listdir(out)) == ['keep.txt']


def test_missing_plan_and_bad_options_exit_2(tmp_path):
    r = _autoflight('fly', str(tmp_path / 'nope.yaml'), '--out', str(tmp_path / 'o'))
    assert r.returncode == 2 and 'nope.yaml' in r.stderr and 'Traceback' not in r.stderr
    assert not (tmp_path / 'o').exists()
    r = _autoflight('fly', PLAN, '--out', str(tmp_path / 'o'), '--controller', 'lqr')
    assert r.returncode == 2 and '--controller' in r.stderr
    r = _autoflight('fly', PLAN, '--out', str(tmp_path / 'o'), '--wind-kt', 'nan')
    assert r.returncode == 2 and '--wind-kt' in r.stderr
    for spec, msg in (('kill:/plant/odom@5', 'needs a node name'), ('nan:no_node@5', 'unknown node'),
                      ('drop:plant_sim_node@x', 'T must be'), ('oops', 'KIND:TARGET@T')):
        r = _autoflight('fly', PLAN, '--out', str(tmp_path / 'o'), '--inject', spec)
        assert r.returncode == 2 and msg in r.stderr and 'Traceback' not in r.stderr, r.stderr
    r = _autoflight('fly', PLAN, '--out', str(tmp_path / 'o'), '--nodes', 'none', '--inject',
                    'nan:traj_gen_node@5+1')
    assert r.returncode == 2 and 'node graph' in r.stderr
    assert not (tmp_path / 'o').exists()


@pytest.mark.slow
def test_fly_bag_is_complete_and_readable_by_rosbags(flown):
    """An independent reader opens the bag: every graph topic and /clock, counts as in metadata.yaml."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore
    import yaml
    out, res = flown
    bag = out / 'bag'
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    counts = {t['topic_metadata']['name']: t['message_count'] for t in meta['topics_with_message_count']}
    for topic in ('/clock', '/plant/odom', '/plant/imu', '/plant/air_data', '/plant/actuators',
                  '/actuator_cmd', '/inner_loop/cmd', '/autothrust/cmd', '/traj_gen/trajectory',
                  '/traj_ctrl/u_ol_nrm_K', '/traj_gen/path', '/traj_gen/status'):
        assert counts.get(topic, 0) > 0, topic
    ts = get_typestore(Stores.ROS2_JAZZY)
    seen = {}
    with Reader(bag) as r:
        for conn, _, raw in r.messages():
            ts.deserialize_cdr(raw, conn.msgtype)
            seen[conn.topic] = seen.get(conn.topic, 0) + 1
    assert seen == {t: n for t, n in counts.items() if n}   # (a topic no message came on: 0)
    # the graph's lockstep stream is complete: one odometry message per simulated step
    assert counts['/plant/odom'] >= res['samples']


def test_the_supervisor_joins_what_the_recorder_wrote(flown):
    """With recording on, the supervisor takes no logged topic itself: the recorder hands it
    each message once written, so every stamp of every logged topic the live metrics were
    computed from is in the bag."""
    from autoflight_bringup.fly_experiment import LOG_TOPICS
    from autoflight_common.cdr import decode_stamp
    from mcap.reader import make_reader
    out, res = flown
    (sup, tap), = res['_supervisors']
    assert tap is not None and sup._subs == []
    logged = {key: '/' + t for key, (_, t) in LOG_TOPICS.items()}     # (the root namespace)
    in_bag = {}
    for f in (out / 'bag').glob('*.mcap'):
        with open(f, 'rb') as fh:
            for _, ch, msg in make_reader(fh).iter_messages(topics=list(logged.values())):
                in_bag.setdefault(ch.topic, set()).add(decode_stamp(msg.data))
    for key, topic in logged.items():
        n = sup.received.get(key, 0)            # (distinct stamps, each one in the bag)
        assert 0 < n <= len(in_bag.get(topic, ())), topic
        assert not any(s <= sup.sync.last_done_ns for s in sup._pending_stamps.get(key, ())), \
            'the stamps of completed samples are dropped'
    assert res['stamps_received']['/plant/odom'] == len(in_bag['/plant/odom'])


@pytest.mark.slow
def test_report_rebuilds_the_live_metrics_from_the_bag(flown, tmp_path):
    from autoflight_bringup.fly_experiment import report
    out, res = flown
    rep = report(str(out / 'bag'), str(tmp_path))
    for key in ('lateral_deviation_m', 'vertical_deviation_m'):
        assert rep[key]['max_abs'] == pytest.approx(res[key]['max_abs'], rel=0.01)
        assert rep[key]['rms'] == pytest.approx(res[key]['rms'], rel=0.01)
    assert rep['planned'] == res['planned']
    assert (tmp_path / 'timeseries.csv').stat().st_size > 0
    assert (tmp_path / 'plots' / 'path.png').stat().st_size > 10_000


@pytest.mark.serial
def test_realtime_clock_reports_latency(tmp_path):
    """--clock realtime: the plant steps on the wall clock and never waits; metrics report latency."""
    res = run_fly(PLAN, str(tmp_path), controller='ndi', nodes='single', max_sim_s=6.0,
                  record=False, clock='realtime', plots=False)
    assert res['clock'] == 'realtime'
    lat = res['latency_ms']
    assert 0.0 < lat['p50'] <= lat['p99'] <= lat['max']
    assert res['plant_steps'] >= 500 and 0 <= res['deadline_misses'] <= res['plant_steps']
    # paced by the wall clock: never (much) faster than real time
    assert res['realtime_factor'] < 1.2
    # each node runs on the plant's stamps with its upstream's newest outputs: the chain starts
    # up without a false failsafe (system automation waits for the trajectory's first data),
    # and the supervisor joins (nearly) every stamp
    assert [h['mode'] for h in res['mode_history']] == ['waypoint_nav'], res['mode_history']
    assert res['samples'] >= 0.9 * res['plant_steps']
    assert res['completed'] is False and res['failure'] is None
    with pytest.raises(ValueError, match='--clock'):
        run_fly(PLAN, str(tmp_path / 'x'), clock='sundial')
