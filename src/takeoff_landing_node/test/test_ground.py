"""Signs and phase overrides of the ground law."""
import math

import pytest

from takeoff_landing_node.ground import GROUND_CMD_NAMES, GroundInputs, GroundLaw
from takeoff_landing_node.phases import (APPROACH, CLIMB_OUT, FLARE, GO_AROUND, ROLLOUT, ROTATE,
                                         ROUTE, STOPPED, TAKEOFF_ROLL)


def test_right_of_centre_line_steers_left():
    law = GroundLaw()
    nw, rud, ail = law.steering(GroundInputs(dy=5.0))
    assert nw < 0.0          # nose wheel + turns right: negative turns left
    assert rud > 0.0         # rudder + is nose-left
    assert ail == 0.0
    nw2, rud2, _ = law.steering(GroundInputs(dy=-5.0))
    assert nw2 > 0.0 and rud2 < 0.0


def test_drifting_right_and_heading_right_steer_left():
    law = GroundLaw()
    assert law.steering(GroundInputs(dy_dot=1.0))[0] < 0.0
    assert law.steering(GroundInputs(heading_err=math.radians(5.0)))[0] < 0.0


def test_crosswind_from_the_left():
    """Wind blowing to the right (from the left): left wing down (aileron < 0), right rudder
    against the weathercocking into the wind (rudder < 0)."""
    nw, rud, ail = GroundLaw().steering(GroundInputs(crosswind=5.0))
    assert ail < 0.0 and rud < 0.0 and nw == 0.0
    _, rud, ail = GroundLaw().steering(GroundInputs(crosswind=-5.0))
    assert ail > 0.0 and rud > 0.0


def test_limits():
    nw, rud, ail = GroundLaw().steering(GroundInputs(dy=1e4, crosswind=1e4))
    assert abs(nw) == pytest.approx(math.radians(30.0))
    assert abs(ail) == pytest.approx(math.radians(20.0))


def test_phase_overrides():
    law = GroundLaw(takeoff_flaps=0.0, landing_flaps=1.0, go_around_flaps=0.5)
    air_only = {'throttle_left', 'throttle_right', 'flaps'}
    for phase, thr, flaps in ((CLIMB_OUT, 1.0, 0.0), (GO_AROUND, 1.0, 0.5),
                              (FLARE, 0.0, 1.0)):
        c = law.command(phase, GroundInputs(dy=3.0, height_m=3.5), 0.01)
        assert set(c) == set(GROUND_CMD_NAMES)
        assert {k for k, v in c.items() if not math.isnan(v)} == air_only, phase
        assert c['throttle_left'] == thr and c['flaps'] == flaps
    c = law.command(APPROACH, GroundInputs(height_m=50.0), 0.01)
    assert math.isnan(c['throttle_left']) and c['flaps'] == 1.0     # autothrust flies
    assert law.command(APPROACH, GroundInputs(height_m=4.0), 0.01)['throttle_left'] == 0.0
    assert all(math.isnan(v) for v in law.command(ROUTE, GroundInputs(), 0.01).values())
    for phase in (TAKEOFF_ROLL, ROTATE, ROLLOUT, STOPPED):
        c = law.command(phase, GroundInputs(dy=2.0), 0.01)
        assert all(math.isfinite(v) for v in c.values()), phase
        assert c['nose_wheel'] < 0.0
    roll = law.command(TAKEOFF_ROLL, GroundInputs(), 0.01)
    assert roll['brake_left'] == roll['brake_right'] == 0.0 and roll['throttle_left'] == 1.0
    assert roll['elevator'] < 0.0                                   # slight nose-up relief
    assert law.command(STOPPED, GroundInputs(), 0.01)['brake_left'] == 1.0


def test_rotate_pitches_up():
    c = GroundLaw().command(ROTATE, GroundInputs(theta=0.0), 0.01)
    assert c['elevator'] < 0.0                                      # trailing edge up
    c = GroundLaw().command(ROTATE, GroundInputs(theta=math.radians(12.0)), 0.01)
    assert c['elevator'] > 0.0


def test_brakes_pi():
    law = GroundLaw()
    b0 = law.command(ROLLOUT, GroundInputs(accel=0.0), 0.1)['brake_left']
    b1 = law.command(ROLLOUT, GroundInputs(accel=0.0), 0.1)['brake_left']
    assert 0.0 < b0 < b1 <= 1.0              # too little deceleration: more brake
    law2 = GroundLaw()
    assert law2.command(ROLLOUT, GroundInputs(accel=-4.0), 0.1)['brake_left'] == 0.0


def test_decrab_in_the_last_metres_of_the_flare():
    """Below decrab_height_m the flare's rudder yaws the nose onto the runway heading: nose
    right of it (heading error > 0) -> rudder > 0 (trailing edge left, nose left)."""
    law = GroundLaw()
    above = law.command(FLARE, GroundInputs(heading_err=0.1, phi=0.05, height_m=2.0), 0.01)
    assert math.isnan(above['rudder']) and math.isnan(above['aileron'])   # the controllers'
    assert law.command(FLARE, GroundInputs(heading_err=0.1, height_m=0.8), 0.01)['rudder'] > 0.0
    assert law.command(FLARE, GroundInputs(heading_err=-0.1, height_m=0.8), 0.01)['rudder'] < 0.0
    # ... and holds the wings level: right wing down (phi > 0) -> left aileron (< 0)
    c = law.command(FLARE, GroundInputs(heading_err=0.1, phi=0.05, height_m=0.8), 0.01)
    assert c['aileron'] == pytest.approx(-law.g.decrab_k_phi * 0.05)
    assert math.isnan(c['elevator']) and math.isnan(c['nose_wheel'])      # the flare's own


def test_crosswind_aileron_fades_with_speed_and_wings_are_held_level():
    slow = GroundLaw().steering(GroundInputs(crosswind=5.0, airspeed_mps=5.0))[2]
    fast = GroundLaw().steering(GroundInputs(crosswind=5.0, airspeed_mps=36.0))[2]
    assert slow < fast < 0.0 and abs(fast) < 0.15 * abs(slow)
    # right wing down (phi > 0) on the wheels: left aileron (< 0)
    assert GroundLaw().steering(GroundInputs(phi=0.05, airspeed_mps=36.0))[2] < 0.0
