"""Inner loop designed on the real plant linearization and flown on the nonlinear plant (no ROS)."""
import math
import os
import sys

import numpy as np
import pytest
import yaml

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from inner_loop_testutil import (ALT_M, GAINS_YAML, autothrust_gains, load_params,
                                 repo_path, run_closed_loop, step_metrics)

from autoflight_design import inner_loop as D
from inner_loop_node.control import GainSchedule

pytest.importorskip('plant_sim_node.linearize')
G = 9.80665
KT = 1852.0 / 3600.0


@pytest.fixture(scope='module')
def params():
    return load_params()


@pytest.fixture(scope='module')
def schedule(params):
    return D.design_schedule(params, D.DEFAULT_SPEEDS_KT, ALT_M)


@pytest.fixture(scope='module')
def points(params):
    return {v: D.design_point(params, v, ALT_M) for v in (70, 90, 120, 150)}


@pytest.mark.parametrize('v', [70, 90, 120, 150])
def test_designed_poles(points, v):
    x = points[v]
    ol = x.lat.open_loop
    roll, spiral, dr = x.lat.poles[0], x.lat.poles[1], x.lat.poles[2]
    assert x.lat.method == 'eigenstructure'
    assert spiral.real == pytest.approx(-1.0, abs=0.02) and abs(spiral.imag) < 1e-9
    assert roll.real == pytest.approx(ol['roll'], rel=0.02)
    assert abs(dr) == pytest.approx(ol['dr_wn'], rel=0.02)
    z_dr = -dr.real / abs(dr)
    assert z_dr > ol['dr_zeta'] + 0.2 and 0.6 <= z_dr <= 0.7
    # longitudinal: stable, every pair well damped, pitch damping above the open loop
    assert np.all(x.lon.poles.real < -1.0)
    z_cl = min([-p.real / abs(p) for p in x.lon.poles if abs(p.imag) > 1e-9] or [1.0])
    sp_ol = x.lon.open_loop_poles[0]
    assert z_cl >= 0.8 and z_cl > -sp_ol.real / abs(sp_ol)


@pytest.mark.parametrize('v', [70, 90, 120, 150])
def test_full_linear_closed_loop_with_servos(params, points, v):
    x = points[v]
    w, z = params.servo_omega_radps, params.servo_zeta
    # lateral: the whole loop with the servos is strictly stable
    Al, _ = D.lat_full_closed_loop(*x.linear.lateral(), x.tas_mps, x.trim.theta, x.lat, w, z)
    assert np.linalg.eigvals(Al).real.max() < -0.5
    # longitudinal with servo, engine lag and autothrust
    kp, ki = autothrust_gains(params)
    A, B, C, Dm = x.linear.longitudinal()
    Acl, Bcl, _, _ = D.lon_full_closed_loop(A, B, C, Dm, x.lon, w, z, autothrust=(kp, ki),
                                            engine_tau_s=params.engine_tau_s)
    ev = np.linalg.eigvals(Acl)
    # everything is stable except the slow flight-path/speed mode that only the outer loop
    # (trajectory controller, gamma' = -df_z/V) closes: an nz command system leaves gamma free
    slow = ev[ev.real > -0.1]
    assert len(slow) <= 1 and np.all(np.abs(slow) < 0.08)
    # with an outer flight-path loop (omega 0.45 rad/s as the paper's trajectory controller)
    k_gam = x.tas_mps / G * 0.45
    Kg = np.zeros((1, Acl.shape[0]))
    Kg[0, 3], Kg[0, 1] = -k_gam, k_gam            # dnz_cmd = -k (theta - alpha)
    assert np.linalg.eigvals(Acl + Bcl @ Kg).real.max() < -0.01


def test_generated_gain_file_matches_design(schedule):
    path = repo_path(GAINS_YAML)
    with open(path) as f:
        text = f.read()
    assert text.startswith('# GENERATED FILE')
    assert 'autoflight design-inner-loop --aircraft da42' in text.splitlines()[1]
    d = yaml.safe_load(text)['inner_loop_node']['ros__parameters']['schedule']
    s = GainSchedule.from_dict(d)
    assert s.cas_kt[0] <= 70.0 and s.cas_kt[-1] >= 150.0
    assert np.all(np.diff(s.cas_kt) <= 10.0)
    fresh = schedule.to_dict()
    for k, v in fresh.items():
        assert np.allclose(d[k], v, rtol=1e-6, atol=1e-9), \
            f'{k}: {path} is stale, regenerate: autoflight design-inner-loop --aircraft da42'


def test_roll_step_30deg_90kt(params, schedule):
    t_step = 1.0
    r = run_closed_loop(params, schedule, 90.0, 26.0,
                        lambda t: math.radians(30.0) if t >= t_step else 0.0,
                        lambda t, s: math.cos(s.theta) / math.cos(s.phi))
    i = r['t'] >= t_step
    t90, os_ = step_metrics(r['t'][i] - t_step, r['phi'][i], math.radians(30.0))
    print(f'roll step 90 kt: t90 {t90:.2f} s, overshoot {100 * os_:.1f} %, '
          f'|beta| max {math.degrees(np.abs(r["beta"]).max()):.2f} deg, '
          f'alt {np.ptp(r["alt"]):.1f} m, cas {np.abs(r["cas"] - r["cas"][0]).max() / KT:.2f} kt')
    assert t90 < 3.0
    assert os_ <= 0.05
    assert math.degrees(np.abs(r['beta']).max()) <= 2.0
    assert np.abs(r['alt'] - r['alt'][0]).max() <= 30.0
    assert np.abs(r['cas'] - r['cas'][0]).max() <= 4.0 * KT
    assert r['phi'][-1] == pytest.approx(math.radians(30.0), abs=math.radians(1.0))


@pytest.mark.parametrize('v,dnz', [(120.0, 0.3), (90.0, 0.3), (150.0, 0.3), (80.0, 0.15)])
def test_nz_step(params, schedule, v, dnz):
    t_step = 0.5
    nz0 = []

    def nz_cmd(t, s):
        if not nz0:
            nz0.append(s.nz)
        return nz0[0] + (dnz if t >= t_step else 0.0)
    r = run_closed_loop(params, schedule, v, 4.0, lambda t: 0.0, nz_cmd)
    i = r['t'] >= t_step
    t90, os_ = step_metrics(r['t'][i] - t_step, r['nz'][i], nz0[0] + dnz)
    print(f'nz step {dnz} g at {v} kt: t90 {t90:.2f} s, overshoot {100 * os_:.1f} %')
    assert t90 < 1.5
    assert os_ <= 0.10
    assert r['nz'][-1] == pytest.approx(nz0[0] + dnz, abs=0.05 * dnz)


def test_scheduled_between_design_points(params, schedule):
    # 95 kt is not a design point: the interpolated gains still meet the roll requirements
    r = run_closed_loop(params, schedule, 95.0, 8.0,
                        lambda t: math.radians(-30.0) if t >= 0.5 else 0.0,
                        lambda t, s: math.cos(s.theta) / math.cos(s.phi))
    i = r['t'] >= 0.5
    t90, os_ = step_metrics(r['t'][i] - 0.5, r['phi'][i], math.radians(-30.0))
    assert t90 < 3.0 and os_ <= 0.05
