"""Inner-loop runtime control law (paper Sect. 2.3, eqs. 11-15). ROS-free.

Longitudinal (normal load-factor command system, PI with pitch-rate feedback)::

    de = de_trim(V) + n_u (nz_cmd - cos T) - k_nz dnz - k_q dq - k_i int(nz - nz_cmd) dt

Lateral (roll-angle command system, MIMO)::

    [da, dr] = [da_trim, dr_trim](V) + bias - K_y [ny, dp, dr, phi] + F phi_cmd

with the treated (turn-compensated) feedback signals, T = Theta, P = Phi,
psi_dot = g tan(P) / V_TAS::

    dnz     = nz - cos T / cos P                       (eq. 11, nz = -f_z,B/g)
    dnz_cmd = nz_cmd - cos T / cos P                   (eq. 15)
    dp      = p + psi_dot sin T                        (kinematically consistent eq. 12)
    dq      = q - psi_dot sin P cos T                  (eq. 13)
    dr      = r - psi_dot cos P cos T                  (eq. 14)

All gains are linearly interpolated over calibrated airspeed (clamped outside the
table).  The elevator integrator stops integrating while the elevator is
saturated in the direction the integrator would drive it (conditional integration).
See docs/inner_loop.md for the design and for the deviation from the printed eq. (12).
"""
from bisect import bisect_right
from dataclasses import dataclass
import math

import numpy as np

from autoflight_common.state import ActuatorCommand
from autoflight_common.units import G0, KT_TO_MPS

LON_KEYS = ('elevator_trim', 'k_nz', 'k_q', 'k_i', 'n_u')
LAT_TRIM_KEYS = ('aileron_trim', 'rudder_trim')
LAT_GAIN_KEYS = ('k_a_ny', 'k_a_p', 'k_a_r', 'k_a_phi',
                 'k_r_ny', 'k_r_p', 'k_r_r', 'k_r_phi',
                 'f_a_phi', 'f_r_phi')
TABLE_KEYS = LON_KEYS + LAT_TRIM_KEYS + LAT_GAIN_KEYS
META_KEYS = ('design_alt_m', 'design_mass_kg')


@dataclass
class Gains:
    """Gains at one airspeed (see the module docstring for the law)."""
    elevator_trim: float
    k_nz: float
    k_q: float
    k_i: float
    n_u: float
    aileron_trim: float
    rudder_trim: float
    K_lat: np.ndarray   # 2x4 on [ny, dp, dr, phi], rows aileron, rudder
    F_lat: np.ndarray   # 2


class GainSchedule:
    """Gains tabulated over calibrated airspeed ``cas_kt`` (strictly increasing).

    ``from_dict`` / ``to_dict`` use plain lists of floats, one list per key
    (``cas_kt`` plus :data:`TABLE_KEYS`), i.e. the ROS parameters ``schedule.<key>``.
    """

    def __init__(self, cas_kt, table, meta=None):
        self.cas_kt = np.asarray(cas_kt, dtype=float)
        self.table = {k: np.asarray(table[k], dtype=float) for k in TABLE_KEYS}
        self.meta = dict(meta or {})
        self._cas_mps = self.cas_kt * KT_TO_MPS
        # the interpolation precomputed in floats: breakpoints, and per breakpoint the value
        # and the slope to the next one of every key (in TABLE_KEYS order)
        self._x = self._cas_mps.tolist()
        cols = [self.table[k].tolist() for k in TABLE_KEYS]
        x = self._x
        self._rows = [tuple(c[j] for c in cols) for j in range(len(x))]
        self._slopes = [tuple((c[j + 1] - c[j]) / (x[j + 1] - x[j]) for c in cols)
                        for j in range(len(x) - 1)]
        self._finite = all(math.isfinite(g) for r in self._rows + self._slopes for g in r)

    @classmethod
    def from_dict(cls, d):
        if not isinstance(d, dict):
            raise ValueError(f'gain schedule must be a mapping, got {type(d).__name__}')
        if 'cas_kt' not in d:
            raise ValueError("gain schedule: missing key 'cas_kt'")
        cas = _float_list(d['cas_kt'], 'cas_kt')
        if len(cas) < 1:
            raise ValueError("gain schedule: 'cas_kt' is empty")
        if any(b <= a for a, b in zip(cas, cas[1:])):
            raise ValueError(f"gain schedule: 'cas_kt' must be strictly increasing, got {cas}")
        if cas[0] <= 0.0:
            raise ValueError(f"gain schedule: 'cas_kt' must be positive, got {cas}")
        table = {}
        for k in TABLE_KEYS:
            if k not in d:
                raise ValueError(f'gain schedule: missing key {k!r}')
            v = _float_list(d[k], k)
            if len(v) != len(cas):
                raise ValueError(f'gain schedule: {k!r} has {len(v)} entries, '
                                 f"'cas_kt' has {len(cas)}")
            table[k] = v
        unknown = set(d) - set(TABLE_KEYS) - {'cas_kt'} - set(META_KEYS)
        if unknown:
            raise ValueError(f'gain schedule: unknown key(s) {sorted(unknown)}')
        if any(x == 0.0 for x in table['k_i']):
            raise ValueError("gain schedule: 'k_i' must be non-zero")
        meta = {}
        for k in META_KEYS:
            if k in d:
                meta[k] = _float(d[k], k)
        return cls(cas, table, meta)

    def to_dict(self):
        d = {'cas_kt': [float(x) for x in self.cas_kt]}
        for k in TABLE_KEYS:
            d[k] = [float(x) for x in self.table[k]]
        for k in META_KEYS:
            if k in self.meta:
                d[k] = float(self.meta[k])
        return d

    def __len__(self):
        return len(self.cas_kt)

    def values_at(self, cas_mps):
        """The gains at calibrated airspeed [m/s] as a tuple of floats in :data:`TABLE_KEYS`
        order: linear interpolation, clamped outside the table (``numpy.interp``'s arithmetic:
        ``slope (v - x_j) + y_j`` on the interval ``x_j <= v < x_j+1``, ``y_j`` at a
        breakpoint)."""
        v = float(cas_mps)
        if not math.isfinite(v):
            raise ValueError(f'gain schedule: non-finite airspeed {cas_mps}')
        x = self._x
        j = bisect_right(x, v) - 1
        if j < 0:
            return self._rows[0]
        if j >= len(x) - 1 or x[j] == v:
            return self._rows[j]
        if not self._finite:          # non-finite table entries: numpy.interp's NaN rules
            return tuple(float(np.interp(v, self._cas_mps, self.table[k])) for k in TABLE_KEYS)
        d = v - x[j]
        return tuple([k * d + y for k, y in zip(self._slopes[j], self._rows[j])])

    def at(self, cas_mps):
        """Gains at calibrated airspeed [m/s], linear interpolation, clamped."""
        g = dict(zip(TABLE_KEYS, self.values_at(cas_mps)))
        K = np.array([[g['k_a_ny'], g['k_a_p'], g['k_a_r'], g['k_a_phi']],
                      [g['k_r_ny'], g['k_r_p'], g['k_r_r'], g['k_r_phi']]])
        F = np.array([g['f_a_phi'], g['f_r_phi']])
        return Gains(g['elevator_trim'], g['k_nz'], g['k_q'], g['k_i'], g['n_u'],
                     g['aileron_trim'], g['rudder_trim'], K, F)


def _float(v, key):
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ValueError(f'gain schedule: {key!r} must be a number, got {v!r}') from None
    if not math.isfinite(x):
        raise ValueError(f'gain schedule: {key!r} must be finite, got {x}')
    return x


def _float_list(v, key):
    if isinstance(v, (str, bytes)) or not hasattr(v, '__iter__'):
        raise ValueError(f'gain schedule: {key!r} must be a list of numbers, got {v!r}')
    return [_float(x, key) for x in v]


@dataclass
class InnerLoopLimits:
    """Surface deflection limits [rad] (symmetric for aileron and rudder)."""
    elevator_min: float = math.radians(-20.0)
    elevator_max: float = math.radians(15.0)
    aileron_max: float = math.radians(20.0)
    rudder_max: float = math.radians(25.0)
    throttle_min: float = 0.0
    throttle_max: float = 1.0

    def validate(self):
        for name in ('elevator_min', 'elevator_max', 'aileron_max', 'rudder_max',
                     'throttle_min', 'throttle_max'):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f'inner-loop limit {name} must be finite')
        if not self.elevator_min < self.elevator_max:
            raise ValueError('inner-loop limits: need elevator_min < elevator_max')
        if not (self.aileron_max > 0 and self.rudder_max > 0):
            raise ValueError('inner-loop limits: aileron_max and rudder_max must be positive')
        if not self.throttle_min < self.throttle_max:
            raise ValueError('inner-loop limits: need throttle_min < throttle_max')
        return self

    @classmethod
    def from_aircraft(cls, params):
        """Surface limits of the plant (``AircraftParams.surface_limits_rad()``)."""
        (elo, ehi), (_, ahi), (_, rhi) = params.surface_limits_rad()
        return cls(elevator_min=float(elo), elevator_max=float(ehi), aileron_max=float(ahi),
                   rudder_max=float(rhi)).validate()


# signal guards
_V_MIN = 15.0                       # [m/s] below this the turn compensation uses 15 m/s
_PHI_COMP_MAX = math.radians(70.0)  # |Phi| used in tan/cos of the compensation
_COS_MIN = math.cos(_PHI_COMP_MAX)


#: the treated signals in the order :func:`_signals` returns them
SIGNAL_KEYS = ('nz', 'ny', 'phi', 'theta', 'nz_offset', 'dnz', 'dp', 'dq', 'dr', 'psi_dot')


def _floats(v):
    return v.tolist() if isinstance(v, np.ndarray) else [float(c) for c in v]


def _signals(state, air):
    """:func:`treated_signals` as a tuple of floats in :data:`SIGNAL_KEYS` order."""
    theta, phi = float(state.theta), float(state.phi)
    p, q, r = _floats(state.omega_b)[:3]
    V = float(air.tas_mps)
    V = _V_MIN if _V_MIN > V else V                               # max(V, _V_MIN)
    phc = -_PHI_COMP_MAX if -_PHI_COMP_MAX > phi else phi         # min(max(phi, -M), M)
    phc = _PHI_COMP_MAX if _PHI_COMP_MAX < phc else phc
    psi_dot = G0 * math.tan(phc) / V
    sT, cT = math.sin(theta), math.cos(theta)
    sP, cP = math.sin(phc), math.cos(phc)
    cP = _COS_MIN if _COS_MIN > cP else cP
    f_b = _floats(state.f_b)
    nz = -f_b[2] / G0
    ny = f_b[1] / G0
    off = cT / cP
    return (nz, ny, phi, theta, off, nz - off, p + psi_dot * sT, q - psi_dot * sP * cT,
            r - psi_dot * cP * cT, psi_dot)


def treated_signals(state, air):
    """Turn-compensated feedback signals (eqs. 11-14, kinematically consistent eq. 12).

    Returns dict with dnz_offset (= cos T / cos P), dnz, dp, dq, dr, ny, nz, phi, theta.
    """
    return dict(zip(SIGNAL_KEYS, _signals(state, air)))


def _lon_unsat(g, s, x_int, nz_cmd):
    """Elevator before its limits (eq. 15 law): gains ``g`` (GainSchedule.values_at), signals
    ``s`` (_signals), the integrator state ``x_int``."""
    ff = g[0] + g[4] * (nz_cmd - math.cos(s[3]))                # de_trim + n_u (nz_cmd - cos T)
    return ff - g[1] * s[5] - g[2] * s[7] - g[3] * x_int         # - k_nz dnz - k_q dq - k_i x


def _lat_unbiased(g, s, phi_cmd):
    """(aileron, rudder) = trims - K_y [ny, dp, dr, phi] + F phi_cmd, before the bias."""
    ny, dp, dr, phi = s[1], s[6], s[8], s[2]
    return (g[5] - (g[7] * ny + g[8] * dp + g[9] * dr + g[10] * phi) + g[15] * phi_cmd,
            g[6] - (g[11] * ny + g[12] * dp + g[13] * dr + g[14] * phi) + g[16] * phi_cmd)


class InnerLoop:
    """Gain-scheduled inner loop: (phi_cmd, nz_cmd) -> surface commands.

    ``limits`` is an :class:`InnerLoopLimits` (default limits if None).
    ``bumpless_tau_s``: time constant with which the lateral reset bias fades.
    """

    def __init__(self, schedule, dt=0.01, limits=None, bumpless_tau_s=2.0):
        if not isinstance(schedule, GainSchedule):
            schedule = GainSchedule.from_dict(schedule)
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f'inner loop: dt must be positive, got {dt}')
        self.schedule = schedule
        self.dt = float(dt)
        self.limits = (limits or InnerLoopLimits()).validate()
        self._bias_decay = math.exp(-self.dt / bumpless_tau_s) if bumpless_tau_s > 0 else 0.0
        self.x_int = 0.0
        self._bias = (0.0, 0.0)
        self.elevator_saturated = False
        self.last = {}
        self._initialized = False

    @property
    def lat_bias(self):
        """The lateral reset bias (aileron, rudder) [rad] that fades with bumpless_tau_s."""
        return np.array(self._bias)

    @lat_bias.setter
    def lat_bias(self, v):
        self._bias = tuple(_floats(v)[:2])

    @staticmethod
    def _check(phi_cmd, nz_cmd, throttle_cmd):
        for name, v in (('phi_cmd', phi_cmd), ('nz_cmd', nz_cmd), ('throttle_cmd', throttle_cmd)):
            if not math.isfinite(float(v)):
                raise ValueError(f'inner loop: non-finite {name} = {v}')

    # -- API ---------------------------------------------------------------
    def reset(self, trim_command, state, air, phi_cmd=None, nz_cmd=None):
        """Bumpless start: the first output equals ``trim_command`` (surfaces) for the
        given state.  The elevator integrator is preset; the lateral difference is a
        bias that fades with ``bumpless_tau_s``.  Commands default to the state's
        roll angle and measured load factor."""
        g = self.schedule.values_at(air.cas_mps)
        s = _signals(state, air)
        phi_cmd = s[2] if phi_cmd is None else float(phi_cmd)
        nz_cmd = s[0] if nz_cmd is None else float(nz_cmd)
        de0 = _lon_unsat(g, s, 0.0, nz_cmd)
        self.x_int = (de0 - float(trim_command.elevator)) / g[3]
        a0, r0 = _lat_unbiased(g, s, phi_cmd)
        self._bias = (float(trim_command.aileron) - a0, float(trim_command.rudder) - r0)
        self.elevator_saturated = False
        self._initialized = True

    def step(self, phi_cmd_rad, nz_cmd, state, air, throttle_cmd):
        """One control step; returns the :class:`ActuatorCommand` (throttle to both levers)."""
        phi_cmd, nz_cmd, throttle_cmd = float(phi_cmd_rad), float(nz_cmd), float(throttle_cmd)
        if not (math.isfinite(phi_cmd) and math.isfinite(nz_cmd) and math.isfinite(throttle_cmd)):
            self._check(phi_cmd, nz_cmd, throttle_cmd)
        lim = self.limits
        cas = float(air.cas_mps)
        g = self.schedule.values_at(cas)
        s = _signals(state, air)
        # longitudinal
        de_u = _lon_unsat(g, s, self.x_int, nz_cmd)
        de = min(max(de_u, lim.elevator_min), lim.elevator_max)
        err = s[0] - nz_cmd
        push = -g[3] * err         # sign of the change of de the integrator would make
        sat_hi = de_u >= lim.elevator_max and push > 0.0
        sat_lo = de_u <= lim.elevator_min and push < 0.0
        self.elevator_saturated = de != de_u
        if not (sat_hi or sat_lo):
            self.x_int += err * self.dt
        # lateral
        a_u, r_u = _lat_unbiased(g, s, phi_cmd)
        ba, br = self._bias
        a_u += ba
        r_u += br
        k = self._bias_decay
        self._bias = (ba * k, br * k)
        da = min(max(a_u, -lim.aileron_max), lim.aileron_max)
        dr = min(max(r_u, -lim.rudder_max), lim.rudder_max)
        th = min(max(throttle_cmd, lim.throttle_min), lim.throttle_max)
        last = dict(zip(SIGNAL_KEYS, s))
        last.update(elevator_unsat=de_u, aileron_unsat=a_u, rudder_unsat=r_u, x_int=self.x_int,
                    nz_err=err, cas_mps=cas)
        self.last = last
        return ActuatorCommand(elevator=de, aileron=da, rudder=dr,
                               throttle_left=th, throttle_right=th)
