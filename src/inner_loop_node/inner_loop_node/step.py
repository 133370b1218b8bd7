"""The inner loop's per-step logic, ROS-free: shared by inner_loop_node and the headless loop.

``InnerLoopStep(params)`` parses the node's nested parameters (gain schedule, limits);
``step(state, air, act, phi_cmd, nz_cmd, throttle)`` returns the ActuatorCommand of one
lockstep stamp: a bumpless reset from the measured actuator positions ``act`` at the first step
(needed then only), and the last valid command held when the inputs are invalid.
``on_msgs(stamp_ns, msgs)`` is the lockstep step on the serialized inputs (registry.NODES): the
outer loops' commands are held between their stamps and when their publishers are silent.
"""
import math

from autoflight_common import codec
from autoflight_common.state import ACTUATOR_NAMES, GROUND_ACTUATOR_NAMES, ActuatorCommand
from autoflight_common.params import ConfigError, dataclass_from
from autoflight_common.schema import LOCKSTEP, STATE, NO_DEFAULT, Param, Schema, from_dataclass

from .control import META_KEYS, TABLE_KEYS, GainSchedule, InnerLoop, InnerLoopLimits


def _ignore(msg):
    pass


_SURFACE = {'min': -0.5 * math.pi, 'max': 0.5 * math.pi}
_LIMITS = from_dataclass(
    'limits', InnerLoopLimits,
    units={'elevator_min': 'rad', 'elevator_max': 'rad', 'aileron_max': 'rad', 'rudder_max': 'rad'},
    descriptions={
        'elevator_min': 'elevator command limit, trailing edge up (below elevator_max)',
        'elevator_max': 'elevator command limit, trailing edge down',
        'aileron_max': 'aileron command limit (symmetric, > 0)',
        'rudder_max': 'rudder command limit (symmetric, > 0)',
        'throttle_min': 'throttle command limit (below throttle_max)',
        'throttle_max': 'throttle command limit'},
    elevator_min=_SURFACE, elevator_max=_SURFACE,
    aileron_max={'min': 0.0, 'max': 0.5 * math.pi}, rudder_max={'min': 0.0, 'max': 0.5 * math.pi},
    throttle_min={'min': 0.0, 'max': 1.0}, throttle_max={'min': 0.0, 'max': 1.0})

#: schedule.<key>: unit, what it is (the law: control.py's docstring; gains in rad per unit of
#: the fed-back signal: nz, ny in g, p, q, r in rad/s, phi in rad)
_SCHEDULE = {
    'elevator_trim': ('rad', 'trim elevator'),
    'k_nz': ('rad', 'elevator per g of load-factor error dnz'),
    'k_q': ('s', 'elevator per rad/s of pitch rate dq'),
    'k_i': ('rad/s', 'elevator per g s of the integrated load-factor error (non-zero)'),
    'n_u': ('rad', 'elevator feedforward per g of load-factor command'),
    'aileron_trim': ('rad', 'trim aileron'),
    'rudder_trim': ('rad', 'trim rudder'),
    'k_a_ny': ('rad', 'aileron per g of lateral load factor ny'),
    'k_a_p': ('s', 'aileron per rad/s of roll rate dp'),
    'k_a_r': ('s', 'aileron per rad/s of yaw rate dr'),
    'k_a_phi': ('', 'aileron per rad of roll angle'),
    'k_r_ny': ('rad', 'rudder per g of lateral load factor ny'),
    'k_r_p': ('s', 'rudder per rad/s of roll rate dp'),
    'k_r_r': ('s', 'rudder per rad/s of yaw rate dr'),
    'k_r_phi': ('', 'rudder per rad of roll angle'),
    'f_a_phi': ('', 'aileron feedforward per rad of roll-angle command'),
    'f_r_phi': ('', 'rudder feedforward per rad of roll-angle command'),
}
assert set(_SCHEDULE) == set(TABLE_KEYS)
_META = {'design_alt_m': ('m', 'altitude of the design (information)'),
         'design_mass_kg': ('kg', 'mass of the design (information)')}
assert set(_META) == set(META_KEYS)

#: the declared parameters of inner_loop_node (re-configured at run time: the schedule, the
#: limits and rate_hz are applied by configure(), with a bumpless restart)
SCHEMA = Schema('inner_loop_node', LOCKSTEP + STATE + [
    Param('rate_hz', 100.0, 'Hz', "the control law's rate: its integrator's step 1/rate_hz (the "
          "plant's rate_hz: it runs on every plant stamp)", min=1e-3),
    Param('design_speeds_kt', NO_DEFAULT, 'kt', 'calibrated airspeeds of the gain-schedule design '
          '(`autoflight design-inner-loop`; absent: 70..150 kt every 10 kt); not read by the node',
          min=0.0, type='float[]', read_only=True),
    Param('schedule.cas_kt', NO_DEFAULT, 'kt', 'gain schedule (generated, <aircraft>_inner_loop.yaml): '
          'its calibrated airspeeds, strictly increasing; every schedule list has one value each',
          min=0.0, type='float[]'),
] + [Param(f'schedule.{k}', NO_DEFAULT, u, f'gain schedule: {d}, per schedule.cas_kt', type='float[]')
     for k, (u, d) in _SCHEDULE.items()]
  + [Param(f'schedule.{k}', NO_DEFAULT, u, f'gain schedule: {d}', type='float')
     for k, (u, d) in _META.items()]
  + _LIMITS)


NAN = float('nan')
_ALL_CHANNELS = ACTUATOR_NAMES + GROUND_ACTUATOR_NAMES


def override(cmd, g):
    """``cmd`` with the channels the ground command ``g`` ({name: value}) gives (finite
    values; NaN: not overridden) replaced: takeoff_landing/ground_cmd over the law's output."""
    vals = dict(zip(_ALL_CHANNELS, cmd.values() + cmd.ground_values()))
    for n in _ALL_CHANNELS:
        v = g.get(n, NAN)
        if math.isfinite(v):
            vals[n] = v
    return ActuatorCommand(**vals)


class InnerLoopStep:
    def __init__(self, params, log_error=None, log_info=None):
        self.log_error = log_error or _ignore
        self.last_cmd = None
        #: the outer loops' last (phi_cmd, nz_cmd) and throttle; before the first ones (a real-time
        #: start, a dead publisher): wings level at 1 g and the measured lever position
        self._held = ((0.0, 1.0), None)
        self.rejected = 0
        self._act0 = None
        #: takeoff_landing/ground_cmd's last channels ({name: value}), held between its stamps
        self._ground = None
        self.configure(params)

    def configure(self, params):
        if 'schedule' not in params:
            raise ConfigError('missing parameter schedule (the gain schedule: pass '
                              'config/<aircraft>_inner_loop.yaml as a --params-file)')
        try:
            schedule = GainSchedule.from_dict(params['schedule'])
            lim = params.get('limits', {})
            limits = dataclass_from(InnerLoopLimits, lim, 'limits') if lim else None
            dt = 1.0 / float(params.get('rate_hz', SCHEMA.default('rate_hz')))
            self.core = InnerLoop(schedule, dt=dt, limits=limits)
        except (TypeError, ValueError) as e:
            raise ConfigError(str(e)) from None
        self.needs_reset = True

    def step(self, state, air, act, phi_cmd, nz_cmd, throttle):
        """ActuatorCommand; ``act`` (measured positions) is used while ``needs_reset`` and as the
        held output before any valid command (None: not available)."""
        try:
            if self.needs_reset:
                act0 = act if act is not None else self.last_cmd
                self.core.reset(act0, state, air, phi_cmd, nz_cmd)
                self.needs_reset = False
                self._act0 = act0
            out = self.core.step(phi_cmd, nz_cmd, state, air, throttle)
        except ValueError as e:
            # invalid input: hold the last valid command (or the current actuator positions)
            self.rejected += 1
            if self.rejected == 1 or self.rejected % 100 == 0:
                self.log_error(f'{e}; holding the last valid actuator command '
                               f'({self.rejected} steps rejected)')
            out = self.last_cmd if self.last_cmd is not None else (
                act if act is not None else self._act0)
        self.last_cmd = out
        return out

    def unneeded(self):
        """Inputs no longer needed: the actuator positions after the bumpless start."""
        return () if self.needs_reset else ('act',)

    def on_msgs(self, stamp_ns, m):
        """One stamp from the serialized inputs: [('cmd', /actuator_cmd bytes)]."""
        state = codec.cdr_to_state(m['odom'], m['imu'])
        air = codec.cdr_to_air_data(m['air'])[0]
        cmd, thr = self._held
        if 'cmd' in m:
            cmd = codec.cdr_to_inner_loop_cmd(m['cmd'])[0]
        if 'thr' in m:
            thr = codec.cdr_to_autothrust_cmd(m['thr'])[0]
        act = codec.cdr_to_actuators(m['act']) if 'act' in m else None
        if thr is None and act is not None:
            thr = act.throttle_left
        self._held = (cmd, thr)
        if thr is None:
            thr = float('nan')
        if 'ground' in m:
            self._ground = codec.cdr_to_named(m['ground'])[1]
        g = self._ground
        if g is not None and all(math.isfinite(g.get(n, NAN)) for n in ACTUATOR_NAMES):
            # every flight channel (the law's) overridden, on the ground: the law does not run, and
            # starts bumpless from the overridden command when it flies again
            base = self.last_cmd if self.last_cmd is not None else (act or ActuatorCommand())
            out = override(base, g)
            self.needs_reset = True
        else:
            out = self.step(state, air, act, cmd[0], cmd[1], thr)
            if g is not None:
                out = override(out, g)
        self.last_cmd = out
        return [('cmd', codec.actuators_to_cdr(out, stamp_ns))]
