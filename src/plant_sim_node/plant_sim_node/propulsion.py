"""Two turbocharged diesel engines (Austro AE300 class) with constant-speed propellers.

Per engine (docs/plant.md, section "Propulsion")::

    P_avail(rho) = P_max * min(1, (rho / rho_crit)^n)      rho_crit = ISA density at h_crit
    P            = pi * P_avail(rho)                        pi: engine power state 0..1
    T            = eta * P / sqrt(V^2 + V_s^2)              static thrust T0 = eta P / V_s
    d pi / dt    = (lever - pi) / tau_e                     first-order spool-up

The thrust lines are parallel to the body x axis, through the height of the centre of gravity,
at y = -arm (left) and y = +arm (right): a thrust difference gives the yawing moment
N = arm (T_left - T_right) (left engine pushing yaws the nose right).
"""
import math

from autoflight_common import isa


class Propulsion:
    def __init__(self, params):
        p = params
        self.P_max = p.engine_power_max_w
        self.eta = p.prop_efficiency
        self.Vs2 = p.prop_v_static_mps ** 2
        self.tau = p.engine_tau_s
        self.arm = p.engine_arm_y_m
        self.rho_crit = isa.density(p.engine_critical_alt_m)
        self.n = p.power_lapse_exponent

    def power_available(self, rho):
        """Rated power available per engine [W] at air density rho [kg/m^3]."""
        r = rho / self.rho_crit
        return self.P_max if r >= 1.0 else self.P_max * r ** self.n

    def thrust(self, power_state, V, rho):
        """Thrust of one engine [N] at power state 0..1 and airspeed V [m/s]."""
        if power_state <= 0.0:
            return 0.0
        return self.eta * power_state * self.power_available(rho) / math.sqrt(V * V + self.Vs2)

    def thrust_per_power_state(self, V, rho):
        """dT/d(power_state) [N] (thrust is linear in the power state)."""
        return self.eta * self.power_available(rho) / math.sqrt(V * V + self.Vs2)

    def thrusts(self, power_left, power_right, V, rho):
        """(left, right) thrust [N]: ``thrust`` of both engines, the power available and the
        propeller speed term computed once."""
        r = rho / self.rho_crit
        pa = self.P_max if r >= 1.0 else self.P_max * r ** self.n
        sq = math.sqrt(V * V + self.Vs2)
        eta = self.eta
        return (0.0 if power_left <= 0.0 else eta * power_left * pa / sq,
                0.0 if power_right <= 0.0 else eta * power_right * pa / sq)

    def power_state_rates(self, power_left, power_right, lever_left, lever_right):
        """(left, right) d(power_state)/dt [1/s]: ``power_state_rate`` of both engines."""
        tau = self.tau
        ll = 0.0 if lever_left < 0.0 else (1.0 if lever_left > 1.0 else lever_left)
        lr = 0.0 if lever_right < 0.0 else (1.0 if lever_right > 1.0 else lever_right)
        return (ll - power_left) / tau, (lr - power_right) / tau

    def power_state_rate(self, power_state, lever):
        """d(power_state)/dt [1/s] for a lever position 0..1."""
        lv = 0.0 if lever < 0.0 else (1.0 if lever > 1.0 else lever)
        return (lv - power_state) / self.tau
