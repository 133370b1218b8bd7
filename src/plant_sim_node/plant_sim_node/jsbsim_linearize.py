"""Linearisation of a JSBSim aircraft (ROS-free): ``linearize_jsbsim``, central finite
differences (``linearize.fd_linear_model``, the routine of the native plant) of JSBSim's
rigid-body dynamics (``jsbsim_adapter.JSBSimModel.evaluate``) about a ``trim_jsbsim`` point,
with the states, inputs and outputs of ``plant_sim_node.linearize``.

Run ``python -m plant_sim_node.jsbsim_linearize c172p 90 100`` for the trim and mode rows of
docs/plants.md.
"""
import math

import numpy as np

from autoflight_common import frames

from .jsbsim_adapter import G, KT, shared_model
from .jsbsim_trim import trim_jsbsim
from .linearize import fd_linear_model, mode_row_cells, table_row

# central-difference steps: JSBSim's tables are piecewise linear, so the steps are larger
# than for the analytic plant (they straddle table breakpoints less often than they average them)
_DX = (0.05, 1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 1.0, 1.0, 1.0)
_DU = (1e-3, 1e-3, 1e-3, 1e-3)


def _f(m, z, u, blade):
    V, a, b, p, q, r, phi, th, psi, n, e, h = z
    cb = math.cos(b)
    v_b = (V * math.cos(a) * cb, V * math.sin(b), V * math.sin(a) * cb)
    m.evaluate(n, e, h, v_b, (psi, th, phi), (p, q, r), u[0], u[1], u[2], u[3], blade)
    (ud, vd, wd), (pd, qd, rd) = m.accelerations()
    ub, vb, wb = v_b
    Vxz2 = ub * ub + wb * wb
    Vdot = (ub * ud + vb * vd + wb * wd) / V
    adot = (ub * wd - wb * ud) / Vxz2
    bdot = (vd * V - vb * Vdot) / (V * math.sqrt(Vxz2))
    psid, thd, phid = frames.euler_rates(p, q, r, th, phi)
    vn = frames.T_BO(psi, th, phi).T @ np.array(v_b)
    zd = [Vdot, adot, bdot, pd, qd, rd, phid, thd, psid, vn[0], vn[1], -vn[2]]
    fx, fy, fz = m.specific_force()
    y = list(z[0:9]) + [h, fx / G, fy / G, -fz / G]
    return np.array(zd), np.array(y)


def linearize_jsbsim(aircraft, trim_point):
    """Central finite differences (``linearize.fd_jacobians``) of JSBSim's rigid-body dynamics
    at ``trim_point`` (``trim_jsbsim``); surfaces and throttle act directly (no servo, engines
    at steady state: quasi-static rpm, for the c310 at the trim's fixed blade angle). Returns a
    LinearModel with the states, inputs and outputs of ``plant_sim_node.linearize``."""
    tp = trim_point
    if tp.extra.get('aircraft') != aircraft:
        raise ValueError(f'trim point is for {tp.extra.get("aircraft")!r}, not {aircraft!r}')
    m = shared_model(aircraft, tp.mass_kg)
    ex = tp.extra
    z0 = np.array([tp.tas_mps, tp.alpha, ex['beta'], 0.0, 0.0, 0.0, ex['phi'], tp.theta,
                   ex['psi'], 0.0, 0.0, tp.alt_m])
    u0 = np.array([tp.elevator, tp.aileron, tp.rudder, tp.throttle])
    blade = ex.get('blade_deg')
    return fd_linear_model(lambda z, u: _f(m, z, u, blade), z0, u0, _DX, _DU, tp)


def _tables(aircraft, cas_kts, alt_m=1000.0):
    """Markdown trim and mode rows (``python -m plant_sim_node.jsbsim_linearize c172p 90 100``)."""
    from autoflight_common import isa
    d = 180.0 / math.pi
    rows, mrows = [], []
    for kt in cas_kts:
        tp = trim_jsbsim(aircraft, isa.tas_from_cas(kt * KT, alt_m), alt_m)
        rows.append(f'| {aircraft} | {kt:.0f} | {tp.tas_mps / KT:.1f} | {tp.alpha * d:.2f} | '
                    f'{tp.theta * d:.2f} | {tp.extra["beta"] * d:.2f} | {tp.elevator * d:.2f} | '
                    f'{tp.aileron * d:.2f} | {tp.rudder * d:.2f} | {tp.throttle:.3f} | '
                    f'{tp.extra["rpm"][0]:.0f} | {tp.residual:.1e} |')
        md = linearize_jsbsim(aircraft, tp).modes()
        mrows.append(table_row([aircraft, f'{kt:.0f}'] + mode_row_cells(md, eigenvalues=False)))
    return rows, mrows


def main(argv=None):
    """``python -m plant_sim_node.jsbsim_linearize [aircraft [KCAS ...]]``: the markdown rows."""
    import sys
    argv = sys.argv[1:] if argv is None else list(argv)
    ac = argv[0] if argv else 'c172p'
    speeds = [float(v) for v in argv[1:]] or [90.0]
    r, mr = _tables(ac, speeds)
    print('\n'.join(r))
    print('\n'.join(mr))


if __name__ == '__main__':
    main()
