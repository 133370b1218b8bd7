"""Graph-level tests: the step experiment through real DDS topics, nodes in-process and as processes."""
import csv
import json
import math

import pytest

from autoflight_bringup.step_experiment import STEP_COLUMNS, run_step

pytestmark = pytest.mark.graph


def _read(path):
    with open(path, newline='') as f:
        return list(csv.DictReader(f))


@pytest.mark.slow
def test_roll_step_in_process_meets_bounds(tmp_path):
    """30 deg roll step at 90 kt, nodes spun in one process exchanging real messages."""
    res = run_step('roll', 30.0, 90.0, duration_s=25.0, nodes='single', out_dir=str(tmp_path))
    st, hold = res['step'], res['hold']
    assert st['rise_time_90_s'] <= 3.0
    assert st['overshoot_pct'] <= 5.0
    assert hold['max_abs_beta_deg'] <= 2.0
    assert hold['max_alt_dev_m'] <= 30.0
    assert hold['max_airspeed_dev_kt'] <= 4.0
    # and back to wings level
    assert abs(res['step_back']['final_value']) < 1.5
    rows = _read(tmp_path / 'timeseries.csv')
    assert set(STEP_COLUMNS) <= set(rows[0])
    t = [float(r['t_s']) for r in rows]
    assert all(b - a == pytest.approx(0.01, abs=1e-6) for a, b in zip(t, t[1:])), 'a sample was lost'
    assert all(math.isfinite(float(r['phi_deg'])) for r in rows)
    m = json.loads((tmp_path / 'metrics.json').read_text())
    assert m['step']['rise_time_90_s'] == pytest.approx(st['rise_time_90_s'])
    assert (tmp_path / 'plots' / 'step.png').stat().st_size > 10_000


@pytest.mark.slow
def test_nz_step_as_processes_meets_bounds(tmp_path):
    """+0.3 g normal load-factor step at 120 kt with one OS process per node."""
    res = run_step('nz', 0.3, 120.0, duration_s=4.0, nodes='processes', out_dir=str(tmp_path))
    st = res['step']
    assert st['rise_time_90_s'] <= 1.5
    assert st['overshoot_pct'] <= 10.0
    assert res['samples'] >= 0.95 * res['sim_time_s'] * 100


@pytest.mark.serial
@pytest.mark.slow
def test_lockstep_is_deterministic(tmp_path):
    """Two runs through the graph give identical trajectories (lockstep, no wall-clock effects)."""
    run_step('roll', 20.0, 100.0, duration_s=3.0, nodes='single', out_dir=str(tmp_path / 'a'))
    run_step('roll', 20.0, 100.0, duration_s=3.0, nodes='processes', out_dir=str(tmp_path / 'b'))
    ra, rb = _read(tmp_path / 'a' / 'timeseries.csv'), _read(tmp_path / 'b' / 'timeseries.csv')
    assert len(ra) == len(rb)
    for x, y in zip(ra, rb):
        assert x['phi_deg'] == y['phi_deg'] and x['alt_m'] == y['alt_m']
