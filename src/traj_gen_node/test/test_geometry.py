"""Geometry of the trajectory generation: segments, turns, projections, vertical profile."""
import math

import numpy as np
import pytest
from scipy.integrate import quad

from traj_gen_node import geometry as geo
from traj_gen_node.geometry import Arc, Clothoid, Line, VerticalProfile

R0 = 530.0
L0 = 139.0


def _angdiff(a, b):
    return math.remainder(a - b, 2.0 * math.pi)


# --------------------------------------------------------------------------- clothoid


@pytest.mark.parametrize('k0,k1,L,chi0', [
    (0.0, 1.0 / 530.0, 139.0, 0.3),
    (0.0, -1.0 / 300.0, 200.0, -2.0),
    (1.0 / 500.0, 0.0, 139.0, 1.0),
    (1.0 / 500.0, -1.0 / 300.0, 150.0, 3.0),
    (-2e-3, -1e-3, 80.0, -3.1),
])
def test_clothoid_against_numerical_integration(k0, k1, L, chi0):
    c = Clothoid((10.0, -20.0), chi0, k0, k1, L)
    sharp = (k1 - k0) / L

    def chi(u):
        return chi0 + k0 * u + 0.5 * sharp * u * u

    for s in np.concatenate([np.linspace(0.0, L, 23), [L * 0.3137, -3.0, L + 5.0]]):
        qn = quad(lambda u: math.cos(chi(u)), 0.0, s, epsabs=1e-12, epsrel=1e-12)[0]
        qe = quad(lambda u: math.sin(chi(u)), 0.0, s, epsabs=1e-12, epsrel=1e-12)[0]
        n, e, ch, k, dk = c.eval(float(s))
        assert abs(n - (10.0 + qn)) < 1e-7
        assert abs(e - (-20.0 + qe)) < 1e-7
        assert abs(ch - chi(s)) < 1e-12
        assert abs(k - (k0 + sharp * s)) < 1e-15
        assert dk == pytest.approx(sharp)
    n, e, ch, k = c.end_state()
    assert k == pytest.approx(k1)
    assert ch == pytest.approx(chi(L))


def _segments():
    return [Line((5.0, 7.0), 0.7, 800.0),
            Arc((0.0, 0.0), -1.2, 1.0 / 400.0, 900.0),
            Arc((100.0, 50.0), 2.5, -1.0 / 600.0, 1500.0),
            Clothoid((0.0, 0.0), 0.2, 0.0, 1.0 / 500.0, 150.0),
            Clothoid((-50.0, 30.0), -2.0, -1.0 / 500.0, 0.0, 150.0)]


@pytest.mark.parametrize('seg', _segments(), ids=lambda s: type(s).__name__ + s.kind)
def test_segment_derivatives_consistent(seg):
    """dp/ds = tangent, dchi/ds = kappa, dkappa/ds = dkappa (central differences)."""
    h = 1e-3
    for s in np.linspace(0.5, seg.length - 0.5, 17):
        p1, p0 = seg.position(s + h), seg.position(s - h)
        t = seg.tangent(s)
        assert np.allclose((p1 - p0) / (2 * h), t, atol=1e-7)
        assert (seg.chi(s + h) - seg.chi(s - h)) / (2 * h) == pytest.approx(seg.kappa(s), abs=1e-9)
        assert (seg.kappa(s + h) - seg.kappa(s - h)) / (2 * h) == pytest.approx(seg.dkappa(s),
                                                                               abs=1e-9)


@pytest.mark.parametrize('seg', _segments(), ids=lambda s: type(s).__name__ + s.kind)
def test_projection_perpendicular_and_locally_nearest(seg):
    rng = np.random.default_rng(1)
    for _ in range(60):
        s_true = rng.uniform(0.0, seg.length)
        off = rng.uniform(-150.0, 150.0)
        n, e, chi, k, _ = seg.eval(s_true)
        if k != 0.0 and off * k > 0.8:    # stay well away from the centre of curvature
            off = 0.8 / k * np.sign(off) * 0.5
        p = np.array([n - off * math.sin(chi), e + off * math.cos(chi)])
        for guess in (None, s_true + rng.uniform(-30.0, 30.0)):
            s = seg.project(p, guess)
            F = seg.position(s)
            t = seg.tangent(s)
            assert abs(np.dot(p - F, t)) < 1e-6
            assert s == pytest.approx(s_true, abs=1e-6)
            d0 = np.linalg.norm(p - F)
            for ds in (-2.0, -0.3, 0.3, 2.0):
                assert np.linalg.norm(p - seg.position(s + ds)) > d0


def test_arc_projection_unwraps_with_guess():
    a = Arc((0.0, 0.0), 0.0, 1.0 / 500.0, math.inf, 'loiter')
    circ = 2 * math.pi * 500.0
    s_true = 2.3 * circ
    p = a.position(s_true) * 1.0
    assert a.project(p, s_true - 40.0) == pytest.approx(s_true, abs=1e-6)


# --------------------------------------------------------------------------- turns


def _check_chain(segs, tol_p=1e-6):
    for a, b in zip(segs[:-1], segs[1:]):
        ea, sb = a.end_state(), b.start_state()
        assert math.hypot(ea[0] - sb[0], ea[1] - sb[1]) < tol_p
        assert abs(_angdiff(ea[2], sb[2])) < 1e-9
        assert abs(ea[3] - sb[3]) < 1e-12


@pytest.mark.parametrize('turn_deg', [3.0, 10.0, 14.9, 15.1, 30.0, 90.0, -90.0, 135.0, -160.0])
def test_fly_by_turn_tangent_continuous(turn_deg):
    chi1 = 0.4
    chi2 = chi1 + math.radians(turn_deg)
    wp = np.array([1000.0, -500.0])
    prev = wp - 3000.0 * np.array([math.cos(chi1), math.sin(chi1)])
    nxt = wp + 3000.0 * np.array([math.cos(chi2), math.sin(chi2)])
    segs = geo.fly_by_turn(prev, wp, nxt, R0, L0)
    d = geo.fly_by_distance(prev, wp, nxt, R0, L0)
    _check_chain(segs)
    pair = abs(math.radians(turn_deg)) <= L0 / R0
    assert len(segs) == (2 if pair else 3)
    assert [s.kind for s in segs][0] == 'clothoid_in' and segs[-1].kind == 'clothoid_out'
    # starts on the inbound leg, d before the waypoint, with the leg's course and zero curvature
    n, e, chi, k = segs[0].start_state()
    assert np.allclose([n, e], wp - d * np.array([math.cos(chi1), math.sin(chi1)]), atol=1e-9)
    assert abs(_angdiff(chi, chi1)) < 1e-12 and k == 0.0
    # ends on the outbound leg, d after the waypoint
    n, e, chi, k = segs[-1].end_state()
    assert np.allclose([n, e], wp + d * np.array([math.cos(chi2), math.sin(chi2)]), atol=1e-6)
    assert abs(_angdiff(chi, chi2)) < 1e-9 and abs(k) < 1e-15
    # curvature never beyond 1/R, sign = turn direction
    for sg in segs:
        for s in np.linspace(0, sg.length, 9):
            kk = sg.kappa(s)
            assert abs(kk) <= 1.0 / R0 + 1e-15
            assert kk * turn_deg >= 0.0
    if pair:
        assert segs[0].length == pytest.approx(L0) and segs[1].length == pytest.approx(L0)
        assert abs(segs[0].k1) == pytest.approx(abs(math.radians(turn_deg)) / L0)
    # the turn cuts the waypoint: the waypoint is not on the path, on the outside of the turn
    s_mid = segs[len(segs) // 2].length / 2
    mid = segs[len(segs) // 2].position(s_mid)
    assert 0.0 < np.linalg.norm(mid - wp) < d


def test_fly_by_distance_large_angle_and_min_leg():
    # 90 deg: d ~ R tan(45) + L/2 (plus a small clothoid correction)
    d = geo.fly_by_distance((0, -1000), (0, 0), (1000, 0), R0, L0)
    assert R0 + L0 / 2 - 1.0 < d < R0 + L0 / 2 + 5.0
    need = geo.min_leg_length((0, -1000), (0, 0), (1000, 0), (1000, 1000), R0, L0, R0, L0)
    assert need == pytest.approx(2 * d)
    assert geo.min_leg_length(None, (0, 0), (1000, 0), (1000, 1000), R0, L0, R0, L0) == \
        pytest.approx(d)
    with pytest.raises(ValueError):
        geo.fly_by_distance_angle(0.0, math.pi, R0, L0)


def test_clothoid_length_rule():
    V = 46.3
    R = V / math.radians(5.0)
    phi = math.atan(V * V / (9.80665 * R))
    L = geo.clothoid_length(V, R, math.radians(15.0), 1.0, 3.0)
    assert L == pytest.approx(V * max(phi / math.radians(15.0), 3.0))
    # roll-rate limited when the bank is large
    L2 = geo.clothoid_length(V, 150.0, math.radians(5.0), 1.0, 3.0)
    assert L2 == pytest.approx(V * math.atan(V * V / (9.80665 * 150.0)) / math.radians(5.0))


@pytest.mark.parametrize('turn_deg', [2.0, 40.0, 90.0, -120.0, 175.0])
def test_fly_over_passes_waypoint_and_rejoins(turn_deg):
    wp = (300.0, 200.0)
    chi1 = -0.5
    chi2 = chi1 + math.radians(turn_deg)
    segs, info = geo.fly_over_turns(wp, chi1, chi2, R0, L0, math.radians(45.0))
    _check_chain(segs)
    n, e, chi, k = segs[0].start_state()
    assert (n, e) == pytest.approx(wp) and abs(_angdiff(chi, chi1)) < 1e-12 and k == 0.0
    n, e, chi, k = segs[-1].end_state()
    off = -(n - wp[0]) * math.sin(chi2) + (e - wp[1]) * math.cos(chi2)
    ahead = (n - wp[0]) * math.cos(chi2) + (e - wp[1]) * math.sin(chi2)
    assert abs(off) < 1e-6 and ahead > 0.0
    assert abs(_angdiff(chi, chi2)) < 1e-9 and abs(k) < 1e-15
    assert info['theta'] > 0.0
    assert any(s.kind == 'intercept' for s in segs)


def test_clothoid_shift_enters_circle():
    """A clothoid started m before the tangent point of the (R+p) circle ends on the R circle,
    tangent to it, with its curvature."""
    p, m = geo.clothoid_shift(R0, L0)
    assert p == pytest.approx(L0 ** 2 / (24 * R0), rel=0.01)
    assert m == pytest.approx(L0 / 2, rel=0.01)
    centre = np.array([2000.0, 1000.0])
    for sg in (1.0, -1.0):
        chi, P1, P2 = geo.tangent_line((0.0, 0.0), 0.0, centre, sg * (R0 + p))
        u = np.array([math.cos(chi), math.sin(chi)])
        Q = np.array(P2) - m * u
        c = Clothoid(Q, chi, 0.0, sg / R0, L0)
        n, e, ch, k = c.end_state()
        arc = Arc((n, e), ch, k, 100.0)
        assert np.allclose(arc.center, centre, atol=1e-6)


def test_tangent_line_conditions():
    rng = np.random.default_rng(3)
    for _ in range(50):
        c1 = rng.uniform(-3000, 3000, 2)
        c2 = rng.uniform(-3000, 3000, 2)
        r1 = rng.choice([0.0, 400.0, -400.0])
        r2 = rng.choice([0.0, 600.0, -600.0])
        res = geo.tangent_line(c1, r1, c2, r2)
        if res is None:
            assert abs(r2 - r1) > np.linalg.norm(c2 - c1)
            continue
        chi, P1, P2 = res
        u = np.array([math.cos(chi), math.sin(chi)])
        nrm = np.array([-u[1], u[0]])
        assert np.linalg.norm(np.array(P1) - c1) == pytest.approx(abs(r1), abs=1e-6)
        assert np.linalg.norm(np.array(P2) - c2) == pytest.approx(abs(r2), abs=1e-6)
        d = np.array(P2) - np.array(P1)
        assert abs(np.dot(d, nrm)) < 1e-6 and np.dot(d, u) > 0.0
        # centres on the side of the turn direction (right for r > 0)
        assert np.dot(c1 - np.array(P1), nrm) == pytest.approx(r1, abs=1e-6)
        assert np.dot(c2 - np.array(P2), nrm) == pytest.approx(r2, abs=1e-6)


@pytest.mark.parametrize('psi_deg,target', [(180.0, (3000.0, 500.0)), (0.0, (3000.0, 500.0)),
                                            (90.0, (-2000.0, -3000.0)), (5.0, (3000.0, 0.0))])
def test_capture_turn_exit_line_hits_target(psi_deg, target):
    p0 = (0.0, 0.0)
    res = geo.capture_turn(p0, math.radians(psi_deg), target, 0.0, R0, L0)
    assert res is not None
    delta, segs = res
    _check_chain(segs)
    n, e, chi, k = segs[-1].end_state()
    v = np.array(target) - np.array([n, e])
    assert abs(-v[0] * math.sin(chi) + v[1] * math.cos(chi)) < 1e-6
    assert v[0] * math.cos(chi) + v[1] * math.sin(chi) > 0.0


def test_max_ground_speed_matches_sampling():
    rng = np.random.default_rng(5)
    for _ in range(200):
        Va = 46.3
        w = rng.uniform(0.0, 25.0) * np.array([math.cos(a := rng.uniform(-4, 4)), math.sin(a)])
        chi0 = rng.uniform(-4.0, 4.0)
        sweep = rng.uniform(-3.5, 3.5)
        brute = max(geo.ground_speed(Va, w, chi0 + u * sweep) for u in np.linspace(0, 1, 4001))
        assert geo.max_ground_speed(Va, w, chi0, sweep) == pytest.approx(brute, abs=1e-3)
        assert brute <= Va + np.linalg.norm(w) + 1e-9
    assert geo.max_ground_speed(46.3, (20.0, 0.0), 1.0, None) == pytest.approx(66.3)


# --------------------------------------------------------------------------- vertical


@pytest.mark.parametrize('dh,D', [(150.0, 4000.0), (-300.0, 4000.0), (50.0, 300.0),
                                  (400.0, 1500.0)])
def test_vertical_profile_smooth_climb(dh, D):
    a = 0.05 * 9.80665 / 46.3 ** 2
    prof = VerticalProfile(1000.0)
    info = prof.add_climb(500.0, 500.0 + D, 1000.0 + dh, a, math.tan(math.radians(10.0)))
    S_end = info['S_end']
    assert S_end >= 500.0 + D - 1e-9
    assert prof.eval(0.0)[:4] == (1000.0, 0.0, 0.0, 0.0)
    assert prof.eval(499.999)[0] == 1000.0
    assert prof.eval(S_end + 10.0)[0] == pytest.approx(1000.0 + dh)
    assert prof.eval(S_end + 10.0)[1] == 0.0
    S = np.linspace(400.0, S_end + 100.0, 4001)
    vals = np.array([prof.eval(x)[:3] for x in S])
    h, h1, h2 = vals.T
    assert np.all(np.abs(np.diff(h)) <= np.max(np.abs(h1)) * (S[1] - S[0]) + 1e-9)   # continuous
    assert np.max(np.abs(np.diff(h1))) <= a * (S[1] - S[0]) * 1.0001 + 1e-12        # h' continuous
    assert np.max(np.abs(h2)) <= a + 1e-15
    assert np.max(np.abs(h1)) <= math.tan(math.radians(10.0)) + 1e-12
    # h' = dh/dS
    hh = np.gradient(h, S)
    assert np.max(np.abs(hh[1:-1] - h1[1:-1])) < 1e-4
    if not info['extended']:
        assert S_end == pytest.approx(500.0 + D)


def test_vertical_profile_too_short_is_extended():
    a = 2e-4
    prof = VerticalProfile(0.0)
    info = prof.add_climb(0.0, 100.0, 200.0, a, math.tan(math.radians(10.0)))
    assert info['extended'] and info['S_end'] > 100.0
    assert prof.eval(info['S_end'])[0] == pytest.approx(200.0)


@pytest.mark.parametrize('m0', [0.12, -0.08])
def test_level_off_starts_on_the_slope_and_ends_level(m0):
    """A re-plan's profile: on the present slope at its start (and before it), h'' = -+a to
    level at m0^2 / (2 a) above (below) the start, then the climbs from there."""
    a = 0.002
    p = geo.VerticalProfile(1000.0)
    L = p.level_off(0.0, m0, a)
    assert L == pytest.approx(abs(m0) / a)
    h, h1, h2, _, _ = p.eval(0.0)
    assert (h, h1) == (1000.0, m0) and h2 == pytest.approx(-math.copysign(a, m0))
    assert p.eval(-1.0)[:2] == pytest.approx((1000.0 - m0, m0))
    gain = math.copysign(0.5 * m0 * m0 / a, m0)
    assert p.eval(L)[:2] == pytest.approx((1000.0 + gain, 0.0))
    assert p.end_altitude() == pytest.approx(1000.0 + gain)
    p.add_climb(2 * L, 2 * L + 3000.0, 1100.0, a)
    assert p.eval(1.5 * L)[:2] == pytest.approx((1000.0 + gain, 0.0))
    assert p.eval(2 * L + 5000.0)[0] == pytest.approx(1100.0)
    with pytest.raises(ValueError):
        p.level_off(0.0, 0.1, a)
