"""The JSBSim plant on the ground (jsbsim_plant / jsbsim_trim / jsbsim_adapter): the ground
channels of ActuatorCommand (flaps, brakes, nose-wheel steering), the strut compressions, the
start at rest on the gear (``trim_jsbsim_on_ground``) and the take-off roll."""
import math

import numpy as np
import pytest

pytest.importorskip('jsbsim')

from autoflight_common.state import ActuatorCommand
from plant_sim_node.jsbsim_adapter import GROUND_PROPS, KT, JSBSimModel, gear_info
from plant_sim_node.jsbsim_plant import JSBSimPlant
from plant_sim_node.jsbsim_trim import trim_jsbsim, trim_jsbsim_on_ground

LB = 0.45359237
FT = 0.3048
#: maximum take-off weights [kg]: C172P 2400 lb (POH), C310 5500 lb
MTOW_KG = {'c172p': 2400.0 * LB, 'c310': 5500.0 * LB}
#: rotation speeds [KCAS]: C172P Vr 55 kt; C310 ~85 kt
VR_KT = {'c172p': 55.0, 'c310': 85.0}
#: C172P POH, short-field take-off, flaps 10 deg, 2400 lb, sea level, 15 C (between the 10 C
#: 825 ft and 20 C 860 ft rows), paved dry runway, zero wind: ground roll [m]
POH_C172P_GROUND_ROLL_M = 845.0 * FT


def _plant(name, ground_alt_m=0.0, mass_kg=None, psi=0.0):
    tp = trim_jsbsim_on_ground(name, ground_alt_m, mass_kg=mass_kg)
    pl = JSBSimPlant(name, dt=0.01)
    pl.reset(tp, pos_ned=(0.0, 0.0, -tp.alt_m), psi=psi)
    return tp, pl


def _speed(pl):
    return float(math.hypot(*pl.state.vel_ned[:2]))


def _take_off_cmd(pl, name, flaps=0.0):
    """Full throttle, brakes off, nose wheel straight, elevator pulled (-10 deg) from VR_KT on;
    the pilot's feet and hands: rudder on the heading (north), ailerons wings level (without
    the rudder the c172p veers ~35 deg left over the roll: propeller torque and slipstream)."""
    psi, _, phi = pl.m.euler()
    err = (psi + math.pi) % (2.0 * math.pi) - math.pi
    pull = pl.air_data.cas_mps >= VR_KT[name] * KT
    return ActuatorCommand(elevator=math.radians(-10.0) if pull else 0.0, aileron=-phi,
                           rudder=2.0 * err, throttle_left=1.0, throttle_right=1.0, flaps=flaps)


def _take_off(name, mass_kg, flaps=0.0, t_max=60.0):
    """The take-off (``_take_off_cmd``) from rest at sea level: (ground roll along the track
    [m], CAS at lift-off [kt], time [s], plant, trim point); lift-off = all struts extended and
    no contact."""
    tp, pl = _plant(name, 0.0, mass_kg)
    roll = 0.0
    while pl.t_s < t_max:
        pl.step(_take_off_cmd(pl, name, flaps))
        roll += _speed(pl) * pl.dt
        if max(pl.struts_m) == 0.0 and not pl.weight_on_wheels:
            return roll, pl.air_data.cas_mps / KT, pl.t_s, pl, tp
    raise AssertionError(f'{name}: no lift-off within {t_max} s')


@pytest.mark.parametrize('name', ['c172p', 'c310'])
def test_ground_properties_and_gear_of_the_models(name):
    g = gear_info(name)
    assert g['names'] == ('NOSE', 'LEFT_MAIN', 'RIGHT_MAIN')
    assert (g['nose'], g['left'], g['right']) == (0, 1, 2)
    assert g['max_steer_rad'] == pytest.approx(math.radians(10.0))
    x, y = ([loc[i] for loc in g['location_in']] for i in (0, 1))
    assert x[0] < x[1] == x[2] and y[1] < 0.0 < y[2]
    m = JSBSimModel(name)
    cat = {p.split(' ')[0] for p in m.f.get_property_catalog()}
    for prop in list(GROUND_PROPS.values()) + ['fcs/flap-pos-norm', 'fcs/steer-pos-deg',
                                               'position/terrain-elevation-asl-ft']:
        assert prop in cat, prop


@pytest.mark.parametrize('name', ['c172p', 'c310'])
def test_at_rest_on_the_ground_for_10_s(name):
    tp, pl = _plant(name, ground_alt_m=300.0, psi=math.radians(30.0))
    ex = tp.extra
    assert ex['ground'] and ex['ground_alt_m'] == 300.0
    assert 0.5 < ex['h_cg_agl_m'] < 2.5
    assert tp.alt_m == pytest.approx(300.0 + ex['h_cg_agl_m'])
    assert pl.fdm['position/terrain-elevation-asl-ft'] * FT == pytest.approx(300.0)
    assert tp.command.brake_left == tp.command.brake_right == 1.0
    assert min(pl.m.rpm()) > 500.0               # engines running at idle
    p0 = pl.state.pos_ned.copy()
    assert p0[2] == pytest.approx(-tp.alt_m, abs=1e-6)
    assert math.degrees(pl.m.euler()[0]) == pytest.approx(30.0, abs=1e-6)
    for _ in range(1000):
        pl.step(tp.command)
    drift = np.linalg.norm(pl.state.pos_ned - p0)
    assert drift < 0.1, drift
    assert all(s > 0.005 for s in pl.struts_m), pl.struts_m
    assert pl.weight_on_wheels
    assert min(pl.m.rpm()) > 500.0
    assert pl.struts_m == pytest.approx(ex['struts_m'], abs=2e-3)
    assert pl.actuators.brake_left == pl.actuators.brake_right == 1.0


def test_ground_start_rejects_a_down_other_than_the_settled_one():
    tp = trim_jsbsim_on_ground('c172p', 100.0)
    pl = JSBSimPlant('c172p', dt=0.01)
    with pytest.raises(ValueError, match='settled'):
        pl.reset(tp, pos_ned=(0.0, 0.0, -100.0))


def test_c172p_take_off_roll_at_max_weight_vs_poh():
    roll0, vlof0, t0, pl, tp = _take_off('c172p', MTOW_KG['c172p'])
    roll10, vlof10, _, _, _ = _take_off('c172p', MTOW_KG['c172p'], flaps=1.0 / 3.0)
    print(f'c172p 2400 lb SL: ground roll flaps 0 {roll0:.0f} m (lift-off {vlof0:.1f} KCAS, '
          f'{t0:.1f} s), flaps 10 {roll10:.0f} m ({vlof10:.1f} KCAS); POH (flaps 10) '
          f'{POH_C172P_GROUND_ROLL_M:.0f} m')
    assert VR_KT['c172p'] <= vlof0 < 65.0
    assert 0.7 * POH_C172P_GROUND_ROLL_M < roll10 < 1.5 * POH_C172P_GROUND_ROLL_M
    assert 0.7 * POH_C172P_GROUND_ROLL_M < roll0 < 1.5 * POH_C172P_GROUND_ROLL_M
    assert abs(pl.state.pos_ned[1]) < 10.0       # on the runway
    # it keeps flying: climbing away on full throttle
    h_lof = -pl.state.pos_ned[2]
    for _ in range(500):
        pl.step(_take_off_cmd(pl, 'c172p'))
        assert max(pl.struts_m) == 0.0
    assert -pl.state.pos_ned[2] > h_lof + 5.0


def test_c310_take_off_roll_at_max_weight():
    roll, vlof, t, _, _ = _take_off('c310', MTOW_KG['c310'])
    print(f'c310 5500 lb SL: ground roll {roll:.0f} m (lift-off {vlof:.1f} KCAS, {t:.1f} s)')
    assert VR_KT['c310'] <= vlof < 100.0
    assert 250.0 < roll < 700.0


def _roll_to(pl, kcas):
    while pl.air_data.cas_mps < kcas * KT:
        pl.step(ActuatorCommand(throttle_left=1.0, throttle_right=1.0))
        assert pl.t_s < 60.0


def test_c172p_brakes_stop_it_from_40_kt():
    dist = {}
    for brake in (1.0, 0.0):
        _, pl = _plant('c172p')
        _roll_to(pl, 40.0)
        p0, t0 = pl.state.pos_ned.copy(), pl.t_s
        while _speed(pl) > 0.1 and pl.t_s - t0 < 15.0:
            pl.step(ActuatorCommand(brake_left=brake, brake_right=brake))
        dist[brake] = (float(np.linalg.norm((pl.state.pos_ned - p0)[:2])), pl.t_s - t0, _speed(pl))
    d, t, v = dist[1.0]
    print(f'c172p braking from 40 KCAS: stopped in {t:.1f} s, {d:.0f} m; no brakes: '
          f'{dist[0.0][2]:.1f} m/s after {dist[0.0][1]:.0f} s')
    assert v <= 0.1 and t < 12.0 and d < 120.0
    assert dist[0.0][2] > 5.0                    # rolling on without brakes
    assert pl.weight_on_wheels


@pytest.mark.parametrize('sign', [1.0, -1.0])
def test_c172p_nose_wheel_turns_it_the_right_way(sign):
    _, pl = _plant('c172p')
    while _speed(pl) < 8.0:
        pl.step(ActuatorCommand(throttle_left=0.5, throttle_right=0.5))
    psi0 = pl.m.euler()[0]
    cmd = ActuatorCommand(throttle_left=0.3, throttle_right=0.3, nose_wheel=sign * 0.1)
    for _ in range(100):
        pl.step(cmd)
    dpsi = (pl.m.euler()[0] - psi0 + math.pi) % (2.0 * math.pi) - math.pi
    assert sign * pl.state.omega_b[2] > 0.2        # yaw rate to the commanded side
    assert sign * dpsi > math.radians(5.0)
    assert pl.actuators.nose_wheel == pytest.approx(sign * 0.1, abs=1e-9)
    assert pl.fdm[GROUND_PROPS['nose_wheel']] == pytest.approx(sign * 0.1 / math.radians(10.0))
    pl.step(ActuatorCommand(nose_wheel=sign * 1.0))     # clamped at the max steer angle
    assert pl.actuators.nose_wheel == pytest.approx(sign * math.radians(10.0), abs=1e-9)


@pytest.mark.parametrize('name', ['c172p', 'c310'])
def test_flaps_move(name):
    tp, pl = _plant(name)
    assert pl.actuators.flaps == 0.0
    cmd = ActuatorCommand(flaps=1.0, brake_left=1.0, brake_right=1.0)
    seen = []
    for _ in range(800):
        pl.step(cmd)
        seen.append(pl.actuators.flaps)
    assert 0.0 < seen[50] < 1.0                  # moving at the model's rate
    assert np.all(np.diff(seen) >= -1e-12)
    assert seen[-1] == pytest.approx(1.0)
    assert pl.fdm['fcs/flap-pos-deg'] > 25.0


def test_air_start_after_a_ground_start_is_the_air_start():
    """Same plant, ground then air start: terrain back at 0, c310 gear up, no contact; and the
    shared trim model is left as the air trim needs it."""
    for name in ('c172p', 'c310'):
        ref = trim_jsbsim(name, 50.0, 1000.0)
        tp, pl = _plant(name, ground_alt_m=400.0)
        air = trim_jsbsim(name, 50.0, 1000.0)
        assert air.throttle == pytest.approx(ref.throttle, abs=1e-12)
        assert air.elevator == pytest.approx(ref.elevator, abs=1e-12)
        pl.reset(air, pos_ned=(0.0, 0.0, -1000.0))
        assert pl.fdm['position/terrain-elevation-asl-ft'] == pytest.approx(0.0, abs=1e-6)
        if name == 'c310':
            assert pl.fdm['gear/gear-pos-norm'] == 0.0
        fresh = JSBSimPlant(name, dt=0.01)
        fresh.reset(air, pos_ned=(0.0, 0.0, -1000.0))
        for _ in range(200):
            pl.step(air.command)
            fresh.step(air.command)
        assert pl.struts_m == (0.0, 0.0, 0.0)
        # a JSBSim FDM reset is not history-free (engine temperatures...): a second air start
        # of one plant differs from a fresh plant's by ~1 cm after 2 s already
        np.testing.assert_allclose(pl.state.pos_ned, fresh.state.pos_ned, atol=0.1)
