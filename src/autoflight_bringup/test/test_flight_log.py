"""The flight log of `autoflight fly` (flight_log.py), the report's sample rate (fly_report.py)
and the ack gates (ack_gate.py), without a graph."""
import math

import numpy as np
import pytest

from autoflight_bringup import config
from autoflight_bringup.ack_gate import AckGate
from autoflight_bringup.flight_log import FailureLimits, FlightLog
from autoflight_bringup.fly_report import grid_rate_hz
from autoflight_common.state import ActuatorCommand, AircraftState, AirData, TrajectoryData


def _sample(alt_m=1000.0, cas_mps=50.0, dy=0.0, complete=False):
    """A data-model sample of level flight north (the headless loop's kind)."""
    s = AircraftState(0.0, np.array([0.0, 0.0, -alt_m]), np.array([50.0, 0.0, 0.0]),
                      np.array([1.0, 0.0, 0.0, 0.0]), np.zeros(3), np.array([0.0, 0.0, -9.80665]))
    air = AirData(0.0, 50.0, cas_mps, 0.05, 0.0, 1500.0, 90000.0, 1.1, 280.0)
    td = TrajectoryData.nan(0.0)
    td.dy, td.complete = dy, complete
    return {'state': s, 'air': air, 'traj': td, 'act': ActuatorCommand(), 'wind_ned': (0.0, 0.0),
            'traj_active': True}


def _fly(log, n, period_ns, **kw):
    for k in range(n):
        log.on_data(k * period_ns, _sample(**kw))
    return log


def test_the_log_rate_decimates_the_plants_grid():
    assert config.plant_rate_hz() == 100.0            # the plant's declared default
    log = _fly(FlightLog(20.0), 100, 10_000_000)
    assert log.rate_hz == 100.0 and log.every == 5
    assert len(log.full['t_s']) == 100 and len(log.rows) == 20
    assert [r['t_s'] for r in log.rows[:3]] == pytest.approx([0.0, 0.05, 0.1])
    # a plant at 200 Hz (the run's rate_hz): a row every 10 of its 5 ms stamps
    log = _fly(FlightLog(20.0, rate_hz=200.0), 200, 5_000_000)
    assert log.every == 10 and len(log.rows) == 20
    assert [r['t_s'] for r in log.rows[:3]] == pytest.approx([0.0, 0.05, 0.1])


def test_the_failure_limits_end_the_flight():
    log = _fly(FlightLog(20.0), 3, 10_000_000, cas_mps=20.0)
    assert log.ended and len(log.full['t_s']) == 1
    assert log.failure == 't=0.00 s: airspeed 38.9 kt below 45 kt (stall)'
    log = _fly(FlightLog(20.0, limits=FailureLimits(min_airspeed_kt=30.0)), 3, 10_000_000,
               cas_mps=20.0)
    assert log.failure is None and not log.ended
    assert FlightLog(20.0).limits == FailureLimits(45.0, None, 2000.0, 0.0, 30.0)
    assert FlightLog(20.0).limits.floor_alt_m == 30.0
    log = _fly(FlightLog(20.0), 2, 10_000_000, alt_m=20.0)
    assert log.failure == ('t=0.00 s: altitude 20 m (ground: below 30 m, 30 m above the ground '
                           'elevation 0 m)')
    # the plan's ground elevation: 30 m MSL is 50 m above a ground at -20 m, 500 m is on the
    # ground at 500 m
    low = FailureLimits(ground_alt_m=-20.0)
    assert _fly(FlightLog(20.0, limits=low), 2, 10_000_000, alt_m=30.0).failure is None
    log = _fly(FlightLog(20.0, limits=FailureLimits(ground_alt_m=500.0)), 2, 10_000_000,
               alt_m=510.0)
    assert log.ended and 'ground: below 530 m' in log.failure
    log = _fly(FlightLog(20.0, limits=FailureLimits(min_alt_m=100.0)), 2, 10_000_000, alt_m=50.0)
    assert log.failure == 't=0.00 s: altitude 50 m (ground: below 100 m, 100 m MSL)'
    log = _fly(FlightLog(20.0), 2, 10_000_000, dy=-2500.0)
    assert log.failure == 't=0.00 s: lateral deviation -2500 m'
    log = _fly(FlightLog(20.0), 2, 10_000_000, alt_m=math.nan)
    assert log.failure == 't=0.00 s: the flown state is not finite'


def test_the_report_takes_the_rate_of_the_bags_stamps():
    assert grid_rate_hz([0, 10_000_000, 20_000_000, 40_000_000]) == 100.0
    assert grid_rate_hz([0, 20_000_000, 40_000_000]) == 50.0
    assert grid_rate_hz([5]) is None and grid_rate_hz([]) is None


def test_the_ack_gates():
    from autoflight_bringup.graph import EventGate
    from autoflight_bringup.recorder_node import StampGate

    class Woken:
        n = 0

        def wake(self):
            self.n += 1
    spinner = Woken()
    kills, restarts = [('traj_ctrl_node', 2.0, 3.0)], []
    g = EventGate(kills, restarts, spinner)
    assert isinstance(g, AckGate) and issubclass(StampGate, AckGate)
    assert g.ready(1_990_000_000, []) and spinner.n == 0
    assert not g.ready(2_000_000_000, []) and spinner.n == 1      # held for its event
    kills.pop(0)
    restarts.append((3.0, 'traj_ctrl_node'))
    assert g.ready(2_000_000_000, []) and not g.ready(3_000_000_000, [])
    restarts.pop(0)
    assert g.ready(3_000_000_000, [])
    assert g.bind(lambda: None) is None
    assert not isinstance(lambda st, topics: True, AckGate)


def test_real_time_rows_before_the_first_mode_are_not_judged():
    """--clock realtime: the mode comes with the newest outputs a few stamps in; the rows before
    it (an aircraft on the runway) are not judged, for up to mode_wait_s."""
    from autoflight_bringup.flight_log import REALTIME_MODE_WAIT_S
    from autoflight_common.modes import ModeCommand
    log = _fly(FlightLog(20.0, mode_wait_s=REALTIME_MODE_WAIT_S), 50, 10_000_000, cas_mps=0.0)
    assert log.failure is None and not log.ended
    # the mode known: judged (here a stall: not a ground mode)
    s = _sample(cas_mps=0.0)
    s['mode'] = ModeCommand('waypoint_nav')
    log.on_data(50 * 10_000_000, s)
    assert log.failure == 't=0.50 s: airspeed 0.0 kt below 45 kt (stall)'
    # no mode ever: judged after mode_wait_s
    log = _fly(FlightLog(20.0, mode_wait_s=0.3), 50, 10_000_000, cas_mps=0.0)
    assert log.failure == 't=0.30 s: airspeed 0.0 kt below 45 kt (stall)'
