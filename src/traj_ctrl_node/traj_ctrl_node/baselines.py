"""Baseline lateral guidance laws as drop-in trajectory controllers (ROS-free, plain ``math``).

Two classic small-UAV lateral path-following laws, wrapped so that they consume the same
``TrajectoryData`` as the reduced NDI (``traj_ctrl_node.ndi``) and return the same normalised
curvature command of eq. (3), ``[NaN, f_y,K / g, Delta f_z,K / g]``:

* ``l1``   ArduPilot's L1 navigation (Park, Deyst & How 2004; ArduPilot ``AP_L1_Control``):
           waypoint law on straight parts, loiter law (PD on the radius error + centripetal
           term, capture blending) about the local centre of curvature on curved parts
           (the idea of ArduPilot's ``update_path``).
* ``npfg`` PX4's nonlinear path-following guidance (Stastny & Siegwart, IROS 2019; PX4
           ``src/lib/npfg``): track-error bound, look-ahead bearing, bearing feasibility in
           wind, air-velocity reference, feedback on the air-velocity error plus the path
           curvature feed-forward, period lower bound from the roll time constant.

Only the *lateral* law differs: the vertical channel is the NDI's (a composed
``TrajectoryController``; its Delta f_z / g is returned unchanged, with all its limits), and
the lateral command is clipped to the NDI's bank / total-load-factor bound ``fy_max`` for
that vertical command.  So a comparison against ``ndi`` isolates the lateral law.

::

    ctrl = make_controller('l1')                      # or 'npfg', 'ndi', 'pd', 'ndi_i'
    u = ctrl.step(traj, V_K, chi_K, gamma_K, df_x_K, dt, gamma_min, gamma_max,
                  wind_ned=None, tas_mps=None, kappa=None, footpoint_speed=None)
    ctrl.last, ctrl.reset()

Equations, sign conventions and deviations from the reference implementations:
docs/baselines.md.  Everything is written from the published equations/documentation.
"""
from dataclasses import dataclass, fields
import math

import numpy as np

from autoflight_common.frames import wrap_pi

from .ndi import VARIANTS as NDI_VARIANTS, ControllerConfig, TrajectoryController

__all__ = ['L1Config', 'NPFGConfig', 'L1Controller', 'NPFGController', 'NDIAdapter',
           'make_controller', 'BASELINE_VARIANTS', 'ALL_VARIANTS', 'STRAIGHT_KINDS',
           'l1_distance', 'l1_gain', 'npfg_track_error_bound', 'npfg_bearing_feasibility',
           'npfg_period_lower_bound', 'npfg_wind_factor', 'path_curvature']

BASELINE_VARIANTS = ('l1', 'npfg')
ALL_VARIANTS = tuple(NDI_VARIANTS) + BASELINE_VARIANTS
#: segment kinds of traj_gen_node that are straight (curvature exactly 0)
STRAIGHT_KINDS = ('leg', 'climb', 'descent', 'intercept')

_NAN = float('nan')
_PI = math.pi
_HALF_PI = 0.5 * math.pi
_TWO_PI = 2.0 * math.pi
_EPS = 1.0e-4


def _clip(x, lo, hi):
    return lo if x < lo else (hi if x > hi else x)


# ============================================================== stand-alone formulas
def l1_distance(ground_speed, period_s=17.0, damping=0.75):
    """L1 distance [m] (B1): L1 = (1/pi) * damping * period * V_g."""
    return damping * period_s * ground_speed / _PI


def l1_gain(damping=0.75):
    """L1 gain (B2): K = 4 damping^2 (K = 2 is Park et al.'s damping 1/sqrt(2))."""
    return 4.0 * damping * damping


def npfg_track_error_bound(ground_speed, time_const):
    """Track-error bound [m] (N2): e_b = V_g T for V_g > 1 m/s, else T (V_g^2 + 1) / 2."""
    if ground_speed > 1.0:
        return ground_speed * time_const
    return 0.5 * time_const * (ground_speed * ground_speed + 1.0)


def npfg_bearing_feasibility(wind_cross_bearing, wind_dot_bearing, airspeed, wind_speed,
                             airspeed_buffer=1.5):
    """Continuous bearing feasibility in [0, 1] (N6):
    sin^2(pi/2 * sat((V_a - |w x b|) / buffer)), with |w x b| replaced by |w| if w . b < 0."""
    c = wind_speed if wind_dot_bearing < 0.0 else abs(wind_cross_bearing)
    s = math.sin(_HALF_PI * _clip((airspeed - c) / airspeed_buffer, 0.0, 1.0))
    return s * s


def npfg_wind_factor(airspeed, wind_speed):
    """Wind factor (N10): 2 (1 - sqrt(1 - min(1, |w| / V_a))), 2 if |w| > V_a."""
    if wind_speed > airspeed or airspeed < _EPS:
        return 2.0
    return 2.0 * (1.0 - math.sqrt(1.0 - min(1.0, wind_speed / airspeed)))


def npfg_period_lower_bound(roll_time_constant_s, damping, air_turn_rate=0.0,
                            wind_factor=0.0, feas_on_track=1.0):
    """Period lower bound [s] (N11) *without* the safety factor:
    pi tau / zeta without curvature or wind (or zeta < 0.5), otherwise
    4 pi tau zeta * feas_on_track + (1 - feas_on_track) * pi tau / zeta."""
    lb = _PI * roll_time_constant_s / damping
    if air_turn_rate * wind_factor < _EPS or damping < 0.5:
        return lb
    return 4.0 * _PI * roll_time_constant_s * damping * feas_on_track \
        + (1.0 - feas_on_track) * lb


def path_curvature(traj, V_K, chi_K, gamma_K):
    """Horizontal path curvature kappa = chi_T_dot / S_dot [1/m] from TrajectoryData alone.

    S_dot (horizontal footpoint speed) from the footpoint constraint (docs/ndi.md Sect. 3.4,
    docs/trajectory_generation.md): S_dot = cos(gT) * (V (cK cT cos dchi + sK sT)
    + chi_T_dot cT dy - gamma_T_dot dz).  Returns (kappa, S_dot); kappa = None if
    S_dot < max(1 m/s, 0.1 V_K) (ill-conditioned; the controller then holds its last value).
    """
    cT, sT = math.cos(traj.gamma_T), math.sin(traj.gamma_T)
    dchi = chi_K - traj.chi_T
    S_dot = cT * (V_K * (math.cos(gamma_K) * cT * math.cos(dchi) + math.sin(gamma_K) * sT)
                  + traj.chi_T_dot * cT * traj.dy - traj.gamma_T_dot * traj.dz)
    if S_dot < max(1.0, 0.1 * V_K):
        return None, S_dot
    return traj.chi_T_dot / S_dot, S_dot


# ============================================================== configurations
@dataclass
class L1Config:
    """Parameters of the L1 law (ArduPilot names in brackets, defaults ArduPilot's).

    period_s         [NAVL1_PERIOD] undamped natural period of the linearised tracking loop [s]
    damping          [NAVL1_DAMPING] damping ratio zeta; L1 = zeta T V_g / pi, K = 4 zeta^2
    xtrack_i_gain    [NAVL1_XTRACK_I] cross-track integrator gain [1/s] on the straight law
                     (integrates Nu1 while |Nu1| < 5 deg); 0 disables
    xtrack_i_max     clamp of the integrator [rad] (ArduPilot: 0.1)
    capture_sin_max  limit of sin(Nu1) = capture angle (ArduPilot: 0.7071, i.e. 45 deg)
    kappa_straight   |kappa| below this [1/m] is flown with the straight (waypoint) law
    """
    period_s: float = 17.0
    damping: float = 0.75
    xtrack_i_gain: float = 0.02
    xtrack_i_max: float = 0.1
    capture_sin_max: float = 0.7071
    kappa_straight: float = 1.0e-5

    def __post_init__(self):
        for name in ('period_s', 'damping', 'xtrack_i_max', 'capture_sin_max',
                     'kappa_straight'):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0.0):
                raise ValueError(f'L1Config.{name} must be finite and > 0, got {v!r}')
        if not (math.isfinite(self.xtrack_i_gain) and self.xtrack_i_gain >= 0.0):
            raise ValueError(f'L1Config.xtrack_i_gain must be finite and >= 0, '
                             f'got {self.xtrack_i_gain!r}')
        if self.capture_sin_max > 1.0:
            raise ValueError('L1Config.capture_sin_max must be <= 1')


@dataclass
class NPFGConfig:
    """Parameters of NPFG (PX4 names in brackets).

    period_s              [NPFG_PERIOD] nominal period [s] (PX4 default 10)
    damping               [NPFG_DAMPING] damping ratio (PX4 default 0.7)
    roll_time_constant_s  [NPFG_ROLL_TC] time constant of the inner loop's roll response
                          (first-order model) used for the period lower bound; default
                          1.0 s = GeneratorConfig.roll_time_constant_s of this project
                          (PX4's default is 0.5 s for small UAVs); 0 disables the bound
    period_lb             [NPFG_LB_PERIOD] enable the period lower bound
    period_safety_factor  [NPFG_PERIOD_SF] multiplier on the lower bound (PX4 default 1.5)
    period_ub             [NPFG_UB_PERIOD] enable the period upper bound (off here: it can
                          shorten the period below the nominal one)
    airspeed_buffer_mps   width of the feasibility transition (PX4 constant 1.5 m/s)
    min_radius_m          smallest effective radius in the curvature feed-forward (0.5 m)
    project_to_kinematic  NPFG's acceleration is normal to the *air* velocity; True maps it
                          to the kinematic (ground-velocity) frame as f_y = a cos(eps),
                          eps = angle between air and ground velocity (exact for a
                          coordinated turn in steady wind); False: f_y = a
    """
    period_s: float = 10.0
    damping: float = 0.7
    roll_time_constant_s: float = 1.0
    period_lb: bool = True
    period_safety_factor: float = 1.5
    period_ub: bool = False
    airspeed_buffer_mps: float = 1.5
    min_radius_m: float = 0.5
    project_to_kinematic: bool = True

    def __post_init__(self):
        for name in ('period_s', 'damping', 'period_safety_factor', 'airspeed_buffer_mps',
                     'min_radius_m'):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0.0):
                raise ValueError(f'NPFGConfig.{name} must be finite and > 0, got {v!r}')
        v = self.roll_time_constant_s
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0.0):
            raise ValueError(f'NPFGConfig.roll_time_constant_s must be finite and >= 0, '
                             f'got {v!r}')


# ============================================================== common wrapper
def _check_extra(wind_ned, tas_mps, kappa, footpoint_speed):
    if wind_ned is not None:
        if len(wind_ned) < 2:
            raise ValueError('wind_ned needs at least the north and east components')
        wn, we = float(wind_ned[0]), float(wind_ned[1])
        if not math.isfinite(wn + we):
            raise ValueError(f'non-finite input: wind_ned={list(wind_ned)}')
    else:
        wn = we = 0.0
    for name, val in (('tas_mps', tas_mps), ('kappa', kappa),
                      ('footpoint_speed', footpoint_speed)):
        if val is not None and not math.isfinite(val):
            raise ValueError(f'non-finite input: {name}={val}')
    if tas_mps is not None and tas_mps <= 0.0:
        raise ValueError(f'tas_mps must be > 0, got {tas_mps}')
    return wn, we


class _Baseline:
    """NDI vertical channel + a lateral guidance law (subclasses implement ``_lateral``)."""

    variant = None

    def __init__(self, lat_cfg, ndi_cfg=None):
        self.lat_cfg = lat_cfg
        if ndi_cfg is None:
            ndi_cfg = ControllerConfig()
        self.ndi_cfg = ndi_cfg
        self.ndi = TrajectoryController(ndi_cfg)
        self._g = ndi_cfg.g
        self.last = {}
        self.reset()

    @property
    def cfg(self):
        return self.lat_cfg

    def reset(self):
        self.ndi.reset()
        self._kappa_hold = 0.0
        self._kappa_seg = None
        self._reset_lateral()
        self.last = {}

    def _reset_lateral(self):
        pass

    def _kappa(self, traj, V_K, chi_K, gamma_K, kappa, footpoint_speed):
        """Horizontal curvature at the footpoint (signed, + right turn) and its source."""
        if kappa is not None:
            return float(kappa), 'kwarg'
        if traj.segment_kind in STRAIGHT_KINDS or traj.chi_T_dot == 0.0:
            return 0.0, 'straight'
        seg = traj.segment
        if footpoint_speed is not None and footpoint_speed > max(1.0, 0.1 * V_K):
            k, src = traj.chi_T_dot / footpoint_speed, 'footpoint_speed'
        else:
            k, _ = path_curvature(traj, V_K, chi_K, gamma_K)
            src = 'estimate'
        if k is None:   # footpoint (almost) at rest: hold the last value on this segment
            return (self._kappa_hold if seg == self._kappa_seg else 0.0), 'hold'
        self._kappa_hold, self._kappa_seg = k, seg
        return k, src

    def step(self, traj, V_K, chi_K, gamma_K, df_x_K, dt, gamma_min=-math.inf,
             gamma_max=math.inf, wind_ned=None, tas_mps=None, kappa=None,
             footpoint_speed=None):
        """One step; same arguments and output as ``TrajectoryController.step`` plus

        wind_ned         wind estimate in NED [m/s] (horizontal part used; npfg only)
        tas_mps          true airspeed [m/s]: npfg's nominal airspeed reference (default:
                         the airspeed |v_g - w| derived from ground velocity and wind)
        kappa            horizontal path curvature at the footpoint [1/m], + right
                         (default: chi_T_dot / footpoint speed, see ``path_curvature``)
        footpoint_speed  horizontal footpoint speed dS/dt [m/s] (``gen.footpoint_speed``),
                         used for kappa = chi_T_dot / footpoint_speed if kappa is None
        Non-finite inputs raise ValueError naming the input.
        """
        wn, we = _check_extra(wind_ned, tas_mps, kappa, footpoint_speed)
        # vertical channel, input checks and lateral bound: the NDI itself
        u_ndi = self.ndi.step(traj, V_K, chi_K, gamma_K, df_x_K, dt, gamma_min, gamma_max)
        nl = self.ndi.last
        fy_max = nl['fy_max']
        k, ksrc = self._kappa(traj, V_K, chi_K, gamma_K, kappa, footpoint_speed)
        # horizontal kinematics in path axes (x along chi_T, y to the right)
        dchi = wrap_pi(chi_K - traj.chi_T)
        Vh = V_K * math.cos(gamma_K)
        vx, vy = Vh * math.cos(dchi), Vh * math.sin(dchi)
        cT, sT = math.cos(traj.chi_T), math.sin(traj.chi_T)
        wx, wy = wn * cT + we * sT, -wn * sT + we * cT
        ax = traj.dz * math.sin(traj.gamma_T)     # along-track horizontal offset (~0)
        a_y, info = self._lateral(traj, k, ax, traj.dy, vx, vy, Vh, wx, wy, tas_mps, dt)
        fy = a_y
        sat = False
        if fy > fy_max:
            fy, sat = fy_max, True
        elif fy < -fy_max:
            fy, sat = -fy_max, True
        info.update({'kappa': k, 'kappa_source': ksrc, 'a_lat': a_y, 'fy': fy,
                     'fy_max': fy_max, 'sat_y': sat, 'sat_bank': sat, 'sat_z': nl['sat_z'],
                     'dfz': u_ndi[2] * self._g, 'dchi': dchi, 'segment': traj.segment,
                     'ndi': nl})
        self.last = info
        return np.array((_NAN, fy / self._g, u_ndi[2]))


# ============================================================== L1
class L1Controller(_Baseline):
    """ArduPilot L1 lateral law (straight: update_waypoint, curved: update_loiter about the
    local centre of curvature) + the NDI vertical channel."""

    variant = 'l1'

    def __init__(self, cfg: L1Config = None, ndi_cfg: ControllerConfig = None):
        super().__init__(cfg if cfg is not None else L1Config(), ndi_cfg)
        c = self.lat_cfg
        self._K = l1_gain(c.damping)
        om = _TWO_PI / c.period_s
        self._Kx = om * om
        self._Kv = 2.0 * c.damping * om

    def _reset_lateral(self):
        self.xtrack_i = 0.0
        self._last_Nu = 0.0

    def _indecision(self, Nu):
        # keep the previous turn direction when pointing away with a flipping sign of Nu
        lim = 0.9 * _PI
        if abs(Nu) > lim and abs(self._last_Nu) > lim and Nu * self._last_Nu < 0.0:
            Nu = self._last_Nu
        self._last_Nu = Nu
        return Nu

    def _lateral(self, traj, k, ax, dy, vx, vy, Vh, wx, wy, tas, dt):
        c = self.lat_cfg
        K = self._K
        if abs(k) < c.kappa_straight:
            # ---- straight: update_waypoint with A = footpoint, B ahead on the tangent
            Vg = Vh
            if Vg < 0.1:
                Vg, vx, vy = 0.1, 0.1, 0.0
            L1 = l1_distance(Vg, c.period_s, c.damping)
            xtrack = -dy                                 # A_air x AB (ArduPilot sign)
            Nu2 = math.atan2(-vy, vx)                    # ground velocity vs. track
            s1 = _clip(xtrack / max(L1, 0.1), -c.capture_sin_max, c.capture_sin_max)
            Nu1 = math.asin(s1)
            if c.xtrack_i_gain > 0.0 and abs(Nu1) < math.radians(5.0) and dt > 0.0:
                self.xtrack_i = _clip(self.xtrack_i + Nu1 * c.xtrack_i_gain * min(dt, 0.1),
                                      -c.xtrack_i_max, c.xtrack_i_max)
            Nu1 += self.xtrack_i
            Nu = self._indecision(Nu1 + Nu2)
            Nu = _clip(Nu, -_HALF_PI, _HALF_PI)
            a = K * Vg * Vg / L1 * math.sin(Nu)
            return a, {'mode': 'line', 'L1': L1, 'Nu': Nu, 'Nu1': Nu1, 'Nu2': Nu2,
                       'xtrack_i': self.xtrack_i, 'xtrack_error': dy}
        # ---- curved: update_loiter about the osculating circle's centre
        d = 1.0 if k > 0.0 else -1.0
        R = 1.0 / abs(k)
        Vg = max(Vh, 1.0)
        L1 = l1_distance(Vg, c.period_s, c.damping)
        Ax, Ay = ax, dy - 1.0 / k                        # aircraft relative to the centre
        dist = math.hypot(Ax, Ay)
        if dist > 0.1:
            ux, uy = Ax / dist, Ay / dist
        elif Vh > 0.1:
            ux, uy = vx / Vh, vy / Vh
        else:
            ux, uy = 1.0, 0.0
        xv_cap = ux * vy - uy * vx                       # tangential (cross) velocity
        lv_cap = -(vx * ux + vy * uy)                    # radial inbound velocity
        Nu = self._indecision(math.atan2(xv_cap, lv_cap))
        Nu = _clip(Nu, -_HALF_PI, _HALF_PI)
        a_cap = K * Vg * Vg / L1 * math.sin(Nu)
        xv_circ = -lv_cap                                # radial outbound velocity
        xe_circ = dist - R                               # > 0 outside the circle
        a_pd = xe_circ * self._Kx + xv_circ * self._Kv
        v_tan = xv_cap * d
        if lv_cap < 0.0 and v_tan < 0.0:                 # wrong way: don't turn the wrong way
            a_pd = max(a_pd, 0.0)
        a_ctr = v_tan * v_tan / max(0.5 * R, R + xe_circ)
        a_circ = d * (a_pd + a_ctr)
        if xe_circ > 0.0 and d * a_cap < d * a_circ:
            a, mode = a_cap, 'capture'
        else:
            a, mode = a_circ, 'circle'
        return a, {'mode': mode, 'L1': L1, 'Nu': Nu, 'radius': R, 'direction': d,
                   'a_capture': a_cap, 'a_circle': a_circ, 'a_pd': a_pd, 'a_ctr': a_ctr,
                   'xtrack_i': self.xtrack_i, 'xtrack_error': dy}


# ============================================================== NPFG
class NPFGController(_Baseline):
    """PX4 NPFG lateral law (guideToPath at the footpoint) + the NDI vertical channel."""

    variant = 'npfg'

    def __init__(self, cfg: NPFGConfig = None, ndi_cfg: ControllerConfig = None):
        super().__init__(cfg if cfg is not None else NPFGConfig(), ndi_cfg)

    # ---- pieces (N1)-(N12), also used by the tests
    def _feas(self, w_cross_b, w_dot_b, Va, Ws):
        return npfg_bearing_feasibility(w_cross_b, w_dot_b, Va, Ws,
                                        self.lat_cfg.airspeed_buffer_mps)

    def adapt_period(self, Vg, Va, Ws, track_error, kappa, feas_on_track):
        """Period with the lower (and optionally upper) bound (N11), PX4 adaptPeriod."""
        c = self.lat_cfg
        zeta = c.damping
        period = c.period_s
        if not (c.period_lb and c.roll_time_constant_s > _EPS):
            return period
        turn = abs(kappa * Va)
        wf = npfg_wind_factor(Va, Ws)
        tau = c.roll_time_constant_s
        lb0 = npfg_period_lower_bound(tau, zeta, 0.0, wf, feas_on_track) \
            * c.period_safety_factor
        lb = npfg_period_lower_bound(tau, zeta, turn, wf, feas_on_track) \
            * c.period_safety_factor
        # ramp the curvature-dependent bound in with the track proximity (at lb0's gains)
        nte = _clip(track_error / npfg_track_error_bound(Vg, lb0 * zeta), 0.0, 1.0)
        sla = math.sin(_HALF_PI * (nte - 1.0) ** 2)
        prox = sla * sla
        lb = lb * prox + (1.0 - prox) * lb0
        period = max(lb, period)
        if c.period_ub and turn * wf > _EPS and feas_on_track > 0.0:
            ub = 4.0 * _PI * zeta / (turn * wf * feas_on_track)
            if period > ub:
                period = max(lb, ub) * prox + (1.0 - prox) * period
        return period

    @staticmethod
    def _wind_triangle(w_cross_b, airsp_dot_b, bx, by):
        # air velocity with component airsp_dot_b along b and cancelling the wind across b
        return airsp_dot_b * bx - w_cross_b * by, w_cross_b * bx + airsp_dot_b * by

    def air_velocity_ref(self, wx, wy, bx, by, Vnom, Ws):
        """Air-velocity reference (N7): solve the wind triangle for the bearing at the
        nominal airspeed, or the run-away mitigation direction if the bearing is
        infeasible.  No excess-wind airspeed increments (speed is autothrust's)."""
        wcb = wx * by - wy * bx
        wdb = wx * bx + wy * by
        if abs(wcb) < Vnom and (wdb > 0.0 or Ws < Vnom):
            adb = math.sqrt(max(Vnom * Vnom - wcb * wcb, 0.0))
            return self._wind_triangle(wcb, adb, bx, by), True
        s = math.sqrt(max(Ws * Ws - Vnom * Vnom, 0.0))
        rx, ry = s * bx - wx, s * by - wy
        n = math.hypot(rx, ry)
        if n < _EPS:
            return (Vnom * bx, Vnom * by), False
        return (rx / n * Vnom, ry / n * Vnom), False

    def _lateral(self, traj, k, ax, dy, vx, vy, Vh, wx, wy, tas, dt):
        c = self.lat_cfg
        zeta = c.damping
        Vg = Vh
        vax, vay = vx - wx, vy - wy
        Va = math.hypot(vax, vay)
        Ws = math.hypot(wx, wy)
        e = dy                                    # signed track error, + right of the path
        te = abs(e)
        # on-track wind triangle (unit tangent t = (1, 0) in path axes)
        w_cross_t = -wy
        w_dot_t = wx
        feas_on_track = self._feas(w_cross_t, w_dot_t, Va, Ws)
        period = self.adapt_period(Vg, Va, Ws, te, k, feas_on_track)
        p_gain = 4.0 * _PI * zeta / period        # (N1)
        T = period * zeta
        e_b = npfg_track_error_bound(Vg, T)       # (N2)
        nte = _clip(te / e_b, 0.0, 1.0)
        la = _HALF_PI * (nte - 1.0) ** 2          # (N3)
        sla, cla = math.sin(la), math.cos(la)
        prox = sla * sla                          # (N4)
        sg = -1.0 if e < 0.0 else 1.0
        bx, by = sla, -sg * cla                   # (N5) bearing: tangent + normal to the path
        wcb = wx * by - wy * bx
        wdb = wx * bx + wy * by
        feas = self._feas(wcb, wdb, Va, Ws)       # (N6)
        feas_c = feas * feas_on_track
        Vnom = tas if tas is not None else (Va if Va > _EPS else max(Vg, _EPS))
        (rx, ry), feasible = self.air_velocity_ref(wx, wy, bx, by, Vnom, Ws)
        Vref = math.hypot(rx, ry)
        # feedback on the air-velocity direction error (N8)
        dot_err = vax * rx + vay * ry
        cross_err = vax * ry - vay * rx
        if dot_err < 0.0:
            a_fb = p_gain * (Va if cross_err >= 0.0 else -Va)
        else:
            a_fb = p_gain * cross_err / max(Vref, _EPS)
        # curvature feed-forward at the footpoint (N9)
        a_ff = 0.0
        if k != 0.0:
            pfc = k / max(1.0 - k * e, abs(k) * c.min_radius_m)
            tgs = vx if vx > 0.0 else 0.0
            a_t = math.sqrt(max(Va * Va - w_cross_t * w_cross_t, 0.0))
            ratio = 1.0 + w_dot_t / max(a_t, _EPS)
            a_ff = Va * ratio * pfc * tgs
        a = a_fb + feas_c * prox * a_ff           # (N12)
        # normal to the air velocity -> normal to the ground velocity
        ceps = 1.0
        if c.project_to_kinematic and Va > _EPS and Vg > _EPS:
            ceps = (vax * vx + vay * vy) / (Va * Vg)
        return a * ceps, {
            'mode': 'path', 'period': period, 'p_gain': p_gain, 'time_const': T,
            'track_error_bound': e_b, 'look_ahead': la, 'track_proximity': prox,
            'bearing_path': (bx, by), 'feas': feas, 'feas_on_track': feas_on_track,
            'bearing_feasible': feasible, 'air_vel_ref_path': (rx, ry), 'airspeed_ref': Vref,
            'airspeed': Va, 'a_fb': a_fb, 'a_ff': a_ff, 'a_air': a, 'cos_crab': ceps,
            'xtrack_error': e}


# ============================================================== NDI adapter and factory
class NDIAdapter:
    """``TrajectoryController`` with the baselines' ``step`` signature (extra keyword
    arguments are validated and ignored), so all variants are interchangeable."""

    def __init__(self, cfg: ControllerConfig):
        self.ndi = TrajectoryController(cfg)
        self.variant = cfg.variant

    @property
    def cfg(self):
        return self.ndi.cfg

    @property
    def last(self):
        return self.ndi.last

    def reset(self):
        self.ndi.reset()

    def step(self, traj, V_K, chi_K, gamma_K, df_x_K, dt, gamma_min=-math.inf,
             gamma_max=math.inf, wind_ned=None, tas_mps=None, kappa=None,
             footpoint_speed=None):
        _check_extra(wind_ned, tas_mps, kappa, footpoint_speed)
        return self.ndi.step(traj, V_K, chi_K, gamma_K, df_x_K, dt, gamma_min, gamma_max)


_NDI_FIELDS = tuple(f.name for f in fields(ControllerConfig) if f.name != 'variant')
_LAT_CFG = {'l1': L1Config, 'npfg': NPFGConfig}
#: the NDI variant of the baselines' vertical channel when ``vertical_variant`` is not given
VERTICAL_VARIANT = 'ndi'
_LAT_CLS = {'l1': L1Controller, 'npfg': NPFGController}


def make_controller(variant='ndi', **cfg):
    """Trajectory controller for ``variant`` in ALL_VARIANTS.

    'ndi', 'pd', 'ndi_i': ``NDIAdapter(ControllerConfig(variant=..., **cfg))``.
    'l1', 'npfg': keyword arguments that are ``ControllerConfig`` fields go to the NDI that
    provides the vertical channel and the limits (``vertical_variant`` selects its variant,
    default 'ndi'); the others to ``L1Config`` / ``NPFGConfig``.  Unknown names raise
    TypeError.
    """
    if variant not in ALL_VARIANTS:
        raise ValueError(f'variant must be one of {ALL_VARIANTS}, got {variant!r}')
    if variant in NDI_VARIANTS:
        return NDIAdapter(ControllerConfig(variant=variant, **cfg))
    vert = cfg.pop('vertical_variant', VERTICAL_VARIANT)
    if vert not in NDI_VARIANTS:
        raise ValueError(f'vertical_variant must be one of {NDI_VARIANTS}, got {vert!r}')
    lat_names = {f.name for f in fields(_LAT_CFG[variant])}
    ndi_kw = {k: v for k, v in cfg.items() if k in _NDI_FIELDS}
    lat_kw = {k: v for k, v in cfg.items() if k in lat_names}
    unknown = set(cfg) - set(ndi_kw) - set(lat_kw)
    if unknown:
        raise TypeError(f'unknown parameter(s) for {variant!r}: {sorted(unknown)}')
    return _LAT_CLS[variant](_LAT_CFG[variant](**lat_kw),
                             ControllerConfig(variant=vert, **ndi_kw))
