"""TrajectoryGenerator.rejoin / loiter_here: re-planning for the auto-flight modes.

The aircraft is a kinematic point mass at constant ground speed V0 that follows the trajectory
data (feedforward chi_T_dot, gamma_T_dot plus feedback on dy, dz) or flies a heading hold; the
wind estimate passed to the generator only sizes the radii.  Rejoined trajectories start at the
aircraft (dy = dz = 0, chi_T = course, zero curvature) at its present altitude; the climb or
descent back to the plan's altitude runs on the capture leg.
"""
import math

import numpy as np
import pytest

from autoflight_common.frames import wrap_pi
from traj_gen_node import geometry as geo
from traj_gen_node.generator import GeneratorConfig, TrajectoryGenerator

from traj_gen_node.plan import FlightPlan, Waypoint

V0 = 90.0 * 1852.0 / 3600.0
KT = 1852.0 / 3600.0
RATE = math.radians(5.0)
WIND = np.array([0.0, -15.0 * KT, 0.0])      # 15 kt from the east (sizes the radii)
DT = 0.2


def wp(n, e, alt, i, **kw):
    return Waypoint(north_m=float(n), east_m=float(e), alt_m=float(alt), index=i, **kw)


def plan_of(wps, start=None):
    return FlightPlan(name='replan', airspeed_kt=90.0, origin=None, start=start, waypoints=wps)


def square_plan():
    """Fly-bys with climbs, a fly-over and a final loiter."""
    return plan_of([wp(0, 0, 1000, 0), wp(6000, 0, 1100, 1), wp(6000, 6000, 1100, 2),
                    wp(1000, 7000, 1000, 3, type='fly_over'),
                    wp(-1000, 2000, 1000, 4, type='loiter', turns=1.0)])


class PointMass:
    """Point mass (n, e, h, chi, gamma) at ground speed V0."""

    def __init__(self, pos_ned, chi, gamma=0.0):
        self.p = np.array(pos_ned, dtype=float)
        self.chi, self.gamma = float(chi), float(gamma)

    @property
    def vel(self):
        c = math.cos(self.gamma)
        return V0 * np.array([c * math.cos(self.chi), c * math.sin(self.chi),
                              -math.sin(self.gamma)])

    def step(self, chi_dot, gamma_dot, dt=DT):
        self.p = self.p + self.vel * dt
        self.chi = wrap_pi(self.chi + chi_dot * dt)
        self.gamma += gamma_dot * dt

    def follow(self, d, dt=DT):
        """Course/flight-path command from the trajectory data (L1-like feedback)."""
        chi_c = d.chi_T - math.atan(d.dy / 150.0)
        gam_c = d.gamma_T + math.atan(d.dz / 300.0)
        self.step(d.chi_T_dot + 0.5 * wrap_pi(chi_c - self.chi),
                  d.gamma_T_dot + 0.5 * (gam_c - self.gamma), dt)


def fly(gen, ac, t, t_end, stop=True):
    """Follow gen's trajectory from t to t_end (or completion); rows of (t, pos, data)."""
    rows = []
    d = gen.update(t, ac.p, ac.vel, WIND, V0)
    rows.append((t, ac.p.copy(), d, gen.next_waypoint))
    while t < t_end - 1e-9 and not (stop and d.complete):
        ac.follow(d)
        t += DT
        d = gen.update(t, ac.p, ac.vel, WIND, V0)
        rows.append((t, ac.p.copy(), d, gen.next_waypoint))
    return t, rows


def heading_hold(gen, ac, t, duration, chi_hold, vs_mps, level_s=0.0):
    """Heading hold (3 deg/s) with a vertical speed, level for the last level_s; the generator
    is updated as the node does (its footpoint moves on)."""
    ac.gamma = math.asin(vs_mps / V0)
    t_end = t + duration
    d = None
    while t < t_end - 1e-9:
        if t >= t_end - level_s:
            ac.gamma = 0.0
        ac.step(max(-RATE * 0.6, min(RATE * 0.6, 0.3 * wrap_pi(chi_hold - ac.chi))), 0.0)
        t += DT
        d = gen.update(t, ac.p, ac.vel, WIND, V0)
    heading_hold.last = d
    return t


def start_flight(plan, t_end):
    gen = TrajectoryGenerator(plan, GeneratorConfig())
    w0, w1 = plan.waypoints[0], plan.waypoints[1]
    ac = PointMass(w0.pos_ned, math.atan2(w1.east_m - w0.east_m, w1.north_m - w0.north_m))
    t, rows = fly(gen, ac, 0.0, t_end)
    return gen, ac, t, rows


def poly_dist(pts, ref):
    """Distance of each point of pts (N, 2) from the polyline ref (M, 2)."""
    a, b = ref[:-1], ref[1:]
    ab = b - a
    L2 = np.maximum(np.sum(ab * ab, axis=1), 1e-12)
    out = np.empty(len(pts))
    for i0 in range(0, len(pts), 200):
        p = pts[i0:i0 + 200, None, :]
        u = np.clip(np.sum((p - a) * ab, axis=2) / L2, 0.0, 1.0)
        q = a + u[..., None] * ab
        out[i0:i0 + 200] = np.min(np.linalg.norm(p - q, axis=2), axis=1)
    return out


def assert_starts_at_aircraft(new, d, ac):
    """The new trajectory starts at the aircraft, on its course and its flight-path angle
    (the start's ``gamma_rad``; then levelled off), with zero curvature."""
    assert abs(d.dy) < 1e-6 and abs(d.dz) < 1e-6 and abs(d.dx) < 1e-6
    assert abs(wrap_pi(d.chi_T - ac.chi)) < 1e-9
    assert d.gamma_T == pytest.approx(new.plan.start.get('gamma_rad', 0.0), abs=1e-12)
    assert abs(d.chi_T_dot) < 1e-9
    assert np.allclose(new.path_points(20.0)[0], ac.p, atol=1e-6)
    n, e, chi, k = new.segments[0].start_state()
    assert (n, e) == pytest.approx(tuple(ac.p[:2]), abs=1e-6) and k == 0.0


def assert_g2(gen):
    segs = gen.segments
    for a, b in zip(segs[:-1], segs[1:]):
        ea, sb = a.end_state(), b.start_state()
        assert math.hypot(ea[0] - sb[0], ea[1] - sb[1]) < 1e-6
        assert abs(wrap_pi(ea[2] - sb[2])) < 1e-9
        assert abs(ea[3] - sb[3]) < 1e-12


@pytest.fixture(scope='module')
def reference():
    """The undisturbed square plan, flown to completion (its whole path is planned)."""
    gen, ac, t, rows = start_flight(square_plan(), 2000.0)
    assert rows[-1][2].complete
    return gen, rows


# --------------------------------------------------------------------------- rejoin

@pytest.mark.parametrize('chi_hold_deg,vs_mps,hold_s,level_s,dz_max', [
    (90.0, -3.5, 40.0, 5.0, 1.0),       # levelled off before the rejoin
    (-60.0, 4.0, 40.0, 0.0, 1.0)])      # still climbing: the trajectory levels off from it
def test_rejoin_after_heading_hold_flies_the_rest_of_the_plan(reference, chi_hold_deg, vs_mps,
                                                              hold_s, level_s, dz_max):
    ref, ref_rows = reference
    gen, ac, t, _ = start_flight(square_plan(), 40.0)
    assert gen.next_waypoint.index == 1
    p_dep = ac.p.copy()
    t = heading_hold(gen, ac, t, hold_s, math.radians(chi_hold_deg), vs_mps, level_s)
    d_old = heading_hold.last                   # off the plan: 500-1500 m, > 100 m in height
    assert 500.0 < abs(d_old.dy) < 1500.0 and abs(d_old.dz) > 100.0
    assert abs(ac.p[2] - p_dep[2]) > 100.0
    assert gen.next_waypoint.index == 1
    ac_gamma0 = ac.gamma
    new = gen.rejoin(t, ac.p, ac.vel)
    assert new is not gen and not new.complete
    assert [w.index for w in new.plan.waypoints] == [1, 2, 3, 4]
    assert new.plan.start == pytest.approx({'north_m': ac.p[0], 'east_m': ac.p[1],
                                            'alt_m': -ac.p[2], 'heading_rad': ac.chi,
                                            'gamma_rad': ac.gamma})
    assert new.warnings == []
    # wind estimate kept: the capture radius uses V_a + |w| although no wind was passed yet
    assert new.planned['start_turn_radius_m'] == pytest.approx((V0 + 15.0 * KT) / RATE)
    t, rows = fly(new, ac, t, t + 2500.0)
    assert_starts_at_aircraft(new, rows[0][2], ac=PointMass(rows[0][1], new.plan.start[
        'heading_rad']))
    assert_g2(new)
    d_last = rows[-1][2]
    assert d_last.complete and d_last.segment_kind == 'loiter'
    assert not any(r[2].complete for r in rows[:-1])
    # flyable from the present state: the point mass stays on the new trajectory
    assert max(abs(r[2].dy) for r in rows) < 5.0
    assert max(abs(r[2].dz) for r in rows) < dz_max
    # remaining waypoints in order, with their types
    seq = [r[3].index for r in rows if r[3] is not None]
    assert seq[0] == 1 and seq[-1] == 4 and np.all(np.diff(seq) >= 0)
    assert set(seq) == {1, 2, 3, 4}
    assert [(tr['waypoint'], tr['type']) for tr in new.planned['turns']] == \
        [(1, 'fly_by'), (2, 'fly_by'), (3, 'fly_over')]
    # altitude: from the present altitude and flight-path angle (no jump in either), levelled
    # off at the vertical rate limit in the capture turn, back to the plan's 1100 m from the
    # capture leg on (done by the end of the turn at waypoint 1), the plan's 1000 m at the end
    alt = np.array([-r[2].ref_pos_ned[2] for r in rows])
    assert alt[0] == pytest.approx(new.plan.start['alt_m'])
    assert rows[0][2].gamma_T == pytest.approx(ac_gamma0, abs=1e-9)
    m0 = math.tan(ac_gamma0)
    gain = 0.5 * m0 * m0 / new._planner._vert_accel(V0 + 15.0 * KT)
    i_leg = next(i for i, s in enumerate(new.segments) if s.kind == 'leg')
    cap = np.array([a for a, r in zip(alt, rows) if r[2].segment < i_leg])
    assert len(cap) and np.allclose(cap[-1], new.plan.start['alt_m'] + gain) and \
        np.all(np.diff(cap) >= -1e-9)
    i2 = next(i for i, r in enumerate(rows) if r[3].index == 2)
    assert alt[i2] == pytest.approx(1100.0)
    assert alt[-1] == pytest.approx(1000.0)
    # after waypoint 1 the path is the original plan's: on the ideal leg 1 -> 2 ...
    ref_pts, new_pts = ref.path_points(10.0)[:, :2], new.path_points(10.0)[:, :2]
    dist = poly_dist(new_pts, ref_pts)
    far = np.nonzero(dist > 0.05)[0]
    tail = far[-1] + 1
    w = [np.array([x.north_m, x.east_m]) for x in square_plan().waypoints]
    closest = [int(np.argmin(np.linalg.norm(new_pts - c, axis=1))) for c in w[1:4]]
    mid12 = int(np.argmin(np.linalg.norm(new_pts - 0.5 * (w[1] + w[2]), axis=1)))
    assert closest[0] < tail < mid12 < closest[1] < closest[2]
    # ... with the same turns and the same loiter circle
    for a, b in zip(new.planned['turns'][1:], ref.planned['turns'][1:]):
        assert a['radius_m'] == pytest.approx(b['radius_m']) and \
            a['delta_deg'] == pytest.approx(b['delta_deg'])
    c_new, c_ref = new.segments[-1].center, ref.segments[-1].center
    assert np.allclose(c_new, c_ref, atol=1e-6)
    assert new.planned['loiter_radius_m'] == pytest.approx(ref.planned['loiter_radius_m'])


def test_rejoin_skips_a_waypoint_closer_than_a_turn_radius():
    gen, ac, t, _ = start_flight(square_plan(), 40.0)
    ac.p[:2] = [5700.0, 200.0]                 # 360 m from waypoint 1, heading east
    ac.chi = math.pi / 2
    new = gen.rejoin(t, ac.p, ac.vel)
    assert [w.index for w in new.plan.waypoints] == [2, 3, 4]
    assert any('waypoint 1' in s and 'skipped' in s for s in new.warnings)
    t, rows = fly(new, ac, t, t + 2500.0)
    assert_starts_at_aircraft(new, rows[0][2], PointMass(rows[0][1], math.pi / 2))
    assert rows[-1][2].complete and max(abs(r[2].dy) for r in rows) < 5.0


def test_rejoin_close_to_the_last_waypoint_does_not_raise():
    plan = plan_of([wp(0, 0, 1000, 0), wp(5000, 0, 1000, 1)])
    gen, ac, t, _ = start_flight(plan, 20.0)
    for pos, chi in (((4900.0, 150.0), 0.0), ((5100.0, 0.0), math.pi), ((5000.2, 0.0), 0.0)):
        ac.p[:2], ac.chi = pos, chi
        new = gen.rejoin(t, ac.p, ac.vel)
        d = new.update(t, ac.p, ac.vel, WIND, V0)
        assert abs(d.dy) < 1e-6 and abs(d.dz) < 1e-6
        if pos == (5000.2, 0.0):
            assert new.complete                   # over the last waypoint: complete
        else:
            _, rows = fly(new, PointMass(ac.p, chi), t, t + 600.0)
            assert rows[-1][2].complete


def test_rejoin_in_the_final_loiter_flies_the_remaining_turns(reference):
    ref, _ = reference
    R = ref.planned['loiter_radius_m']
    gen, ac, t, rows = start_flight(square_plan(), 2000.0)
    t_entry = next(r[0] for r in rows if r[2].segment_kind == 'loiter')
    # fly 0.4 of the final loiter (1 turn) again
    gen, ac, t, rows = start_flight(square_plan(), t_entry + 0.4 * 2 * math.pi * R / V0)
    assert rows[-1][2].segment_kind == 'loiter' and not rows[-1][2].complete
    assert gen.next_waypoint.index == 4
    # undisturbed: continues on (nearly) the same circle, re-centred for a tangential entry
    new0 = gen.rejoin(t, ac.p, ac.vel)
    assert 'tangential entry' in new0.warnings[0]
    assert_starts_at_aircraft(new0, new0.update(t, ac.p, ac.vel, WIND, V0), ac)
    assert np.linalg.norm(np.array(new0.segments[-1].center) - ref.segments[-1].center) < 0.25 * R
    # displaced outwards on a new course, 150 m lower: back onto the plan's circle
    t = heading_hold(gen, ac, t, 35.0, ac.chi - math.radians(100.0), -4.5)
    assert 500.0 < np.linalg.norm(ac.p[:2] - ref.segments[-1].center) - R < 1500.0
    new = gen.rejoin(t, ac.p, ac.vel)
    rest = new.plan.waypoints[0]
    assert [w.index for w in new.plan.waypoints] == [4] and rest.type == 'loiter'
    # 0.6 turns left, less what the footpoint moved on during the heading hold
    assert 0.5 < rest.turns < 0.6 and new.warnings == []
    t0 = t
    t, rows = fly(new, ac, t, t + 1500.0)
    assert_starts_at_aircraft(new, rows[0][2], PointMass(rows[0][1], new.plan.start[
        'heading_rad']))
    assert rows[-1][2].complete and max(abs(r[2].dy) for r in rows) < 5.0
    assert np.allclose(new.segments[-1].center, ref.segments[-1].center, atol=1e-6)
    # the rest of the turns flown on the circle after its entry
    tl = [r[0] for r in rows if r[2].segment_kind == 'loiter']
    assert tl[-1] - tl[0] == pytest.approx(rest.turns * 2 * math.pi * R / V0, abs=2 * DT)
    assert -rows[-1][2].ref_pos_ned[2] == pytest.approx(1000.0) and t > t0


def test_rejoin_in_a_duration_loiter_keeps_the_remaining_time():
    plan = plan_of([wp(0, 0, 1000, 0), wp(4000, 0, 1000, 1, type='loiter', duration_s=200.0),
                    wp(0, -3000, 1000, 2), wp(-3000, -3000, 1000, 3)])
    gen, ac, t, rows = start_flight(plan, 150.0)
    t_entry = next(r[0] for r in rows if r[2].segment_kind == 'loiter')
    t = heading_hold(gen, ac, t, 30.0, ac.chi + math.radians(90.0), 0.0)
    new = gen.rejoin(t, ac.p, ac.vel)
    rest = new.plan.waypoints[0]
    assert rest.index == 1 and rest.turns is None
    assert rest.duration_s == pytest.approx(200.0 - (t - t_entry), abs=1e-6)
    t, rows = fly(new, ac, t, t + 1500.0)
    assert rows[-1][2].complete
    seq = [r[3].index for r in rows if r[3] is not None]
    assert seq[0] == 1 and seq[-1] == 3 and np.all(np.diff(seq) >= 0)
    # the loiter is reached (left) when its exit clothoid begins
    assert rows[seq.index(2)][2].segment_kind == 'loiter_exit'
    tl = [r[0] for r in rows if r[2].segment_kind == 'loiter']
    R = new.planned['loiter_radius_m']
    assert rest.duration_s <= tl[-1] - tl[0] <= rest.duration_s + 2 * math.pi * R / V0


def test_next_waypoint_bookkeeping(reference):
    """A fly-by is reached when its turn ends, a fly-over when it is overflown."""
    ref, rows = reference
    seq = [r[3].index for r in rows]
    assert seq[0] == 1 and np.all(np.diff(seq) >= 0) and seq[-1] == 4
    kinds = [r[2].segment_kind for r in rows]
    for k in (2, 3):            # after the fly-bys at 1 and 2: first sample on the next leg
        i = seq.index(k)
        assert kinds[i - 1] == 'clothoid_out' and kinds[i] in ('leg', 'climb', 'descent')
    for (t, p, d, nxt) in rows:
        if d.segment_kind == 'intercept':         # inside the fly-over manoeuvre at 3
            assert nxt.index == 4
    w3 = square_plan().waypoints[3]
    i = seq.index(4)
    assert np.linalg.norm(rows[i][1][:2] - [w3.north_m, w3.east_m]) < V0 * DT + 1.0
    assert kinds[i] == 'clothoid_in' and kinds[i - 1] in ('leg', 'climb', 'descent')


@pytest.mark.parametrize('last', ['fly_by', 'loiter'])
def test_rejoin_after_completion_is_complete(last):
    kw = {'type': 'loiter', 'turns': 0.5} if last == 'loiter' else {}
    plan = plan_of([wp(0, 0, 1000, 0), wp(4000, 0, 1000, 1), wp(4000, 3000, 1000, 2, **kw)])
    gen, ac, t, rows = start_flight(plan, 1000.0)
    assert gen.complete
    new = gen.rejoin(t, ac.p, ac.vel)
    assert new.complete
    assert gen.next_waypoint is None if last == 'fly_by' else gen.next_waypoint.index == 2
    d = new.update(t, ac.p, ac.vel, WIND, V0)
    assert d.complete
    assert_starts_at_aircraft(new, d, ac)
    t, rows = fly(new, ac, t, t + 200.0, stop=False)
    assert all(r[2].complete for r in rows) and max(abs(r[2].dy) for r in rows) < 5.0
    if last == 'loiter':           # keeps circling (nearly) the final loiter
        assert rows[-1][2].segment_kind == 'loiter'
        c = np.array(new.segments[-1].center)
        assert np.linalg.norm(c - [4000.0, 3000.0]) < 0.25 * new.planned['loiter_radius_m']
    else:                          # straight on from the present state
        assert {r[2].segment_kind for r in rows} == {'leg'}
        assert all(abs(wrap_pi(r[2].chi_T - rows[0][2].chi_T)) < 1e-9 for r in rows)
    # and again, after displacement (complete generator of a complete generator)
    again = new.rejoin(t, ac.p + np.array([900.0, -700.0, 100.0]), ac.vel)
    assert again.complete


def test_replan_with_given_wind_estimate():
    """wind_ned_est / tas_mps override the kept estimates (radii from V_a + |w|)."""
    gen, ac, t, _ = start_flight(square_plan(), 30.0)
    w40 = np.array([40.0 * KT, 0.0, 0.0])
    new = gen.rejoin(t, ac.p + np.array([0.0, 1500.0, 0.0]), ac.vel, wind_ned_est=w40)
    assert new.planned['start_turn_radius_m'] == pytest.approx((V0 + 40.0 * KT) / RATE)
    lh = gen.loiter_here(t, ac.p, ac.vel, wind_ned_est=w40, tas_mps=V0 + 5.0)
    assert lh.planned['loiter_radius_m'] == pytest.approx((V0 + 5.0 + 40.0 * KT) / RATE)
    # the old generator is left as it was
    assert gen.planned['start_turn_radius_m'] is None and gen.next_waypoint.index == 1


def test_rejoin_before_the_first_update_flies_the_whole_plan():
    plan = square_plan()
    gen = TrajectoryGenerator(plan)
    pos = np.array([-1500.0, 800.0, -900.0])
    new = gen.rejoin(0.0, pos, np.array([0.0, -V0, 0.0]))
    assert [w.index for w in new.plan.waypoints] == [0, 1, 2, 3, 4]
    assert new.next_waypoint.index == 0


def test_rejoin_never_raises():
    """Random present states along the plan: continuous start, completes."""
    rng = np.random.default_rng(7)
    plan = plan_of([wp(0, 0, 1000, 0), wp(4000, 0, 1100, 1), wp(4000, 4000, 1000, 2),
                    wp(0, 4500, 1000, 3, type='fly_over'),
                    wp(-1500, 1000, 1000, 4, type='loiter', turns=0.3)])
    gen, ac, t, rows = start_flight(plan, 1200.0)
    for k in range(12):
        t, p, d, _ = rows[int(rng.integers(0, len(rows)))]
        # a generator in that state: refly the first part (the footpoint state matters)
        g, a, t, _ = start_flight(plan, t)
        pos = a.p + np.array([*rng.uniform(-1500.0, 1500.0, 2), rng.uniform(-200.0, 200.0)])
        chi = rng.uniform(-math.pi, math.pi)
        pm = PointMass(pos, chi)
        new = g.rejoin(t, pm.p, pm.vel)
        d0 = new.update(t, pm.p, pm.vel, WIND, V0)
        assert abs(d0.dy) < 1e-6 and abs(d0.dz) < 1e-6
        _, rr = fly(new, pm, t, t + 2500.0)
        assert rr[-1][2].complete, (k, new.warnings)
        assert_g2(new)


# --------------------------------------------------------------------------- loiter_here

@pytest.mark.parametrize('direction,radius_m', [('right', None), ('left', None),
                                                ('right', 800.0)])
def test_loiter_here(direction, radius_m):
    gen, ac, t, _ = start_flight(square_plan(), 30.0)
    t = heading_hold(gen, ac, t, 30.0, ac.chi + math.radians(45.0), -2.0)
    new = gen.loiter_here(t, ac.p, ac.vel, radius_m=radius_m, direction=direction)
    R = radius_m or (V0 + 15.0 * KT) / RATE       # 5 deg/s at V_a + |w| (wind kept)
    assert new.planned['loiter_radius_m'] == pytest.approx(R)
    lw = new.plan.waypoints[0]
    assert lw.type == 'loiter' and lw.direction == direction
    # held where the descent of 2 m/s levels off at the vertical rate limit, below the present
    m0 = math.tan(new.plan.start['gamma_rad'])
    assert m0 < 0.0
    a = new._planner._vert_accel(V0 + 15.0 * KT)
    assert lw.alt_m == pytest.approx(-ac.p[2] - 0.5 * m0 * m0 / a)
    c = np.array([lw.north_m, lw.east_m])
    # the centre is abeam on the turn side, about R + p away
    rel = c - ac.p[:2]
    side = -math.sin(ac.chi) * rel[0] + math.cos(ac.chi) * rel[1]
    assert side * (1.0 if direction == 'right' else -1.0) == pytest.approx(R, rel=0.01)
    t, rows = fly(new, ac, t, t + 600.0, stop=False)     # more than 1.5 turns
    d0 = rows[0][2]
    assert_starts_at_aircraft(new, d0, PointMass(rows[0][1], new.plan.start['heading_rad']))
    assert not new.warnings and not any(r[2].complete for r in rows)
    dist = np.array([np.linalg.norm(r[2].ref_pos_ned[:2] - c) for r in rows])
    kinds = [r[2].segment_kind for r in rows]
    assert set(kinds) <= {'leg', 'loiter_entry', 'loiter', 'descent'}    # (the level-off)
    on = np.array([k == 'loiter' for k in kinds])
    assert np.all(np.abs(dist[on] - R) < 1e-6)
    # entry clothoid: starts R + p abeam and m before the centre, ends on the circle
    L = geo.clothoid_length(V0 + 15.0 * KT, R, math.radians(15.0), 1.0, 3.0)
    p, m = geo.clothoid_shift(R, L)
    assert np.all(dist[~on] <= math.hypot(R + p, m + 0.01) + 1e-6)
    assert np.all(dist[~on] >= R - 1e-6)
    alt = np.array([-r[2].ref_pos_ned[2] for r in rows])
    level = np.array([r[2].gamma_T == 0.0 for r in rows])
    assert level[-1] and np.all(np.diff(alt) <= 1e-9) and np.allclose(alt[level], lw.alt_m)
    # (the path levels off from the point mass's 2 m/s descent: it follows within 1 m)
    assert max(abs(r[2].dy) for r in rows) < 5.0 and max(abs(r[2].dz) for r in rows) < 1.0
    kappa = (1.0 if direction == 'right' else -1.0) / R
    assert new.segments[-1].kappa(0.0) == pytest.approx(kappa)


def test_loiter_here_rejects_a_bad_direction():
    gen, ac, t, _ = start_flight(square_plan(), 5.0)
    with pytest.raises(ValueError):
        gen.loiter_here(t, ac.p, ac.vel, direction='up')
