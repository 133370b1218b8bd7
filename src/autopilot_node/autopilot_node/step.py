"""The autopilot's per-step logic, ROS-free: shared by autopilot_node and the headless loop.

``AutopilotStep(params)`` parses the node's nested parameters; ``step(state, air, act)``
returns ``(throttle, cas_cmd_mps)`` for one lockstep stamp: a bumpless start of the autothrust
from the measured lever position at the first step (``act`` is needed then only), the
flight-path feedforward from gamma_K, and the last throttle held on invalid input.

With the auto-flight modes (``modes: true``), ``step_modes(state, air, act, mode_cmd)`` flies
the laws of the active mode (``autoflight_common.modes.LAWS``; the laws are in modes.py):
it returns ``(throttle, cas_cmd_mps, u_ap, gamma_limits)`` where ``u_ap`` is the autopilot's
outer-loop command u_ol_nrm_K (eq. 3) for the command transformation (heading hold, altitude
hold through the trajectory controller's NDI, flight level change; in the trajectory modes
a wings-level, level-flight backup) and ``gamma_limits`` the energy protection's permissible
flight-path angles (gamma_min, gamma_max) for the trajectory controller at the next stamp.
``on_msgs(stamp_ns, msgs)`` is the lockstep step on the serialized inputs (registry.NODES):
the last mode command is kept while system automation is silent or unreadable, and the first
step also publishes the limits of its own stamp.  ``SCHEMA`` declares the node's parameters
(autoflight_common.schema).
"""
import inspect
import math

from autoflight_common import codec, frames
from autoflight_common.lockstep import outer_rate_hz
from autoflight_common.modes import TAKEOFF_LANDING_MODES, ModeCommand, uses_modes
from autoflight_common.params import ConfigError, dataclass_from
from autoflight_common.schema import LOCKSTEP, STATE, NO_DEFAULT, Param, Schema, from_dataclass, modes_param
from autoflight_common.units import KT_TO_MPS
from traj_ctrl_node.ndi import ControllerConfig, TrajectoryController
from traj_ctrl_node.step import controller_params

from .autothrust import Autothrust
from .modes import (EnergyProtection, EnergyProtectionConfig, FlightLevelChange,
                    FlightLevelChangeConfig, HeadingHold, HeadingHoldConfig,
                    altitude_hold_command, specific_force_K)

NAN = float('nan')


def _fields(prefix, cls, table):
    """``from_dataclass`` with a {field: (unit, description, Param arguments)} table."""
    return from_dataclass(prefix, cls, units={k: v[0] for k, v in table.items()},
                          descriptions={k: v[1] for k, v in table.items()},
                          **{k: v[2] for k, v in table.items()})


_G = ('m/s^2', 'gravity', {'min': 0.0})
_UNIT_LEVER = {'min': 0.0, 'max': 1.0}

_HEADING_HOLD = {
    'tau_s': ('s', 'desired first-order course (heading) time constant', {'min': 0.0}),
    'bank_max_deg': ('deg', 'bank limit of the heading hold', {'min': 0.0, 'max': 80.0}),
    'use_heading': ('', 'hold the heading Psi instead of the course chi_K', {}),
    'v_min_mps': ('m/s', 'speed floor of the gain V / (g tau)', {'min': 0.0}),
    'g': _G,
}
_FLIGHT_LEVEL_CHANGE = {
    'k_v': ('1/s', 'speed error -> along-path acceleration gain', {'min': 0.0}),
    'tau_gamma_s': ('s', 'flight-path angle time constant', {'min': 0.0}),
    'fx_filter_tau_s': ('s', 'time constant of the filter of the measured f_x,K', {'min': 0.0}),
    'throttle_climb': ('', 'lever of the climb (max. continuous power)', _UNIT_LEVER),
    'throttle_idle': ('', 'lever of the descent (idle)', _UNIT_LEVER),
    'throttle_rate_ps': ('1/s', 'rate at which the lever moves to climb power / idle',
                         {'min': 0.0}),
    'dfz_max_g': ('g', 'limit of |Delta f_z / g| of the mode (comfort)', {'min': 0.0}),
    'gamma_abs_max_deg': ('deg', 'limit of |gamma_cmd| of the mode', {'min': 0.0, 'max': 90.0}),
    'capture_min_m': ('m', 'capture band into altitude hold: max(capture_min_m, capture_tau_s '
                      '|h_dot|)', {'min': 0.0}),
    'capture_tau_s': ('s', 'capture band into altitude hold: max(capture_min_m, capture_tau_s '
                      '|h_dot|)', {'min': 0.0}),
    'g': _G,
}
_ENERGY_PROTECTION = {
    'v_s_kt': ('kt', 'stall speed (CAS, clean); the low-speed limit is v_lo_factor * v_s_kt',
               {'min': 0.0}),
    'v_no_kt': ('kt', 'V_NO (CAS), the high-speed limit', {'min': 0.0}),
    'v_lo_factor': ('', 'the low-speed limit as a multiple of v_s_kt', {'min': 0.0}),
    'v_lo_takeoff_landing_kt': ('kt', 'the low-speed limit (CAS) in the takeoff and landing '
                                'modes (flaps out)', {'min': 0.0}),
    'k_e': ('1/s', 'allowed approach rate of the speed to a limit per margin', {'min': 0.0}),
    'gamma_abs_max_deg': ('deg', 'largest |gamma| the protection permits', {'min': 0.0,
                                                                           'max': 60.0}),
    'estimator': ('', 'the speed-change estimate: measured (f_x,K and the lever) or model '
                  '(thrust and drag model)', {'choices': ('measured', 'model')}),
    'accel_per_throttle_mps2': ('m/s^2', 'dV_dot / dthrottle at v_ref_mps (measured estimator)',
                                {'min': 0.0}),
    'v_ref_mps': ('m/s', 'speed of accel_per_throttle_mps2 (thrust ~ P / V)', {'min': 0.0}),
    'throttle_max': ('', 'the lever at full power', _UNIT_LEVER),
    'throttle_idle': ('', 'the lever at idle', _UNIT_LEVER),
    'fx_filter_tau_s': ('s', 'time constant of the filter of the measured f_x,K', {'min': 0.0}),
    'cas_filter_tau_s': ('s', 'time constant of the CAS low pass of the margins (gusts are not '
                         'energy)', {'min': 0.0}),
    'mass_kg': ('kg', 'mass (model estimator)', {'min': 0.0}),
    'wing_area_m2': ('m^2', 'wing area (model estimator)', {'min': 0.0}),
    'cd0': ('', 'zero-lift drag coefficient (model estimator)', {'min': 0.0}),
    'k_induced': ('', 'induced drag factor 1 / (pi e AR) (model estimator)', {'min': 0.0}),
    'engines': ('', 'number of engines (model estimator)', {'min': 1}),
    'engine_power_max_w': ('W', 'maximum power of one engine (model estimator)', {'min': 0.0}),
    'prop_efficiency': ('', 'propeller efficiency (model estimator)', {'min': 0.0, 'max': 1.0}),
    'prop_v_static_mps': ('m/s', 'speed floor of the thrust model T = n eta P lever / max(V, '
                          'v_static)', {'min': 0.0}),
    'g': _G,
}

#: Autothrust's own defaults (its signature): throttle_min, throttle_max, rate_limit_ps
_AT_DEFAULT = {k: p.default for k, p in inspect.signature(Autothrust).parameters.items()}

SCHEMA = Schema('autopilot_node', LOCKSTEP + STATE + [
    modes_param('fly the auto-flight modes (the mode command in; the autopilot\'s '
          'u_ol_nrm_K and gamma limits out); false: the autothrust alone'),
    Param('rate_hz', NO_DEFAULT, 'Hz', 'the node\'s own rate: where given, it must equal '
          'outer_rate_hz (an outer loop computes at outer_rate_hz)', type='float', min=1e-3,
          read_only=True),
    Param('cas_cmd_kt', 90.0, 'kt', 'commanded calibrated airspeed (a mode\'s target replaces '
          'it; autoflight fly: the plan\'s)', min=40.0, max=250.0),
    Param('autothrust.kp', NO_DEFAULT, '1/(m/s)', 'proportional gain on the CAS error (throttle '
          'per m/s; `autoflight design-inner-loop` prints it)', type='float', min=0.0),
    Param('autothrust.ki', NO_DEFAULT, '1/m', 'integral gain on the CAS error (throttle per m/s '
          'per s)', type='float', min=0.0),
    Param('autothrust.throttle_min', _AT_DEFAULT['throttle_min'], '', 'lower lever limit',
          min=0.0, max=1.0),
    Param('autothrust.throttle_max', _AT_DEFAULT['throttle_max'], '', 'upper lever limit',
          min=0.0, max=1.0),
    Param('autothrust.rate_limit_ps', _AT_DEFAULT['rate_limit_ps'], '1/s', 'lever rate limit',
          min=0.0),
    Param('autothrust.command_filter_tau_s', NO_DEFAULT, 's', 'time constant of the CAS command '
          'filter (0: none; absent: kp / ki, which cancels the PI zero)', type='float', min=0.0),
    Param('autothrust.k_gamma_ff', 0.0, '', 'flight-path feedforward: throttle per unit '
          'sin(gamma_K) at v_ref_mps (g / (dV_dot / dthrottle))', min=0.0),
    Param('autothrust.v_ref_mps', 46.3, 'm/s', 'true airspeed of k_gamma_ff (it scales with '
          'TAS / v_ref_mps)', min=0.0),
] + _fields('heading_hold', HeadingHoldConfig, _HEADING_HOLD)
  + _fields('flight_level_change', FlightLevelChangeConfig, _FLIGHT_LEVEL_CHANGE)
  + _fields('energy_protection', EnergyProtectionConfig, _ENERGY_PROTECTION)
  # the altitude hold flies the trajectory controller's NDI on a level line; its dob_y_model_s
  # (a list) is not read here
  + controller_params('altitude_hold', skip=('dob_y_model_s',)))


def _dc(cls, d, name):
    return dataclass_from(cls, d, name)


def _ignore(msg):
    pass


class AutopilotStep:
    def __init__(self, params, log_error=None, log_info=None):
        self.log_error = log_error or _ignore
        self.mode_cmd = ModeCommand()
        self._first = True
        self.last_throttle = None
        self._throttle0 = None
        self.configure(params)

    def configure(self, params):
        """Validate and apply the parameters (nothing changes when they are rejected)."""
        try:
            cas_kt = float(params.get('cas_cmd_kt', SCHEMA.default('cas_cmd_kt')))
            if not (math.isfinite(cas_kt) and 40.0 <= cas_kt <= 250.0):
                raise ValueError(f'parameter cas_cmd_kt must be within 40..250 kt, got {cas_kt}')
            dt = 1.0 / outer_rate_hz(params)          # an outer loop (docs/architecture.md)
            at = dict(params.get('autothrust', {}))
            k_gamma_ff = float(at.pop('k_gamma_ff', SCHEMA.default('autothrust.k_gamma_ff')))
            v_ref_mps = float(at.pop('v_ref_mps', SCHEMA.default('autothrust.v_ref_mps')))
            if not (math.isfinite(k_gamma_ff) and k_gamma_ff >= 0.0 and v_ref_mps > 0.0):
                raise ValueError('autothrust.k_gamma_ff must be >= 0 and v_ref_mps > 0')
            core = Autothrust(**{k: float(v) for k, v in at.items()})
            modes_on = uses_modes(params)
            hh = HeadingHold(_dc(HeadingHoldConfig, params.get('heading_hold'), 'heading_hold'))
            flc = FlightLevelChange(_dc(FlightLevelChangeConfig, params.get('flight_level_change'),
                                        'flight_level_change'))
            ep = EnergyProtection(_dc(EnergyProtectionConfig, params.get('energy_protection'),
                                      'energy_protection'))
            # ControllerConfig's defaults: variant ndi, omega_y 0.23, omega_z 0.45
            ah = dict(params.get('altitude_hold') or {})
            alt_ctrl = TrajectoryController(_dc(ControllerConfig, ah, 'altitude_hold'))
        except (TypeError, ValueError) as e:
            raise ConfigError(str(e)) from None
        self.cas_cmd_mps = cas_kt * KT_TO_MPS
        self.dt, self.k_gamma_ff, self.v_ref_mps, self.core = dt, k_gamma_ff, v_ref_mps, core
        self.modes = modes_on
        self.dt_ns = int(round(dt * 1e9))
        self.heading_hold, self.flc, self.energy, self.alt_ctrl = hh, flc, ep, alt_ctrl
        self.needs_reset = True
        self._mode_key = None
        self._thrust_law = 'autothrust'
        self.gamma_limits = (-math.radians(ep.cfg.gamma_abs_max_deg),
                             math.radians(ep.cfg.gamma_abs_max_deg))
        self.last_u = (NAN, 0.0, 0.0)

    def step(self, state, air, act=None, cas_cmd_mps=None):
        """(throttle, cas_cmd_mps); ``act`` (measured actuator positions) while ``needs_reset``;
        ``cas_cmd_mps`` the mode's target (None: the configured ``cas_cmd_kt``)."""
        cas_cmd = self.cas_cmd_mps if cas_cmd_mps is None else cas_cmd_mps
        try:
            if self.needs_reset:
                # bumpless (re)start: from the measured levers, or the last throttle commanded
                self._throttle0 = act.throttle_left if act is not None else self.last_throttle
                self.core.reset(self._throttle0)
                self.needs_reset = False
            _, _, gamma_K = frames.kinematic_angles(state.vel_ned)
            # flight-path feedforward: the thrust change that holds the speed on gamma_K
            ff = self.k_gamma_ff * (air.tas_mps / self.v_ref_mps) * math.sin(gamma_K)
            th = self.core.step(cas_cmd, air.cas_mps, self.dt, ff)
        except ValueError as e:
            self.log_error(f'{e}; holding the last throttle')
            th = self.last_throttle if self.last_throttle is not None else self._throttle0
        self.last_throttle = th
        return th, cas_cmd

    # ------------------------------------------------------------------ auto-flight modes
    def _engage(self, mc, throttle_now):
        """Mode entry: bumpless restarts of the laws the new mode uses."""
        lat, vert, thr = mc.laws
        if vert == 'flight_level_change':
            self.flc.reset(throttle_now)
        if vert == 'altitude_hold':
            self.alt_ctrl.reset()
        if thr == 'autothrust' and self._thrust_law != 'autothrust' and throttle_now is not None:
            self.core.reset(throttle_now)           # from the lever the last law left
        self._thrust_law = thr

    def step_modes(self, state, air, act, mc):
        """(throttle, cas_cmd_mps, u_ap, gamma_limits_next) for the ModeCommand ``mc``."""
        key = (mc.mode, mc.epoch)
        th_now = self.last_throttle if self.last_throttle is not None else (
            act.throttle_left if act is not None else None)
        if key != self._mode_key:
            self._engage(mc, th_now)
            self._mode_key = key
        lat, vert, thr = mc.laws
        cas_cmd = mc.airspeed_mps if mc.airspeed_mps is not None else self.cas_cmd_mps
        gl = self.gamma_limits
        u = (NAN, 0.0, 0.0)
        try:
            if thr == 'autothrust':
                th, _ = self.step(state, air, act, cas_cmd)
            else:
                th = self.last_throttle if self.last_throttle is not None else th_now
            V, chi, gam = frames.kinematic_angles(state.vel_ned)
            f_x = float(specific_force_K(state)[0])
            gl = self.energy.limits(air.cas_mps, air.tas_mps, th if th is not None else 0.5,
                                    f_x_K=f_x, dt=self.dt, gamma_K=gam, rho=air.density_kgpm3,
                                    takeoff_landing=mc.mode in TAKEOFF_LANDING_MODES)
            fy = 0.0
            if lat == 'heading_hold' and mc.heading_rad is not None:
                fy = self.heading_hold.fy_g(mc.heading_rad, chi, gam, V, psi=state.psi)
            dfz = 0.0
            if vert == 'altitude_hold' and mc.alt_m is not None:
                dfz = float(altitude_hold_command(self.alt_ctrl, state, mc.alt_m, self.dt, fy,
                                                  gl[0], gl[1])[2])
            elif vert == 'flight_level_change' and mc.alt_m is not None:
                uf, th_f = self.flc.step(mc.alt_m, -float(state.pos_ned[2]), air.tas_mps,
                                         air.cas_mps, cas_cmd, gam, f_x, self.dt, gl[0], gl[1])
                dfz = float(uf[2])
                if thr == 'fixed':
                    th = th_f
            u = (NAN, float(fy), float(dfz))
            if not all(math.isfinite(x) for x in u[1:]) or th is None or not math.isfinite(th):
                raise ValueError(f'non-finite autopilot output u={u}, throttle={th}')
        except ValueError as e:
            self.log_error(f'{e}; holding the last autopilot command')
            u, th = self.last_u, (self.last_throttle if self.last_throttle is not None else th_now)
            if th is None:
                th = 0.5
        self.last_throttle = th
        self.last_u = u
        if all(math.isfinite(g) for g in gl):
            self.gamma_limits = (float(gl[0]), float(gl[1]))
        return th, cas_cmd, u, self.gamma_limits

    def unneeded(self):
        """Inputs no longer needed: the actuator positions after the bumpless start."""
        return () if self.needs_reset else ('act',)

    def on_msgs(self, stamp_ns, m):
        """One stamp from the serialized inputs: [('thr', bytes)] and, with the modes,
        ('u_ap', bytes), ('gamma_limits', bytes stamped for the next outer stamp)."""
        K = codec.KINEMATIC_FRAME
        air = codec.cdr_to_air_data(m['air'])[0]
        act = codec.cdr_to_actuators(m['act']) if self.needs_reset and 'act' in m else None
        state = codec.cdr_to_state(m['odom'], m['imu'])
        if not self.modes:
            th, cas_cmd = self.step(state, air, act)
            return [('thr', codec.autothrust_cmd_to_cdr(th, cas_cmd, stamp_ns))]
        self.mode_cmd = codec.held_mode_cmd(m, self.mode_cmd, self.log_error)
        out = []
        if self._first:                     # the trajectory controller's limits for this stamp
            out.append(('gamma_limits', codec.vector3_to_cdr(
                stamp_ns, K, (*self.gamma_limits, NAN))))
            self._first = False
        th, cas_cmd, u, gl = self.step_modes(state, air, act, self.mode_cmd)
        out += [('thr', codec.autothrust_cmd_to_cdr(th, cas_cmd, stamp_ns)),
                ('u_ap', codec.vector3_to_cdr(stamp_ns, K, u)),
                ('gamma_limits', codec.vector3_to_cdr(stamp_ns + self.dt_ns, K, (gl[0], gl[1], NAN)))]
        return out
