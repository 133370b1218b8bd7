"""Headless mode (``--nodes none``): the same computation as the lockstep graph, without ROS.

The graph and the headless loop call the same per-step logic (``<pkg>/step.py``) and the same
conversion arithmetic (``autoflight_common.wire``), so they fly bit-identical trajectories.
"""
import json
import math
import os
import subprocess
import sys

import pytest

from autoflight_bringup.fly_experiment import run_fly
from autoflight_bringup.step_experiment import run_step

HERE = os.path.dirname(os.path.abspath(__file__))
PLAN = os.path.join(HERE, 'plans', 'short_turn_climb.yaml')
SIM_S = 120.0


def _fly(out, nodes):
    rows = []
    res = run_fly(PLAN, str(out), controller='ndi', wind_kt=15.0, wind_from_deg=270.0,
                  nodes=nodes, max_sim_s=SIM_S, log_rate_hz=100.0, record=False,
                  on_row=rows.append, plots=nodes == 'none')     # (the headless run's are checked)
    return res, rows


@pytest.fixture(scope='module')
def flights(tmp_path_factory):
    """The short plan (a turn, a climb) in a 15 kt crosswind, lockstep graph and headless."""
    base = tmp_path_factory.mktemp('headless_fly')
    return _fly(base / 'graph', 'single'), _fly(base / 'none', 'none'), base


@pytest.mark.slow
@pytest.mark.graph
def test_headless_flies_the_graphs_trajectory(flights):
    (rg, graph_rows), (rh, rows), base = flights
    n = int(round(SIM_S * 100)) + 1
    assert len(rows) == n and len(graph_rows) == n, 'every stamp 0..120 s, no sample lost'
    kinds = {r['segment_kind'] for r in rows}
    assert {'leg', 'clothoid_in', 'arc', 'clothoid_out', 'climb'} <= kinds
    assert max(r['alt_m'] for r in rows) > 1010.0, 'the climb is part of the compared flight'
    assert abs(rows[0]['wind_e_mps']) > 7.0, 'crosswind'
    worst = 0.0
    for a, b in zip(graph_rows, rows):
        assert a['t_s'] == b['t_s']
        worst = max(worst, abs(a['north_m'] - b['north_m']), abs(a['east_m'] - b['east_m']),
                    abs(a['alt_m'] - b['alt_m']))
    assert worst <= 1e-6
    # in fact bit-identical: every logged value and the written results
    for a, b in zip(graph_rows, rows):
        for k, v in a.items():
            assert v == b[k] or (isinstance(v, float) and math.isnan(v) and math.isnan(b[k])), k
    assert (base / 'graph' / 'timeseries.csv').read_bytes() == (base / 'none' / 'timeseries.csv').read_bytes()
    for k in ('lateral_deviation_m', 'vertical_deviation_m', 'segments', 'planned', 'envelope'):
        assert rg[k] == rh[k], k


@pytest.mark.serial
@pytest.mark.slow
@pytest.mark.graph
def test_headless_flies_the_graphs_trajectory_with_decimated_outer_loops(tmp_path):
    """--outer-rate-hz 25: the outer loops compute on every 4th stamp, the inner loop holds
    their commands in between; the graph (in processes) and the headless loop still fly the
    same trajectory to the bit, and the deviations differ from the 100 Hz flight's."""
    runs = {}
    for nodes in ('processes', 'none'):
        rows = []
        res = run_fly(PLAN, str(tmp_path / nodes), controller='ndi', wind_kt=15.0,
                      wind_from_deg=270.0, turbulence='light', nodes=nodes, max_sim_s=30.0,
                      log_rate_hz=100.0, record=False, on_row=rows.append, outer_rate_hz=25.0,
                      plots=False)
        runs[nodes] = (res, rows)
    (rg, gr), (rh, hr) = runs['processes'], runs['none']
    assert len(gr) == len(hr) == 3001
    assert (tmp_path / 'processes' / 'timeseries.csv').read_bytes() == \
        (tmp_path / 'none' / 'timeseries.csv').read_bytes()
    assert rg['lateral_deviation_m'] == rh['lateral_deviation_m'] and rh['outer_rate_hz'] == 25.0
    # between the outer stamps the commands are held: phi_cmd changes on every 4th stamp only
    changes = [r['t_s'] for a, r in zip(hr, hr[1:]) if r['phi_cmd_deg'] != a['phi_cmd_deg']]
    assert changes and all(round(t * 100) % 4 == 0 for t in changes)
    assert 'samples_missing_topics' not in rg


def test_an_outer_rate_that_does_not_divide_the_plant_rate_is_refused(tmp_path):
    with pytest.raises(ValueError, match='outer-rate-hz.*divide'):
        run_fly(PLAN, str(tmp_path / 'x'), nodes='none', max_sim_s=1.0, outer_rate_hz=30.0)
    assert not (tmp_path / 'x').exists()


@pytest.mark.slow
@pytest.mark.graph
def test_headless_reports_real_time_factor_and_no_bag(flights):
    (rg, _), (rh, _), base = flights
    m = json.loads((base / 'none' / 'metrics.json').read_text())
    assert m['nodes'] == 'none' and 'bag' not in m and 'record' in m
    assert m['realtime_factor'] == pytest.approx(m['sim_time_s'] / m['wall_time_s'])
    assert m['sim_time_s'] == pytest.approx(SIM_S)
    assert 0.0 < m['headless_us_per_step'] < 1e4
    print(f"\nheadless: real-time factor {m['realtime_factor']:.1f} "
          f"({m['headless_us_per_step']:.0f} us per 10 ms step, with logging); "
          f"graph --nodes single: {rg['realtime_factor']:.1f}")
    assert m['realtime_factor'] > rg['realtime_factor']
    assert (base / 'none' / 'plots' / 'path.png').stat().st_size > 10_000


@pytest.mark.graph
def test_headless_step_experiment_equals_the_graphs(tmp_path):
    ra, rb = [], []
    a = run_step('roll', 30.0, 90.0, duration_s=3.0, settle_after_s=3.0, nodes='single',
                 out_dir=str(tmp_path / 'graph'), on_row=ra.append)
    b = run_step('roll', 30.0, 90.0, duration_s=3.0, settle_after_s=3.0, nodes='none',
                 out_dir=str(tmp_path / 'none'), on_row=rb.append)
    assert len(ra) == len(rb) == 801
    assert ra == rb
    assert a['step'] == b['step'] and a['hold'] == b['hold']
    assert b['nodes'] == 'none' and b['realtime_factor'] > 0.0
    assert (tmp_path / 'graph' / 'timeseries.csv').read_bytes() == \
        (tmp_path / 'none' / 'timeseries.csv').read_bytes()


def test_headless_cli_and_bad_input(tmp_path):
    """``autoflight step --nodes none`` through the command line; a bad option is exit 2."""
    out = tmp_path / 'nz'
    p = subprocess.run([sys.executable, '-m', 'autoflight_bringup.cli', 'step', '--axis', 'nz',
                        '--amplitude', '0.3', '--airspeed-kt', '120', '--duration', '2',
                        '--nodes', 'none', '--out', str(out)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert 'real-time factor' in p.stdout
    m = json.loads((out / 'metrics.json').read_text())
    assert m['nodes'] == 'none' and m['step']['rise_time_90_s'] <= 1.5
    p = subprocess.run([sys.executable, '-m', 'autoflight_bringup.cli', 'fly', PLAN, '--nodes', 'nope',
                        '--out', str(tmp_path / 'bad')], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and '--nodes' in p.stderr


def test_parameter_files_merge_per_dotted_name(tmp_path):
    """Later files override earlier ones per dotted parameter name, as ROS merges them."""
    from autoflight_common.params import load_params_files
    a, b = tmp_path / 'a.yaml', tmp_path / 'b.yaml'
    a.write_text('n:\n  ros__parameters:\n    x: {y: 1.0, z: [1.0, 2.0]}\n    w: 3\n'
                 'other:\n  ros__parameters: {x: 5}\n')
    b.write_text('n:\n  ros__parameters:\n    x: {z: [4.0]}\n    use_sim_time: true\n'
                 '/**:\n  ros__parameters: {v: 2.0}\n')
    assert load_params_files([a, b], 'n') == {'x': {'y': 1.0, 'z': [4.0]}, 'w': 3, 'v': 2.0}


def test_headless_loop_is_ros_free():
    """The loop and every step object run without importing rclpy or any message package."""
    code = '''
import sys
for m in ('rclpy', 'nav_msgs', 'sensor_msgs', 'geometry_msgs'):
    sys.modules[m] = None            # any import of these now fails
from autoflight_bringup import config, headless
g = headless.HeadlessGraph(headless.STEP_NODES, [str(f) for f in config.aircraft_files('da42')])
g.run(lambda ns, d: None, lambda: g.plant.k >= 50)
print(g.samples)
'''
    p = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert p.stdout.split()[-1] == '51'


@pytest.mark.slow
def test_the_flight_log_ends_at_completion(tmp_path, monkeypatch):
    """A graph notices the plan's completion a few stamps late (it polls): the samples after
    the completing one are not part of the flight, so the metrics equal the headless ones."""
    from autoflight_bringup import fly_experiment as fe
    seen = []
    orig = fe.FlightLog.on_data

    def rec(self, stamp_ns, d):
        seen.append((stamp_ns, d))
        orig(self, stamp_ns, d)
    monkeypatch.setattr(fe.FlightLog, 'on_data', rec)
    res = run_fly(PLAN, str(tmp_path / 'h'), controller='ndi', wind_kt=10.0, wind_from_deg=270.0,
                  nodes='none', record=False, plots=False)
    monkeypatch.setattr(fe.FlightLog, 'on_data', orig)
    assert res['completed'] and seen
    log = fe.FlightLog(20.0)
    last_ns, last = seen[-1]
    for stamp_ns, d in seen + [(last_ns + k * 10_000_000, last) for k in range(1, 8)]:
        log.on_data(stamp_ns, d)
    assert log.ended and log.complete
    assert len(log.full['t_s']) == len(seen) == res['samples']
    assert log.t == pytest.approx(res['sim_time_s'])
    again = fe.finalize(str(tmp_path / 'again'), log, {}, {})
    assert again['lateral_deviation_m'] == res['lateral_deviation_m']
    assert again['vertical_deviation_m'] == res['vertical_deviation_m']
