"""Flying on the sensors and the navigation (``--sensors nominal|degraded``): the node graph and
the headless loop fly the same trajectory to the bit (seeded noise included), the bag holds
truth and estimate, the issue's bounds hold on the true position, and the sensor faults end in
the failsafes of docs/modes.md.  (The cores: src/sensors_node/test, src/navigation_node/test.)
"""
import json
import math
import os

import pytest

from autoflight_bringup.fly_experiment import run_fly

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
PLANS = os.path.join(ROOT, 'src', 'autoflight_bringup', 'plans')
SHORT = os.path.join(HERE, 'plans', 'short_turn_climb.yaml')
TRIANGLE = os.path.join(PLANS, 'triangle.yaml')


def _fly(out, nodes, **kw):
    """A flight and its rows at every stamp; its timeseries.csv at 100 Hz unless ``log_rate_hz``
    (a long flight whose checks read the metrics only: the CSV's writing is seconds)."""
    rows = []
    kw.setdefault('log_rate_hz', 100.0)
    res = run_fly(kw.pop('plan', SHORT), str(out), controller='ndi', nodes=nodes,
                  on_row=rows.append, plots=False, **kw)
    return res, rows


@pytest.mark.slow
@pytest.mark.graph
def test_graph_and_headless_fly_the_same_trajectory_on_the_navigation(tmp_path):
    """60 s of the short plan (a turn, a climb) in a 15 kt crosswind with nominal sensors: in
    one process through the graph (recording) and headless; every logged value identical."""
    kw = dict(wind_kt=15.0, wind_from_deg=270.0, max_sim_s=60.0, sensors='nominal',
              sensor_seed=3)
    rg, gr = _fly(tmp_path / 'graph', 'single', record=True, **kw)
    rh, hr = _fly(tmp_path / 'none', 'none', **kw)
    assert len(gr) == len(hr) == 6001
    assert (tmp_path / 'graph' / 'timeseries.csv').read_bytes() == \
        (tmp_path / 'none' / 'timeseries.csv').read_bytes()
    assert rg['navigation'] == rh['navigation']
    # the estimate is not the truth (the sensors are flown on), but close to it
    errs = [r['nav_pos_err_m'] for r in hr]
    assert all(math.isfinite(e) for e in errs) and max(errs) > 0.05 and max(errs) < 15.0
    # the bag has truth and estimate; report rebuilds the metrics from it
    from autoflight_bringup.fly_report import report
    rb = report(str(tmp_path / 'graph' / 'bag'), str(tmp_path / 'report'))
    assert rb['navigation']['position_error_m'] == rg['navigation']['position_error_m']
    assert rb['lateral_deviation_m'] == rg['lateral_deviation_m']
    info = json.loads((tmp_path / 'graph' / 'metrics.json').read_text())
    assert info['sensors'] == 'nominal' and info['sensor_seed'] == 3


@pytest.mark.slow
def test_another_sensor_seed_is_another_flight_and_ideal_is_todays(tmp_path):
    kw = dict(wind_kt=15.0, wind_from_deg=270.0, max_sim_s=20.0)
    a, ra = _fly(tmp_path / 'a', 'none', sensors='nominal', sensor_seed=1, **kw)
    b, rb = _fly(tmp_path / 'b', 'none', sensors='nominal', sensor_seed=2, **kw)
    assert ra[-1]['north_m'] != rb[-1]['north_m']
    i, ri = _fly(tmp_path / 'i', 'none', sensors='ideal', **kw)
    assert 'navigation' not in i
    assert all(math.isnan(r['nav_pos_err_m']) for r in ri)
    assert all(r['dev_lat_true_m'] == r['dev_lat_m'] for r in ri)


@pytest.mark.slow
def test_triangle_bounds_on_the_true_position_with_nominal_sensors(tmp_path):
    """The issue's bounds (deviations of the true position): triangle NDI max |dy| <= 10 m,
    RMS <= 2 m, max |dz| <= 5 m; the wind estimate within 1.5 m/s RMS of the true wind after
    60 s of flight with turns (10 kt from 270 deg)."""
    res, rows = _fly(tmp_path / 't', 'none', plan=TRIANGLE, sensors='nominal', wind_kt=10.0,
                     wind_from_deg=270.0, log_rate_hz=20.0)
    assert res['completed'], res.get('failure')
    nav = res['navigation']
    lat, ver = nav['truth']['lateral_deviation_m'], nav['truth']['vertical_deviation_m']
    assert lat['max_abs'] <= 10.0 and lat['rms'] <= 2.0 and ver['max_abs'] <= 5.0, (lat, ver)
    assert nav['wind_error_mps']['rms_after_60s'] <= 1.5, nav['wind_error_mps']
    assert res['mode_history'][-1]['mode'] == 'waypoint_nav'


@pytest.mark.slow
def test_gnss_outage_in_a_turn_dead_reckons_and_recovers(tmp_path):
    """A 60 s GNSS outage from the start of the triangle's first turn (15 kt from 250 deg): the
    flight completes, dead_reckoning and the recovery are in mode_history, the position error
    at the end of the outage is reported and bounded by the dead reckoning.  (The turn's start
    from a probe on the ideal sensors; the flight stops 30 s after the outage's end.)"""
    probe, _ = _fly(tmp_path / 'probe', 'none', plan=TRIANGLE, sensors='ideal',
                    wind_kt=15.0, wind_from_deg=250.0, max_sim_s=200.0, log_rate_hz=20.0)
    t_arc = next(s['t_start_s'] for s in probe['segments'] if s['kind'] == 'arc')
    res, rows = _fly(tmp_path / 'o', 'none', plan=TRIANGLE, sensors='nominal', wind_kt=15.0,
                     wind_from_deg=250.0, inject=[f'gnss_loss@{t_arc:g}+60'],
                     max_sim_s=t_arc + 90.0, log_rate_hz=20.0)
    assert res['failure'] is None, res.get('failure')
    modes = [(m['mode'], m['t_s']) for m in res['mode_history']]
    dr = [t for m, t in modes if m == 'dead_reckoning']
    assert dr and t_arc - 0.01 <= dr[0] <= t_arc + 1.0, modes
    back = [t for m, t in modes if m == 'waypoint_nav' and t > dr[0]]
    assert back and t_arc + 60.0 <= back[0] <= t_arc + 65.0, modes
    outs = res['navigation']['gnss_outages']
    assert outs and abs(outs[0]['t_start_s'] - t_arc) < 1.0
    assert outs[0]['position_error_at_end_m'] < 150.0, outs
    assert res['navigation']['truth']['lateral_deviation_m']['max_abs'] < 300.0


@pytest.mark.slow
def test_frozen_pitot_flies_on_gnss_and_wind_airspeed(tmp_path):
    res, rows = _fly(tmp_path / 'p', 'none', plan=SHORT, sensors='nominal', wind_kt=15.0,
                     wind_from_deg=250.0, max_sim_s=120.0, inject=['pitot_freeze@20'])
    assert res['failure'] is None
    src = [r['airspeed_source'] for r in rows if r['t_s'] > 60.0]
    assert src and all(s == 1.0 for s in src), 'airspeed from GNSS and wind after the freeze'
    cas = [r['airspeed_kt'] for r in rows if r['t_s'] > 30.0]
    assert min(cas) > 80.0 and max(cas) < 100.0, (min(cas), max(cas))


def test_sensor_faults_need_the_sensor_models(tmp_path):
    with pytest.raises(ValueError, match='needs sensors_node in the graph'):
        run_fly(SHORT, str(tmp_path / 'x'), nodes='none', inject=['gnss_loss@10+5'],
                max_sim_s=5.0)
    with pytest.raises(ValueError, match='--sensors must be one of'):
        run_fly(SHORT, str(tmp_path / 'y'), nodes='none', sensors='perfect', max_sim_s=5.0)


def test_every_bad_inject_at_once(tmp_path):
    from autoflight_bringup.run_inputs import InjectError
    with pytest.raises(InjectError) as e:
        run_fly(SHORT, str(tmp_path / 'z'), nodes='none', sensors='nominal', max_sim_s=5.0,
                inject=['gyro_bias@10', 'gnss_loss:3@5', 'gnss_loss@1+2'])
    assert len(e.value.problems) == 2
    assert 'gyro_bias needs a VALUE' in e.value.problems[0]
    assert 'gnss_loss takes no VALUE' in e.value.problems[1]
    assert not (tmp_path / 'z').exists()
