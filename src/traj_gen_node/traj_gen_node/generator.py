"""Online waypoint trajectory generation and T-frame deviations (ROS-free core of traj_gen_node).

::

    gen = TrajectoryGenerator(plan, GeneratorConfig())
    data = gen.update(t_s, pos_ned, vel_ned, wind_ned_est, tas_mps)   # TrajectoryData
    gen.path_points(ds_m=20.0)   # (N, 3) NED of the trajectory planned so far
    gen.planned                  # {'turn_radii_m': [...], 'loiter_radius_m': ..., ...}
    gen.rejoin(t_s, pos_ned, vel_ned)        # new generator: present state -> rest of the plan
    gen.loiter_here(t_s, pos_ned, vel_ned)   # new generator: endless loiter entered from here

Planning is incremental ("3+1 waypoints", paper Sect. 2.1): the manoeuvre at the next
waypoint (and the radius of a loiter right after it, which fixes the leg line between them)
is planned when the footpoint enters the last segment before the open leg that leads to that
waypoint, i.e. on the exit clothoid of the previous turn, from the *current* airspeed and
wind estimate.  The radius uses the maximum expected ground speed over the courses the turn
sweeps, R = V_max / chi_dot_turn.  See docs/trajectory_generation.md for the constructions
and the footpoint / rate formulas.
"""
import copy
import dataclasses
from dataclasses import dataclass
import math

import numpy as np

from autoflight_common.frames import wrap_pi
from autoflight_common.state import TrajectoryData

from . import geometry as geo
from .geometry import Arc, Clothoid, Line, VerticalProfile

TWO_PI = 2.0 * math.pi
KT_TO_MPS = 1852.0 / 3600.0


def _xyz(v):
    """The first three components of a vector as Python floats."""
    if isinstance(v, np.ndarray):
        return v.tolist()[:3]
    return float(v[0]), float(v[1]), float(v[2])


@dataclass
class GeneratorConfig:
    """Parameters of the trajectory generation (SI unless the name says otherwise).

    turn_rate_dps          design turn rate of fly-by/fly-over turns and loiters (paper: 5)
    roll_rate_max_dps      roll-rate limit of the inner loop (clothoid length)
    roll_time_constant_s   roll-mode time constant tau of the inner loop
    clothoid_tau_factor    k_tau: the bank builds over at least k_tau * tau (default 3, i.e.
                           about 95 % of a first-order step response)
    max_gamma_dot_dps      limit of the flight-path-angle rate in the vertical blends; None:
                           use max_vert_accel_g instead
    max_vert_accel_g       vertical acceleration of the blends (h'' = a g / V^2)
    max_descent_deg        steepest descent angle (None: max_climb_deg); speed is held by thrust,
                           so a descent should not be steeper than the idle glide
    max_climb_deg          steepest flight-path angle of a climb/descent on a leg (longer
                           climbs run on into the following manoeuvre)
    flyover_intercept_deg  largest intercept angle of the fly-over rejoin
    min_radius_factor      a fly-by radius may be shrunk to this fraction to fit a short leg
    max_flyby_turn_deg     larger course changes at fly-by waypoints are flown as fly-over
    default_loiter_turns   turns of a loiter with neither turns nor duration_s
    min_denominator        lower bound of the footpoint-speed denominator (1 - kappa dy ...)
    """
    turn_rate_dps: float = 5.0
    roll_rate_max_dps: float = 15.0
    roll_time_constant_s: float = 1.0
    clothoid_tau_factor: float = 3.0
    max_gamma_dot_dps: float = None
    max_vert_accel_g: float = 0.05
    max_climb_deg: float = 10.0
    max_descent_deg: float = None
    g: float = 9.80665
    flyover_intercept_deg: float = 45.0
    min_radius_factor: float = 0.5
    max_flyby_turn_deg: float = 170.0
    default_loiter_turns: float = 2.0
    min_denominator: float = 0.1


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


class TrajectoryGenerator:
    """Plans the path online and computes the trajectory controller's inputs (TrajectoryData)."""

    def __init__(self, plan, config=None):
        self.plan = plan
        self.cfg = config if config is not None else GeneratorConfig()
        wps = list(plan.waypoints)
        if len(wps) < 1 or (plan.start is None and len(wps) < 2):
            raise ValueError('a flight plan needs two waypoints (or a start and one waypoint)')
        self._airspeed_cmd = float(getattr(plan, 'airspeed_kt', 90.0)) * KT_TO_MPS
        if plan.start is None:
            w0 = wps[0]
            self._start = (float(w0.north_m), float(w0.east_m))
            self._start_alt = float(w0.alt_m)
            self._start_heading = None          # along the first leg
            targets = wps[1:]
        else:
            st = plan.start
            self._start = (float(st['north_m']), float(st['east_m']))
            self._start_alt = float(st['alt_m'])
            self._start_heading = float(st['heading_rad'])
            w0 = wps[0]
            if math.hypot(w0.north_m - self._start[0], w0.east_m - self._start[1]) < 1.0:
                targets = wps[1:]               # the start is the first waypoint
            else:
                targets = wps
            if not targets:
                raise ValueError('the flight plan has no waypoint to fly to')
        self._targets = [_Target(w) for w in targets]
        self._k = 0                      # next target whose manoeuvre is to be planned
        self._segs = []
        self._seg_tgt = []               # per segment: index of the target not yet reached
        self._prof = VerticalProfile(self._start_alt)
        self._alt_prev = self._start_alt
        self._planning_done = False
        self._initialized = False
        self._i = 0                      # active segment
        self._s = None                   # footpoint arclength within the active segment
        self._ext_index = None           # final extension line (complete when entered)
        self._final_loiter = None        # dict(index, turns, duration, R)
        self._pending_loiter = None      # duration-limited loiter waiting for its exit
        self._loiter_t0 = None
        self._loiter_seg = None
        self._complete = False
        self._wind = (0.0, 0.0)
        self._tas = self._airspeed_cmd
        self._t_prev = None
        self._v_prev = None
        self._acc = (0.0, 0.0, 0.0)
        self.warnings = []
        self.planned = {'turn_radii_m': [], 'loiter_radius_m': None, 'loiter_radii_m': [],
                        'start_turn_radius_m': None, 'turns': []}

    # ------------------------------------------------------------------ properties
    @property
    def complete(self):
        return self._complete

    @property
    def segment_index(self):
        return self._i

    @property
    def segment_kind(self):
        if not self._segs:
            return ''
        return self._kind(self._segs[self._i], self._prof_dir)

    @property
    def segments(self):
        """The planned horizontal segments (read-only use)."""
        return list(self._segs)

    @property
    def profile(self):
        return self._prof

    @property
    def footpoint_S(self):
        """Global horizontal arclength of the footpoint [m] (None before the first update)."""
        if self._s is None:
            return None
        return self._segs[self._i].S0 + self._s

    _prof_dir = 0

    # ------------------------------------------------------------------ planning helpers
    def _Va(self):
        return max(self._tas, self._airspeed_cmd)

    def _turn_params(self, V, radius_override=None):
        cfg = self.cfg
        R = float(radius_override) if radius_override else geo.turn_radius(
            V, math.radians(cfg.turn_rate_dps))
        L = geo.clothoid_length(V, R, math.radians(cfg.roll_rate_max_dps),
                                cfg.roll_time_constant_s, cfg.clothoid_tau_factor, cfg.g)
        return R, L

    def _resolve(self, j):
        """Fix the loiter radius (and clothoid shift) of target j from the current wind."""
        if j >= len(self._targets):
            return None
        tg = self._targets[j]
        if not tg.resolved:
            V = self._Va() + math.hypot(*self._wind)        # max over all courses
            tg.V = V
            tg.R, tg.L = self._turn_params(V, getattr(tg.wp, 'radius_m', None))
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
        if self._segs:
            prev = self._segs[-1]
            seg.S0 = prev.S0 + prev.length
        else:
            seg.S0 = 0.0
        self._segs.append(seg)
        self._seg_tgt.append(self._k if target is None else target)
        return seg

    def _restack(self, start):
        for j in range(max(start, 1), len(self._segs)):
            prev = self._segs[j - 1]
            self._segs[j].S0 = prev.S0 + prev.length

    def _prov_length(self, E, chi, j):
        """Provisional length of an open leg from E on course chi towards target j."""
        if j >= len(self._targets):
            return 1000.0
        tg = self._targets[j]
        u = (math.cos(chi), math.sin(chi))
        a = (tg.c[0] - E[0]) * u[0] + (tg.c[1] - E[1]) * u[1]
        if tg.type == 'loiter' and tg.resolved:
            a -= tg.m
        return max(a, 0.0)

    def _open_leg(self, E, chi):
        self._append(Line(E, chi, self._prov_length(E, chi, self._k), 'leg'))

    def _leg_line(self, j):
        """Ideal line from target j to target j+1: (chi, P1, P2)."""
        a, b = self._targets[j], self._resolve(j + 1)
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
        V = max(geo.ground_speed(self._Va(), self._wind, leg.chi0), 1.0)
        steep = self.cfg.max_climb_deg
        if self.cfg.max_descent_deg is not None and self._alt_prev is not None \
                and h_target < self._alt_prev:
            steep = self.cfg.max_descent_deg
        info = self._prof.add_climb(leg.S0, leg.S0 + leg.length, h_target, self._vert_accel(V),
                                    math.tan(math.radians(steep)))
        if info['extended']:
            self._warn('climb to %.0f m runs beyond its leg (leg too short)' % h_target)
        self._alt_prev = h_target

    def _initial_plan(self):
        t0 = self._resolve(0)
        S = self._start
        if self._start_heading is None:
            chi, _, _ = geo.tangent_line(S, 0.0, t0.c, t0.r_signed) or \
                (math.atan2(t0.c[1] - S[1], t0.c[0] - S[0]), None, None)
            self._open_leg(S, chi)
            return
        psi = self._start_heading
        V = self._Va() + math.hypot(*self._wind)
        R, L = self._turn_params(V)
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

    def _plan_next(self):
        """Plan the manoeuvre at target k (ending the open leg) and open the next leg."""
        cfg = self.cfg
        k = self._k
        tg = self._targets[k]
        leg = self._segs[-1]
        li = len(self._segs) - 1
        E = (leg.n0, leg.e0)
        chi1 = leg.chi0
        u1 = (leg.c0, leg.s0)
        last = k == len(self._targets) - 1
        along = (tg.c[0] - E[0]) * u1[0] + (tg.c[1] - E[1]) * u1[1]

        if tg.type == 'loiter':
            self._plan_loiter(k, tg, leg, li, E, chi1, u1, along, last)
            return
        if last:
            leg.length = max(along, 0.0)
            self._climb_on(leg, tg.alt)
            n, e, _, _, _ = leg.eval(leg.length)
            self._ext_index = len(self._segs)
            self._append(Line((n, e), chi1, math.inf, 'leg'), len(self._targets))
            self._planning_done = True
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
        Va = self._Va()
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
            V = geo.max_ground_speed(Va, self._wind, chi1, sg * (abs(delta) + theta_max))
            R, L = self._turn_params(V, override)
            leg.length = max(along, 0.0)
            self._climb_on(leg, tg.alt)
            n, e, _, _, _ = leg.eval(leg.length)
            segs, info = geo.fly_over_turns((n, e), chi1, chi2, R, L, theta_max)
            if abs(info['offset_m']) > 1.0:
                self._warn('waypoint %s: fly-over rejoin without intercept (offset %.1f m)'
                           % (tg.index, info['offset_m']))
        else:
            V = geo.max_ground_speed(Va, self._wind, chi1, delta)
            R, L = self._turn_params(V, override)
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
        if k + 1 >= len(self._targets):
            return math.inf
        a, b = self._targets[k], self._targets[k + 1]
        u2 = (math.cos(chi2), math.sin(chi2))
        leg_out = (b.c[0] - a.c[0]) * u2[0] + (b.c[1] - a.c[1]) * u2[1]
        if b.type == 'loiter':
            return leg_out - (b.m or 0.0)
        if b.type != 'fly_by' or k + 2 >= len(self._targets):
            return leg_out
        c = self._targets[k + 2]
        if c.type == 'loiter' and c.resolved:
            res = geo.tangent_line(b.c, 0.0, c.c, c.r_signed)
            chi3 = res[0] if res else math.atan2(c.c[1] - b.c[1], c.c[0] - b.c[0])
        else:
            chi3 = math.atan2(c.c[1] - b.c[1], c.c[0] - b.c[0])
        delta = wrap_pi(chi3 - chi2)
        if abs(delta) < 1e-9 or abs(delta) > math.radians(self.cfg.max_flyby_turn_deg):
            return leg_out
        V = geo.max_ground_speed(self._Va(), self._wind, chi2, delta)
        R, L = self._turn_params(V, getattr(b.wp, 'radius_m', None))
        need = geo.fly_by_distance_angle(chi2, delta, R, L)
        if d + need <= leg_out:
            return math.inf
        return leg_out * d / (d + need)

    def _shrink(self, chi1, delta, R, V, avail, tg):
        """Shrink a fly-by radius so that the turn fits the available leg (warns)."""
        lo = R * self.cfg.min_radius_factor

        def dist(r):
            _, L = self._turn_params(V, r)
            return geo.fly_by_distance_angle(chi1, delta, r, L)

        if dist(lo) > avail:
            _, L = self._turn_params(V, lo)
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
        _, L = self._turn_params(V, a)
        self._warn('waypoint %s: fly-by radius reduced from %.0f m to %.0f m to fit the leg'
                   % (tg.index, R, a))
        return a, L, geo.fly_by_distance_angle(chi1, delta, a, L)

    def _loiter_amount(self, tg):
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
        turns, dur = self._loiter_amount(tg)
        if last:
            arc = self._append(Arc((n, e), chi_a, sg / R, math.inf, 'loiter'))
            self._final_loiter = {'index': len(self._segs) - 1, 'turns': turns,
                                  'duration_s': dur, 'R': R}
            self._planning_done = True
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
            self._pending_loiter = {'index': len(self._segs) - 1, 'sweep': sweep, 'R': R,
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
        arc = self._segs[i]
        R = pl['R']
        base = R * pl['sweep']
        circ = TWO_PI * R
        kk = max(0, math.ceil((s_now + 1.0 - base) / circ))
        arc.length = base + kk * circ
        n, e, chi, _ = arc.end_state()
        old = self._segs[i + 1]
        ex = Clothoid((n, e), chi, old.k0, 0.0, old.length, 'loiter_exit')
        self._segs[i + 1] = ex
        n, e, chi, _ = ex.end_state()
        leg = self._segs[i + 2]
        self._segs[i + 2] = Line((n, e), chi, leg.length, leg.kind)
        self._restack(i + 1)

    # ------------------------------------------------------------------ footpoint
    def _foot(self, i, pn, pe, hR, s_guess):
        seg = self._segs[i]
        s = seg.project((pn, pe), s_guess)
        prof = self._prof
        S0 = seg.S0
        for _ in range(8):
            h, h1, h2, _, _ = prof.eval(S0 + s)
            if h1 == 0.0 and h2 == 0.0:
                break
            n, e, chi, k, _ = seg.eval(s)
            ct, st = math.cos(chi), math.sin(chi)
            dN, dE = pn - n, pe - e
            a_h = dN * ct + dE * st
            dyy = -dN * st + dE * ct
            q = 1.0 + h1 * h1
            cg = 1.0 / math.sqrt(q)
            sgm = h1 * cg
            dD = h - hR
            g = cg * a_h - sgm * dD
            dz = sgm * a_h + cg * dD
            gp = -(h2 / q) * dz + cg * k * dyy - 1.0 / cg
            if gp > -0.2:
                gp = -0.2
            step = -g / gp
            s += step
            if abs(step) < 1e-9:
                break
        return s

    def _track(self, pn, pe, hR):
        i = self._i
        segs = self._segs
        s = self._foot(i, pn, pe, hR, self._s)
        while s > segs[i].length and i < len(segs) - 1:
            i += 1
            s = self._foot(i, pn, pe, hR, 0.0)
        self._i, self._s = i, s
        return i, s

    @staticmethod
    def _kind(seg, prof_dir):
        if seg.kind == 'leg' and prof_dir:
            return 'climb' if prof_dir > 0 else 'descent'
        return seg.kind

    # ------------------------------------------------------------------ update
    def update(self, t_s, pos_ned, vel_ned, wind_ned_est=None, tas_mps=None, acc_ned=None):
        """Footpoint, deviations and T-frame rates for the aircraft state (see module doc).

        t_s [s], pos_ned [m], vel_ned [m/s] kinematic velocity, wind_ned_est [m/s] (horizontal
        part used for planning), tas_mps true airspeed (None: the plan's airspeed),
        acc_ned optional kinematic acceleration (default: finite difference of vel_ned).
        """
        pn, pe, pd = _xyz(pos_ned)
        vn, ve, vd = _xyz(vel_ned)
        if wind_ned_est is not None:
            self._wind = (float(wind_ned_est[0]), float(wind_ned_est[1]))
        if tas_mps is not None and tas_mps > 0.0:
            self._tas = float(tas_mps)
        if acc_ned is not None:
            self._acc = (float(acc_ned[0]), float(acc_ned[1]), float(acc_ned[2]))
        elif self._t_prev is not None and t_s > self._t_prev:
            dt = t_s - self._t_prev
            v0 = self._v_prev
            self._acc = ((vn - v0[0]) / dt, (ve - v0[1]) / dt, (vd - v0[2]) / dt)
        self._t_prev, self._v_prev = t_s, (vn, ve, vd)
        hR = -pd

        if not self._initialized:
            self._initial_plan()
            self._initialized = True
            self._i, self._s = 0, None
            self._s = self._foot(0, pn, pe, hR, None)
        i, s = self._track(pn, pe, hR)
        while not self._planning_done and i >= len(self._segs) - 2:
            self._plan_next()
            i, s = self._track(pn, pe, hR)

        seg = self._segs[i]
        # loiter bookkeeping
        if seg.kind == 'loiter':
            if self._loiter_seg != i:
                self._loiter_seg, self._loiter_t0 = i, t_s
            pl = self._pending_loiter
            if pl is not None and pl['index'] == i and \
                    t_s - self._loiter_t0 >= pl['duration_s']:
                self._finalize_loiter(s)
            fl = self._final_loiter
            if fl is not None and fl['index'] == i and not self._complete:
                if fl['duration_s'] is not None:
                    self._complete = t_s - self._loiter_t0 >= fl['duration_s']
                else:
                    self._complete = s >= TWO_PI * fl['R'] * fl['turns']
        if self._ext_index is not None and i >= self._ext_index:
            self._complete = True

        return self._outputs(t_s, seg, i, s, pn, pe, pd, vn, ve, vd)

    def _outputs(self, t_s, seg, i, s, pn, pe, pd, vn, ve, vd):
        n, e, chi, k, dk = seg.eval(s)
        h, h1, h2, h3, pdir = self._prof.eval(seg.S0 + s)
        self._prof_dir = pdir
        ct, st = math.cos(chi), math.sin(chi)
        q = 1.0 + h1 * h1
        cg = 1.0 / math.sqrt(q)
        sgm = h1 * cg
        g1 = h2 / q                                    # dgamma/dS
        g2 = h3 / q - 2.0 * h1 * h2 * h2 / (q * q)     # d2gamma/dS2
        dN, dE, dD = pn - n, pe - e, pd + h
        a_h = dN * ct + dE * st
        dx = cg * a_h - sgm * dD
        dy = -dN * st + dE * ct
        dz = sgm * a_h + cg * dD
        vt = vn * ct + ve * st
        vy = -vn * st + ve * ct
        Vx = cg * vt - sgm * vd
        Vz = sgm * vt + cg * vd
        den = 1.0 / cg - k * cg * dy + g1 * dz
        dmin = self.cfg.min_denominator
        if den < dmin:
            den = dmin
        Sd = Vx / den                                  # horizontal footpoint speed dS/dt
        dx_dot = Sd * (-g1 * dz + cg * k * dy) + Vx - Sd / cg
        dy_dot = vy - k * Sd * (cg * dx + sgm * dz)
        dz_dot = Vz + Sd * (g1 * dx + k * sgm * dy)
        chi_dot = k * Sd
        gam_dot = g1 * Sd
        an, ae, ad = self._acc
        Ax = cg * (an * ct + ae * st) - sgm * ad
        Nd = Sd * (-g1 * Vz + cg * k * vy) + Ax
        Dd = Sd * (sgm / (cg * cg) * g1 - dk * cg * dy + k * sgm * g1 * dy + g2 * dz) \
            - k * cg * dy_dot + g1 * dz_dot
        Sdd = (Nd - Sd * Dd) / den
        chi_ddot = dk * Sd * Sd + k * Sdd
        gam_ddot = g2 * Sd * Sd + g1 * Sdd
        VF_dot = Sdd / cg + Sd * Sd * sgm * g1 / (cg * cg)
        self._Sdot = Sd
        return TrajectoryData(
            t_s=t_s, dx=dx, dy=dy, dz=dz, dx_dot=dx_dot, dy_dot=dy_dot, dz_dot=dz_dot,
            chi_T=(chi + math.pi) % TWO_PI - math.pi, gamma_T=math.atan(h1),
            chi_T_dot=chi_dot, gamma_T_dot=gam_dot, chi_T_ddot=chi_ddot, gamma_T_ddot=gam_ddot,
            V_K_F_dot=VF_dot, ref_pos_ned=np.array([n, e, -h]), segment=i,
            segment_kind=self._kind(seg, pdir), complete=self._complete)

    @property
    def footpoint_speed(self):
        """Horizontal footpoint speed dS/dt of the last update [m/s]."""
        return getattr(self, '_Sdot', None)

    def state_at(self, S):
        """Planned trajectory at global horizontal arclength S (within the planned part):
        dict(pos_ned, chi, gamma, kappa, dkappa, dgamma_dS, segment, s)."""
        segs = self._segs
        j = 0
        for j in range(len(segs) - 1, -1, -1):
            if segs[j].S0 <= S:
                break
        seg = segs[j]
        s = S - seg.S0
        n, e, chi, k, dk = seg.eval(s)
        h, h1, h2, _, _ = self._prof.eval(S)
        return {'pos_ned': np.array([n, e, -h]), 'chi': chi, 'gamma': math.atan(h1),
                'kappa': k, 'dkappa': dk, 'dgamma_dS': h2 / (1.0 + h1 * h1), 'segment': j,
                's': s}

    # ------------------------------------------------------------------ re-planning
    @property
    def next_waypoint(self):
        """The plan waypoint not yet reached on the active segment (None when none is left).

        A fly-by counts as reached when its turn ends, a fly-over when it is overflown, a
        loiter when its exit clothoid begins (a final loiter is never left)."""
        j = self._seg_tgt[self._i] if self._initialized else 0
        return self._targets[j].wp if j < len(self._targets) else None

    def rejoin(self, t_s, pos_ned, vel_ned, wind_ned_est=None, tas_mps=None):
        """A new generator from the present state on to the rest of the plan.

        The new plan (``dataclasses.replace`` of this plan) starts at the present position
        and altitude (-pos_ned[2]) on the course atan2(v_E, v_N) and has the waypoints from
        :attr:`next_waypoint` on, so the start capture turn (``geo.capture_turn``) turns onto
        the leg to it; then it flies on exactly like this plan (types, loiters, altitudes,
        config, airspeed).  A loiter being flown is rejoined with the turns / duration still
        to fly.  The trajectory starts at the present altitude (dz = 0); the climb/descent
        to the next waypoint's altitude runs on the capture leg.  Point waypoints (but the
        last) closer than the capture turn radius are skipped (warning).  After the plan is
        complete the new generator is complete from the start (on the final loiter, or
        straight on from the present state).  Radii use this generator's wind estimate and TAS
        (or wind_ned_est / tas_mps if given); the new generator has already processed
        (t_s, pos_ned, vel_ned).
        See docs/trajectory_generation.md, "Re-planning for the auto-flight modes".
        """
        start = self._present(pos_ned, vel_ned)
        est = self._estimates(wind_ned_est, tas_mps)
        if self._complete:
            return self._completed(t_s, pos_ned, vel_ned, start, est)
        if not self._initialized:
            wps = list(self.plan.waypoints) if self.plan.start is None else \
                [tg.wp for tg in self._targets]
        else:
            j = self._seg_tgt[self._i]
            wps = [tg.wp for tg in self._targets[j:]]
            if wps and self._targets[j].type == 'loiter' and \
                    self._segs[self._i].kind in ('loiter_entry', 'loiter'):
                wps[0] = self._loiter_rest(t_s, self._targets[j])
        if not wps:
            return self._completed(t_s, pos_ned, vel_ned, start, est)
        warnings = []
        P = (start['north_m'], start['east_m'])
        R_cap, _ = self._turn_params(est[2])         # the start capture turn's radius

        def dist(w):
            return math.hypot(w.north_m - P[0], w.east_m - P[1])

        while len(wps) > 1 and wps[0].type != 'loiter' and dist(wps[0]) < R_cap:
            warnings.append('rejoin: waypoint %s only %.0f m away (capture radius %.0f m); '
                            'skipped' % (wps[0].index, dist(wps[0]), R_cap))
            wps.pop(0)
        if wps[0].type == 'loiter':
            wps[0] = self._loiter_join(wps[0], start, est, warnings)
        elif dist(wps[0]) < 1.0:            # over the last waypoint: the plan is complete
            return self._completed(t_s, pos_ned, vel_ned, start, est)
        return self._spawn(_replace(self.plan, start=start, waypoints=wps), t_s, pos_ned,
                           vel_ned, est, warnings)

    def loiter_here(self, t_s, pos_ned, vel_ned, radius_m=None, direction='right',
                    wind_ned_est=None, tas_mps=None):
        """A new generator that loiters about a centre abeam the present state, never complete.

        Plan: start = present state, one loiter waypoint at the present altitude with
        duration_s = inf.  The centre lies R + p to the ``direction`` side and m ahead
        (``geo.clothoid_shift``), so the path starts at the aircraft with its course and zero
        curvature and the loiter-entry clothoid ends on the circle of radius R (footpoint
        distance from the centre <= sqrt((R + p)^2 + m^2), R from the circle entry on).
        R: radius_m, default the 5 deg/s rule at V_a + |w| with the current wind (like the
        plan's loiters).  Wind/TAS estimates as in :meth:`rejoin`.
        """
        if direction not in ('left', 'right'):
            raise ValueError("direction must be 'left' or 'right', got %r" % (direction,))
        start = self._present(pos_ned, vel_ned)
        est = self._estimates(wind_ned_est, tas_mps)
        c, R = self._here_centre(start, direction, radius_m, est)
        base = self.plan.waypoints[-1]
        wp = _replace(base, north_m=c[0], east_m=c[1], alt_m=start['alt_m'], type='loiter',
                      radius_m=R, direction=direction, turns=None, duration_s=math.inf,
                      index=None)
        return self._spawn(_replace(self.plan, start=start, waypoints=[wp]), t_s, pos_ned,
                           vel_ned, est)

    @staticmethod
    def _present(pos_ned, vel_ned):
        """Start dict of the present state (course from the horizontal velocity)."""
        return {'north_m': float(pos_ned[0]), 'east_m': float(pos_ned[1]),
                'alt_m': -float(pos_ned[2]),
                'heading_rad': math.atan2(float(vel_ned[1]), float(vel_ned[0]))}

    def _estimates(self, wind_ned_est, tas_mps):
        """(wind_ne, tas, V_a + |w|) for re-planning: the given estimates, else this
        generator's; V_a + |w| is the speed of the start capture turn and of loiters."""
        wind = self._wind if wind_ned_est is None else \
            (float(wind_ned_est[0]), float(wind_ned_est[1]))
        tas = float(tas_mps) if tas_mps is not None and tas_mps > 0.0 else self._tas
        return wind, tas, max(tas, self._airspeed_cmd) + math.hypot(*wind)

    def _here_centre(self, start, direction, radius_m, est):
        """(centre, R) of the loiter circle entered tangentially from the start state: the
        entry clothoid (0 -> 1/R over L) starts there, the centre lies m + 1 cm ahead and
        R + p to the turn side (geo.clothoid_shift; the 1 cm keeps the entry from starting
        behind the leg start by round-off)."""
        R, L = self._turn_params(est[2], radius_m)
        p, m = geo.clothoid_shift(R, L)
        sg = -1.0 if direction == 'left' else 1.0
        chi = start['heading_rad']
        a, b = m + 0.01, sg * (R + p)
        return (start['north_m'] + a * math.cos(chi) - b * math.sin(chi),
                start['east_m'] + a * math.sin(chi) + b * math.cos(chi)), R

    def _loiter_join(self, wp, start, est, warnings):
        """The loiter waypoint to capture first: re-centred onto the tangential entry from the
        start state if that moves it by less than R/4 (the aircraft is flying the circle
        already; the capture turn would loop or find no tangent), moved 1 m if the start is
        over its centre (the generator would take it for the start point)."""
        c, R = self._here_centre(start, getattr(wp, 'direction', 'right'),
                                 getattr(wp, 'radius_m', None), est)
        shift = math.hypot(c[0] - wp.north_m, c[1] - wp.east_m)
        if shift < 0.25 * R:
            warnings.append('rejoin: loiter %s re-centred by %.0f m for a tangential entry'
                            % (wp.index, shift))
            return _replace(wp, north_m=c[0], east_m=c[1])
        if math.hypot(wp.north_m - start['north_m'], wp.east_m - start['east_m']) < 1.0:
            chi = start['heading_rad']
            warnings.append('rejoin: over the centre of loiter %s; centre moved 1 m' % wp.index)
            return _replace(wp, north_m=wp.north_m + math.cos(chi),
                            east_m=wp.east_m + math.sin(chi))
        return wp

    def _loiter_rest(self, t_s, tg):
        """Loiter waypoint of target tg with the turns / duration still to fly (counted from
        the circle entry, like the plan's)."""
        if self._segs[self._i].kind != 'loiter':
            return tg.wp                     # still on the entry clothoid: all of it
        turns, dur = self._loiter_amount(tg)
        if dur is not None:
            t0 = self._loiter_t0 if self._loiter_t0 is not None else t_s
            return _replace(tg.wp, duration_s=max(dur - (t_s - t0), 0.0), turns=None)
        flown = max(self._s, 0.0) / (TWO_PI * tg.R)
        return _replace(tg.wp, turns=max(turns - flown, 0.0), duration_s=None)

    def _completed(self, t_s, pos_ned, vel_ned, start, est):
        """A complete generator: on the final loiter, or straight on from the present state."""
        last = self._targets[-1].wp if self._targets else self.plan.waypoints[-1]
        warnings = []
        if last.type == 'loiter':
            wp = self._loiter_join(last, start, est, warnings)
        else:
            chi = start['heading_rad']
            wp = _replace(last, north_m=start['north_m'] + 1000.0 * math.cos(chi),
                          east_m=start['east_m'] + 1000.0 * math.sin(chi),
                          alt_m=start['alt_m'], type='fly_by', radius_m=None)
        return self._spawn(_replace(self.plan, start=start, waypoints=[wp]), t_s, pos_ned,
                           vel_ned, est, warnings, complete=True)

    def _spawn(self, plan, t_s, pos_ned, vel_ned, est, warnings=(), complete=False):
        """New generator on plan with this one's config and the wind/TAS estimates est,
        updated once with the present state.  The acceleration estimate (finite difference
        of vel_ned) carries over if this generator was updated within the last 0.5 s (not
        after a pause, e.g. while the trajectory was suspended in heading hold)."""
        gen = TrajectoryGenerator(plan, self.cfg)
        gen._wind, gen._tas = est[0], est[1]
        if self._t_prev is not None and 0.0 <= t_s - self._t_prev <= 0.5:
            gen._t_prev, gen._v_prev, gen._acc = self._t_prev, self._v_prev, self._acc
        gen.warnings = list(warnings)
        gen._complete = bool(complete)
        gen.update(t_s, pos_ned, vel_ned)
        return gen

    # ------------------------------------------------------------------ output path
    def path_points(self, ds_m=20.0):
        """(N, 3) NED points of the trajectory planned so far (inf segments: one circle of a
        loiter, 1 km of the final extension line)."""
        pts = []
        prof = self._prof
        cur = prof._cur
        for seg in self._segs:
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


def _replace(obj, **changes):
    """dataclasses.replace, or a shallow copy with the changes for other plan/waypoint types."""
    if dataclasses.is_dataclass(obj):
        return dataclasses.replace(obj, **changes)
    new = copy.copy(obj)
    for k, v in changes.items():
        setattr(new, k, v)
    return new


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
        V = float(plan.airspeed_kt) * KT_TO_MPS + float(wind_mps)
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
