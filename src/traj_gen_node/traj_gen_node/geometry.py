"""Horizontal path geometry and vertical profile of the waypoint trajectory (ROS-free).

Horizontal plane: north/east of the NED frame (flat earth).  Every segment is parameterised by
its *horizontal* arclength ``s`` in ``[0, length]`` (``length`` may be ``inf`` for an open-ended
loiter circle or the final extension line).  Course ``chi`` is measured from north towards east;
the horizontal curvature ``kappa = dchi/ds`` is signed, **positive for a right turn**
(clockwise seen from above).  Unit tangent ``t = (cos chi, sin chi)``, right normal
``n = (-sin chi, cos chi)`` (the T frame's y axis).

Segments: :class:`Line`, :class:`Arc` (constant curvature), :class:`Clothoid` (curvature linear
in ``s``; positions by Fresnel integrals at construction, then a node table with 3-point
Gauss-Legendre quadrature from the nearest node so that the per-step evaluation is plain
``math``).  Each has ``eval(s) -> (n, e, chi, kappa, dkappa)``, ``position``, ``chi``,
``tangent``, ``kappa``, ``dkappa``, ``length`` and ``project(p_ne, s_guess=None) -> s``
(footpoint of the horizontal perpendicular, closed form for lines/arcs, safeguarded Newton
with a bracketing fallback for clothoids; the result may lie slightly outside [0, length],
i.e. on the segment's analytic extension).

Manoeuvres (all built by chaining segment end states, hence exactly G2-continuous):

* :func:`turn_from_point` - clothoid / arc / clothoid of a given signed turn angle; for
  ``|delta| <= L_cl / R`` a clothoid pair without arc (length ``L_cl`` each, peak curvature
  ``|delta| / L_cl <= 1/R``: the deflection is split equally).
* :func:`fly_by_turn` - the symmetric turn tangent to both legs, cutting the waypoint;
  :func:`fly_by_distance` its start/end distance from the waypoint; :func:`min_leg_length`.
* :func:`fly_over_turns` - over the waypoint, turn beyond the new course by an intercept
  angle, straight intercept, turn back onto the next leg (fly-by turn at the intercept point).
* :func:`clothoid_shift`, :func:`tangent_line` - for loiter entry/exit and leg lines between
  points and (shifted) circles; :func:`capture_turn` - turn from a start state onto a line
  through a point / tangent to a circle.
* :class:`VerticalProfile` - altitude ``h(S)`` over the global horizontal arclength ``S``:
  level, or climbs/descents with parabolic blends (constant ``h''``) at both ends.
"""
import math

import numpy as np
from scipy.special import fresnel

from autoflight_common.frames import wrap_pi

TWO_PI = 2.0 * math.pi
_GL_X = (-math.sqrt(0.6), 0.0, math.sqrt(0.6))
_GL_W = (5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0)


def _sinc_half(x):
    """sin(x/2) / (x/2), stable near 0."""
    h = 0.5 * x
    if abs(h) < 1e-4:
        return 1.0 - h * h / 6.0
    return math.sin(h) / h


def curve_displacement(chi0, k0, c, s):
    """Exact displacement (dn, de) along a curve chi(u) = chi0 + k0 u + c u^2 / 2, u in [0, s].

    Fresnel integrals (scipy.special.fresnel) for c != 0 (completing the square), closed form
    for arcs and lines.  Used at planning time only.
    """
    if abs(c) * s * s < 1e-12:
        # arc (or line): chord 2 sin(k s / 2) / k along the mean course
        chord = s * _sinc_half(k0 * s)
        chm = chi0 + 0.5 * k0 * s
        dn, de = chord * math.cos(chm), chord * math.sin(chm)
        if c != 0.0:   # first-order correction of the tiny sharpness
            # d/dc of the displacement at c = 0: integral i u^2/2 e^{i chi} du ~ s^3/6 i e^{i chm}
            corr = c * s ** 3 / 6.0
            dn -= corr * math.sin(chm)
            de += corr * math.cos(chm)
        return dn, de
    sg = 1.0 if c > 0.0 else -1.0
    a = math.sqrt(abs(c) / math.pi)
    u0 = k0 / c
    S0, C0 = fresnel(u0 * a)
    S1, C1 = fresnel((u0 + s) * a)
    ire = float(C1 - C0) / a
    iim = sg * float(S1 - S0) / a
    phi0 = chi0 - k0 * k0 / (2.0 * c)
    cp, sp = math.cos(phi0), math.sin(phi0)
    return cp * ire - sp * iim, sp * ire + cp * iim


# ============================================================================ segments

class Segment:
    """Base class of horizontal path segments (see the module docstring)."""
    kind = 'segment'

    #: global horizontal arclength at s = 0 (set by the generator when the segment is appended)
    S0 = 0.0
    length = 0.0

    def eval(self, s):  # pragma: no cover - abstract
        raise NotImplementedError

    def position(self, s):
        n, e = self.eval(s)[:2]
        return np.array([n, e])

    def chi(self, s):
        return self.eval(s)[2]

    def tangent(self, s):
        c = self.eval(s)[2]
        return np.array([math.cos(c), math.sin(c)])

    def kappa(self, s):
        return self.eval(s)[3]

    def dkappa(self, s):
        return self.eval(s)[4]

    def start_state(self):
        """(n, e, chi, kappa) at s = 0."""
        return self.eval(0.0)[:4]

    def end_state(self):
        """(n, e, chi, kappa) at s = length (exact)."""
        return self.eval(self.length)[:4]

    def project(self, p_ne, s_guess=None):  # pragma: no cover - abstract
        raise NotImplementedError

    def __repr__(self):
        n, e, chi, k = self.start_state()
        return '%s(%s, p0=(%.1f, %.1f), chi0=%.2f deg, k0=%.3g, L=%.1f)' % (
            type(self).__name__, self.kind, n, e, math.degrees(chi), k, self.length)


class Line(Segment):
    """Straight line from p0 along course chi0."""

    def __init__(self, p0, chi0, length, kind='leg'):
        self.n0, self.e0 = float(p0[0]), float(p0[1])
        self.chi0 = float(chi0)
        self.c0, self.s0 = math.cos(self.chi0), math.sin(self.chi0)
        self.length = float(length)
        self.kind = kind

    def eval(self, s):
        return self.n0 + s * self.c0, self.e0 + s * self.s0, self.chi0, 0.0, 0.0

    def project(self, p_ne, s_guess=None):
        return (p_ne[0] - self.n0) * self.c0 + (p_ne[1] - self.e0) * self.s0


class Arc(Segment):
    """Circular arc from p0, initial course chi0, constant signed curvature kappa (+ right)."""

    def __init__(self, p0, chi0, kappa, length, kind='arc'):
        if kappa == 0.0:
            raise ValueError('Arc needs a non-zero curvature (use Line)')
        self.n0, self.e0 = float(p0[0]), float(p0[1])
        self.chi0 = float(chi0)
        self.k = float(kappa)
        self.r = 1.0 / self.k                     # signed radius
        self.radius = abs(self.r)
        self.cn = self.n0 - self.r * math.sin(self.chi0)   # centre: p0 + r n(chi0)
        self.ce = self.e0 + self.r * math.cos(self.chi0)
        self.length = float(length)
        self.kind = kind

    @property
    def center(self):
        return np.array([self.cn, self.ce])

    def eval(self, s):
        chi = self.chi0 + self.k * s
        return (self.cn + self.r * math.sin(chi), self.ce - self.r * math.cos(chi),
                chi, self.k, 0.0)

    def project(self, p_ne, s_guess=None):
        vn, ve = p_ne[0] - self.cn, p_ne[1] - self.ce
        if vn * vn + ve * ve < 1e-18:
            return 0.0 if s_guess is None else s_guess
        sg = 1.0 if self.k > 0.0 else -1.0
        chi_p = math.atan2(sg * vn, -sg * ve)       # course of the path point nearest p
        if s_guess is None:
            s_ref = 0.5 * self.length if math.isfinite(self.length) else 0.0
        else:
            s_ref = s_guess
        d = chi_p - (self.chi0 + self.k * s_ref)
        d = (d + math.pi) % TWO_PI - math.pi
        return s_ref + d / self.k


class Clothoid(Segment):
    """Clothoid: curvature linear in s from k0 to k1 over length L (k1 != k0).

    Exact positions by Fresnel integrals at construction (node table every <= 4 m); the
    per-step evaluation integrates exp(i chi) from the nearest node with 3-point
    Gauss-Legendre (error < 1e-9 m for node spacings of metres).
    """

    NODE_SPACING_M = 4.0

    def __init__(self, p0, chi0, k0, k1, length, kind='clothoid'):
        if not (length > 0.0 and math.isfinite(length)):
            raise ValueError('Clothoid needs a positive finite length')
        self.n0, self.e0 = float(p0[0]), float(p0[1])
        self.chi0 = float(chi0)
        self.k0, self.k1 = float(k0), float(k1)
        self.length = L = float(length)
        self.c = (self.k1 - self.k0) / L
        self.kind = kind
        self._nodes = None
        dn, de = curve_displacement(self.chi0, self.k0, self.c, L)
        self._end = (self.n0 + dn, self.e0 + de, self._chi(L), self.k1)

    def _chi(self, s):
        return self.chi0 + s * (self.k0 + 0.5 * self.c * s)

    def _build_nodes(self):
        L = self.length
        N = max(4, int(math.ceil(L / self.NODE_SPACING_M)))
        h = L / N
        sj = np.arange(N + 1) * h
        # vectorised exact displacement from s = 0
        c, k0, chi0 = self.c, self.k0, self.chi0
        if abs(c) * L * L < 1e-12:
            pts = [curve_displacement(chi0, k0, c, float(x)) for x in sj]
            nn = [self.n0 + p[0] for p in pts]
            ee = [self.e0 + p[1] for p in pts]
        else:
            sg = 1.0 if c > 0.0 else -1.0
            a = math.sqrt(abs(c) / math.pi)
            u0 = k0 / c
            S, C = fresnel((u0 + sj) * a)
            S0, C0 = fresnel(u0 * a)
            ire = (C - C0) / a
            iim = sg * (S - S0) / a
            phi0 = chi0 - k0 * k0 / (2.0 * c)
            cp, sp = math.cos(phi0), math.sin(phi0)
            nn = (self.n0 + cp * ire - sp * iim).tolist()
            ee = (self.e0 + sp * ire + cp * iim).tolist()
        self._nodes = (h, N, nn, ee)

    def eval(self, s):
        c, k0 = self.c, self.k0
        chi = self.chi0 + s * (k0 + 0.5 * c * s)
        k = k0 + c * s
        if s == self.length:
            return self._end[0], self._end[1], chi, k, c
        if self._nodes is None:
            self._build_nodes()
        h, N, nn, ee = self._nodes
        j = int(round(s / h))
        if j < 0:
            j = 0
        elif j > N:
            j = N
        d = s - j * h
        if abs(d) > 3.0 * h:    # far on the analytic extension: exact
            dn, de = curve_displacement(self.chi0, k0, c, s)
            return self.n0 + dn, self.e0 + de, chi, k, c
        sj = j * h
        chj = self.chi0 + sj * (k0 + 0.5 * c * sj)
        kj = k0 + c * sj
        hd = 0.5 * d
        sn = se = 0.0
        for x, w in zip(_GL_X, _GL_W):
            u = hd * (1.0 + x)
            ph = chj + u * (kj + 0.5 * c * u)
            sn += w * math.cos(ph)
            se += w * math.sin(ph)
        return nn[j] + hd * sn, ee[j] + hd * se, chi, k, c

    def end_state(self):
        return self._end

    def _g(self, pn, pe, s):
        n, e, chi, k, _ = self.eval(s)
        ct, st = math.cos(chi), math.sin(chi)
        dn, de = pn - n, pe - e
        return dn * ct + de * st, -dn * st + de * ct, k

    def project(self, p_ne, s_guess=None):
        pn, pe = float(p_ne[0]), float(p_ne[1])
        L = self.length
        if s_guess is None or not math.isfinite(s_guess):
            return self._project_bracketed(pn, pe)
        s = min(max(s_guess, -0.5 * L), 1.5 * L)
        for _ in range(12):
            g, dy, k = self._g(pn, pe, s)
            gp = -1.0 + k * dy            # dg/ds
            if gp > -0.2:                 # beyond the centre of curvature: keep Newton sane
                gp = -0.2
            step = -g / gp
            lim = 0.25 * L + 1.0
            if step > lim:
                step = lim
            elif step < -lim:
                step = -lim
            s += step
            if abs(step) < 1e-9 * (1.0 + L):
                return s
            if s < -0.5 * L or s > 1.5 * L:
                break
        return self._project_bracketed(pn, pe)

    def _project_bracketed(self, pn, pe):
        """Global fallback: sample g on [-L/2, 3L/2], bisect the sign change nearest p."""
        L = self.length
        xs = np.linspace(-0.5 * L, 1.5 * L, 81)
        gs = [self._g(pn, pe, float(x))[0] for x in xs]
        best, best_d2 = None, math.inf
        for i in range(len(xs) - 1):
            if gs[i] >= 0.0 and gs[i + 1] < 0.0 or gs[i] == 0.0:
                a, b = float(xs[i]), float(xs[i + 1])
                ga = gs[i]
                for _ in range(60):
                    m = 0.5 * (a + b)
                    gm = self._g(pn, pe, m)[0]
                    if (gm >= 0.0) == (ga >= 0.0):
                        a, ga = m, gm
                    else:
                        b = m
                    if b - a < 1e-10 * (1.0 + L):
                        break
                s = 0.5 * (a + b)
                n, e = self.eval(s)[:2]
                d2 = (pn - n) ** 2 + (pe - e) ** 2
                if d2 < best_d2:
                    best, best_d2 = s, d2
        if best is None:   # no perpendicular foot: nearest end
            d0 = self._g(pn, pe, 0.0)
            return 0.0 if d0[0] < 0.0 else L
        return best


def sample(seg, ds=20.0, max_len=None):
    """(N, 2) positions along a segment every <= ds metres (max_len caps inf lengths)."""
    L = seg.length
    if not math.isfinite(L):
        L = max_len if max_len is not None else 0.0
    n = max(1, int(math.ceil(L / ds)))
    return np.array([seg.eval(float(s))[:2] for s in np.linspace(0.0, L, n + 1)])


# ============================================================================ turns

def turn_radius(ground_speed_mps, turn_rate_rad_s):
    """R = V_K / chi_dot."""
    return ground_speed_mps / turn_rate_rad_s


def clothoid_length(V, R, roll_rate_max, tau_roll, k_tau=3.0, g=9.80665):
    """Clothoid length [m]: the bank builds from 0 to phi = atan(V^2 / (g R)) along it.

    t_cl = max(phi / p_max, k_tau * tau_roll), L_cl = V * t_cl (V the maximum expected
    ground speed in the turn, so the roll rate needed is never above p_max).
    """
    phi = math.atan(V * V / (g * R))
    t_cl = max(phi / roll_rate_max, k_tau * tau_roll)
    return V * t_cl


def max_ground_speed(V_a, wind_ne, chi_start, sweep):
    """Maximum ground speed over the courses chi_start + u * sweep, u in [0, 1].

    Ground speed along course chi: V_K = w . e_chi + sqrt(V_a^2 - |w x e_chi|^2); it decreases
    monotonically with the angle from the downwind course, so the maximum is at the swept course
    nearest downwind (V_a + |w| if downwind is swept).  ``sweep = None``: all courses.
    """
    wn, we = float(wind_ne[0]), float(wind_ne[1])
    w = math.hypot(wn, we)
    if w < 1e-9:
        return V_a
    if sweep is None or abs(sweep) >= TWO_PI:
        return V_a + w
    chi_w = math.atan2(we, wn)
    sg = 1.0 if sweep >= 0.0 else -1.0
    x = (sg * (chi_w - chi_start)) % TWO_PI
    if x <= abs(sweep):
        chi = chi_w
    else:
        # nearer end of the swept interval
        d_start = abs(wrap_pi(chi_w - chi_start))
        d_end = abs(wrap_pi(chi_w - (chi_start + sweep)))
        chi = chi_start if d_start <= d_end else chi_start + sweep
    return ground_speed(V_a, wind_ne, chi)


def ground_speed(V_a, wind_ne, chi):
    """Ground speed [m/s] along course chi with airspeed V_a and horizontal wind (wn, we)."""
    c, s = math.cos(chi), math.sin(chi)
    wn, we = float(wind_ne[0]), float(wind_ne[1])
    along = wn * c + we * s
    cross = -wn * s + we * c
    return along + math.sqrt(max(V_a * V_a - cross * cross, 0.0))


def turn_from_point(p0, chi0, delta, R, L_cl, kinds=('clothoid_in', 'arc', 'clothoid_out')):
    """Segments of a turn by the signed angle delta (+ right) starting at (p0, chi0).

    ``|delta| > L_cl / R``: clothoid (0 -> +-1/R, length L_cl), arc, clothoid (+-1/R -> 0);
    otherwise a clothoid pair (0 -> kp -> 0, each of length L_cl, kp = delta / L_cl), i.e. the
    deflection split equally and the curvature peak below 1/R.  Empty list for delta == 0.
    """
    ad = abs(delta)
    if ad < 1e-12:
        return []
    sg = 1.0 if delta > 0.0 else -1.0
    k = sg / R
    p0 = (float(p0[0]), float(p0[1]))
    if L_cl <= 0.0:
        return [Arc(p0, chi0, k, ad * R, kinds[1])]
    if L_cl / R < ad:
        c1 = Clothoid(p0, chi0, 0.0, k, L_cl, kinds[0])
        n, e, chi, _ = c1.end_state()
        a = Arc((n, e), chi, k, (ad - L_cl / R) * R, kinds[1])
        n, e, chi, _ = a.end_state()
        c2 = Clothoid((n, e), chi, k, 0.0, L_cl, kinds[2])
        return [c1, a, c2]
    kp = sg * ad / L_cl
    c1 = Clothoid(p0, chi0, 0.0, kp, L_cl, kinds[0])
    n, e, chi, _ = c1.end_state()
    c2 = Clothoid((n, e), chi, kp, 0.0, L_cl, kinds[2])
    return [c1, c2]


def _turn_exit(chi0, delta, R, L_cl):
    """Exit point (relative to the start) of turn_from_point from the origin."""
    segs = turn_from_point((0.0, 0.0), chi0, delta, R, L_cl)
    if not segs:
        return 0.0, 0.0
    n, e, _, _ = segs[-1].end_state()
    return n, e


def fly_by_distance_angle(chi_in, delta, R, L_cl):
    """Distance from the corner to the start (= end) of the symmetric fly-by turn."""
    if abs(delta) < 1e-12:
        return 0.0
    if abs(delta) >= math.pi - 1e-6:
        raise ValueError('fly-by turn of %.1f deg is not possible' % math.degrees(delta))
    en, ee = _turn_exit(chi_in, delta, R, L_cl)
    # symmetric turn: exit - start = d (u1 + u2)
    un = math.cos(chi_in) + math.cos(chi_in + delta)
    ue = math.sin(chi_in) + math.sin(chi_in + delta)
    return (en * un + ee * ue) / (un * un + ue * ue)


def _course(a, b):
    return math.atan2(float(b[1]) - float(a[1]), float(b[0]) - float(a[0]))


def fly_by_distance(p_prev, p_wp, p_next, R, L_cl):
    """Distance [m] from p_wp at which the fly-by turn starts (on the inbound leg) and ends."""
    chi1 = _course(p_prev, p_wp)
    delta = wrap_pi(_course(p_wp, p_next) - chi1)
    return fly_by_distance_angle(chi1, delta, R, L_cl)


def fly_by_turn(p_prev, p_wp, p_next, R, L_cl):
    """Symmetric clothoid-arc-clothoid (or clothoid pair) turn tangent to both legs at p_wp.

    Returns the segments (kinds clothoid_in, arc, clothoid_out); the turn starts
    ``fly_by_distance(...)`` before p_wp on the inbound leg and ends as far after it on the
    outbound leg.  Empty list for collinear legs.
    """
    chi1 = _course(p_prev, p_wp)
    delta = wrap_pi(_course(p_wp, p_next) - chi1)
    d = fly_by_distance_angle(chi1, delta, R, L_cl)
    p0 = (float(p_wp[0]) - d * math.cos(chi1), float(p_wp[1]) - d * math.sin(chi1))
    return turn_from_point(p0, chi1, delta, R, L_cl)


def min_leg_length(p_a, p_b, p_c, p_d, R_b, L_b, R_c, L_c):
    """Horizontal length the leg p_b -> p_c needs for the fly-by turns at p_b and p_c.

    (p_a: the waypoint before p_b, p_d: the one after p_c; pass None for a leg end without a
    turn, e.g. the first or last waypoint.)
    """
    need = 0.0
    if p_a is not None:
        need += fly_by_distance(p_a, p_b, p_c, R_b, L_b)
    if p_d is not None:
        need += fly_by_distance(p_b, p_c, p_d, R_c, L_c)
    return need


def fly_over_turns(p_wp, chi_in, chi_out, R, L_cl, theta_max, theta_min=math.radians(0.05),
                   n_theta=60):
    """Fly-over manoeuvre: the path passes exactly over p_wp on course chi_in, then rejoins the
    line through p_wp with course chi_out.

    Construction: turn (clothoid-arc-clothoid) starting *at* p_wp by delta + sign(delta) theta
    (beyond the new course by the intercept angle theta), straight intercept (kind
    'intercept'), then a fly-by turn by -sign(delta) theta at the intercept point onto the
    outbound line.  theta is the largest value in [theta_min, theta_max] for which the
    intercept line is long enough for the second turn (geometric search grid).  Fallback
    (no theta fits): a single turn by delta, exiting on a line parallel to the outbound line (offset
    returned in info).  Returns (segments, info dict).
    """
    delta = wrap_pi(chi_out - chi_in)
    info = {'delta': delta, 'theta': 0.0, 'offset_m': 0.0}
    if abs(delta) < 1e-9:
        return [], info
    sg = 1.0 if delta > 0.0 else -1.0
    wn, we = float(p_wp[0]), float(p_wp[1])
    n2n, n2e = -math.sin(chi_out), math.cos(chi_out)
    for theta in np.geomspace(theta_max, theta_min, n_theta):
        theta = float(theta)
        t1 = turn_from_point((wn, we), chi_in, sg * (abs(delta) + theta), R, L_cl)
        en, ee, chie, _ = t1[-1].end_state()
        y = (en - wn) * n2n + (ee - we) * n2e
        if sg * y >= 0.0:
            continue
        t_int = abs(y) / math.sin(theta)
        d2 = fly_by_distance_angle(chie, -sg * theta, R, L_cl)
        if t_int < d2:
            continue
        lin = Line((en, ee), chie, t_int - d2, 'intercept')
        qn, qe, _, _, _ = lin.eval(lin.length)
        t2 = turn_from_point((qn, qe), chie, -sg * theta, R, L_cl)
        info['theta'] = theta
        return t1 + [lin] + t2, info
    t1 = turn_from_point((wn, we), chi_in, delta, R, L_cl)
    en, ee, _, _ = t1[-1].end_state()
    info['offset_m'] = (en - wn) * n2n + (ee - we) * n2e
    return t1, info


def clothoid_shift(R, L_cl):
    """(p, m) of a clothoid from a line (curvature 0 -> 1/R over L_cl): the osculating circle at
    its end has its centre at perpendicular distance R + p from the line and m along the line
    from the clothoid's start."""
    if L_cl <= 0.0:
        return 0.0, 0.0
    x, y = curve_displacement(0.0, 0.0, 1.0 / (R * L_cl), L_cl)
    tau = L_cl / (2.0 * R)
    return y - R * (1.0 - math.cos(tau)), x - R * math.sin(tau)


def tangent_line(c1, r1, c2, r2):
    """Directed line leaving 'object' 1 and reaching 'object' 2.

    An object is a centre with a *signed* radius: 0 for a point, +rho for a circle flown
    clockwise (right turn, centre right of the path), -rho counter-clockwise.  Returns
    (chi, P1, P2): course and tangent points on object 1 and 2, or None when no such line
    exists (|r2 - r1| > centre distance).
    """
    dn, de = float(c2[0]) - float(c1[0]), float(c2[1]) - float(c1[1])
    d = math.hypot(dn, de)
    rho = r2 - r1
    if d < 1e-9 or abs(rho) > d:
        return None
    chi = math.atan2(de, dn) - math.asin(rho / d)
    nn, ne = -math.sin(chi), math.cos(chi)
    P1 = (float(c1[0]) - r1 * nn, float(c1[1]) - r1 * ne)
    P2 = (float(c2[0]) - r2 * nn, float(c2[1]) - r2 * ne)
    return chi, P1, P2


def capture_turn(p0, chi0, c_target, r_target, R, L_cl, prefer=None, step_deg=2.0):
    """Turn from the state (p0, chi0) onto a line through a point (r_target = 0) or tangent to a
    circle (signed radius r_target, see :func:`tangent_line`).

    Solves for the signed turn angle delta (bracket scan + bisection) so that the exit line of
    ``turn_from_point(p0, chi0, delta, R, L_cl)`` has the target at lateral offset r_target
    and ahead.  Tries the direction towards the target first (or ``prefer`` = +1/-1).
    Returns (delta, segments) or None when neither direction works (target inside the turn).
    """
    cn, ce = float(c_target[0]), float(c_target[1])

    def f(delta):
        if abs(delta) < 1e-12:
            en, ee, chi = float(p0[0]), float(p0[1]), chi0
        else:
            en, ee, chi, _ = turn_from_point(p0, chi0, delta, R, L_cl)[-1].end_state()
        vn, ve = cn - en, ce - ee
        lat = -vn * math.sin(chi) + ve * math.cos(chi) - r_target
        ahead = vn * math.cos(chi) + ve * math.sin(chi)
        return lat, ahead

    lat0, ahead0 = f(0.0)
    scale = math.hypot(cn - float(p0[0]), ce - float(p0[1])) + abs(r_target) + 1.0
    if abs(lat0) < 1e-9 * scale and ahead0 > 0.0:
        return 0.0, []
    if prefer is None:
        # lateral offset > 0 means the target line lies to the right: turn right first
        prefer = 1.0 if lat0 > 0.0 else -1.0
    for sg in (prefer, -prefer):
        prev = (0.0, lat0, ahead0)
        n = int(math.ceil(360.0 / step_deg))
        for i in range(1, n + 1):
            dlt = sg * math.radians(min(i * step_deg, 359.9))
            lat, ahead = f(dlt)
            if ahead > 0.0 and prev[2] > 0.0 and (lat == 0.0 or (lat > 0.0) != (prev[1] > 0.0)):
                a, fa, b = prev[0], prev[1], dlt
                for _ in range(60):
                    m = 0.5 * (a + b)
                    fm = f(m)[0]
                    if (fm > 0.0) == (fa > 0.0):
                        a, fa = m, fm
                    else:
                        b = m
                    if abs(b - a) < 1e-12:
                        break
                d = 0.5 * (a + b)
                return d, turn_from_point(p0, chi0, d, R, L_cl)
            prev = (dlt, lat, ahead)
    return None


# ============================================================================ vertical

class VerticalProfile:
    """Altitude h(S) over the global horizontal arclength S.

    Level at ``h_init`` until the first climb; climbs are lists of quadratic pieces
    ``h = h0 + m0 x + a x^2 / 2`` (x = S - S_start) that must be added in increasing S; between
    climbs the altitude stays at the previous climb's end.  ``eval(S) -> (h, h', h'', h''')``
    (h''' = 0 inside pieces; the blends make h'' piecewise constant).
    """

    def __init__(self, h_init):
        self.h_init = float(h_init)
        self._pieces = []     # (S0, S1, h0, m0, a, direction)
        self._cur = 0

    @property
    def pieces(self):
        return list(self._pieces)

    def end_altitude(self):
        if not self._pieces:
            return self.h_init
        S0, S1, h0, m0, a, _ = self._pieces[-1]
        x = S1 - S0
        return h0 + m0 * x + 0.5 * a * x * x

    @staticmethod
    def level_off_height(m0, a_max):
        """What :meth:`level_off` climbs (> 0) or descends (< 0) from the slope ``m0``."""
        return math.copysign(0.5 * m0 * m0 / a_max, m0)

    def level_off(self, S0, m0, a_max):
        """Start at S0 with the slope ``m0`` (e.g. tan of the present flight-path angle at a
        re-plan) and level off at h'' = -+a_max: one blend piece, ``m0^2 / (2 a_max)`` above
        (or below) ``h_init`` after ``|m0| / a_max``; the climbs added afterwards start from
        there, level. Only as the first piece. Returns its length."""
        if self._pieces:
            raise ValueError('level_off must be the first piece of a vertical profile')
        m0, a = float(m0), float(a_max)
        if m0 == 0.0 or not a > 0.0:
            return 0.0
        sg = 1.0 if m0 > 0.0 else -1.0
        L = abs(m0) / a
        self._pieces.append((float(S0), float(S0) + L, self.h_init, m0, -sg * a, sg))
        return L

    def add_climb(self, S_a, S_b, h_b, a_max, max_slope=None):
        """Climb/descend from the current end altitude at S_a to h_b, ending at S_b or later.

        Constant h'' = +-a_max blends at both ends (a_max [1/m] = vertical acceleration / V^2
        or gamma_dot_max / V); slope m in between chosen so that the climb fills [S_a, S_b]
        exactly: |dh| = |m| (D - |m| / a).  If D is too short for the blends at a_max, or the
        slope would exceed max_slope, the climb is lengthened beyond S_b (into the next
        manoeuvre).  Returns dict(S_end, slope, blend_m, extended).
        """
        h_a = self.end_altitude()
        dh = float(h_b) - h_a
        if self._pieces and S_a < self._pieces[-1][1] - 1e-6:
            S_a = self._pieces[-1][1]
        D = max(float(S_b) - float(S_a), 0.0)
        if abs(dh) < 1e-9:
            return {'S_end': S_a, 'slope': 0.0, 'blend_m': 0.0, 'extended': False}
        sg = 1.0 if dh > 0.0 else -1.0
        a = float(a_max)
        ah = abs(dh)
        extended = False
        disc = D * D - 4.0 * ah / a
        if disc < 0.0:
            D = 2.0 * math.sqrt(ah / a)
            disc = 0.0
            extended = True
        m = 0.5 * a * (D - math.sqrt(disc))
        if max_slope is not None and m > max_slope:
            m = max_slope
            D = ah / m + m / a
            extended = True
        Lb = m / a
        S1 = S_a + Lb
        S2 = S_a + D - Lb
        h1 = h_a + sg * 0.5 * m * Lb
        h2 = h1 + sg * m * (S2 - S1)
        self._pieces.append((S_a, S1, h_a, 0.0, sg * a, sg))
        if S2 > S1:
            self._pieces.append((S1, S2, h1, sg * m, 0.0, sg))
        self._pieces.append((S2, S_a + D, h2, sg * m, -sg * a, sg))
        return {'S_end': S_a + D, 'slope': sg * m, 'blend_m': Lb, 'extended': extended}

    def eval(self, S):
        """(h, h', h'', h''', direction) at S (direction +1 climb, -1 descent, 0 level)."""
        P = self._pieces
        if not P or S < P[0][0]:
            if P and P[0][3] != 0.0:       # before a level-off's start: on its slope
                S0, _, h0, m0, _, dirn = P[0]
                return h0 + m0 * (S - S0), m0, 0.0, 0.0, dirn
            return self.h_init, 0.0, 0.0, 0.0, 0
        i = self._cur
        if i >= len(P):
            i = len(P) - 1
        while i > 0 and S < P[i][0]:
            i -= 1
        while i < len(P) - 1 and S >= P[i + 1][0]:
            i += 1
        self._cur = i
        S0, S1, h0, m0, a, dirn = P[i]
        x = (S if S < S1 else S1) - S0
        h = h0 + m0 * x + 0.5 * a * x * x
        if S >= S1:
            return h, 0.0, 0.0, 0.0, 0
        return h, m0 + a * x, a, 0.0, dirn
