"""The path the generator flies, built from the plan (ROS-free core of traj_gen_node).

:class:`PathPlanner` turns the plan's legs into the horizontal segments (``segs``, geometry.py's
lines, clothoids and arcs, each with its global arclength ``S0``) and the vertical profile
(``prof``) and keeps the plan's progress: ``seg_tgt`` (per segment the target not yet reached),
the loiters' times and turns, ``complete``.

Planning is incremental ("3+1 waypoints", paper Sect. 2.1): the manoeuvre at the next
waypoint (and the radius of a loiter right after it, which fixes the leg line between them)
is planned when the footpoint enters the last segment before the open leg that leads to that
waypoint, i.e. on the exit clothoid of the previous turn, from the *current* airspeed and
wind estimate (``wind``, ``tas``: set by the generator's update).  The radius uses the maximum
expected ground speed over the courses the turn sweeps, R = V_max / chi_dot_turn.  See
docs/trajectory_generation.md for the constructions.  :func:`min_leg_fn` is the plan check's
estimate of the leg lengths these manoeuvres need.
"""
import dataclasses
import math

import numpy as np

from autoflight_common.frames import wrap_pi
from autoflight_common.units import KT_TO_MPS

from . import geometry as geo
from .config import GeneratorConfig
from .geometry import TWO_PI, Arc, Clothoid, Line, VerticalProfile


def start_speed_mps(tas_mps, airspeed_kt, wind_ne):
    """The ground speed bound of a start (its capture turn's and its level-off's): the larger
    of the TAS and the first leg's commanded airspeed, plus the wind's magnitude."""
    return max(tas_mps, airspeed_kt * KT_TO_MPS) + math.hypot(*wind_ne)


def leg_airspeeds_kt(plan):
    """The commanded airspeed [kt] of the leg to each waypoint (to waypoints[0]: from the
    start): the last ``airspeed_kt`` given on it or a waypoint before it, else the plan's."""
    v = float(plan.airspeed_kt)
    out = []
    for w in plan.waypoints:
        a = getattr(w, 'airspeed_kt', None)
        if a is not None:
            v = float(a)
        out.append(v)
    return out


def with_airspeed(plan, airspeed_kt):
    """The plan flown at one commanded airspeed (``--airspeed-kt``): the plan's airspeed_kt
    replaced and every waypoint's airspeed_kt removed."""
    wps = [dataclasses.replace(w, airspeed_kt=None) if getattr(w, 'airspeed_kt', None)
           is not None else w for w in plan.waypoints]
    return dataclasses.replace(plan, airspeed_kt=float(airspeed_kt), waypoints=wps)


class _Target:
    """A waypoint the path has to reach: a point (fly-by / fly-over / end) or a loiter circle."""

    def __init__(self, wp):
        self.wp = wp
        self.c = (float(wp.north_m), float(wp.east_m))
        self.alt = float(wp.alt_m)
        self.type = getattr(wp, 'type', 'fly_by') or 'fly_by'
        self.index = getattr(wp, 'index', None)
        self.sigma = -1.0 if getattr(wp, 'direction', 'right') == 'left' else 1.0
        self.resolved = self.type != 'loiter'
        self.r_signed = 0.0          # signed radius of the (shifted) circle, 0 for points
        self.R = self.L = self.p = self.m = None
        self.V = None


class PathPlanner:
    """The segments and the vertical profile planned so far, and the plan's progress on them."""

    def __init__(self, plan, cfg):
        self.cfg = cfg
        wps = list(plan.waypoints)
        if len(wps) < 1 or (plan.start is None and len(wps) < 2):
            raise ValueError('a flight plan needs two waypoints (or a start and one waypoint)')
        self.airspeed_cmd = float(getattr(plan, 'airspeed_kt', 90.0)) * KT_TO_MPS
        speeds = leg_airspeeds_kt(plan) if hasattr(plan, 'airspeed_kt') else [90.0] * len(wps)
        self._start_gamma = 0.0
        if plan.start is None:
            w0 = wps[0]
            self._start = (float(w0.north_m), float(w0.east_m))
            self._start_alt = float(w0.alt_m)
            self._start_heading = None          # along the first leg
            targets = wps[1:]
            speeds = speeds[1:]
        else:
            st = plan.start
            self._start = (float(st['north_m']), float(st['east_m']))
            self._start_alt = float(st['alt_m'])
            self._start_heading = float(st['heading_rad'])
            #: the flight-path angle at the start (a re-plan's, replan._present): the profile
            #: begins on it and levels off (a level start would step the controller's gamma)
            self._start_gamma = float(st.get('gamma_rad') or 0.0)
            w0 = wps[0]
            if math.hypot(w0.north_m - self._start[0], w0.east_m - self._start[1]) < 1.0:
                targets = wps[1:]               # the start is the first waypoint
                speeds = speeds[1:]
            else:
                targets = wps
            if not targets:
                raise ValueError('the flight plan has no waypoint to fly to')
        self.targets = [_Target(w) for w in targets]
        #: the commanded airspeed [kt] on the leg to each target (and on from it)
        self.leg_airspeed_kt = speeds
        self._k = 0                      # next target whose manoeuvre is to be planned
        self.segs = []
        self.seg_tgt = []                # per segment: index of the target not yet reached
        self.prof = VerticalProfile(self._start_alt)
        self._alt_prev = self._start_alt
        self.planning_done = False
        self.ext_index = None            # final extension line (complete when entered)
        self._final_loiter = None        # dict(index, turns, duration, R)
        self._pending_loiter = None      # duration-limited loiter waiting for its exit
        self.loiter_t0 = None
        self._loiter_seg = None
        self.complete = False
        self.wind = (0.0, 0.0)
        self.tas = self.airspeed_cmd
        self.warnings = []
        self.planned = {'turn_radii_m': [], 'loiter_radius_m': None, 'loiter_radii_m': [],
                        'start_turn_radius_m': None, 'turns': []}

    def _Va(self, j=None):
        """The airspeed the turns are planned with: the TAS estimate or the commanded
        airspeed, whichever is higher; at target j the higher commanded airspeed of the legs
        to it and from it (a speed change at it)."""
        if j is None or not self.leg_airspeed_kt:
            return max(self.tas, self.airspeed_cmd)
        n = len(self.leg_airspeed_kt)
        a = self.leg_airspeed_kt[min(j, n - 1)]
        b = self.leg_airspeed_kt[min(j + 1, n - 1)]
        return max(self.tas, max(a, b) * KT_TO_MPS)

    def airspeed_cmd_kt(self, j):
        """The commanded airspeed [kt] while target j is the next (after the last: the last
        leg's)."""
        if not self.leg_airspeed_kt:
            return self.airspeed_cmd / KT_TO_MPS
        return self.leg_airspeed_kt[min(max(j, 0), len(self.leg_airspeed_kt) - 1)]

    def turn_params(self, V, radius_override=None):
        cfg = self.cfg
        R = float(radius_override) if radius_override else geo.turn_radius(
            V, math.radians(cfg.turn_rate_dps))
        L = geo.clothoid_length(V, R, math.radians(cfg.roll_rate_max_dps),
                                cfg.roll_time_constant_s, cfg.clothoid_tau_factor, cfg.g)
        return R, L

    def _resolve(self, j):
        """Fix the loiter radius (and clothoid shift) of target j from the current wind."""
        if j >= len(self.targets):
            return None
        tg = self.targets[j]
        if not tg.resolved:
            V = self._Va(j) + math.hypot(*self.wind)       # max over all courses
            tg.V = V
            tg.R, tg.L = self.turn_params(V, getattr(tg.wp, 'radius_m', None))
            tg.p, tg.m = geo.clothoid_shift(tg.R, tg.L)
            tg.r_signed = tg.sigma * (tg.R + tg.p)
            tg.resolved = True
            self.planned['loiter_radius_m'] = tg.R
            self.planned['loiter_radii_m'].append(tg.R)
        return tg

    def _warn(self, msg):
        self.warnings.append(msg)

    def _append(self, seg, target=None):
        """Append seg; ``target``: index of the target not yet reached on it (default: the
        target k being planned - its leg and manoeuvre)."""
        if self.segs:
            prev = self.segs[-1]
            seg.S0 = prev.S0 + prev.length
        else:
            seg.S0 = 0.0
        self.segs.append(seg)
        self.seg_tgt.append(self._k if target is None else target)
        return seg

    def _restack(self, start):
        for j in range(max(start, 1), len(self.segs)):
            prev = self.segs[j - 1]
            self.segs[j].S0 = prev.S0 + prev.length

    def _prov_length(self, E, chi, j):
        """Provisional length of an open leg from E on course chi towards target j."""
        if j >= len(self.targets):
            return 1000.0
        tg = self.targets[j]
        u = (math.cos(chi), math.sin(chi))
        a = (tg.c[0] - E[0]) * u[0] + (tg.c[1] - E[1]) * u[1]
        if tg.type == 'loiter' and tg.resolved:
            a -= tg.m
        return max(a, 0.0)

    def _open_leg(self, E, chi):
        self._append(Line(E, chi, self._prov_length(E, chi, self._k), 'leg'))

    def _leg_line(self, j):
        """Ideal line from target j to target j+1: (chi, P1, P2)."""
        a, b = self.targets[j], self._resolve(j + 1)
        res = geo.tangent_line(a.c, a.r_signed, b.c, b.r_signed)
        if res is None:
            self._warn('waypoint %s -> %s: no tangent line between the loiter circles/points; '
                       'using the bearing' % (a.index, b.index))
            chi = math.atan2(b.c[1] - a.c[1], b.c[0] - a.c[0])
            nn, ne = -math.sin(chi), math.cos(chi)
            res = (chi, (a.c[0] - a.r_signed * nn, a.c[1] - a.r_signed * ne), b.c)
        return res

    def _vert_accel(self, V):
        cfg = self.cfg
        if cfg.max_gamma_dot_dps:
            return math.radians(cfg.max_gamma_dot_dps) / V
        return cfg.max_vert_accel_g * cfg.g / (V * V)

    def _climb_on(self, leg, h_target):
        V = max(geo.ground_speed(self._Va(self._k), self.wind, leg.chi0), 1.0)
        steep = self.cfg.max_climb_deg
        if self.cfg.max_descent_deg is not None and self._alt_prev is not None \
                and h_target < self._alt_prev:
            steep = self.cfg.max_descent_deg
        info = self.prof.add_climb(leg.S0, leg.S0 + leg.length, h_target, self._vert_accel(V),
                                    math.tan(math.radians(steep)))
        if info['extended']:
            self._warn('climb to %.0f m runs beyond its leg (leg too short)' % h_target)
        self._alt_prev = h_target

    def start_speed(self):
        """:func:`start_speed_mps` of this plan's start."""
        return start_speed_mps(self.tas, self.airspeed_cmd_kt(0), self.wind)

    def initial_plan(self):
        t0 = self._resolve(0)
        S = self._start
        V = self.start_speed()
        if self._start_gamma and math.isfinite(self._start_gamma):
            self.prof.level_off(0.0, math.tan(self._start_gamma), self._vert_accel(V))
            self._alt_prev = self.prof.end_altitude()
        if self._start_heading is None:
            chi, _, _ = geo.tangent_line(S, 0.0, t0.c, t0.r_signed) or \
                (math.atan2(t0.c[1] - S[1], t0.c[0] - S[0]), None, None)
            self._open_leg(S, chi)
            return
        psi = self._start_heading
        R, L = self.turn_params(V)
        cap = geo.capture_turn(S, psi, t0.c, t0.r_signed, R, L)
        if cap is None:
            self._warn('start: cannot turn onto the first leg (waypoint inside the turn '
                       'circle); starting on the bearing')
            chi = math.atan2(t0.c[1] - S[1], t0.c[0] - S[0])
            self._open_leg(S, chi)
            return
        delta, segs = cap
        for sg in segs:
            self._append(sg)
        if segs:
            self.planned['start_turn_radius_m'] = R
            n, e, chi, _ = segs[-1].end_state()
            self._open_leg((n, e), chi)
        else:
            self._open_leg(S, psi)

    def plan_next(self):
        """Plan the manoeuvre at target k (ending the open leg) and open the next leg."""
        cfg = self.cfg
        k = self._k
        tg = self.targets[k]
        leg = self.segs[-1]
        li = len(self.segs) - 1
        E = (leg.n0, leg.e0)
        chi1 = leg.chi0
        u1 = (leg.c0, leg.s0)
        last = k == len(self.targets) - 1
        along = (tg.c[0] - E[0]) * u1[0] + (tg.c[1] - E[1]) * u1[1]

        if tg.type == 'loiter':
            self._plan_loiter(k, tg, leg, li, E, chi1, u1, along, last)
            return
        if last:
            leg.length = max(along, 0.0)
            self._climb_on(leg, tg.alt)
            n, e, _, _, _ = leg.eval(leg.length)
            self.ext_index = len(self.segs)
            self._append(Line((n, e), chi1, math.inf, 'leg'), len(self.targets))
            self.planning_done = True
            self._k += 1
            return

        chi2, _, _ = self._leg_line(k)
        delta = wrap_pi(chi2 - chi1)
        kind = tg.type
        if kind == 'fly_by' and abs(delta) > math.radians(cfg.max_flyby_turn_deg):
            self._warn('waypoint %s: %.0f deg course change flown as fly-over'
                       % (tg.index, math.degrees(delta)))
            kind = 'fly_over'
        override = getattr(tg.wp, 'radius_m', None)
        Va = self._Va(k)
        if abs(delta) < 1e-9:
            leg.length = max(along, 0.0)
            self._climb_on(leg, tg.alt)
            n, e, _, _, _ = leg.eval(leg.length)
            self._k += 1
            self._open_leg((n, e), chi1)
            return
        sg = 1.0 if delta > 0.0 else -1.0
        if kind == 'fly_over':
            theta_max = math.radians(cfg.flyover_intercept_deg)
            V = geo.max_ground_speed(Va, self.wind, chi1, sg * (abs(delta) + theta_max))
            R, L = self.turn_params(V, override)
            leg.length = max(along, 0.0)
            self._climb_on(leg, tg.alt)
            n, e, _, _, _ = leg.eval(leg.length)
            segs, info = geo.fly_over_turns((n, e), chi1, chi2, R, L, theta_max)
            if abs(info['offset_m']) > 1.0:
                self._warn('waypoint %s: fly-over rejoin without intercept (offset %.1f m)'
                           % (tg.index, info['offset_m']))
        else:
            V = geo.max_ground_speed(Va, self.wind, chi1, delta)
            R, L = self.turn_params(V, override)
            # corner: actual inbound line x ideal outbound line through the waypoint
            u2 = (math.cos(chi2), math.sin(chi2))
            cr = u1[0] * u2[1] - u1[1] * u2[0]
            wn, we = tg.c[0] - E[0], tg.c[1] - E[1]
            avail = (wn * u2[1] - we * u2[0]) / cr
            d = geo.fly_by_distance_angle(chi1, delta, R, L)
            limit = min(avail, self._exit_limit(k, chi2, d))
            if d > limit:
                R, L, d = self._shrink(chi1, delta, R, V, limit, tg)
            leg.length = max(avail - d, 0.0)
            self._climb_on(leg, tg.alt)
            n, e, _, _, _ = leg.eval(leg.length)
            segs = geo.turn_from_point((n, e), chi1, delta, R, L)
        self.planned['turn_radii_m'].append(R)
        self.planned['turns'].append({'waypoint': tg.index, 'type': kind, 'radius_m': R,
                                      'clothoid_m': L, 'V_max_mps': V,
                                      'delta_deg': math.degrees(delta)})
        # a fly-by is reached when its turn ends, a fly-over when it is overflown
        reached = k + 1 if kind == 'fly_over' else k
        for s in segs:
            self._append(s, reached)
        n, e, chi, _ = segs[-1].end_state()
        self._k += 1
        self._open_leg((n, e), chi)

    def _exit_limit(self, k, chi2, d):
        """Longest exit distance of the turn at target k that leaves room on the next leg for
        the manoeuvre at target k+1 (the '+1' waypoint; its need is estimated with the current
        wind; a fly-by pair sharing a short leg gets lengths in proportion to their needs)."""
        if k + 1 >= len(self.targets):
            return math.inf
        a, b = self.targets[k], self.targets[k + 1]
        u2 = (math.cos(chi2), math.sin(chi2))
        leg_out = (b.c[0] - a.c[0]) * u2[0] + (b.c[1] - a.c[1]) * u2[1]
        if b.type == 'loiter':
            return leg_out - (b.m or 0.0)
        if b.type != 'fly_by' or k + 2 >= len(self.targets):
            return leg_out
        c = self.targets[k + 2]
        if c.type == 'loiter' and c.resolved:
            res = geo.tangent_line(b.c, 0.0, c.c, c.r_signed)
            chi3 = res[0] if res else math.atan2(c.c[1] - b.c[1], c.c[0] - b.c[0])
        else:
            chi3 = math.atan2(c.c[1] - b.c[1], c.c[0] - b.c[0])
        delta = wrap_pi(chi3 - chi2)
        if abs(delta) < 1e-9 or abs(delta) > math.radians(self.cfg.max_flyby_turn_deg):
            return leg_out
        V = geo.max_ground_speed(self._Va(k + 1), self.wind, chi2, delta)
        R, L = self.turn_params(V, getattr(b.wp, 'radius_m', None))
        need = geo.fly_by_distance_angle(chi2, delta, R, L)
        if d + need <= leg_out:
            return math.inf
        return leg_out * d / (d + need)

    def _shrink(self, chi1, delta, R, V, avail, tg):
        """Shrink a fly-by radius so that the turn fits the available leg (warns)."""
        lo = R * self.cfg.min_radius_factor

        def dist(r):
            _, L = self.turn_params(V, r)
            return geo.fly_by_distance_angle(chi1, delta, r, L)

        if dist(lo) > avail:
            _, L = self.turn_params(V, lo)
            self._warn('waypoint %s: leg too short even for radius %.0f m; the turn starts at '
                       'the leg start and the next leg is offset' % (tg.index, lo))
            return lo, L, max(avail, 0.0)
        a, b = lo, R
        for _ in range(40):
            m = 0.5 * (a + b)
            if dist(m) <= avail:
                a = m
            else:
                b = m
        _, L = self.turn_params(V, a)
        self._warn('waypoint %s: fly-by radius reduced from %.0f m to %.0f m to fit the leg'
                   % (tg.index, R, a))
        return a, L, geo.fly_by_distance_angle(chi1, delta, a, L)

    def loiter_amount(self, tg):
        wp = tg.wp
        dur = getattr(wp, 'duration_s', None)
        turns = getattr(wp, 'turns', None)
        if dur is not None:
            return None, float(dur)
        return float(turns if turns is not None else self.cfg.default_loiter_turns), None

    def _plan_loiter(self, k, tg, leg, li, E, chi1, u1, along, last):
        self._resolve(k)
        R, L, sg = tg.R, tg.L, tg.sigma
        d = along - tg.m          # tangent point of the shifted circle minus m
        if d < 0.0:
            self._warn('waypoint %s: loiter entry starts behind the leg start' % tg.index)
            d = 0.0
        leg.length = d
        self._climb_on(leg, tg.alt)
        n, e, _, _, _ = leg.eval(leg.length)
        ent = self._append(Clothoid((n, e), chi1, 0.0, sg / R, L, 'loiter_entry'))
        n, e, chi_a, _ = ent.end_state()
        turns, dur = self.loiter_amount(tg)
        if last:
            arc = self._append(Arc((n, e), chi_a, sg / R, math.inf, 'loiter'))
            self._final_loiter = {'index': len(self.segs) - 1, 'turns': turns,
                                  'duration_s': dur, 'R': R}
            self.planning_done = True
            self._k += 1
            return
        chi2, P1, _ = self._leg_line(k)
        Zn = P1[0] + tg.m * math.cos(chi2)
        Ze = P1[1] + tg.m * math.sin(chi2)
        chi_s = chi2 - sg * L / (2.0 * R)
        dn, de = geo.curve_displacement(chi_s, sg / R, -sg / (R * L), L)
        Xs = (Zn - dn, Ze - de)
        sweep = (sg * (chi_s - chi_a)) % TWO_PI
        if dur is not None:
            arc = self._append(Arc((n, e), chi_a, sg / R, math.inf, 'loiter'))
            self._pending_loiter = {'index': len(self.segs) - 1, 'sweep': sweep, 'R': R,
                                    'duration_s': dur}
            ex = self._append(Clothoid(Xs, chi_s, sg / R, 0.0, L, 'loiter_exit'), k + 1)
        else:
            arc = self._append(Arc((n, e), chi_a, sg / R, R * (sweep + TWO_PI * turns),
                                   'loiter'))
            n, e, chi, _ = arc.end_state()
            ex = self._append(Clothoid((n, e), chi, sg / R, 0.0, L, 'loiter_exit'), k + 1)
        n, e, chi, _ = ex.end_state()
        self._k += 1
        self._open_leg((n, e), chi)

    def _finalize_loiter(self, s_now):
        """Duration-limited loiter: set the arc length to the next exit point ahead."""
        pl = self._pending_loiter
        self._pending_loiter = None
        i = pl['index']
        arc = self.segs[i]
        R = pl['R']
        base = R * pl['sweep']
        circ = TWO_PI * R
        kk = max(0, math.ceil((s_now + 1.0 - base) / circ))
        arc.length = base + kk * circ
        n, e, chi, _ = arc.end_state()
        old = self.segs[i + 1]
        ex = Clothoid((n, e), chi, old.k0, 0.0, old.length, 'loiter_exit')
        self.segs[i + 1] = ex
        n, e, chi, _ = ex.end_state()
        leg = self.segs[i + 2]
        self.segs[i + 2] = Line((n, e), chi, leg.length, leg.kind)
        self._restack(i + 1)

    def loiter_progress(self, t_s, i, s):
        """Bookkeeping on loiter segment i at footpoint s (time t_s): the circle-entry time,
        the exit of a duration-limited loiter when its time is up, the final loiter's end."""
        if self._loiter_seg != i:
            self._loiter_seg, self.loiter_t0 = i, t_s
        pl = self._pending_loiter
        if pl is not None and pl['index'] == i and \
                t_s - self.loiter_t0 >= pl['duration_s']:
            self._finalize_loiter(s)
        fl = self._final_loiter
        if fl is not None and fl['index'] == i and not self.complete:
            if fl['duration_s'] is not None:
                self.complete = t_s - self.loiter_t0 >= fl['duration_s']
            else:
                self.complete = s >= TWO_PI * fl['R'] * fl['turns']

    # ------------------------------------------------------------------ the path planned so far
    def state_at(self, S):
        """TrajectoryGenerator.state_at: the planned trajectory at global arclength S."""
        segs = self.segs
        j = 0
        for j in range(len(segs) - 1, -1, -1):
            if segs[j].S0 <= S:
                break
        seg = segs[j]
        s = S - seg.S0
        n, e, chi, k, dk = seg.eval(s)
        h, h1, h2, _, _ = self.prof.eval(S)
        return {'pos_ned': np.array([n, e, -h]), 'chi': chi, 'gamma': math.atan(h1),
                'kappa': k, 'dkappa': dk, 'dgamma_dS': h2 / (1.0 + h1 * h1), 'segment': j,
                's': s}

    def path_points(self, ds_m=20.0):
        """TrajectoryGenerator.path_points: points of the path planned so far, ds_m apart."""
        pts = []
        prof = self.prof
        cur = prof._cur
        for seg in self.segs:
            if not math.isfinite(seg.S0):
                break
            L = seg.length
            if not math.isfinite(L):
                L = TWO_PI * seg.radius if isinstance(seg, Arc) else 1000.0
            m = max(1, int(math.ceil(L / ds_m)))
            for j in range(0 if not pts else 1, m + 1):
                s = L * j / m
                n, e = seg.eval(s)[:2]
                pts.append((n, e, -prof.eval(seg.S0 + s)[0]))
        prof._cur = cur
        if not pts:
            n, e = self._start
            pts.append((n, e, -self._start_alt))
        return np.array(pts, dtype=float)


def min_leg_fn(config=None, wind_mps=0.0):
    """A ``min_leg_fn(plan, i)`` for ``FlightPlan.check_geometry``: the horizontal length leg i
    (waypoints[i-1] -> waypoints[i]) needs for the manoeuvres at its ends, planned with the
    conservative speed airspeed + wind_mps on every course (radius_m overrides respected).

    Counts the exit of a fly-by (distance from the waypoint where the turn ends) or of a
    fly-over (along-leg distance of the rejoin point) at waypoints[i-1], the entry of a fly-by
    at waypoints[i] and the clothoid lead-in (m) of a loiter at waypoints[i].  Legs leaving a
    loiter start at its tangent point and are not checked (None).  Course changes use the
    waypoint bearings (the tangent lines of loiters shift them slightly).
    """
    cfg = config if config is not None else GeneratorConfig()
    rate = math.radians(cfg.turn_rate_dps)

    def params(V, wpt):
        R = float(wpt.radius_m) if getattr(wpt, 'radius_m', None) else V / rate
        L = geo.clothoid_length(V, R, math.radians(cfg.roll_rate_max_dps),
                                cfg.roll_time_constant_s, cfg.clothoid_tau_factor, cfg.g)
        return R, L

    def fn(plan, i):
        w = plan.waypoints
        sp = leg_airspeeds_kt(plan)
        V = max(sp[max(i - 1, 0)], sp[i], sp[min(i + 1, len(sp) - 1)]) * KT_TO_MPS \
            + float(wind_mps)
        a, b = w[i - 1], w[i]
        if a.type == 'loiter' and i - 1 > 0:
            return None
        chi = math.atan2(b.east_m - a.east_m, b.north_m - a.north_m)
        need = 0.0
        if i - 1 > 0 or (i - 1 == 0 and plan.start is not None and math.hypot(
                a.north_m - plan.start['north_m'], a.east_m - plan.start['east_m']) >= 1.0):
            p = w[i - 2] if i >= 2 else None
            if p is not None:
                chi0 = math.atan2(a.east_m - p.east_m, a.north_m - p.north_m)
                delta = wrap_pi(chi - chi0)
                R, L = params(V, a)
                if a.type == 'fly_over' or abs(delta) > math.radians(cfg.max_flyby_turn_deg):
                    segs, _ = geo.fly_over_turns((a.north_m, a.east_m), chi0, chi, R, L,
                                                 math.radians(cfg.flyover_intercept_deg))
                    if segs:
                        n, e, _, _ = segs[-1].end_state()
                        need += (n - a.north_m) * math.cos(chi) + (e - a.east_m) * math.sin(chi)
                elif a.type == 'fly_by':
                    need += geo.fly_by_distance_angle(chi0, delta, R, L)
        if b.type == 'loiter':
            R, L = params(V, b)
            need += geo.clothoid_shift(R, L)[1]
        elif i + 1 < len(w):
            c = w[i + 1]
            chi2 = math.atan2(c.east_m - b.east_m, c.north_m - b.north_m)
            delta = wrap_pi(chi2 - chi)
            if b.type == 'fly_by' and abs(delta) <= math.radians(cfg.max_flyby_turn_deg):
                R, L = params(V, b)
                need += geo.fly_by_distance_angle(chi, delta, R, L)
        return need

    return fn
