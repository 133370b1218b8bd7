"""Shared helpers of the inner-loop tests: a hand-made DA42-like linear model and step metrics."""
import math

import numpy as np

G = 9.80665
V0 = 46.3          # ~90 kt
THETA0 = 0.03


def lon_model(V=V0):
    """4-state longitudinal [V, alpha, q, theta], inputs [elevator, throttle],
    outputs [nz, q, alpha, V] (elevator + = trailing edge down = nose down)."""
    Xu, Xa, Zu, Za, Ma, Mq, Zde, Mde = -0.03, 4.0, -0.0045, -1.6, -9.0, -3.0, -0.12, -14.0
    A = np.array([[Xu, Xa, 0, -G], [Zu, Za, 1.0, 0], [0.0, Ma, Mq, 0], [0, 0, 1, 0]])
    B = np.array([[0, 2.0], [Zde, 0], [Mde, 0], [0, 0]])
    C = np.array([[0.0, -V / G * Za, 0, 0], [0, 0, 1, 0], [0, 1, 0, 0], [1, 0, 0, 0]])
    D = np.array([[-V / G * Zde, 0], [0, 0], [0, 0], [0, 0]])
    return A, B, C, D


def lat_model(V=V0, theta=THETA0):
    """4-state lateral [beta, p, r, phi], inputs [aileron, rudder], outputs [ny, p, r, phi]."""
    Yb, Lb, Lp, Lr, Nb, Np, Nr = -0.25, -6.0, -7.0, 1.5, 4.0, -0.3, -0.9
    Lda, Nda, Ndr, Ldr, Ydr = 18.0, -0.6, -4.0, 0.6, 0.06
    a0 = 0.05
    A = np.array([[Yb, math.sin(a0), -math.cos(a0), G / V * math.cos(theta)],
                  [Lb, Lp, Lr, 0], [Nb, Np, Nr, 0], [0, 1, math.tan(theta), 0]])
    B = np.array([[0, Ydr], [Lda, Ldr], [Nda, Ndr], [0, 0]])
    C = np.array([[V / G * Yb, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    D = np.array([[0, V / G * Ydr], [0, 0], [0, 0], [0, 0]])
    return A, B, C, D


def step_metrics(t, y, final):
    """(t90 [s], overshoot fraction) of a step response towards ``final`` from y[0]."""
    y = np.asarray(y, dtype=float)
    d = final - y[0]
    frac = (y - y[0]) / d
    i90 = int(np.argmax(frac >= 0.9)) if np.any(frac >= 0.9) else None
    t90 = float(t[i90]) if i90 is not None else float('inf')
    return t90, max(0.0, float(frac.max()) - 1.0)


# ---------------------------------------------------------------------------
# closed loop on the real nonlinear plant (plant_sim_node core, no ROS)
# ---------------------------------------------------------------------------
AIRCRAFT_YAML = 'src/autoflight_bringup/config/da42.yaml'
GAINS_YAML = 'src/autoflight_bringup/config/da42_inner_loop.yaml'
ALT_M = 1000.0


def repo_path(rel):
    import os
    here = os.path.dirname(os.path.abspath(__file__))
    return os.path.normpath(os.path.join(here, '..', '..', '..', rel))


def load_params():
    from plant_sim_node.aircraft import load_aircraft
    return load_aircraft(repo_path(AIRCRAFT_YAML))


def autothrust_gains(params, cas_kt=90.0, omega=0.3, zeta=0.9):
    """Autothrust PI gains from the linear speed dynamics at cas_kt (per m/s of CAS error)."""
    from autoflight_common import isa
    from autoflight_common.units import KT_TO_MPS
    from autoflight_design.autothrust import design_from_linear
    from plant_sim_node.linearize import linearize
    from plant_sim_node.trim import trim_level
    tas = isa.tas_from_cas(cas_kt * KT_TO_MPS, ALT_M)
    tp = trim_level(params, tas, ALT_M)
    A, B, C, _ = linearize(params, tp).longitudinal()
    return design_from_linear(A, B, C, omega, zeta, tas_per_cas=tas / (cas_kt * KT_TO_MPS))


def run_closed_loop(params, schedule, cas_kt, duration_s, phi_cmd_fn, nz_cmd_fn,
                    cas_cmd_fn=None, at_gains=None, dt=0.01):
    """Trim at cas_kt, then fly the inner loop (+ autothrust) on the nonlinear plant.

    phi_cmd_fn(t), nz_cmd_fn(t, state) and cas_cmd_fn(t) [m/s] (default: hold the trim CAS).
    Returns a dict of arrays: t, phi, theta, nz, nz_cmd, beta, alt, cas, elevator, aileron,
    rudder, throttle.
    """
    from autoflight_common import isa
    from autoflight_common.units import KT_TO_MPS
    from autopilot_node.autothrust import Autothrust
    from inner_loop_node.control import InnerLoop, InnerLoopLimits
    from plant_sim_node.dynamics import Plant
    from plant_sim_node.trim import trim_level
    tas = isa.tas_from_cas(cas_kt * KT_TO_MPS, ALT_M)
    tp = trim_level(params, tas, ALT_M)
    plant = Plant(params, dt=dt)
    plant.reset(tp, pos_ned=(0.0, 0.0, -ALT_M))
    il = InnerLoop(schedule, dt=dt, limits=InnerLoopLimits.from_aircraft(params))
    il.reset(tp.command, plant.state, plant.air_data)
    kp, ki = at_gains if at_gains is not None else autothrust_gains(params)
    at = Autothrust(kp, ki, rate_limit_ps=params.throttle_rate_max_ps)
    at.reset(tp.throttle)
    cas0 = plant.air_data.cas_mps
    cas_cmd_fn = cas_cmd_fn or (lambda t: cas0)
    rows = []
    for k in range(int(round(duration_s / dt))):
        t = k * dt
        s, a = plant.state, plant.air_data
        nzc = nz_cmd_fn(t, s)
        th = at.step(cas_cmd_fn(t), a.cas_mps, dt)
        c = il.step(phi_cmd_fn(t), nzc, s, a, th)
        rows.append((t, s.phi, s.theta, s.nz, nzc, a.beta_rad, s.alt_m, a.cas_mps,
                     c.elevator, c.aileron, c.rudder, th))
        plant.step(c)
    names = ('t', 'phi', 'theta', 'nz', 'nz_cmd', 'beta', 'alt', 'cas', 'elevator', 'aileron',
             'rudder', 'throttle')
    arr = np.array(rows)
    return {n: arr[:, i] for i, n in enumerate(names)}
