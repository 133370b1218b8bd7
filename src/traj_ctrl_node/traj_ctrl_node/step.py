"""The trajectory controller's per-step logic, ROS-free: shared by traj_ctrl_node and the
headless loop.

``TrajCtrlStep(params)`` builds the controller variant from the node's nested parameters;
``step(stamp_ns, state, air, wind_ned, traj, traj_extra)`` returns u_ol,nrm,K (eq. 3): the
measured Delta f_x,K (eq. 26), the baselines' extra inputs (wind, TAS, footpoint speed), and
wings level / level flight when the input is rejected.  ``on_msgs(stamp_ns, msgs)`` is the
lockstep step on the serialized inputs (registry.NODES).  ``SCHEMA`` declares the node's
parameters (autoflight_common.schema): each variant's gains are the section of its name.
"""
import dataclasses
import math

from autoflight_common import codec, frames
from autoflight_common.params import ConfigError, unknown_names
from autoflight_common.registry import CONTROLLER_VARIANTS
from autoflight_common.schema import LOCKSTEP, STATE, Param, Schema, from_dataclass, modes_param
from autoflight_common.units import DEG_TO_RAD, G0

from . import baselines
from .ndi import VARIANTS as NDI_VARIANTS, ControllerConfig, TrajectoryController

VARIANTS = CONTROLLER_VARIANTS
NAN = float('nan')

#: the fields of ``ndi.ControllerConfig`` as parameters: (unit, description, Param arguments)
CONTROLLER_FIELDS = {
    'variant': ('', 'the NDI variant: ndi (u = G^-1 (v - f)), pd (u = G^-1 v), ndi_i (ndi with '
                'integral action)', {'choices': NDI_VARIANTS}),
    'omega_y': ('rad/s', 'lateral pseudo-control bandwidth: k_p = -omega^2, k_d = -2 omega '
                '(eq. 51)', {'min': 0.0}),
    'omega_z': ('rad/s', 'vertical pseudo-control bandwidth: k_p = -omega^2, k_d = -2 omega '
                '(eq. 51)', {'min': 0.0}),
    'dchi_max_deg': ('deg', 'limit of |dchi| used inside G and f (60 deg: det gain <= 2 at '
                     'gamma = 0)', {'min': 0.0, 'max': 90.0}),
    'bank_max_deg': ('deg', 'bound on the kinematic bank angle atan2(f_y, g n_z,K) of the '
                     'command', {'min': 0.0, 'max': 90.0}),
    'nz_min': ('', 'lower bound of the vertical load factor n_z,K of the command', {'min': 0.0}),
    'nz_max': ('', 'upper bound of n_z,K and of the total load factor of the command',
               {'min': 0.0}),
    'ki_y': ('1/s^3', 'lateral integral gain (ndi_i), <= 0 like k_p, k_d; absent: '
             '-KI_FACTOR omega_y^3', {'max': 0.0}),
    'ki_z': ('1/s^3', 'vertical integral gain (ndi_i), <= 0 like k_p, k_d; absent: '
             '-KI_FACTOR omega_z^3', {'max': 0.0}),
    'integrator_limit_m': ('m', 'the integral may shift the PD equilibrium by at most this '
                           '(ndi_i)', {'min': 0.0}),
    'integrator_reset_m': ('m', 'the integrator of an axis is reset and held while |d| exceeds '
                           'this (ndi_i)', {'min': 0.0}),
    'reset_on_segment': ('', 'reset the integrators when the trajectory segment changes (ndi_i)',
                         {}),
    'k_gamma': ('1/s', 'gain of the flight-path-angle soft limit (rate towards the limit <= '
                'k_gamma * margin)', {'min': 0.0}),
    'det_min': ('', 'floor on det G (sign kept), a last guard', {'min': 0.0}),
    'use_angular_accel': ('', 'use chi_T_ddot in f (the paper does not)', {}),
    'lead_y_s': ('s', 'lead of the lateral curvature feedforward: inner-loop lag compensation '
                 '(0: the paper\'s NDI)', {'min': 0.0, 'max': 5.0}),
    'lead_z_s': ('s', 'lead of the vertical curvature feedforward: inner-loop lag compensation '
                 '(0: the paper\'s NDI)', {'min': 0.0, 'max': 5.0}),
    'dob_y_tau_s': ('s', 'time constant of the lateral disturbance observer\'s Q(s) '
                    '(docs/ndi.md 5b; 0: off)', {'min': 0.0, 'max': 10.0}),
    'dob_y_model_s': ('s', '(tau_1, tau_2) of the inner loop\'s designed lateral response '
                      'M(s) = 1/((tau_1 s + 1)(tau_2 s + 1)) used by the observer',
                      {'min': 0.0, 'max': 5.0, 'length': 2}),
    'g': ('m/s^2', 'gravity used for normalisation and the limits', {'min': 0.0}),
}


def controller_params(prefix, skip=('variant',)):
    """The parameters ``prefix.<field>`` of an ``ndi.ControllerConfig`` (its defaults), but
    the fields ``skip``."""
    return [p for p in from_dataclass(
                prefix, ControllerConfig,
                units={k: v[0] for k, v in CONTROLLER_FIELDS.items()},
                descriptions={k: v[1] for k, v in CONTROLLER_FIELDS.items()},
                **{k: v[2] for k, v in CONTROLLER_FIELDS.items()})
            if p.name.rpartition('.')[2] not in skip]


#: the fields of the baselines' lateral laws (baselines.L1Config, NPFGConfig)
_LAT_FIELDS = {
    'l1': {
        'period_s': ('s', '[NAVL1_PERIOD] undamped natural period of the linearised tracking '
                     'loop', {'min': 0.0}),
        'damping': ('', '[NAVL1_DAMPING] damping ratio zeta (L1 = zeta T V_g / pi)',
                    {'min': 0.0}),
        'xtrack_i_gain': ('1/s', '[NAVL1_XTRACK_I] cross-track integrator gain of the straight '
                          'law (0: off)', {'min': 0.0}),
        'xtrack_i_max': ('rad', 'clamp of the cross-track integrator', {'min': 0.0}),
        'capture_sin_max': ('', 'limit of sin(Nu1), the capture angle (0.7071: 45 deg)',
                            {'min': 0.0, 'max': 1.0}),
        'kappa_straight': ('1/m', 'a path curvature |kappa| below this is flown with the '
                           'straight (waypoint) law', {'min': 0.0}),
    },
    'npfg': {
        'period_s': ('s', '[NPFG_PERIOD] nominal period', {'min': 0.0}),
        'damping': ('', '[NPFG_DAMPING] damping ratio', {'min': 0.0}),
        'roll_time_constant_s': ('s', '[NPFG_ROLL_TC] the inner loop\'s roll time constant of '
                                 'the period lower bound (0: no bound)', {'min': 0.0}),
        'period_lb': ('', '[NPFG_LB_PERIOD] enable the period lower bound', {}),
        'period_safety_factor': ('', '[NPFG_PERIOD_SF] multiplier on the period lower bound',
                                 {'min': 0.0}),
        'period_ub': ('', '[NPFG_UB_PERIOD] enable the period upper bound', {}),
        'airspeed_buffer_mps': ('m/s', 'width of the bearing-feasibility transition',
                                {'min': 0.0}),
        'min_radius_m': ('m', 'smallest effective radius in the curvature feed-forward',
                         {'min': 0.0}),
        'project_to_kinematic': ('', 'map the acceleration normal to the air velocity to the '
                                 'kinematic frame (f_y = a cos eps); false: f_y = a', {}),
    },
}


def baseline_params(variant):
    """The parameters of a baseline's section: its lateral law's, ``vertical_variant`` and the
    NDI's of the vertical channel and the limits (baselines.make_controller)."""
    lat = _LAT_FIELDS[variant]
    return (from_dataclass(variant, baselines._LAT_CFG[variant],
                           units={k: v[0] for k, v in lat.items()},
                           descriptions={k: v[1] for k, v in lat.items()},
                           **{k: v[2] for k, v in lat.items()})
            + [Param(f'{variant}.vertical_variant', baselines.VERTICAL_VARIANT, '',
                     'the NDI variant of the vertical channel (and the limits)',
                     choices=NDI_VARIANTS)]
            + controller_params(variant))


SCHEMA = Schema('traj_ctrl_node', LOCKSTEP + STATE + [
    modes_param('follow the auto-flight modes: take the energy protection\'s '
          '/autopilot/gamma_limits (optional input)'),
    Param('variant', 'ndi', '', 'the trajectory control law (--controller): ndi, pd, ndi_i '
          '(reduced NDI, paper Sect. 3.3), l1, npfg (baseline lateral laws, docs/baselines.md); '
          'its gains are the section of its name', choices=VARIANTS),
    Param('gamma_min_deg', -10.0, 'deg', 'lowest permissible flight-path angle (narrowed by the '
          'energy protection\'s limits)', min=-90.0, max=90.0),
    Param('gamma_max_deg', 10.0, 'deg', 'highest permissible flight-path angle (narrowed by the '
          'energy protection\'s limits)', min=-90.0, max=90.0),
] + controller_params('ndi') + controller_params('pd') + controller_params('ndi_i')
  + baseline_params('l1') + baseline_params('npfg'))


def _ignore(msg):
    pass


def make_controller(variant, cfg):
    if variant not in VARIANTS:
        raise ConfigError(f'parameter variant must be one of {VARIANTS}, got {variant!r}')
    cfg = dict(cfg or {})
    if variant in ('l1', 'npfg'):
        return baselines.make_controller(variant, **cfg)
    bad = unknown_names(cfg, [f.name for f in dataclasses.fields(ControllerConfig)], variant)
    if bad:
        raise ConfigError('; '.join(bad))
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
        variant = str(params.get('variant', SCHEMA.default('variant')))
        try:
            cfg = params.get(variant, {}) if isinstance(params.get(variant), dict) else {}
            if self._core_key == (variant, cfg):
                core = self.core     # same controller settings: keep its state (filters, integrators)
            else:
                core = make_controller(variant, cfg)
            gamma_min = float(params.get('gamma_min_deg', SCHEMA.default('gamma_min_deg'))) * DEG_TO_RAD
            gamma_max = float(params.get('gamma_max_deg', SCHEMA.default('gamma_max_deg'))) * DEG_TO_RAD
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
        unreadable trajectory is rejected like an invalid one.  With takeoff_landing_node
        (input 'tl') its trajectory is flown while it is active (its modes), traj_gen's
        otherwise: one controller, two trajectory sources (paper Fig. 1)."""
        s = codec.cdr_to_state(m['odom'], m['imu'])
        air = wind = None
        try:
            traj, extra = codec.cdr_to_trajectory(m['traj'])
            if 'tl' in m:                  # the takeoff and landing module's, when it is active
                tl = codec.cdr_to_trajectory(m['tl'])
                if tl[1]['active']:
                    traj, extra = tl
            if self.needs_air:
                air, wind = codec.cdr_to_air_data(m['air'])
        except ValueError as e:
            traj, extra = e, None
        gl = tuple(codec.cdr_to_vector3(m['gl'])[:2]) if 'gl' in m else None
        u = self.step(stamp_ns, s, air, wind, traj, extra, gl)
        return [('u', codec.vector3_to_cdr(stamp_ns, codec.KINEMATIC_FRAME, u))]
