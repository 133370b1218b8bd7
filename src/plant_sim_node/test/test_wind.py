"""Tests of plant_sim_node.wind (steady wind, shear, Dryden turbulence)."""
import math
import time

import numpy as np
import pytest
from scipy.integrate import quad

from autoflight_common.units import FT_TO_M, KT_TO_MPS
from scipy.linalg import solve_continuous_lyapunov

from plant_sim_node.wind import (TURBULENCE_LEVELS, WindModel, discretize, dryden_discrete,
                                 dryden_state_space, sigma_p, turbulence_parameters)

B_SPAN = 13.42
V = 46.0
H = 1000.0


def run(wm, n, dt, h=H, v=V):
    g = np.empty((n, 3))
    r = np.empty((n, 3))
    for i in range(n):
        _, gb, gr = wm.sample(i * dt, h, v)
        g[i] = gb
        r[i] = gr
    return g, r


# ----------------------------------------------------------------------------- steady wind
def test_levels_tuple():
    assert TURBULENCE_LEVELS == ('none', 'light', 'moderate', 'severe')


@pytest.mark.parametrize('from_deg, expected', [
    (180.0, (10.0, 0.0)),    # from the south: blows toward north
    (0.0, (-10.0, 0.0)),     # from the north: blows toward south
    (270.0, (0.0, 10.0)),    # from the west: blows toward east
    (90.0, (0.0, -10.0)),    # from the east: blows toward west
])
def test_steady_wind_direction_and_sign(from_deg, expected):
    wm = WindModel(speed_mps=10.0, from_rad=math.radians(from_deg))
    w, g, r = wm.sample(0.0, 500.0, 50.0)
    np.testing.assert_allclose(w, [expected[0], expected[1], 0.0], atol=1e-12)
    assert np.all(g == 0.0) and np.all(r == 0.0)


def test_none_gives_zero_gusts_always():
    wm = WindModel(speed_mps=5.0, from_rad=1.0, turbulence='none', seed=3)
    for i in range(1000):
        w, g, r = wm.sample(i * 0.01, 10.0 + i, 30.0 + 0.01 * i)
        assert np.all(g == 0.0) and np.all(r == 0.0)
        np.testing.assert_allclose(np.linalg.norm(w), 5.0)


def test_returned_arrays_cannot_corrupt_model():
    wm = WindModel(speed_mps=5.0, turbulence='none')
    w, g, _ = wm.sample(0.0, 100.0, 40.0)
    with pytest.raises(ValueError):
        g += 1.0
    with pytest.raises(ValueError):
        w[0] = 3.0


def test_shear_off_by_default_and_profiles():
    wm = WindModel(speed_mps=10.0, from_rad=math.pi)
    np.testing.assert_allclose(wm.sample(0.0, 5.0, 30.0)[0], [10.0, 0.0, 0.0], atol=1e-12)
    for kind in ('log', 'power'):
        wm = WindModel(speed_mps=10.0, from_rad=math.pi, shear=kind, ground_alt_m=100.0)
        heights = (1.0, 10.0, 100.0, 300.0, 900.0)
        speeds = [wm.sample(i, 100.0 + h, 30.0)[0][0] for i, h in enumerate(heights)]
        assert all(a < b for a, b in zip(speeds[:4], speeds[1:4]))   # increasing with height
        assert speeds[0] > 0.0 and speeds[2] < 10.0
        np.testing.assert_allclose(speeds[3:], [10.0, 10.0])
    # MIL-F-8785C log form referred to 20 ft: W(h)/W(20 ft) = ln(h/z0)/ln(20/z0)
    wm = WindModel(speed_mps=10.0, from_rad=math.pi, shear='log', shear_top_m=20 * FT_TO_M)
    z0 = 0.15 * FT_TO_M
    h = 2.0
    expected = 10.0 * math.log(h / z0) / math.log(20 * FT_TO_M / z0)
    assert wm.sample(0.0, h, 30.0)[0][0] == pytest.approx(expected)


# ----------------------------------------------------------------------------- parameters
def test_parameters_low_altitude():
    h_ft = 300.0
    su, sv, sw, lu, lv, lw = turbulence_parameters(h_ft * FT_TO_M, 'moderate')
    k = 0.177 + 0.000823 * h_ft
    assert sw == pytest.approx(0.1 * 30.0 * KT_TO_MPS)
    assert su == pytest.approx(sw / k ** 0.4) and sv == pytest.approx(su)
    assert lw == pytest.approx(h_ft * FT_TO_M)
    assert lu == pytest.approx(h_ft / k ** 1.2 * FT_TO_M) and lv == pytest.approx(lu)
    assert turbulence_parameters(10.0, 'light')[2] == pytest.approx(15 * 0.1 * KT_TO_MPS)
    assert turbulence_parameters(10.0, 'severe')[2] == pytest.approx(45 * 0.1 * KT_TO_MPS)


def test_parameters_high_altitude_table():
    # light 1e-2 / moderate 1e-3 / severe 1e-5 at 7500 ft: 6.7 / 10.1 / 23.6 ft/s
    for level, s_fps in (('light', 6.7), ('moderate', 10.1), ('severe', 23.6)):
        su, sv, sw, lu, lv, lw = turbulence_parameters(7500.0 * FT_TO_M, level)
        assert su == sv == sw == pytest.approx(s_fps * FT_TO_M)
        assert lu == lv == lw == pytest.approx(1750.0 * FT_TO_M)
    # 1000 m = 3280.8 ft lies between the 1750 ft and 3750 ft columns
    s = turbulence_parameters(1000.0, 'light')[0]
    assert s == pytest.approx((6.9 + 0.5 * (1000.0 / FT_TO_M - 1750.0) / 2000.0) * FT_TO_M)


def test_parameters_continuous_through_transition():
    for level in ('light', 'moderate', 'severe'):
        hs = np.linspace(900.0, 2100.0, 1201) * FT_TO_M
        p = np.array([turbulence_parameters(h, level) for h in hs])
        assert np.max(np.abs(np.diff(p, axis=0))) < 0.02 * np.max(np.abs(p))
        mid = turbulence_parameters(1500.0 * FT_TO_M, level)
        lo = turbulence_parameters(1000.0 * FT_TO_M, level)
        hi = turbulence_parameters(2000.0 * FT_TO_M, level)
        np.testing.assert_allclose(mid, 0.5 * (np.array(lo) + np.array(hi)))


# ----------------------------------------------------------------------------- discretisation
def test_discretize_first_order_exact_and_noise_scaling():
    a = 0.7
    for dt in (0.001, 0.01, 0.5):
        Phi, Qd = discretize([[-a]], [[a]], dt)
        assert Phi[0, 0] == pytest.approx(math.exp(-a * dt))
        assert Qd[0, 0] == pytest.approx(a * a * (1.0 - math.exp(-2.0 * a * dt)) / (2.0 * a))
        # stationary variance of the discrete recursion equals the continuous one (a/2)
        assert Qd[0, 0] / (1.0 - Phi[0, 0] ** 2) == pytest.approx(a / 2.0)
    # small dt: Qd -> B B^T dt, i.e. one held noise sample of variance 1/dt per step
    dt = 1e-4
    _, Qd = discretize([[-a]], [[a]], dt)
    assert Qd[0, 0] == pytest.approx(a * a * (1.0 / dt) * dt * dt, rel=1e-3)


@pytest.mark.parametrize('v, lu, lv, lw, dt', [
    (46.0, 533.4, 533.4, 533.4, 0.01),
    (30.0, 150.0, 150.0, 20.0, 0.05),
    (46.0, 300.0, 300.0, 4.0 * B_SPAN / math.pi, 0.01),        # tau_w == tau_q (repeated pole)
    (46.0, 300.0, 300.0, 4.0 * B_SPAN / math.pi * 1.0002, 0.01),
    (2.0, 60.0, 60.0, 3.0, 0.002),
])
def test_closed_form_discretisation_matches_van_loan(v, lu, lv, lw, dt):
    A, B, C = dryden_state_space(v, lu, lv, lw, B_SPAN)
    Phi_ref, Qd_ref = discretize(A, B, dt)
    P_ref = solve_continuous_lyapunov(A, -B @ B.T)
    Phi, G, P, C2 = dryden_discrete(v, lu, lv, lw, B_SPAN, dt)
    np.testing.assert_allclose(Phi, Phi_ref, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(G @ G.T, Qd_ref, rtol=1e-6, atol=1e-10 * np.max(np.abs(Qd_ref)))
    np.testing.assert_allclose(P, P_ref, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(C2, C)
    # unit-sigma channels: u, v, w and p have unit stationary variance
    np.testing.assert_allclose(np.diag(C @ P_ref @ C.T)[:4], 1.0, rtol=1e-9)


def test_rediscretisation_is_cached():
    wm = WindModel(turbulence='light', seed=0)
    for i in range(5000):
        wm.sample(i * 0.01, 1500.0, 46.0 + 0.1 * math.sin(0.01 * i))
    assert wm.n_discretizations == 1
    for i in range(5000, 7000):
        wm.sample(i * 0.01, 1500.0 + (i - 5000), 46.0 + 0.01 * (i - 5000))   # climbing, speeding up
    assert 5 < wm.n_discretizations < 60


# ----------------------------------------------------------------------------- reproducibility
def test_same_seed_identical_different_seed_differs():
    def seq(seed):
        wm = WindModel(turbulence='moderate', seed=seed, dt=0.01)
        return np.hstack(run(wm, 3000, 0.01))
    a, b, c = seq(7), seq(7), seq(8)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)
    assert np.all(np.std(a, axis=0) > 0.0)


def test_reset_repeats_and_reseeds():
    wm = WindModel(turbulence='light', seed=11, dt=0.02)
    a = np.hstack(run(wm, 500, 0.02))
    wm.reset()
    b = np.hstack(run(wm, 500, 0.02))
    wm.reset(seed=12)
    c = np.hstack(run(wm, 500, 0.02))
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)
    fresh = WindModel(turbulence='light', seed=12, dt=0.02)
    assert np.array_equal(c, np.hstack(run(fresh, 500, 0.02)))


def test_seed_none_is_repeatable_after_reset():
    wm = WindModel(turbulence='light', seed=None)
    a = np.hstack(run(wm, 200, 0.01))
    wm.reset()
    assert np.array_equal(a, np.hstack(run(wm, 200, 0.01)))


def test_same_time_does_not_advance():
    wm = WindModel(turbulence='moderate', seed=1)
    _, g1, r1 = wm.sample(0.0, H, V)
    _, g2, r2 = wm.sample(0.0, H, V)
    _, g3, _ = wm.sample(0.01, H, V)
    assert np.array_equal(g1, g2) and np.array_equal(r1, r2)
    assert not np.array_equal(g1, g3)


# ----------------------------------------------------------------------------- statistics
@pytest.mark.parametrize('level', ['light', 'moderate'])
@pytest.mark.parametrize('dt', [0.01, 0.05])
def test_velocity_standard_deviations(level, dt):
    n = int(round(2000.0 / dt))
    wm = WindModel(turbulence=level, seed=2024, dt=dt, wingspan_m=B_SPAN)
    g, r = run(wm, n, dt)
    su, sv, sw, lu, lv, lw = turbulence_parameters(H, level)
    assert su == pytest.approx({'light': 2.22, 'moderate': 3.16}[level], abs=0.01)
    np.testing.assert_allclose(g.std(axis=0), [su, sv, sw], rtol=0.15)
    assert np.all(np.abs(g.mean(axis=0)) < 0.3 * su)
    assert r[:, 0].std() == pytest.approx(sigma_p(sw, lw, B_SPAN), rel=0.12)


def _mil_rate_sigmas(sv, sw, lv, lw, b, v):
    """sigma_p, sigma_q, sigma_r by integrating the MIL-F-8785C one-sided spectra."""
    def phi_vw(om, s, L):
        x = L * om / v
        return s * s * L / (math.pi * v) * (1.0 + 3.0 * x * x) / (1.0 + x * x) ** 2

    def phi_p(om):
        return (sw * sw / (v * lw) * 0.8 * (math.pi * lw / (4.0 * b)) ** (1.0 / 3.0)
                / (1.0 + (4.0 * b * om / (math.pi * v)) ** 2))

    def phi_q(om):
        return (om / v) ** 2 / (1.0 + (4.0 * b * om / (math.pi * v)) ** 2) * phi_vw(om, sw, lw)

    def phi_r(om):
        return (om / v) ** 2 / (1.0 + (3.0 * b * om / (math.pi * v)) ** 2) * phi_vw(om, sv, lv)

    return [math.sqrt(quad(f, 0.0, np.inf, limit=400)[0]) for f in (phi_p, phi_q, phi_r)]


def test_rate_standard_deviations_match_spectra():
    dt = 0.01
    wm = WindModel(turbulence='moderate', seed=5, dt=dt, wingspan_m=B_SPAN)
    _, r = run(wm, int(1000.0 / dt), dt)
    su, sv, sw, lu, lv, lw = turbulence_parameters(H, 'moderate')
    expected = _mil_rate_sigmas(sv, sw, lv, lw, B_SPAN, V)
    assert expected[0] == pytest.approx(sigma_p(sw, lw, B_SPAN), rel=1e-6)
    np.testing.assert_allclose(r.std(axis=0), expected, rtol=0.12)


def test_rate_signs_follow_gust_gradients():
    # Frozen field flown at V: q_g = -dw_g/dx, r_g = +dv_g/dx, each through the MIL lag
    # 1/(1 + c b/(pi V) s) (c = 4 for q, 3 for r).  Rebuild both from the sampled w_g, v_g with
    # an independent first-order recursion and compare.
    dt = 0.01
    wm = WindModel(turbulence='moderate', seed=9, dt=dt, wingspan_m=B_SPAN)
    g, r = run(wm, 50000, dt)

    def gradient_rate(y, tau):
        z = np.empty_like(y)
        z[0] = y[0]
        f = math.exp(-dt / tau)
        for k in range(1, len(y)):
            z[k] = f * z[k - 1] + (1.0 - f) * y[k]
        return (y - z) / (V * tau)   # = (s/V)/(1 + tau s) y

    q_ref = -gradient_rate(g[:, 2], 4.0 * B_SPAN / (math.pi * V))
    r_ref = +gradient_rate(g[:, 1], 3.0 * B_SPAN / (math.pi * V))
    assert np.corrcoef(r[100:, 1], q_ref[100:])[0, 1] > 0.95
    assert np.corrcoef(r[100:, 2], r_ref[100:])[0, 1] > 0.95
    assert abs(np.corrcoef(r[:, 0], g[:, 2])[0, 1]) < 0.1   # p_g has its own noise source


def _acf(x):
    x = x - x.mean()
    n = len(x)
    f = np.fft.rfft(x, 2 * n)
    a = np.fft.irfft(f * np.conj(f))[:n]
    return a / a[0]


@pytest.mark.parametrize('h', [H, 60.0])
def test_u_time_scale(h):
    # exact discretisation: dt = 0.1 s is as valid as 0.01 s and 10x cheaper; 8 x 2500 s pooled
    # (about 1700 time constants at 1000 m) keeps the estimator scatter near 7 %
    dt = 0.1
    n = int(2500.0 / dt)
    acfs = []
    for seed in range(8):
        wm = WindModel(turbulence='light', seed=100 + seed, dt=dt)
        g, _ = run(wm, n, dt, h=h)
        acfs.append(_acf(g[:, 0]))
    a = np.mean(acfs, axis=0)
    tau = turbulence_parameters(h, 'light')[3] / V
    i0 = int(np.argmax(a <= 0.0))
    integral_scale = np.sum(a[:i0]) * dt
    efold = np.argmax(a <= math.exp(-1.0)) * dt
    assert integral_scale == pytest.approx(tau, rel=0.25)
    assert efold == pytest.approx(tau, rel=0.25)


def test_low_altitude_anisotropy():
    dt = 0.02
    wm = WindModel(turbulence='moderate', seed=3, dt=dt)
    g, _ = run(wm, int(1500.0 / dt), dt, h=50.0)
    su, sv, sw, *_ = turbulence_parameters(50.0, 'moderate')
    assert su > 1.5 * sw
    np.testing.assert_allclose(g.std(axis=0), [su, sv, sw], rtol=0.15)


def test_ground_altitude_shifts_height_agl():
    a = WindModel(turbulence='light', seed=4, ground_alt_m=500.0)
    b = WindModel(turbulence='light', seed=4, ground_alt_m=0.0)
    ga, _ = run(a, 200, 0.01, h=560.0)
    gb, _ = run(b, 200, 0.01, h=60.0)
    np.testing.assert_allclose(ga, gb)


def test_speed_and_altitude_changes_keep_running():
    dt = 0.01
    wm = WindModel(turbulence='severe', seed=1, dt=dt)
    for i in range(20000):
        _, g, r = wm.sample(i * dt, 3000.0 * (i / 20000.0), 0.0 if i < 100 else 30.0 + 0.002 * i)
        assert np.all(np.isfinite(g)) and np.all(np.isfinite(r))


# ----------------------------------------------------------------------------- validation
@pytest.mark.parametrize('kwargs, name', [
    (dict(turbulence='extreme'), 'turbulence'),
    (dict(turbulence=None), 'turbulence'),
    (dict(speed_mps=-1.0), 'speed_mps'),
    (dict(speed_mps=float('nan')), 'speed_mps'),
    (dict(from_rad=float('nan')), 'from_rad'),
    (dict(from_rad=float('inf')), 'from_rad'),
    (dict(dt=0.0), 'dt'),
    (dict(dt=float('nan')), 'dt'),
    (dict(wingspan_m=-2.0), 'wingspan_m'),
    (dict(ground_alt_m=float('nan')), 'ground_alt_m'),
    (dict(seed=-1), 'seed'),
    (dict(seed=1.5), 'seed'),
    (dict(shear='linear'), 'shear'),
])
def test_invalid_constructor_arguments(kwargs, name):
    with pytest.raises(ValueError, match=name):
        WindModel(**kwargs)


def test_invalid_sample_arguments():
    wm = WindModel(turbulence='light')
    with pytest.raises(ValueError, match='alt_m'):
        wm.sample(0.0, float('nan'), 40.0)
    with pytest.raises(ValueError, match='tas_mps'):
        wm.sample(0.0, 100.0, float('nan'))
    with pytest.raises(ValueError, match='tas_mps'):
        wm.sample(0.0, 100.0, -1.0)
    with pytest.raises(ValueError, match='seed'):
        wm.reset(seed=-3)


# ----------------------------------------------------------------------------- performance
@pytest.mark.serial
def test_sample_is_cheap():
    # an order-of-magnitude regression only (this VM runs 1-3x slower at times; make bench)
    for level, limit_us in (('none', 50.0), ('moderate', 400.0)):
        wm = WindModel(turbulence=level, seed=0)
        n = 20000
        t0 = time.perf_counter()
        for i in range(n):
            wm.sample(i * 0.01, 1000.0, 46.0)
        us = (time.perf_counter() - t0) / n * 1e6
        assert us < limit_us, (level, us)


def test_variance_holds_while_scale_length_changes():
    # climbing through the boundary layer (L_w = h) at 5 m/s: w_g stays near its local sigma
    dt = 0.01
    ratios = []
    for seed in range(20):
        wm = WindModel(turbulence='moderate', seed=seed, dt=dt)
        h = 15.0 + 5.0 * dt * np.arange(3000)
        w = np.array([wm.sample(i * dt, hi, 40.0)[1][2] for i, hi in enumerate(h)])
        sw = np.array([turbulence_parameters(hi, 'moderate')[2] for hi in h])
        ratios.append(np.mean((w / sw) ** 2))
    assert np.sqrt(np.mean(ratios)) == pytest.approx(1.0, rel=0.08)
