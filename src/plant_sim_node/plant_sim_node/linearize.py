"""Linearisation of the rigid-body plant about a trim point (central finite differences).

States  (flight-mechanics form, calm air):  V [m/s], alpha, beta [rad], p, q, r [rad/s],
        phi, theta, psi [rad], north, east [m], h [m]
Inputs: elevator, aileron, rudder [rad], throttle [-] (both levers together).  The surfaces and
        the engine power states are set directly to the inputs: servo and spool-up dynamics are
        excluded (they are 28 rad/s and 1/0.7 s poles that a controller design adds itself).
Outputs: the states (without north/east) and the load factors nx = f_x,B / g, ny = f_y,B / g,
        nz = -f_z,B / g.  The output equations are linear in the deviations from the trim:
        y = y0 + C dx + D du; ``y0`` holds the trim values (nz0 = cos(gamma) ~ 1: nz is the
        total normal load factor, its deviation is C dx + D du).

Run ``python -m plant_sim_node.linearize [config.yaml]`` to print the trim and mode tables of
docs/plant.md.
"""
from dataclasses import dataclass
import math
import sys

import numpy as np

from autoflight_common import frames

from .dynamics import IDX, N_STATES, G, PlantModel

STATE_NAMES = ('V', 'alpha', 'beta', 'p', 'q', 'r', 'phi', 'theta', 'psi', 'north', 'east', 'h')
INPUT_NAMES = ('elevator', 'aileron', 'rudder', 'throttle')
OUTPUT_NAMES = ('V', 'alpha', 'beta', 'p', 'q', 'r', 'phi', 'theta', 'psi', 'h', 'nx', 'ny', 'nz')

# central-difference steps (per state / input)
_DX = (1e-3, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5, 1e-2, 1e-2, 1e-2)
_DU = (1e-5, 1e-5, 1e-5, 1e-5)

LONG_STATES = ('V', 'alpha', 'q', 'theta')
LONG_INPUTS = ('elevator', 'throttle')
LONG_OUTPUTS = ('nz', 'q', 'alpha', 'V')
LAT_STATES = ('beta', 'p', 'r', 'phi')
LAT_INPUTS = ('aileron', 'rudder')
LAT_OUTPUTS = ('ny', 'p', 'r', 'phi')


def _plant_state(z, u):
    """Full plant state vector from flight-mechanics states z and direct inputs u."""
    V, a, b, p, q, r, phi, th, psi, n, e, h = z
    x = [0.0] * N_STATES
    x[0:3] = [n, e, -h]
    cb = math.cos(b)
    x[3:6] = [V * math.cos(a) * cb, V * math.sin(b), V * math.sin(a) * cb]
    x[6:10] = [float(v) for v in frames.quat_from_euler(psi, th, phi)]
    x[10:13] = [p, q, r]
    x[IDX['elevator']], x[IDX['aileron']], x[IDX['rudder']] = u[0], u[1], u[2]
    x[IDX['lever_left']] = x[IDX['lever_right']] = u[3]
    x[IDX['power_left']] = x[IDX['power_right']] = u[3]
    return x


def _f(model, z, u):
    """(z_dot, y) of the flight-mechanics states."""
    x = _plant_state(z, u)
    xd, info = model.deriv(x, (u[0], u[1], u[2], u[3], u[3]), aux=True)
    ub, vb, wb = x[3:6]
    udot, vdot, wdot = xd[3:6]
    V = math.sqrt(ub * ub + vb * vb + wb * wb)
    Vxz = math.sqrt(ub * ub + wb * wb)
    Vdot = (ub * udot + vb * vdot + wb * wdot) / V
    adot = (ub * wdot - wb * udot) / (Vxz * Vxz)
    bdot = (vdot * V - vb * Vdot) / (V * Vxz)
    p, q, r = z[3:6]
    psid, thd, phid = frames.euler_rates(p, q, r, z[7], z[6])
    zd = [Vdot, adot, bdot, xd[10], xd[11], xd[12], phid, thd, psid, xd[0], xd[1], -xd[2]]
    fx, fy, fz = info['f_b']
    y = list(z[0:9]) + [z[11], fx / G, fy / G, -fz / G]
    return np.array(zd), np.array(y)


def _pole(l1):
    """Mode data of a complex pair (l1 and its conjugate) or of a real pole."""
    l1 = complex(l1)
    if abs(l1.imag) > 1e-9:                            # complex pair
        wn = abs(l1)
        return {'eigenvalue': complex(l1), 'wn': wn, 'zeta': -l1.real / wn,
                'period_s': 2.0 * math.pi / abs(l1.imag), 'tau_s': None,
                'time_to_double_s': (math.log(2.0) / l1.real) if l1.real > 0 else None,
                'stable': l1.real < 0}
    lr = float(np.real(l1))
    return {'eigenvalue': complex(lr, 0.0), 'wn': abs(lr), 'zeta': 1.0 if lr < 0 else -1.0,
            'period_s': None, 'tau_s': -1.0 / lr if lr != 0 else math.inf,
            'time_to_double_s': (math.log(2.0) / lr) if lr > 0 else None, 'stable': lr < 0}


def _real_pair(l1, l2):
    """An overdamped second-order pair: wn = sqrt(l1 l2), zeta = -(l1 + l2) / (2 wn)."""
    l1, l2 = float(np.real(l1)), float(np.real(l2))
    wn = math.sqrt(abs(l1 * l2))
    return {'eigenvalue': complex(max(l1, l2), 0.0), 'eigenvalues': (l1, l2), 'wn': wn,
            'zeta': -(l1 + l2) / (2.0 * wn) if wn > 0 else math.inf, 'period_s': None,
            'tau_s': -1.0 / max(l1, l2) if max(l1, l2) != 0 else math.inf,
            'time_to_double_s': (math.log(2.0) / max(l1, l2)) if max(l1, l2) > 0 else None,
            'stable': max(l1, l2) < 0}


@dataclass
class LinearModel:
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_names: tuple
    input_names: tuple
    output_names: tuple
    x0: np.ndarray
    u0: np.ndarray
    y0: np.ndarray
    trim: object = None

    def subsystem(self, states, inputs, outputs):
        si = [self.state_names.index(s) for s in states]
        ii = [self.input_names.index(s) for s in inputs]
        oi = [self.output_names.index(s) for s in outputs]
        return (self.A[np.ix_(si, si)], self.B[np.ix_(si, ii)],
                self.C[np.ix_(oi, si)], self.D[np.ix_(oi, ii)])

    def longitudinal(self):
        """(A, B, C, D): states V, alpha, q, theta; inputs elevator, throttle;
        outputs nz, q, alpha, V."""
        return self.subsystem(LONG_STATES, LONG_INPUTS, LONG_OUTPUTS)

    def lateral(self):
        """(A, B, C, D): states beta, p, r, phi; inputs aileron, rudder; outputs ny, p, r, phi."""
        return self.subsystem(LAT_STATES, LAT_INPUTS, LAT_OUTPUTS)

    def modes(self):
        """Short period, phugoid, roll subsidence, dutch roll and spiral of the 4x4 subsystems."""
        out = {}
        ev = np.linalg.eigvals(self.longitudinal()[0])
        ev = sorted(ev, key=abs)                       # phugoid pair first, short period last
        for name, pair in (('phugoid', ev[0:2]), ('short_period', ev[2:4])):
            l1, l2 = pair
            if abs(l1.imag) > 1e-9:
                out[name] = _pole(l1 if l1.imag > 0 else l2)
            else:
                out[name] = _real_pair(l1, l2)
        ev = np.linalg.eigvals(self.lateral()[0])
        cplx = [l for l in ev if l.imag > 1e-9]
        real = sorted([float(l.real) for l in ev if abs(l.imag) <= 1e-9])
        if len(cplx) == 1 and len(real) == 2:
            out['dutch_roll'] = _pole(cplx[0])
            out['roll_subsidence'] = _pole(real[0])    # the fastest real pole
            out['spiral'] = _pole(real[1])             # the slowest real pole
        else:                                          # coupled roll-spiral (lateral phugoid)
            ev = sorted(ev, key=abs)
            out['spiral'] = _pole(ev[0]) if abs(ev[0].imag) <= 1e-9 else _pole(
                ev[0] if ev[0].imag > 0 else ev[1])
            out['roll_subsidence'] = out['spiral']
            top = ev[3] if ev[3].imag >= 0 else ev[2]
            out['dutch_roll'] = _pole(top) if abs(top.imag) > 1e-9 else _pole(top.real)
        return out


def linearize(params, trim_point):
    """Central finite differences (``fd_jacobians``) of the rigid-body dynamics at ``trim_point``."""
    tp = trim_point
    model = PlantModel(params, tp.mass_kg, ground_alt_m=None)     # free flight: no ground
    psi, theta, phi = frames.euler_from_quat(tp.x[6:10])
    z0 = np.array([tp.tas_mps, tp.alpha, 0.0, 0.0, 0.0, 0.0, phi, theta, psi,
                   tp.x[0], tp.x[1], -tp.x[2]])
    u0 = np.array([tp.elevator, tp.aileron, tp.rudder, tp.throttle])
    return fd_linear_model(lambda z, u: _f(model, z, u), z0, u0, _DX, _DU, tp)


def fd_jacobians(f, x0, u0, dx, du):
    """Central finite differences of ``f(x, u) -> (x_dot, y)`` (two arrays) at ``(x0, u0)``
    with the steps ``dx`` (one per state) and ``du`` (one per input).

    Returns ``(A, B, C, D, y0)``: A = dx_dot/dx, B = dx_dot/du, C = dy/dx, D = dy/du and the
    outputs y0 = y(x0, u0). ``f`` is called at (x0, u0) first, then at x0 + dx_j, x0 - dx_j for
    each state j in turn, then at u0 + du_j, u0 - du_j for each input: a fixed order, as a
    backend whose evaluation depends on the one before (JSBSim) needs."""
    _, y0 = f(x0, u0)
    nx, nu, ny = len(x0), len(u0), len(y0)
    A, C = np.zeros((nx, nx)), np.zeros((ny, nx))
    B, D = np.zeros((nx, nu)), np.zeros((ny, nu))
    for j in range(nx):
        dz = np.zeros(nx)
        dz[j] = dx[j]
        fp, yp = f(x0 + dz, u0)
        fm, ym = f(x0 - dz, u0)
        A[:, j] = (fp - fm) / (2.0 * dx[j])
        C[:, j] = (yp - ym) / (2.0 * dx[j])
    for j in range(nu):
        dv = np.zeros(nu)
        dv[j] = du[j]
        fp, yp = f(x0, u0 + dv)
        fm, ym = f(x0, u0 - dv)
        B[:, j] = (fp - fm) / (2.0 * du[j])
        D[:, j] = (yp - ym) / (2.0 * du[j])
    return A, B, C, D, y0


def fd_linear_model(f, z0, u0, dx, du, trim_point=None):
    """The LinearModel (states, inputs and outputs of this module) of ``fd_jacobians`` of
    ``f(z, u) -> (z_dot, y)`` about ``(z0, u0)``; shared by the native and the JSBSim plant."""
    A, B, C, D, y0 = fd_jacobians(f, z0, u0, dx, du)
    return LinearModel(A, B, C, D, STATE_NAMES, INPUT_NAMES, OUTPUT_NAMES, z0, u0, y0, trim_point)


def mode_row_cells(modes, eigenvalues=True):
    """The cells of a mode-table row of ``LinearModel.modes()`` (shared by the tables of the
    native and the JSBSim plant): short period, phugoid, roll and dutch roll, each with its
    eigenvalue first if ``eigenvalues``, then the spiral's eigenvalue and its T2 or tau (two
    cells with the eigenvalues, else one: ``eigenvalue (T2 = ...)``)."""
    sp, ph, rs, dr, sl = (modes[k] for k in ('short_period', 'phugoid', 'roll_subsidence',
                                              'dutch_roll', 'spiral'))
    t2 = (f'T2 = {sl["time_to_double_s"]:.0f} s' if sl['time_to_double_s']
          else f'tau = {sl["tau_s"]:.0f} s')
    groups = ((f'{sp["eigenvalue"]:.3f}', f'{sp["wn"]:.2f}', f'{sp["zeta"]:.2f}'),
              (f'{ph["eigenvalue"]:.4f}', f'{ph["period_s"] or float("nan"):.1f}', f'{ph["zeta"]:.3f}'),
              (f'{rs["eigenvalue"].real:.2f}', f'{rs["tau_s"]:.3f}'),
              (f'{dr["eigenvalue"]:.3f}', f'{dr["wn"]:.2f}', f'{dr["zeta"]:.3f}'))
    cells = [c for g in groups for c in (g if eigenvalues else g[1:])]
    spiral = f'{sl["eigenvalue"].real:.4f}'
    return cells + ([spiral, t2] if eigenvalues else [f'{spiral} ({t2})'])


def table_row(cells):
    """A markdown table row."""
    return '| ' + ' | '.join(cells) + ' |'


def _tables(params, speeds_kt=(70.0, 90.0, 120.0, 150.0), alt_m=1000.0):
    from autoflight_common.units import KT_TO_MPS, MPS_TO_KT
    from .trim import trim_level
    d = 180.0 / math.pi
    lines = [f'Trim, wings level, {alt_m:.0f} m ISA, {params.mass_kg:.0f} kg', '',
             '| TAS kt | CAS kt | alpha deg | theta deg | elevator deg | throttle | CL | '
             'thrust/engine N | residual |', '|---|---|---|---|---|---|---|---|---|']
    mode_rows = []
    for kt in speeds_kt:
        tp = trim_level(params, kt * KT_TO_MPS, alt_m)
        lines.append(f'| {kt:.0f} | {tp.cas_mps * MPS_TO_KT:.1f} | {tp.alpha * d:.2f} | '
                     f'{tp.theta * d:.2f} | {tp.elevator * d:.2f} | {tp.throttle:.3f} | '
                     f'{tp.CL:.3f} | {tp.thrust_n:.0f} | {tp.residual:.1e} |')
        mode_rows.append(table_row([f'{kt:.0f}'] + mode_row_cells(linearize(params, tp).modes())))
    lines += ['', 'Modes (linearisation at the trims above)', '',
              '| TAS kt | short period lambda | wn rad/s | zeta | phugoid lambda | period s | '
              'zeta | roll lambda | tau s | dutch roll lambda | wn rad/s | zeta | '
              'spiral lambda | spiral |', '|' + '---|' * 14] + mode_rows
    return '\n'.join(lines)


if __name__ == '__main__':
    from .aircraft import load_aircraft
    path = sys.argv[1] if len(sys.argv) > 1 else 'src/autoflight_bringup/config/da42.yaml'
    print(_tables(load_aircraft(path)))
