"""The approach and takeoff plots (fly_plots.plot_takeoff_landing): a flight without runways
writes nothing new (a landing's and a takeoff's plots: tests/test_takeoff_landing.py)."""
from autoflight_bringup.fly_plots import plot_takeoff_landing


def test_a_flight_without_gear_or_landing_writes_nothing_new(tmp_path):
    rows = [{'t_s': 0.0, 'north_m': 0.0, 'east_m': 0.0, 'alt_m': 1000.0}]
    res = {'plan': 'x', 'wind': {'speed_kt': 0.0, 'from_deg': 0.0}}
    assert plot_takeoff_landing(rows, str(tmp_path / 'p'), res) == []
    assert plot_takeoff_landing(rows, str(tmp_path / 'p'), dict(res, landings=[], runways={})) == []
    assert plot_takeoff_landing([], str(tmp_path / 'p'), dict(
        res, landings=[{'touched_down': False}], runways={'landing': {}})) == []
    assert not (tmp_path / 'p').exists()
