"""Steady wind, optional low-level shear and Dryden turbulence (ROS-free).

See ``docs/wind.md`` for the conventions, the formulas, the tables and their sources.

Interface used by the plant (``dynamics.py``)::

    wm = WindModel(speed_mps=0.0, from_rad=0.0, turbulence='none', seed=0, dt=0.01,
                   wingspan_m=13.42)
    wind_ned, gust_body, gust_rates = wm.sample(t_s, alt_m, tas_mps)  # once per plant step
    wm.reset(seed=None)

* ``wind_ned``   steady (mean) wind velocity in NED [m/s]; a wind *from* 180 deg is +north.
* ``gust_body``  Dryden turbulence velocities (u_g, v_g, w_g) of the air mass in body axes [m/s].
* ``gust_rates`` Dryden turbulence angular rates (p_g, q_g, r_g) [rad/s].

The plant uses them as ``v_air_b = T_BO (v_ned - wind_ned) - gust_body`` and
``omega_aero = omega_b - gust_rates``; the signs of q_g and r_g are chosen for exactly that use
(q_g = -dw_g/dx, r_g = +dv_g/dx, p_g = +dw_g/dy; see docs/wind.md).

Turbulence follows the Dryden forms of MIL-F-8785C (section 3.7), also given in MIL-HDBK-1797.
Each call of :meth:`WindModel.sample` advances the turbulence by one step ``dt``; the shaping
filters are discretised exactly (closed-form matrix exponential, noise covariance
``Qd = P_inf - Phi P_inf Phi^T``; :func:`discretize` is the Van Loan reference) so the sampled
sequence has the statistics of the continuous process for any ``dt``.
"""
import math

import numpy as np

from autoflight_common.frames import wind_ned_from
from autoflight_common.units import FT_TO_M, KT_TO_MPS
from autoflight_common.params import finite_float

TURBULENCE_LEVELS = ('none', 'light', 'moderate', 'severe')

# Wind speed at 20 ft AGL that sets the low-altitude intensity, MIL-F-8785C fig. 11 / 3.7.2.2
# (also the values quoted by the MATLAB Dryden block and JSBSim FGWinds.h).
W20_KT = {'light': 15.0, 'moderate': 30.0, 'severe': 45.0}

# Medium/high-altitude intensity sigma_u = sigma_v = sigma_w [ft/s] versus altitude [ft] for the
# probability-of-exceedance curves of MIL-F-8785C fig. 7 (p. 49), as tabulated in JSBSim
# src/models/atmosphere/FGWinds.cpp (POE_Table rows 3, 4 and 6 = 1e-2, 1e-3, 1e-5; FGWinds.h
# maps light/moderate/severe to 3/4/6).
POE_ALT_FT = (500.0, 1750.0, 3750.0, 7500.0, 15000.0, 25000.0, 35000.0, 45000.0, 55000.0,
              65000.0, 75000.0, 80000.0)
POE_SIGMA_FPS = {
    'light':    (6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0),        # 1e-2
    'moderate': (8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0.0, 0.0, 0.0),      # 1e-3
    'severe':   (15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1),  # 1e-5
}
POE_PROBABILITY = {'light': 1e-2, 'moderate': 1e-3, 'severe': 1e-5}

L_HIGH_FT = 1750.0        # scale length above 2000 ft AGL, MIL-F-8785C 3.7.2.1
H_LOW_FT = 1000.0         # top of the low-altitude model
H_HIGH_FT = 2000.0        # bottom of the medium/high-altitude model
H_MIN_FT = 10.0           # the low-altitude formulas are clipped here (as JSBSim and MATLAB do)
V_MIN_MPS = 2.0           # airspeed floor for the frozen-field time scales (taxi, standstill)

SHEAR_MODELS = ('none', 'log', 'power')

# Re-discretise when airspeed or height AGL moved by more than these (relative) amounts.
_V_REL_TOL = 0.01
_H_REL_TOL = 0.02
_H_ABS_TOL_M = 1.0
_L_REL_TOL = 0.01
_BLOCK = 1024             # noise samples drawn per block (8 normals per step)
_N_STATES = 8             # u(1) | v(2) + r-lag(1) | w(2) + q-lag(1) | p(1)
_BLOCKS = (slice(0, 1), slice(1, 4), slice(4, 7), slice(7, 8))


def _check_finite(name, value):
    return finite_float(value, name, ValueError)


def _interp_table(h_ft, sigma_fps):
    return float(np.interp(h_ft, POE_ALT_FT, sigma_fps))


def turbulence_parameters(h_agl_m, level):
    """Dryden intensities and scale lengths for a height above ground and a severity.

    Returns ``(sigma_u, sigma_v, sigma_w, L_u, L_v, L_w)`` in m/s and m (MIL-F-8785C 3.7.2):

    * h < 1000 ft: ``L_w = h``, ``L_u = L_v = h / (0.177 + 0.000823 h)^1.2``,
      ``sigma_w = 0.1 W20``, ``sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4`` (h in ft).
    * h > 2000 ft: ``L = 1750 ft``, ``sigma`` from the probability-of-exceedance table.
    * in between: linear interpolation of every sigma and L between the 1000 ft and the 2000 ft
      values.
    """
    if level not in TURBULENCE_LEVELS:
        raise ValueError(f'turbulence must be one of {TURBULENCE_LEVELS}, got {level!r}')
    h_agl_m = _check_finite('h_agl_m', h_agl_m)
    if level == 'none':
        return 0.0, 0.0, 0.0, L_HIGH_FT * FT_TO_M, L_HIGH_FT * FT_TO_M, L_HIGH_FT * FT_TO_M
    h = max(h_agl_m / FT_TO_M, H_MIN_FT)
    fps = FT_TO_M

    def low(hf):
        k = 0.177 + 0.000823 * hf
        sw = 0.1 * W20_KT[level] * KT_TO_MPS
        su = sw / k ** 0.4
        lu = hf / k ** 1.2 * FT_TO_M
        return su, su, sw, lu, lu, hf * FT_TO_M

    def high(hf):
        s = _interp_table(hf, POE_SIGMA_FPS[level]) * fps
        lh = L_HIGH_FT * FT_TO_M
        return s, s, s, lh, lh, lh

    if h <= H_LOW_FT:
        return low(h)
    if h >= H_HIGH_FT:
        return high(h)
    f = (h - H_LOW_FT) / (H_HIGH_FT - H_LOW_FT)
    a, b = low(H_LOW_FT), high(H_HIGH_FT)
    return tuple((1.0 - f) * x + f * y for x, y in zip(a, b))


def sigma_p(sigma_w, L_w, wingspan_m):
    """Standard deviation of p_g [rad/s] of the MIL-F-8785C roll-gust spectrum.

    sigma_p^2 = integral of Phi_p = 0.1 pi^2 sigma_w^2 / (b L_w) * (pi L_w / (4 b))^(1/3).
    """
    b = wingspan_m
    return sigma_w * math.sqrt(0.1 * math.pi ** 2 / (b * L_w)
                               * (math.pi * L_w / (4.0 * b)) ** (1.0 / 3.0))


def discretize(A, B, dt):
    """Exact discretisation of ``x' = A x + B eta`` with unit-intensity white noise eta.

    ``E[eta(t) eta(t')] = I delta(t - t')``.  Returns ``(Phi, Qd)`` with ``Phi = exp(A dt)`` and
    ``Qd = int_0^dt exp(A s) B B^T exp(A^T s) ds`` (Van Loan 1978), so that
    ``x_{k+1} = Phi x_k + w_k, w_k ~ N(0, Qd)`` reproduces the sampled continuous process.
    For dt -> 0, ``Qd -> B B^T dt``: the same as holding one noise sample of variance 1/dt over
    the step (band-limited white noise of PSD 1).
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -A
    M[:n, n:] = B @ B.T
    M[n:, n:] = A.T
    from scipy.linalg import expm       # (here: an import a runner, which reads the schema only, needs not)
    F = expm(M * dt)
    Phi = F[n:, n:].T
    Qd = Phi @ F[:n, n:]
    return Phi, 0.5 * (Qd + Qd.T)


def _factor(Q):
    """A matrix G with G G^T = Q for a symmetric positive semi-definite Q (robust to rank loss)."""
    lam, U = np.linalg.eigh(Q)
    return U * np.sqrt(np.clip(lam, 0.0, None))


def dryden_state_space(V, L_u, L_v, L_w, wingspan_m):
    """Unit-intensity-driven realisation of the six MIL-F-8785C Dryden channels, unit sigmas.

    States: x = [u | v1, v2, zr | w1, w2, zq | p], noise inputs eta = [eta_u, eta_v, eta_w, eta_p].
    With all sigma = 1 the outputs y = C x (rows u, v, w, p, q, r before sigma scaling) are

    * u  = sqrt(2 tau_u) / (1 + tau_u s) eta_u                         (tau = L / V)
    * v  = sqrt(tau_v) (1 + sqrt(3) tau_v s) / (1 + tau_v s)^2 eta_v
    * w  = same with tau_w
    * p  = sqrt(2 tau_p) / (1 + tau_p s) eta_p,  tau_p = 4 b / (pi V)   (scaled by sigma_p)
    * q  = -(s / V) / (1 + tau_p s) w,           (w in units of sigma_w)
    * r  = +(s / V) / (1 + tau_r s) v,  tau_r = 3 b / (pi V)

    Unit-intensity noise through these gives unit variance for u, v, w, p; this equals the
    MIL-F-8785C transfer functions driven by noise of one-sided PSD 1 (intensity pi).
    Returns (A, B, C) with C of shape (6, 8), rows (u, v, w, p_unit, q_per_sigma_w, r_per_sigma_v).
    """
    b = wingspan_m
    tu, tv, tw = L_u / V, L_v / V, L_w / V
    tq = 4.0 * b / (math.pi * V)
    tr = 3.0 * b / (math.pi * V)
    tp = tq
    s3 = math.sqrt(3.0)
    A = np.zeros((_N_STATES, _N_STATES))
    B = np.zeros((_N_STATES, 4))
    C = np.zeros((6, _N_STATES))
    # u: first order
    A[0, 0] = -1.0 / tu
    B[0, 0] = 1.0 / tu
    C[0, 0] = math.sqrt(2.0 * tu)
    # v and w: two cascaded lags, y = sqrt(tau) (sqrt3 x1 + (1 - sqrt3) x2),
    # because (1 + sqrt3 tau s)/(1 + tau s)^2 = sqrt3/(1 + tau s) + (1 - sqrt3)/(1 + tau s)^2;
    # the gradient lag z obeys z' = (y - z)/tau_g and the rate is (y - z)/(V tau_g)
    # = (s/V)/(1 + tau_g s) y.
    for i0, tau, tg, row, rate_row, noise, sign in ((1, tv, tr, 1, 5, 1, +1.0),
                                                    (4, tw, tq, 2, 4, 2, -1.0)):
        a = 1.0 / tau
        A[i0, i0] = -a
        A[i0 + 1, i0] = a
        A[i0 + 1, i0 + 1] = -a
        B[i0, noise] = a
        cy = np.zeros(_N_STATES)
        cy[i0] = math.sqrt(tau) * s3
        cy[i0 + 1] = math.sqrt(tau) * (1.0 - s3)
        # z' = (cy x - z) / tg
        A[i0 + 2, :] += cy / tg
        A[i0 + 2, i0 + 2] -= 1.0 / tg
        C[row] = cy
        C[rate_row] = cy / (V * tg)
        C[rate_row, i0 + 2] -= 1.0 / (V * tg)
        C[rate_row] *= sign
    # p: first order
    A[7, 7] = -1.0 / tp
    B[7, 3] = 1.0 / tp
    C[3, 7] = math.sqrt(2.0 * tp)
    return A, B, C


def _lag_block(tau, dt):
    """Exact (Phi, Qd, P_inf) of x' = (-x + eta)/tau driven by unit-intensity noise."""
    a = 1.0 / tau
    f = math.exp(-a * dt)
    return f, 0.5 * a * (1.0 - f * f), 0.5 * a


def _gradient_block(tau, tau_g, c1, c2, dt):
    """Exact (Phi, Qd, P_inf) of the 3-state block of :func:`dryden_state_space`.

    x1' = a(eta - x1), x2' = a(x1 - x2), z' = g(c1 x1 + c2 x2 - z), a = 1/tau, g = 1/tau_g.
    Phi in closed form; P_inf from the Lyapunov equation solved by hand (triangular A);
    Qd = P_inf - Phi P_inf Phi^T (exact for the stationary recursion).
    """
    a, g = 1.0 / tau, 1.0 / tau_g
    d = g - a
    ea, eg = math.exp(-a * dt), math.exp(-g * dt)
    if abs(d) * dt < 1e-3:           # nearly repeated eigenvalue: use the matrix exponential
        A = np.array([[-a, 0.0, 0.0], [a, -a, 0.0], [g * c1, g * c2, -g]])
        from scipy.linalg import expm
        Phi = expm(A * dt)
    else:
        i0 = (ea - eg) / d                                   # int e^{-g(t-s)} e^{-as} ds
        i1 = ea * (dt / d - 1.0 / (d * d)) + eg / (d * d)    # int e^{-g(t-s)} s e^{-as} ds
        Phi = np.array([[ea, 0.0, 0.0],
                        [a * dt * ea, ea, 0.0],
                        [g * (c1 * i0 + c2 * a * i1), g * c2 * i0, eg]])
    p11 = 0.5 * a
    p12 = 0.5 * p11
    p22 = p12
    p13 = g * (c1 * p11 + c2 * p12) / (a + g)
    p23 = (a * p13 + g * (c1 * p12 + c2 * p22)) / (a + g)
    p33 = c1 * p13 + c2 * p23
    P = np.array([[p11, p12, p13], [p12, p22, p23], [p13, p23, p33]])
    Qd = P - Phi @ P @ Phi.T
    return Phi, 0.5 * (Qd + Qd.T), P


def dryden_discrete(V, L_u, L_v, L_w, wingspan_m, dt):
    """Exact discrete model of :func:`dryden_state_space` without scipy in the loop.

    Returns ``(Phi, G, P_inf, C)``: ``x_{k+1} = Phi x_k + G n_k`` with ``n_k ~ N(0, I_8)``
    reproduces the continuous process at the sample times; ``P_inf`` is its stationary
    covariance and ``C`` the (unit-sigma) output matrix.
    """
    b = wingspan_m
    tu, tv, tw = L_u / V, L_v / V, L_w / V
    tq = 4.0 * b / (math.pi * V)
    tr = 3.0 * b / (math.pi * V)
    s3 = math.sqrt(3.0)
    Phi = np.zeros((_N_STATES, _N_STATES))
    G = np.zeros((_N_STATES, _N_STATES))
    P = np.zeros((_N_STATES, _N_STATES))
    C = np.zeros((6, _N_STATES))
    for i, tau, row in ((0, tu, 0), (7, tq, 3)):
        f, q, p = _lag_block(tau, dt)
        Phi[i, i], G[i, i], P[i, i] = f, math.sqrt(q), p
        C[row, i] = math.sqrt(2.0 * tau)
    for i0, tau, tg, row, rate_row, sign in ((1, tv, tr, 1, 5, 1.0), (4, tw, tq, 2, 4, -1.0)):
        c1, c2 = math.sqrt(tau) * s3, math.sqrt(tau) * (1.0 - s3)
        Ph, Qd, Pb = _gradient_block(tau, tg, c1, c2, dt)
        sl = slice(i0, i0 + 3)
        Phi[sl, sl], G[sl, sl], P[sl, sl] = Ph, _factor(Qd), Pb
        C[row, i0], C[row, i0 + 1] = c1, c2
        k = sign / (V * tg)
        C[rate_row, i0], C[rate_row, i0 + 1], C[rate_row, i0 + 2] = k * c1, k * c2, -k
    return Phi, G, P, C


class WindModel:
    """Steady wind (optionally sheared near the ground) plus seeded Dryden turbulence.

    Parameters
    ----------
    speed_mps : steady wind speed (>= 0) [m/s]; with shear, the speed at and above
        ``shear_top_m`` above ground.
    from_rad : direction the wind blows *from*, clockwise from north [rad].
    turbulence : one of ``TURBULENCE_LEVELS``.
    seed : int >= 0 or None (None: fresh OS entropy, remembered so ``reset()`` repeats it).
    dt : step [s] by which each ``sample()`` call advances the turbulence.
    wingspan_m : wing span b [m] for the rotational gust filters.
    ground_alt_m : ground altitude MSL [m]; height AGL = alt_m - ground_alt_m.
    shear : 'none' (default), 'log' (MIL-F-8785C 3.7.3 form ln(h/z0)) or 'power' ((h/h_top)^alpha).
    shear_top_m, shear_z0_m, shear_alpha : shear profile parameters (300 m, 0.0457 m = 0.15 ft,
        1/7).
    """

    def __init__(self, speed_mps=0.0, from_rad=0.0, turbulence='none', seed=0, dt=0.01,
                 wingspan_m=13.42, ground_alt_m=0.0, shear='none', shear_top_m=300.0,
                 shear_z0_m=0.15 * FT_TO_M, shear_alpha=1.0 / 7.0):
        self.speed_mps = _check_finite('speed_mps', speed_mps)
        if self.speed_mps < 0.0:
            raise ValueError(f'speed_mps must be >= 0, got {speed_mps!r}')
        self.from_rad = _check_finite('from_rad', from_rad)
        if not isinstance(turbulence, str) or turbulence not in TURBULENCE_LEVELS:
            raise ValueError(f'turbulence must be one of {TURBULENCE_LEVELS}, got {turbulence!r}')
        self.turbulence = turbulence
        self.dt = _check_finite('dt', dt)
        if self.dt <= 0.0:
            raise ValueError(f'dt must be > 0, got {dt!r}')
        self.wingspan_m = _check_finite('wingspan_m', wingspan_m)
        if self.wingspan_m <= 0.0:
            raise ValueError(f'wingspan_m must be > 0, got {wingspan_m!r}')
        self.ground_alt_m = _check_finite('ground_alt_m', ground_alt_m)
        if shear not in SHEAR_MODELS:
            raise ValueError(f'shear must be one of {SHEAR_MODELS}, got {shear!r}')
        self.shear = shear
        self.shear_top_m = _check_finite('shear_top_m', shear_top_m)
        self.shear_z0_m = _check_finite('shear_z0_m', shear_z0_m)
        self.shear_alpha = _check_finite('shear_alpha', shear_alpha)
        if self.shear_top_m <= 0.0:
            raise ValueError(f'shear_top_m must be > 0, got {shear_top_m!r}')
        if not 0.0 < self.shear_z0_m < self.shear_top_m:
            raise ValueError(f'shear_z0_m must be in (0, shear_top_m), got {shear_z0_m!r}')
        if self.shear_alpha < 0.0:
            raise ValueError(f'shear_alpha must be >= 0, got {shear_alpha!r}')
        self._seed = self._check_seed(seed)
        w = wind_ned_from(self.speed_mps, self.from_rad)
        w.flags.writeable = False
        self._wind_ned = w
        zero = np.zeros(3)
        zero.flags.writeable = False
        self._zero = zero
        self.reset(None)

    # ------------------------------------------------------------------ seeding / reset
    @staticmethod
    def _check_seed(seed):
        if seed is None:
            return int(np.random.SeedSequence().entropy)
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f'seed must be a non-negative integer or None, got {seed!r}')
        return int(seed)

    def reset(self, seed=None):
        """Restart the turbulence; ``seed=None`` re-uses the current seed (identical sequence)."""
        if seed is not None:
            self._seed = self._check_seed(seed)
        self._rng = np.random.default_rng(self._seed)
        self._x = None          # state; drawn from the stationary distribution on first sample
        self._V_c = -1.0        # airspeed / height of the current parameters
        self._h_c = -1.0e9
        self._disc_key = None   # (V, L_u, L_w) of the current discretisation
        self.n_discretizations = 0
        self._Vtol = 0.0
        self._htol = 0.0
        self._k = _BLOCK        # index into the noise block (forces a refill)
        self._N = None
        self._Wn = None
        self._t_last = None
        self._out = (self._wind_ned, self._zero, self._zero)

    @property
    def seed(self):
        return self._seed

    # ------------------------------------------------------------------ steady wind
    def steady_wind_ned(self, h_agl_m):
        """Mean wind [m/s] in NED at a height above ground (shear applied if enabled)."""
        if self.shear == 'none' or h_agl_m >= self.shear_top_m:
            return self._wind_ned
        return self._wind_ned * self._shear_factor(h_agl_m)

    def _shear_factor(self, h):
        if self.shear == 'log':
            if h <= self.shear_z0_m:
                return 0.0
            return math.log(h / self.shear_z0_m) / math.log(self.shear_top_m / self.shear_z0_m)
        if h <= 0.0:
            return 0.0
        return (h / self.shear_top_m) ** self.shear_alpha

    # ------------------------------------------------------------------ turbulence
    def _update_parameters(self, V, h_agl):
        """New intensities/scale lengths for (V, h); re-discretise only if V or L moved."""
        su, sv, sw, lu, lv, lw = turbulence_parameters(h_agl, self.turbulence)
        key = self._disc_key
        if (key is None or abs(V - key[0]) > _V_REL_TOL * key[0]
                or abs(lu - key[1]) > _L_REL_TOL * key[1]
                or abs(lw - key[2]) > _L_REL_TOL * key[2]):
            self._Phi, self._G, P, self._C0 = dryden_discrete(V, lu, lv, lw, self.wingspan_m,
                                                              self.dt)
            self._disc_key = (V, lu, lw)
            self.n_discretizations += 1
            Lp = [np.linalg.cholesky(P[sl, sl]) for sl in _BLOCKS]
            if self._x is None:      # start in the stationary distribution (no start-up transient)
                z = self._rng.standard_normal(_N_STATES)
                x0 = np.zeros(_N_STATES)
                for sl, L in zip(_BLOCKS, Lp):
                    x0[sl] = L @ z[sl]
                self._x = x0
            else:                    # keep the whitened state: x_new = L_new L_old^-1 x_old
                x = self._x.copy()
                for sl, L, L_old in zip(_BLOCKS, Lp, self._Lp):
                    x[sl] = L @ np.linalg.solve(L_old, x[sl])
                self._x = x
            self._Lp = Lp
            if self._N is not None:
                self._Wn = self._N @ self._G.T
        # sigma scaling only touches the output matrix; p_g and q_g scale with sigma_w,
        # r_g with sigma_v (the rate rows of C0 are per unit sigma of w_g and v_g)
        scale = np.array([su, sv, sw, sigma_p(sw, lw, self.wingspan_m), sw, sv])
        self._C = self._C0 * scale[:, None]
        self._V_c, self._h_c = V, h_agl
        self._Vtol = _V_REL_TOL * V
        self._htol = max(_H_ABS_TOL_M, _H_REL_TOL * abs(h_agl))

    def _refill(self):
        self._N = self._rng.standard_normal((_BLOCK, _N_STATES))
        self._Wn = self._N @ self._G.T
        self._k = 0

    def sample(self, t_s, alt_m, tas_mps):
        """Advance one step ``dt`` and return ``(wind_ned, gust_body, gust_rates)``.

        ``alt_m`` is altitude MSL [m], ``tas_mps`` true airspeed [m/s].  A repeated call with the
        same ``t_s`` returns the previous result without advancing.  The returned arrays must be
        treated as read-only.
        """
        if t_s is not None and t_s == self._t_last:
            return self._out
        if not (math.isfinite(alt_m)):
            raise ValueError(f'alt_m must be a finite number, got {alt_m!r}')
        if not (math.isfinite(tas_mps) and tas_mps >= 0.0):
            raise ValueError(f'tas_mps must be a finite number >= 0, got {tas_mps!r}')
        self._t_last = t_s
        h_agl = alt_m - self.ground_alt_m
        wind = self._wind_ned if self.shear == 'none' else self.steady_wind_ned(h_agl)
        if self.turbulence == 'none':
            self._out = (wind, self._zero, self._zero)
            return self._out
        V = tas_mps if tas_mps > V_MIN_MPS else V_MIN_MPS
        if abs(V - self._V_c) > self._Vtol or abs(h_agl - self._h_c) > self._htol:
            self._update_parameters(V, h_agl)
        k = self._k
        if k >= _BLOCK:
            self._refill()
            k = 0
        x = self._Phi @ self._x
        x += self._Wn[k]
        self._x = x
        self._k = k + 1
        y = self._C @ x
        self._out = (wind, y[:3], y[3:])
        return self._out
