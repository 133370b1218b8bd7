"""6-DOF rigid-body plant of the DA42-class light twin (flat earth, NED, quaternion attitude).

Equations (docs/plant.md, section "Equations of motion"; Stevens, Lewis & Johnson,
"Aircraft Control and Simulation", 3rd ed., eqs. 1.7-18 to 1.7-21)::

    v_air  = v_b - T_BO wind_ned - gust_b,  omega_aero = omega_b - gust_rates
    m (u_dot, v_dot, w_dot) = F_aero + F_thrust + m T_BO (0, 0, g) - m omega_b x v_b
    I omega_dot = M_aero + M_thrust - omega_b x (I omega_b)
    pos_ned_dot = T_BO^T v_b
    q_dot = 1/2 q (x) (0, p, q, r) + k_q (1 - |q|^2) q        (Hamilton, body -> NED)

v_b is the kinematic (ground-relative) velocity in body axes.  The alphadot terms of lift and
pitching moment are solved in closed form: the lift increment dL = k alphadot acts along the
stability z axis, which changes alphadot by -dL / (m V_xz), so
alphadot = alphadot_0 / (1 + k / (m V_xz)) exactly (no iteration, no lag filter).

Integration: classical RK4 with a fixed step dt; the command and the wind sample are held over
the step (zero-order hold).  Actuators and engines are continuous states of the same ODE.

State vector ``x`` (see ``STATE_NAMES``): position NED [m], body velocity u, v, w [m/s],
quaternion (w, x, y, z), body rates p, q, r [rad/s], elevator, aileron, rudder positions [rad]
and rates [rad/s], throttle lever positions (left, right) [-], engine power states [-], flap
position (fraction of the LDG deflection) [-], nose-wheel steering angle [rad].

Ground contact (docs/plant.md, section "Ground contact"): ``gear.LandingGear`` adds its loads
when the CG is within reach of the ground plane (one comparison in the air: no arithmetic).
"""
import math

import numpy as np

from autoflight_common import frames, isa
from autoflight_common.state import ActuatorCommand, AircraftState, AirData

from .actuators import ServoBank, clamp
from .aero import AeroModel
from .gear import LandingGear
from .propulsion import Propulsion

G = 9.80665                  # constant gravity [m/s^2]
V_AERO_MIN = 1.0             # below this airspeed [m/s] aerodynamic forces are switched off
K_QUAT = 1.0                 # quaternion norm restoring gain [1/s]

STATE_NAMES = ('north', 'east', 'down', 'u', 'v', 'w', 'q0', 'q1', 'q2', 'q3', 'p', 'q', 'r',
               'elevator', 'elevator_rate', 'aileron', 'aileron_rate', 'rudder', 'rudder_rate',
               'lever_left', 'lever_right', 'power_left', 'power_right', 'flap', 'nose_wheel')
N_STATES = len(STATE_NAMES)
assert N_STATES == 25      # _stage and _rk4_combine are written out for 25 entries
IDX = {n: i for i, n in enumerate(STATE_NAMES)}
#: indices of the x_dot entries that depend on the command (PlantModel.command_rates)
U_IDX = (IDX['elevator_rate'], IDX['aileron_rate'], IDX['rudder_rate'], IDX['lever_left'],
         IDX['lever_right'], IDX['flap'], IDX['nose_wheel'])
#: the command tuple u: the five flight channels, then the ground channels
U_NAMES = ('elevator', 'aileron', 'rudder', 'throttle_left', 'throttle_right',
           'flaps', 'brake_left', 'brake_right', 'nose_wheel')

_ZERO3 = (0.0, 0.0, 0.0)


def command_tuple(cmd):
    """The command tuple u (``U_NAMES``) of an ActuatorCommand."""
    return (float(cmd.elevator), float(cmd.aileron), float(cmd.rudder),
            float(cmd.throttle_left), float(cmd.throttle_right), float(cmd.flaps),
            float(cmd.brake_left), float(cmd.brake_right), float(cmd.nose_wheel))


def _float3(v):
    """A wind sample's 3-vector as a tuple of Python floats."""
    return tuple(v.tolist()) if isinstance(v, np.ndarray) else tuple(float(c) for c in v)


def _stage(x, h, k):
    """x + h k for the N_STATES entries (an RK4 stage's argument), written out: three per step,
    where a comprehension over zip costs twice as much."""
    (x0, x1, x2, x3, x4, x5, x6, x7, x8, x9, x10, x11, x12, x13, x14, x15, x16, x17, x18, x19, x20,
     x21, x22, x23, x24) = x
    (k0, k1, k2, k3, k4, k5, k6, k7, k8, k9, k10, k11, k12, k13, k14, k15, k16, k17, k18, k19, k20,
     k21, k22, k23, k24) = k
    return [
        x0 + h * k0, x1 + h * k1, x2 + h * k2, x3 + h * k3, x4 + h * k4, x5 + h * k5, x6 + h * k6,
        x7 + h * k7, x8 + h * k8, x9 + h * k9, x10 + h * k10, x11 + h * k11, x12 + h * k12,
        x13 + h * k13, x14 + h * k14, x15 + h * k15, x16 + h * k16, x17 + h * k17, x18 + h * k18,
        x19 + h * k19, x20 + h * k20, x21 + h * k21, x22 + h * k22, x23 + h * k23, x24 + h * k24]


def _rk4_combine(x, h6, k1, k2, k3, k4):
    """x + h/6 (k1 + 2 (k2 + k3) + k4) (``h6`` = h/6) for the N_STATES entries, written out."""
    (x0, x1, x2, x3, x4, x5, x6, x7, x8, x9, x10, x11, x12, x13, x14, x15, x16, x17, x18, x19, x20,
     x21, x22, x23, x24) = x
    (a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11, a12, a13, a14, a15, a16, a17, a18, a19, a20,
     a21, a22, a23, a24) = k1
    (b0, b1, b2, b3, b4, b5, b6, b7, b8, b9, b10, b11, b12, b13, b14, b15, b16, b17, b18, b19, b20,
     b21, b22, b23, b24) = k2
    (c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11, c12, c13, c14, c15, c16, c17, c18, c19, c20,
     c21, c22, c23, c24) = k3
    (d0, d1, d2, d3, d4, d5, d6, d7, d8, d9, d10, d11, d12, d13, d14, d15, d16, d17, d18, d19, d20,
     d21, d22, d23, d24) = k4
    return [
        x0 + h6 * (a0 + 2.0 * (b0 + c0) + d0), x1 + h6 * (a1 + 2.0 * (b1 + c1) + d1),
        x2 + h6 * (a2 + 2.0 * (b2 + c2) + d2), x3 + h6 * (a3 + 2.0 * (b3 + c3) + d3),
        x4 + h6 * (a4 + 2.0 * (b4 + c4) + d4), x5 + h6 * (a5 + 2.0 * (b5 + c5) + d5),
        x6 + h6 * (a6 + 2.0 * (b6 + c6) + d6), x7 + h6 * (a7 + 2.0 * (b7 + c7) + d7),
        x8 + h6 * (a8 + 2.0 * (b8 + c8) + d8), x9 + h6 * (a9 + 2.0 * (b9 + c9) + d9),
        x10 + h6 * (a10 + 2.0 * (b10 + c10) + d10), x11 + h6 * (a11 + 2.0 * (b11 + c11) + d11),
        x12 + h6 * (a12 + 2.0 * (b12 + c12) + d12), x13 + h6 * (a13 + 2.0 * (b13 + c13) + d13),
        x14 + h6 * (a14 + 2.0 * (b14 + c14) + d14), x15 + h6 * (a15 + 2.0 * (b15 + c15) + d15),
        x16 + h6 * (a16 + 2.0 * (b16 + c16) + d16), x17 + h6 * (a17 + 2.0 * (b17 + c17) + d17),
        x18 + h6 * (a18 + 2.0 * (b18 + c18) + d18), x19 + h6 * (a19 + 2.0 * (b19 + c19) + d19),
        x20 + h6 * (a20 + 2.0 * (b20 + c20) + d20), x21 + h6 * (a21 + 2.0 * (b21 + c21) + d21),
        x22 + h6 * (a22 + 2.0 * (b22 + c22) + d22), x23 + h6 * (a23 + 2.0 * (b23 + c23) + d23),
        x24 + h6 * (a24 + 2.0 * (b24 + c24) + d24)]


class PlantModel:
    """The ODE right-hand side ``x_dot = f(x, u, wind)`` in plain floats."""

    def __init__(self, params, mass_kg=None, ground_alt_m=0.0):
        self.params = params
        self.aero = AeroModel(params)
        self.prop = Propulsion(params)
        self.servo = ServoBank(params)
        self.set_ground_alt(ground_alt_m)
        self.set_mass(params.mass_kg if mass_kg is None else mass_kg)

    def set_ground_alt(self, ground_alt_m):
        """The ground plane's elevation (MSL) [m]: NED down = -ground_alt_m; None: no ground
        (free flight at any altitude: the flight trim and linearisation use that)."""
        if ground_alt_m is None:
            self.gear = LandingGear(self.params, 0.0)
            self.pd_contact = math.inf
            return
        g = float(ground_alt_m)
        if not math.isfinite(g):
            raise ValueError(f'ground_alt_m must be finite, got {ground_alt_m!r}')
        self.gear = LandingGear(self.params, g)
        self.pd_contact = self.gear.pd_contact

    def set_mass(self, mass_kg):
        """Set the mass; inertias scale with it (radii of gyration held constant)."""
        m = float(mass_kg)
        if not (math.isfinite(m) and m > 0.0):
            raise ValueError(f'mass_kg must be a positive finite number, got {mass_kg!r}')
        p = self.params
        s = m / p.mass_kg
        Ixx, Iyy, Izz, Ixz = p.Ixx_kgm2 * s, p.Iyy_kgm2 * s, p.Izz_kgm2 * s, p.Ixz_kgm2 * s
        self.m = m
        self.inertia = (Ixx, Iyy, Izz, Ixz)
        # Stevens & Lewis eq. 1.7-21 (c1..c9)
        Gm = Ixx * Izz - Ixz * Ixz
        self.c1 = ((Iyy - Izz) * Izz - Ixz * Ixz) / Gm
        self.c2 = (Ixx - Iyy + Izz) * Ixz / Gm
        self.c3 = Izz / Gm
        self.c4 = Ixz / Gm
        self.c5 = (Izz - Ixx) / Iyy
        self.c6 = Ixz / Iyy
        self.c7 = 1.0 / Iyy
        self.c8 = (Ixx * (Ixx - Iyy) + Ixz * Ixz) / Gm
        self.c9 = Ixx / Gm

    def command_rates(self, x, u):
        """The entries of ``x_dot`` that depend on the command ``u``: (elevator, aileron,
        rudder accelerations, left, right lever rates, flap rate, nose-wheel rate), at indices
        ``U_IDX`` of the state.  Everything else in ``x_dot`` is a function of ``x``, the wind
        and (on the ground) the brakes of ``u``: Plant.step re-evaluates f then."""
        e_dd, a_dd, r_dd, l_d, r_d = self.servo.command_rates(x, u)
        if len(u) > 5:
            f_d, n_d = self.servo.ground_rates(x[23], x[24], u[5], u[8])
        else:
            f_d, n_d = self.servo.ground_rates(x[23], x[24], 0.0, 0.0)
        return e_dd, a_dd, r_dd, l_d, r_d, f_d, n_d

    def deriv(self, x, u, wind_ned=_ZERO3, gust_b=_ZERO3, gust_pqr=_ZERO3, aux=False):
        """State derivative (list) for state ``x`` and command ``u`` =
        (elevator, aileron, rudder, throttle_left, throttle_right[, flaps, brake_left,
        brake_right, nose_wheel]) (``U_NAMES``; the ground channels 0 when absent).  With
        ``aux=True`` returns ``(x_dot, info)`` where info holds the air data, forces and
        thrusts (and ``struts``: the strut compressions [m]).

        Plain floats throughout (RK4 evaluates this four times per step)."""
        (pn, pe, pd, ub, vb, wb, q0, q1, q2, q3, P, Q, R,
         de, ded, da, dad, dr, drd, lvl, lvr, pwl, pwr, flp, nw) = x
        (t00, t01, t02), (t10, t11, t12), (t20, t21, t22) = \
            frames.T_BO_from_quat_f((q0, q1, q2, q3))
        wn, we, wd = wind_ned
        wbx = t00 * wn + t01 * we + t02 * wd
        wby = t10 * wn + t11 * we + t12 * wd
        wbz = t20 * wn + t21 * we + t22 * wd
        gu, gv, gw = gust_b
        ua = ub - wbx - gu
        va = vb - wby - gv
        wa = wb - wbz - gw
        Vxz2 = ua * ua + wa * wa
        Va = math.sqrt(Vxz2 + va * va)
        Tk, p_st, rho, a_snd = isa.atmosphere(-pd)
        m = self.m
        de_e, da_e, dr_e = self.servo.positions(de, da, dr)
        prop = self.prop
        TL, TR = prop.thrusts(pwl, pwr, Va, rho)

        aero = self.aero
        if Va > V_AERO_MIN:
            alpha = math.atan2(wa, ua)
            beta = math.asin(va / Va)
            gp, gq, gr = gust_pqr
            if flp > 0.0:
                CL, CD, CY, Cl, Cm, Cn = aero.coefficients(
                    alpha, beta, Va, P - gp, Q - gq, R - gr, de_e, da_e, dr_e,
                    1.0 if flp > 1.0 else flp)
            else:
                CL, CD, CY, Cl, Cm, Cn = aero.coefficients(
                    alpha, beta, Va, P - gp, Q - gq, R - gr, de_e, da_e, dr_e)
            qbar = 0.5 * rho * Va * Va
            qS = qbar * aero.S
            ca, sa = math.cos(alpha), math.sin(alpha)
            Xa = qS * (-CD * ca + CL * sa)
            Ya = qS * CY
            Za = qS * (-CD * sa - CL * ca)
            La = qS * aero.b * Cl
            Ma = qS * aero.c * Cm
            Na = qS * aero.b * Cn
        else:
            alpha = beta = qbar = 0.0
            ca, sa = 1.0, 0.0
            Xa = Ya = Za = La = Ma = Na = 0.0
        X = Xa + TL + TR
        N = Na + prop.arm * (TL - TR)

        # translational dynamics in body axes (gravity T_BO (0, 0, g))
        udot = R * vb - Q * wb + X / m + G * t02
        vdot = P * wb - R * ub + Ya / m + G * t12
        wdot = Q * ub - P * vb + Za / m + G * t22

        # landing gear: only when a wheel can reach the ground (in the air: this comparison)
        gear = None
        if pd > self.pd_contact:
            if len(u) > 5:
                gear = self.gear.loads(pd, ub, vb, wb, P, Q, R,
                                       ((t00, t01, t02), (t10, t11, t12), (t20, t21, t22)),
                                       nw, u[6], u[7])
            else:
                gear = self.gear.loads(pd, ub, vb, wb, P, Q, R,
                                       ((t00, t01, t02), (t10, t11, t12), (t20, t21, t22)),
                                       nw, 0.0, 0.0)
            if gear is not None:
                udot += gear[0] / m
                vdot += gear[1] / m
                wdot += gear[2] / m

        # alphadot terms, closed form (see module docstring)
        alphadot = 0.0
        if Va > V_AERO_MIN and Vxz2 > 1e-6:
            uad = udot + (Q * wbz - R * wby)       # air-relative: d/dt(T_BO w) = -omega x w_b
            wad = wdot + (P * wby - Q * wbx)
            ad0 = (ua * wad - wa * uad) / Vxz2
            kad = qS * aero.CLad * aero.c * 0.5 / Va
            alphadot = ad0 / (1.0 + kad / (m * math.sqrt(Vxz2)))
            dL = kad * alphadot
            udot += dL * sa / m
            wdot -= dL * ca / m
            Xa += dL * sa
            Za -= dL * ca
            X += dL * sa
            Ma += qS * aero.c * aero.Cmad * aero.c * 0.5 / Va * alphadot

        if gear is not None:
            La += gear[3]
            Ma += gear[4]
            N += gear[5]

        # rotational dynamics (Stevens & Lewis eq. 1.7-20)
        pdot = (self.c1 * R + self.c2 * P) * Q + self.c3 * La + self.c4 * N
        qdot = self.c5 * P * R - self.c6 * (P * P - R * R) + self.c7 * Ma
        rdot = (self.c8 * P - self.c2 * R) * Q + self.c4 * La + self.c9 * N

        # navigation: pos_dot = T_OB v_b = T_BO^T v_b
        ndot = t00 * ub + t10 * vb + t20 * wb
        edot = t01 * ub + t11 * vb + t21 * wb
        ddot = t02 * ub + t12 * vb + t22 * wb

        # quaternion kinematics, q_dot = 1/2 q (x) (0, omega_b), plus norm restoring term
        kq = K_QUAT * (1.0 - (q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3))
        q0d = 0.5 * (-q1 * P - q2 * Q - q3 * R) + kq * q0
        q1d = 0.5 * (q0 * P + q2 * R - q3 * Q) + kq * q1
        q2d = 0.5 * (q0 * Q - q1 * R + q3 * P) + kq * q2
        q3d = 0.5 * (q0 * R + q1 * Q - q2 * P) + kq * q3

        e_dd, a_dd, r_dd, l_d, r_d = self.servo.command_rates(x, u)
        # flap and nose-wheel rates (0 without a call when both rest at 0, commanded so)
        if len(u) > 5:
            if flp == 0.0 and nw == 0.0 and u[5] < 0.25 and u[8] == 0.0:
                f_d = n_d = 0.0
            else:
                f_d, n_d = self.servo.ground_rates(flp, nw, u[5], u[8])
        elif flp == 0.0 and nw == 0.0:
            f_d = n_d = 0.0
        else:
            f_d, n_d = self.servo.ground_rates(flp, nw, 0.0, 0.0)
        pl_d, pr_d = prop.power_state_rates(pwl, pwr, lvl, lvr)
        xd = [ndot, edot, ddot, udot, vdot, wdot, q0d, q1d, q2d, q3d, pdot, qdot, rdot,
              ded, e_dd, dad, a_dd, drd, r_dd, l_d, r_d, pl_d, pr_d, f_d, n_d]
        if not aux:
            return xd
        if gear is None:
            f_b = (X / m, Ya / m, Za / m)
            struts = _ZERO3
            forces_gear = moments_gear = _ZERO3
        else:
            f_b = ((X + gear[0]) / m, (Ya + gear[1]) / m, (Za + gear[2]) / m)
            struts = gear[6]
            forces_gear, moments_gear = gear[0:3], gear[3:6]
        info = {
            'f_b': f_b, 'struts': struts, 'forces_gear_b': forces_gear,
            'moments_gear_b': moments_gear, 'tas_mps': Va, 'alpha': alpha, 'beta': beta,
            'alphadot': alphadot, 'qbar': qbar, 'rho': rho, 'p_static': p_st, 'T_K': Tk,
            'a_sound': a_snd, 'thrust': (TL, TR), 'v_air_b': (ua, va, wa),
            'forces_aero_b': (Xa, Ya, Za), 'moments_b': (La, Ma, N),
            'T_BO': ((t00, t01, t02), (t10, t11, t12), (t20, t21, t22)),
        }
        return xd, info

    def airspeed(self, x, wind_ned=_ZERO3, gust_b=_ZERO3):
        """True airspeed [m/s] of state ``x`` in the wind sample: ``info['tas_mps']`` of
        :meth:`deriv` (the same arithmetic) without the rest of the derivative."""
        (t00, t01, t02), (t10, t11, t12), (t20, t21, t22) = frames.T_BO_from_quat_f(x[6:10])
        wn, we, wd = wind_ned
        ua = x[3] - (t00 * wn + t01 * we + t02 * wd) - gust_b[0]
        va = x[4] - (t10 * wn + t11 * we + t12 * wd) - gust_b[1]
        wa = x[5] - (t20 * wn + t21 * we + t22 * wd) - gust_b[2]
        return math.sqrt(ua * ua + wa * wa + va * va)


class Plant:
    """Fixed-step RK4 plant with actuators, engines and an optional wind model.

    ``wind`` is a ``plant_sim_node.wind.WindModel`` (or any object with the same
    ``sample(t_s, alt_m, tas_mps) -> (wind_ned, gust_body, gust_rates)``) or None (calm air).
    It is sampled once per step, at the start time of the step, and held over the step.
    """

    def __init__(self, params, dt=0.01, wind=None, ground_alt_m=0.0):
        dt = float(dt)
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f'dt must be a positive finite number, got {dt!r}')
        self.params = params
        self.dt = dt
        self.wind = wind
        self.model = PlantModel(params, ground_alt_m=ground_alt_m)
        self._x = [0.0] * N_STATES
        self._x[IDX['down']] = -1000.0
        self._x[IDX['q0']] = 1.0
        self._k = 0
        self._cmd = (0.0,) * len(U_NAMES)
        self._ws = (_ZERO3, _ZERO3, _ZERO3)
        self._info = None   # deriv's aux info at (x, last command, wind sample), or None
        self._xd = None     # ... and its x_dot (k1 of the next step but for the command)

    # ---------------------------------------------------------------- set-up
    def set_mass(self, mass_kg):
        self.model.set_mass(mass_kg)
        self._info = self._xd = None

    @property
    def mass_kg(self):
        return self.model.m

    @property
    def ground_alt_m(self):
        return self.model.gear.ground_alt_m

    def _sample_wind(self, tas_mps):
        if self.wind is None:
            self._ws = (_ZERO3, _ZERO3, _ZERO3)
            return
        w, g, gr = self.wind.sample(self.t_s, -self._x[2], tas_mps)
        self._ws = (_float3(w), _float3(g), _float3(gr))

    def reset(self, trim_point, pos_ned=(0.0, 0.0, -1000.0), psi=0.0, align_course_with_gust=False):
        """Start from a trim point at ``pos_ned`` with heading ``psi`` [rad], t_s = 0.

        The trim's air-relative velocity is kept: with wind, the ground velocity is
        T_OB v_air + wind_ned (+ gust), so airspeed, alpha and beta start at their trim values.
        ``align_course_with_gust``: the heading is turned so that the initial ground course is
        the one ``psi`` gives in the mean wind alone (a start "established on the leg" inside the
        gust field; otherwise the first gust sample is a course error at t = 0).
        """
        tp = trim_point
        if abs(tp.mass_kg - self.model.m) > 1e-9:
            self.model.set_mass(tp.mass_kg)
        x = [float(v) for v in tp.x]
        x[0:3] = [float(v) for v in pos_ned]
        psi_t, theta, phi = frames.euler_from_quat(tp.x[6:10])
        x[6:10] = [float(v) for v in frames.quat_from_euler(psi_t + psi, theta, phi)]
        self._x = x
        self._k = 0
        self._cmd = command_tuple(tp.command)
        if self.wind is not None and hasattr(self.wind, 'reset'):
            self.wind.reset()
        self._sample_wind(tp.tas_mps)
        wind_ned, gust_b, _ = self._ws
        if align_course_with_gust and any(g != 0.0 for g in gust_b):
            v_air = np.array([float(v) for v in x[3:6]])
            w = np.asarray(wind_ned, dtype=float)
            g0 = frames.T_BO_from_quat(x[6:10]).T @ v_air + w
            target = math.atan2(g0[1], g0[0])
            gb = np.asarray(gust_b, dtype=float)        # body axes: the same for any heading
            for _ in range(4):
                g1 = frames.T_BO_from_quat(x[6:10]).T @ (v_air + gb) + w
                d = frames.wrap_pi(math.atan2(g1[1], g1[0]) - target)
                ps, th, ph = frames.euler_from_quat(x[6:10])
                x[6:10] = [float(v) for v in frames.quat_from_euler(ps - d, th, ph)]
        if not tp.extra.get('on_ground', False):     # on the gear the start is at rest
            T = frames.T_BO_from_quat(x[6:10])
            w_b = T @ np.asarray(wind_ned, dtype=float)
            for i in range(3):
                x[3 + i] += float(w_b[i]) + gust_b[i]
        self._info = self._xd = None

    def set_state(self, x):
        """Overwrite the full state vector (length N_STATES)."""
        x = [float(v) for v in x]
        if len(x) != N_STATES or not all(math.isfinite(v) for v in x):
            raise ValueError(f'state vector must hold {N_STATES} finite numbers')
        self._x = x
        self._info = self._xd = None

    # ---------------------------------------------------------------- stepping
    def step(self, cmd):
        """Advance one step dt holding ``cmd`` (ActuatorCommand) and the current wind sample."""
        u = command_tuple(cmd)
        isf = math.isfinite
        if not (isf(u[0]) and isf(u[1]) and isf(u[2]) and isf(u[3]) and isf(u[4]) and isf(u[5])
                and isf(u[6]) and isf(u[7]) and isf(u[8])):
            raise ValueError(f'actuator command must be finite, got {u}')
        model = self.model
        f = model.deriv
        wn, gb, gr = self._ws
        h = self.dt
        h2 = 0.5 * h
        x = self._x
        if self._xd is not None and (x[2] <= model.pd_contact or u[6:8] == self._cmd[6:8]):
            # the outputs of this step evaluated f at (x, last command, this wind sample):
            # k1 differs from that x_dot only in the command's entries (and, on the ground,
            # in the brakes': then f is evaluated again)
            k1 = self._xd
            k1[14], k1[16], k1[18], k1[19], k1[20], k1[23], k1[24] = model.command_rates(x, u)
        else:
            k1 = f(x, u, wn, gb, gr)
        k2 = f(_stage(x, h2, k1), u, wn, gb, gr)
        k3 = f(_stage(x, h2, k2), u, wn, gb, gr)
        k4 = f(_stage(x, h, k3), u, wn, gb, gr)
        x = self._x = _rk4_combine(x, h / 6.0, k1, k2, k3, k4)
        self._cmd = u
        self._k += 1
        self._info = self._xd = None
        if self.wind is not None:
            # the wind model's airspeed: at the new state in the previous wind sample
            self._sample_wind(model.airspeed(x, wn, gb))

    def run(self, cmd, duration_s):
        """Step ``round(duration_s / dt)`` times with a constant command."""
        for _ in range(int(round(duration_s / self.dt))):
            self.step(cmd)

    # ---------------------------------------------------------------- outputs
    def _aux(self):
        if self._info is None:
            wn, gb, gr = self._ws
            self._xd, self._info = self.model.deriv(self._x, self._cmd, wn, gb, gr, aux=True)
        return self._info

    @property
    def t_s(self):
        return self._k * self.dt

    @property
    def x(self):
        return np.array(self._x)

    @property
    def state(self):
        x = self._x
        info = self._aux()
        v_ned = frames.mat_T_vec(info['T_BO'], x[3:6])
        q0, q1, q2, q3 = x[6:10]
        n = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
        q = (q0 / n, q1 / n, q2 / n, q3 / n)
        a = np.array((*x[0:3], *v_ned, *q, *x[10:13], *info['f_b']))     # one array, 5 views
        return AircraftState(t_s=self.t_s, pos_ned=a[0:3], vel_ned=a[3:6], quat=a[6:10],
                             omega_b=a[10:13], f_b=a[13:16], euler=frames.euler_from_quat(q))

    @property
    def air_data(self):
        i = self._aux()
        alt = -self._x[2]
        return AirData(t_s=self.t_s, tas_mps=i['tas_mps'], cas_mps=isa.cas_from_tas(i['tas_mps'], alt),
                       alpha_rad=i['alpha'], beta_rad=i['beta'], dynamic_pressure_pa=i['qbar'],
                       static_pressure_pa=i['p_static'], density_kgpm3=i['rho'],
                       temperature_k=i['T_K'])

    @property
    def actuators(self):
        """Actual surface positions (at the stops at most), throttle lever positions, and the
        ground channels: the flap position on the lever's scale (0 UP, 0.5 APP, 1 LDG at the
        detents, linear in the deflection between them), the brakes as commanded, the
        nose-wheel angle [rad]."""
        x = self._x
        de, da, dr = self.model.servo.positions(x[13], x[15], x[17])
        u = self._cmd
        f, a = clamp(x[23], 0.0, 1.0), self.model.servo.flap_app
        flaps = 0.5 * f / a if f <= a else 0.5 + 0.5 * (f - a) / (1.0 - a)
        return ActuatorCommand(elevator=de, aileron=da, rudder=dr,
                               throttle_left=clamp(x[19], 0.0, 1.0),
                               throttle_right=clamp(x[20], 0.0, 1.0),
                               flaps=flaps, brake_left=clamp(u[6], 0.0, 1.0),
                               brake_right=clamp(u[7], 0.0, 1.0), nose_wheel=x[24])

    @property
    def flap_deg(self):
        """Flap deflection [deg]."""
        return clamp(self._x[23], 0.0, 1.0) * self.params.flap_ldg_deg

    @property
    def struts_m(self):
        """(nose, left, right) strut compressions [m], 0 when the wheel is not in contact."""
        return self._aux()['struts']

    @property
    def on_ground(self):
        """A wheel touches the ground."""
        return any(d > 0.0 for d in self.struts_m)

    @property
    def engine_power_state(self):
        """(left, right) engine power states 0..1 (fraction of the power available)."""
        return self._x[21], self._x[22]

    @property
    def thrust_n(self):
        """(left, right) thrust [N]."""
        return self._aux()['thrust']

    @property
    def wind_ned(self):
        """Steady wind of the current sample in NED [m/s]."""
        return np.array(self._ws[0])

    @property
    def gust(self):
        """(gust_body [m/s], gust_rates [rad/s]) of the current sample."""
        return np.array(self._ws[1]), np.array(self._ws[2])
