"""Symbolic derivation of the trajectory error dynamics (paper Sect. 3.2-3.3, eqs. 29-49).

Offline tool, NOT a runtime dependency of the trajectory controller (``traj_ctrl_node.ndi``
flies the closed forms derived here): it needs sympy, which is not in the project venv.
Run it from any environment with sympy, e.g.::

    python3.11 -m venv /tmp/symvenv && /tmp/symvenv/bin/pip install sympy numpy
    PYTHONPATH=src/autoflight_design /tmp/symvenv/bin/python -m autoflight_design.ndi_derivation

It prints G, f and the checks quoted in docs/ndi.md.  The elementary rotations below are the
symbolic twins of ``autoflight_common.frames.rot_y/rot_z`` (same passive convention); the
runtime code uses ``frames`` or the closed-form entries derived here.

Method (all exact, no small-angle approximations):

* r_T = [dx, dy, dz](t): position of the aircraft R relative to the footpoint F in T.
* r_O = T_OT r_T and d/dt r_O = v_R - v_F with v_F = s_dot * (x axis of T) (the footpoint
  moves along the path, whose tangent is the x axis of T by definition).
* Solve for the T-frame derivative r_T', differentiate once more, and substitute the
  kinematic equations (23)-(25) for V', chi_K', gamma_K'.
* chi_T(t), gamma_T(t) are arbitrary functions of time: their derivatives are the *actual*
  rates of T at the moving footpoint.
* The footpoint speed s_dot only enters row x (e_x is constant in T), so rows y, z are free of
  s_dot and s_ddot; row x with dx = dx' = dx'' = 0 determines s_dot and s_ddot.
"""


def rot_y(sp, a):
    c, s = sp.cos(a), sp.sin(a)
    return sp.Matrix([[c, 0, -s], [0, 1, 0], [s, 0, c]])


def rot_z(sp, a):
    c, s = sp.cos(a), sp.sin(a)
    return sp.Matrix([[c, s, 0], [-s, c, 0], [0, 0, 1]])


def derive():
    """Return a dict of sympy expressions (G, f, the residual checks)."""
    import sympy as sp

    t = sp.symbols('t')
    V, chiK, gamK = (sp.Function(n)(t) for n in ('V', 'chi_K', 'gamma_K'))
    chiT, gamT = (sp.Function(n)(t) for n in ('chi_T', 'gamma_T'))
    dx, dy, dz = (sp.Function(n)(t) for n in ('dx', 'dy', 'dz'))
    sdot = sp.Function('s_dot')(t)
    dfx, fy, dfz = sp.symbols('Delta_f_x f_y Delta_f_z', real=True)

    T_TO = rot_y(sp, gamT) * rot_z(sp, chiT)
    T_OT = T_TO.T
    v_R = V * sp.Matrix([sp.cos(gamK) * sp.cos(chiK), sp.cos(gamK) * sp.sin(chiK),
                         -sp.sin(gamK)])
    v_F = sdot * T_OT[:, 0]
    r_T = sp.Matrix([dx, dy, dz])

    # d/dt (T_OT r_T) = v_R - v_F  ->  r_T' = T_TO (v_R - v_F) - T_TO T_OT' r_T
    rdot = sp.simplify(T_TO * (v_R - v_F) - T_TO * T_OT.diff(t) * r_T)
    # Omega (rate of T relative to O, in T): skew(Omega) = T_TO * T_OT'
    W = sp.simplify(T_TO * T_OT.diff(t))
    Omega = sp.Matrix([W[2, 1], W[0, 2], W[1, 0]])

    # second derivative taken in T, then eqs. (23)-(25)
    rddot = rdot.diff(t)
    kin = {V.diff(t): dfx,
           chiK.diff(t): fy / (V * sp.cos(gamK)),
           gamK.diff(t): -dfz / V}
    rddot = rddot.subs(kin)

    # re-express the aircraft's T-frame velocity rows through the measured rates
    # (dy', dz' are inputs of the controller), footpoint constraint dx = dx' = 0
    Dy1, Dz1 = sp.symbols('dy_dot dz_dot', real=True)
    Dy, Dz = sp.symbols('dy dz', real=True)
    chiT1, gamT1, chiT2, gamT2 = sp.symbols('chi_T_dot gamma_T_dot chi_T_ddot gamma_T_ddot',
                                            real=True)
    Vs, cK, gK, gT, dchi = sp.symbols('V_K chi_K gamma_K gamma_T Delta_chi', real=True)

    def plain(e):
        e = e.subs({dx.diff(t, 2): 0, dx.diff(t): 0}).subs(dx, 0)
        e = e.subs({chiT.diff(t, 2): chiT2, gamT.diff(t, 2): gamT2})
        e = e.subs({chiT.diff(t): chiT1, gamT.diff(t): gamT1})
        e = e.subs({dy.diff(t): Dy1, dz.diff(t): Dz1}).subs({dy: Dy, dz: Dz})
        e = e.subs({V: Vs, gamK: gK, gamT: gT}).subs({chiK: chiT + dchi})
        e = e.subs(chiT, sp.Symbol('chi_T', real=True))
        return sp.simplify(sp.expand_trig(e))

    ry, rz = plain(rddot[1]), plain(rddot[2])
    u = sp.Matrix([fy, dfz])
    row = sp.Matrix([ry, rz])
    G = sp.simplify(row.jacobian(u))
    f = sp.simplify(row - G * u)

    # closed forms used in ndi.py (paper (43)-(45) with the corrections of docs/ndi.md)
    sD, cD = sp.sin(dchi), sp.cos(dchi)
    G_ref = sp.Matrix([[cD, sD * sp.sin(gK)],
                       [-sD * sp.sin(gT),
                        sp.sin(gK) * sp.sin(gT) * (cD - 1) + sp.cos(gK - gT)]])
    A = chiT1 * gamT1 * sp.cos(gT) + chiT2 * sp.sin(gT)
    f_ref = sp.Matrix([
        dfx * sD * sp.cos(gK) - Vs * chiT1 * sp.cos(gK) * cD - A * Dz
        - chiT1 * sp.sin(gT) * Dz1,
        dfx * (sp.cos(gK) * sp.sin(gT) * (cD - 1) - sp.sin(gK - gT))
        + Vs * gamT1 * (sp.cos(gK) * sp.cos(gT) * (cD - 1) + sp.cos(gK - gT))
        + Vs * chiT1 * sp.cos(gK) * sp.sin(gT) * sD + chiT1 * sp.sin(gT) * Dy1 + A * Dy])
    T_TK = rot_y(sp, gT) * rot_z(sp, -dchi) * rot_y(sp, -gK)

    # the printed (43) has cos(gamma_T) in the Delta_f_x term: show it is wrong
    f_printed_y = f_ref[0] - dfx * sD * sp.cos(gK) + dfx * sD * sp.cos(gT)

    # row x: footpoint speed from dx' = 0 (used by the generator, not by the controller)
    rdx = plain(rdot[0])
    sdot_sol = sp.solve(sp.Eq(rdx.subs(sp.Symbol('s_dot'), sdot), 0), sdot)

    return dict(
        Omega=sp.simplify(Omega.subs({chiT.diff(t): chiT1, gamT.diff(t): gamT1})
                          .subs({gamT: gT})),
        G=G, f=f, G_ref=G_ref, f_ref=f_ref,
        G_minus_TTK=sp.simplify(G - T_TK[1:3, 1:3]),
        fx_col_minus_TTK=sp.simplify(sp.diff(f, dfx) - T_TK[1:3, 0]),
        G_residual=sp.simplify(G - G_ref),
        f_residual=sp.simplify(sp.expand_trig(f - f_ref)),
        det=sp.simplify(sp.expand_trig(G.det())),
        det_residual=sp.simplify(sp.expand_trig(
            G.det() - (sp.cos(gK) * sp.cos(gT) * (cD - 1) + sp.cos(gK - gT)))),
        printed_43_error=sp.simplify(f_printed_y - f[0]),
        f_ideal=sp.simplify(f.subs(dchi, 0)),
        G_ideal_inv=sp.simplify(G.subs(dchi, 0).inv()),
        sdot=sdot_sol,
    )


def main():
    import sympy as sp
    res = derive()
    for k, v in res.items():
        print(f'--- {k}')
        sp.pprint(v, wrap_line=False)


if __name__ == '__main__':
    main()
