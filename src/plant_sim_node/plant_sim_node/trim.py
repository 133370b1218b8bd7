"""Wings-level steady trim (level flight or a steady climb/descent) of the plant.

Unknowns: angle of attack alpha, elevator and throttle (both levers equal); aileron = rudder =
beta = phi = 0 by symmetry.  Residual: body accelerations u_dot, w_dot, q_dot of the full plant
derivative (so the trim is exact for the simulated model, alphadot terms included), solved with
``scipy.optimize.least_squares``.  theta = alpha + gamma.
"""
from dataclasses import dataclass, field
import math

import numpy as np

from autoflight_common import frames, isa
from autoflight_common.state import ActuatorCommand

from .dynamics import IDX, N_STATES, G, PlantModel
from autoflight_common.params import finite_float

RESIDUAL_TOL = 1e-6
V_MIN_TRIM = 5.0          # [m/s]


@dataclass
class TrimPoint:
    tas_mps: float
    alt_m: float
    mass_kg: float
    gamma_rad: float
    alpha: float
    theta: float
    elevator: float
    aileron: float
    rudder: float
    throttle: float
    command: ActuatorCommand
    x: np.ndarray              # full plant state (actuators and engines at steady state)
    residual: float            # max |u_dot, v_dot, w_dot, p_dot, q_dot, r_dot|
    CL: float = 0.0
    thrust_n: float = 0.0      # per engine
    cas_mps: float = 0.0
    extra: dict = field(default_factory=dict)


def trim_state(alpha, elevator, throttle, tas_mps, alt_m, gamma_rad=0.0):
    """Full plant state vector of wings-level flight at heading 0 with the given trim values."""
    x = [0.0] * N_STATES
    x[IDX['down']] = -alt_m
    x[IDX['u']] = tas_mps * math.cos(alpha)
    x[IDX['w']] = tas_mps * math.sin(alpha)
    x[6:10] = [float(v) for v in frames.quat_from_euler(0.0, alpha + gamma_rad, 0.0)]
    x[IDX['elevator']] = elevator
    x[IDX['lever_left']] = x[IDX['lever_right']] = throttle
    x[IDX['power_left']] = x[IDX['power_right']] = throttle
    return x


def _num(name, v):
    return finite_float(v, f'trim_level: {name}', ValueError)


def trim_level(params, tas_mps, alt_m, mass_kg=None, gamma_rad=0.0):
    """Trim at true airspeed ``tas_mps``, altitude ``alt_m``, mass (default: params.mass_kg)
    and flight-path angle ``gamma_rad`` (0: level).  Raises ValueError if no trim exists."""
    V = _num('tas_mps', tas_mps)
    h = _num('alt_m', alt_m)
    gam = _num('gamma_rad', gamma_rad)
    m = params.mass_kg if mass_kg is None else _num('mass_kg', mass_kg)
    if V <= V_MIN_TRIM:
        raise ValueError(f'trim_level: tas_mps must be > {V_MIN_TRIM} m/s, got {V}')
    if m <= 0.0:
        raise ValueError(f'trim_level: mass_kg must be > 0, got {m}')
    if abs(gam) > math.radians(30.0):
        raise ValueError(f'trim_level: |gamma_rad| must be <= 30 deg, got {math.degrees(gam):.1f} deg')
    model = PlantModel(params, m, ground_alt_m=None)      # free flight: no ground plane
    aero, prop = model.aero, model.prop
    rho = isa.density(h)
    qS = 0.5 * rho * V * V * params.wing_area_m2
    CLmax, a_clmax = aero.cl_max()
    CL_req = m * G * math.cos(gam) / qS
    if CL_req > CLmax:
        Vs = math.sqrt(2.0 * m * G * math.cos(gam) / (rho * params.wing_area_m2 * CLmax))
        raise ValueError(
            f'trim_level: no trim at {V:.2f} m/s TAS, {h:.0f} m, {m:.0f} kg: required CL '
            f'{CL_req:.3f} exceeds CLmax {CLmax:.3f} (1-g stall speed {Vs:.2f} m/s TAS)')

    u0 = (0.0, 0.0, 0.0, 0.0, 0.0)

    def resid(z):
        a, de, th = z
        xd = model.deriv(trim_state(a, de, th, V, h, gam), u0)
        return [xd[3], xd[5], xd[11]]

    a0 = min((CL_req - params.CL0) / params.CL_alpha, 0.95 * a_clmax)
    de0 = -(params.Cm0 + params.Cm_alpha * a0) / params.Cm_de
    CD = params.CD0 + params.k_induced * CL_req ** 2
    th0 = (qS * CD + m * G * math.sin(gam)) / (2.0 * prop.thrust_per_power_state(V, rho))
    lo = [math.radians(-15.0), math.radians(-45.0), -2.0]
    hi = [a_clmax, math.radians(45.0), 5.0]
    z0 = [min(max(v, l + 1e-6), u - 1e-6) for v, l, u in zip((a0, de0, th0), lo, hi)]
    from scipy.optimize import least_squares    # (here: ~0.5 s of import a runner needs not)
    sol = least_squares(resid, z0, bounds=(lo, hi), xtol=1e-15, ftol=1e-15, gtol=1e-15,
                        max_nfev=500)
    a, de, th = (float(v) for v in sol.x)
    x = trim_state(a, de, th, V, h, gam)
    xd, info = model.deriv(x, (de, 0.0, 0.0, th, th), aux=True)
    res = max(abs(xd[i]) for i in (3, 4, 5, 10, 11, 12))
    if res > RESIDUAL_TOL:
        raise ValueError(
            f'trim_level: no trim at {V:.2f} m/s TAS, {h:.0f} m, {m:.0f} kg, gamma '
            f'{math.degrees(gam):.2f} deg (residual {res:.2e}; alpha {math.degrees(a):.2f} deg, '
            f'elevator {math.degrees(de):.2f} deg, throttle {th:.3f})')
    (elo, ehi), _, _ = params.surface_limits_rad()
    if not elo <= de <= ehi:
        raise ValueError(
            f'trim_level: no trim at {V:.2f} m/s TAS: elevator {math.degrees(de):.2f} deg '
            f'outside its limits [{params.elevator_min_deg}, {params.elevator_max_deg}] deg')
    if th > 1.0:
        raise ValueError(
            f'trim_level: no trim at {V:.2f} m/s TAS, {h:.0f} m, gamma {math.degrees(gam):.2f} deg: '
            f'needs throttle {th:.3f} > 1 (drag exceeds maximum thrust)')
    if th < 0.0:
        raise ValueError(
            f'trim_level: no trim at {V:.2f} m/s TAS, {h:.0f} m, gamma {math.degrees(gam):.2f} deg: '
            f'needs throttle {th:.3f} < 0 (descent too steep for idle thrust)')
    cmd = ActuatorCommand(elevator=de, aileron=0.0, rudder=0.0, throttle_left=th, throttle_right=th)
    CLst = aero.lift_static(a)[0] + params.CL_de * de
    return TrimPoint(tas_mps=V, alt_m=h, mass_kg=m, gamma_rad=gam, alpha=a, theta=a + gam,
                     elevator=de, aileron=0.0, rudder=0.0, throttle=th, command=cmd,
                     x=np.array(x), residual=res, CL=CLst, thrust_n=info['thrust'][0],
                     cas_mps=isa.cas_from_tas(V, h),
                     extra={'CL_max': CLmax, 'alpha_CL_max': a_clmax, 'nfev': sol.nfev})



def trim_on_ground(params, ground_alt_m, mass_kg=None):
    """Static equilibrium at rest on the landing gear on the ground plane at ``ground_alt_m``
    (MSL), heading 0, engines idle, flaps UP, brakes set.

    Unknowns: the CG's down position and the pitch attitude (the strut compressions follow);
    residual: w_dot and q_dot of the full plant derivative (zero speed: no aerodynamics; the
    normal loads are vertical, so u_dot = 0 at any pitch), ``scipy.optimize.least_squares``.
    ``extra`` holds ``on_ground`` (True: Plant.reset adds no wind to the velocity),
    ``ground_alt_m``, ``struts`` (nose, left, right compressions [m]) and ``loads`` (normal
    loads [N])."""
    g_alt = finite_float(ground_alt_m, 'trim_on_ground: ground_alt_m', ValueError)
    m = params.mass_kg if mass_kg is None else finite_float(mass_kg, 'trim_on_ground: mass_kg',
                                                           ValueError)
    if m <= 0.0:
        raise ValueError(f'trim_on_ground: mass_kg must be > 0, got {m}')
    model = PlantModel(params, m, ground_alt_m=g_alt)
    gear = model.gear
    u0 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0)

    def state(z):
        h, th = z
        x = [0.0] * N_STATES
        x[IDX['down']] = -g_alt - h
        x[6:10] = [float(v) for v in frames.quat_from_euler(0.0, th, 0.0)]
        return x

    def resid(z):
        xd = model.deriv(state(z), u0)
        return [xd[5], xd[11]]

    h0 = params.gear_z_m - G / (2.0 * math.pi * params.gear_freq_hz) ** 2
    from scipy.optimize import least_squares
    sol = least_squares(resid, [h0, 0.0], xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=500)
    x = state(sol.x)
    xd, info = model.deriv(x, u0, aux=True)
    res = max(abs(xd[i]) for i in (3, 4, 5, 10, 11, 12))
    struts = tuple(float(v) for v in info['struts'])
    if res > RESIDUAL_TOL or not all(d > 0.0 for d in struts):
        raise ValueError(f'trim_on_ground: no static equilibrium on the gear (residual {res:.2e}, '
                         f'struts {struts})')
    loads = tuple(k * d for k, d in zip(gear.k, struts))
    theta = float(sol.x[1])
    cmd = ActuatorCommand(brake_left=1.0, brake_right=1.0)
    return TrimPoint(tas_mps=0.0, alt_m=-x[IDX['down']], mass_kg=m, gamma_rad=0.0, alpha=0.0,
                     theta=theta, elevator=0.0, aileron=0.0, rudder=0.0, throttle=0.0,
                     command=cmd, x=np.array(x), residual=res, CL=0.0, thrust_n=0.0,
                     cas_mps=0.0,
                     extra={'on_ground': True, 'ground_alt_m': g_alt, 'struts': struts,
                            'loads': loads, 'nose_share': loads[0] / sum(loads),
                            'nfev': sol.nfev})
