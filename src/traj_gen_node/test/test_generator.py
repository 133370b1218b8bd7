"""TrajectoryGenerator: footpoint, T-frame deviations and rates, online radii, completion."""
import math
import time

import numpy as np
import pytest

from autoflight_common.frames import T_TO
from traj_gen_node.generator import GeneratorConfig, TrajectoryGenerator

from traj_gen_node.plan import FlightPlan, Waypoint

V0 = 90.0 * 1852.0 / 3600.0
KT = 1852.0 / 3600.0


def wp(n, e, alt, i, **kw):
    return Waypoint(north_m=float(n), east_m=float(e), alt_m=float(alt), index=i, **kw)


def plan_of(wps, start=None, airspeed_kt=90.0):
    return FlightPlan(name='test', airspeed_kt=airspeed_kt, origin=None, start=start,
                      waypoints=wps)


def turns_and_climbs():
    return plan_of([wp(0, 0, 1000, 0), wp(4000, 0, 1150, 1), wp(4000, 3500, 1150, 2),
                    wp(500, 4500, 1000, 3, type='fly_over'),
                    wp(-1500, 1000, 1000, 4, type='loiter', turns=1.0)])


class Flight:
    """Synthetic aircraft: at the planned trajectory point S(t) plus T-frame offsets
    (0, dy(t), dz(t)) - so the true footpoint is S(t) and the true deviations are dy, dz."""

    def __init__(self, plan, dy=lambda t: 0.0, dz=lambda t: 0.0, speed=lambda t: V0,
                 dt=0.05, wind=np.zeros(3), cfg=None, pass_acc=True):
        self.gen = TrajectoryGenerator(plan, cfg or GeneratorConfig())
        self.plan, self.dyf, self.dzf, self.speed, self.dt = plan, dy, dz, speed, dt
        self.wind, self.pass_acc = wind, pass_acc
        st = plan.start
        p0 = np.array([st['north_m'], st['east_m'], -st['alt_m']]) if st else \
            plan.waypoints[0].pos_ned
        self.gen.update(0.0, p0, np.array([V0, 0.0, 0.0]), wind, V0)
        self.S_start = self.gen.footpoint_S
        self.rows = []

    def r(self, S, t):
        st = self.gen.state_at(S)
        return st['pos_ned'] + T_TO(st['chi'], st['gamma']).T @ np.array(
            [0.0, self.dyf(t), self.dzf(t)])

    def run(self, t_end, stop_when_complete=True):
        t = 0.0
        S = self.S_start
        h = 1e-3
        while t < t_end:
            t += self.dt
            S += self._int_speed_step(t)
            Sp, Sm = S + self.speed(t) * h, S - self.speed(t) * h
            # path-parameter derivatives with the actual dS/dt of the flight
            Sdot = self.speed(t)
            Sddot = (self.speed(t + h) - self.speed(t - h)) / (2 * h)
            r0 = self.r(S, t)
            rp, rm = self.r(Sp, t + h), self.r(Sm, t - h)
            v = (rp - rm) / (2 * h)
            # second derivative along the actual S(t) (includes dS/dt variation)
            rpp = self.r(S + Sdot * h + 0.5 * Sddot * h * h, t + h)
            rmm = self.r(S - Sdot * h + 0.5 * Sddot * h * h, t - h)
            acc = (rpp - 2 * r0 + rmm) / (h * h)
            d = self.gen.update(t, r0, v, self.wind, V0, acc if self.pass_acc else None)
            self.rows.append(dict(t=t, S=S, Sdot=Sdot, Sddot=Sddot, d=d, pos=r0, vel=v,
                                  S_f=self.gen.footpoint_S, Sdot_f=self.gen.footpoint_speed,
                                  st=self.gen.state_at(S)))
            if stop_when_complete and d.complete:
                break
        return self

    def _int_speed_step(self, t):
        # Simpson over one step
        a, b = t - self.dt, t
        return (b - a) / 6 * (self.speed(a) + 4 * self.speed(0.5 * (a + b)) + self.speed(b))

    def col(self, name):
        return np.array([getattr(r['d'], name) for r in self.rows])

    def knots(self):
        """Global S of segment junctions and vertical-profile knots."""
        ks = [s.S0 for s in self.gen.segments if math.isfinite(s.S0)]
        for p in self.gen.profile.pieces:
            ks += [p[0], p[1]]
        return np.array(ks)

    def smooth_mask(self, margin=2):
        """Samples whose finite-difference stencil does not straddle a knot."""
        S = np.array([r['S'] for r in self.rows])
        ks = self.knots()
        ok = np.ones(len(S), bool)
        for k in ks:
            j = np.searchsorted(S, k)
            ok[max(0, j - margin - 1):j + margin + 1] = False
        ok[:margin + 1] = False
        ok[-margin - 1:] = False
        return ok


def _fd(y, t):
    return np.gradient(y, t)


# --------------------------------------------------------------------------- deviations


def climbing_turns():
    """Climbs limited to 2 deg run on into the turns: kappa and gamma non-zero together."""
    return plan_of([wp(0, 0, 1000, 0), wp(2500, 0, 1100, 1), wp(2500, 2500, 1000, 2),
                    wp(0, 2500, 1000, 3, type='loiter', turns=0.5)])


@pytest.fixture(scope='module', params=['turns_and_climbs', 'climbing_turns'])
def offset_flight(request):
    """Offsets and a varying speed through fly-by turns, a fly-over, climbs and a loiter."""
    if request.param == 'climbing_turns':
        plan, cfg = climbing_turns(), GeneratorConfig(max_climb_deg=2.0)
    else:
        plan, cfg = turns_and_climbs(), None
    f = Flight(plan, dy=lambda t: 30.0 * math.sin(0.05 * t),
               dz=lambda t: 15.0 * math.cos(0.03 * t),
               speed=lambda t: V0 + 3.0 * math.sin(0.02 * t), cfg=cfg).run(900.0)
    f.name = request.param
    return f


def test_offset_flight_recovers_footpoint_and_deviations(offset_flight):
    f = offset_flight
    t = np.array([r['t'] for r in f.rows])
    S = np.array([r['S'] for r in f.rows])
    S_f = np.array([r['S_f'] for r in f.rows])
    assert f.rows[-1]['d'].complete
    kinds = set(f.col('segment_kind'))
    if f.name == 'turns_and_climbs':
        assert {'leg', 'climb', 'descent', 'clothoid_in', 'arc', 'clothoid_out', 'intercept',
                'loiter_entry', 'loiter'} <= kinds
    else:   # the climbs reach into the turns
        k = np.array([r['st']['kappa'] for r in f.rows])
        assert np.max(np.abs(k * f.col('gamma_T'))) > 1e-5
    assert np.max(np.abs(S_f - S)) < 1e-6
    assert np.max(np.abs(f.col('dx'))) < 1e-6
    assert np.max(np.abs(f.col('dy') - 30.0 * np.sin(0.05 * t))) < 1e-6
    assert np.max(np.abs(f.col('dz') - 15.0 * np.cos(0.03 * t))) < 1e-6
    # eq. (2): time derivatives of the T-frame components (exact here; the mask drops the
    # samples whose test-side central-difference velocity straddles a curvature knot)
    ok = f.smooth_mask()
    assert np.max(np.abs(f.col('dy_dot') - 1.5 * np.cos(0.05 * t))[ok]) < 1e-5
    assert np.max(np.abs(f.col('dz_dot') + 0.45 * np.sin(0.03 * t))[ok]) < 1e-5
    assert np.max(np.abs(f.col('dx_dot'))[ok]) < 1e-5
    # footpoint speed (from d(dx)/dt = 0) equals the flight's dS/dt
    Sdot = np.array([r['Sdot'] for r in f.rows])
    assert np.max(np.abs(np.array([r['Sdot_f'] for r in f.rows]) - Sdot)[ok]) < 1e-5
    # ref_pos is the footpoint and (r_R - r_F) in T gives (0, dy, dz)
    for r in f.rows[::37]:
        d = r['d']
        dev = T_TO(d.chi_T, d.gamma_T) @ (r['pos'] - d.ref_pos_ned)
        assert np.allclose(dev, [d.dx, d.dy, d.dz], atol=1e-6)
        assert np.allclose(d.ref_pos_ned, r['st']['pos_ned'], atol=1e-6)


def test_rates_against_finite_differences(offset_flight):
    f = offset_flight
    t = np.array([r['t'] for r in f.rows])
    ok = f.smooth_mask()
    chi = np.unwrap(f.col('chi_T'))
    checks = [
        (_fd(f.col('dy'), t), f.col('dy_dot'), 1e-3),
        (_fd(f.col('dz'), t), f.col('dz_dot'), 1e-3),
        (_fd(chi, t), f.col('chi_T_dot'), 1e-5),
        (_fd(f.col('gamma_T'), t), f.col('gamma_T_dot'), 1e-5),
        (_fd(f.col('chi_T_dot'), t), f.col('chi_T_ddot'), 1e-5),
        (_fd(f.col('gamma_T_dot'), t), f.col('gamma_T_ddot'), 1e-5),
    ]
    for fd, val, tol in checks:
        assert np.max(np.abs(fd[ok] - val[ok])) < tol
    # V_K_F_dot = d/dt of the footpoint speed along the 3D path (dS/dt / cos gamma_T)
    VF = np.array([r['Sdot_f'] for r in f.rows]) / np.cos(f.col('gamma_T'))
    assert np.max(np.abs(_fd(VF, t)[ok] - f.col('V_K_F_dot')[ok])) < 1e-3
    # the rates are really non-trivial in this flight
    assert np.max(np.abs(f.col('chi_T_dot'))) > 0.08
    assert np.max(np.abs(f.col('gamma_T_dot'))) > 0.005
    assert np.max(np.abs(f.col('V_K_F_dot'))) > 0.03


def test_chi_dot_is_curvature_times_footpoint_speed(offset_flight):
    f = offset_flight
    ok = f.smooth_mask()
    k = np.array([r['st']['kappa'] for r in f.rows])
    Sdot = np.array([r['Sdot'] for r in f.rows])
    assert np.max(np.abs(f.col('chi_T_dot') - k * Sdot)[ok]) < 1e-7
    g1 = np.array([r['st']['dgamma_dS'] for r in f.rows])
    assert np.max(np.abs(f.col('gamma_T_dot') - g1 * Sdot)[ok]) < 1e-7
    # and chi_T_ddot = dkappa/ds Sdot^2 + kappa Sddot (the flight's exact Sddot)
    dk = np.array([r['st']['dkappa'] for r in f.rows])
    Sddot = np.array([r['Sddot'] for r in f.rows])
    assert np.max(np.abs(f.col('chi_T_ddot') - (dk * Sdot ** 2 + k * Sddot))[ok]) < 1e-7


def test_acceleration_estimate_without_acc_input():
    """Without acc_ned the generator differentiates vel_ned: chi_T_ddot still close."""
    f = Flight(turns_and_climbs(), dy=lambda t: 20.0 * math.sin(0.05 * t),
               speed=lambda t: V0 + 3.0 * math.sin(0.02 * t), dt=0.02,
               pass_acc=False).run(200.0)
    t = np.array([r['t'] for r in f.rows])
    ok = f.smooth_mask(margin=3)
    fd = _fd(f.col('chi_T_dot'), t)
    assert np.max(np.abs(fd[ok] - f.col('chi_T_ddot')[ok])) < 2e-5


@pytest.mark.parametrize('direction,dy', [('right', 40.0), ('right', -60.0), ('left', 40.0),
                                          ('left', -60.0)])
def test_circle_at_offset(direction, dy):
    """Concentric circle at offset dy: chi_T_dot = kappa V_t / (1 - kappa dy), i.e.
    V_t / (R - dy) for a right turn; the naive kappa V_t would be wrong."""
    plan = plan_of([wp(0, 0, 1000, 0), wp(3000, 0, 1000, 1, type='loiter',
                                           direction=direction)])
    f = Flight(plan, dy=lambda t: dy).run(300.0)
    rows = [r for r in f.rows if r['d'].segment_kind == 'loiter']
    assert len(rows) > 500
    R = f.gen.planned['loiter_radius_m']
    k = (1.0 if direction == 'right' else -1.0) / R
    for r in rows[::50]:
        V_t = math.hypot(r['vel'][0], r['vel'][1])
        d = r['d']
        assert d.dy == pytest.approx(dy, abs=1e-6)
        assert d.chi_T_dot == pytest.approx(k * V_t / (1.0 - k * dy), rel=1e-6)
        if direction == 'right':
            assert d.chi_T_dot == pytest.approx(V_t / (R - dy), rel=1e-6)
        assert abs(d.chi_T_dot - k * V_t) > 1e-4
        assert abs(d.dy_dot) < 1e-5 and abs(d.chi_T_ddot) < 1e-6


def test_exact_following_gives_zero_deviations():
    f = Flight(turns_and_climbs()).run(900.0)
    assert f.rows[-1]['d'].complete
    ok = f.smooth_mask()
    for name in ('dx', 'dy', 'dz'):
        assert np.max(np.abs(f.col(name))) < 1e-6, name
    for name in ('dx_dot', 'dy_dot', 'dz_dot'):
        assert np.max(np.abs(f.col(name))[ok]) < 1e-6, name
    # chi_T, gamma_T are the aircraft's course and flight-path angle
    for r in f.rows[::11]:
        v = r['vel']
        assert abs(math.remainder(r['d'].chi_T - math.atan2(v[1], v[0]), 2 * math.pi)) < 1e-6
        assert r['d'].gamma_T == pytest.approx(math.atan2(-v[2], math.hypot(v[0], v[1])),
                                               abs=1e-6)


def test_footpoint_on_straight_leg_between_waypoints():
    plan = turns_and_climbs()
    f = Flight(plan, dy=lambda t: 50.0 * math.sin(0.1 * t)).run(200.0)
    a, b = plan.waypoints[0].pos_ned[:2], plan.waypoints[1].pos_ned[:2]
    u = (b - a) / np.linalg.norm(b - a)
    n = 0
    for r in f.rows:
        d = r['d']
        if d.segment_kind in ('leg', 'climb', 'descent') and d.segment == 0:
            F = d.ref_pos_ned[:2]
            assert abs(u[0] * (F - a)[1] - u[1] * (F - a)[0]) < 1e-6
            assert -1e-6 <= np.dot(F - a, u) <= np.linalg.norm(b - a)
            assert d.chi_T_dot == 0.0
            n += 1
    assert n > 1000


def test_monotone_progress_where_the_path_crosses_itself():
    """Bow tie: leg 3 crosses leg 1; the footpoint stays on the active leg."""
    plan = plan_of([wp(0, 0, 1000, 0), wp(5000, 5000, 1000, 1), wp(5000, 0, 1000, 2),
                    wp(0, 5000, 1000, 3)])
    f = Flight(plan, dy=lambda t: 10.0).run(600.0)
    seg = f.col('segment')
    assert np.all(np.diff(seg) >= 0)
    S = np.array([r['S'] for r in f.rows])
    assert np.max(np.abs(np.array([r['S_f'] for r in f.rows]) - S)) < 1e-6
    # the aircraft passed the crossing point twice, on different legs
    near = [r['d'].segment for r in f.rows
            if np.linalg.norm(r['pos'][:2] - np.array([2500.0, 2500.0])) < 30.0]
    assert len(set(near)) == 2


def test_jump_free_when_aircraft_is_near_a_later_part():
    """An aircraft far off the first leg, right next to a later leg, keeps its footpoint on
    the first leg."""
    plan = plan_of([wp(0, 0, 1000, 0), wp(5000, 0, 1000, 1), wp(5000, 3000, 1000, 2),
                    wp(0, 3000, 1000, 3)])
    gen = TrajectoryGenerator(plan)
    d = gen.update(0.0, np.array([0.0, 0.0, -1000.0]), np.array([V0, 0, 0]), None, V0)
    d = gen.update(0.1, np.array([1000.0, 2950.0, -1000.0]), np.array([V0, 0, 0]), None, V0)
    assert d.segment == 0 and d.dy == pytest.approx(2950.0)


# --------------------------------------------------------------------------- planning


def _loiter_radius(wind_kt, direction_from_deg=180.0, last='loiter'):
    plan = plan_of([wp(0, 0, 1000, 0), wp(6000, 0, 1000, 1),
                    wp(6000, 6000, 1000, 2, type=last)])
    w = wind_kt * KT * np.array([-math.cos(math.radians(direction_from_deg)),
                                 -math.sin(math.radians(direction_from_deg)), 0.0])
    f = Flight(plan, wind=w).run(200.0)
    return f.gen.planned


def test_radii_grow_with_wind():
    p0, p20, p40 = (_loiter_radius(w) for w in (0.0, 20.0, 40.0))
    r0, r40 = p0['loiter_radius_m'], p40['loiter_radius_m']
    assert r0 == pytest.approx(V0 / math.radians(5.0))
    assert r40 > 1.3 * r0
    assert r40 == pytest.approx((90.0 + 40.0) * KT / math.radians(5.0))
    assert p0['loiter_radius_m'] < p20['loiter_radius_m'] < p40['loiter_radius_m']
    # the fly-by at waypoint 1 turns from north (downwind for a south wind) to east
    assert p40['turn_radii_m'][0] == pytest.approx((90.0 + 40.0) * KT / math.radians(5.0))
    assert p0['turn_radii_m'][0] < p20['turn_radii_m'][0] < p40['turn_radii_m'][0]


def test_fly_by_radius_uses_swept_courses_only():
    """Wind from the north (blowing south): a turn from north to east never flies downwind,
    its max ground speed is at the east end: V_a-component ... < V_a + w."""
    w = 40.0 * KT
    p = _loiter_radius(40.0, direction_from_deg=0.0, last='fly_by')
    v_east = math.sqrt(V0 ** 2 - w ** 2)
    assert p['turn_radii_m'][0] == pytest.approx(v_east / math.radians(5.0))
    p = _loiter_radius(40.0, direction_from_deg=0.0)
    assert p['loiter_radius_m'] == pytest.approx((V0 + w) / math.radians(5.0))


def test_explicit_radius_overrides():
    plan = plan_of([wp(0, 0, 1000, 0), wp(6000, 0, 1000, 1, radius_m=900.0),
                    wp(6000, 6000, 1000, 2, type='loiter', radius_m=700.0)])
    f = Flight(plan, wind=np.array([20.0, 0, 0])).run(100.0)
    assert f.gen.planned['turn_radii_m'] == [900.0]
    assert f.gen.planned['loiter_radius_m'] == 700.0


def test_radius_planned_online_with_current_wind():
    """The second turn's radius uses the wind known when it is planned (not at the start)."""
    plan = plan_of([wp(0, 0, 1000, 0), wp(6000, 0, 1000, 1), wp(6000, 6000, 1000, 2),
                    wp(0, 6000, 1000, 3)])
    gen = TrajectoryGenerator(plan)
    gen.update(0.0, np.array([0.0, 0.0, -1000.0]), np.array([V0, 0, 0]), np.zeros(3), V0)
    assert len(gen.planned['turn_radii_m']) == 1
    f = Flight(plan)
    f.wind = np.array([0.0, 20.0, 0.0])    # wind appears after the start
    f.run(400.0)
    r = f.gen.planned['turn_radii_m']
    assert r[0] == pytest.approx(V0 / math.radians(5.0))
    assert r[1] > 1.3 * r[0]


def test_completion_after_loiter_turns():
    plan = plan_of([wp(0, 0, 1000, 0), wp(3000, 0, 1000, 1, type='loiter', turns=2.0)])
    f = Flight(plan).run(1000.0)
    rows = f.rows
    assert rows[-1]['d'].complete
    i_loiter = next(i for i, r in enumerate(rows) if r['d'].segment_kind == 'loiter')
    R = f.gen.planned['loiter_radius_m']
    flown = rows[-1]['S'] - rows[i_loiter]['S']
    assert flown == pytest.approx(2 * 2 * math.pi * R, abs=2 * V0 * f.dt)
    assert not any(r['d'].complete for r in rows[:-1])
    # keeps circling after completion
    d = f.gen.update(rows[-1]['t'] + 1.0, f.r(rows[-1]['S'] + V0, 0.0), rows[-1]['vel'], None,
                     V0)
    assert d.complete and d.segment_kind == 'loiter'


def test_loiter_with_duration_then_continues():
    plan = plan_of([wp(0, 0, 1000, 0), wp(4000, 0, 1000, 1, type='loiter', duration_s=150.0),
                    wp(0, -3000, 1000, 2), wp(-3000, -3000, 1000, 3)])
    f = Flight(plan).run(1500.0)
    assert f.rows[-1]['d'].complete
    kinds = f.col('segment_kind')
    t = np.array([r['t'] for r in f.rows])
    tl = t[kinds == 'loiter']
    assert 150.0 <= tl[-1] - tl[0] <= 150.0 + 2 * math.pi * f.gen.planned['loiter_radius_m'] / V0
    assert 'loiter_exit' in set(kinds) and 'clothoid_in' in set(kinds)


def test_start_state_capture_turn_and_path_points():
    start = {'north_m': -2000.0, 'east_m': 1000.0, 'alt_m': 900.0, 'heading_rad': math.pi}
    plan = plan_of([wp(0, 0, 1000, 0), wp(5000, 0, 1000, 1),
                    wp(5000, 4000, 1000, 2, type='loiter')], start=start)
    f = Flight(plan, dy=lambda t: 5.0).run(800.0)
    gen = f.gen
    segs = gen.segments
    n, e, chi, k = segs[0].start_state()
    assert (n, e) == pytest.approx((-2000.0, 1000.0)) and chi == pytest.approx(math.pi)
    assert k == 0.0 and segs[0].kind == 'clothoid_in'
    assert gen.planned['start_turn_radius_m'] is not None
    for a, b in zip(segs[:-1], segs[1:]):
        ea, sb = a.end_state(), b.start_state()
        assert math.hypot(ea[0] - sb[0], ea[1] - sb[1]) < 1e-6
        assert abs(math.remainder(ea[2] - sb[2], 2 * math.pi)) < 1e-9
        assert abs(ea[3] - sb[3]) < 1e-12
    # the capture leg passes over waypoint 0's fly-by turn region, the path reaches the loiter
    pts = gen.path_points(20.0)
    assert pts.shape[1] == 3 and len(pts) > 100
    assert np.allclose(pts[0], [-2000.0, 1000.0, -900.0])
    steps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert steps.max() <= 20.0 + 1e-6
    assert f.rows[-1]['d'].complete
    assert np.max(np.abs(f.col('dy') - 5.0)) < 1e-6


def test_turns_level_and_climbs_on_legs():
    f = Flight(turns_and_climbs()).run(900.0)
    for r in f.rows:
        d = r['d']
        if d.segment_kind in ('clothoid_in', 'arc', 'clothoid_out', 'loiter', 'loiter_entry'):
            assert d.gamma_T == 0.0
    alts = -np.array([r['d'].ref_pos_ned[2] for r in f.rows])
    assert alts.max() == pytest.approx(1150.0) and alts[-1] == pytest.approx(1000.0)


@pytest.mark.serial
def test_update_is_fast():
    plan = turns_and_climbs()
    rows = Flight(plan, dy=lambda t: 10.0).run(120.0).rows
    best = math.inf
    for rep in range(3):
        gen = TrajectoryGenerator(plan)
        gen.update(0.0, plan.waypoints[0].pos_ned, np.array([V0, 0, 0]), None, V0)
        t0 = time.perf_counter()
        for r in rows:
            gen.update(r['t'], r['pos'], r['vel'], None, V0)
        best = min(best, (time.perf_counter() - t0) / len(rows) * 1e6)
    print('update: %.1f us' % best)
    assert best < 3000.0  # an order-of-magnitude regression only: this VM runs 1-3x slower at times; timings: make bench


def test_min_leg_fn_with_check_geometry():
    from traj_gen_node.generator import min_leg_fn
    fn = min_leg_fn(wind_mps=40.0 * KT)
    ok = plan_of([wp(0, 0, 1000, 0), wp(8000, 0, 1000, 1), wp(8000, 8000, 1000, 2),
                  wp(0, 8000, 1000, 3)])
    R = (90 + 40) * KT / math.radians(5.0)
    need = fn(ok, 2)
    assert 2 * R < need < 2 * R + 2 * 0.5 * (90 + 40) * KT * 3.0 + 20.0
    assert fn(ok, 1) == pytest.approx(need / 2)
    short = plan_of([wp(0, 0, 1000, 0), wp(8000, 0, 1000, 1), wp(8000, 1200, 1000, 2),
                     wp(0, 1200, 1000, 3)])
    assert fn(short, 2) > 1200.0
    if hasattr(short, 'check_geometry'):
        ok.check_geometry(fn)
        with pytest.raises(ValueError):
            short.check_geometry(fn)
