"""Trajectory controller core: reduced nonlinear dynamic inversion (paper Sect. 3.3, eqs. 42-51).

ROS-free, plain ``math`` in the hot path (``step`` is called at 50-100 Hz in a fast-time sim).
The derivation, the conventions and the differences from the printed paper are in docs/ndi.md;
the symbolic check is ``autoflight_design.ndi_derivation`` (needs sympy, offline only).

Error model (rows y, z of the T-frame second derivative of r^FR_T with dx = dx_dot = 0)::

    [dy_ddot, dz_ddot] = G u + f,   u = [f_y,K, Delta f_z,K]

    G = [[ cos dchi,            sin dchi sin gK                          ],
         [-sin dchi sin gT,     sin gK sin gT (cos dchi - 1) + cos(gK - gT)]]   (45)
      = rows y, z and columns y, z of frames.T_TK(gK, dchi, gT)

    f_y = dfx sin dchi cos gK - V chiT' cos gK cos dchi - A dz - chiT' sin gT dz'        (43)
    f_z = dfx (cos gK sin gT (cos dchi - 1) - sin(gK - gT))
          + V gT' (cos gK cos gT (cos dchi - 1) + cos(gK - gT))
          + V chiT' cos gK sin gT sin dchi + chiT' sin gT dy' + A dy                     (44)
    A   = chiT' gT' cos gT + chiT'' sin gT

with chiT', gT' the *actual* rotation rates of T at the moving footpoint.  Differences from
the printed (43): cos(gamma_K), not cos(gamma_T), in the Delta f_x term; the bare chi_dot in
(43), (44), (49) is chi_T_dot.

Variants: ``ndi`` u = G^-1 (v - f); ``pd`` u = G^-1 v (paper Sect. 4 comparison);
``ndi_i`` ndi plus integral action on dy, dz with anti-windup (beyond the paper).
"""
from dataclasses import dataclass
import math

import numpy as np

VARIANTS = ('ndi', 'pd', 'ndi_i')
#: default integral gain k_i = -KI_FACTOR * omega^3 (closed-loop polynomial, with s in units
#: of omega: s^3 + 2 s^2 + (1 + 2 c) s + c, c = KI_FACTOR)
KI_FACTOR = 0.25

_TWO_PI = 2.0 * math.pi
_NAN = float('nan')


def _wrap(a):
    return (a + math.pi) % _TWO_PI - math.pi


def _G(sK, cK, sT, cT, sD, cD):
    """Entries (g11, g12, g21, g22) of G from sines/cosines of gamma_K, gamma_T, dchi."""
    return (cD, sD * sK, -sD * sT, sK * sT * cD + cK * cT)


def _f(sK, cK, sT, cT, sD, cD, V, dfx, chi_dot, gam_dot, chi_ddot, dy, dz, dy_dot, dz_dot):
    """Nonlinearity (f_y, f_z), eqs. (43)-(44) as corrected in docs/ndi.md."""
    A = chi_dot * gam_dot * cT + chi_ddot * sT
    cKT = cK * cT + sK * sT            # cos(gK - gT)
    sKT = sK * cT - cK * sT            # sin(gK - gT)
    fy = (dfx * sD * cK - V * chi_dot * cK * cD - A * dz - chi_dot * sT * dz_dot)
    fz = (dfx * (cK * sT * (cD - 1.0) - sKT)
          + V * gam_dot * (cK * cT * (cD - 1.0) + cKT)
          + V * chi_dot * cK * sT * sD + chi_dot * sT * dy_dot + A * dy)
    return fy, fz


def G_matrix(gamma_K, gamma_T, dchi):
    """Input matrix G(gamma_K, gamma_T, dchi) of eq. (45) as a 2x2 array (no dchi limit)."""
    g11, g12, g21, g22 = _G(math.sin(gamma_K), math.cos(gamma_K), math.sin(gamma_T),
                            math.cos(gamma_T), math.sin(dchi), math.cos(dchi))
    return np.array([[g11, g12], [g21, g22]])


def G_det(gamma_K, gamma_T, dchi):
    """det G, eq. (46): cos gK cos gT (cos dchi - 1) + cos(gK - gT)."""
    return math.cos(gamma_K) * math.cos(gamma_T) * (math.cos(dchi) - 1.0) \
        + math.cos(gamma_K - gamma_T)


def f_vector(gamma_K, gamma_T, dchi, V_K, df_x_K, chi_T_dot, gamma_T_dot,
             dy, dz, dy_dot, dz_dot, chi_T_ddot=0.0):
    """Nonlinearity vector f of eqs. (43)-(44) (corrected) as an array (no dchi limit)."""
    return np.array(_f(math.sin(gamma_K), math.cos(gamma_K), math.sin(gamma_T),
                       math.cos(gamma_T), math.sin(dchi), math.cos(dchi), V_K, df_x_K,
                       chi_T_dot, gamma_T_dot, chi_T_ddot, dy, dz, dy_dot, dz_dot))


@dataclass
class ControllerConfig:
    """Parameters of the trajectory controller (defaults: paper values where it gives any).

    variant            'ndi' | 'pd' | 'ndi_i'
    omega_y, omega_z   [rad/s] pseudo-control bandwidths, k_p = -omega^2, k_d = -2 omega (51)
    dchi_max_deg       |dchi| limit used inside G and f (60 deg: det gain <= 2 at gamma = 0)
    bank_max_deg       bound on the kinematic bank angle atan2(f_y, g n_z,K) of the command
    nz_min, nz_max     bounds on the load factor: n_z,K = cos gamma_K - Delta f_z / g (vertical
                       component in K) within [nz_min, nz_max], and the total load factor
                       sqrt(n_z,K^2 + (f_y/g)^2) <= nz_max
    ki_y, ki_z         [1/s^3] integral gains (ndi_i only), k_i <= 0 like k_p, k_d; None gives
                       -KI_FACTOR omega^3.  The integrand is the PD sliding variable
                       sigma = d + (k_d/k_p) d_dot (= d in steady state), so the integrator
                       stays near zero while the loop follows its model and an offset step
                       converges without overshoot (docs/ndi.md)
    integrator_limit_m clamp |k_i * I| <= omega^2 * integrator_limit_m, i.e. the integral
                       may shift the PD equilibrium by at most this many metres
    integrator_reset_m the integrator of an axis is reset (and held) while |d| exceeds this
    reset_on_segment   reset the integrators when TrajectoryData.segment changes
    k_gamma            [1/s] gain of the flight-path-angle soft limit: the commanded gamma_K
                       rate never drives gamma_K beyond [gamma_min, gamma_max] faster than
                       k_gamma * (remaining margin)
    det_min            floor on det G (sign kept) as a last guard (never reached with 60 deg
                       unless |gamma| is very large)
    use_angular_accel  use chi_T_ddot in f (the paper leaves the angular accelerations unused
                       because chi_T_ddot is discontinuous on clothoids; default False)
    lead_y_s, lead_z_s [s] inner-loop lag compensation (beyond the paper): the curvature
                       feedforward terms of f use chi_T_dot + lead_y_s * chi_T_ddot and
                       gamma_T_dot + lead_z_s * gamma_T_ddot, i.e. they lead by the time
                       constant of the inner loop's roll-angle (normal-acceleration) response,
                       so the realised specific force, not the command, follows the path
                       (0: the paper's NDI; docs/ndi.md)
    dob_y_tau_s        [s] lateral disturbance observer (beyond the paper; 0 = off): the
                       lateral kinematic acceleration the aircraft actually achieves (measured
                       f_y,K, from the accelerometers) is compared with what the inner loop's
                       designed response M(s) makes of the command that was sent; the
                       input-equivalent difference d = M^-1 a - u (gust side forces, roll-angle
                       errors from gust moments, inner-loop model error) is estimated through
                       Q(s) = 1/(dob_y_tau_s s + 1)^2 and subtracted from the f_y command.
                       Nominally (a = M u) the estimate is zero: the command response and the
                       error dynamics (omega_y) are unchanged; disturbances are rejected by
                       1 - Q(s) instead of only by the omega_y loop (docs/ndi.md 5b)
    dob_y_model_s      [s] (tau_1, tau_2) of M(s) = 1/((tau_1 s + 1)(tau_2 s + 1)): the
                       designed roll-angle (spiral) pole at -1 rad/s and the roll subsidence
    g                  [m/s^2] gravity used for normalisation and the limits
    """
    variant: str = 'ndi'
    omega_y: float = 0.23
    omega_z: float = 0.45
    dchi_max_deg: float = 60.0
    bank_max_deg: float = 30.0
    nz_min: float = 0.0
    nz_max: float = 2.0
    ki_y: float = None
    ki_z: float = None
    integrator_limit_m: float = 20.0
    integrator_reset_m: float = 50.0
    reset_on_segment: bool = True
    k_gamma: float = 0.5
    det_min: float = 0.2
    use_angular_accel: bool = False
    lead_y_s: float = 0.0
    lead_z_s: float = 0.0
    dob_y_tau_s: float = 0.0
    dob_y_model_s: tuple = (1.0, 0.2)
    g: float = 9.80665

    def __post_init__(self):
        if self.variant not in VARIANTS:
            raise ValueError(f'variant must be one of {VARIANTS}, got {self.variant!r}')
        if self.ki_y is None:
            self.ki_y = -KI_FACTOR * self.omega_y ** 3
        if self.ki_z is None:
            self.ki_z = -KI_FACTOR * self.omega_z ** 3
        for name in ('omega_y', 'omega_z', 'dchi_max_deg', 'bank_max_deg', 'nz_max',
                     'integrator_limit_m', 'integrator_reset_m', 'k_gamma', 'det_min', 'g'):
            val = getattr(self, name)
            if not (math.isfinite(val) and val > 0.0):
                raise ValueError(f'ControllerConfig.{name} must be finite and > 0, got {val}')
        for name in ('lead_y_s', 'lead_z_s'):
            val = getattr(self, name)
            if not (math.isfinite(val) and 0.0 <= val <= 5.0):
                raise ValueError(f'ControllerConfig.{name} must be within [0, 5] s, got {val}')
        if not (math.isfinite(self.dob_y_tau_s) and 0.0 <= self.dob_y_tau_s <= 10.0):
            raise ValueError(f'ControllerConfig.dob_y_tau_s must be within [0, 10] s, '
                             f'got {self.dob_y_tau_s}')
        m = tuple(float(x) for x in self.dob_y_model_s)
        if len(m) != 2 or not all(math.isfinite(x) and 0.0 <= x <= 5.0 for x in m):
            raise ValueError(f'ControllerConfig.dob_y_model_s must be two time constants in '
                             f'[0, 5] s, got {self.dob_y_model_s}')
        self.dob_y_model_s = m
        for name in ('ki_y', 'ki_z'):
            val = getattr(self, name)
            if not (math.isfinite(val) and val <= 0.0):
                raise ValueError(f'ControllerConfig.{name} must be finite and <= 0 '
                                 f'(sign convention of eq. 51), got {val}')
        if not (math.isfinite(self.nz_min) and 0.0 <= self.nz_min < self.nz_max):
            raise ValueError(f'need 0 <= nz_min < nz_max, got {self.nz_min}, {self.nz_max}')
        if not self.dchi_max_deg < 90.0:
            raise ValueError('dchi_max_deg must be < 90 (G is singular at 90 deg)')
        if not self.bank_max_deg < 90.0:
            raise ValueError('bank_max_deg must be < 90')

    @property
    def gains(self):
        """((k_p,y, k_d,y, k_i,y), (k_p,z, k_d,z, k_i,z)) per eq. (51) (+ integral gains)."""
        return ((-self.omega_y ** 2, -2.0 * self.omega_y, self.ki_y),
                (-self.omega_z ** 2, -2.0 * self.omega_z, self.ki_z))


_TRAJ_FIELDS = ('dy', 'dz', 'dy_dot', 'dz_dot', 'chi_T', 'gamma_T', 'chi_T_dot', 'gamma_T_dot')


class TrajectoryController:
    """Reduced NDI trajectory controller (eqs. 42-51) with the 'pd' and 'ndi_i' variants.

    ``step`` returns the normalised curvature command of eq. (3),
    ``[NaN, f_y,K / g, Delta f_z,K / g]`` (x is not controlled: speed by thrust), and leaves
    its internals in ``last`` for logging.
    """

    def __init__(self, cfg: ControllerConfig = None):
        self.cfg = cfg if cfg is not None else ControllerConfig()
        c = self.cfg
        (self._kpy, self._kdy, self._kiy), (self._kpz, self._kdz, self._kiz) = c.gains
        self._dchi_max = math.radians(c.dchi_max_deg)
        self._tan_bank = math.tan(math.radians(c.bank_max_deg))
        self._use_f = c.variant != 'pd'
        self._use_i = c.variant == 'ndi_i'
        # the integrand is the PD 'sliding variable' d + (k_d/k_p) d_dot = v_PD / k_p
        self._tdy = self._kdy / self._kpy
        self._tdz = self._kdz / self._kpz
        # integrator clamps [m s]
        self._imax_y = (c.omega_y ** 2 * c.integrator_limit_m / -self._kiy
                        if self._kiy < 0.0 else 0.0)
        self._imax_z = (c.omega_z ** 2 * c.integrator_limit_m / -self._kiz
                        if self._kiz < 0.0 else 0.0)
        self.last = {}
        self.reset()

    def reset(self):
        """Clear the integrators and the remembered segment."""
        self.int_y = 0.0
        self.int_z = 0.0
        self._segment = None
        self.last = {}
        # disturbance observer: Q-lag states of the measured acceleration (a1, a2) and of the
        # sent command (u1, u2); the command sent last step
        self._dob = None
        self._u_sent_y = None
        self.d_hat_y = 0.0

    def _dob_update(self, a_meas, dt):
        """d_hat = Q (M^-1 a - u_sent), Q = 1/(tau s + 1)^2, M^-1 = (t1 s + 1)(t2 s + 1)."""
        tau = self.cfg.dob_y_tau_s
        t1, t2 = self.cfg.dob_y_model_s
        u = self._u_sent_y
        if self._dob is None:           # start in the steady state of the current signals
            self._dob = [a_meas, a_meas, u, u]
        a1, a2, u1, u2 = self._dob
        if dt > 0.0:
            k = 1.0 - math.exp(-dt / tau)
            a1 += k * (a_meas - a1)
            a2 += k * (a1 - a2)
            u1 += k * (u - u1)
            u2 += k * (u1 - u2)
            self._dob = [a1, a2, u1, u2]
        # (t1 s + 1)(t2 s + 1) applied to a2 = Q a: derivatives from the lag equations
        a1_dot = (a_meas - a1) / tau
        a2_dot = (a1 - a2) / tau
        a2_ddot = (a1_dot - a2_dot) / tau
        self.d_hat_y = a2 + (t1 + t2) * a2_dot + t1 * t2 * a2_ddot - u2
        return self.d_hat_y

    # ------------------------------------------------------------------ hot path
    def step(self, traj, V_K, chi_K, gamma_K, df_x_K, dt,
             gamma_min=-math.inf, gamma_max=math.inf, f_y_K=None):
        """One controller step.

        traj             autoflight_common.state.TrajectoryData (dx = dx_dot = 0 assumed)
        V_K, chi_K, gamma_K  kinematic speed [m/s], course and flight-path angle [rad]
        df_x_K           measured Delta f_x,K [m/s^2] (eq. 26), feedforward only
        dt               controller time step [s] (used by the integrator of 'ndi_i')
        gamma_min/max    permissible flight-path angles [rad] from the auto-flight node
        f_y_K            measured lateral specific force in K [m/s^2] (= the lateral kinematic
                         acceleration); used by the disturbance observer only (None: off)
        Non-finite inputs raise ValueError naming the input.
        """
        c = self.cfg
        dy = traj.dy
        dz = traj.dz
        dy_dot = traj.dy_dot
        dz_dot = traj.dz_dot
        chi_T = traj.chi_T
        gamma_T = traj.gamma_T
        chi_dot = traj.chi_T_dot
        gam_dot = traj.gamma_T_dot
        chi_ddot = traj.chi_T_ddot if c.use_angular_accel else 0.0
        # one sum catches NaN and +-inf in any of them; find the culprit only on failure
        if not math.isfinite(dy + dz + dy_dot + dz_dot + chi_T + gamma_T + chi_dot + gam_dot
                             + chi_ddot + V_K + chi_K + gamma_K + df_x_K + dt):
            self._raise_nonfinite(traj, V_K, chi_K, gamma_K, df_x_K, dt, c.use_angular_accel)
        if gamma_min != gamma_min or gamma_max != gamma_max:
            raise ValueError(f'non-finite input: gamma_min={gamma_min}, gamma_max={gamma_max}')
        if gamma_min > gamma_max:
            raise ValueError(f'gamma_min={gamma_min} > gamma_max={gamma_max}')
        if dt < 0.0:
            raise ValueError(f'dt must be >= 0, got {dt}')
        g = c.g

        # course difference, limited inside G and f
        dchi = (chi_K - chi_T + math.pi) % _TWO_PI - math.pi
        dchi_lim = dchi
        if dchi > self._dchi_max:
            dchi_lim = self._dchi_max
        elif dchi < -self._dchi_max:
            dchi_lim = -self._dchi_max
        sK, cK = math.sin(gamma_K), math.cos(gamma_K)
        sT, cT = math.sin(gamma_T), math.cos(gamma_T)
        sD, cD = math.sin(dchi_lim), math.cos(dchi_lim)
        g11, g12, g21, g22 = _G(sK, cK, sT, cT, sD, cD)
        det = g11 * g22 - g12 * g21
        det_guard = False
        if abs(det) < c.det_min:
            det = c.det_min if det >= 0.0 else -c.det_min
            det_guard = True

        # segment change / large errors reset the integrators
        seg = traj.segment
        if self._use_i:
            if c.reset_on_segment and seg != self._segment:
                self.int_y = 0.0
                self.int_z = 0.0
            if abs(dy) > c.integrator_reset_m:
                self.int_y = 0.0
            if abs(dz) > c.integrator_reset_m:
                self.int_z = 0.0
        self._segment = seg

        # pseudo control, eqs. (50)-(51) (+ integral action)
        vy = self._kpy * dy + self._kdy * dy_dot
        vz = self._kpz * dz + self._kdz * dz_dot
        if self._use_i:
            vy += self._kiy * self.int_y
            vz += self._kiz * self.int_z

        if self._use_f:
            fy, fz = _f(sK, cK, sT, cT, sD, cD, V_K, df_x_K, chi_dot, gam_dot, chi_ddot,
                        dy, dz, dy_dot, dz_dot)
            # inner-loop lag compensation of the curvature feedforward terms of (43), (44)
            if c.lead_y_s > 0.0 and math.isfinite(traj.chi_T_ddot):
                fy -= V_K * cK * cD * c.lead_y_s * traj.chi_T_ddot
            if c.lead_z_s > 0.0 and math.isfinite(traj.gamma_T_ddot):
                fz += V_K * (cK * cT * (cD - 1.0) + math.cos(gamma_K - gamma_T)) \
                    * c.lead_z_s * traj.gamma_T_ddot
        else:
            fy = fz = 0.0
        # u = G^-1 (v - f), 2x2 inverse by hand
        ry = vy - fy
        rz = vz - fz
        u_y = (g22 * ry - g12 * rz) / det
        u_z = (-g21 * ry + g11 * rz) / det
        d_hat = 0.0
        if c.dob_y_tau_s > 0.0 and f_y_K is not None and math.isfinite(f_y_K):
            if self._u_sent_y is not None:
                d_hat = self._dob_update(f_y_K, dt)
            u_y -= d_hat
        u_y_raw, u_z_raw = u_y, u_z

        # vertical limits: load factor n_z,K = cos gK - dfz/g in [nz_min, nz_max]
        nz_lo = g * (cK - c.nz_max)      # lower bound on dfz
        nz_hi = g * (cK - c.nz_min)      # upper bound on dfz
        # flight-path-angle soft limits: gamma_K_dot = -dfz/V <= k (gamma_max - gamma_K) ...
        Vp = V_K if V_K > 0.0 else 0.0
        gam_lo = -Vp * c.k_gamma * (gamma_max - gamma_K) if gamma_max < math.inf else -math.inf
        gam_hi = Vp * c.k_gamma * (gamma_K - gamma_min) if gamma_min > -math.inf else math.inf
        sat_gamma = False
        sat_nz = False
        if u_z < gam_lo:
            u_z = gam_lo
            sat_gamma = True
        elif u_z > gam_hi:
            u_z = gam_hi
            sat_gamma = True
        if u_z < nz_lo:            # the structural limits win over the gamma limits
            u_z = nz_lo
            sat_nz = True
        elif u_z > nz_hi:
            u_z = nz_hi
            sat_nz = True
        # lateral limits: bank atan2(f_y, g nzk) <= bank_max and total load factor <= nz_max
        nzk = cK - u_z / g
        if nzk < 0.0:
            nzk = 0.0
        fy_max = g * self._tan_bank * nzk
        fy_max_n = c.nz_max * c.nz_max - nzk * nzk
        fy_max_n = g * math.sqrt(fy_max_n) if fy_max_n > 0.0 else 0.0
        sat_bank = False
        if fy_max_n < fy_max:
            fy_max = fy_max_n
        if u_y > fy_max:
            u_y = fy_max
            sat_bank = True
        elif u_y < -fy_max:
            u_y = -fy_max
            sat_bank = True
        sat_y = sat_bank
        sat_z = sat_gamma or sat_nz

        # integrator update with anti-windup (conditional integration + clamp)
        if self._use_i and dt > 0.0:
            if not sat_y and abs(dy) <= c.integrator_reset_m:
                iy = self.int_y + (dy + self._tdy * dy_dot) * dt
                self.int_y = self._imax_y if iy > self._imax_y else (
                    -self._imax_y if iy < -self._imax_y else iy)
            if not sat_z and abs(dz) <= c.integrator_reset_m:
                iz = self.int_z + (dz + self._tdz * dz_dot) * dt
                self.int_z = self._imax_z if iz > self._imax_z else (
                    -self._imax_z if iz < -self._imax_z else iz)

        self._u_sent_y = u_y
        self.last = {
            'd_hat_y': d_hat,
            'v': (vy, vz), 'f': (fy, fz), 'G': ((g11, g12), (g21, g22)), 'det': det,
            'dchi': dchi, 'dchi_limited': dchi_lim != dchi, 'det_guard': det_guard,
            'u_raw': (u_y_raw, u_z_raw), 'u': (u_y, u_z),
            'sat_y': sat_y, 'sat_z': sat_z, 'sat_bank': sat_bank, 'sat_nz': sat_nz,
            'sat_gamma': sat_gamma, 'fy_max': fy_max, 'dfz_bounds': (nz_lo, nz_hi),
            'int_y': self.int_y, 'int_z': self.int_z, 'segment': seg,
        }
        return np.array((_NAN, u_y / g, u_z / g))

    @staticmethod
    def _raise_nonfinite(traj, V_K, chi_K, gamma_K, df_x_K, dt, use_ddot):
        for name in _TRAJ_FIELDS + (('chi_T_ddot',) if use_ddot else ()):
            val = getattr(traj, name)
            if not math.isfinite(val):
                raise ValueError(f'non-finite input: traj.{name}={val}')
        for name, val in (('V_K', V_K), ('chi_K', chi_K), ('gamma_K', gamma_K),
                          ('df_x_K', df_x_K), ('dt', dt)):
            if not math.isfinite(val):
                raise ValueError(f'non-finite input: {name}={val}')
        raise ValueError('non-finite input')  # pragma: no cover (sum overflow only)
