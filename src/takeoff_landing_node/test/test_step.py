"""TakeoffLandingStep.on_msgs on messages made by codec (the lockstep round trip)."""
import math
import os
import sys

import numpy as np
import pytest
import yaml

from autoflight_common import codec, frames
from autoflight_common.modes import ModeCommand, STANDBY
from autoflight_common.params import ConfigError
from autoflight_common.state import ACTUATOR_NAMES, GROUND_ACTUATOR_NAMES, ActuatorCommand, \
    AircraftState, AirData
from autoflight_common.units import KT_TO_MPS
from takeoff_landing_node.phases import PHASES
from takeoff_landing_node.step import SCHEMA, TRAJ_OUT_NAMES, TakeoffLandingStep

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from tola_testutil import PLAN, plan

RWY = PLAN['takeoff']['runway']
HDG = math.radians(RWY['heading_deg'])


def msgs(stamp_ns, x, y, h, V, cas, struts, wind=(0.0, 0.0, 0.0), gamma=0.0, mode=None,
         theta=0.0):
    """The inputs of one stamp for an aircraft at runway-frame (x, y, h) flying V along the
    runway heading (h: reference point above the runway)."""
    c, s = math.cos(HDG), math.sin(HDG)
    n = RWY['north_m'] + x * c - y * s
    e = RWY['east_m'] + x * s + y * c
    pos = np.array([n, e, -(RWY['elevation_m'] + h)])
    vel = np.array([V * math.cos(gamma) * c, V * math.cos(gamma) * s, -V * math.sin(gamma)])
    q = np.array(frames.quat_from_euler(HDG, theta, 0.0))
    st = AircraftState(stamp_ns * 1e-9, pos, vel, q, np.zeros(3), np.array([0.0, 0.0, -9.81]))
    odom, imu = codec.state_to_cdr(st, stamp_ns)
    air = AirData(stamp_ns * 1e-9, V, cas, 0.05, 0.0, 0.5 * 1.2 * cas * cas, 98000.0, 1.2,
                  286.0)
    m = {'odom': odom, 'imu': imu, 'air': codec.air_data_to_cdr(air, stamp_ns, wind),
         'act': codec.actuators_to_cdr(ActuatorCommand(), stamp_ns, struts)}
    if mode is not None:
        m['mode'] = codec.mode_cmd_to_cdr(mode, stamp_ns)
    return m


def decode(out, stamp_ns):
    d = dict(out)
    assert set(d) == {'traj', 'ground_cmd'}
    assert codec.decode_stamp(d['traj']) == stamp_ns == codec.decode_stamp(d['ground_cmd'])
    td, extra = codec.cdr_to_trajectory(d['traj'])          # traj_gen's reader takes it
    _, named = codec.cdr_to_named(d['traj'])
    assert tuple(named) == TRAJ_OUT_NAMES
    _, g = codec.cdr_to_named(d['ground_cmd'])
    assert tuple(g) == ACTUATOR_NAMES + GROUND_ACTUATOR_NAMES
    return td, extra, PHASES[int(named['phase'])], g


def params(**kw):
    return dict({'plan_yaml': yaml.safe_dump(PLAN)}, **kw)


def test_schema_declares_the_parameters():
    names = {p.name for p in SCHEMA.params}
    for n in ('plan_file', 'plan_yaml', 'initial_phase', 'outer_rate_hz', 'modes',
              'ground.k_y', 'go_around.max_dy_m', 'cg_height_m', 'aircraft.mass_kg'):
        assert n in names, n


def test_takeoff_round_trip():
    step = TakeoffLandingStep(params())
    dt = 10_000_000
    ON = (0.05, 0.1, 0.1)
    td, ex, phase, g = decode(step.on_msgs(0, msgs(0, 0.0, 2.0, 1.0, 0.0, 0.0, ON)), 0)
    assert phase == 'takeoff_roll' and ex['active']
    assert td.dy == pytest.approx(2.0, abs=1e-6) and td.dz == pytest.approx(0.0, abs=1e-6)
    assert td.gamma_T == 0.0 and td.chi_T == pytest.approx(HDG)
    assert g['throttle_left'] == g['throttle_right'] == 1.0
    assert g['brake_left'] == 0.0 and g['nose_wheel'] < 0.0 and g['flaps'] == 0.0
    assert ex['airspeed_cmd_mps'] == pytest.approx(82 * KT_TO_MPS)
    vr = 70.0 * KT_TO_MPS
    for k in range(1, 200):       # (the rotation is decided on the low-passed CAS)
        _, _, phase, _ = decode(step.on_msgs(k * dt, msgs(k * dt, 150.0, 0.0, 1.0, vr + 0.5,
                                                          vr + 0.5, ON)), k * dt)
        if phase == 'rotate':
            break
    k0 = k
    assert phase == 'rotate'
    # lift-off (no weight on the wheels for 0.2 s), then in the air: throttle and flaps only
    for k in range(k0 + 1, k0 + 29):
        out = step.on_msgs(k * dt, msgs(k * dt, 150.0 + k, 0.0, 1.5, vr + 1, vr + 1,
                                        (0.0, 0.0, 0.0), gamma=0.02))
    td, ex, phase, g = decode(out, k * dt)
    assert phase == 'climb_out' and ex['active']
    assert {k for k, v in g.items() if not math.isnan(v)} == {'throttle_left',
                                                              'throttle_right', 'flaps'}
    assert td.gamma_T >= 0.0
    k += 1
    out = step.on_msgs(k * dt, msgs(k * dt, 900.0, 0.0, 125.0, 42.0, 42.0, (0.0,) * 3))
    td, ex, phase, g = decode(out, k * dt)
    assert phase == 'route' and not ex['active']
    assert all(math.isnan(v) for v in g.values())


def test_landing_round_trip_and_go_around():
    step = TakeoffLandingStep(params(initial_phase='approach'))
    v = 82.0 * KT_TO_MPS
    gp = math.radians(3.0)
    aim = 15.24 / math.tan(gp)
    x = -1000.0
    h = (aim - x) * math.tan(gp) + 1.0 + 3.0          # 3 m above the glide path
    td, ex, phase, g = decode(step.on_msgs(0, msgs(0, x, -4.0, h, v, v, None, gamma=-gp)), 0)
    assert phase == 'approach' and ex['active']
    assert td.dz < 0.0 and td.dz == pytest.approx(-3.0 * math.cos(gp), abs=1e-6)
    assert td.dy == pytest.approx(-4.0, abs=1e-6)
    assert td.gamma_T == pytest.approx(-gp)
    assert math.isnan(g['throttle_left']) and g['flaps'] == 1.0
    assert math.isnan(g['nose_wheel'])
    assert step.command_go_around()
    td, ex, phase, g = decode(step.on_msgs(10_000_000, msgs(10_000_000, x + 0.4, -4.0, h, v, v,
                                                            None, gamma=-gp)), 10_000_000)
    assert phase == 'go_around' and g['throttle_left'] == 1.0 and g['flaps'] == 0.5
    # the go-around path starts at the approach path's height and slope (no step)
    assert td.gamma_T == pytest.approx(-gp, abs=1e-3)
    assert td.dz == pytest.approx(-3.0 * math.cos(gp), abs=0.05)


def test_mode_without_trajectory_inactive():
    step = TakeoffLandingStep(params())
    out = step.on_msgs(0, msgs(0, 0.0, 0.0, 1.0, 0.0, 0.0, (0.1, 0.1, 0.1),
                               mode=ModeCommand(STANDBY)))
    _, ex, phase, g = decode(out, 0)
    assert phase == 'takeoff_roll' and not ex['active']
    assert all(math.isnan(v) for v in g.values())


def test_bad_plan_is_one_config_error():
    bad = plan(landing={'runway': dict(RWY, length_m=300.0), 'glide_path_deg': 9})
    with pytest.raises(ConfigError) as ei:
        TakeoffLandingStep({'plan_yaml': yaml.safe_dump(bad)})
    assert 'landing.glide_path_deg' in str(ei.value) and 'landing.runway.length_m' in str(
        ei.value)
    with pytest.raises(ConfigError, match='plan_file'):
        TakeoffLandingStep({})


def test_plan_file(tmp_path):
    p = tmp_path / 'plan.yaml'
    p.write_text(yaml.safe_dump(PLAN))
    step = TakeoffLandingStep({'plan_file': str(p)})
    assert step.phase == 'takeoff_roll' and step.landing is not None


def test_final_approach_fix_on_the_glide_path():
    step = TakeoffLandingStep(params())
    n, e, alt = step.final_approach_fix()
    x, y, h = step.landing.runway.to_runway(n, e, -alt)
    assert x == pytest.approx(-6000.0) and y == pytest.approx(0.0, abs=1e-9)
    aim = 15.24 / math.tan(math.radians(3.0))
    assert h == pytest.approx((aim + 6000.0) * math.tan(math.radians(3.0)) + 1.0)


def _fly(step, k0, n, x, h, V, struts_of, gamma_of=lambda x: 0.0, accel=0.0, dt_ns=20_000_000):
    """Fly n stamps along the centre line on the module's own reference (a kinematic aircraft
    at the footpoint's height); returns the decoded outputs and the end state."""
    outs = []
    for k in range(k0, k0 + n):
        g = gamma_of(x)
        out = step.on_msgs(k * dt_ns, msgs(k * dt_ns, x, 0.0, h, V, V, struts_of(h, V), gamma=g))
        td, ex, phase, cmd = decode(out, k * dt_ns)
        outs.append((x, h, td, ex, phase, cmd))
        ref_h = -td.ref_pos_ned[2] - RWY['elevation_m']
        dt = dt_ns * 1e-9
        x += V * math.cos(td.gamma_T) * dt
        h = ref_h + V * math.sin(td.gamma_T) * dt
        V = max(0.0, V + accel * dt)
    return outs, x, h, V


def test_landing_kinematic_run_to_a_stop():
    """Approach on the glide path -> flare at the flare height -> rollout at main-wheel contact
    (struts when the wheels reach the runway) -> stopped; gamma_T continuous into the flare."""
    step = TakeoffLandingStep(params(initial_phase='approach'))
    v = step.landing.approach_tas_mps
    gp = math.radians(3.0)
    aim = step.landing.aim_point_m
    x = -600.0
    h = (aim - x) * math.tan(gp) + 1.0

    def struts(h, V=None):
        return (0.0, 0.02, 0.02) if h - 1.0 <= 1e-3 else (0.0, 0.0, 0.0)

    outs, x, h, V = _fly(step, 0, 1400, x, h, v, struts)
    phases = [o[4] for o in outs]
    assert phases[0] == 'approach'
    i_f = phases.index('flare')
    i_r = phases.index('rollout')
    assert i_f < i_r
    assert outs[i_f][1] - 1.0 == pytest.approx(step.landing.flare_height_m, abs=0.2)
    gam = [o[2].gamma_T for o in outs[:i_r]]
    assert max(abs(b - a) for a, b in zip(gam, gam[1:])) < math.radians(0.2)   # no step
    assert all(abs(o[2].dz) < 0.05 and abs(o[2].dy) < 1e-6 for o in outs[:i_r])
    # the flare's sink rate at touchdown
    assert -math.sin(outs[i_r - 1][2].gamma_T) * v == pytest.approx(
        step.landing.touchdown_sink_mps, abs=0.05)
    # in the air: throttle idle below the retard height, flaps LDG; on the ground also brakes
    assert outs[i_f][5]['throttle_left'] == 0.0 and math.isnan(outs[i_f][5]['brake_left'])
    ro = outs[i_r][5]
    assert ro['throttle_left'] == 0.0 and 0.0 <= ro['brake_left'] <= 1.0
    assert outs[i_r][2].V_K_F_dot == pytest.approx(-2.5)
    # decelerate at 2.5 m/s^2 on the runway to a stop
    outs, *_ = _fly(step, 1400, 1000, x, h, V, struts, accel=-2.5)
    phases = [o[4] for o in outs]
    assert phases[-1] == 'stopped' and outs[-1][5]['brake_left'] == 1.0
    assert [t[2] for t in step.transitions] == ['flare', 'rollout', 'stopped']


def test_takeoff_kinematic_run_to_handover():
    step = TakeoffLandingStep(params())
    ON, OFF = (0.05, 0.1, 0.1), (0.0, 0.0, 0.0)
    vr = 70.0 * KT_TO_MPS

    def struts(h, V=0.0):
        # the rotation keeps the runway's profile: the (kinematic) aircraft flies off at Vr
        return ON if h - 1.0 <= 0.05 and V < vr else OFF

    outs, x, h, V = _fly(step, 0, 700, 0.0, 1.0, 0.0, struts, accel=3.0)
    phases = [o[4] for o in outs]
    assert phases[0] == 'takeoff_roll' and 'rotate' in phases
    assert phases[-1] == 'climb_out'
    # the vy is reached... keep the speed and climb to the handover height
    outs2, *_ = _fly(step, 700, 3000, x, h, 42.0, struts)
    phases = [o[4] for o in outs + outs2]
    assert phases[-1] == 'route'
    assert [t[2] for t in step.transitions] == ['rotate', 'climb_out', 'route']
    gam = [o[2].gamma_T for o in outs + outs2 if o[4] != 'route']
    assert max(abs(b - a) for a, b in zip(gam, gam[1:])) < math.radians(0.2)  # smooth rotation
    assert max(gam) == pytest.approx(math.radians(step.takeoff.climb_gamma_deg), rel=1e-3)
    assert outs2[-1][3]['active'] is False
