"""Autothrust: calibrated airspeed held by the throttle levers (speed by thrust). ROS-free.

PI on the CAS error with output limits, a lever rate limit and anti-windup by
conditional integration (the integrator is frozen while the output is limited in
the direction the integrator would drive it)::

    c_f      = first-order filter of cas_cmd, time constant tau_f = kp / ki
    e        = c_f - cas
    throttle = kp e + ki int(e) dt      (integrator preset for a bumpless start; limited)

The command filter cancels the zero of the PI (at s = -ki/kp), so that a speed step
follows the designed second-order poles without the ~15 % overshoot the zero would
add.  While the lever is limited the filtered command is kept between the measured
speed and the target, so a long saturation leaves nothing to unwind in the filter
either.

Gain design (docs/inner_loop.md, "Autothrust"): with the inner loop holding the
load factor, the speed dynamics are approximately first order,
``dV/dt = -a dV + b dthrottle`` (a = -X_V of the linear longitudinal model,
b = X_throttle), with the engine spool-up lag ``tau_e`` in series.  A PI then
gives ``s^2 + (a + b kp) s + b ki = 0``; :func:`design_gains` places it at
``omega`` with damping ``zeta`` (slow compared with the engine lag).  The speed model
``(a, b)`` itself comes from the plant's linearization: ``autoflight_design.autothrust``
(``speed_dynamics``, ``design_from_linear``), printed by ``autoflight design-inner-loop``.
"""
import math


def design_gains(a, b, omega=0.35, zeta=0.9):
    """PI gains (kp [1/(m/s)], ki [1/(m/s s)]) for dV' = -a dV + b dthrottle.

    The closed loop ``s^2 + (a + b kp) s + b ki`` gets natural frequency ``omega``
    [rad/s] and damping ``zeta``.  ``a`` >= 0 is the speed damping, ``b`` > 0 the
    acceleration per unit lever.
    """
    if not b > 0.0:
        raise ValueError(f'autothrust design: thrust effectiveness b must be > 0, got {b}')
    kp = max((2.0 * zeta * omega - a) / b, 0.0)
    ki = omega * omega / b
    return kp, ki


class Autothrust:
    """PI speed-by-thrust controller.

    kp [1/(m/s)], ki [1/(m/s)/s]; throttle_min/max lever limits; rate_limit_ps
    maximum lever rate [1/s] (None: no rate limit); command_filter_tau_s: time
    constant of the command filter ('auto' = kp/ki, None or 0 = no filter).
    """

    def __init__(self, kp, ki, throttle_min=0.0, throttle_max=1.0, rate_limit_ps=0.5,
                 command_filter_tau_s='auto'):
        for name, v in (('kp', kp), ('ki', ki), ('throttle_min', throttle_min),
                        ('throttle_max', throttle_max)):
            if not math.isfinite(float(v)):
                raise ValueError(f'autothrust: {name} must be finite, got {v}')
        if kp < 0.0 or ki < 0.0:
            raise ValueError(f'autothrust: gains must be non-negative, got kp={kp}, ki={ki}')
        if not throttle_min < throttle_max:
            raise ValueError('autothrust: need throttle_min < throttle_max')
        if rate_limit_ps is not None and not rate_limit_ps > 0.0:
            raise ValueError(f'autothrust: rate_limit_ps must be positive, got {rate_limit_ps}')
        self.kp, self.ki = float(kp), float(ki)
        self.throttle_min, self.throttle_max = float(throttle_min), float(throttle_max)
        self.rate_limit_ps = None if rate_limit_ps is None else float(rate_limit_ps)
        if command_filter_tau_s == 'auto':
            command_filter_tau_s = self.kp / self.ki if self.ki > 0.0 else 0.0
        self.tau_f = float(command_filter_tau_s or 0.0)
        if not (math.isfinite(self.tau_f) and self.tau_f >= 0.0):
            raise ValueError(f'autothrust: command_filter_tau_s must be >= 0, got {self.tau_f}')
        self.cmd_filt = None       # filtered CAS command [m/s] (None: starts at the speed)
        self.integral = 0.0        # the integrator output (throttle units)
        self.throttle = 0.5 * (self.throttle_min + self.throttle_max)
        self.limited = False

    def reset(self, throttle_trim, cas_mps=None):
        """Bumpless start at ``throttle_trim``.  The command filter starts at the current
        speed (``cas_mps``, or the speed measured at the first step), so a target that
        differs from the current speed is approached smoothly."""
        t = min(max(float(throttle_trim), self.throttle_min), self.throttle_max)
        self.integral = t
        self.throttle = t
        self.cmd_filt = None if cas_mps is None else float(cas_mps)
        self.limited = False

    def step(self, cas_cmd_mps, cas_mps, dt, ff=0.0):
        """One step; returns the throttle lever command (0..1).

        ``ff`` is a throttle feedforward added to the PI output (e.g. the flight-path term
        k sin(gamma_K): the thrust that holds the speed on a climb or descent)."""
        if not math.isfinite(ff):
            raise ValueError(f'autothrust: non-finite feedforward {ff}')
        if not (math.isfinite(cas_cmd_mps) and math.isfinite(cas_mps)):
            raise ValueError(f'autothrust: non-finite airspeed (cmd {cas_cmd_mps}, cas {cas_mps})')
        if not dt > 0.0:
            raise ValueError(f'autothrust: dt must be positive, got {dt}')
        cmd, cas = float(cas_cmd_mps), float(cas_mps)
        if self.tau_f <= 0.0:
            self.cmd_filt = cmd
        else:
            if self.cmd_filt is None:       # first step after reset(): start at the speed
                self.cmd_filt = cas
            self.cmd_filt += (1.0 - math.exp(-dt / self.tau_f)) * (cmd - self.cmd_filt)
            if self.limited:
                self.cmd_filt = min(max(self.cmd_filt, min(cas, cmd)), max(cas, cmd))
        e = self.cmd_filt - cas
        u = self.kp * e + self.integral + float(ff)
        lo, hi = self.throttle_min, self.throttle_max
        if self.rate_limit_ps is not None:
            lo = max(lo, self.throttle - self.rate_limit_ps * dt)
            hi = min(hi, self.throttle + self.rate_limit_ps * dt)
        out = min(max(u, lo), hi)
        self.limited = out != u
        # conditional integration: integrate unless it pushes further into the limit
        if not ((u > hi and e > 0.0) or (u < lo and e < 0.0)):
            self.integral += self.ki * e * dt
        # keep the integrator inside the lever range (it alone must not exceed it)
        self.integral = min(max(self.integral, self.throttle_min - abs(self.kp * e)),
                            self.throttle_max + abs(self.kp * e))
        self.throttle = out
        return out
