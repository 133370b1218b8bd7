"""The phase machine on synthetic state sequences."""
import os
import sys

import pytest

from autoflight_common.units import KT_TO_MPS
from takeoff_landing_node.phases import (APPROACH, CLIMB_OUT, FLARE, GO_AROUND, ROLLOUT, ROTATE,
                                         ROUTE, STOPPED, TAKEOFF_ROLL, PhaseInputs, PhaseMachine)
from traj_gen_node.runway import parse_blocks

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from tola_testutil import PLAN

TO, LD = parse_blocks(PLAN)
ON = (0.05, 0.1, 0.1)
OFF = (0.0, 0.0, 0.0)
MAINS = (0.0, 0.02, 0.0)
V_APP = LD.approach_airspeed_kt * KT_TO_MPS


def run(m, seq, dt=0.1, t0=0.0):
    out = []
    for k, kw in enumerate(seq):
        out.append(m.update(PhaseInputs(t0 + k * dt, **kw)))
    return out


def test_takeoff_sequence():
    m = PhaseMachine(TO, LD)
    assert m.phase == TAKEOFF_ROLL
    vr = TO.rotation_airspeed_kt * KT_TO_MPS
    seq = [dict(cas_mps=v, height_m=0.0, struts=ON) for v in (0.0, 10.0, 30.0, vr - 0.1)]
    assert run(m, seq)[-1] == TAKEOFF_ROLL
    assert m.update(PhaseInputs(1.0, vr + 0.01, 0.0, struts=ON)) == ROTATE
    assert m.update(PhaseInputs(1.1, vr + 1, 0.0, struts=(0.0, 0.01, 0.01))) == ROTATE
    # lift-off: no weight on any wheel for liftoff_confirm_s (0.2 s)
    assert m.update(PhaseInputs(1.2, vr + 2, 0.1, struts=OFF)) == ROTATE
    assert m.update(PhaseInputs(1.3, vr + 2, 0.3, struts=OFF)) == ROTATE
    assert m.update(PhaseInputs(1.4, vr + 2, 0.5, struts=OFF)) == CLIMB_OUT
    assert m.update(PhaseInputs(5.0, vr + 5, 119.0, struts=OFF)) == CLIMB_OUT
    assert m.update(PhaseInputs(5.1, vr + 5, 120.0, struts=OFF)) == ROUTE
    assert [t[2] for t in m.transitions] == [ROTATE, CLIMB_OUT, ROUTE]


def test_no_gear_never_on_ground():
    m = PhaseMachine(TO, LD, initial=ROTATE)
    run(m, [dict(cas_mps=40.0, height_m=0.0, struts=None)] * 3)
    assert m.phase == CLIMB_OUT          # struts None: never on the ground
    assert PhaseInputs(0, 0, 0, struts=None).any_wheel is False


def test_route_to_approach_on_final_only():
    m = PhaseMachine(TO, LD, initial=ROUTE)
    # beyond the threshold, heading the other way, too far out: stays in the route
    for kw in (dict(x_m=500.0), dict(x_m=-3000.0, track_err_rad=3.1), dict(x_m=-9000.0),
               dict(x_m=-3000.0, y_m=400.0)):
        assert m.update(PhaseInputs(0.0, V_APP, 300.0, **kw)) == ROUTE
    assert m.update(PhaseInputs(0.0, V_APP, 300.0, x_m=-5900.0, y_m=20.0)) == APPROACH


def test_landing_sequence():
    m = PhaseMachine(TO, LD, initial=APPROACH)
    seq = [dict(cas_mps=V_APP, height_m=h, struts=OFF) for h in (200.0, 100.0, 61.0, 30.0,
                                                                 6.5)]
    assert run(m, seq)[-1] == APPROACH
    assert m.update(PhaseInputs(1.0, V_APP, 5.99, struts=OFF)) == FLARE
    assert m.update(PhaseInputs(1.1, V_APP, 0.2, struts=OFF)) == FLARE
    assert m.update(PhaseInputs(1.2, V_APP, 0.0, struts=MAINS)) == ROLLOUT
    assert m.update(PhaseInputs(5.0, 10.0, 0.0, ground_speed_mps=0.6, struts=ON)) == ROLLOUT
    assert m.update(PhaseInputs(9.0, 0.0, 0.0, ground_speed_mps=0.4, struts=ON)) == STOPPED
    assert [t[2] for t in m.transitions] == [FLARE, ROLLOUT, STOPPED]


@pytest.mark.parametrize('kw', [dict(dy_m=12.0), dict(dy_m=-12.0), dict(dz_m=9.0),
                                dict(dz_m=-9.0), dict(cas_mps=V_APP - 6 * KT_TO_MPS),
                                dict(cas_mps=V_APP + 16 * KT_TO_MPS)])
def test_automatic_go_around_below_dh(kw):
    base = dict(cas_mps=V_APP, height_m=40.0, struts=OFF)
    m = PhaseMachine(TO, LD, initial=APPROACH)
    out = run(m, [dict(base, **kw)] * 8)       # 0.7 s of a trip (confirm 0.5 s)
    assert out[4] == APPROACH and out[-1] == GO_AROUND
    assert m.transitions[-1][3].startswith('below DH')
    # climbing out of the go-around to the handover height: the route again
    assert m.update(PhaseInputs(9.0, V_APP, 130.0)) == ROUTE


@pytest.mark.parametrize('kw', [dict(dy_m=40.0), dict(dz_m=-20.0), dict(cas_mps=20.0)])
def test_no_go_around_above_dh(kw):
    m = PhaseMachine(TO, LD, initial=APPROACH)
    out = run(m, [dict(dict(cas_mps=V_APP, height_m=61.0, struts=OFF), **kw)] * 20)
    assert set(out) == {APPROACH}


def test_trip_must_persist():
    m = PhaseMachine(TO, LD, initial=APPROACH)
    seq = [dict(cas_mps=V_APP, height_m=40.0, dy_m=12.0 if k % 3 else 0.0) for k in range(30)]
    assert set(run(m, seq)) == {APPROACH}


def test_commanded_go_around():
    m = PhaseMachine(TO, LD, initial=FLARE)
    assert m.command_go_around()
    assert m.update(PhaseInputs(0.0, V_APP, 3.0)) == GO_AROUND
    m = PhaseMachine(TO, LD, initial=ROLLOUT)
    assert not m.command_go_around()
    m = PhaseMachine(TO, LD, initial=APPROACH)
    assert m.command_go_around() and m.update(PhaseInputs(0.0, V_APP, 300.0)) == GO_AROUND
