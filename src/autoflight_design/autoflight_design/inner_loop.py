"""Inner-loop design from the linearization (paper Sect. 2.3). ROS-free.

Longitudinal: normal load-factor command system, PI on the normalized normal
acceleration with pitch-rate feedback.  LQR on the short-period model
``[alpha, q]`` augmented with the integral of the load-factor error; the state
feedback is converted exactly to feedback of the measured outputs
``[nz, q]`` (alpha is not fed back):  ``K_y = K_x (C - D K_x)^-1``.

Lateral: roll-angle command system, MIMO (aileron, rudder) with feedback of
``[ny, dp, dr, phi]`` (ny = f_y,B/g, dp, dr turn-compensated rates).  Eigenstructure
assignment on the 4-state model ``[beta, p, r, phi]``: the roll-subsidence pole and
the dutch-roll natural frequency are kept, the dutch-roll damping is raised to
``zeta_dr`` and the spiral pole is placed at ``-1``; the eigenvectors are chosen in
the achievable subspaces so that roll and spiral modes carry no sideslip and the
dutch roll no roll angle.  A static prefilter gives unit DC gain phi/phi_cmd with
zero steady lateral specific force.

``design_schedule`` runs this on the plant's trim and linearization over a list of
calibrated airspeeds; ``main`` writes the gain file in ROS parameter format
(``autoflight design-inner-loop --aircraft da42``, or ``python -m autoflight_design.inner_loop``,
or ``ros2 run autoflight_design design_inner_loop``).  The runtime law that flies these gains
is ``inner_loop_node.control``; this module is not part of the flying inner loop.
"""
from dataclasses import dataclass, field
import argparse
import math
from pathlib import Path
import sys

import numpy as np
import scipy.linalg

from autoflight_common.units import G0, KT_TO_MPS
from inner_loop_node.control import GainSchedule, LAT_GAIN_KEYS


# ---------------------------------------------------------------------------
# longitudinal: LQR on the short period + nz integrator
# ---------------------------------------------------------------------------

@dataclass
class LonWeights:
    """Bryson-type LQR scales: the value of each signal that costs 1."""
    nz: float = 0.15          # [g]
    q: float = 0.08           # [rad/s]  pitch damping
    nz_int: float = 0.05      # [g s]    integral of the load-factor error
    elevator: float = math.radians(4.0)   # at the reference airspeed ref_cas_kt
    ref_cas_kt: float = 90.0
    # the elevator scale falls with (ref/V)^exponent: exponent 2 penalizes the control
    # *moment* (proportional to dynamic pressure) instead of the deflection, so that the
    # closed-loop bandwidth stays well below the servo over the whole envelope
    elevator_speed_exponent: float = 2.0

    def at(self, cas_kt):
        f = (self.ref_cas_kt / float(cas_kt)) ** self.elevator_speed_exponent
        return LonWeights(self.nz, self.q, self.nz_int, self.elevator * f, float(cas_kt), 0.0)


@dataclass
class LonDesign:
    k_nz: float               # elevator per g of nz       (u = ... - k_nz*dnz)
    k_q: float                # elevator per rad/s of q    (u = ... - k_q*dq)
    k_i: float                # elevator per g s of the integral of (nz - nz_cmd)
    f_nz: float               # full model-following prefilter part K_y y_ss (NOT used, see docs)
    n_u: float                # steady-state elevator per g of load-factor increment
    K_x: np.ndarray           # state feedback on [alpha, q, x_I]
    poles: np.ndarray         # closed-loop poles of the design model
    open_loop_poles: np.ndarray


def short_period(A, B, C, D):
    """Short-period model from the 4-state longitudinal model.

    States [V, alpha, q, theta] -> [alpha, q]; input elevator; outputs [nz, q].
    """
    A, B, C, D = (np.asarray(M, dtype=float) for M in (A, B, C, D))
    i = [1, 2]
    return A[np.ix_(i, i)], B[i, :1], C[:2][:, i], D[:2, :1]


def lqr(A, B, Q, R, N=None):
    """Continuous LQR with cross term N (x'Qx + u'Ru + 2x'Nu). Returns K, u = -K x."""
    P = scipy.linalg.solve_continuous_are(A, B, Q, R, s=N)
    NT = np.zeros((B.shape[1], A.shape[0])) if N is None else N.T
    return np.linalg.solve(R, B.T @ P + NT)


def design_longitudinal(A_sp, B_sp, C_sp, D_sp, weights=None):
    """LQR nz-command PI design on the short period.

    A_sp, B_sp: [alpha, q], elevator.  C_sp, D_sp: outputs [nz, q].
    Returns :class:`LonDesign`; runtime law (deviations from trim)::

        de = n_u*(nz_cmd - cos Theta) - k_nz*dnz - k_q*dq - k_i*int(nz - nz_cmd)

    (the load-factor command enters through the steady-state elevator feedforward
    ``n_u`` and the integrator only; adding ``f_nz`` would follow the model exactly
    but excites the elevator's direct lift and overshoots, see docs/inner_loop.md)
    """
    w = weights or LonWeights()
    A_sp, B_sp, C_sp, D_sp = (np.atleast_2d(np.asarray(M, dtype=float))
                              for M in (A_sp, B_sp, C_sp, D_sp))
    c_nz, d_nz = C_sp[0:1, :], D_sp[0:1, :]
    # augmented model, x_a = [alpha, q, x_I], x_I' = nz - nz_cmd
    Aa = np.block([[A_sp, np.zeros((2, 1))], [c_nz, np.zeros((1, 1))]])
    Ba = np.vstack([B_sp, d_nz])
    # performance outputs z = [nz, q, x_I] = Cz x_a + Dz u
    Cz = np.vstack([np.hstack([c_nz, [[0.0]]]), [[0.0, 1.0, 0.0]], [[0.0, 0.0, 1.0]]])
    Dz = np.vstack([d_nz, [[0.0]], [[0.0]]])
    Wz = np.diag([1.0 / w.nz ** 2, 1.0 / w.q ** 2, 1.0 / w.nz_int ** 2])
    Q = Cz.T @ Wz @ Cz
    R = np.array([[1.0 / w.elevator ** 2]]) + Dz.T @ Wz @ Dz
    N = Cz.T @ Wz @ Dz
    K = lqr(Aa, Ba, Q, R, N)                      # 1x3
    poles = np.linalg.eigvals(Aa - Ba @ K)
    Kx, KI = K[:, :2], K[0, 2]
    # exact conversion to output feedback on y = [nz, q] = C x + D u
    Ky = Kx @ np.linalg.inv(C_sp - D_sp @ Kx)     # 1x2
    k_i = float((1.0 + Ky @ D_sp)[0, 0] * KI)
    # steady state of the short period for a unit load-factor increment
    M = np.block([[A_sp, B_sp], [c_nz, d_nz]])
    sol = np.linalg.solve(M, np.array([0.0, 0.0, 1.0]))
    x_ss, n_u = sol[:2], float(sol[2])
    y_ss = C_sp @ x_ss + D_sp[:, 0] * n_u          # [1, q_ss]
    f_fb = float((Ky @ y_ss)[0])
    return LonDesign(k_nz=float(Ky[0, 0]), k_q=float(Ky[0, 1]), k_i=k_i, f_nz=f_fb, n_u=n_u,
                     K_x=K, poles=poles, open_loop_poles=np.linalg.eigvals(A_sp))


def lon_design_closed_loop(A_sp, B_sp, C_sp, D_sp, d):
    """Closed loop of the design model under the *output* feedback law (check of the conversion).

    Returns (Acl, Bcl): states [alpha, q, x_I], input dnz_cmd.
    """
    c_nz = C_sp[0:1, :]
    # u = -k_nz nz - k_q q - k_i x_I + n_u r, y = C x + D u
    Ky = np.array([[d.k_nz, d.k_q]])
    s = 1.0 + float((Ky @ D_sp)[0, 0])
    Kx_eff = (Ky @ C_sp) / s
    k_i_eff, f_eff = d.k_i / s, d.n_u / s
    Acl = np.block([[A_sp - B_sp @ Kx_eff, -B_sp * k_i_eff],
                    [c_nz - D_sp[0:1] @ Kx_eff, -D_sp[0:1] * k_i_eff]])
    Bcl = np.vstack([B_sp * f_eff, D_sp[0:1] * f_eff - 1.0])
    return Acl, Bcl


# ---------------------------------------------------------------------------
# lateral: eigenstructure assignment
# ---------------------------------------------------------------------------

@dataclass
class LatDesign:
    K_y: np.ndarray            # 2x4 feedback on [ny, dp, dr, phi]; u = -K_y y + F phi_cmd
    F: np.ndarray              # 2   static prefilter
    K_x: np.ndarray            # 2x4 equivalent state feedback on [beta, p, r, phi]
    poles: np.ndarray          # achieved closed-loop poles
    desired_poles: np.ndarray  # [roll, spiral, dr, conj(dr)]
    eigvecs: np.ndarray        # 4x4 achieved eigenvectors (columns, same order)
    open_loop: dict            # roll, spiral, dr_wn, dr_zeta
    method: str = 'eigenstructure'


def lateral_modes(A):
    """Identify roll, spiral and dutch-roll of a 4-state lateral matrix."""
    ev = np.linalg.eigvals(np.asarray(A, dtype=float))
    cplx = [e for e in ev if abs(e.imag) > 1e-6]
    real = sorted([e.real for e in ev if abs(e.imag) <= 1e-6])
    if len(cplx) != 2 or len(real) != 2:
        raise ValueError(f'lateral model without distinct roll/spiral/dutch-roll modes: {ev}')
    dr = cplx[0] if cplx[0].imag > 0 else cplx[1]
    wn = abs(dr)
    return {'roll': real[0], 'spiral': real[1], 'dr': dr, 'dr_wn': wn,
            'dr_zeta': -dr.real / wn, 'eigvals': ev}


def lateral_output_matrix(C, D, V, theta):
    """Rows [ny, dp, dr, phi] of the treated outputs, linearized about Phi = 0.

    dp = p + (g/V) tan(Phi) sin(Theta),  dr = r - (g/V) tan(Phi) cos(Phi) cos(Theta)
    (turn compensation, docs/inner_loop.md), so the design includes it exactly.
    """
    C = np.array(C, dtype=float)
    D = np.array(D, dtype=float)
    T = np.eye(4)
    T[1, 3] = G0 / V * math.sin(theta)
    T[2, 3] = -G0 / V * math.cos(theta)
    return T @ C, T @ D


def _achievable(A, B, lam, spec):
    """Eigenvector for eigenvalue lam closest to the specification (exact in spec components)."""
    n, m = B.shape
    M = np.hstack([A - lam * np.eye(n), B]).astype(complex)
    _, s, vh = np.linalg.svd(M)
    Nb = vh.conj().T[:, n:]            # null space, (n+m) x m
    Nv, Nw = Nb[:n], Nb[n:]
    idx = [i for i, _ in spec]
    d = np.array([v for _, v in spec], dtype=complex)
    z = np.linalg.solve(Nv[idx, :], d)
    return Nv @ z, Nw @ z


# desired eigenvector components (state order beta, p, r, phi)
LAT_SPEC = {
    'roll': [(3, 1.0), (0, 0.0)],     # roll without sideslip
    'spiral': [(3, 1.0), (0, 0.0)],   # coordinated spiral
    'dr': [(0, 1.0), (3, 0.0)],       # dutch roll without roll angle
}


def design_lateral(A, B, C, D, V, theta, zeta_dr=0.65, spiral_pole=-1.0, roll_pole=None):
    """Eigenstructure assignment of the lateral model.

    A, B: states [beta, p, r, phi], inputs [aileron, rudder]; C, D: outputs
    [ny, p, r, phi].  V [m/s] and theta [rad] of the trim point (turn compensation).
    """
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    ol = lateral_modes(A)
    lam_roll = ol['roll'] if roll_pole is None else roll_pole
    wn = ol['dr_wn']
    lam_dr = complex(-zeta_dr * wn, wn * math.sqrt(1.0 - zeta_dr ** 2))
    lams = [lam_roll, spiral_pole, lam_dr, lam_dr.conjugate()]
    specs = [LAT_SPEC['roll'], LAT_SPEC['spiral'], LAT_SPEC['dr'], LAT_SPEC['dr']]
    method = 'eigenstructure'
    try:
        V_, W_ = [], []
        for k, (lam, sp) in enumerate(zip(lams, specs)):
            if k == 3:
                v, w = V_[2].conj(), W_[2].conj()
            else:
                v, w = _achievable(A, B, lam, sp)
            V_.append(v)
            W_.append(w)
        Vm, Wm = np.column_stack(V_), np.column_stack(W_)
        if np.linalg.cond(Vm) > 1e8:
            raise np.linalg.LinAlgError('ill-conditioned eigenvector matrix')
        Kx = np.real(-Wm @ np.linalg.inv(Vm))
    except np.linalg.LinAlgError:
        import scipy.signal
        Kx = scipy.signal.place_poles(A, B, np.array(lams)).gain_matrix
        method = 'place_poles'
    Acl = A - B @ Kx
    ev, vecs = np.linalg.eig(Acl)
    # order achieved poles like the desired ones
    order = [int(np.argmin(np.abs(ev - lam))) for lam in lams]
    ev, vecs = ev[order], vecs[:, order]
    vecs = vecs / vecs[np.argmax(np.abs(vecs), axis=0), range(4)]
    Ct, Dt = lateral_output_matrix(C, D, V, theta)
    Ky = Kx @ np.linalg.inv(Ct - Dt @ Kx)
    # prefilter: steady state with phi = 1, ny = 0
    M = np.zeros((6, 6))
    M[:4, :4], M[:4, 4:] = A, B
    M[4, :4], M[4, 4:] = np.asarray(C, dtype=float)[0], np.asarray(D, dtype=float)[0]
    M[5, 3] = 1.0
    sol = np.linalg.solve(M, np.array([0, 0, 0, 0, 0, 1.0]))
    x_ss, u_ss = sol[:4], sol[4:]
    y_ss = Ct @ x_ss + Dt @ u_ss
    F = u_ss + Ky @ y_ss
    return LatDesign(K_y=Ky, F=F, K_x=Kx, poles=ev, desired_poles=np.array(lams), eigvecs=vecs,
                     open_loop=ol, method=method)


def lat_design_closed_loop(A, B, C, D, V, theta, d):
    """Closed loop of the lateral model under the output-feedback law: (Acl, Bcl) for phi_cmd."""
    Ct, Dt = lateral_output_matrix(C, D, V, theta)
    # u = -Ky (Ct x + Dt u) + F r  ->  u = S (-Ky Ct x + F r), S = (I + Ky Dt)^-1
    S = np.linalg.inv(np.eye(2) + d.K_y @ Dt)
    Acl = A - B @ S @ d.K_y @ Ct
    Bcl = (B @ S @ d.F).reshape(-1, 1)
    return Acl, Bcl


# ---------------------------------------------------------------------------
# actuators (first-order lags) for the closed-loop check
# ---------------------------------------------------------------------------

def with_actuators(A, B, C, D, omega, zeta=None):
    """Append actuator dynamics to every input of (A, B, C, D).

    ``zeta is None``: first-order lags with time constant ``1/omega``; otherwise the
    plant's second-order servo (small-signal) ``d'' = omega^2 (d_cmd - d) - 2 zeta omega d'``.
    New states [x, d (, d')], new input the commanded deflections, outputs C x + D d.
    """
    A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, C, D))
    n, m = B.shape
    w = float(omega)
    if zeta is None:
        Aa = np.block([[A, B], [np.zeros((m, n)), -w * np.eye(m)]])
        Ba = np.vstack([np.zeros((n, m)), w * np.eye(m)])
        Ca = np.hstack([C, D])
    else:
        Im, Zm = np.eye(m), np.zeros((m, m))
        Aa = np.block([[A, B, np.zeros((n, m))],
                       [np.zeros((m, n)), Zm, Im],
                       [np.zeros((m, n)), -w * w * Im, -2.0 * zeta * w * Im]])
        Ba = np.vstack([np.zeros((n, m)), Zm, w * w * Im])
        Ca = np.hstack([C, D, np.zeros((C.shape[0], m))])
    return Aa, Ba, Ca, np.zeros((C.shape[0], m))


def lon_full_closed_loop(A, B, C, D, d, omega, zeta=None, autothrust=None, engine_tau_s=0.7):
    """Full 4-state longitudinal model [V, alpha, q, theta] with the elevator servo and the
    nz integrator, loop closed with the runtime output-feedback law.

    ``autothrust=(kp, ki)`` [per m/s of speed error] adds the speed-by-thrust PI with a
    first-order engine lag ``engine_tau_s`` (otherwise the throttle is held).
    Returns (Acl, Bcl, Cnz, Dnz): input dnz_cmd, output nz (in g, increment); states
    [V, alpha, q, theta, servo..., x_I (, engine, x_AT)].
    """
    A, B, C, D = (np.asarray(M, dtype=float) for M in (A, B, C, D))
    Aa, Ba, Ca, _ = with_actuators(A, B[:, :1], C[:2], D[:2, :1], omega, zeta)
    n = Aa.shape[0]
    m = n + 1 + (2 if autothrust else 0)
    Acl = np.zeros((m, m))
    Acl[:n, :n] = Aa - Ba @ (np.array([d.k_nz, d.k_q]) @ Ca).reshape(1, -1)
    Acl[:n, n] = -Ba[:, 0] * d.k_i
    Acl[n, :n] = Ca[0]
    Bcl = np.zeros((m, 1))
    Bcl[:n, 0] = Ba[:, 0] * d.n_u
    Bcl[n, 0] = -1.0
    if autothrust:
        kp, ki = autothrust
        ie, ia = n + 1, n + 2           # engine (thrust-lever equivalent) and PI integrator
        Acl[:4, ie] = B[:, 1]           # throttle acts on the rigid body through the engine
        # engine' = (lever - engine)/tau, lever = -kp dV + x_AT (speed command held)
        Acl[ie, 0] = -kp / engine_tau_s
        Acl[ie, ia] = 1.0 / engine_tau_s
        Acl[ie, ie] = -1.0 / engine_tau_s
        Acl[ia, 0] = -ki
    Cnz = np.zeros((1, m))
    Cnz[0, :n] = Ca[0]
    return Acl, Bcl, Cnz, np.zeros((1, 1))


def lat_full_closed_loop(A, B, C, D, V, theta, d, omega, zeta=None):
    """Lateral model with the servos, loop closed with the runtime law: (Acl, Bcl) for phi_cmd,
    states [beta, p, r, phi, servo states...]."""
    Ct, Dt = lateral_output_matrix(C, D, V, theta)
    Aa, Ba, Ca, _ = with_actuators(A, B, Ct, Dt, omega, zeta)
    return Aa - Ba @ d.K_y @ Ca, (Ba @ d.F).reshape(-1, 1)


# ---------------------------------------------------------------------------
# schedule over airspeed on the real plant
# ---------------------------------------------------------------------------

@dataclass
class SpeedDesign:
    cas_kt: float
    tas_mps: float
    lon: LonDesign
    lat: LatDesign
    trim: object
    linear: object = field(repr=False, default=None)


DEFAULT_SPEEDS_KT = tuple(range(70, 151, 10))


def design_point(params, cas_kt, alt_m, mass_kg=None, lon_weights=None, zeta_dr=0.65,
                 spiral_pole=-1.0):
    """Trim, linearize and design at one calibrated airspeed."""
    from autoflight_common import isa
    tas = isa.tas_from_cas(cas_kt * KT_TO_MPS, alt_m)
    if hasattr(params, 'trim') and hasattr(params, 'linearize'):   # any plant's design model
        tp = params.trim(tas, alt_m, mass_kg=mass_kg)
        lm = params.linearize(tp)
    else:
        from plant_sim_node.trim import trim_level
        from plant_sim_node.linearize import linearize
        tp = trim_level(params, tas, alt_m, mass_kg=mass_kg)
        lm = linearize(params, tp)
    lon = design_longitudinal(*short_period(*lm.longitudinal()),
                              weights=(lon_weights or LonWeights()).at(cas_kt))
    lat = design_lateral(*lm.lateral(), V=tas, theta=tp.theta, zeta_dr=zeta_dr,
                         spiral_pole=spiral_pole)
    return SpeedDesign(cas_kt=float(cas_kt), tas_mps=tas, lon=lon, lat=lat, trim=tp, linear=lm)


def design_schedule(params, speeds_kt=DEFAULT_SPEEDS_KT, alt_m=1000.0, mass_kg=None,
                    lon_weights=None, zeta_dr=0.65, spiral_pole=-1.0, return_designs=False):
    """Gain schedule over calibrated airspeed. With ``return_designs`` also the per-speed
    :class:`SpeedDesign` list (closed-loop poles, eigenvectors, trim, linear model)."""
    designs = [design_point(params, v, alt_m, mass_kg, lon_weights, zeta_dr, spiral_pole)
               for v in speeds_kt]
    d = {'cas_kt': [float(x.cas_kt) for x in designs]}
    d['elevator_trim'] = [float(x.trim.elevator) for x in designs]
    d['aileron_trim'] = [float(x.trim.aileron) for x in designs]
    d['rudder_trim'] = [float(x.trim.rudder) for x in designs]
    for key in ('k_nz', 'k_q', 'k_i', 'n_u'):
        d[key] = [float(getattr(x.lon, key)) for x in designs]
    for key in LAT_GAIN_KEYS:
        d[key] = [float(_lat_gain(x.lat, key)) for x in designs]
    sched = GainSchedule.from_dict(d)
    sched.meta = {'design_alt_m': float(alt_m),
                  'design_mass_kg': float(designs[0].trim.mass_kg)}
    return (sched, designs) if return_designs else sched


def _lat_gain(lat, key):
    # key like 'k_a_phi' / 'f_r_phi'
    parts = key.split('_')
    row = {'a': 0, 'r': 1}[parts[1]]
    if parts[0] == 'f':
        return lat.F[row]
    col = {'ny': 0, 'p': 1, 'r': 2, 'phi': 3}[parts[2]]
    return lat.K_y[row, col]


def poles_summary(designs):
    """Human-readable table of the designed closed-loop poles."""
    lines = []
    for x in designs:
        ol = x.lat.open_loop
        sp = sorted(x.lon.poles, key=lambda z: -abs(z.imag))[0]
        lines.append(
            f'{x.cas_kt:5.0f} kt: lon {", ".join(_fmt(p) for p in x.lon.poles)} '
            f'(sp wn {abs(sp):.2f} zeta {-sp.real / abs(sp):.2f}; open loop '
            f'{", ".join(_fmt(p) for p in x.lon.open_loop_poles)}) | lat roll {x.lat.poles[0].real:.2f} '
            f'(ol {ol["roll"]:.2f}) spiral {x.lat.poles[1].real:.3f} (ol {ol["spiral"]:.3f}) '
            f'dr wn {abs(x.lat.poles[2]):.2f} zeta {-x.lat.poles[2].real / abs(x.lat.poles[2]):.2f} '
            f'(ol wn {ol["dr_wn"]:.2f} zeta {ol["dr_zeta"]:.2f})')
    return '\n'.join(lines)


def _fmt(p):
    return f'{p.real:.2f}{p.imag:+.2f}j' if abs(p.imag) > 1e-9 else f'{p.real:.2f}'


def schedule_yaml(sched, designs, command):
    import yaml
    header = [
        '# GENERATED FILE - do not edit by hand.',
        f'# Generated by: {command}',
        '# (autoflight_design.inner_loop: LQR nz-command PI on the short period, eigenstructure',
        '#  assignment of the lateral axis; see docs/inner_loop.md).',
        '# Gains are elevator/aileron/rudder [rad] per unit of the fed-back signal',
        '# (nz, ny in g; p, q, r in rad/s; phi in rad), tabulated over calibrated airspeed.',
        '# Designed closed-loop poles:',
    ] + ['#  ' + line for line in poles_summary(designs).splitlines()]
    body = {'inner_loop_node': {'ros__parameters': {'schedule': sched.to_dict()}}}
    return '\n'.join(header) + '\n' + yaml.safe_dump(body, sort_keys=False,
                                                     default_flow_style=None, width=100)


def build_parser(prog='autoflight design-inner-loop'):
    ap = argparse.ArgumentParser(prog=prog, description='Design the gain-scheduled inner loop.')
    ap.add_argument('--aircraft', default='da42')
    ap.add_argument('--config-dir', default=None,
                    help='directory of the aircraft files, read <aircraft>.yaml from and write '
                         '<aircraft>_inner_loop.yaml to (default: the source tree\'s config '
                         'directory of autoflight_bringup when run from the workspace, else '
                         'read from its installed share, and --out is needed)')
    ap.add_argument('--config', default=None,
                    help='aircraft YAML (default <config-dir>/<aircraft>.yaml)')
    ap.add_argument('--out', default=None,
                    help='gain file to write (default <config-dir>/<aircraft>_inner_loop.yaml)')
    ap.add_argument('--alt-m', type=float, default=1000.0)
    ap.add_argument('--mass-kg', type=float, default=None)
    ap.add_argument('--speeds-kt', type=float, nargs='+', default=None,
                    help='design speeds (default: inner_loop_node.design_speeds_kt of the '
                         'configuration, else 70..150 kt)')
    return ap


def config_paths(aircraft, config_dir=None, config=None, out=None):
    """(aircraft file to read, gain file to write).

    The aircraft files are autoflight_bringup's: without ``config_dir`` they are read from the
    source tree's config directory (``autoflight_bringup.config.source_config_dir``, where the
    generated gain file is committed) when there is one, else from the installed share
    (``autoflight_bringup.config.share_dir``, from the ament index), into which nothing is
    written (the next build would overwrite it): then ``out`` is needed.
    """
    from autoflight_bringup import config as bringup_config
    src = None
    if config_dir is not None:
        src = Path(config_dir)
        if not src.is_dir():
            raise ValueError(f'--config-dir: no directory {config_dir}')
    else:
        cand = bringup_config.source_config_dir()
        src = cand if cand.is_dir() else None
    if config is None:
        dirs = [src] if config_dir is not None else [d for d in (src, bringup_config.share_dir() / 'config') if d]
        for d in dirs:
            if (d / f'{aircraft}.yaml').is_file():
                config = d / f'{aircraft}.yaml'
                break
        else:
            raise ValueError(f'--aircraft: no configuration {aircraft}.yaml in '
                             f'{", ".join(str(d) for d in dirs)}')
    if out is None:
        if src is None:
            raise ValueError('no source tree of autoflight_bringup here (run from the workspace, '
                             'or give --config-dir DIR or --out FILE)')
        out = src / f'{aircraft}_inner_loop.yaml'
    return Path(config), Path(out)


def main(argv=None, prog='autoflight design-inner-loop'):
    """Design the schedule of one aircraft and write its gain file. Exit code 0, or 2 with a
    one-line message on bad input (unknown aircraft, missing file, no trim)."""
    args = build_parser(prog).parse_args(argv)
    try:
        return _design(args)
    except (ValueError, OSError) as e:
        print(f'{prog}: error: {e}', file=sys.stderr)
        return 2


def _design(args):
    import yaml
    from autoflight_common import isa
    from .autothrust import design_from_linear, speed_dynamics
    from .design_model import load_design_model
    cfg, out = config_paths(args.aircraft, args.config_dir, args.config, args.out)
    with open(cfg) as f:
        data = yaml.safe_load(f) or {}
    inner = (data.get('inner_loop_node') or {}).get('ros__parameters') or {}
    speeds = args.speeds_kt or inner.get('design_speeds_kt') or list(DEFAULT_SPEEDS_KT)
    params = load_design_model(cfg)     # the configured plant (native or JSBSim), linearized
    sched, designs = design_schedule(params, speeds, args.alt_m, args.mass_kg,
                                     return_designs=True)
    cmd = f'autoflight design-inner-loop --aircraft {args.aircraft}'
    text = schedule_yaml(sched, designs, cmd)
    with open(out, 'w') as f:
        f.write(text)
    print(poles_summary(designs))
    print(f'wrote {out}')
    # the autothrust's gains from the same model (config autopilot_node.autothrust, by hand)
    ap = (data.get('autopilot_node') or {}).get('ros__parameters') or {}
    cas = float(ap.get('cas_cmd_kt', speeds[len(speeds) // 2]))
    cas = min(max(cas, min(speeds)), max(speeds))
    d = design_point(params, cas, args.alt_m, args.mass_kg)
    A, B, C = d.linear.longitudinal()[:3]
    a, b = speed_dynamics(A, B, C)
    tpc = (isa.tas_from_cas((cas + 1.0) * KT_TO_MPS, args.alt_m)
           - isa.tas_from_cas(cas * KT_TO_MPS, args.alt_m)) / KT_TO_MPS
    kp, ki = design_from_linear(A, B, C, omega=0.3, zeta=0.9, tas_per_cas=tpc)
    print(f'autothrust at {cas:g} kt (omega 0.3 rad/s, zeta 0.9): kp {kp:.3f}, ki {ki:.4f}, '
          f'k_gamma_ff {9.80665 / b:.2f}, v_ref_mps {d.tas_mps:.1f}; '
          f'energy_protection.accel_per_throttle_mps2 {b:.2f}')
    return 0


def ros_main():
    """``ros2 run autoflight_design design_inner_loop [options]``."""
    return main(prog='design_inner_loop')


if __name__ == '__main__':
    sys.exit(main(prog='python -m autoflight_design.inner_loop'))
