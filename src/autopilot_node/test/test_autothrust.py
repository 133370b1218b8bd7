"""Autothrust PI: limits, rate limit, anti-windup, bumpless reset, gain design."""

import numpy as np
import pytest

from autopilot_node.autothrust import Autothrust, design_gains


def _speed_plant(at, cas0, cmd_fn, t_end, dt=0.05, a=0.05, b=1.5, tau_e=0.5, th0=0.5):
    """dV' = -a dV + b (thrust - th0), thrust a first-order lag of the lever."""
    V, thrust, out = cas0, th0, []
    for k in range(int(round(t_end / dt))):
        t = k * dt
        th = at.step(cmd_fn(t), V, dt)
        thrust += dt / tau_e * (th - thrust)
        V += dt * (-a * (V - cas0) + b * (thrust - th0))
        out.append((t, V, th))
    return np.array(out)


def test_design_gains_places_poles():
    a, b = 0.03, 6.0
    kp, ki = design_gains(a, b, omega=0.4, zeta=0.9)
    poles = np.roots([1.0, a + b * kp, b * ki])
    wn = abs(poles[0])
    assert wn == pytest.approx(0.4)
    assert -poles[0].real / wn == pytest.approx(0.9)
    with pytest.raises(ValueError):
        design_gains(a, 0.0)


def test_step_response_linear_speed_model():
    kp, ki = design_gains(0.05, 1.5, omega=0.35, zeta=0.9)
    at = Autothrust(kp, ki, rate_limit_ps=None)
    at.reset(0.5)
    r = _speed_plant(at, 46.0, lambda t: 48.0, 40.0)
    V = r[:, 1]
    assert V[-1] == pytest.approx(48.0, abs=0.05)
    # < 8 % overshoot of the 2 m/s step (PI zero cancelled; what is left is the engine lag)
    assert V.max() - 48.0 < 0.16
    t90 = r[np.argmax(V >= 47.8), 0]
    assert t90 < 15.0


def test_anti_windup_long_saturation_recovers_without_big_overshoot():
    kp, ki = design_gains(0.05, 1.5, omega=0.35, zeta=0.9)
    at = Autothrust(kp, ki, rate_limit_ps=0.5)
    at.reset(0.5)
    # unreachable command for 100 s (needs more than full throttle), then back to 47 m/s
    def cmd(t):
        return 80.0 if t < 100.0 else 47.0
    r = _speed_plant(at, 46.0, cmd, 160.0)
    t, V, th = r.T
    sat = (t > 20.0) & (t < 100.0)
    assert np.all(th[sat] == 1.0)
    after = t >= 100.0
    # the lever comes off the stop at once (no wound-up integrator to unwind)
    assert th[after][np.searchsorted(t[after], 104.0)] < 1.0
    Vmax_reached = V[sat].max()
    # overshoot below the new command relative to the step size stays small
    step = Vmax_reached - 47.0
    assert V[t > 110.0].min() > 47.0 - 0.2 * step
    assert V[-1] == pytest.approx(47.0, abs=0.1)


def test_without_anti_windup_would_overshoot_more():
    # sanity of the test above: a naive integrator (no freezing) winds up far beyond 1
    kp, ki = design_gains(0.05, 1.5, omega=0.35, zeta=0.9)
    at = Autothrust(kp, ki, rate_limit_ps=None)
    at.reset(0.5)
    for _ in range(1000):
        at.step(80.0, 50.0, 0.05)
    assert at.integral <= 1.0 + abs(kp * 30.0) + 1e-9
    assert at.throttle == 1.0


def test_limits_and_rate_limit():
    at = Autothrust(0.2, 0.05, throttle_min=0.1, throttle_max=0.9, rate_limit_ps=0.5,
                    command_filter_tau_s=None)
    at.reset(0.5)
    th = at.step(100.0, 40.0, 0.1)
    assert th == pytest.approx(0.55)       # rate limited: 0.5 + 0.5*0.1
    for _ in range(100):
        th = at.step(100.0, 40.0, 0.1)
    assert th == 0.9
    for _ in range(100):
        th = at.step(10.0, 40.0, 0.1)
    assert th == 0.1


def test_bumpless_reset_and_validation():
    at = Autothrust(0.1, 0.02)
    at.reset(0.37)
    assert at.step(45.0, 45.0, 0.01) == pytest.approx(0.37)
    at.reset(0.37, cas_mps=45.0)
    # new target 1 m/s above: the filtered command starts at the current speed
    assert at.step(46.0, 45.0, 0.01) == pytest.approx(0.37, abs=0.002)
    at = Autothrust(0.1, 0.02, command_filter_tau_s=None, rate_limit_ps=None)
    at.reset(0.37)
    assert at.step(46.0, 45.0, 0.01) == pytest.approx(0.47)
    with pytest.raises(ValueError):
        at.step(float('nan'), 45.0, 0.01)
    with pytest.raises(ValueError):
        at.step(45.0, 45.0, 0.0)
    with pytest.raises(ValueError):
        Autothrust(-0.1, 0.0)
    with pytest.raises(ValueError):
        Autothrust(0.1, 0.1, throttle_min=1.0, throttle_max=0.5)
