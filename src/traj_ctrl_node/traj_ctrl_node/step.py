"""The trajectory controller's per-step logic, ROS-free: shared by traj_ctrl_node and the
headless loop.

``TrajCtrlStep(params)`` builds the controller variant from the node's nested parameters;
``step(stamp_ns, state, air, wind_ned, traj, traj_extra)`` returns u_ol,nrm,K (eq. 3): the
measured Delta f_x,K (eq. 26), the baselines' extra inputs (wind, TAS, footpoint speed), and
wings level / level flight when the input is rejected.  ``on_msgs(stamp_ns, msgs)`` is the
lockstep step on the serialized inputs (registry.NODES).
"""
import dataclasses
import math

from autoflight_common import codec, frames
from autoflight_common.params import ConfigError
from autoflight_common.registry import CONTROLLER_VARIANTS
from autoflight_common.units import DEG_TO_RAD, G0

from .ndi import ControllerConfig, TrajectoryController

VARIANTS = CONTROLLER_VARIANTS
NAN = float('nan')


def _ignore(msg):
    pass


def make_controller(variant, cfg):
    if variant not in VARIANTS:
        raise ConfigError(f'parameter variant must be one of {VARIANTS}, got {variant!r}')
    cfg = dict(cfg or {})
    if variant in ('l1', 'npfg'):
        from . import baselines
        return baselines.make_controller(variant, **cfg)
    known = {f.name for f in dataclasses.fields(ControllerConfig)}
    bad = set(cfg) - known
    if bad:
        raise ConfigError(f'unknown controller parameter(s) {sorted(bad)} for variant {variant}')
    return TrajectoryController(ControllerConfig(variant=variant, **cfg))


class TrajCtrlStep:
    def __init__(self, params, log_error=None, log_info=None):
        self.log_error = log_error or _ignore
        self._t_prev = None
        self._suspended = False
        self.rejected = 0
        self._core_key = None        # (variant, its settings) the running core was made with
        self.configure(params)

    def configure(self, params):
        variant = str(params.get('variant', 'ndi'))
        try:
            cfg = params.get(variant, {}) if isinstance(params.get(variant), dict) else {}
            if self._core_key == (variant, cfg):
                core = self.core     # same controller settings: keep its state (filters, integrators)
            else:
                core = make_controller(variant, cfg)
            gamma_min = float(params.get('gamma_min_deg', -10.0)) * DEG_TO_RAD
            gamma_max = float(params.get('gamma_max_deg', 10.0)) * DEG_TO_RAD
            if not gamma_min < gamma_max:
                raise ValueError('need gamma_min_deg < gamma_max_deg')
        except (TypeError, ValueError) as e:
            raise ConfigError(str(e)) from None
        self.core, self.variant, self.gamma_min, self.gamma_max = core, variant, gamma_min, gamma_max
        self._core_key = (variant, dict(cfg))

    @property
    def needs_air(self):
        """The variant uses air data and the footpoint speed (the baselines)."""
        return self.variant in ('l1', 'npfg')

    def step(self, stamp_ns, s, air, wind_ned, traj, traj_extra, gamma_limits=None):
        """u_ol,nrm,K as a 3-tuple. ``traj`` may be an exception (an unreadable trajectory
        message): the step is then rejected like an invalid input.  ``gamma_limits`` (the
        auto-flight node's energy protection, (gamma_min, gamma_max) [rad]) narrow the
        configured permissible flight-path angles.  A trajectory the mode suspends
        (``traj_extra['active']`` false) is not flown: NaN (not controlled), state reset."""
        if traj_extra is not None and not traj_extra.get('active', True):
            if not self._suspended:
                self.core.reset()
                self._suspended = True
            self._t_prev = None
            return (NAN, NAN, NAN)
        self._suspended = False
        g_lo, g_hi = self.gamma_min, self.gamma_max
        if gamma_limits is not None and all(math.isfinite(g) for g in gamma_limits) \
                and gamma_limits[0] <= gamma_limits[1]:
            g_lo = min(max(g_lo, gamma_limits[0]), g_hi)
            g_hi = max(min(g_hi, gamma_limits[1]), g_lo)
        V_K, chi_K, gamma_K = frames.kinematic_angles(s.vel_ned)
        f_K = frames.T_KO(chi_K, gamma_K) @ (frames.T_BO_from_quat(s.quat).T @ s.f_b)
        df_x_K = float(f_K[0]) - G0 * math.sin(gamma_K)          # eq. (26)
        t = stamp_ns * 1e-9
        dt = 0.0 if self._t_prev is None else t - self._t_prev
        self._t_prev = t
        try:
            if isinstance(traj, Exception):
                raise traj
            kw = {}
            if getattr(getattr(self.core, 'cfg', None), 'dob_y_tau_s', 0.0) > 0.0:
                kw['f_y_K'] = float(f_K[1])
            if self.needs_air:
                fs = traj_extra['footpoint_speed_mps']
                kw = dict(wind_ned=wind_ned, tas_mps=air.tas_mps,
                          footpoint_speed=fs if math.isfinite(fs) else None)
            u = self.core.step(traj, V_K, chi_K, gamma_K, df_x_K, dt,
                               gamma_min=g_lo, gamma_max=g_hi, **kw)
        except ValueError as e:
            self.rejected += 1
            if self.rejected == 1 or self.rejected % 100 == 0:
                self.log_error(f'{e}; commanding wings level, level flight '
                               f'({self.rejected} steps rejected)')
            u = (NAN, NAN, 0.0)     # NaN f_y: wings level (cmd transform)
        return u

    def on_msgs(self, stamp_ns, m):
        """One stamp from the serialized inputs: [('u', /traj_ctrl/u_ol_nrm_K bytes)]; an
        unreadable trajectory is rejected like an invalid one."""
        s = codec.cdr_to_state(m['odom'], m['imu'])
        air = wind = None
        try:
            traj, extra = codec.cdr_to_trajectory(m['traj'])
            if self.needs_air:
                air, wind = codec.cdr_to_air_data(m['air'])
        except ValueError as e:
            traj, extra = e, None
        gl = tuple(codec.cdr_to_vector3(m['gl'])[:2]) if 'gl' in m else None
        u = self.step(stamp_ns, s, air, wind, traj, extra, gl)
        return [('u', codec.vector3_to_cdr(stamp_ns, codec.KINEMATIC_FRAME, u))]
