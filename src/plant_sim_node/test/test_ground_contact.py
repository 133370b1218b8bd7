"""Ground contact of the native plant: landing gear, brakes, steering, flaps (docs/plant.md,
section "Ground contact")."""
import math
import pathlib

import numpy as np
import pytest

from autoflight_common import codec, frames, wire
from autoflight_common.state import ActuatorCommand
from autoflight_common.units import KT_TO_MPS
from plant_sim_node.aero import AeroModel
from plant_sim_node.aircraft import load_aircraft
from plant_sim_node.dynamics import G, IDX, N_STATES, Plant, PlantModel
from plant_sim_node.trim import trim_level, trim_on_ground
from plant_sim_node.wind import WindModel

CONFIG = pathlib.Path(__file__).resolve().parents[2] / 'autoflight_bringup' / 'config' / 'da42.yaml'
P = load_aircraft(CONFIG)
MTOM = P.mass_max_kg
BRAKES = ActuatorCommand(brake_left=1.0, brake_right=1.0)
FULL = ActuatorCommand(throttle_left=1.0, throttle_right=1.0)
RHO0 = 1.225


def ground_plant(mass=MTOM, wind=None, ground_alt=0.0, psi=0.0):
    tp = trim_on_ground(P, ground_alt, mass)
    pl = Plant(P, dt=0.01, wind=wind, ground_alt_m=ground_alt)
    pl.reset(tp, pos_ned=(0.0, 0.0, tp.x[2]), psi=psi)
    return pl, tp


def energy(pl):
    """Kinetic (translation, rotation) + potential (gravity, strut springs) [J]."""
    s = pl.state
    m = pl.mass_kg
    Ixx, Iyy, Izz, _ = pl.model.inertia
    p, q, r = s.omega_b
    e = 0.5 * m * float(np.dot(s.vel_ned, s.vel_ned)) + 0.5 * (Ixx * p * p + Iyy * q * q + Izz * r * r)
    e += m * G * (-s.pos_ned[2])
    return e + sum(0.5 * k * d * d for k, d in zip(pl.model.gear.k, pl.struts_m))


# ------------------------------------------------------------------------ static equilibrium
def test_static_load_distribution_from_geometry():
    tp = trim_on_ground(P, 0.0, MTOM)
    xn, xm = P.gear_nose_x_m, P.gear_main_x_m
    share = -xm / (xn - xm)                       # moments about the main axle
    loads = tp.extra['loads']
    assert sum(loads) == pytest.approx(MTOM * G, rel=1e-6)
    assert tp.extra['nose_share'] == pytest.approx(share, abs=0.005)
    assert 0.10 < tp.extra['nose_share'] < 0.14   # docs/plant.md: 11.8 %
    assert loads[1] == pytest.approx(loads[2], rel=1e-9)
    assert all(0.03 < d < 0.10 for d in tp.extra['struts'])
    assert tp.residual < 1e-6
    assert abs(math.degrees(tp.theta)) < 2.0


def test_rest_on_the_gear_stays_at_rest_20s():
    pl, tp = ground_plant()
    x0 = pl.x
    d = []
    for _ in range(2000):
        pl.step(BRAKES)
        d.append(pl.x[2] - x0[2])
    x = pl.x
    assert np.max(np.abs(x[0:3] - x0[0:3])) < 0.01
    assert np.max(np.abs(x[3:6])) < 1e-6 and np.max(np.abs(x[10:13])) < 1e-6
    d = np.abs(d)
    assert d[-500:].max() <= d[:500].max() + 1e-12  # no oscillation growth
    # also without brakes and with the plant's published outputs
    pl, tp = ground_plant(psi=1.0)
    pl.run(ActuatorCommand(), 5.0)
    assert np.max(np.abs(pl.x[0:3] - tp.x[0:3] * [0, 0, 1])) < 0.01
    assert pl.on_ground and all(s > 0.0 for s in pl.struts_m)


def test_drop_from_0p3m_settles_without_bounce_or_energy_gain():
    pl, tp = ground_plant()
    x = list(pl.x)
    x[IDX['down']] -= 0.3
    pl.set_state(x)
    assert not pl.on_ground
    e0 = energy(pl)
    es, touched, left_again = [], False, False
    for _ in range(500):
        pl.step(BRAKES)
        es.append(energy(pl))
        c = pl.on_ground
        if touched and not any(s > 0.0 for s in pl.struts_m[1:]):
            left_again = True
        touched = touched or c
    assert touched and not left_again               # the mains never leave the ground again
    assert max(es) <= e0 + 1e-6 * abs(e0)           # no energy gain
    assert pl.x[IDX['down']] == pytest.approx(tp.x[IDX['down']], abs=1e-3)
    assert np.max(np.abs(pl.x[3:6])) < 1e-3


# ------------------------------------------------------------------------ ground roll
def takeoff(flaps=0.0, vr_kcas=68.0, theta_deg=10.0, pl=None):
    """Full throttle from rest, brakes released; rotate at vr toward theta: (distance at
    70 KCAS, lift-off distance, lift-off KCAS)."""
    if pl is None:
        pl, _ = ground_plant()
    s70 = None
    for _ in range(6000):
        cas = pl.air_data.cas_mps / KT_TO_MPS
        if s70 is None and cas >= 70.0:
            s70 = pl.x[0]
        de = 0.0
        if cas > vr_kcas:
            s = pl.state
            de = min(0.2, max(-0.27, 6.0 * (s.euler[1] - math.radians(theta_deg)) + 0.8 * s.omega_b[1]))
        pl.step(ActuatorCommand(elevator=de, throttle_left=1.0, throttle_right=1.0, flaps=flaps))
        if not pl.on_ground:
            return s70 or pl.x[0], pl.x[0], pl.air_data.cas_mps / KT_TO_MPS
    raise AssertionError('no lift-off')


def test_takeoff_roll_reaches_liftoff_speed():
    s70, s_lof, v_lof = takeoff()
    print(f'ground roll to 70 KCAS {s70:.0f} m, lift-off at {v_lof:.1f} KCAS after {s_lof:.0f} m')
    # docs/plant.md "Ground contact": the model's roll against the DA42 AFM's
    assert 240.0 < s70 < 320.0 and s_lof < 320.0
    assert 69.0 < v_lof < 76.0


def test_full_braking_from_60kt_stops_plausibly():
    pl, _ = ground_plant()
    x = list(pl.x)
    x[IDX['u']] = 60 * KT_TO_MPS
    pl.set_state(x)
    for _ in range(3000):
        pl.step(BRAKES)
        if pl.state.vel_ned[0] < 0.05:
            break
    d = pl.x[0]
    print(f'full braking from 60 kt: {d:.0f} m in {pl.t_s:.1f} s')
    # mean deceleration 0.25..0.5 g: 95..190 m
    assert 95.0 < d < 190.0
    assert abs(pl.x[1]) < 0.05 and abs(pl.state.euler[0]) < 1e-3
    assert pl.on_ground and pl.struts_m[0] > tp_nose_static()
    # stopped: the aircraft rocks on its struts (the nose strut's rebound, decaying), the braked
    # main wheels stay where they stopped (no creep, no chatter)
    r_main = np.array([P.gear_main_x_m, 0.0, P.gear_z_m])

    def mains_ned():
        s = pl.state
        return s.pos_ned + frames.T_BO_from_quat(s.quat).T @ r_main

    m0 = mains_ned()
    amp = []
    for _ in range(500):
        pl.step(BRAKES)
        amp.append(abs(pl.state.omega_b[1]))
    assert np.max(np.abs(mains_ned()[0:2] - m0[0:2])) < 0.01
    assert max(amp[-100:]) < 0.1 * max(amp[:100])


def tp_nose_static():
    return trim_on_ground(P, 0.0, MTOM).extra['struts'][0]


def test_nose_wheel_steering_turns_right_and_left():
    for sign in (1.0, -1.0):
        pl, _ = ground_plant()
        x = list(pl.x)
        x[IDX['u']] = 5.0
        pl.set_state(x)
        pl.run(ActuatorCommand(nose_wheel=sign * math.radians(20.0)), 2.0)
        psi = pl.state.euler[0]
        assert sign * psi > math.radians(20.0)      # + turns right when rolling forward
        assert sign * pl.x[1] > 0.5
        assert pl.actuators.nose_wheel == pytest.approx(sign * math.radians(20.0), abs=1e-6)
    # the limit and the rate limit of the steering
    pl, _ = ground_plant()
    pl.run(ActuatorCommand(nose_wheel=1.0), 0.1)
    assert pl.actuators.nose_wheel == pytest.approx(0.1 * math.radians(P.nose_wheel_rate_dps), rel=1e-6)
    pl.run(ActuatorCommand(nose_wheel=1.0), 3.0)
    assert pl.actuators.nose_wheel == pytest.approx(math.radians(P.nose_wheel_max_deg), abs=1e-6)


def test_full_lock_turn_radius_matches_the_da42():
    """Full nose-wheel deflection (30 deg) at walking pace: the outer main wheel's turn diameter
    plus margin is the 9.5 m minimum runway width for a 180 deg turn of the DA42 handbook."""
    pl, _ = ground_plant()
    x = list(pl.x)
    x[IDX['u']] = 2.0
    pl.set_state(x)
    lim = math.radians(P.nose_wheel_max_deg)
    pl.run(ActuatorCommand(nose_wheel=lim, throttle_left=0.02, throttle_right=0.02), 2.0)
    s = pl.state
    V = math.hypot(*s.vel_ned[0:2])
    R_cg = V / s.omega_b[2]
    R_axle = math.sqrt(max(R_cg ** 2 - P.gear_main_x_m ** 2, 0.0))
    geo = (P.gear_nose_x_m - P.gear_main_x_m) / math.tan(lim)
    assert R_axle == pytest.approx(geo, rel=0.1)
    assert 2.0 * (R_axle + P.gear_main_y_m) == pytest.approx(9.5 - 0.46, abs=1.0)


def test_crosswind_roll_does_not_slide_sideways():
    """Full-throttle roll in a 15 kt crosswind from the right, a pilot holding the heading with
    nose wheel and rudder: the tyres' side forces keep the CG from sliding sideways."""
    wind = WindModel(speed_mps=15 * KT_TO_MPS, from_rad=math.radians(90.0))
    pl, _ = ground_plant(wind=wind)
    vmax = 0.0
    for _ in range(1500):                            # 15 s: to ~65 kt
        s = pl.state
        psi, r = s.euler[0], s.omega_b[2]
        pl.step(ActuatorCommand(throttle_left=1.0, throttle_right=1.0, rudder=1.5 * psi + 0.5 * r,
                                nose_wheel=-2.0 * psi - 0.5 * r))
        s = pl.state
        v_b = frames.T_BO_from_quat(s.quat) @ s.vel_ned
        vmax = max(vmax, abs(v_b[1]))
    print(f'15 kt crosswind: max sideways slip {vmax:.3f} m/s, east {pl.x[1]:.2f} m, heading '
          f'{math.degrees(pl.state.euler[0]):.2f} deg at {pl.state.vel_ned[0]:.1f} m/s')
    assert pl.state.vel_ned[0] > 30.0 and pl.on_ground
    assert vmax < 0.15                               # sideways slip of the CG [m/s]
    assert abs(pl.x[1]) < 8.0
    assert abs(math.degrees(pl.state.euler[0])) < 6.0


# ------------------------------------------------------------------------ flaps
def stall_kcas(flap, mass=MTOM):
    clmax = AeroModel(P).cl_max(flap)[0]
    return math.sqrt(2.0 * mass * G / (RHO0 * P.wing_area_m2 * clmax)) / KT_TO_MPS


def test_flaps_lower_the_stall_speed_as_the_afm_says():
    up, app, ldg = stall_kcas(0.0), stall_kcas(P.flap_app_deg / P.flap_ldg_deg), stall_kcas(1.0)
    print(f'1-g stall at {MTOM:.0f} kg: UP {up:.1f}, APP {app:.1f}, LDG {ldg:.1f} KCAS')
    assert up == pytest.approx(63.3, abs=0.3)        # the clean model (docs/plant.md)
    assert ldg == pytest.approx(58.0, abs=0.5)       # target of the flap increments
    assert up > app > ldg


def test_flap_actuator_detents_and_travel_time():
    pl = Plant(P, dt=0.01)
    pl.reset(trim_level(P, 45.0, 1000.0))
    base = ActuatorCommand(throttle_left=0.5, throttle_right=0.5)
    pl.run(ActuatorCommand(**{**base.__dict__, 'flaps': 0.5}), 30.0)
    assert pl.flap_deg == pytest.approx(P.flap_app_deg, abs=1e-3)
    assert pl.actuators.flaps == pytest.approx(0.5, abs=1e-4)
    pl.run(ActuatorCommand(**{**base.__dict__, 'flaps': 1.0}), 1.0)
    rate = (pl.flap_deg - P.flap_app_deg) / 1.0
    assert rate == pytest.approx(P.flap_ldg_deg / P.flap_travel_s, rel=1e-6)
    pl.run(ActuatorCommand(**{**base.__dict__, 'flaps': 1.0}), 30.0)
    assert pl.flap_deg == pytest.approx(P.flap_ldg_deg, abs=1e-3)
    assert pl.actuators.flaps == pytest.approx(1.0, abs=1e-6)


def test_flap_increments_in_the_derivative():
    m = PlantModel(P)
    tp = trim_level(P, 45.0, 1000.0)
    x = list(tp.x)
    xd0 = m.deriv(x, (tp.elevator, 0.0, 0.0, tp.throttle, tp.throttle))
    x[IDX['flap']] = 1.0
    xd1 = m.deriv(x, (tp.elevator, 0.0, 0.0, tp.throttle, tp.throttle))
    assert xd1[IDX['w']] < xd0[IDX['w']] - 2.0      # more lift: upward acceleration
    assert xd1[IDX['u']] < xd0[IDX['u']]            # more drag
    assert xd1[IDX['q']] < xd0[IDX['q']]            # nose-down moment


# ------------------------------------------------------------------------ in the air
def test_in_the_air_the_gear_adds_nothing():
    tp = trim_level(P, 46.3, 1000.0)
    runs = []
    for ground_alt, cmd in ((0.0, tp.command), (-3000.0, tp.command),
                            (0.0, ActuatorCommand(*tp.command.values(), 0.0, 0.3, 0.7, 0.0))):
        pl = Plant(P, dt=0.01, ground_alt_m=ground_alt)
        pl.model.gear.loads = None                  # never called in the air
        pl.reset(tp)
        pl.run(cmd, 5.0)
        runs.append(pl.x)
        assert pl.struts_m == (0.0, 0.0, 0.0) and not pl.on_ground
    assert np.array_equal(runs[0], runs[1]) and np.array_equal(runs[0], runs[2])
    m = PlantModel(P)
    u5 = (tp.elevator, 0.0, 0.0, tp.throttle, tp.throttle)
    assert m.deriv(list(tp.x), u5) == m.deriv(list(tp.x), u5 + (0.0, 0.0, 0.0, 0.0))
    assert len(tp.x) == N_STATES


def test_struts_on_the_actuator_message():
    pl, tp = ground_plant()
    data = codec.actuators_to_cdr(pl.actuators, 0, pl.struts_m)
    struts = wire.wire_to_struts(codec.cdr_to_named(data)[1])
    assert struts == pytest.approx(tp.extra['struts'], abs=1e-9)
    assert pl.actuators.brake_left == 1.0 and pl.actuators.brake_right == 1.0
    assert wire.wire_to_struts(codec.cdr_to_named(codec.actuators_to_cdr(pl.actuators, 0))[1]) is None


def test_plant_sim_step_starts_on_the_ground():
    import yaml
    from plant_sim_node.step import PlantSimStep
    with open(CONFIG, encoding='utf-8') as f:
        p = yaml.safe_load(f)['plant_sim_node']['ros__parameters']
    p['initial'] = {**p['initial'], 'on_ground': True, 'north_m': 50.0, 'east_m': -20.0,
                    'heading_deg': 90.0, 'mass_kg': MTOM}
    p['ground'] = {'alt_m': 500.0}
    s = PlantSimStep(p)
    st = s.plant.state
    assert st.pos_ned[0] == 50.0 and st.pos_ned[1] == -20.0
    assert -st.pos_ned[2] - 500.0 == pytest.approx(P.gear_z_m - 0.062, abs=0.01)
    assert math.degrees(st.euler[0]) == pytest.approx(90.0, abs=1e-9)
    assert np.all(st.vel_ned == 0.0)
    struts = wire.wire_to_struts(codec.cdr_to_named(dict(s.output_msgs())['act'])[1])
    assert all(v > 0.0 for v in struts)
    for _ in range(200):
        s.step(None)
    assert np.max(np.abs(s.plant.state.pos_ned - st.pos_ned)) < 0.01


def test_gear_and_flap_parameters_validated():
    d = P.to_dict()
    for k, v in (('flap_app_deg', 45.0), ('gear_main_x_m', 2.0), ('tyre_mu_roll', -0.1),
                 ('gear_freq_hz', 0.0)):
        with pytest.raises(ValueError, match=k):
            type(P).from_dict({**d, k: v})
    with pytest.raises(ValueError, match='ground_alt_m'):
        Plant(P, ground_alt_m=float('nan'))


def test_differential_braking_yaws_toward_the_braked_wheel():
    rates = {}
    for name, bl, br in (('left', 1.0, 0.0), ('right', 0.0, 1.0), ('none', 0.0, 0.0)):
        pl, _ = ground_plant()
        x = list(pl.x)
        x[IDX['u']] = 5.0
        pl.set_state(x)
        pl.run(ActuatorCommand(brake_left=bl, brake_right=br), 1.0)
        rates[name] = pl.state.omega_b[2]
        assert pl.actuators.brake_left == bl and pl.actuators.brake_right == br
    assert rates['right'] > 0.02 and rates['left'] < -0.02
    assert rates['right'] == pytest.approx(-rates['left'], rel=1e-6)
    assert abs(rates['none']) < 1e-9


def test_touchdown_at_65kt_1mps_sink_rolls_out_without_bounce():
    """Flaps LDG, idle, 6 deg pitch, 1 m/s sink onto the mains; elevator holds the attitude for
    2 s, then the nose comes down and the brakes go on at 3 s."""
    pl, tp = ground_plant()
    x = list(pl.x)
    th, V, gam = math.radians(6.0), 34.0, math.radians(-1.7)
    x[IDX['down']] = tp.x[IDX['down']] - 0.5
    x[6:10] = [float(v) for v in frames.quat_from_euler(0.0, th, 0.0)]
    x[IDX['u']], x[IDX['w']] = V * math.cos(th - gam), V * math.sin(th - gam)
    x[IDX['flap']] = 1.0
    pl.set_state(x)
    t_td, nz_max, bounced = None, 0.0, False
    for _ in range(3000):
        s = pl.state
        held = t_td is None or pl.t_s - t_td < 2.0
        de = min(0.2, max(-0.27, 3.0 * (s.euler[1] - th) + 0.8 * s.omega_b[1])) if held else 0.0
        br = 1.0 if t_td is not None and pl.t_s - t_td > 3.0 else 0.0
        pl.step(ActuatorCommand(elevator=de, flaps=1.0, brake_left=br, brake_right=br))
        st = pl.struts_m
        if t_td is None and max(st) > 0.0:
            t_td = pl.t_s
            assert st[0] == 0.0                          # mains first
        if t_td is not None:
            bounced = bounced or (st[1] == 0.0 and st[2] == 0.0)
            nz_max = max(nz_max, -pl.state.f_b[2] / G)
            if pl.state.vel_ned[0] < 0.1:
                break
    print(f'touchdown: peak nz {nz_max:.2f}, stopped {pl.x[0]:.0f} m after {pl.t_s:.1f} s')
    assert t_td is not None and not bounced
    assert 1.2 < nz_max < 2.6
    assert pl.state.vel_ned[0] < 0.1 and all(v > 0.0 for v in pl.struts_m)
    assert abs(pl.x[1]) < 0.01


def test_flight_trim_and_linearisation_have_no_ground():
    """trim_level at sea level (the CG at the ground plane's height) is a flight trim."""
    from plant_sim_node.linearize import linearize
    tp = trim_level(P, 50.0, 0.0)
    assert tp.residual < 1e-6
    linearize(P, tp).modes()
    m = PlantModel(P, ground_alt_m=None)
    assert m.pd_contact == math.inf
