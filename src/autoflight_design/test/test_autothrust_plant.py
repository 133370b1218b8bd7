"""Autothrust on the real nonlinear plant, with the inner loop holding wings level and 1 g."""
import math
import os

import numpy as np
import pytest

pytest.importorskip('plant_sim_node.linearize')

from autoflight_common import isa
from autoflight_common.units import KT_TO_MPS
from autopilot_node.autothrust import Autothrust
from autoflight_design.autothrust import design_from_linear, speed_dynamics

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', '..'))
ALT = 1000.0


@pytest.fixture(scope='module')
def setup():
    from autoflight_design import inner_loop as D
    from plant_sim_node.aircraft import load_aircraft
    from plant_sim_node.linearize import linearize
    from plant_sim_node.trim import trim_level
    params = load_aircraft(os.path.join(ROOT, 'src/autoflight_bringup/config/da42.yaml'))
    sched = D.design_schedule(params, D.DEFAULT_SPEEDS_KT, ALT)
    tas = isa.tas_from_cas(90 * KT_TO_MPS, ALT)
    A, B, C, _ = linearize(params, trim_level(params, tas, ALT)).longitudinal()
    return params, sched, (A, B, C), tas / (90 * KT_TO_MPS)


def _fly(params, sched, gains, cas_kt, cas_cmd_fn, T, dt=0.01):
    from inner_loop_node.control import InnerLoop, InnerLoopLimits
    from plant_sim_node.dynamics import Plant
    from plant_sim_node.trim import trim_level
    tp = trim_level(params, isa.tas_from_cas(cas_kt * KT_TO_MPS, ALT), ALT)
    pl = Plant(params, dt=dt)
    pl.reset(tp, pos_ned=(0.0, 0.0, -ALT))
    il = InnerLoop(sched, dt=dt, limits=InnerLoopLimits.from_aircraft(params))
    il.reset(tp.command, pl.state, pl.air_data)
    at = Autothrust(*gains, rate_limit_ps=params.throttle_rate_max_ps)
    at.reset(tp.throttle)
    out = []
    for k in range(int(round(T / dt))):
        t = k * dt
        s, a = pl.state, pl.air_data
        th = at.step(cas_cmd_fn(t), a.cas_mps, dt)
        pl.step(il.step(0.0, math.cos(s.theta), s, a, th))
        out.append((t, a.cas_mps, th))
    return np.array(out)


def test_speed_model_from_linearization(setup):
    _, _, (A, B, C), _ = setup
    a, b = speed_dynamics(A, B, C)
    assert abs(a) < 0.1          # near the minimum-drag speed the speed is almost neutral
    assert b > 0.5               # m/s^2 per unit of lever


def test_speed_step_on_plant(setup):
    params, sched, (A, B, C), tpc = setup
    gains = design_from_linear(A, B, C, omega=0.3, zeta=0.9, tas_per_cas=tpc)
    v0 = isa.cas_from_tas(isa.tas_from_cas(90 * KT_TO_MPS, ALT), ALT)
    dv = 5.0 * KT_TO_MPS
    r = _fly(params, sched, gains, 90.0, lambda t: v0 + (dv if t >= 1.0 else 0.0), 40.0)
    t, v, th = r.T
    frac = (v - v0) / dv
    t90 = t[np.argmax(frac >= 0.9)] - 1.0
    os_ = frac.max() - 1.0
    print(f'autothrust +5 kt at 90 kt: t90 {t90:.1f} s, overshoot {100 * os_:.1f} %, '
          f'final error {(v[-1] - v0 - dv) / KT_TO_MPS:.2f} kt')
    assert t90 < 15.0
    assert os_ < 0.05
    assert abs(v[-1] - v0 - dv) < 0.1 * dv
    assert th.max() <= 1.0 and th.min() >= 0.0


def test_anti_windup_on_plant(setup):
    # unreachable 200 kt for 40 s (full throttle), then back to 100 kt: no big undershoot
    params, sched, (A, B, C), tpc = setup
    gains = design_from_linear(A, B, C, omega=0.3, zeta=0.9, tas_per_cas=tpc)
    target = 100 * KT_TO_MPS
    r = _fly(params, sched, gains, 90.0, lambda t: 200 * KT_TO_MPS if t < 40.0 else target, 90.0)
    t, v, th = r.T
    assert np.all(th[(t > 5.0) & (t < 40.0)] == 1.0)
    peak = v[t < 45.0].max()
    after = t > 40.0
    # the lever leaves full throttle within a few seconds of the new command
    assert th[after][np.searchsorted(t[after], 43.0)] < 1.0
    # undershoot below the final command small compared with the excursion
    assert v[after].min() > target - 0.25 * (peak - target)
    assert abs(v[-1] - target) < 1.0
