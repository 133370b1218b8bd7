"""Automatic takeoff and landing (issue 18) on the DA42 plant: the bounds, a go-around on an
unstable approach, and the graph bit-identical to the headless loop with the module in it.

The flights are headless (``--nodes none``: the same per-step code as the graph, proven
bit-identical by ``test_takeoff_graph_equals_headless``); the runway is the synthetic runway 08
of ``plans/circuit.yaml`` (tests/plans/landing_08.yaml, takeoff_08.yaml).
"""
import json
import os

import pytest

from autoflight_bringup.fly_experiment import run_fly
from traj_gen_node.plan import load_plan

HERE = os.path.dirname(os.path.abspath(__file__))
LANDING = os.path.join(HERE, 'plans', 'landing_08.yaml')
TAKEOFF = os.path.join(HERE, 'plans', 'takeoff_08.yaml')
CIRCUIT = os.path.join(os.path.dirname(HERE), 'src', 'autoflight_bringup', 'plans', 'circuit.yaml')
CROSSWIND = dict(wind_kt=15.0, wind_from_deg=350.0, turbulence='light', seed=7)   # from the left


def _fly(tmp_path, plan, name, **kw):
    return run_fly(plan, str(tmp_path / name), nodes='none', plots=False, **kw)


def _landing(res):
    assert res['failure'] is None, res['failure']
    (ld,) = res['landings']
    return ld


def test_calm_landing_within_the_bounds(tmp_path):
    res = run_fly(LANDING, str(tmp_path / 'calm'), nodes='none')      # (with its plots)
    plots = tmp_path / 'calm' / 'plots'
    assert 'plot_error' not in res
    for name in ('approach_side.png', 'approach_top.png', 'path.png'):
        assert (plots / name).stat().st_size > 10_000, name
    assert not (plots / 'takeoff.png').exists()
    ld = _landing(res)
    aim = load_plan(LANDING).landing.touchdown_m
    modes = [h['mode'] for h in res['mode_history']]
    assert modes == ['waypoint_nav', 'approach', 'flare', 'rollout', 'stopped'], modes
    assert res['completed'] and ld['touched_down'] and not ld['go_around']
    assert abs(ld['touchdown_along_m'] - aim) <= 60.0
    assert abs(ld['touchdown_centreline_m']) <= 1.5
    assert 0.0 < ld['touchdown_sink_mps'] <= 0.6
    assert abs(ld['touchdown_bank_deg']) <= 3.0
    assert abs(ld['touchdown_heading_rel_deg']) <= 3.0
    assert ld['stopped'] and ld['stopped_on_runway']
    assert ld['rollout_max_abs_centreline_m'] <= 2.0


def test_crosswind_landing_within_the_bounds(tmp_path):
    """15 kt direct crosswind from the left with light turbulence: the decrab in the flare."""
    ld = _landing(_fly(tmp_path, LANDING, 'xwind', **CROSSWIND))
    aim = load_plan(LANDING).landing.touchdown_m
    assert ld['touched_down'] and not ld['go_around']
    assert abs(ld['touchdown_along_m'] - aim) <= 100.0
    assert abs(ld['touchdown_centreline_m']) <= 3.0
    assert 0.0 < ld['touchdown_sink_mps'] <= 1.0
    assert abs(ld['touchdown_bank_deg']) <= 5.0
    assert abs(ld['touchdown_heading_rel_deg']) <= 5.0
    assert ld['stopped'] and ld['stopped_on_runway']


@pytest.mark.parametrize('wind', [{}, CROSSWIND], ids=['calm', 'crosswind'])
def test_takeoff_within_the_bounds(tmp_path, wind):
    res = run_fly(TAKEOFF, str(tmp_path / 'to'), nodes='none', plots=not wind, max_sim_s=45.0,
                  **wind)
    if not wind:
        assert (tmp_path / 'to' / 'plots' / 'takeoff.png').stat().st_size > 10_000
    assert res['failure'] is None, res['failure']
    (to,) = res['takeoffs']
    modes = [h['mode'] for h in res['mode_history']]
    assert modes == ['takeoff_roll', 'rotate', 'climb_out', 'waypoint_nav'], modes
    assert to['lifted_off']
    assert abs(to['liftoff_cas_kt'] - 70.0) <= 3.0                 # Vr of takeoff_08
    assert to['max_abs_centreline_dev_ground_m'] <= (3.0 if wind else 2.0)
    assert 200.0 < to['ground_roll_m'] < 500.0


def test_the_stamp_that_leaves_the_climb_out_flies_the_climb_out(tmp_path):
    """The hand-over stamp (the module in the route, system automation one stamp behind, still
    in climb_out) is flown on the climb-out's trajectory: a plan with a landing gave there the
    landing runway's profile for one stamp, 120 m below (the circuit's max |dz| was 120 m)."""
    rows = []
    res = run_fly(CIRCUIT, str(tmp_path / 'c'), nodes='none', plots=False, max_sim_s=50.0,
                  on_row=rows.append)
    modes = [h['mode'] for h in res['mode_history']]
    assert modes == ['takeoff_roll', 'rotate', 'climb_out', 'waypoint_nav'], modes
    last = [r for r in rows if r['mode'] == 'climb_out'][-1]
    assert last['segment_kind'] == 'climb' and abs(last['dev_vert_m']) < 1.0, last
    assert res['vertical_deviation_m']['max_abs'] < 10.0


def test_an_unstable_approach_goes_around(tmp_path):
    """A 30 kt tailwind (beyond the 10 kt limit) below the decision height: a go-around
    climbing out on the runway heading, then the route; no touchdown."""
    res = _fly(tmp_path, LANDING, 'tail', wind_kt=30.0, wind_from_deg=260.0, max_sim_s=130.0)
    modes = [h['mode'] for h in res['mode_history']]
    assert 'go_around' in modes and 'rollout' not in modes and 'flare' not in modes, modes
    ga = next(h for h in res['mode_history'] if h['mode'] == 'go_around')
    assert 'decision height' in ga['reason']
    assert modes[modes.index('go_around') + 1] == 'waypoint_nav'
    ld = res['landings'][0]
    assert ld['go_around'] and not ld['touched_down']
    assert 0.0 < ld['go_around_height_m'] <= 61.0                  # at the decision height


def test_a_commanded_go_around_in_the_approach(tmp_path):
    """The plan's event (an operator's request in sim time) in the approach: the go-around."""
    plan = tmp_path / 'ga.yaml'
    plan.write_text(open(LANDING).read().replace(
        'waypoints:', 'events:\n  - {t_s: 150, mode: go_around}\nwaypoints:'))
    res = _fly(tmp_path, str(plan), 'ga', max_sim_s=165.0)
    h = [(round(x['t_s'], 2), x['mode']) for x in res['mode_history']]
    assert [m for _, m in h] == ['waypoint_nav', 'approach', 'go_around', 'waypoint_nav'], h
    assert h[2][0] == 150.0 and 'plan event' in res['mode_history'][2]['reason']
    assert res['landings'][0]['go_around'] and not res['landings'][0]['touched_down']


def test_a_bad_runway_block_is_refused_naming_every_field(tmp_path):
    bad = tmp_path / 'bad.yaml'
    text = open(LANDING).read().replace('glide_path_deg: 3', 'glide_path_deg: 7').replace(
        'length_m: 1500', 'length_m: 400')
    bad.write_text(text)
    with pytest.raises(ValueError) as e:
        run_fly(str(bad), str(tmp_path / 'out'), nodes='none')
    msg = str(e.value)
    assert 'landing.glide_path_deg' in msg and 'landing.runway.length_m' in msg
    assert not (tmp_path / 'out').exists()


@pytest.mark.slow
@pytest.mark.graph
def test_takeoff_graph_equals_headless(tmp_path):
    """The default `fly` (node processes, recording the bag) with takeoff_landing_node in the
    graph flies the headless loop's takeoff bit for bit, and the bag holds every stamp."""
    kw = dict(max_sim_s=22.0, log_rate_hz=100.0, wind_kt=10.0, wind_from_deg=20.0)
    rg = run_fly(TAKEOFF, str(tmp_path / 'graph'), nodes='processes', plots=False, **kw)
    rh = run_fly(TAKEOFF, str(tmp_path / 'none'), nodes='none', plots=False, **kw)
    assert [h['mode'] for h in rg['mode_history']] == ['takeoff_roll', 'rotate', 'climb_out']
    assert (tmp_path / 'graph' / 'timeseries.csv').read_bytes() == \
        (tmp_path / 'none' / 'timeseries.csv').read_bytes()
    assert rg['takeoffs'] == rh['takeoffs']
    from autoflight_bringup import fly_report
    rep = fly_report.report(str(tmp_path / 'graph' / 'bag'), str(tmp_path / 'report'))
    with open(tmp_path / 'graph' / 'metrics.json') as f:
        live = json.load(f)
    assert rep['takeoffs'] == live['takeoffs']
    assert (tmp_path / 'report' / 'timeseries.csv').read_bytes() == \
        (tmp_path / 'graph' / 'timeseries.csv').read_bytes()
