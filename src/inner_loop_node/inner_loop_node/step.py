"""The inner loop's per-step logic, ROS-free: shared by inner_loop_node and the headless loop.

``InnerLoopStep(params)`` parses the node's nested parameters (gain schedule, limits);
``step(state, air, act, phi_cmd, nz_cmd, throttle)`` returns the ActuatorCommand of one
lockstep stamp: a bumpless reset from the measured actuator positions ``act`` at the first step
(needed then only), and the last valid command held when the inputs are invalid.
``on_msgs(stamp_ns, msgs)`` is the lockstep step on the serialized inputs (registry.NODES): the
outer loops' commands are held between their stamps and when their publishers are silent.
"""
from autoflight_common import codec
from autoflight_common.params import ConfigError

from .control import GainSchedule, InnerLoop, InnerLoopLimits


def _ignore(msg):
    pass


class InnerLoopStep:
    def __init__(self, params, log_error=None, log_info=None):
        self.log_error = log_error or _ignore
        self.last_cmd = None
        #: the outer loops' last (phi_cmd, nz_cmd) and throttle; before the first ones (a real-time
        #: start, a dead publisher): wings level at 1 g and the measured lever position
        self._held = ((0.0, 1.0), None)
        self.rejected = 0
        self._act0 = None
        self.configure(params)

    def configure(self, params):
        if 'schedule' not in params:
            raise ConfigError('missing parameter schedule (the gain schedule: pass '
                              'config/<aircraft>_inner_loop.yaml as a --params-file)')
        try:
            schedule = GainSchedule.from_dict(params['schedule'])
            lim = params.get('limits', {})
            limits = InnerLoopLimits(**{k: float(v) for k, v in lim.items()}) if lim else None
            dt = 1.0 / float(params.get('rate_hz', 100.0))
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
        out = self.step(state, air, act, cmd[0], cmd[1], thr)
        return [('cmd', codec.actuators_to_cdr(out, stamp_ns))]
