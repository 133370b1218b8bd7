"""The ground-roll law and the per-phase actuator overrides (ROS-free core of
takeoff_landing_node).

:meth:`GroundLaw.command` returns a dict over ``ACTUATOR_NAMES + GROUND_ACTUATOR_NAMES`` where
NaN means "not overridden" (the inner loop's own value is used).  In the air only the throttle
and the flap lever are overridden (the trajectory controller flies); on the ground
(GROUND_PHASES) also the aileron, rudder, nose wheel, brakes and elevator.

Signs (docs/interfaces.md): nose_wheel + turns right, rudder + is trailing edge left
(nose-left), aileron + rolls right-wing-down, elevator + is nose-down.  With dy > 0 right of the
centre line and the heading error e_psi = psi - psi_R (> 0 nose right of the runway)::

    steer    = k_y dy + k_yd dy_dot + k_psi e_psi              (> 0: turn left wanted)
    nose_wheel = -clip(steer, nw_max)
    rudder     = clip(k_r steer - k_xw w_y, rudder_max)         (w_y crosswind to the right)
    aileron    = -clip(k_a w_y, aileron_max)                    (into the wind)

A wind blowing to the right (w_y > 0, from the left) weathercocks the nose left (into the
wind): the crosswind feedforward -k_xw w_y is right rudder (negative).  The ailerons hold the
upwind (left) wing down: negative aileron.  Brakes in the rollout: a PI on the deceleration
error (target ``decel_mps2``; the integral clamped to 0..1 against wind-up), off during the takeoff, held full once stopped.
"""
import dataclasses
import math

from autoflight_common.state import ACTUATOR_NAMES, GROUND_ACTUATOR_NAMES

from .phases import (APPROACH, CLIMB_OUT, FLARE, GO_AROUND, GROUND_PHASES, ROLLOUT, ROTATE,
                     STOPPED, TAKEOFF_ROLL)

NAN = float('nan')
GROUND_CMD_NAMES = ACTUATOR_NAMES + GROUND_ACTUATOR_NAMES


@dataclasses.dataclass
class GroundGains:
    """Gains and limits of the ground law (estimates, to be tuned on a plant with gear)."""
    k_y: float = 0.02            # rad of steering per m of cross-track deviation
    k_yd: float = 0.05           # rad per m/s of deviation rate
    k_psi: float = 1.0           # rad per rad of heading error
    nose_wheel_max_deg: float = 30.0
    k_rudder: float = 1.0        # rudder per steering rad
    k_crosswind: float = 0.03    # rad of rudder per m/s of crosswind (weathercock)
    rudder_max_deg: float = 25.0
    k_aileron: float = 0.05      # rad of aileron per m/s of crosswind (at low speed; it fades
    #: with the dynamic pressure: x (aileron_fade_mps / airspeed)^2 above that airspeed)
    aileron_fade_mps: float = 12.0
    k_phi: float = 1.0           # wings level on the wheels: aileron per rad of bank
    k_p: float = 0.2             # ... and per rad/s of roll rate
    aileron_max_deg: float = 20.0
    decel_mps2: float = 2.5      # target deceleration of the rollout
    k_brake_p: float = 0.3       # brake per m/s^2 of deceleration error
    k_brake_i: float = 0.3       # brake per m/s of integrated error
    takeoff_power: float = 1.0
    idle: float = 0.0
    elevator_roll_deg: float = -2.0      # takeoff roll: slight nose-up relief of the nose wheel
    rotation_pitch_deg: float = 10.0     # rotate: pitch attitude target
    k_theta: float = 3.0                 # elevator per rad of pitch error (rotate)
    k_q: float = 0.5                     # elevator per rad/s of pitch rate (rotate)
    elevator_max_deg: float = 15.0
    elevator_rollout_deg: float = 0.0
    #: the decrab of the flare, a "kick" in the last metre: rudder per rad of heading error and
    #: per rad/s of yaw rate, the wings held level (aileron = -(k_phi phi + k_p p) with the
    #: decrab's gains) instead of the trajectory controller's bank into the wind, which grows with
    #: the sideslip the decrab makes and, with the gusts, exceeded 5 deg at touchdown
    k_decrab: float = 3.0
    k_decrab_r: float = 1.0
    decrab_height_m: float = 1.0         # the decrab from this wheel height on (the drift it
                                         # causes has the last second or two only)
    decrab_wings_level: bool = True
    decrab_k_phi: float = 4.0
    decrab_k_p: float = 1.0


def _clip(v, lim):
    return max(-lim, min(lim, v))


@dataclasses.dataclass
class GroundInputs:
    """What the law reads: deviation dy [m] and its rate [m/s] (T frame), heading error
    psi - psi_R [rad], crosswind w_y (wind velocity component along the runway's right axis)
    [m/s], along-track ground speed and its rate [m/s, m/s^2], pitch angle and rate [rad,
    rad/s], wheel height above the runway [m]."""
    dy: float = 0.0
    dy_dot: float = 0.0
    heading_err: float = 0.0
    crosswind: float = 0.0
    ground_speed: float = 0.0
    accel: float = 0.0
    theta: float = 0.0
    q: float = 0.0
    height_m: float = 0.0
    r: float = 0.0
    phi: float = 0.0
    p: float = 0.0
    airspeed_mps: float = 0.0


class GroundLaw:
    def __init__(self, gains=None, takeoff_flaps=0.0, landing_flaps=1.0, go_around_flaps=0.5,
                 retard_height_m=5.0):
        self.g = gains or GroundGains()
        self.flaps = {'takeoff': takeoff_flaps, 'landing': landing_flaps,
                      'go_around': go_around_flaps}
        self.retard_height_m = retard_height_m
        self._brake_i = 0.0

    def steering(self, u):
        """(nose_wheel, rudder, aileron) [rad] of the centre-line / heading / crosswind law."""
        g = self.g
        steer = g.k_y * u.dy + g.k_yd * u.dy_dot + g.k_psi * u.heading_err
        nw = -_clip(steer, math.radians(g.nose_wheel_max_deg))
        rud = _clip(g.k_rudder * steer - g.k_crosswind * u.crosswind,
                    math.radians(g.rudder_max_deg))
        # into the wind at low speed, fading with the dynamic pressure; wings level
        fade = min(1.0, (g.aileron_fade_mps / max(u.airspeed_mps, 1e-3)) ** 2)
        ail = _clip(-g.k_aileron * u.crosswind * fade - g.k_phi * u.phi - g.k_p * u.p,
                    math.radians(g.aileron_max_deg))
        return nw, rud, ail

    def brake(self, u, dt):
        """Brake 0..1 of the rollout: PI on (target deceleration - measured deceleration)."""
        g = self.g
        err = g.decel_mps2 - (-u.accel)
        p = g.k_brake_p * err
        self._brake_i = max(0.0, min(1.0, self._brake_i + g.k_brake_i * err * dt))
        return max(0.0, min(1.0, p + self._brake_i))

    def command(self, phase, u, dt):
        """{name: value} over GROUND_CMD_NAMES (NaN: not overridden) for the phase."""
        g = self.g
        c = dict.fromkeys(GROUND_CMD_NAMES, NAN)
        thr = NAN
        if phase in (TAKEOFF_ROLL, ROTATE, CLIMB_OUT, GO_AROUND):
            thr = g.takeoff_power
        elif phase in (FLARE, ROLLOUT, STOPPED) or (
                phase == APPROACH and u.height_m <= self.retard_height_m):
            thr = g.idle
        c['throttle_left'] = c['throttle_right'] = thr
        if phase in (TAKEOFF_ROLL, ROTATE, CLIMB_OUT):
            c['flaps'] = self.flaps['takeoff']
        elif phase in (APPROACH, FLARE, ROLLOUT, STOPPED):
            c['flaps'] = self.flaps['landing']
        elif phase == GO_AROUND:
            c['flaps'] = self.flaps['go_around']
        if phase == FLARE and u.height_m <= g.decrab_height_m:   # decrab: onto the runway's
            c['rudder'] = _clip(g.k_decrab * u.heading_err + g.k_decrab_r * u.r,
                                math.radians(g.rudder_max_deg))
            if g.decrab_wings_level:
                c['aileron'] = _clip(-g.decrab_k_phi * u.phi - g.decrab_k_p * u.p,
                                     math.radians(g.aileron_max_deg))
        if phase not in GROUND_PHASES:
            self._brake_i = 0.0
            return c
        nw, rud, ail = self.steering(u)
        c['nose_wheel'], c['rudder'], c['aileron'] = nw, rud, ail
        emax = math.radians(g.elevator_max_deg)
        if phase == TAKEOFF_ROLL:
            b, el = 0.0, math.radians(g.elevator_roll_deg)
        elif phase == ROTATE:
            b = 0.0
            el = _clip(g.k_theta * (u.theta - math.radians(g.rotation_pitch_deg)) + g.k_q * u.q,
                       emax)
        elif phase == ROLLOUT:
            b, el = self.brake(u, dt), math.radians(g.elevator_rollout_deg)
        else:                                            # stopped: hold
            b, el = 1.0, math.radians(g.elevator_rollout_deg)
        if phase != ROLLOUT:
            self._brake_i = 0.0
        c['brake_left'] = c['brake_right'] = b
        c['elevator'] = el
        return c
