"""The symbolic derivation (needs sympy, not in the project venv: skipped there).

Run with any Python that has sympy, e.g.
PYTHONPATH=src/autoflight_common:src/traj_ctrl_node:src/autoflight_design /tmp/symvenv/bin/python \
    -m pytest -q src/autoflight_design/test/test_ndi_derivation.py
"""
import math

import pytest

sp = pytest.importorskip('sympy')

from autoflight_design import ndi_derivation as derivation  # noqa: E402
from traj_ctrl_node.ndi import G_matrix, f_vector  # noqa: E402


@pytest.fixture(scope='module')
def res():
    return derivation.derive()


def test_symbolic_results_match_closed_forms(res):
    assert res['G_residual'] == sp.zeros(2, 2)
    assert res['f_residual'] == sp.zeros(2, 1)
    assert res['G_minus_TTK'] == sp.zeros(2, 2)
    assert res['fx_col_minus_TTK'] == sp.zeros(2, 1)
    assert res['det_residual'] == 0
    assert res['printed_43_error'] != 0


def test_runtime_code_equals_symbolic(res):
    syms = {s.name: s for s in res['f'].free_symbols | res['G'].free_symbols}
    vals = dict(V_K=52.0, gamma_K=0.13, gamma_T=-0.05, Delta_chi=0.4, Delta_f_x=0.7,
                chi_T_dot=0.09, gamma_T_dot=-0.02, chi_T_ddot=0.004, dy=12.0, dz=-7.0,
                dy_dot=1.5, dz_dot=-0.8)
    sub = {syms[k]: v for k, v in vals.items() if k in syms}
    G = sp.N(res['G'].subs(sub))
    f = sp.N(res['f'].subs(sub))
    Gn = G_matrix(vals['gamma_K'], vals['gamma_T'], vals['Delta_chi'])
    fn = f_vector(vals['gamma_K'], vals['gamma_T'], vals['Delta_chi'], vals['V_K'],
                  vals['Delta_f_x'], vals['chi_T_dot'], vals['gamma_T_dot'], vals['dy'],
                  vals['dz'], vals['dy_dot'], vals['dz_dot'], vals['chi_T_ddot'])
    for i in range(2):
        assert math.isclose(float(f[i]), fn[i], rel_tol=1e-12, abs_tol=1e-12)
        for j in range(2):
            assert math.isclose(float(G[i, j]), Gn[i, j], rel_tol=1e-12, abs_tol=1e-14)
