"""The takeoff / landing geometry: continuity, rates consistent with the curve, and deviations
with traj_gen's definitions."""
import math
import os
import sys

import numpy as np
import pytest

from traj_gen_node.config import GeneratorConfig
from traj_gen_node.footpoint import FootpointTracker
from traj_gen_node.geometry import Line, VerticalProfile
from traj_gen_node.outputs import OutputAssembler
from takeoff_landing_node.profile import LandingProfile, SlopeBlend, TrajectoryOnProfile
from traj_gen_node.runway import parse_blocks

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from tola_testutil import PLAN

TO, LD = parse_blocks(PLAN)
RWY = LD.runway


def gamma(prof, S):
    return math.atan(prof.eval(S)[1])


def test_landing_profile_continuous():
    p = LandingProfile(LD, 1.0)
    e = 1e-7
    for S in (p.x_flare,):
        a, b = p.eval(S - e), p.eval(S + e)
        assert a[0] == pytest.approx(b[0], abs=1e-5)           # height
        assert a[1] == pytest.approx(b[1], abs=1e-6)           # slope
        assert gamma(p, S - e) == pytest.approx(gamma(p, S + e), abs=1e-6)
    # glide path through the aim point at the glide-path angle, over the threshold at TCH
    assert p.eval(LD.aim_point_m - 1000.0)[0] - p.h_ground == pytest.approx(
        1000.0 * math.tan(math.radians(3.0)))
    assert p.wheel_height(0.0) == pytest.approx(LD.threshold_crossing_height_m)
    # flare entry at the flare height, touchdown at zero wheel height with the touchdown sink
    assert p.wheel_height(p.x_flare) == pytest.approx(LD.flare_height_m)
    h, h1, *_ = p.eval(p.x_td - e)
    assert h - p.h_ground == pytest.approx(0.0, abs=1e-5)
    assert -h1 * p.v == pytest.approx(LD.touchdown_sink_mps, rel=1e-5)
    # the flare obeys h_dot = -(z - z_c) / tau at the ground speed v
    for S in np.linspace(p.x_flare, p.x_td, 7)[:-1]:
        z, z1 = p.wheel_height(S), p.eval(S)[1]
        assert z1 * p.v == pytest.approx(-(z - p.zc) / p.tau, rel=1e-9)
    # height and slope monotone through the flare; the runway after touchdown
    S = np.linspace(p.x_flare - 200, p.x_td, 400)
    hs = [p.eval(s)[0] for s in S]
    assert all(np.diff(hs) < 0)
    assert p.eval(p.x_td + 10.0)[:2] == (p.h_ground, 0.0)


def test_slope_blend_continuous():
    b = SlopeBlend.for_rate(300.0, 201.0, 0.0, math.tan(math.radians(7.0)), 40.0,
                            math.radians(3.0))
    e = 1e-7
    for S in (b.S0, b.S0 + b.L):
        lo, hi = b.eval(S - e), b.eval(S + e)
        for k in range(3):                 # h, h', h'' (gamma, gamma_dot) continuous
            assert lo[k] == pytest.approx(hi[k], abs=1e-5), (S, k)
    assert b.eval(b.S0 + b.L + 100)[1] == pytest.approx(math.tan(math.radians(7.0)))
    # the peak gamma rate at 40 m/s is about the 3 deg/s asked
    S = np.linspace(b.S0, b.S0 + b.L, 2001)
    g = np.array([gamma(b, s) for s in S])
    rate = np.max(np.gradient(g, S)) * 40.0
    assert math.degrees(rate) == pytest.approx(3.0, rel=0.05)


@pytest.mark.parametrize('which,S', [('landing', -2000.0), ('landing', 200.0),
                                     ('landing', 300.0), ('landing', 380.0),
                                     ('blend', 350.0), ('blend', 420.0)])
def test_gamma_dot_consistent_with_curve(which, S):
    """On the curve, flying along it at V: gamma_T_dot = d gamma / dS * S_dot (numerical)."""
    if which == 'landing':
        prof = LandingProfile(LD, 1.0)
    else:
        prof = SlopeBlend.for_rate(300.0, 201.0, 0.0, 0.12, 40.0, math.radians(3.0))
    tr = TrajectoryOnProfile(RWY)
    tr.set_profile(prof)
    V = 42.0
    h, h1 = prof.eval(S)[:2]
    g = math.atan(h1)
    pos = np.array(RWY.to_ned(S, 0.0, h - RWY.elevation_m))
    c, s = math.cos(RWY.heading_rad), math.sin(RWY.heading_rad)
    vel = np.array([V * math.cos(g) * c, V * math.cos(g) * s, -V * math.sin(g)])
    td, Sd = tr.assemble(0.0, pos, vel)
    assert td.dy == pytest.approx(0.0, abs=1e-6) and td.dz == pytest.approx(0.0, abs=1e-6)
    assert td.dx == pytest.approx(0.0, abs=1e-6) and td.dx_dot == pytest.approx(0.0, abs=1e-6)
    assert Sd == pytest.approx(V * math.cos(g), rel=1e-6)
    assert td.gamma_T == pytest.approx(g)
    ds = 1e-3
    dgds = (gamma(prof, S + ds) - gamma(prof, S - ds)) / (2 * ds)
    assert td.gamma_T_dot == pytest.approx(dgds * Sd, rel=1e-4, abs=1e-9)
    assert td.chi_T == pytest.approx(RWY.heading_rad)


def test_deviations_as_traj_gen_on_a_descending_leg():
    """A straight descending leg: traj_gen's profile, footpoint and outputs vs the glide path
    of LandingProfile at the same slope, same aircraft state -> same dy, dz, dy_dot, dz_dot."""
    p = LandingProfile(LD, 1.0)
    m = p.tg
    a = 1e-3
    S_a = -5000.0
    vp = VerticalProfile(p.eval(S_a)[0] - m * m / (2 * a))
    vp.add_climb(S_a, S_a + 10.0, p.h_ground - 10.0, a, max_slope=m)
    seg = Line((RWY.north_m, RWY.east_m), RWY.heading_rad, 1e5)
    seg.S0 = 0.0
    cfg = GeneratorConfig()
    ft = FootpointTracker([seg], vp)
    oa = OutputAssembler(vp, cfg)
    mine = TrajectoryOnProfile(RWY, cfg)
    mine.set_profile(p)
    rng = np.random.default_rng(3)
    for _ in range(20):
        x = rng.uniform(-3000.0, -500.0)
        y = rng.uniform(-50.0, 50.0)
        dh = rng.uniform(-30.0, 30.0)
        h = p.eval(x)[0] - RWY.elevation_m + dh
        pos = np.array(RWY.to_ned(x, y, h))
        vel = rng.uniform(-5.0, 5.0, 3) + np.array([40 * math.cos(RWY.heading_rad),
                                                    40 * math.sin(RWY.heading_rad), 2.0])
        acc = tuple(rng.uniform(-1, 1, 3))
        ft.start(pos[0], pos[1], -pos[2])
        ft.track(pos[0], pos[1], -pos[2])
        ref = oa.assemble(0.0, seg, 0, ft.s, *pos, *vel, acc, False)
        td, Sd = mine.assemble(0.0, pos, vel, acc)
        for k in ('dx', 'dy', 'dz', 'dx_dot', 'dy_dot', 'dz_dot', 'chi_T', 'gamma_T',
                  'gamma_T_dot', 'chi_T_dot'):
            assert getattr(td, k) == pytest.approx(getattr(ref, k), abs=1e-6), k
        assert Sd == pytest.approx(oa.Sdot, rel=1e-9)
        # the signs by hand: right of the path -> dy > 0 (= y), below -> dz > 0
        assert td.dy == pytest.approx(y, abs=1e-6)
        assert td.dz == pytest.approx(-dh * math.cos(math.atan(m)), abs=1e-6)
