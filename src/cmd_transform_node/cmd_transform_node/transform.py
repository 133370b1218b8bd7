"""Outer -> inner loop command transformation (paper Sect. 2.2, eqs. 4-10). ROS-free.

The outer loops (trajectory controller, auto-flight system) command normalized
specific forces in the kinematic frame K relative to unaccelerated flight
(eq. 3)::

    u_ol,nrm,K = [df_x,cmd,K / g,  f_y,cmd,K / g,  df_z,cmd,K / g]

This module turns them into the two commands of the inner loop: the roll-angle
command ``phi_cmd`` [rad] and the normal load-factor command
``nz_cmd = -f_z,cmd,B / g`` (1 in level flight).

Steps (all rotations from :mod:`autoflight_common.frames`):

* eq. (4): ``u_B' = T_B'O(psi, theta) (T_OK(chi_K, gamma_K) u_K - [0, 0, 1])``
  (rotate to NED, add gravity, rotate into the heading/pitch frame B').
* eq. (5)-(7): no lateral specific force in the body frame (coordinated flight)
  gives ``0 = f_y,B' cos(phi_cmd) + f_z,B' sin(phi_cmd)``.  Eq. (7) prints
  ``phi_cmd = atan(-f_y,B' / f_z,B')``; we use the two-argument form
  ``atan2(f_y,B', -f_z,B')``, which is the same angle while f_z,B' < 0 (normal,
  positive-g flight) and keeps the sign of the lateral demand continuous when
  f_z,B' changes sign.  A demand with f_z,B' >= 0 (zero or negative g) would need
  an inverted aircraft; the bank limit ``bank_max_rad`` (< 90 deg) prevents that.
* eqs. (8)-(10): the load-factor command uses the *measured* roll angle
  ``phi_curr`` (the lateral axis is slower than the normal acceleration):
  ``f_z,cmd,B / g = f_z,cmd,B' / (g cos(phi_curr))`` with ``cos(phi_curr)``
  guarded from below by ``cos_phi_min``.

NaN command components mean "not controlled" (PX4 convention):

* NaN ``df_x`` -> 0 (no longitudinal acceleration demand),
* NaN ``f_y``  -> wings level (phi_cmd = 0), the f_y term is taken as 0 in eq. (4),
* NaN ``df_z`` -> 0 (unaccelerated flight, i.e. 1 g in the vertical).

Non-finite attitude or flight-path inputs raise ``ValueError``.
"""
from dataclasses import dataclass, asdict
import math

import numpy as np

from autoflight_common import frames
from autoflight_common.params import dataclass_from


@dataclass
class CommandTransformConfig:
    """Limits of the command transformation (ROS parameters of cmd_transform_node)."""
    bank_max_rad: float = math.radians(35.0)
    nz_min: float = 0.0
    nz_max: float = 2.5
    cos_phi_min: float = math.cos(math.radians(75.0))

    def validate(self):
        if not (math.isfinite(self.bank_max_rad) and 0.0 < self.bank_max_rad < 0.5 * math.pi):
            raise ValueError(f'bank_max_rad must be in (0, pi/2), got {self.bank_max_rad}')
        if not (math.isfinite(self.nz_min) and math.isfinite(self.nz_max)
                and self.nz_min < self.nz_max):
            raise ValueError(f'need finite nz_min < nz_max, got {self.nz_min}, {self.nz_max}')
        if not (math.isfinite(self.cos_phi_min) and 0.0 < self.cos_phi_min <= 1.0):
            raise ValueError(f'cos_phi_min must be in (0, 1], got {self.cos_phi_min}')
        return self

    @classmethod
    def from_mapping(cls, m):
        """Build from a dict (unknown keys raise ValueError, missing keys take defaults)."""
        return dataclass_from(cls, m, 'limits').validate()

    def to_dict(self):
        return asdict(self)


@dataclass
class TransformResult:
    """Output and intermediate values of :func:`transform` (for logging and tests)."""
    phi_cmd_rad: float          # limited roll-angle command
    nz_cmd: float               # limited normal load-factor command
    phi_cmd_raw_rad: float      # eq. (7) before the bank limit
    nz_cmd_raw: float           # eq. (10) before the load-factor limits
    u_Bprime: np.ndarray        # eq. (4): [f_x, f_y, f_z]_B' / g, gravity included
    phi_limited: bool
    nz_limited: bool


_FY_ZERO = 1e-9   # |f_y,B'/g| below this counts as no lateral demand


_INF = (math.inf, -math.inf)


def _components(u):
    """The three components of u_ol_nrm_K as Python floats (ValueError unless exactly 3)."""
    if isinstance(u, np.ndarray):
        v = u.astype(float, copy=False).reshape(-1).tolist()
    elif isinstance(u, (tuple, list)) and len(u) == 3:
        try:
            v = [float(c) for c in u]
        except TypeError:
            v = np.asarray(u, dtype=float).reshape(-1).tolist()
    else:
        v = np.asarray(u, dtype=float).reshape(-1).tolist()
    if len(v) != 3:
        raise ValueError(f'u_ol_nrm_K must have 3 components, got shape ({len(v)},)')
    return v


def transform(u_ol_nrm_K, gamma_K, chi_K, psi, theta, phi_curr, config=None):
    """Eqs. (4)-(10). Returns a :class:`TransformResult`.

    u_ol_nrm_K  [df_x/g, f_y/g, df_z/g] in K relative to unaccelerated flight (NaN = free)
    gamma_K, chi_K  kinematic flight-path and course angles [rad]
    psi, theta      heading and pitch angle [rad]
    phi_curr        measured roll angle [rad] (Phi_curr of eqs. 8-10)
    """
    cfg = config if config is not None else CommandTransformConfig()
    gamma_K, chi_K, psi, theta, phi_curr = (float(gamma_K), float(chi_K), float(psi),
                                            float(theta), float(phi_curr))
    if not math.isfinite(gamma_K + chi_K + psi + theta + phi_curr):
        for name, v in (('gamma_K', gamma_K), ('chi_K', chi_K), ('psi', psi), ('theta', theta),
                        ('phi_curr', phi_curr)):
            if not math.isfinite(v):
                raise ValueError(f'command transformation: non-finite {name} = {v}')
    u = _components(u_ol_nrm_K)
    u0, u1, u2 = u
    if u0 in _INF or u1 in _INF or u2 in _INF:
        raise ValueError(f'command transformation: infinite curvature command {list(u)}')
    fy_free = u1 != u1                          # NaN f_y: no lateral demand
    u_K = (0.0 if u0 != u0 else u0, 0.0 if fy_free else u1, 0.0 if u2 != u2 else u2)

    # eq. (4): K -> O, add gravity (normalized: -[0,0,1]_O), O -> B'
    uOx, uOy, uOz = frames.mat_T_vec(frames.T_KO_f(chi_K, gamma_K), u_K)     # T_OK = T_KO^T
    u_Bp = frames.mat_vec(frames.T_BprimeO_f(psi, theta), (uOx, uOy, uOz - 1.0))
    fy_Bp, fz_Bp = u_Bp[1], u_Bp[2]

    # eqs. (6)-(7), two-argument form
    if fy_free or abs(fy_Bp) < _FY_ZERO:
        # no lateral demand: wings level (also keeps round-off from choosing a side
        # of the inverted solution when f_z,B' >= 0)
        phi_raw = 0.0
    else:
        phi_raw = math.atan2(fy_Bp, -fz_Bp)
    bmax = cfg.bank_max_rad
    phi_cmd = min(max(phi_raw, -bmax), bmax)

    # eqs. (8)-(10) with the measured roll angle and a guarded cosine
    c = max(math.cos(phi_curr), cfg.cos_phi_min)
    fz_B = fz_Bp / c
    nz_raw = -fz_B
    nz_cmd = min(max(nz_raw, cfg.nz_min), cfg.nz_max)
    return TransformResult(phi_cmd, nz_cmd, phi_raw, nz_raw, np.array(u_Bp),
                           phi_cmd != phi_raw, nz_cmd != nz_raw)


class CommandTransform:
    """Stateful wrapper holding the configuration and the last result.

    ``config`` is a :class:`CommandTransformConfig`, a dict of its fields, or None.
    """

    def __init__(self, config=None):
        if config is None:
            config = CommandTransformConfig()
        elif not isinstance(config, CommandTransformConfig):
            config = CommandTransformConfig.from_mapping(dict(config))
        self.config = config.validate()
        self.last = None

    def step(self, u_ol_nrm_K, gamma_K, chi_K, psi, theta, phi_curr):
        """Return (phi_cmd_rad, nz_cmd); the full :class:`TransformResult` is in ``self.last``."""
        self.last = transform(u_ol_nrm_K, gamma_K, chi_K, psi, theta, phi_curr, self.config)
        return self.last.phi_cmd_rad, self.last.nz_cmd
