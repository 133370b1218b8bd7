"""Open-loop behaviour of the 6-DOF plant: trim hold, signs, actuators, engines, wind."""
import math
import pathlib
import time

import numpy as np
import pytest

from autoflight_common import frames
from autoflight_common.state import ActuatorCommand
from autoflight_common.units import DEG_TO_RAD, KT_TO_MPS
from plant_sim_node.aircraft import load_aircraft
from plant_sim_node.dynamics import G, IDX, Plant, PlantModel
from plant_sim_node.trim import trim_level

CONFIG = pathlib.Path(__file__).resolve().parents[2] / 'autoflight_bringup' / 'config' / 'da42.yaml'
P = load_aircraft(CONFIG)
V90 = 90 * KT_TO_MPS
TP90 = trim_level(P, V90, 1000.0)


class FakeWind:
    """Stand-in with the WindModel.sample interface: steady wind plus a gust from t_on on."""

    def __init__(self, speed_mps=0.0, from_rad=0.0, gust_body=(0.0, 0.0, 0.0),
                 gust_rates=(0.0, 0.0, 0.0), t_on=0.0):
        self.wind = frames.wind_ned_from(speed_mps, from_rad)
        self.gust_body = np.array(gust_body, dtype=float)
        self.gust_rates = np.array(gust_rates, dtype=float)
        self.t_on = t_on
        self.calls = []

    def sample(self, t_s, alt_m, tas_mps):
        self.calls.append(t_s)
        on = float(t_s >= self.t_on - 1e-9)
        return self.wind.copy(), self.gust_body * on, self.gust_rates * on


def plant_at(tp=TP90, wind=None, psi=0.0, dt=0.01):
    pl = Plant(P, dt=dt, wind=wind)
    pl.reset(tp, pos_ned=(0.0, 0.0, -tp.alt_m), psi=psi)
    return pl


def with_(cmd, **kw):
    v = dict(zip(('elevator', 'aileron', 'rudder', 'throttle_left', 'throttle_right'), cmd.values()))
    v.update(kw)
    return ActuatorCommand(**v)


@pytest.mark.parametrize('kt', [70.0, 90.0, 120.0, 150.0])
def test_trim_holds_30s_open_loop(kt):
    tp = trim_level(P, kt * KT_TO_MPS, 1000.0)
    pl = plant_at(tp)
    h0 = pl.state.alt_m
    worst_rate = 0.0
    for _ in range(3000):
        pl.step(tp.command)
        worst_rate = max(worst_rate, float(np.max(np.abs(pl.state.omega_b))))
    st = pl.state
    assert pl.t_s == pytest.approx(30.0, abs=1e-9)
    assert abs(st.alt_m - h0) < 0.05
    assert worst_rate < 1e-5
    assert abs(pl.air_data.tas_mps - tp.tas_mps) < 1e-3
    assert abs(st.theta - tp.theta) < 1e-5 and abs(st.phi) < 1e-9
    assert st.pos_ned[0] == pytest.approx(30.0 * tp.tas_mps, rel=1e-4)


def test_specific_force_and_quaternion_norm():
    pl = plant_at()
    st = pl.state
    T_OB = frames.T_BO_from_quat(st.quat).T
    assert np.allclose(T_OB @ st.f_b, [0.0, 0.0, -G], atol=1e-6)    # level, unaccelerated
    assert st.nz == pytest.approx(math.cos(TP90.theta), abs=1e-6)  # body-axis nz = cos(theta)
    # manoeuvre: aileron and elevator doublets, asymmetric throttle; norm must stay 1
    c = TP90.command
    for k in range(2000):
        t = k * 0.01
        de = c.elevator + (0.03 if 1 <= t < 2 else -0.03 if 2 <= t < 3 else 0.0)
        da = 0.15 if 4 <= t < 6 else (-0.15 if 6 <= t < 8 else 0.0)
        pl.step(with_(c, elevator=de, aileron=da, throttle_left=0.8))
        q = pl.x[6:10]
        assert abs(float(q @ q) - 1.0) < 1e-9
    assert np.max(np.abs(pl.state.omega_b)) > 0.05          # it did manoeuvre


def test_quaternion_kinematics_match_euler_rates():
    m = PlantModel(P)
    rng = np.random.default_rng(1)
    for _ in range(20):
        psi, th, phi = rng.uniform(-3, 3), rng.uniform(-1.2, 1.2), rng.uniform(-3, 3)
        p, q, r = rng.uniform(-1, 1, 3)
        x = list(TP90.x)
        x[6:10] = list(frames.quat_from_euler(psi, th, phi))
        x[10:13] = [p, q, r]
        qd = np.array(m.deriv(x, (0, 0, 0, 0, 0))[6:10])
        e = 1e-7
        e1 = frames.euler_from_quat(np.array(x[6:10]) + e * qd)
        e0 = frames.euler_from_quat(np.array(x[6:10]) - e * qd)
        num = [frames.wrap_pi(a - b) / (2 * e) for a, b in zip(e1, e0)]
        assert np.allclose(num, frames.euler_rates(p, q, r, th, phi), atol=1e-5)


def test_heading_reset():
    pl = plant_at(psi=math.radians(120.0))
    st = pl.state
    V, chi, gamma = st.kinematic()
    assert V == pytest.approx(V90, abs=1e-9)
    assert chi == pytest.approx(math.radians(120.0), abs=1e-9)
    assert st.psi == pytest.approx(math.radians(120.0), abs=1e-9)
    assert abs(gamma) < 1e-9


def _response(**dcmd):
    pl = plant_at()
    c = TP90.command
    cmd = with_(c, **{k: getattr(c, k) + v for k, v in dcmd.items()})
    out = []
    for _ in range(100):
        pl.step(cmd)
        out.append((pl.state.omega_b.copy(), pl.state.theta))
    return pl, out


def test_sign_elevator_nose_down():
    pl, out = _response(elevator=2 * DEG_TO_RAD)
    assert out[30][0][1] < -0.01            # q < 0 within 0.3 s
    assert out[-1][1] < TP90.theta           # pitch attitude decreased
    assert pl.state.nz < 1.0


def test_sign_aileron_right_roll():
    pl, out = _response(aileron=5 * DEG_TO_RAD)
    assert out[30][0][0] > 0.05             # p > 0
    assert pl.state.phi > 0.0               # right wing down


def test_sign_rudder_nose_left():
    pl, out = _response(rudder=5 * DEG_TO_RAD)
    assert out[30][0][2] < -0.005           # r < 0
    assert pl.air_data.beta_rad > 0.0       # nose left of the velocity: wind from the right


def test_asymmetric_thrust_yaws_away_from_the_strong_engine():
    pl, out = _response(throttle_left=0.5)
    assert out[-1][0][2] > 0.001            # left engine stronger: nose right
    tl, tr = pl.thrust_n
    assert tl > tr


def test_surface_servo_second_order_small_signal():
    pl = plant_at()
    c = TP90.command
    step = 0.2 * DEG_TO_RAD                  # small: no rate limiting (peak rate ~ 3 deg/s)
    w, z = P.servo_omega_radps, P.servo_zeta
    wd = w * math.sqrt(1 - z * z)
    for k in range(1, 16):
        pl.step(with_(c, aileron=step))
        t = k * 0.01
        exact = 1 - math.exp(-z * w * t) * (math.cos(wd * t) + z / math.sqrt(1 - z * z) * math.sin(wd * t))
        assert pl.actuators.aileron == pytest.approx(step * exact, abs=step * 2e-3)


def test_surface_rate_and_position_limits():
    pl = plant_at()
    c = TP90.command
    prev = pl.actuators.rudder
    rmax = 0.0
    for _ in range(150):
        pl.step(with_(c, rudder=math.radians(40.0)))
        r = pl.actuators.rudder
        rmax = max(rmax, (r - prev) / 0.01)
        prev = r
    assert rmax <= math.radians(P.surface_rate_max_dps) * 1.001
    assert rmax > math.radians(P.surface_rate_max_dps) * 0.95
    assert pl.actuators.rudder == pytest.approx(math.radians(P.rudder_max_deg), abs=1e-9)
    # the elevator stops are asymmetric
    pl = plant_at()
    for _ in range(150):
        pl.step(with_(c, elevator=-1.0))
    assert pl.actuators.elevator == pytest.approx(math.radians(P.elevator_min_deg), abs=1e-9)


def test_throttle_lever_rate_limit_clamp_and_spool_up():
    tp = trim_level(P, 120 * KT_TO_MPS, 1000.0)
    pl = plant_at(tp)
    th0 = tp.throttle
    cmd = with_(tp.command, throttle_left=2.0, throttle_right=th0)   # clamped to 1
    lv, pw = [], []
    for _ in range(400):
        pl.step(cmd)
        lv.append(pl.actuators.throttle_left)
        pw.append(pl.engine_power_state[0])
    # lever: 0.5 /s from th0 to 1
    t_full = (1.0 - th0) / P.throttle_rate_max_ps
    k = int(round(0.5 * t_full / 0.01))
    assert lv[k - 1] == pytest.approx(th0 + 0.5 * (1.0 - th0), abs=0.01)
    assert max(np.diff(lv)) <= P.throttle_rate_max_ps * 0.01 * 1.0001
    assert lv[-1] == pytest.approx(1.0, abs=1e-9)
    # engine lags the lever (first order, tau ~ 0.7 s)
    assert all(p <= l + 1e-12 for p, l in zip(pw, lv))
    assert pw[-1] == pytest.approx(1.0, abs=0.02)
    assert pl.actuators.throttle_right == pytest.approx(th0, abs=1e-9)


def test_engine_time_constant():
    tp = TP90
    pl = plant_at(tp)
    x = pl.x
    x[IDX['lever_left']] = 1.0                 # lever already at 1: pure spool-up
    pl.set_state(x)
    cmd = with_(tp.command, throttle_left=1.0)
    n = int(round(P.engine_tau_s / 0.01))
    for _ in range(n):
        pl.step(cmd)
    th = tp.throttle
    assert pl.engine_power_state[0] == pytest.approx(th + (1 - th) * (1 - math.exp(-1)), abs=1e-4)


@pytest.mark.parametrize('from_deg, sign', [(0.0, -1.0), (180.0, 1.0)])
def test_steady_wind_head_and_tail(from_deg, sign):
    wind = FakeWind(10.0, math.radians(from_deg))
    pl = plant_at(wind=wind)
    for _ in range(1000):
        pl.step(TP90.command)
    V_K, chi, _ = pl.state.kinematic()
    assert pl.air_data.tas_mps == pytest.approx(V90, abs=1e-3)
    assert V_K == pytest.approx(V90 + sign * 10.0, abs=1e-3)
    assert abs(pl.state.alt_m - 1000.0) < 0.05
    assert np.allclose(pl.wind_ned, wind.wind)
    # sampled exactly once per step (plus once at reset), at the start time of each step
    assert len(wind.calls) == 1001
    assert wind.calls[:3] == pytest.approx([0.0, 0.01, 0.02])


def test_crosswind_drift():
    pl = plant_at(wind=FakeWind(10.0, math.radians(90.0)))     # from the east
    for _ in range(500):
        pl.step(TP90.command)
    st = pl.state
    assert st.vel_ned[1] == pytest.approx(-10.0, abs=1e-3)     # drifts west
    assert pl.air_data.tas_mps == pytest.approx(V90, abs=1e-3)
    assert abs(pl.air_data.beta_rad) < 1e-6
    assert abs(st.psi) < 1e-6


def test_vertical_gust_reduces_alpha():
    wg = 2.0                                   # air mass moving down along z_B
    pl = plant_at(wind=FakeWind(gust_body=(0.0, 0.0, wg), t_on=0.5))
    for _ in range(49):                        # t = 0.49 s: sample without gust
        pl.step(TP90.command)
    a0 = pl.air_data.alpha_rad
    pl.step(TP90.command)
    assert a0 == pytest.approx(TP90.alpha, abs=1e-9)
    da = pl.air_data.alpha_rad - a0
    assert da == pytest.approx(-math.atan(wg / V90), rel=0.05)
    assert pl.state.nz < 1.0


def test_gust_rate_acts_like_negative_body_rate():
    pl = plant_at(wind=FakeWind(gust_rates=(0.05, 0.0, 0.0), t_on=0.0))
    pl.step(TP90.command)
    # aerodynamic roll rate -0.05 rad/s: roll damping accelerates the aircraft to the right
    assert pl.state.omega_b[0] > 0.0


def test_deterministic_and_dt_parameter():
    c = with_(TP90.command, aileron=0.05)
    a, b = plant_at(), plant_at()
    for _ in range(200):
        a.step(c)
        b.step(c)
    assert np.array_equal(a.x, b.x)
    p2 = plant_at(dt=0.02)
    for _ in range(100):
        p2.step(c)
    assert p2.t_s == pytest.approx(2.0)
    assert np.allclose(p2.x[:13], a.x[:13], rtol=0, atol=2e-3 * np.maximum(1, np.abs(a.x[:13])))


def test_outputs_and_bad_command():
    pl = plant_at()
    ad = pl.air_data
    assert ad.cas_mps < ad.tas_mps
    assert ad.dynamic_pressure_pa == pytest.approx(0.5 * ad.density_kgpm3 * V90 ** 2)
    assert pl.actuators.elevator == pytest.approx(TP90.elevator)
    assert pl.thrust_n[0] == pytest.approx(TP90.thrust_n)
    with pytest.raises(ValueError, match='finite'):
        pl.step(with_(TP90.command, rudder=float('nan')))
    pl.set_mass(1500.0)
    assert pl.mass_kg == 1500.0
    pl.step(TP90.command)                     # lighter: climbs
    for _ in range(300):
        pl.step(TP90.command)
    assert pl.state.vel_ned[2] < -0.1


@pytest.mark.serial
def test_step_cost():
    pl = plant_at()
    c = TP90.command
    n = 1000
    t0 = time.perf_counter()
    for _ in range(n):
        pl.step(c)
    us = (time.perf_counter() - t0) / n * 1e6
    print(f'plant step: {us:.1f} us')
    assert us < 1000.0                          # generous bound for loaded CI machines
