"""ACE surface servos and ECU throttle levers, as continuous states inside the RK4 derivative.

Surface servo (docs/plant.md, section "Actuators"): a second-order loop whose rate command is
saturated, so that the small-signal dynamics are exactly

    d_ddot = omega^2 (d_cmd - d) - 2 zeta omega d_dot

and the rate approaches the limit smoothly when the error is large::

    d_cmd,sat = clamp(d_cmd, lo, hi)
    rate_cmd  = clamp(omega / (2 zeta) (d_cmd,sat - d), -rate_max, rate_max)
    d_ddot    = 2 zeta omega (rate_cmd - d_dot)

The position that acts on the aircraft is clamp(d, lo, hi) (the second-order overshoot of up to
~5 % of a step never drives the surface past its stop).

Throttle lever: d lever/dt = clamp(K (clamp(cmd, 0, 1) - lever), -rate_max, rate_max).

Flaps (docs/plant.md, "Ground contact"): the position is the fraction of the LDG deflection;
the lever 0..1 selects the nearest detent UP (0), APP (0.5), LDG (1) on the lever, and
d flap/dt = clamp(K_f (detent - flap), -1/travel, 1/travel).  Nose wheel: the same form with
the steering command clamped to +-nose_wheel_max_deg and the rate to nose_wheel_rate_dps.
"""


_GROUND_DEFAULTS = {'flap_app_deg': 20.0, 'flap_ldg_deg': 42.0, 'flap_gain_ps': 10.0,
                    'flap_travel_s': 8.0, 'nose_wheel_max_deg': 30.0, 'nose_wheel_gain_ps': 10.0,
                    'nose_wheel_rate_dps': 40.0}


def clamp(x, lo, hi):
    return lo if x < lo else (hi if x > hi else x)


class ServoBank:
    """Three identical surface servos (elevator, aileron, rudder) and two throttle levers."""

    def __init__(self, params):
        p = params
        self.w = p.servo_omega_radps
        self.z = p.servo_zeta
        self.two_zw = 2.0 * self.z * self.w
        self.k_rate = self.w / (2.0 * self.z)
        self.rate_max = p.surface_rate_max_dps * 3.141592653589793 / 180.0
        self.limits = p.surface_limits_rad()
        self.lever_gain = p.throttle_lever_gain_ps
        self.lever_rate_max = p.throttle_rate_max_ps
        # flaps: position as the fraction of the LDG deflection, detents UP 0, APP, LDG 1;
        # nose-wheel steering (parameters without them, e.g. the JSBSim plant's servo set:
        # the DA42's numbers)
        g = {n: getattr(p, n, v) for n, v in _GROUND_DEFAULTS.items()}
        self.flap_app = g['flap_app_deg'] / g['flap_ldg_deg']
        self.flap_gain = g['flap_gain_ps']
        self.flap_rate_max = 1.0 / g['flap_travel_s']
        self.nw_max = g['nose_wheel_max_deg'] * 3.141592653589793 / 180.0
        self.nw_gain = g['nose_wheel_gain_ps']
        self.nw_rate_max = g['nose_wheel_rate_dps'] * 3.141592653589793 / 180.0
        # the stops as plain floats, for the three-surfaces-at-once forms below
        (self._e_lo, self._e_hi), (self._a_lo, self._a_hi), (self._r_lo, self._r_hi) = (
            (float(lo), float(hi)) for lo, hi in self.limits)

    def surface_accel(self, i, pos, rate, cmd):
        """d_ddot [rad/s^2] of surface i (0 elevator, 1 aileron, 2 rudder)."""
        lo, hi = self.limits[i]
        rc = self.k_rate * (clamp(cmd, lo, hi) - pos)
        rm = self.rate_max
        rc = -rm if rc < -rm else (rm if rc > rm else rc)
        return self.two_zw * (rc - rate)

    def surface_position(self, i, pos):
        """Position acting on the aircraft [rad] (clamped to the stops)."""
        lo, hi = self.limits[i]
        return clamp(pos, lo, hi)

    def command_limited(self, i, cmd):
        lo, hi = self.limits[i]
        return clamp(cmd, lo, hi)

    def lever_rate(self, lever, cmd):
        """d lever / dt [1/s]."""
        r = self.lever_gain * (clamp(cmd, 0.0, 1.0) - lever)
        rm = self.lever_rate_max
        return -rm if r < -rm else (rm if r > rm else r)

    # ------------------------------------------------------------------ hot path
    # The same formulas as surface_position / surface_accel / lever_rate above, written out
    # for all surfaces (levers) in one call: the plant's derivative evaluates them four times
    # per step, where a Python call per surface costs more than the arithmetic.

    def positions(self, de, da, dr):
        """(elevator, aileron, rudder) positions acting on the aircraft [rad] (at the stops
        at most): surface_position for the three surfaces."""
        lo, hi = self._e_lo, self._e_hi
        de = lo if de < lo else (hi if de > hi else de)
        lo, hi = self._a_lo, self._a_hi
        da = lo if da < lo else (hi if da > hi else da)
        lo, hi = self._r_lo, self._r_hi
        dr = lo if dr < lo else (hi if dr > hi else dr)
        return de, da, dr

    def command_rates(self, x, u):
        """(elevator, aileron, rudder accelerations [rad/s^2], left, right lever rates [1/s])
        for the plant state vector ``x`` (its actuator entries 13..20, see
        ``dynamics.STATE_NAMES``) and the command ``u`` = (elevator, aileron, rudder,
        throttle_left, throttle_right): surface_accel and lever_rate of every channel."""
        k, rm, tzw = self.k_rate, self.rate_max, self.two_zw
        c = u[0]
        lo, hi = self._e_lo, self._e_hi
        rc = k * ((lo if c < lo else (hi if c > hi else c)) - x[13])
        e_dd = tzw * ((-rm if rc < -rm else (rm if rc > rm else rc)) - x[14])
        c = u[1]
        lo, hi = self._a_lo, self._a_hi
        rc = k * ((lo if c < lo else (hi if c > hi else c)) - x[15])
        a_dd = tzw * ((-rm if rc < -rm else (rm if rc > rm else rc)) - x[16])
        c = u[2]
        lo, hi = self._r_lo, self._r_hi
        rc = k * ((lo if c < lo else (hi if c > hi else c)) - x[17])
        r_dd = tzw * ((-rm if rc < -rm else (rm if rc > rm else rc)) - x[18])
        g, lrm = self.lever_gain, self.lever_rate_max
        c = u[3]
        r = g * ((0.0 if c < 0.0 else (1.0 if c > 1.0 else c)) - x[19])
        l_d = -lrm if r < -lrm else (lrm if r > lrm else r)
        c = u[4]
        r = g * ((0.0 if c < 0.0 else (1.0 if c > 1.0 else c)) - x[20])
        r_d = -lrm if r < -lrm else (lrm if r > lrm else r)
        return e_dd, a_dd, r_dd, l_d, r_d

    def flap_detent(self, lever):
        """The flap fraction (0 UP, APP, 1 LDG) the lever 0..1 selects: the nearest detent of
        UP 0, APP 0.5, LDG 1 on the lever."""
        return 0.0 if lever < 0.25 else (self.flap_app if lever < 0.75 else 1.0)

    def ground_rates(self, flap, nose_wheel, flap_lever, nose_wheel_cmd):
        """(flap fraction rate [1/s], nose-wheel rate [rad/s]): rate-limited first-order
        tracking of the lever's detent and of the clamped steering command."""
        c = flap_lever
        r = self.flap_gain * ((0.0 if c < 0.25 else (self.flap_app if c < 0.75 else 1.0)) - flap)
        rm = self.flap_rate_max
        f_d = -rm if r < -rm else (rm if r > rm else r)
        c, lim = nose_wheel_cmd, self.nw_max
        r = self.nw_gain * ((-lim if c < -lim else (lim if c > lim else c)) - nose_wheel)
        rm = self.nw_rate_max
        return f_d, (-rm if r < -rm else (rm if r > rm else r))
