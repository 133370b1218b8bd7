"""Trim of a JSBSim aircraft (ROS-free): ``trim_jsbsim``, a straight steady trim by
``scipy.optimize.least_squares`` on JSBSim's accelerations (``jsbsim_adapter.JSBSimModel``).

For the trim (and the linearisation) the c310's constant-speed propellers are put in fixed-pitch
mode (``constant-speed-mode = 0``) with the blade angle as a trim unknown that holds the
governed rpm: JSBSim's steady-state search marches with 0.5-s steps, which makes the governor
collapse (JSBSim issue #1440). In flight the governor is on again (``jsbsim_plant``).
"""
import math

import numpy as np
from scipy.optimize import least_squares

from autoflight_common import frames
from autoflight_common.params import finite_float
from autoflight_common.state import ActuatorCommand

from .jsbsim_adapter import FT, LBF, JSBSimModel, shared_model
from .trim import TrimPoint

RESIDUAL_TOL = 1e-6


def _num(name, v):
    return finite_float(v, f'trim_jsbsim: {name}', ValueError)


def _rpm_target(m):
    lo, hi = 700.0, 2700.0          # propC10v minrpm / maxrpm (c310)
    return lo + (hi - lo) * float(m.p['advance_cmd_norm'])


def trim_jsbsim(aircraft, tas_mps, alt_m, mass_kg=None, gamma_rad=0.0):
    """Straight, wings-level steady trim of a JSBSim aircraft at true airspeed ``tas_mps``,
    altitude ``alt_m`` MSL, flight-path angle ``gamma_rad``, track north.

    Unknowns: theta, heading relative to the track (sideslip), elevator, aileron, rudder,
    throttle (and for constant-speed propellers the blade angle that holds the governed rpm);
    residuals: u, v, w, p, q, r accelerations of JSBSim (and rpm). Returns a ``TrimPoint``;
    ``extra`` holds beta, phi, psi (heading - track), blade angle, rpm and the aircraft name.
    Raises ValueError if no trim exists."""
    m = shared_model(aircraft, mass_kg)
    V = _num('tas_mps', tas_mps)
    h = _num('alt_m', alt_m)
    gam = _num('gamma_rad', gamma_rad)
    if V <= 10.0:
        raise ValueError(f'trim_jsbsim: tas_mps must be > 10 m/s, got {V}')
    cs = m.info['constant_speed']
    v_ned = np.array([V * math.cos(gam), 0.0, -V * math.sin(gam)])
    rpm_t = _rpm_target(m) if cs else None

    def evaluate(z):
        th, psi, de, da, dr, thr = z[:6]
        blade = z[6] if cs else None
        euler = (psi, th, 0.0)
        v_b = frames.T_BO(*euler) @ v_ned
        m.evaluate(0.0, 0.0, h, v_b, euler, (0.0, 0.0, 0.0), de, da, dr, thr, blade)

    def resid(z):
        evaluate(z)
        (ud, vd, wd), (pd, qd, rd) = m.accelerations()
        r = [ud, vd, wd, pd, qd, rd]
        if cs:
            r.append((m.rpm()[0] - rpm_t) / 1000.0)
        return r

    (elo, ehi), (alo, ahi), (rlo, rhi) = (m.limits_rad[k] for k in ('elevator', 'aileron', 'rudder'))
    lo = [math.radians(-10), math.radians(-15), elo, alo, rlo, 0.0]
    hi = [math.radians(25), math.radians(15), ehi, ahi, rhi, 1.0]
    z0 = [math.radians(3.0) + gam, 0.0, 0.5 * elo * 0.2, 0.0, 0.0, 0.6]
    if cs:
        lo.append(11.0)
        hi.append(27.0)
        z0.append(19.0)
    z0 = [min(max(v, l + 1e-6), u - 1e-6) for v, l, u in zip(z0, lo, hi)]
    sol = least_squares(resid, z0, bounds=(lo, hi), x_scale='jac', xtol=1e-14, ftol=1e-14,
                        gtol=1e-14, max_nfev=400, diff_step=1e-6)
    z = [float(v) for v in sol.x]
    r = resid(z)
    res = max(abs(v) for v in r[:6])
    th, psi, de, da, dr, thr = z[:6]
    blade = z[6] if cs else None
    alpha = float(m.f['aero/alpha-rad'])
    beta = float(m.f['aero/beta-rad'])
    msg = (f'trim_jsbsim: no trim of {aircraft} at {V:.2f} m/s TAS, {h:.0f} m, '
           f'gamma {math.degrees(gam):.2f} deg (residual {res:.2e}; theta {math.degrees(th):.2f} '
           f'deg, elevator {math.degrees(de):.2f} deg, throttle {thr:.3f})')
    if res > RESIDUAL_TOL or (cs and abs(r[6]) > 1e-3):
        raise ValueError(msg)
    for v, l, u, name in ((de, elo, ehi, 'elevator'), (da, alo, ahi, 'aileron'),
                          (dr, rlo, rhi, 'rudder'), (thr, 0.0, 1.0, 'throttle')):
        if v <= l + 1e-6 or v >= u - 1e-6:
            raise ValueError(msg + f': {name} at its limit')
    cmd = ActuatorCommand(elevator=de, aileron=da, rudder=dr, throttle_left=thr, throttle_right=thr)
    f = m.f
    qS = f['aero/qbar-psf'] * f['metrics/Sw-sqft'] * LBF
    ca, sa = math.cos(alpha), math.sin(alpha)
    lift = (-f['forces/fbz-aero-lbs'] * ca + f['forces/fbx-aero-lbs'] * sa) * LBF
    CL = lift / qS if qS > 0 else 0.0
    x = np.array([V, alpha, beta, 0.0, 0.0, 0.0, 0.0, th, psi, de, da, dr, thr])
    return TrimPoint(tas_mps=V, alt_m=h, mass_kg=m.mass_kg, gamma_rad=gam, alpha=alpha, theta=th,
                     elevator=de, aileron=da, rudder=dr, throttle=thr, command=cmd, x=x,
                     residual=res, CL=CL, thrust_n=m.thrust_n()[0],
                     cas_mps=f['velocities/vc-fps'] * FT,
                     extra={'aircraft': aircraft, 'beta': beta, 'phi': 0.0, 'psi': psi,
                            'blade_deg': blade, 'rpm': m.rpm(), 'nfev': sol.nfev,
                            'x_names': ('V', 'alpha', 'beta', 'p', 'q', 'r', 'phi', 'theta',
                                        'psi', 'elevator', 'aileron', 'rudder', 'throttle')})



#: the settling of ``trim_jsbsim_on_ground``: at most this long [s], done when the speeds are
#: below these (after at least GROUND_SETTLE_MIN_S)
GROUND_SETTLE_MAX_S = 30.0
GROUND_SETTLE_MIN_S = 3.0
GROUND_REST_MPS = 1e-4
GROUND_REST_RADPS = 1e-4
GROUND_SETTLE_DT_S = 0.01
#: the blade angle [deg] the c310's constant-speed propellers are started at on the ground (the
#: fine-pitch stop, propC10v minpitch): JSBSim's steady-state start with the governor on at
#: rest drives the blades to the coarse stop and stalls the engines
FINE_PITCH_DEG = 11.0


def trim_jsbsim_on_ground(aircraft, ground_alt_m, mass_kg=None):
    """The aircraft at rest on its gear on flat terrain at ``ground_alt_m`` MSL, engines
    running at idle (throttle 0, mixture ``mixture_cmd_norm``, magnetos both, by JSBSim's
    ``propulsion/set-running``; constant-speed propellers started at ``FINE_PITCH_DEG``, then
    governed), brakes on, flaps up, nose wheel straight, retractable gear
    down, heading north.

    The static equilibrium is found by letting JSBSim settle it: the CG is put at the height
    where the lowest wheel touches (wings level, theta 0), brakes on, and the model runs until
    the speeds and rates are ~0 (``GROUND_SETTLE_*``). The returned ``TrimPoint`` has
    ``alt_m`` = the settled CG altitude MSL (start with ``pos_ned`` down = ``-alt_m``),
    ``theta`` and ``extra['phi']`` the settled attitude, ``tas_mps`` 0, the command (brakes 1)
    in ``command``; ``extra``: ``ground`` True, ``ground_alt_m``, ``h_cg_agl_m``, ``struts_m``
    (nose, left, right compressions), ``settle_s`` and the aircraft name. ``residual`` is the
    largest |acceleration| left at the end. Raises ValueError if the model has no nose gear and
    two mains, or does not come to rest."""
    hg = _num('ground_alt_m', ground_alt_m)
    # a model of its own, fresh each call: the settling burns fuel and warms the engines, which
    # would leave the shared air-trim model (and the next ground trim) changed
    m = JSBSimModel(aircraft, dt=GROUND_SETTLE_DT_S)
    if mass_kg is not None:
        m.set_mass(mass_kg)
    if m.gear is None:
        raise ValueError(f'trim_jsbsim_on_ground: {aircraft} has no nose gear and two mains')
    f = m.f
    cmd = ActuatorCommand(brake_left=1.0, brake_right=1.0)
    m.set_terrain(hg)
    m.set_gear_down(True)
    blade = FINE_PITCH_DEG if m.info['constant_speed'] else None
    m.set_controls(0.0, 0.0, 0.0, [0.0] * m.n_eng)
    m.set_ground_controls(cmd.flaps, cmd.brake_left, cmd.brake_right, cmd.nose_wheel)
    m.set_wind((0.0, 0.0, 0.0))
    saved_turb = f['atmosphere/turb-type']
    f['atmosphere/turb-type'] = 0
    try:
        m.set_ic(0.0, 0.0, hg + m.touch_height_m() + 0.001, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                 (0.0, 0.0, 0.0))
        m.fixed_pitch(blade)            # start at the fine-pitch stop, then the governor
        m.start_engines([0.0] * m.n_eng)
        m.fixed_pitch(None)
        dt = f.get_delta_t()
        n_min, n_max = int(round(GROUND_SETTLE_MIN_S / dt)), int(round(GROUND_SETTLE_MAX_S / dt))
        k = 0
        while k < n_max:
            f.run()
            k += 1
            if k >= n_min and k % 10 == 0:
                if (max(abs(v) for v in m.vel_ned()) < GROUND_REST_MPS
                        and max(abs(v) for v in m.pqr()) < GROUND_REST_RADPS):
                    break
        else:
            raise ValueError(f'trim_jsbsim_on_ground: {aircraft} not at rest after '
                             f'{GROUND_SETTLE_MAX_S:.0f} s (v {m.vel_ned()}, pqr {m.pqr()})')
        running = [f[f'propulsion/engine[{n}]/set-running'] for n in range(m.n_eng)]
        if not all(running):
            raise ValueError(f'trim_jsbsim_on_ground: {aircraft} engine(s) not running at idle')
        psi, th, phi = m.euler()
        h = -float(m.pos_ned()[2])
        m.converge()
        (ud, vd, wd), (pd, qd, rd) = m.accelerations()
        res = max(abs(v) for v in (ud, vd, wd, pd, qd, rd))
        struts = m.struts_m()
        rpm = m.rpm()
        thrust = m.thrust_n()[0]
    finally:
        f['atmosphere/turb-type'] = saved_turb
    x = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, phi, th, 0.0, 0.0, 0.0, 0.0, 0.0])
    return TrimPoint(tas_mps=0.0, alt_m=h, mass_kg=m.mass_kg, gamma_rad=0.0, alpha=0.0, theta=th,
                     elevator=0.0, aileron=0.0, rudder=0.0, throttle=0.0, command=cmd, x=x,
                     residual=res, CL=0.0, thrust_n=thrust, cas_mps=0.0,
                     extra={'aircraft': aircraft, 'ground': True, 'ground_alt_m': hg,
                            'h_cg_agl_m': h - hg, 'struts_m': struts, 'beta': 0.0, 'phi': phi,
                            'psi': 0.0, 'blade_deg': blade, 'rpm': rpm, 'settle_s': k * dt,
                            'x_names': ('V', 'alpha', 'beta', 'p', 'q', 'r', 'phi', 'theta',
                                        'psi', 'elevator', 'aileron', 'rudder', 'throttle')})
