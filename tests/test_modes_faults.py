"""System automation through the graph: scheduled mode changes, and injected faults
(``--inject``) the graph flies through (issue: system automation, failsafes and bad input)."""
import csv
import json
import math
import os
import subprocess
import sys

import pytest

from autoflight_bringup.fly_experiment import run_fly

pytestmark = pytest.mark.graph
HERE = os.path.dirname(os.path.abspath(__file__))
EVENTS_PLAN = os.path.join(HERE, 'plans', 'events_short.yaml')
FAULT_PLAN = os.path.join(HERE, 'plans', 'fault_climb.yaml')


def _rows(path):
    with open(path, newline='') as f:
        return list(csv.DictReader(f))


def _col(rows, k):
    return [float(r[k]) for r in rows]


def _wrap(a):
    return (a + 180.0) % 360.0 - 180.0


@pytest.fixture(scope='module')
def events_flight(tmp_path_factory):
    """The plan's events flown headless (bit-identical to the graph: tests/test_headless.py)."""
    out = tmp_path_factory.mktemp('events')
    res = run_fly(EVENTS_PLAN, str(out), wind_kt=10.0, wind_from_deg=200.0, nodes='none',
                  plots=False)
    return out, res, _rows(out / 'timeseries.csv')


@pytest.mark.slow
def test_each_scheduled_mode_is_flown(events_flight):
    out, res, rows = events_flight
    assert res['completed'], res.get('failure')
    modes = [h['mode'] for h in res['mode_history']]
    assert modes == ['waypoint_nav', 'heading_hold', 'flight_level_change', 'altitude_hold',
                     'altitude_hold', 'waypoint_nav']
    assert 'captured' in res['mode_history'][3]['reason']
    seen = [r['mode'] for r in rows]
    for m in ('heading_hold', 'flight_level_change', 'altitude_hold'):
        assert m in seen                                  # visible in timeseries.csv

    def window(t0, t1):
        return [r for r in rows if t0 <= float(r['t_s']) < t1]
    # heading hold to 45 deg: the course reached within 5 deg
    hh = window(30.0, 40.0)
    assert all(abs(_wrap(float(r['chi_deg']) - 45.0)) <= 5.0 for r in hh)
    # flight level change to 1150 m then altitude hold: within 15 m
    ah = window(80.0, 100.0)
    assert all(abs(float(r['alt_m']) - 1150.0) <= 15.0 for r in ah)
    # airspeed held within 5 kt through the autopilot modes
    ap = window(10.0, 100.0)
    assert all(abs(float(r['airspeed_kt']) - 90.0) <= 5.0 for r in ap)
    # back on the plan from where the aircraft was: re-planned once, tracked tightly again
    assert [p['kind'] for p in res['replans']] == ['rejoin']
    back = window(130.0, 1e9)
    assert max(abs(float(r['dev_lat_m'])) for r in back) <= 10.0
    # the deviation metrics count only where the trajectory is flown
    assert res['lateral_deviation_m']['max_abs'] <= 10.0
    assert res['mode_time_s']['heading_hold'] == pytest.approx(30.0, abs=0.05)
    # the logged command is the one the command transformation says it transformed
    src = {m: {r['cmd_source'] for r in rows if r['mode'] == m} for m in set(seen)}
    assert src['heading_hold'] == src['flight_level_change'] == {'autopilot'}
    assert src['waypoint_nav'] == {'trajectory'}


FAULTS = ['kill:traj_ctrl_node@20+5', 'drop:plant_sim_node@50+1', 'nan:traj_gen_node@75+3']


@pytest.fixture(scope='module')
def faulted(tmp_path_factory):
    out = tmp_path_factory.mktemp('faults')
    cmd = [sys.executable, '-m', 'autoflight_bringup.cli', 'fly', FAULT_PLAN, '--out', str(out), '--no-plots',
           '--wind-kt', '15', '--wind-from-deg', '250', '--nodes', 'processes']
    for f in FAULTS:
        cmd += ['--inject', f]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    return out, p


@pytest.mark.slow
def test_the_flight_completes_through_the_faults(faulted):
    out, p = faulted
    assert p.returncode == 0, p.stderr[-2000:]
    assert not (out / 'plots').exists()                   # --no-plots
    m = json.loads((out / 'metrics.json').read_text())
    assert m['completed']
    assert [f['spec'] for f in m['faults']] == FAULTS
    assert [(e['event'], e['node']) for e in m['fault_events']] == [
        ('killed', 'traj_ctrl_node'), ('restarted', 'traj_ctrl_node')]
    env = m['envelope']
    assert env['max_bank_deg'] <= 45.0
    assert 65.0 <= env['min_airspeed_kt'] and env['max_airspeed_kt'] <= 160.0
    rows = _rows(out / 'timeseries.csv')
    for k in ('north_m', 'east_m', 'alt_m', 'elevator_deg', 'aileron_deg', 'rudder_deg',
              'throttle'):
        assert all(math.isfinite(v) for v in _col(rows, k)), k


@pytest.mark.slow
def test_mode_history_shows_each_failsafe_and_its_recovery(faulted):
    out, _ = faulted
    h = json.loads((out / 'metrics.json').read_text())['mode_history']
    seq = [(x['mode'], x['t_s']) for x in h]
    modes = [s[0] for s in seq]
    # kill at 20 s: the controller's output goes stale -> trajectory failsafe -> back after the restart
    i = modes.index('failsafe_trajectory')
    assert 20.0 <= seq[i][1] <= 21.0 and 'traj_ctrl' in h[i]['reason']
    assert modes[i + 1] == 'waypoint_nav' and seq[i + 1][1] >= 25.0
    # drop of the plant's outputs at 50 s for 1 s: a gap in the plant data -> plant failsafe
    j = modes.index('failsafe_plant')
    assert 51.0 <= seq[j][1] <= 51.5 and 'stale' in h[j]['reason']
    assert modes[j + 1] == 'waypoint_nav' and 'plant data recovered' in h[j + 1]['reason']
    # NaN trajectory data at 75 s for 3 s -> trajectory failsafe -> re-engaged 2 s after
    k = modes.index('failsafe_trajectory', j)
    assert 75.0 <= seq[k][1] <= 75.1 and 'non-finite' in h[k]['reason']
    assert modes[k + 1] == 'waypoint_nav' and 80.0 <= seq[k + 1][1] <= 80.5


@pytest.mark.slow
def test_no_nan_reaches_an_actuator_and_the_bag_loses_nothing(faulted):
    out, _ = faulted
    from rosbags.highlevel import AnyReader
    from pathlib import Path
    m = json.loads((out / 'metrics.json').read_text())
    stamps, n_mode = {}, 0
    logged = set(m['stamps_received'])
    with AnyReader([Path(out / 'bag')]) as reader:
        for conn, _, raw in reader.messages():
            if conn.topic == '/autoflight/mode':
                n_mode += 1
            if conn.topic not in logged:
                continue
            msg = reader.deserialize(raw, conn.msgtype)
            st = msg.header.stamp
            stamps.setdefault(conn.topic, set()).add(st.sec * 10**9 + st.nanosec)
            if conn.topic == '/actuator_cmd':
                assert all(math.isfinite(v) for v in msg.position)
    for topic, n in m['stamps_received'].items():
        assert len(stamps.get(topic, ())) >= n, topic  # every stamp the supervisor saw is in the bag
    assert n_mode == len(m['mode_history'])


def test_the_first_mode_command_is_re_sent_with_the_first_state(tmp_path, rclpy_context):
    """Until the first stamp is acknowledged the plant re-sends its first state; every output
    of the first step goes out again, the first stamp's mode command too (a subscriber that
    matched late, e.g. the recorder, must not miss it)."""
    import time
    from autoflight_bringup import config
    from autoflight_bringup.graph import Graph, make_executor_for
    from autoflight_common.ros import qos
    from autoflight_common.ros.time import stamp_to_ns
    from sensor_msgs.msg import JointState
    files = [str(f) for f in config.aircraft_files('da42')]
    over = config.write_overrides(str(tmp_path / 'params.yaml'), {
        'plant_sim_node': {'resend_timeout_s': 0.2, 'wait_for_acks': ['']}},
        ['system_automation_node'])
    ex = make_executor_for(rclpy_context)
    g = Graph(['plant_sim_node', 'system_automation_node'], files + [over], mode='single')
    got = []
    rclpy_node = None
    try:
        import rclpy
        rclpy_node = rclpy.create_node('mode_cmd_listener', context=rclpy_context)
        _listener = rclpy_node.create_subscription(
            JointState, '/autoflight/mode_cmd', lambda m: got.append(stamp_to_ns(m.header.stamp)),
            qos.STREAM)
        rclpy_node.create_publisher(JointState, '/actuator_cmd', qos.STREAM)  # never publishes
        # the trajectory chain's answers to each (re-sent) state, as its nodes give them
        from geometry_msgs.msg import Vector3Stamped
        from nav_msgs.msg import Odometry
        pub_u = rclpy_node.create_publisher(Vector3Stamped, '/traj_ctrl/u_ol_nrm_K', qos.STREAM)
        pub_traj = rclpy_node.create_publisher(JointState, '/traj_gen/trajectory', qos.STREAM)

        def answer(odom):
            pub_u.publish(Vector3Stamped(header=odom.header))
            pub_traj.publish(JointState(header=odom.header))
        rclpy_node.create_subscription(Odometry, '/plant/odom', answer, qos.STREAM)
        ex.add_node(rclpy_node)
        g.start(executor=ex, context=rclpy_context)
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline and got.count(10_000_000) < 3:
            ex.spin_once(timeout_sec=0.05)   # no actuator command: the plant re-sends stamp 0
    finally:
        g.stop()
        if rclpy_node is not None:
            rclpy_node.destroy_node()
        ex.shutdown()
    assert got.count(10_000_000) >= 3, got
    first_step = got.index(10_000_000)
    assert got[first_step + 1:].count(0) >= 2, got    # re-sent after the first step, with it
    assert set(got) == {0, 10_000_000}


@pytest.mark.slow
def test_a_killed_inner_loop_holds_the_actuators_and_the_flight_goes_on(tmp_path):
    """kill:inner_loop_node in a turn: after command_timeout_s the plant holds the last command
    and steps on (re-sending its state does not restart that wait); the restarted inner loop
    takes over again and the aircraft returns to the path."""
    out = tmp_path / 'kill_il'
    res = run_fly(FAULT_PLAN, str(out), wind_kt=15.0, wind_from_deg=250.0, nodes='single', plots=False,
                  max_sim_s=75.0, inject=['kill:inner_loop_node@52+3'])
    m = json.loads((out / 'metrics.json').read_text())
    assert m.get('failure') is None and res.get('failure') is None, m.get('failure')
    assert [(e['event'], e['node'], e['t_s']) for e in m['fault_events']] == [
        ('killed', 'inner_loop_node', 52.0), ('restarted', 'inner_loop_node', 55.0)]
    rows = _rows(out / 'timeseries.csv')
    assert float(rows[-1]['t_s']) >= 74.9                 # flown to the end: no stall
    held = [r for r in rows if 52.5 <= float(r['t_s']) < 55.0]
    assert len(held) >= 45
    for k in ('elevator_deg', 'aileron_deg', 'rudder_deg', 'throttle'):
        assert len({r[k] for r in held}) == 1, k          # the actuators hold the last command
    assert abs(float(held[0]['phi_deg'])) > 15.0         # in the turn
    back = [r for r in rows if float(r['t_s']) >= 68.0]
    assert max(abs(float(r['dev_lat_m'])) for r in back) <= 3.0
