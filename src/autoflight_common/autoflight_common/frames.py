"""Frames and rotations: the one place where frame math lives.

Conventions (see docs/interfaces.md):

* O  local north-east-down (NED) frame about the plan origin (flat earth).
* B  body frame, forward-right-down (FRD), origin at the centre of gravity.
* B' body frame rotated by heading Psi and pitch Theta only (no roll).
* K  kinematic frame: x along the kinematic (ground) velocity, angles chi_K, gamma_K.
* A  aerodynamic frame: x along the air-relative velocity (alpha, beta).
* T  trajectory frame at the footpoint: x along the desired velocity,
     z down in the vertical plane through x, y horizontal (chi_T, gamma_T).

All matrices are *passive* transformation matrices ``T_XY`` that map the
coordinates of a vector given in frame Y to its coordinates in frame X:
``v_X = T_XY @ v_Y``.  Elementary rotations are::

    R_x(a) = [[1, 0, 0], [0, ca, sa], [0, -sa, ca]]
    R_y(a) = [[ca, 0, -sa], [0, 1, 0], [sa, 0, ca]]
    R_z(a) = [[ca, sa, 0], [-sa, ca, 0], [0, 0, 1]]

Quaternions are Hamilton quaternions ``(w, x, y, z)`` of the rotation that
takes NED axes onto body axes, i.e. the active rotation body -> NED.  This is
exactly the orientation of ``base_link_frd`` in ``ned`` as a ROS
``geometry_msgs/Quaternion`` expects (field order x, y, z, w there).

Two forms of the same math: the functions returning ``numpy`` arrays (the public boundary,
tests, set-up code) and, for the per-step hot paths, ``*_f`` variants in plain Python floats
(``math`` only) that return tuples: a matrix as a tuple of three row tuples, a vector as a
3-tuple.  The array functions are built from the float ones (``np.array(X_f(...))``), so both
forms hold the same numbers.  ``mat_vec`` / ``mat_T_vec`` apply such a tuple matrix (or its
transpose) to a 3-vector, summing left to right.
"""
import math

import numpy as np


def wrap_pi(a):
    """Wrap an angle [rad] (scalar or array) to [-pi, pi)."""
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi if isinstance(a, np.ndarray) \
        else (a + math.pi) % (2.0 * math.pi) - math.pi


def wrap_2pi(a):
    """Wrap an angle [rad] to [0, 2 pi)."""
    return a % (2.0 * math.pi)


def _as_floats(v):
    """A short vector as Python floats (``ndarray.tolist()`` is the fast exact path)."""
    return v.tolist() if isinstance(v, np.ndarray) else v


def mat_vec(T, v):
    """T v for a tuple-of-rows 3x3 matrix ``T`` and a 3-vector ``v`` (plain floats)."""
    (t00, t01, t02), (t10, t11, t12), (t20, t21, t22) = T
    a, b, c = _as_floats(v)
    return (t00 * a + t01 * b + t02 * c,
            t10 * a + t11 * b + t12 * c,
            t20 * a + t21 * b + t22 * c)


def mat_T_vec(T, v):
    """T^T v for a tuple-of-rows 3x3 matrix ``T`` and a 3-vector ``v`` (plain floats)."""
    (t00, t01, t02), (t10, t11, t12), (t20, t21, t22) = T
    a, b, c = _as_floats(v)
    return (t00 * a + t10 * b + t20 * c,
            t01 * a + t11 * b + t21 * c,
            t02 * a + t12 * b + t22 * c)


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


def rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def T_BO(psi, theta, phi):
    """NED -> body: R_x(Phi) R_y(Theta) R_z(Psi) (yaw-pitch-roll sequence)."""
    cps, sps = math.cos(psi), math.sin(psi)
    cth, sth = math.cos(theta), math.sin(theta)
    cph, sph = math.cos(phi), math.sin(phi)
    return np.array([
        [cth * cps, cth * sps, -sth],
        [sph * sth * cps - cph * sps, sph * sth * sps + cph * cps, sph * cth],
        [cph * sth * cps + sph * sps, cph * sth * sps - sph * cps, cph * cth],
    ])


def T_yz_f(b, a):
    """R_y(b) R_z(a) in plain floats (tuple of rows), multiplied out::

        [[cb ca, cb sa, -sb], [-sa, ca, 0], [sb ca, sb sa, cb]]
    """
    ca, sa = math.cos(a), math.sin(a)
    cb, sb = math.cos(b), math.sin(b)
    return ((cb * ca, cb * sa, -sb), (-sa, ca, 0.0), (sb * ca, sb * sa, cb))


def T_BprimeO_f(psi, theta):
    """T_BprimeO in plain floats (tuple of rows)."""
    return T_yz_f(theta, psi)


def T_BprimeO(psi, theta):
    """NED -> B' (heading and pitch only), used in eq. (4): R_y(Theta) R_z(Psi)."""
    return np.array(T_yz_f(theta, psi))


def T_KO_f(chi, gamma):
    """T_KO in plain floats (tuple of rows)."""
    return T_yz_f(gamma, chi)


def T_KO(chi, gamma):
    """NED -> kinematic frame: R_y(gamma) R_z(chi)."""
    return np.array(T_yz_f(gamma, chi))


def T_OK(chi, gamma):
    """Kinematic -> NED, T_OK(-gamma_K, -chi_K) of eq. (4)."""
    return T_KO(chi, gamma).T


def T_TO(chi_T, gamma_T):
    """NED -> trajectory frame: R_y(gamma_T) R_z(chi_T)."""
    return T_KO(chi_T, gamma_T)


def T_TK(gamma_K, delta_chi, gamma_T):
    """Kinematic -> trajectory frame, eq. (38): R_y(gamma_T) R_z(-dchi) R_y(-gamma_K)."""
    return rot_y(gamma_T) @ rot_z(-delta_chi) @ rot_y(-gamma_K)


def euler_from_T_BO(T):
    """(psi, theta, phi) [rad] from a NED -> body matrix."""
    phi = math.atan2(T[1, 2], T[2, 2])
    theta = -math.asin(max(-1.0, min(1.0, T[0, 2])))
    psi = math.atan2(T[0, 1], T[0, 0])
    return psi, theta, phi


def quat_from_euler(psi, theta, phi):
    """Hamilton quaternion (w, x, y, z) of the body attitude from Euler angles."""
    cps, sps = math.cos(0.5 * psi), math.sin(0.5 * psi)
    cth, sth = math.cos(0.5 * theta), math.sin(0.5 * theta)
    cph, sph = math.cos(0.5 * phi), math.sin(0.5 * phi)
    return np.array([
        cph * cth * cps + sph * sth * sps,
        sph * cth * cps - cph * sth * sps,
        cph * sth * cps + sph * cth * sps,
        cph * cth * sps - sph * sth * cps,
    ])


def T_BO_from_quat_f(q):
    """NED -> body matrix from a quaternion (w, x, y, z) (normalised here), plain floats
    (tuple of rows)."""
    w, x, y, z = _as_floats(q)
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if n == 0.0:
        n = math.nan            # a zero quaternion gives NaN (as numpy's 0 / 0), not an error
    w, x, y, z = w / n, x / n, y / n, z / n
    return ((w * w + x * x - y * y - z * z, 2.0 * (x * y + w * z), 2.0 * (x * z - w * y)),
            (2.0 * (x * y - w * z), w * w - x * x + y * y - z * z, 2.0 * (y * z + w * x)),
            (2.0 * (x * z + w * y), 2.0 * (y * z - w * x), w * w - x * x - y * y + z * z))


def T_BO_from_quat(q):
    """NED -> body matrix from a quaternion (w, x, y, z) (normalised here)."""
    return np.array(T_BO_from_quat_f(q))


def body_to_ned_f(q, v_b):
    """T_OB v_b = T_BO(q)^T v_b in plain floats (e.g. the kinematic velocity in NED)."""
    return mat_T_vec(T_BO_from_quat_f(q), v_b)


def ned_to_body_f(q, v_ned):
    """T_BO(q) v_ned in plain floats."""
    return mat_vec(T_BO_from_quat_f(q), v_ned)


def euler_from_quat(q):
    """(psi, theta, phi) [rad] from a quaternion (w, x, y, z)."""
    w, x, y, z = _as_floats(q)
    n2 = w * w + x * x + y * y + z * z
    if n2 == 0.0:
        n2 = math.nan           # a zero quaternion gives NaN (as numpy's 0 / 0), not an error
    phi = math.atan2(2.0 * (y * z + w * x), w * w - x * x - y * y + z * z)
    s = max(-1.0, min(1.0, 2.0 * (w * y - x * z) / n2))
    theta = math.asin(s)
    psi = math.atan2(2.0 * (x * y + w * z), w * w + x * x - y * y - z * z)
    return psi, theta, phi


def kinematic_angles(v_ned):
    """(V_K, chi_K, gamma_K) from the NED kinematic velocity [m/s]."""
    if isinstance(v_ned, np.ndarray):
        vn, ve, vd = v_ned.tolist()[:3]
    else:
        vn, ve, vd = float(v_ned[0]), float(v_ned[1]), float(v_ned[2])
    vh = math.hypot(vn, ve)
    return math.sqrt(vh * vh + vd * vd), math.atan2(ve, vn), math.atan2(-vd, vh)


def velocity_from_angles(V, chi, gamma):
    """NED velocity of speed V along course chi and flight-path angle gamma."""
    cg = math.cos(gamma)
    return np.array([V * cg * math.cos(chi), V * cg * math.sin(chi), -V * math.sin(gamma)])


def air_angles(v_air_body):
    """(V_A, alpha, beta) from the air-relative velocity in body axes [m/s]."""
    u, v, w = float(v_air_body[0]), float(v_air_body[1]), float(v_air_body[2])
    V = math.sqrt(u * u + v * v + w * w)
    if V < 1e-9:
        return 0.0, 0.0, 0.0
    return V, math.atan2(w, u), math.asin(max(-1.0, min(1.0, v / V)))


def wind_ned_from(speed_mps, from_rad):
    """Steady wind velocity in NED for a wind of given speed blowing *from* a direction."""
    return np.array([-speed_mps * math.cos(from_rad), -speed_mps * math.sin(from_rad), 0.0])


def euler_rates(p, q, r, theta, phi):
    """(psi_dot, theta_dot, phi_dot) from body rates (strapdown kinematics)."""
    sph, cph = math.sin(phi), math.cos(phi)
    cth = math.cos(theta)
    tth = math.tan(theta)
    phi_dot = p + (q * sph + r * cph) * tth
    theta_dot = q * cph - r * sph
    psi_dot = (q * sph + r * cph) / cth
    return psi_dot, theta_dot, phi_dot
