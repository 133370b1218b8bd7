"""Design math of the inner loop on a small hand-made DA42-like linear model (no plant)."""
import math
import os
import sys

import numpy as np
import pytest
import scipy.signal

from autoflight_design import inner_loop as D

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from inner_loop_testutil import THETA0, V0, lat_model, lon_model, step_metrics


@pytest.fixture(scope='module')
def lon():
    sp = D.short_period(*lon_model())
    return sp, D.design_longitudinal(*sp)


@pytest.fixture(scope='module')
def lat():
    m = lat_model()
    return m, D.design_lateral(*m, V=V0, theta=THETA0)


def test_short_period_extraction():
    A, B, C, Dm = lon_model()
    a, b, c, d = D.short_period(A, B, C, Dm)
    assert a.shape == (2, 2) and b.shape == (2, 1) and c.shape == (2, 2) and d.shape == (2, 1)
    assert np.allclose(a, A[1:3, 1:3]) and np.allclose(c[1], [0, 1])


def test_lqr_output_feedback_reproduces_state_feedback(lon):
    sp, d = lon
    Acl, _ = D.lon_design_closed_loop(*sp, d)
    assert np.allclose(np.sort_complex(np.linalg.eigvals(Acl)), np.sort_complex(d.poles))
    assert np.all(d.poles.real < 0)


def test_pitch_damping_increased(lon):
    _, d = lon
    ol = d.open_loop_poles[np.argmax(d.open_loop_poles.imag)]
    z_ol = -ol.real / abs(ol)
    pair = [p for p in d.poles if abs(p.imag) > 1e-9]
    z_cl = min(-p.real / abs(p) for p in pair) if pair else 1.0
    assert z_cl > z_ol and z_cl >= 0.7


def test_nz_step_design_model(lon):
    sp, d = lon
    A_, B_, C_, D_ = sp
    Acl, Bcl = D.lon_design_closed_loop(*sp, d)
    s = 1.0 + d.k_nz * D_[0, 0]
    Kx = np.array([[d.k_nz, d.k_q]]) @ C_ / s
    Cy = np.hstack([C_[0:1] - D_[0:1] @ Kx, -D_[0:1] * d.k_i / s])
    Dy = D_[0:1] * d.n_u / s
    t = np.linspace(0, 6, 601)
    _, y, _ = scipy.signal.lsim((Acl, Bcl, Cy, Dy), np.ones_like(t), t)
    t90, os_ = step_metrics(t, np.concatenate([[0.0], y[1:]]), 1.0)
    assert y[-1] == pytest.approx(1.0, abs=1e-3)
    assert t90 < 1.5 and os_ < 0.10


def test_lateral_poles_and_eigenvectors(lat):
    (A, B, C, Dm), d = lat
    ol = d.open_loop
    assert d.method == 'eigenstructure'
    roll, spiral, dr = d.poles[0], d.poles[1], d.poles[2]
    assert roll.real == pytest.approx(ol['roll'], rel=1e-6)
    assert spiral.real == pytest.approx(-1.0, abs=1e-6)
    assert abs(dr) == pytest.approx(ol['dr_wn'], rel=1e-6)
    assert -dr.real / abs(dr) == pytest.approx(0.65, abs=1e-6)
    # specified eigenvector components: no sideslip in roll and spiral, no roll in the dutch roll
    V = d.eigvecs
    assert abs(V[0, 0]) < 1e-8 * abs(V[3, 0]) + 1e-12
    assert abs(V[0, 1]) < 1e-8 * abs(V[3, 1]) + 1e-12
    assert abs(V[3, 2]) < 1e-8 * abs(V[0, 2]) + 1e-12


def test_lateral_output_feedback_and_prefilter(lat):
    (A, B, C, Dm), d = lat
    Acl, Bcl = D.lat_design_closed_loop(A, B, C, Dm, V0, THETA0, d)
    assert np.allclose(np.sort_complex(np.linalg.eigvals(Acl)), np.sort_complex(d.poles))
    x_ss = -np.linalg.solve(Acl, Bcl).ravel()
    assert x_ss[3] == pytest.approx(1.0)                 # unit DC gain phi / phi_cmd
    S = np.linalg.inv(np.eye(2) + d.K_y @ D.lateral_output_matrix(C, Dm, V0, THETA0)[1])
    Ct, Dt = D.lateral_output_matrix(C, Dm, V0, THETA0)
    u_ss = S @ (-d.K_y @ Ct @ x_ss + d.F)
    ny_ss = C[0] @ x_ss + Dm[0] @ u_ss
    assert ny_ss == pytest.approx(0.0, abs=1e-12)        # coordinated
    # step 30 deg: 90 % within 3 s, no overshoot beyond 5 %, small sideslip
    t = np.linspace(0, 10, 1001)
    _, _, x = scipy.signal.lsim((Acl, Bcl, np.eye(4), np.zeros((4, 1))),
                                np.full_like(t, math.radians(30)), t)
    t90, os_ = step_metrics(t, x[:, 3], math.radians(30))
    assert t90 < 3.0 and os_ < 0.05
    assert np.degrees(np.abs(x[:, 0])).max() < 2.0


def test_turn_compensated_outputs():
    C = np.eye(4)
    Ct, Dt = D.lateral_output_matrix(C, np.zeros((4, 2)), 50.0, 0.1)
    # steady turn at small phi: r = g/V cos(theta) phi, p = -g/V sin(theta) phi -> dr = dp = 0
    phi = 0.01
    x = np.array([0.0, -9.80665 / 50 * math.sin(0.1) * phi, 9.80665 / 50 * math.cos(0.1) * phi,
                  phi])
    y = Ct @ x
    assert y[1] == pytest.approx(0.0, abs=1e-15) and y[2] == pytest.approx(0.0, abs=1e-15)


def test_closed_loop_with_servo_dynamics_stable(lon, lat):
    # longitudinal: short period + integrator + 2nd-order servo, loop closed on outputs
    sp, d = lon
    Aa, Ba, Ca, _ = D.with_actuators(*sp, omega=25.0, zeta=0.7)
    n = Aa.shape[0]
    # states [alpha, q, de, de_dot, x_I]; u_cmd = -k_nz nz - k_q q - k_i x_I
    A = np.zeros((n + 1, n + 1))
    A[:n, :n] = Aa
    A[n, :n] = Ca[0]
    Ky = np.array([d.k_nz, d.k_q])
    A[:n, :n] -= Ba @ (Ky @ Ca[:2]).reshape(1, -1)
    A[:n, n] = -Ba[:, 0] * d.k_i
    assert np.linalg.eigvals(A).real.max() < 0
    # lateral
    (Al, Bl, Cl, Dl), dl = lat
    Ct, Dt = D.lateral_output_matrix(Cl, Dl, V0, THETA0)
    Aa, Ba, Ca, _ = D.with_actuators(Al, Bl, Ct, Dt, omega=25.0, zeta=0.7)
    Acl = Aa - Ba @ dl.K_y @ Ca
    assert np.linalg.eigvals(Acl).real.max() < 0
    # first-order variant as well
    Aa, Ba, Ca, _ = D.with_actuators(Al, Bl, Ct, Dt, omega=20.0)
    assert np.linalg.eigvals(Aa - Ba @ dl.K_y @ Ca).real.max() < 0


def test_lateral_modes_rejects_degenerate_model():
    with pytest.raises(ValueError, match='roll/spiral/dutch-roll'):
        D.lateral_modes(-np.eye(4))
