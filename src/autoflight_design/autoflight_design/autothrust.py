"""Autothrust gains from the plant's linearization (docs/inner_loop.md, "Autothrust"). ROS-free.

The runtime autothrust (``autopilot_node.autothrust.Autothrust``) and its pole placement for
the first-order speed model (``autopilot_node.autothrust.design_gains``) fly with the autopilot;
what is here reads that speed model off the longitudinal linear model of the plant
(``plant_sim_node.linearize.LinearModel.longitudinal()``), which only the design needs.
``autoflight design-inner-loop`` prints the gains it gives at the configured speed.
"""
from autopilot_node.autothrust import design_gains


def speed_dynamics(A, B, C):
    """First-order speed model (a, b) from the longitudinal linear model.

    A, B, C of ``LinearModel.longitudinal()``: states [V, alpha, q, theta], inputs
    [elevator, throttle], outputs [nz, q, alpha, V].  With the inner loop holding the
    load factor (dnz = 0, short period settled, flight-path angle frozen so that
    dtheta = dalpha) the angle of attack follows the speed, dalpha = k dV with
    k = -(dnz/dV) / (dnz/dalpha), and

        dV' = (A_VV + (A_Valpha + A_Vtheta) k) dV + B_Vthrottle dthrottle = -a dV + b dthrottle.
    """
    k = -C[0][0] / C[0][1]
    a = -(A[0][0] + (A[0][1] + A[0][3]) * k)
    return float(a), float(B[0][1])


def design_from_linear(A, B, C, omega=0.3, zeta=0.9, tas_per_cas=1.0):
    """(kp, ki) per m/s of *calibrated* airspeed error from the longitudinal linear model
    (:func:`speed_dynamics`); ``tas_per_cas`` = dTAS/dCAS at the design point."""
    a, b = speed_dynamics(A, B, C)
    kp, ki = design_gains(a, b, omega, zeta)
    return kp * tas_per_cas, ki * tas_per_cas
