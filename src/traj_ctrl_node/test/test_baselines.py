"""Baseline lateral guidance laws (traj_ctrl_node.baselines): L1 (ArduPilot) and NPFG (PX4).

Formula checks against hand values, linearised closed-loop behaviour (natural period and
damping), loiter/capture logic, NPFG's track-error bound / feasibility / period bound /
excess-wind air-velocity reference, the composed NDI vertical channel and limits, input
checks, and closed loops on the kinematic point mass (eqs. 23-25, 1 s lag on the commands)
along a generator-built straight-clothoid-arc-clothoid-straight-loiter plan in 0 and 20 m/s
wind (airspeed held, coordinated flight)."""
import math
import time

import numpy as np
import pytest

from autoflight_common.state import TrajectoryData
from traj_ctrl_node.baselines import (ALL_VARIANTS, L1Config, NPFGConfig, NDIAdapter,
                                      l1_distance, l1_gain, make_controller,
                                      npfg_bearing_feasibility, npfg_period_lower_bound,
                                      npfg_track_error_bound, npfg_wind_factor,
                                      path_curvature)
from traj_ctrl_node.ndi import ControllerConfig, TrajectoryController
from traj_gen_node.generator import TrajectoryGenerator

from ndi_testlib import Helix, LagPlant, run_closed_loop

from traj_gen_node.plan import FlightPlan, Waypoint

G0 = 9.80665
KT = 1852.0 / 3600.0
V = 90.0 * KT                      # 46.3 m/s
R5 = V / math.radians(5.0)         # 531 m, 5 deg/s


def td(dy=0.0, dz=0.0, dy_dot=0.0, dz_dot=0.0, chi_T=0.0, gamma_T=0.0, chi_T_dot=0.0,
       gamma_T_dot=0.0, kind='leg', segment=0):
    return TrajectoryData(t_s=0.0, dx=0.0, dy=dy, dz=dz, dx_dot=0.0, dy_dot=dy_dot,
                          dz_dot=dz_dot, chi_T=chi_T, gamma_T=gamma_T, chi_T_dot=chi_T_dot,
                          gamma_T_dot=gamma_T_dot, chi_T_ddot=0.0, gamma_T_ddot=0.0,
                          V_K_F_dot=0.0, ref_pos_ned=np.zeros(3), segment=segment,
                          segment_kind=kind)


def circle_td(R, dy=0.0, dchi=0.0, Vk=V, chi_T=0.0):
    """TrajectoryData on a level right-hand circle of radius R (aircraft course chi_T+dchi)."""
    S_dot = Vk * math.cos(dchi) / (1.0 - dy / R)
    return td(dy=dy, dy_dot=Vk * math.sin(dchi), chi_T=chi_T, chi_T_dot=S_dot / R,
              kind='arc')


# =============================================================== formulas (hand values)
def test_l1_distance_and_gain_hand_values():
    # L1 = damping * period * V_g / pi = 0.75 * 17 * 46.3 / pi
    assert l1_distance(46.3) == pytest.approx(187.9, abs=0.05)
    assert l1_distance(20.0, 20.0, 0.7) == pytest.approx(89.13, abs=0.01)
    assert l1_gain(0.75) == pytest.approx(2.25)
    assert l1_gain(1.0 / math.sqrt(2.0)) == pytest.approx(2.0)     # Park et al.: K = 2


def test_l1_linearisation_has_period_and_damping():
    """a = K V^2/L1 sin(Nu1 + Nu2) linearised: a = -omega^2 dy - 2 zeta omega dy_dot with
    omega = 2 pi / period (exactly, since sin(asin(x)) = x inside the capture limit)."""
    c = make_controller('l1', xtrack_i_gain=0.0)
    om = 2.0 * math.pi / 17.0
    c.step(td(dy=3.0), V, 0.0, 0.0, 0.0, 0.02)
    assert c.last['mode'] == 'line'
    assert c.last['a_lat'] == pytest.approx(-om * om * 3.0, rel=1e-12)
    # pure course error: a = -K V^2/L1 sin(dchi) ~ -2 zeta omega (V dchi)
    dchi = 1e-4
    c.step(td(dy_dot=V * math.sin(dchi)), V, dchi, 0.0, 0.0, 0.02)
    assert c.last['a_lat'] == pytest.approx(-2 * 0.75 * om * V * math.sin(dchi), rel=1e-6)
    # capture angle: sin(Nu1) limited to 0.7071 beyond dy = 0.7071 L1
    c.step(td(dy=1000.0), V, 0.0, 0.0, 0.0, 0.02)
    assert c.last['Nu1'] == pytest.approx(-math.asin(0.7071))


def test_l1_loiter_law_hand_values():
    c = make_controller('l1', xtrack_i_gain=0.0, bank_max_deg=60.0)
    om = 2.0 * math.pi / 17.0
    # on the circle, tangential: centripetal term only, V^2 / R
    c.step(circle_td(R5), V, 0.0, 0.0, 0.0, 0.02)
    assert c.last['mode'] == 'circle'
    assert c.last['radius'] == pytest.approx(R5, rel=1e-9)
    assert c.last['a_lat'] == pytest.approx(V * V / R5, rel=1e-9)
    # 10 m outside (left of a right turn), tangential: PD on the radius error + V^2/(R+10)
    c.step(circle_td(R5, dy=-10.0), V, 0.0, 0.0, 0.0, 0.02)
    assert c.last['a_lat'] == pytest.approx(om * om * 10.0 + V * V / (R5 + 10.0), rel=1e-9)
    # 10 m inside: the centripetal term uses max(R/2, R - 10)
    c.step(circle_td(R5, dy=10.0), V, 0.0, 0.0, 0.0, 0.02)
    assert c.last['a_lat'] == pytest.approx(-om * om * 10.0 + V * V / (R5 - 10.0), rel=1e-9)
    # left turn: mirrored
    t = circle_td(R5, dy=10.0)
    t.chi_T_dot = -(V / (1.0 + 10.0 / R5)) / R5     # outside a left turn
    c.step(t, V, 0.0, 0.0, 0.0, 0.02)
    assert c.last['direction'] == -1.0
    assert c.last['a_lat'] == pytest.approx(-(om * om * 10.0 + V * V / (R5 + 10.0)), rel=1e-9)


def test_l1_capture_mode_far_outside():
    """1500 m outside the circle and heading at its centre: the capture (L1 towards the
    centre) command is the smaller turn and is used (Nu = 0: fly straight on)."""
    c = make_controller('l1')
    dchi = math.pi / 2.0             # course towards the centre of the right turn
    t = td(dy=-1500.0, dy_dot=V, chi_T=0.0, chi_T_dot=V * math.cos(dchi) / (R5 + 1500) / R5,
           kind='arc')
    c.step(t, V, dchi, 0.0, 0.0, 0.02, kappa=1.0 / R5)
    assert c.last['mode'] == 'capture'
    assert c.last['a_lat'] == pytest.approx(0.0, abs=1e-9)
    # flying tangentially out there: capture is still the smaller demand (Nu = 90 deg,
    # K V^2 / L1 towards the centre, then bank-limited)
    c.step(td(dy=-1500.0, kind='arc', chi_T_dot=0.01), V, 0.0, 0.0, 0.0, 0.02, kappa=1 / R5)
    assert c.last['mode'] == 'capture'
    assert c.last['Nu'] == pytest.approx(math.pi / 2)
    assert c.last['a_lat'] == pytest.approx(2.25 * V * V / l1_distance(V), rel=1e-9)
    assert c.last['sat_bank']
    # inside the circle the circle law is always used
    c.step(td(dy=300.0, kind='arc', chi_T_dot=0.01), V, 0.0, 0.0, 0.0, 0.02, kappa=1 / R5)
    assert c.last['mode'] == 'circle'


def test_npfg_track_error_bound_and_gains():
    assert npfg_track_error_bound(46.3, 7.0) == pytest.approx(324.1)
    assert npfg_track_error_bound(0.5, 7.0) == pytest.approx(0.5 * 7.0 * 1.25)
    assert npfg_track_error_bound(1.0, 7.0) == pytest.approx(7.0)       # continuous at 1 m/s
    c = make_controller('npfg')
    c.step(td(dy=50.0), V, 0.0, 0.0, 0.0, 0.02)
    L = c.last
    assert L['period'] == 10.0                          # lower bound 1.5 pi 1.0/0.7 = 6.7 s
    assert L['time_const'] == pytest.approx(7.0)
    assert L['p_gain'] == pytest.approx(4 * math.pi * 0.7 / 10.0)
    assert L['track_error_bound'] == pytest.approx(V * 7.0)
    nte = 50.0 / (V * 7.0)
    assert L['look_ahead'] == pytest.approx(math.pi / 2 * (nte - 1) ** 2)
    # bearing: towards the path (left, -y) blended with the tangent
    bx, by = L['bearing_path']
    assert bx == pytest.approx(math.sin(L['look_ahead'])) and by < 0.0
    # beyond the bound: straight at the path (look-ahead 0), no feed-forward weight
    c.step(td(dy=-1000.0), V, 0.0, 0.0, 0.0, 0.02)
    assert c.last['look_ahead'] == 0.0 and c.last['track_proximity'] == 0.0
    assert c.last['bearing_path'] == pytest.approx((0.0, 1.0))


def test_npfg_linearisation_has_period_and_damping():
    """Near the track: e'' = -(2 pi / P)^2 e - 2 zeta (2 pi / P) e' (P = period)."""
    c = make_controller('npfg')
    om = 2 * math.pi / 10.0
    e = 0.01
    c.step(td(dy=e), V, 0.0, 0.0, 0.0, 0.02)
    assert c.last['a_lat'] == pytest.approx(-om * om * e, rel=1e-3)
    dchi = 1e-5
    c.step(td(dy_dot=V * dchi), V, dchi, 0.0, 0.0, 0.02)
    assert c.last['a_lat'] == pytest.approx(-2 * 0.7 * om * V * dchi, rel=1e-3)


def test_npfg_bearing_feasibility_cases():
    Va = 20.0
    # weak wind: feasible
    assert npfg_bearing_feasibility(3.0, 1.0, Va, 5.0) == pytest.approx(1.0)
    # crosswind 0.75 m/s below the airspeed: half way through the 1.5 m/s buffer
    assert npfg_bearing_feasibility(Va - 0.75, 0.0, Va, Va - 0.75) == pytest.approx(0.5)
    # crosswind above the airspeed: infeasible
    assert npfg_bearing_feasibility(Va + 1.0, 0.0, Va, Va + 1.0) == 0.0
    # headwind stronger than the airspeed (w . b < 0): |w| counts, infeasible
    assert npfg_bearing_feasibility(0.0, -25.0, Va, 25.0) == 0.0
    # tailwind stronger than the airspeed: the wind itself flies the bearing
    assert npfg_bearing_feasibility(0.0, 25.0, Va, 25.0) == pytest.approx(1.0)
    # a headwind just below the airspeed is still feasible (upwind progress)
    assert npfg_bearing_feasibility(0.0, -15.0, Va, 15.0) == pytest.approx(1.0)


def test_npfg_excess_headwind_points_into_the_wind():
    """Strong wind case: headwind 1.3 x airspeed on the track.  The bearing is infeasible;
    the air-velocity reference points straight upwind (run-away mitigation), the curvature
    feed-forward is switched off (feasibility 0)."""
    c = make_controller('npfg', bank_max_deg=60.0)
    Va = 20.0
    w = np.array([-1.3 * Va, 0.0, 0.0])              # blowing south, path north
    Vg = -0.3 * Va                                    # flying backwards over ground...
    # ...heading north: ground velocity = air velocity + wind, course south
    t = td(dy=5.0, chi_T=0.0, chi_T_dot=0.0)
    c.step(t, abs(Vg), math.pi, 0.0, 0.0, 0.02, wind_ned=w, tas_mps=Va)
    L = c.last
    assert L['feas'] == 0.0 and L['feas_on_track'] == 0.0
    assert not L['bearing_feasible']
    rx, ry = L['air_vel_ref_path']
    assert math.hypot(rx, ry) == pytest.approx(Va)
    assert rx / Va > 0.95                              # upwind (along the path, north)
    assert L['airspeed'] == pytest.approx(Va)          # |v_g - w|
    # crosswind 1.1 x airspeed on a curved path: infeasible on track, so the curvature
    # feed-forward (non-zero) gets zero weight
    va = (Va * math.cos(1.0), -Va * math.sin(1.0))
    vg = (va[0], va[1] + 1.1 * Va)
    t = td(dy=0.0, dy_dot=vg[1], chi_T_dot=0.01, kind='arc')
    c.step(t, math.hypot(*vg), math.atan2(vg[1], vg[0]), 0.0, 0.0, 0.02,
           wind_ned=np.array([0.0, 1.1 * Va, 0.0]), tas_mps=Va, kappa=1.0 / R5)
    assert c.last['feas_on_track'] == 0.0
    assert c.last['a_ff'] > 0.0
    assert c.last['a_air'] == c.last['a_fb']
    # a crosswind below the airspeed: the reference crabs so that v_ref + w is on the bearing
    c.step(td(dy=0.0), math.sqrt(Va ** 2 - 15.0 ** 2), 0.0, 0.0, 0.0, 0.02,
           wind_ned=np.array([0.0, 15.0, 0.0]), tas_mps=Va)
    rx, ry = c.last['air_vel_ref_path']
    bx, by = c.last['bearing_path']
    assert (rx) * by - (ry + 15.0) * bx == pytest.approx(0.0, abs=1e-9)
    assert c.last['a_lat'] == pytest.approx(0.0, abs=1e-6)     # already on the reference


def test_npfg_period_lower_bound_from_roll_time_constant():
    assert npfg_period_lower_bound(1.0, 0.7) == pytest.approx(math.pi / 0.7)
    assert npfg_period_lower_bound(1.0, 0.7, 0.1, 0.5, 1.0) == pytest.approx(4 * math.pi * 0.7)
    assert npfg_period_lower_bound(1.0, 0.7, 0.1, 0.5, 0.0) == pytest.approx(math.pi / 0.7)
    assert npfg_period_lower_bound(1.0, 0.4, 0.1, 0.5, 1.0) == pytest.approx(math.pi / 0.4)
    assert npfg_wind_factor(20.0, 0.0) == 0.0
    assert npfg_wind_factor(20.0, 25.0) == 2.0
    assert npfg_wind_factor(20.0, 5.0) == pytest.approx(2 * (1 - math.sqrt(0.75)))
    # on a curved path in wind, on track: period = 1.5 * 4 pi tau zeta = 13.2 s > 10 s
    w = np.array([0.0, 10.0, 0.0])
    t = circle_td(R5)
    c = make_controller('npfg')
    c.step(t, V, 0.0, 0.0, 0.0, 0.02, wind_ned=w)
    assert c.last['period'] == pytest.approx(1.5 * 4 * math.pi * 1.0 * 0.7, rel=1e-6)
    # no wind: the zero-curvature bound 1.5 pi tau / zeta = 6.7 s < 10 s is inactive
    c.step(t, V, 0.0, 0.0, 0.0, 0.02)
    assert c.last['period'] == 10.0
    # a faster inner loop, or the bound disabled: nominal period
    for kw in ({'roll_time_constant_s': 0.25}, {'period_lb': False},
               {'roll_time_constant_s': 0.0}):
        c = make_controller('npfg', **kw)
        c.step(t, V, 0.0, 0.0, 0.0, 0.02, wind_ned=w)
        assert c.last['period'] == 10.0
    # a slow inner loop (tau = 3 s): the bound is active even on straight lines
    c = make_controller('npfg', roll_time_constant_s=3.0)
    c.step(td(), V, 0.0, 0.0, 0.0, 0.02)
    assert c.last['period'] == pytest.approx(1.5 * math.pi * 3.0 / 0.7)


def test_npfg_curvature_feedforward_on_circle():
    """On the circle with the path's course: feedback 0, the feed-forward is V^2/R (no
    wind) and V_g chi_T_dot / cos(crab) in the air frame, V_g chi_T_dot after projection."""
    c = make_controller('npfg', bank_max_deg=60.0)
    c.step(circle_td(R5), V, 0.0, 0.0, 0.0, 0.02)
    assert c.last['a_fb'] == pytest.approx(0.0, abs=1e-9)
    assert c.last['a_lat'] == pytest.approx(V * V / R5, rel=1e-9)
    # crosswind 15 m/s from the left, airspeed V: ground speed along the track
    wy = 15.0
    Vg = math.sqrt(V * V - wy * wy)
    t = circle_td(R5, Vk=Vg)
    c.step(t, Vg, 0.0, 0.0, 0.0, 0.02, wind_ned=np.array([0.0, wy, 0.0]))
    assert c.last['feas'] == pytest.approx(1.0)
    assert c.last['a_air'] == pytest.approx(Vg * t.chi_T_dot * V / Vg, rel=1e-9)
    assert c.last['a_lat'] == pytest.approx(Vg * t.chi_T_dot, rel=1e-9)


def test_sign_conventions():
    """Right of the path -> turn left (f_y < 0); course right of the path -> left."""
    for v in ALL_VARIANTS:
        c = make_controller(v)
        assert c.step(td(dy=20.0), V, 0.0, 0.0, 0.0, 0.02)[1] < 0.0, v
        c = make_controller(v)
        assert c.step(td(dy_dot=V * math.sin(0.1)), V, 0.1, 0.0, 0.0, 0.02)[1] < 0.0, v
        if v != 'pd':                            # pd has no curvature feed-forward
            c = make_controller(v)
            assert c.step(circle_td(R5), V, 0.0, 0.0, 0.0, 0.02)[1] > 0.0, v   # right turn


# =============================================================== composition and limits
@pytest.mark.parametrize('variant', ['l1', 'npfg'])
def test_vertical_channel_is_the_ndi(variant):
    ndi = TrajectoryController(ControllerConfig())
    c = make_controller(variant)
    for t, chi, gam in ((td(dy=30.0, dz=-20.0, dz_dot=1.0), 0.2, 0.03),
                        (td(dy=-5.0, dz=8.0, gamma_T=0.05, gamma_T_dot=0.001,
                            chi_T_dot=0.02, kind='clothoid_in'), -0.4, 0.06),
                        (td(dz=400.0), 0.0, 0.0)):
        u0 = ndi.step(t, V, chi, gam, 0.3, 0.02)
        u = c.step(t, V, chi, gam, 0.3, 0.02)
        assert math.isnan(u[0])
        assert u[2] == u0[2]
        assert c.last['fy_max'] == ndi.last['fy_max']


@pytest.mark.parametrize('variant', ['l1', 'npfg'])
@pytest.mark.parametrize('dy, dz', [(3000.0, 0.0), (-3000.0, 0.0), (-3000.0, 400.0),
                                    (3000.0, -400.0)])
def test_limits_respected(variant, dy, dz):
    c = make_controller(variant, bank_max_deg=25.0, nz_max=1.8)
    for t in (td(dy=dy, dz=dz), circle_td(R5, dy=dy)):
        t.dz = dz
        u = c.step(t, V, 0.0, 0.0, 0.0, 0.02)
        fy = u[1] * G0
        nzk = 1.0 - u[2]                      # cos(gamma_K) - dfz/g at gamma_K = 0
        assert abs(fy) <= c.last['fy_max'] + 1e-12
        assert abs(math.degrees(math.atan2(fy, G0 * nzk))) <= 25.0 + 1e-9
        assert math.hypot(nzk, u[1]) <= 1.8 + 1e-9
        assert 0.0 <= nzk <= 1.8 + 1e-12
    assert c.last['sat_bank']


# =============================================================== inputs and API
@pytest.mark.parametrize('variant', ALL_VARIANTS)
@pytest.mark.parametrize('name', ['dy', 'dz', 'dy_dot', 'dz_dot', 'chi_T', 'gamma_T',
                                  'chi_T_dot', 'gamma_T_dot'])
def test_nonfinite_traj_raises(variant, name):
    t = td(dy=1.0)
    setattr(t, name, float('nan'))
    with pytest.raises(ValueError, match=f'traj.{name}'):
        make_controller(variant).step(t, V, 0.0, 0.0, 0.0, 0.02)


@pytest.mark.parametrize('variant', ALL_VARIANTS)
def test_nonfinite_scalars_raise(variant):
    args = dict(V_K=V, chi_K=0.0, gamma_K=0.0, df_x_K=0.0, dt=0.02)
    for name in args:
        bad = dict(args, **{name: float('inf')})
        with pytest.raises(ValueError, match=name):
            make_controller(variant).step(td(), **bad)
    for name, val in (('wind_ned', np.array([1.0, float('nan'), 0.0])),
                      ('tas_mps', float('nan')), ('kappa', float('inf')),
                      ('footpoint_speed', float('nan'))):
        with pytest.raises(ValueError, match=name):
            make_controller(variant).step(td(), V, 0.0, 0.0, 0.0, 0.02, **{name: val})
    with pytest.raises(ValueError, match='tas_mps'):
        make_controller(variant).step(td(), V, 0.0, 0.0, 0.0, 0.02, tas_mps=0.0)


def test_factory_and_configs():
    for v in ('ndi', 'pd', 'ndi_i'):
        c = make_controller(v, omega_y=0.3)
        assert isinstance(c, NDIAdapter) and c.cfg.variant == v and c.cfg.omega_y == 0.3
        ref = TrajectoryController(ControllerConfig(variant=v, omega_y=0.3))
        t = td(dy=7.0, dz=-3.0, dy_dot=0.5)
        assert np.array_equal(c.step(t, V, 0.01, 0.0, 0.0, 0.02, wind_ned=np.zeros(3)),
                              ref.step(t, V, 0.01, 0.0, 0.0, 0.02), equal_nan=True)
    c = make_controller('l1', period_s=20.0, bank_max_deg=35.0, omega_z=0.3)
    assert isinstance(c.cfg, L1Config) and c.cfg.period_s == 20.0
    assert c.ndi_cfg.bank_max_deg == 35.0 and c.ndi_cfg.omega_z == 0.3
    assert c.ndi_cfg.variant == 'ndi'
    c = make_controller('npfg', roll_time_constant_s=0.5, vertical_variant='ndi_i')
    assert isinstance(c.cfg, NPFGConfig) and c.cfg.roll_time_constant_s == 0.5
    assert c.ndi_cfg.variant == 'ndi_i'
    with pytest.raises(ValueError):
        make_controller('stanley')
    with pytest.raises(TypeError, match='roll_time_constant_s'):
        make_controller('l1', roll_time_constant_s=1.0)
    with pytest.raises(ValueError):
        make_controller('npfg', vertical_variant='l1')
    for bad in ({'period_s': 0.0}, {'damping': -1.0}, {'period_s': float('nan')},
                {'xtrack_i_gain': -0.1}, {'capture_sin_max': 1.5}):
        with pytest.raises(ValueError):
            L1Config(**bad)
    for bad in ({'period_s': 0.0}, {'roll_time_constant_s': -1.0},
                {'airspeed_buffer_mps': 0.0}):
        with pytest.raises(ValueError):
            NPFGConfig(**bad)


def test_curvature_sources_and_hold():
    c = make_controller('l1')
    t = circle_td(R5, dy=20.0, dchi=0.3)
    # estimate from chi_T_dot and the footpoint constraint equals 1/R exactly (level path)
    k, S = path_curvature(t, V, 0.3, 0.0)
    assert k == pytest.approx(1.0 / R5, rel=1e-12)
    c.step(t, V, 0.3, 0.0, 0.0, 0.02)
    assert c.last['kappa_source'] == 'estimate'
    assert c.last['kappa'] == pytest.approx(1.0 / R5, rel=1e-12)
    c.step(t, V, 0.3, 0.0, 0.0, 0.02, footpoint_speed=S)
    assert c.last['kappa_source'] == 'footpoint_speed'
    c.step(t, V, 0.3, 0.0, 0.0, 0.02, kappa=1e-3)
    assert c.last['kappa'] == 1e-3 and c.last['kappa_source'] == 'kwarg'
    # footpoint almost at rest (course perpendicular to the path): hold the last value
    c.step(t, V, 0.3, 0.0, 0.0, 0.02)
    tp = circle_td(R5, dy=20.0, dchi=math.pi / 2)
    c.step(tp, V, math.pi / 2, 0.0, 0.0, 0.02)
    assert c.last['kappa_source'] == 'hold'
    assert c.last['kappa'] == pytest.approx(1.0 / R5, rel=1e-12)
    tp.segment = 5                               # ... but not across segments
    c.step(tp, V, math.pi / 2, 0.0, 0.0, 0.02)
    assert c.last['kappa'] == 0.0
    # straight kinds never turn
    c.step(td(chi_T_dot=0.05, kind='leg'), V, 0.0, 0.0, 0.0, 0.02)
    assert c.last['kappa'] == 0.0 and c.last['mode'] == 'line'


def test_reset_clears_l1_integrator():
    c = make_controller('l1')
    for _ in range(200):
        c.step(td(dy=5.0), V, 0.0, 0.0, 0.0, 0.02)
    assert c.xtrack_i < 0.0                 # right of track: integrates to the left
    assert c.xtrack_i >= -0.1
    c.reset()
    assert c.xtrack_i == 0.0 and c.last == {}


@pytest.mark.serial
@pytest.mark.parametrize('variant', ['l1', 'npfg'])
def test_step_is_fast(variant):
    """Budget about 30 us per call (plain math, including the composed NDI)."""
    c = make_controller(variant)
    t = circle_td(R5, dy=12.0, dchi=0.05)
    w = np.array([3.0, -15.0, 0.0])
    best = math.inf
    for _ in range(5):
        n = 3000
        t0 = time.perf_counter()
        for _ in range(n):
            c.step(t, V, 0.05, 0.01, 0.1, 0.02, wind_ned=w, tas_mps=V)
        best = min(best, (time.perf_counter() - t0) / n)
    print(f'{variant}: {best * 1e6:.1f} us per step')
    assert best < 300e-6  # an order-of-magnitude regression only: this VM runs 1-3x slower at times; timings: make bench


# =============================================================== closed loops, Helix paths
def _fly_helix(variant, path, T, dy=0.0, tau=1.0, **cfg):
    ctrl = make_controller(variant, **cfg)
    p = path.point(0.0, dy=dy)
    plant = LagPlant([p[0], p[1], p[2], V, path.chi(0.0), 0.0], tau_y=tau, tau_z=tau)
    return run_closed_loop(ctrl, path, plant, T)


@pytest.mark.parametrize('variant, zeta', [('l1', 0.75), ('npfg', 0.7)])
def test_straight_small_offset_matches_linear_damping(variant, zeta):
    """Without lag and integrator, a 5 m offset decays like the designed 2nd-order loop:
    overshoot exp(-pi zeta / sqrt(1 - zeta^2)) (2.8 % for L1, 4.6 % for NPFG)."""
    log = _fly_helix(variant, Helix(math.inf), 120.0, dy=5.0, tau=0.0,
                     **({'xtrack_i_gain': 0.0} if variant == 'l1' else {}))
    over = -log['dy'].min() / 5.0
    assert over == pytest.approx(math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2)),
                                 abs=0.004)


@pytest.mark.parametrize('variant, max_over', [('l1', 0.08), ('npfg', 0.30)])
@pytest.mark.parametrize('dy0', [50.0, -50.0])
def test_straight_offset_converges(variant, max_over, dy0):
    """50 m offset with the 1 s lag: converges, bounded overshoot (L1 measured 5 %,
    NPFG 24 %: its 10 s period is close to the 1 s roll lag), no sign of instability."""
    log = _fly_helix(variant, Helix(math.inf), 200.0, dy=dy0)
    t, dy = log['t'], log['dy']
    assert np.all(np.abs(dy) <= abs(dy0) + 1e-6)
    over = max(0.0, -(dy * np.sign(dy0)).min()) / abs(dy0)
    assert over < max_over
    assert np.abs(dy[t > 120.0]).max() < 0.5
    assert np.abs(dy[t > 180.0]).max() < 0.1
    assert np.abs(log['dz']).max() < 1e-6


# measured max |dy|: on 6.2 / 5.3 m, outside 52.8 / 52.8 m, inside 17.0 / 86.2 m (l1 / npfg).
# From inside, NPFG heads out at the look-ahead angle (26 deg at 50 m) with saturated bank;
# on a 5 deg/s circle the path needs 4.5 of the 5.7 m/s^2 the 30 deg bank allows, so the
# turn back inwards is slow and it overshoots to the outside (documented in baselines.md).
CIRCLE_BOUND = {('l1', 0.0): 8.0, ('npfg', 0.0): 8.0, ('l1', -50.0): 55.0,
                ('npfg', -50.0): 55.0, ('l1', 50.0): 50.0 + 1e-6, ('npfg', 50.0): 95.0}


@pytest.mark.parametrize('variant', ['l1', 'npfg'])
@pytest.mark.parametrize('dy0', [0.0, -50.0, 50.0])
def test_circle_error_bounded(variant, dy0):
    """5 deg/s circle (R = 531 m), entered wings level on, 50 m outside and inside."""
    log = _fly_helix(variant, Helix(R5), 200.0, dy=dy0)
    t, dy = log['t'], log['dy']
    assert np.abs(dy).max() < CIRCLE_BOUND[(variant, dy0)]
    if dy0 == 50.0 and variant == 'l1':
        assert -dy.min() < 20.0
    assert np.abs(dy[t > 100.0]).max() < 0.5
    assert np.abs(log['fy']).max() <= G0 * math.tan(math.radians(30.0)) + 1e-9


# =============================================================== closed loop, generator plan
def _plan():
    wp = [dict(n=0, e=0, alt=1000), dict(n=5000, e=0, alt=1150),
          dict(n=5000, e=5000, alt=1150),
          dict(n=1000, e=6000, alt=1100, type='loiter', turns=1.0)]
    wps = [Waypoint(north_m=float(w['n']), east_m=float(w['e']), alt_m=float(w['alt']),
                    index=i, **({'type': w['type'], 'turns': w['turns']} if 'type' in w
                                else {}))
           for i, w in enumerate(wp)]
    return FlightPlan(name='baselines', airspeed_kt=90.0, origin=None, start=None,
                      waypoints=wps)


class WindPlant:
    """Point mass (23)-(25) in ground axes with 1 s lags on f_y, Delta f_z, steady wind and
    the airspeed held: Delta f_x keeps the acceleration normal to the air velocity (the
    kinematics of a coordinated turn at constant airspeed) plus a slow airspeed correction."""

    def __init__(self, pos, chi_track, wind, Va=V, tau=1.0):
        wn, we = wind
        c, s = math.cos(chi_track), math.sin(chi_track)
        wt, wc = wn * c + we * s, -wn * s + we * c
        Vg = math.sqrt(Va * Va - wc * wc) + wt
        self.x = [pos[0], pos[1], pos[2], Vg, chi_track, 0.0, 0.0, 0.0]
        self.w = (wn, we)
        self.Va, self.tau = Va, tau

    def dfx(self, x):
        V_, chi, gam, fy, dfz = x[3], x[4], x[5], x[6], x[7]
        cg, sg, cc, sc = math.cos(gam), math.sin(gam), math.cos(chi), math.sin(chi)
        van, vae, vad = V_ * cg * cc - self.w[0], V_ * cg * sc - self.w[1], -V_ * sg
        ax = van * cg * cc + vae * cg * sc - vad * sg
        ay = -van * sc + vae * cc
        az = van * sg * cc + vae * sg * sc + vad * cg
        Va = math.sqrt(van * van + vae * vae + vad * vad)
        return (-(fy * ay + dfz * az) + 0.3 * (self.Va - Va) * Va) / ax

    def rhs(self, x, cmd):
        V_, chi, gam = x[3], x[4], x[5]
        cg = math.cos(gam)
        return [V_ * cg * math.cos(chi), V_ * cg * math.sin(chi), -V_ * math.sin(gam),
                self.dfx(x), x[6] / (V_ * cg), -x[7] / V_, (cmd[0] - x[6]) / self.tau,
                (cmd[1] - x[7]) / self.tau]

    def step(self, cmd, dt):
        x = self.x
        k1 = self.rhs(x, cmd)
        k2 = self.rhs([a + 0.5 * dt * b for a, b in zip(x, k1)], cmd)
        k3 = self.rhs([a + 0.5 * dt * b for a, b in zip(x, k2)], cmd)
        k4 = self.rhs([a + dt * b for a, b in zip(x, k3)], cmd)
        self.x = [a + dt / 6.0 * (b + 2 * c + 2 * d + e)
                  for a, b, c, d, e in zip(x, k1, k2, k3, k4)]

    def vel(self):
        V_, chi, gam = self.x[3], self.x[4], self.x[5]
        return (V_ * math.cos(gam) * math.cos(chi), V_ * math.cos(gam) * math.sin(chi),
                -V_ * math.sin(gam))

    def tas(self):
        vn, ve, vd = self.vel()
        return math.sqrt((vn - self.w[0]) ** 2 + (ve - self.w[1]) ** 2 + vd * vd)


def fly_plan(variant, wind=(0.0, 0.0), T=900.0, dt=0.02, **cfg):
    ctrl = make_controller(variant, **cfg)
    gen = TrajectoryGenerator(_plan())
    pl = WindPlant((0.0, 0.0, -1000.0), 0.0, wind)
    wned = np.array([wind[0], wind[1], 0.0])
    cols = ('t', 'dy', 'dz', 'fy', 'fy_max', 'bank', 'nz', 'kappa', 'kappa_fp', 'tas')
    log = {k: [] for k in cols}
    log['kind'], log['mode'] = [], []
    for i in range(int(T / dt)):
        t = i * dt
        x = pl.x
        tas = pl.tas()
        d = gen.update(t, (x[0], x[1], x[2]), pl.vel(), wned, tas)
        u = ctrl.step(d, x[3], x[4], x[5], pl.dfx(x), dt, wind_ned=wned, tas_mps=tas)
        fy, dfz = u[1] * G0, u[2] * G0
        L = ctrl.last
        nzk = math.cos(x[5]) - dfz / G0
        Sd = gen.footpoint_speed
        for k, v in (('t', t), ('dy', d.dy), ('dz', d.dz), ('fy', fy),
                     ('fy_max', L['fy_max']), ('bank', math.degrees(math.atan2(fy, G0 * nzk))),
                     ('nz', math.hypot(nzk, fy / G0)), ('kappa', L.get('kappa', 0.0)),
                     ('kappa_fp', d.chi_T_dot / Sd if Sd > 1.0 else 0.0), ('tas', tas)):
            log[k].append(v)
        log['kind'].append(str(d.segment_kind))
        log['mode'].append(L.get('mode', ''))
        pl.step((fy, dfz), dt)
        if d.complete:
            break
    out = {k: np.array(v) for k, v in log.items()}
    out['complete'] = gen.complete
    return out


@pytest.fixture(scope='module')
def plan_runs():
    return {(v, w): fly_plan(v, wind=(0.0, w)) for v in ('l1', 'npfg') for w in (0.0, 20.0)}


@pytest.mark.parametrize('variant', ['l1', 'npfg'])
@pytest.mark.parametrize('wind', [0.0, 20.0])
def test_plan_closed_loop_bounded(plan_runs, variant, wind):
    """Leg (climb) - clothoid - arc - clothoid - leg - clothoid - arc - clothoid - leg -
    loiter entry clothoid - one loiter turn, 20 m/s wind from the west: |dy| < 50 m, the
    vertical NDI keeps |dz| small, the bank and load-factor limits hold, plan completed."""
    log = plan_runs[(variant, wind)]
    assert log['complete']
    kinds = set(log['kind'])
    assert {'climb', 'clothoid_in', 'arc', 'clothoid_out', 'loiter_entry', 'loiter'} <= kinds
    assert np.abs(log['dy']).max() < 50.0
    assert np.abs(log['dy']).max() < (10.0 if wind == 0.0 else 50.0)
    assert np.abs(log['dz']).max() < 5.0
    assert np.all(np.abs(log['fy']) <= log['fy_max'] + 1e-9)
    assert np.abs(log['bank']).max() <= 30.0 + 1e-9
    assert log['nz'].max() <= 2.0 + 1e-9
    assert np.abs(log['tas'] - V).max() < 0.5              # the plant held the airspeed
    if variant == 'l1':                 # straight law on legs, circle law on curved parts
        modes = dict(zip(log['kind'], log['mode']))
        assert modes['leg'] == 'line' and modes['loiter'] == 'circle'


def test_plan_curvature_estimate_matches_generator(plan_runs):
    """kappa from TrajectoryData alone equals chi_T_dot / gen.footpoint_speed."""
    log = plan_runs[('npfg', 20.0)]
    curved = np.array([k not in ('leg', 'climb', 'descent', 'intercept')
                       for k in log['kind']])
    assert curved.sum() > 1000
    assert np.abs(log['kappa'][curved] - log['kappa_fp'][curved]).max() < 1e-9
    assert np.abs(log['kappa'][~curved]).max() == 0.0
    assert np.abs(log['kappa']).max() == pytest.approx(1.0 / ((V + 20.0) / math.radians(5.0)),
                                                       rel=0.02)
