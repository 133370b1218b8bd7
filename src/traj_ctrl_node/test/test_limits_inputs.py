"""Command limits, input validation, integrator logic, API and speed of the controller."""
import dataclasses
import math
import time

import numpy as np
import pytest

from autoflight_common.state import TrajectoryData
from traj_ctrl_node.ndi import VARIANTS, ControllerConfig, TrajectoryController

G0 = 9.80665
D2R = math.pi / 180.0


def traj(**kw):
    base = dict(t_s=0.0, dx=0.0, dy=0.0, dz=0.0, dx_dot=0.0, dy_dot=0.0, dz_dot=0.0,
                chi_T=0.2, gamma_T=0.0, chi_T_dot=0.0, gamma_T_dot=0.0, chi_T_ddot=0.0,
                gamma_T_ddot=0.0, V_K_F_dot=0.0, ref_pos_ned=np.zeros(3), segment=0)
    base.update(kw)
    return TrajectoryData(**base)


def step(ctrl, td=None, V=46.3, chi=0.2, gamma=0.0, dfx=0.0, dt=0.02, **kw):
    return ctrl.step(td if td is not None else traj(), V, chi, gamma, dfx, dt, **kw)


def test_api_and_output_layout():
    assert VARIANTS == ('ndi', 'pd', 'ndi_i')
    cfg = ControllerConfig(variant='ndi', omega_y=0.23, omega_z=0.45, dchi_max_deg=60.0,
                           bank_max_deg=30.0, nz_min=0.0, nz_max=2.0, ki_y=-0.003,
                           ki_z=-0.02, integrator_limit_m=10.0, g=9.80665)
    ctrl = TrajectoryController(cfg)
    u = step(ctrl, traj(dy=10.0, chi_T_dot=0.05))
    assert isinstance(u, np.ndarray) and u.shape == (3,)
    assert math.isnan(u[0]) and np.all(np.isfinite(u[1:]))
    for k in ('v', 'f', 'G', 'det', 'sat_y', 'sat_z', 'sat_bank', 'sat_nz', 'sat_gamma',
              'int_y', 'int_z', 'dchi', 'u_raw'):
        assert k in ctrl.last
    assert cfg.gains[0][:2] == (-0.23 ** 2, -0.46)
    assert cfg.gains[1][:2] == (-0.45 ** 2, -0.9)
    ctrl.reset()
    assert ctrl.int_y == 0.0 and ctrl.int_z == 0.0


def test_pd_drops_only_f():
    td = traj(dy=12.0, dz=-3.0, dy_dot=1.0, dz_dot=0.5, chi_T_dot=0.08, gamma_T=0.05)
    a = TrajectoryController(ControllerConfig(variant='ndi'))
    b = TrajectoryController(ControllerConfig(variant='pd'))
    ua = step(a, td, chi=0.3, gamma=0.07, dfx=0.4)
    ub = step(b, td, chi=0.3, gamma=0.07, dfx=0.4)
    assert a.last['v'] == b.last['v'] and a.last['G'] == b.last['G']
    assert b.last['f'] == (0.0, 0.0) and a.last['f'] != (0.0, 0.0)
    (g11, g12), (g21, g22) = b.last['G']
    assert np.allclose(np.array([[g11, g12], [g21, g22]]) @ (ub[1:] * G0), b.last['v'])
    assert not np.allclose(ua, ub, equal_nan=True)


def test_sign_conventions():
    ctrl = TrajectoryController(ControllerConfig())
    # right of the path (dy > 0): command to the left (f_y < 0)
    assert step(ctrl, traj(dy=10.0))[1] < 0.0
    # below the path (dz > 0): pull up (Delta f_z < 0)
    assert step(ctrl, traj(dz=10.0))[2] < 0.0
    # right turn on the path: positive f_y = V chi_T_dot (feedforward)
    u = step(ctrl, traj(chi_T_dot=0.08), V=50.0)
    assert u[1] * G0 == pytest.approx(50.0 * 0.08, rel=1e-12)


@pytest.mark.parametrize('dy', [-2000.0, 2000.0])
@pytest.mark.parametrize('dz', [-100.0, 0.0, 100.0])
@pytest.mark.parametrize('gamma', [-0.15, 0.0, 0.2])
def test_bank_and_load_factor_limits(dy, dz, gamma):
    cfg = ControllerConfig(nz_min=0.3, nz_max=1.6, bank_max_deg=30.0)
    ctrl = TrajectoryController(cfg)
    u = step(ctrl, traj(dy=dy, dz=dz, gamma_T=gamma), gamma=gamma)
    nzk = math.cos(gamma) - u[2]
    assert 0.3 - 1e-12 <= nzk <= 1.6 + 1e-12
    assert math.degrees(math.atan2(abs(u[1]), nzk)) <= 30.0 + 1e-9
    assert math.hypot(u[1], nzk) <= 1.6 + 1e-12
    assert ctrl.last['sat_bank'] and ctrl.last['sat_y']
    assert math.copysign(1.0, u[1]) == -math.copysign(1.0, dy)
    if dz != 0.0:
        assert ctrl.last['sat_nz'] and ctrl.last['sat_z']


def test_nz_bounds_default():
    ctrl = TrajectoryController(ControllerConfig())     # nz in [0, 2]
    u = step(ctrl, traj(dz=1e4))
    assert u[2] == pytest.approx(1.0 - 2.0)               # pull-up to nz = 2
    u = step(ctrl, traj(dz=-1e4))
    assert u[2] == pytest.approx(1.0 - 0.0)               # push-over to nz = 0
    assert u[1] == 0.0                                    # no bank without lift


def test_gamma_limits_soft():
    ctrl = TrajectoryController(ControllerConfig(k_gamma=0.5))
    V = 50.0
    # aircraft 50 m below the path wants to climb; at gamma_max it must not climb further
    u = step(ctrl, traj(dz=50.0), V=V, gamma=0.1, gamma_max=0.1)
    assert u[2] >= 0.0 and ctrl.last['sat_gamma']
    # near the limit the climb rate is bounded by k_gamma * margin
    u = step(ctrl, traj(dz=50.0), V=V, gamma=0.08, gamma_max=0.1)
    assert -u[2] * G0 / V == pytest.approx(0.5 * 0.02, rel=1e-12)
    # beyond the limit: pushed back
    u = step(ctrl, traj(dz=50.0), V=V, gamma=0.12, gamma_max=0.1)
    assert u[2] > 0.0
    # symmetric for descents
    u = step(ctrl, traj(dz=-50.0), V=V, gamma=-0.1, gamma_min=-0.1)
    assert u[2] <= 0.0 and ctrl.last['sat_gamma']
    # inactive far from the limits
    u1 = step(ctrl, traj(dz=5.0), V=V, gamma=0.0, gamma_min=-0.2, gamma_max=0.2)
    assert not ctrl.last['sat_gamma']
    u2 = step(ctrl, traj(dz=5.0), V=V, gamma=0.0)
    assert u1[2] == u2[2]
    # the structural load-factor limits win
    u = step(ctrl, traj(dz=-50.0), V=V, gamma=0.5, gamma_max=-0.5)
    assert u[2] == pytest.approx(math.cos(0.5) - 0.0) and ctrl.last['sat_nz']


FIELDS = ('dy', 'dz', 'dy_dot', 'dz_dot', 'chi_T', 'gamma_T', 'chi_T_dot', 'gamma_T_dot')


@pytest.mark.parametrize('bad', [float('nan'), float('inf'), -float('inf')])
@pytest.mark.parametrize('name', FIELDS)
def test_nonfinite_traj_field_raises(name, bad):
    ctrl = TrajectoryController(ControllerConfig())
    with pytest.raises(ValueError, match=f'traj.{name}'):
        step(ctrl, traj(**{name: bad}))


@pytest.mark.parametrize('name', ['V', 'chi', 'gamma', 'dfx', 'dt'])
def test_nonfinite_scalar_raises(name):
    ctrl = TrajectoryController(ControllerConfig())
    label = {'V': 'V_K', 'chi': 'chi_K', 'gamma': 'gamma_K', 'dfx': 'df_x_K', 'dt': 'dt'}[name]
    with pytest.raises(ValueError, match=label):
        step(ctrl, **{name: float('nan')})


def test_chi_T_ddot_checked_only_when_used():
    td = traj(chi_T_ddot=float('nan'))
    step(TrajectoryController(ControllerConfig()), td)
    with pytest.raises(ValueError, match='chi_T_ddot'):
        step(TrajectoryController(ControllerConfig(use_angular_accel=True)), td)


def test_bad_gamma_limits_and_dt():
    ctrl = TrajectoryController(ControllerConfig())
    with pytest.raises(ValueError, match='gamma_min'):
        step(ctrl, gamma_min=float('nan'))
    with pytest.raises(ValueError, match='gamma_min'):
        step(ctrl, gamma_min=0.2, gamma_max=0.1)
    with pytest.raises(ValueError, match='dt'):
        step(ctrl, dt=-0.01)


@pytest.mark.parametrize('kw', [dict(variant='lqr'), dict(omega_y=0.0), dict(ki_y=0.01),
                                dict(nz_min=2.0, nz_max=1.0), dict(dchi_max_deg=90.0),
                                dict(omega_z=float('nan'))])
def test_bad_config_raises(kw):
    with pytest.raises(ValueError):
        ControllerConfig(**kw)


def test_integrator_antiwindup_and_resets():
    cfg = ControllerConfig(variant='ndi_i', integrator_limit_m=5.0, integrator_reset_m=50.0)
    ctrl = TrajectoryController(cfg)
    kpy, _, kiy = cfg.gains[0]
    # integrates the sliding variable dy + (k_d/k_p) dy_dot
    step(ctrl, traj(dy=3.0, dy_dot=0.1), dt=0.1)
    assert ctrl.int_y == pytest.approx((3.0 + 0.1 * 2.0 / 0.23) * 0.1)
    # clamp: |k_i I| <= omega^2 * limit
    for _ in range(5000):
        step(ctrl, traj(dy=20.0), dt=0.1)
    assert abs(kiy * ctrl.int_y) == pytest.approx(0.23 ** 2 * 5.0)
    # reset on a segment change
    step(ctrl, traj(dy=20.0, segment=1), dt=0.1)
    assert ctrl.int_y == pytest.approx(20.0 * 0.1)
    # reset (and hold) beyond integrator_reset_m
    step(ctrl, traj(dy=60.0, segment=1), dt=0.1)
    assert ctrl.int_y == 0.0
    # no integration while the lateral command is limited
    ctrl.reset()
    step(ctrl, traj(dy=40.0, chi_T_dot=0.2), V=60.0, dt=0.1)
    assert ctrl.last['sat_y'] and ctrl.int_y == 0.0
    # ... and the vertical one
    step(ctrl, traj(dz=10.0), gamma=0.1, gamma_max=0.1, dt=0.1)
    assert ctrl.last['sat_z'] and ctrl.int_z == 0.0
    # ndi and pd never integrate
    for v in ('ndi', 'pd'):
        c = TrajectoryController(ControllerConfig(variant=v))
        step(c, traj(dy=3.0), dt=0.1)
        assert c.int_y == 0.0 and c.last['int_y'] == 0.0


@pytest.mark.serial
def test_step_is_fast():
    """50-100 Hz in a >= 50x real-time sim: budget about 30 us per call."""
    ctrl = TrajectoryController(ControllerConfig(variant='ndi_i'))
    td = traj(dy=3.0, dz=-1.0, dy_dot=0.2, dz_dot=-0.1, chi_T_dot=0.08, gamma_T=0.05)
    n = 20000
    best = math.inf
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(n):
            ctrl.step(td, 46.3, 0.25, 0.06, 0.1, 0.02, -0.2, 0.2)
        best = min(best, (time.perf_counter() - t0) / n)
    print(f'step: {best * 1e6:.1f} us')
    assert best < 300e-6  # an order-of-magnitude regression only: this VM runs 1-3x slower at times; timings: make bench


def test_config_is_a_dataclass():
    assert dataclasses.is_dataclass(ControllerConfig)
    cfg = ControllerConfig(variant='ndi_i')
    assert cfg.ki_y < 0 and cfg.ki_z < 0
