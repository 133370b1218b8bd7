"""Auto-flight laws (paper Fig. 1, "auto-flight system"; refs 16, 17). ROS-free.

Every law ends in the same outer-loop command as the trajectory controller,
``u_ol_nrm_K = [df_x/g (NaN: speed by thrust), f_y/g, df_z/g]`` (eq. 3), or in a synthetic
:class:`TrajectoryData` that the trajectory controller flies.  The derivations are in
docs/modes.md; in short:

Heading hold (:class:`HeadingHold`)
    first-order course response ``chi_dot = (chi_cmd - chi) / tau``; with the coordinated-turn
    kinematics ``chi_dot = g tan(phi) / V`` (eq. 24 with f_y = g cos(gamma) tan(phi)):
    ``phi_cmd = sat(atan(V / (g tau) * wrap(chi_cmd - chi)), bank_max)`` i.e.
    ``k_psi = V / (g tau)`` [rad bank per rad error, small errors], and
    ``f_y/g = tan(phi_cmd) cos(gamma_K)``: with df_z = 0 the command transformation (eq. 7)
    gives back exactly ``phi_cmd``.  Course (default) or heading, by ``use_heading``.

Altitude hold (:func:`level_trajectory`, :func:`altitude_hold_command`)
    "through the trajectory controller on the altitude deviation, as the paper does": a level
    line at the target altitude along the current course, ``gamma_T = 0``, ``chi_T = chi_K``
    (so dy = dy_dot = 0 and the NDI's lateral command is zero), ``dz = h_target - h``
    (> 0: aircraft below, the project's sign), ``dz_dot = v_down = -h_dot``; every rate of
    T is zero.  ``altitude_hold_command`` runs the TrajectoryController on it and replaces
    f_y/g by the heading hold's command.

Flight level change (:class:`FlightLevelChange`)
    speed by pitch at fixed thrust: climb power (``throttle_climb``, max continuous) to
    climb, idle (``throttle_idle``) to descend, the lever moved there at ``throttle_rate_ps``
    from where it was (``reset(throttle)``) so that the pitch keeps up with the thrust.  Along the path ``V_dot = f_x,K - g sin(gamma)``
    with the measured specific force ``f_x,K`` (= (T - D)/m along the velocity, filtered);
    commanding ``sin(gamma_cmd) = (f_x,K - k_v (V_cmd - V)) / g`` gives
    ``V_dot = k_v (V_cmd - V)`` once gamma follows, and gamma follows with
    ``df_z = -V (gamma_cmd - gamma_K) / tau_gamma`` (eq. 25: gamma_dot = -df_z / V).
    Linearised: ``tau_gamma s^2 + s + k_v = 0`` (defaults k_v 0.1 1/s, tau_gamma 2 s:
    omega 0.22 rad/s, zeta 1.1).  gamma_cmd is kept >= 0 climbing and <= 0 descending (never
    away from the target) and within the energy protection's [gamma_min, gamma_max].
    Capture into altitude hold when ``|h_target - h| < max(capture_min_m, capture_tau_s |h_dot|)``
    (capture_tau_s = 2 / omega_z = 4.4 s: the NDI altitude hold then starts with zero
    vertical acceleration demand and approaches without overshoot).

Energy protection (:class:`EnergyProtection`)
    permissible flight-path angles for the trajectory controller (and the FLC) such that the
    airspeed stays within [V_lo, V_hi] = [1.3 V_S, V_NO] given the available thrust.
    Estimator ("measured", default): with the measured along-path specific force ``f_x,K``
    (filtered) and the lever margin, the specific force at full (idle) thrust is
    ``f_max = f_x,K + b(V) (throttle_max - throttle)``, ``f_min = f_x,K - b(V) (throttle -
    throttle_idle)``, ``b(V) = b_ref v_ref / V`` (thrust ~ power / V; b_ref = dV_dot/dthrottle
    of the linear model, the autothrust's g / k_gamma_ff).  The "model" estimator uses
    ``f = (T(V, throttle) - D(V)) / m`` from the aircraft parameters instead.  Then
    ``sin gamma_max = (f_max + k_e (V - V_lo)) / g``, ``sin gamma_min = (f_min - k_e (V_hi - V)) / g``:
    the steepest climb (descent) that still lets the speed approach V_lo (V_hi) no faster than
    ``k_e`` times the margin: at V_lo it is the steady full-thrust climb, below V_lo the
    aircraft must accelerate (gamma_max < steady climb); likewise at V_NO with idle thrust.
    Both are capped to +-gamma_abs_max_deg; gamma_min < gamma_max always (f_min <= f_max).
    The margins use the CAS low-passed by ``cas_filter_tau_s`` (2 s): a gust is not an energy
    deficit (in light turbulence the raw CAS margin made the protection pull the path down in
    every downdraft: 8.2 m vertical deviation on an unseen plan, 3.0 m with the filter).
"""
from dataclasses import dataclass
import math

import numpy as np

from autoflight_common import frames
from autoflight_common.state import TrajectoryData
from autoflight_common.units import G0, KT_TO_MPS

_NAN = float('nan')


def _fin(name, *vals):
    for i, v in enumerate(vals):
        if not math.isfinite(v):
            raise ValueError(f'non-finite input {name}[{i}] = {v}' if len(vals) > 1
                             else f'non-finite input {name} = {v}')


def _pos(cfg, names):
    for n in names:
        v = getattr(cfg, n)
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0.0):
            raise ValueError(f'{type(cfg).__name__}.{n} must be finite and > 0, got {v!r}')


def specific_force_K_f(state, chi_K=None, gamma_K=None):
    """Measured specific force in the kinematic frame [m/s^2]: T_KO T_OB f_B, a tuple of
    floats.  f_K[0] is f_x,K = V_dot + g sin(gamma_K) ((T - D)/m along the velocity, no wind).
    ``chi_K``, ``gamma_K``: the kinematic angles of ``state`` when the caller has them."""
    if chi_K is None or gamma_K is None:
        _, chi_K, gamma_K = frames.kinematic_angles(state.vel_ned)
    f_O = frames.body_to_ned_f(state.quat, state.f_b)
    return frames.mat_vec(frames.T_KO_f(chi_K, gamma_K), f_O)


def specific_force_K(state):
    """:func:`specific_force_K_f` as an array."""
    return np.array(specific_force_K_f(state))


# ------------------------------------------------------------------ heading hold
@dataclass
class HeadingHoldConfig:
    tau_s: float = 5.0                 # desired first-order course (heading) time constant
    bank_max_deg: float = 25.0         # bank limit of the mode
    use_heading: bool = False          # hold the heading Psi instead of the course chi_K
    v_min_mps: float = 20.0            # speed floor used in the gain V / (g tau)
    g: float = G0

    def __post_init__(self):
        _pos(self, ('tau_s', 'v_min_mps', 'g', 'bank_max_deg'))
        if not self.bank_max_deg < 80.0:
            raise ValueError(f'HeadingHoldConfig.bank_max_deg must be < 80, got {self.bank_max_deg}')


class HeadingHold:
    """Bank from the course (heading) error: ``u = [NaN, tan(phi_cmd) cos(gamma), 0]``."""

    def __init__(self, cfg: HeadingHoldConfig = None):
        self.cfg = cfg or HeadingHoldConfig()
        self._bmax = math.radians(self.cfg.bank_max_deg)
        self.last = {}

    def bank_cmd(self, psi_cmd, psi, V):
        """(phi_cmd, error): sat(atan(V/(g tau) wrap(psi_cmd - psi)), bank_max)."""
        _fin('psi_cmd', psi_cmd)
        _fin('psi', psi)
        _fin('V', V)
        c = self.cfg
        e = frames.wrap_pi(psi_cmd - psi)
        k = max(V, c.v_min_mps) / (c.g * c.tau_s)
        phi = math.atan(k * e)
        return min(max(phi, -self._bmax), self._bmax), e

    def fy_g(self, psi_cmd, chi_K, gamma_K, V, psi=None):
        """f_y/g of the heading hold (``psi`` the heading, used when ``use_heading``)."""
        _fin('gamma_K', gamma_K)
        cur = psi if (self.cfg.use_heading and psi is not None) else chi_K
        phi, e = self.bank_cmd(psi_cmd, cur, V)
        fy = math.tan(phi) * math.cos(gamma_K)
        self.last = {'phi_cmd': phi, 'error': e, 'fy_g': fy}
        return fy

    def command(self, psi_cmd, chi_K, gamma_K, V, psi=None):
        """The lateral-only outer-loop command [NaN, f_y/g, 0] (1 g vertically)."""
        return np.array((_NAN, self.fy_g(psi_cmd, chi_K, gamma_K, V, psi), 0.0))


# ------------------------------------------------------------------ altitude hold
def level_trajectory(t_s, pos_ned, vel_ned, alt_target_m, chi_T=None, segment=-1):
    """TrajectoryData of a level line at ``alt_target_m`` along the current course.

    chi_T = chi_K (or the given chi_T), gamma_T = 0, footpoint abeam the aircraft at the target
    altitude: dx = dy = 0, dz = h_target - h (> 0 below), dz_dot = v_down, dy_dot = the
    cross-track speed (0 for chi_T = chi_K), all T rates and accelerations 0."""
    pos = np.asarray(pos_ned, dtype=float)
    vel = np.asarray(vel_ned, dtype=float)
    _fin('pos_ned', *pos)
    _fin('vel_ned', *vel)
    _fin('alt_target_m', alt_target_m)
    _, chi_K, _ = frames.kinematic_angles(vel)
    chi = chi_K if chi_T is None else float(chi_T)
    _fin('chi_T', chi)
    dy_dot = -math.sin(chi) * vel[0] + math.cos(chi) * vel[1]
    if chi_T is None:
        dy_dot = 0.0
    return TrajectoryData(
        t_s=float(t_s), dx=0.0, dy=0.0, dz=float(alt_target_m + pos[2]), dx_dot=0.0,
        dy_dot=float(dy_dot), dz_dot=float(vel[2]), chi_T=float(frames.wrap_pi(chi)),
        gamma_T=0.0, chi_T_dot=0.0, gamma_T_dot=0.0, chi_T_ddot=0.0, gamma_T_ddot=0.0,
        V_K_F_dot=0.0, ref_pos_ned=np.array([pos[0], pos[1], -float(alt_target_m)]),
        segment=int(segment), segment_kind='other', complete=False)


def altitude_hold_command(ctrl, state, alt_target_m, dt, fy_g=0.0, gamma_min=-math.inf,
                          gamma_max=math.inf):
    """Altitude hold through the trajectory controller ``ctrl`` (a TrajectoryController):
    ``[NaN, fy_g, df_z/g]`` with df_z from the NDI on the level line and f_y/g from the
    heading hold (``fy_g``; 0 = wings level)."""
    V, chi, gam = frames.kinematic_angles(state.vel_ned)
    traj = level_trajectory(state.t_s, state.pos_ned, state.vel_ned, alt_target_m)
    df_x = specific_force_K_f(state, chi, gam)[0] - G0 * math.sin(gam)      # eq. (26)
    u = ctrl.step(traj, V, chi, gam, df_x, dt, gamma_min=gamma_min, gamma_max=gamma_max)
    _fin('fy_g', fy_g)
    return np.array((_NAN, float(fy_g), float(u[2])))


# ------------------------------------------------------------------ flight level change
@dataclass
class FlightLevelChangeConfig:
    k_v: float = 0.1                   # [1/s] speed error -> along-path acceleration
    tau_gamma_s: float = 2.0           # flight-path angle time constant
    fx_filter_tau_s: float = 0.5       # filter of the measured f_x,K
    throttle_climb: float = 1.0        # climb power (max continuous)
    throttle_idle: float = 0.0         # descent
    throttle_rate_ps: float = 0.1      # the lever moves to climb power / idle at this rate
    dfz_max_g: float = 0.15            # |df_z/g| limit of the mode (comfort)
    gamma_abs_max_deg: float = 12.0    # |gamma_cmd| limit of the mode
    capture_min_m: float = 30.0        # capture band: max(capture_min_m, capture_tau_s |h_dot|)
    capture_tau_s: float = 4.4
    g: float = G0

    def __post_init__(self):
        _pos(self, ('k_v', 'tau_gamma_s', 'fx_filter_tau_s', 'throttle_rate_ps', 'dfz_max_g', 'gamma_abs_max_deg',
                    'capture_min_m', 'capture_tau_s', 'g'))
        for n in ('throttle_climb', 'throttle_idle'):
            v = getattr(self, n)
            if not (math.isfinite(v) and 0.0 <= v <= 1.0):
                raise ValueError(f'FlightLevelChangeConfig.{n} must be within [0, 1], got {v}')
        if not self.throttle_idle < self.throttle_climb:
            raise ValueError('FlightLevelChangeConfig: need throttle_idle < throttle_climb')


class FlightLevelChange:
    """Speed by pitch at fixed thrust to a target altitude (see the module docstring)."""

    def __init__(self, cfg: FlightLevelChangeConfig = None):
        self.cfg = cfg or FlightLevelChangeConfig()
        self._gmax = math.radians(self.cfg.gamma_abs_max_deg)
        self.reset()

    def reset(self, throttle=None):
        """Start (or restart) the mode; ``throttle`` the present lever, from which the lever
        moves to climb power (idle) at ``throttle_rate_ps`` (None: at once)."""
        self.fx_filt = None
        self.throttle = None if throttle is None or not math.isfinite(throttle) \
            else min(max(float(throttle), 0.0), 1.0)
        self.last = {}

    def captured(self, h, h_target, h_dot):
        c = self.cfg
        return abs(h_target - h) < max(c.capture_min_m, c.capture_tau_s * abs(h_dot))

    def step(self, h_target, h, V_tas, cas, cas_cmd, gamma_K, f_x_K, dt,
             gamma_min=-math.inf, gamma_max=math.inf):
        """One step: returns (u_ol_nrm_K = [NaN, NaN, df_z/g], throttle).

        The lateral component is NaN (the mode's heading hold supplies f_y).  ``V_tas`` the
        kinematic/true speed [m/s], ``cas`` / ``cas_cmd`` calibrated airspeed and target [m/s],
        ``f_x_K`` the measured along-path specific force [m/s^2] (:func:`specific_force_K`)."""
        _fin('h_target', h_target)
        _fin('h', h)
        _fin('V_tas', V_tas)
        _fin('cas', cas)
        _fin('cas_cmd', cas_cmd)
        _fin('gamma_K', gamma_K)
        _fin('f_x_K', f_x_K)
        if not (dt >= 0.0 and math.isfinite(dt)):
            raise ValueError(f'dt must be >= 0, got {dt}')
        if math.isnan(gamma_min) or math.isnan(gamma_max) or gamma_min > gamma_max:
            raise ValueError(f'bad gamma limits {gamma_min}, {gamma_max}')
        c = self.cfg
        if self.fx_filt is None:
            self.fx_filt = f_x_K
        elif dt > 0.0:
            self.fx_filt += (1.0 - math.exp(-dt / c.fx_filter_tau_s)) * (f_x_K - self.fx_filt)
        climb = h_target >= h
        th_target = c.throttle_climb if climb else c.throttle_idle
        if self.throttle is None:
            self.throttle = th_target
        else:
            d = c.throttle_rate_ps * dt
            self.throttle = min(max(th_target, self.throttle - d), self.throttle + d)
        throttle = self.throttle
        tas_per_cas = V_tas / cas if cas > 1.0 else 1.0
        dv = (cas_cmd - cas) * tas_per_cas
        s = (self.fx_filt - c.k_v * dv) / c.g
        gam_cmd = math.asin(min(max(s, -1.0), 1.0))
        lo, hi = -self._gmax, self._gmax
        if climb:
            lo = 0.0
        else:
            hi = 0.0
        lo = max(lo, gamma_min)
        hi = min(hi, gamma_max)
        if lo > hi:            # the protection forbids the direction of the target: follow it
            lo = hi = min(max(0.0, gamma_min), gamma_max)
        gam_cmd = min(max(gam_cmd, lo), hi)
        Vp = max(V_tas, 1.0)
        dfz_g = -Vp * (gam_cmd - gamma_K) / (c.tau_gamma_s * c.g)
        dfz_g = min(max(dfz_g, -c.dfz_max_g), c.dfz_max_g)
        self.last = {'gamma_cmd': gam_cmd, 'fx_filt': self.fx_filt, 'dfz_g': dfz_g,
                     'throttle': throttle, 'climb': climb}
        return np.array((_NAN, _NAN, dfz_g)), throttle


# ------------------------------------------------------------------ energy protection
@dataclass
class EnergyProtectionConfig:
    v_s_kt: float = 63.6               # stall speed (CAS, clean, MTOW), V_lo = 1.3 V_S
    v_no_kt: float = 155.0             # V_NO (CAS)
    v_lo_factor: float = 1.3
    #: the low-speed limit in the takeoff and landing phases (flaps out, at the speeds of the
    #: takeoff and the approach): 1.1 V_S of the take-off flaps (APP, 60.6 KCAS: docs/plant.md)
    v_lo_takeoff_landing_kt: float = 66.7
    k_e: float = 0.2                   # [1/s] allowed approach rate of V to a limit per margin (5 s)
    gamma_abs_max_deg: float = 15.0
    estimator: str = 'measured'        # 'measured' | 'model'
    accel_per_throttle_mps2: float = 2.03   # b_ref = dV_dot/dthrottle at v_ref (measured estimator)
    v_ref_mps: float = 46.3
    throttle_max: float = 1.0
    throttle_idle: float = 0.0
    fx_filter_tau_s: float = 1.0
    cas_filter_tau_s: float = 2.0      # the margins use the CAS low-passed: gusts are not energy
    # model estimator: thrust T = n eta P lever / max(V, v_static), drag CD0 + k CL^2
    mass_kg: float = 1700.0
    wing_area_m2: float = 16.29
    cd0: float = 0.026
    k_induced: float = 0.0446          # 1 / (pi e AR), AR = 13.42^2 / 16.29, e 0.73
    engines: int = 2
    engine_power_max_w: float = 123500.0
    prop_efficiency: float = 0.80
    prop_v_static_mps: float = 30.0
    g: float = G0

    def __post_init__(self):
        _pos(self, ('v_s_kt', 'v_no_kt', 'v_lo_factor', 'k_e', 'gamma_abs_max_deg',
                    'accel_per_throttle_mps2', 'v_ref_mps', 'fx_filter_tau_s', 'cas_filter_tau_s', 'mass_kg',
                    'wing_area_m2', 'cd0', 'k_induced', 'engines', 'engine_power_max_w',
                    'prop_efficiency', 'prop_v_static_mps', 'g'))
        if self.estimator not in ('measured', 'model'):
            raise ValueError(f"EnergyProtectionConfig.estimator must be 'measured' or 'model', "
                             f'got {self.estimator!r}')
        if not self.v_lo_factor * self.v_s_kt < self.v_no_kt:
            raise ValueError('EnergyProtectionConfig: need v_lo_factor * v_s_kt < v_no_kt')
        if not (0.0 <= self.throttle_idle < self.throttle_max <= 1.0):
            raise ValueError('EnergyProtectionConfig: need 0 <= throttle_idle < throttle_max <= 1')
        if not self.gamma_abs_max_deg < 60.0:
            raise ValueError('EnergyProtectionConfig.gamma_abs_max_deg must be < 60')

    @property
    def v_lo_mps(self):
        return self.v_lo_factor * self.v_s_kt * KT_TO_MPS

    @property
    def v_hi_mps(self):
        return self.v_no_kt * KT_TO_MPS


class EnergyProtection:
    """Permissible flight-path angles (gamma_min, gamma_max) from the energy state."""

    def __init__(self, cfg: EnergyProtectionConfig = None):
        self.cfg = cfg or EnergyProtectionConfig()
        self._gabs = math.radians(self.cfg.gamma_abs_max_deg)
        self.reset()

    def reset(self):
        self.fx_filt = None
        self.cas_filt = None
        self.last = {}

    def _model_fx(self, V, rho, throttle, gamma):
        """(T(throttle) - D) / m along the path from the aircraft parameters."""
        c = self.cfg
        q = 0.5 * rho * V * V
        W = c.mass_kg * c.g
        CL = W * math.cos(gamma) / max(q * c.wing_area_m2, 1.0)
        D = q * c.wing_area_m2 * (c.cd0 + c.k_induced * CL * CL)
        T = c.engines * c.prop_efficiency * c.engine_power_max_w * (rho / 1.225) * throttle \
            / max(V, c.prop_v_static_mps)
        return (T - D) / c.mass_kg

    def limits(self, cas, V_tas, throttle, f_x_K=None, dt=0.0, gamma_K=0.0, rho=1.225,
               takeoff_landing=False):
        """(gamma_min, gamma_max) [rad] for calibrated airspeed ``cas`` [m/s], true speed
        ``V_tas``, the present lever ``throttle`` and the measured along-path specific
        force ``f_x_K`` (measured estimator; None: the model is used) ."""
        if not (math.isfinite(cas) and math.isfinite(V_tas) and math.isfinite(throttle)):
            _fin('cas', cas)
            _fin('V_tas', V_tas)
            _fin('throttle', throttle)
        c = self.cfg
        V = max(V_tas, 1.0)
        th = min(max(throttle, c.throttle_idle), c.throttle_max)
        if c.estimator == 'measured' and f_x_K is not None:
            _fin('f_x_K', f_x_K)
            if self.fx_filt is None or dt <= 0.0:
                self.fx_filt = f_x_K if self.fx_filt is None else self.fx_filt
            else:
                self.fx_filt += (1.0 - math.exp(-dt / c.fx_filter_tau_s)) * (f_x_K - self.fx_filt)
            b = c.accel_per_throttle_mps2 * c.v_ref_mps / max(V, c.prop_v_static_mps)
            f_max = self.fx_filt + b * (c.throttle_max - th)
            f_min = self.fx_filt - b * (th - c.throttle_idle)
        else:
            _fin('rho', rho)
            f_max = self._model_fx(V, rho, c.throttle_max, gamma_K)
            f_min = self._model_fx(V, rho, c.throttle_idle, gamma_K)
        if self.cas_filt is None or dt <= 0.0:
            self.cas_filt = cas if self.cas_filt is None else self.cas_filt
        else:
            self.cas_filt += (1.0 - math.exp(-dt / c.cas_filter_tau_s)) * (cas - self.cas_filt)
        cas = self.cas_filt
        tpc = V / cas if cas > 1.0 else 1.0          # margins in true speed
        v_lo = c.v_lo_takeoff_landing_kt * KT_TO_MPS if takeoff_landing else c.v_lo_mps
        m_lo = (cas - v_lo) * tpc
        m_hi = (c.v_hi_mps - cas) * tpc
        s_max = (f_max + c.k_e * m_lo) / c.g
        s_min = (f_min - c.k_e * m_hi) / c.g
        # inf - inf (absurd speeds, e.g. 1e308 m/s: infinite drag and margin) says nothing of
        # the energy: level flight then (max/min would pass a NaN on to asin)
        s_max = 0.0 if s_max != s_max else s_max
        s_min = 0.0 if s_min != s_min else s_min
        g_max = math.asin(min(max(s_max, -1.0), 1.0))
        g_min = math.asin(min(max(s_min, -1.0), 1.0))
        g_max = min(max(g_max, -self._gabs), self._gabs)
        g_min = min(max(g_min, -self._gabs), self._gabs)
        if g_min > g_max:      # only when both are clipped at the same cap
            g_min = g_max = 0.5 * (g_min + g_max)
        self.last = {'f_max': f_max, 'f_min': f_min, 'gamma_min': g_min, 'gamma_max': g_max,
                     'margin_lo_mps': m_lo, 'margin_hi_mps': m_hi}
        return g_min, g_max
