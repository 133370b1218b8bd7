"""The approach and takeoff plots of a flight with a landing (fly_plots.plot_takeoff_landing):
one headless landing_08 flight writes plots/approach_side.png and approach_top.png (and no
takeoff.png); a flight without runways writes nothing new."""
import os

import pytest

from autoflight_bringup.fly_plots import plot_takeoff_landing

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
LANDING = os.path.join(ROOT, 'tests', 'plans', 'landing_08.yaml')


@pytest.mark.slow
def test_a_landing_flight_writes_the_approach_plots(tmp_path):
    from autoflight_bringup.fly_experiment import run_fly
    res = run_fly(LANDING, str(tmp_path / 'l'), nodes='none')
    assert res['landings'] and res['landings'][0]['touched_down']
    assert 'plot_error' not in res
    plots = tmp_path / 'l' / 'plots'
    for name in ('approach_side.png', 'approach_top.png', 'path.png'):
        assert (plots / name).stat().st_size > 10_000, name
    assert not (plots / 'takeoff.png').exists()


def test_a_flight_without_gear_or_landing_writes_nothing_new(tmp_path):
    rows = [{'t_s': 0.0, 'north_m': 0.0, 'east_m': 0.0, 'alt_m': 1000.0}]
    res = {'plan': 'x', 'wind': {'speed_kt': 0.0, 'from_deg': 0.0}}
    assert plot_takeoff_landing(rows, str(tmp_path / 'p'), res) == []
    assert plot_takeoff_landing(rows, str(tmp_path / 'p'), dict(res, landings=[], runways={})) == []
    assert plot_takeoff_landing([], str(tmp_path / 'p'), dict(
        res, landings=[{'touched_down': False}], runways={'landing': {}})) == []
    assert not (tmp_path / 'p').exists()
