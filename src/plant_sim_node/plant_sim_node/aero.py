"""Aerodynamic coefficients of the DA42-class plant: stability-derivative build-up.

Axes and nondimensionalisation (docs/plant.md, section "Aerodynamics"):

* CL, CD, Cl, Cn and their derivatives are stability-axis quantities (x_S along the projection
  of the air-relative velocity on the body x-z plane): lift normal to it, drag opposite to it,
  roll and yaw rates p_S = p cos(a) + r sin(a), r_S = r cos(a) - p sin(a), and the returned
  rolling/yawing moments are rotated back to body axes, Cl_B = Cl_S cos(a) - Cn_S sin(a),
  Cn_B = Cl_S sin(a) + Cn_S cos(a).  CY, Cm act in body axes.  The moment reference point is
  the centre of gravity.
* Rates are air-relative (omega_b - gust_rates) and nondimensional:
  p_hat = p_S b / (2V), q_hat = q c / (2V), r_hat = r_S b / (2V).
* Surface signs as in docs/architecture.md: elevator + trailing edge down (Cm_de < 0),
  aileron + right wing down (Cl_da > 0), rudder + trailing edge left (Cn_dr < 0).

Static lift with a smooth stall (Beard & McLain, "Small Unmanned Aircraft", 2012, eq. 4.9,
with a sin(2 alpha) post-stall branch instead of the flat plate)::

    sigma(a) = (1 + e^(-M (a - a0)) + e^(M (a + a0))) / ((1 + e^(-M (a - a0))) (1 + e^(M (a + a0))))
    CL_st(a) = (1 - sigma) (CL0 + CL_alpha a) + sigma CL_poststall sin(2 a)

    CL = CL_st + CL_q q_hat + CL_de de              (+ CL_alphadot alphadot_hat in dynamics.py)
    CD = CD0 + CL^2 / (pi e AR) + CD_beta2 beta^2 + CD_de2 de^2 + sigma CD_poststall sin^2(a)
    CY = CY_beta beta + CY_p p_hat + CY_r r_hat + CY_dr dr
    Cl = Cl_beta beta + Cl_p p_hat + (Cl_r + Cl_r_CL CL) r_hat + Cl_da da + Cl_dr dr
    Cm = Cm0 + Cm_alpha a + Cm_q q_hat + Cm_de de   (+ Cm_alphadot alphadot_hat in dynamics.py)
    Cn = Cn_beta beta + (Cn_p + Cn_p_CL CL) p_hat + Cn_r r_hat + Cn_da da + Cn_dr dr

Plain ``math`` floats only: this runs four times per plant step.
"""
import math

_EXP_MAX = 60.0


class AeroModel:
    """Coefficient evaluation with the parameters cached as attributes."""

    def __init__(self, params):
        p = params
        self.S = p.wing_area_m2
        self.b = p.span_m
        self.c = p.mac_m
        self.CL0, self.CLa, self.CLq, self.CLad, self.CLde = (
            p.CL0, p.CL_alpha, p.CL_q, p.CL_alphadot, p.CL_de)
        self.a0 = math.radians(p.alpha_stall_deg)
        self.M = p.stall_sharpness
        self.CLps = p.CL_poststall
        self.CD0, self.k = p.CD0, p.k_induced
        self.CDb2, self.CDde2, self.CDps = p.CD_beta2, p.CD_de2, p.CD_poststall
        self.CYb, self.CYp, self.CYr, self.CYdr = p.CY_beta, p.CY_p, p.CY_r, p.CY_dr
        self.Clb, self.Clp, self.Clr, self.ClrCL, self.Clda, self.Cldr = (
            p.Cl_beta, p.Cl_p, p.Cl_r, p.Cl_r_CL, p.Cl_da, p.Cl_dr)
        self.Cm0, self.Cma, self.Cmq, self.Cmad, self.Cmde = (
            p.Cm0, p.Cm_alpha, p.Cm_q, p.Cm_alphadot, p.Cm_de)
        self.Cnb, self.Cnp, self.CnpCL, self.Cnr, self.Cnda, self.Cndr = (
            p.Cn_beta, p.Cn_p, p.Cn_p_CL, p.Cn_r, p.Cn_da, p.Cn_dr)
        # flap increments at LDG (flap fraction 1), linear in the flap fraction
        self.dCLf, self.dCDf, self.dCmf = p.dCL_flap, p.dCD_flap, p.dCm_flap
        self.da0f = math.radians(p.dalpha_stall_flap_deg)

    def stall_sigma(self, alpha, flap=0.0):
        """Blending weight: 0 in attached flow, 1 fully stalled."""
        M, a0 = self.M, self.a0 + self.da0f * flap
        e1 = math.exp(min(-M * (alpha - a0), _EXP_MAX))
        e2 = math.exp(min(M * (alpha + a0), _EXP_MAX))
        return (1.0 + e1 + e2) / ((1.0 + e1) * (1.0 + e2))

    def lift_static(self, alpha, flap=0.0):
        """(CL_st, sigma) at angle of attack alpha [rad] and flap fraction ``flap`` (0 UP,
        1 LDG)."""
        s = self.stall_sigma(alpha, flap)
        CL0 = self.CL0 + self.dCLf * flap if flap else self.CL0
        return (1.0 - s) * (CL0 + self.CLa * alpha) + s * self.CLps * math.sin(2.0 * alpha), s

    def cl_max(self, flap=0.0):
        """(CL_st,max, alpha at CL_st,max) of the static lift curve (golden-section search)."""
        lo, hi = 0.0, self.a0 + 10.0 / self.M
        g = 0.5 * (math.sqrt(5.0) - 1.0)
        x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
        f1, f2 = self.lift_static(x1, flap)[0], self.lift_static(x2, flap)[0]
        for _ in range(80):
            if f1 < f2:
                lo, x1, f1 = x1, x2, f2
                x2 = lo + g * (hi - lo)
                f2 = self.lift_static(x2, flap)[0]
            else:
                hi, x2, f2 = x2, x1, f1
                x1 = hi - g * (hi - lo)
                f1 = self.lift_static(x1, flap)[0]
        a = 0.5 * (lo + hi)
        return self.lift_static(a, flap)[0], a

    def coefficients(self, alpha, beta, V, p, q, r, de, da, dr, flap=0.0):
        """(CL, CD, CY, Cl, Cm, Cn) without the alphadot terms; Cl, Cn in body axes.

        alpha, beta [rad], V airspeed [m/s] (> 0), p, q, r air-relative body rates [rad/s],
        de, da, dr surface positions [rad], ``flap`` the flap fraction (0 UP .. 1 LDG; 0 adds
        no arithmetic).
        """
        CL0, CD0, Cm0, a0 = self.CL0, self.CD0, self.Cm0, self.a0
        if flap != 0.0:
            CL0 += self.dCLf * flap
            CD0 += self.dCDf * flap
            Cm0 += self.dCmf * flap
            a0 += self.da0f * flap
        inv2V = 0.5 / V
        ca, sa = math.cos(alpha), math.sin(alpha)
        b = self.b
        ph = (p * ca + r * sa) * b * inv2V        # stability-axis roll rate
        qh = q * self.c * inv2V
        rh = (r * ca - p * sa) * b * inv2V        # stability-axis yaw rate
        # CL_st, sigma: lift_static / stall_sigma written out (this runs four times a step)
        M = self.M
        e1 = -M * (alpha - a0)
        e1 = math.exp(_EXP_MAX if e1 > _EXP_MAX else e1)
        e2 = M * (alpha + a0)
        e2 = math.exp(_EXP_MAX if e2 > _EXP_MAX else e2)
        s = (1.0 + e1 + e2) / ((1.0 + e1) * (1.0 + e2))
        CLst = (1.0 - s) * (CL0 + self.CLa * alpha) + s * self.CLps * math.sin(2.0 * alpha)
        CL = CLst + self.CLq * qh + self.CLde * de
        CD = (CD0 + self.k * CL * CL + self.CDb2 * beta * beta + self.CDde2 * de * de
              + s * self.CDps * sa * sa)
        CY = self.CYb * beta + self.CYp * ph + self.CYr * rh + self.CYdr * dr
        Cl = (self.Clb * beta + self.Clp * ph + (self.Clr + self.ClrCL * CL) * rh
              + self.Clda * da + self.Cldr * dr)
        Cm = Cm0 + self.Cma * alpha + self.Cmq * qh + self.Cmde * de
        Cn = (self.Cnb * beta + (self.Cnp + self.CnpCL * CL) * ph + self.Cnr * rh
              + self.Cnda * da + self.Cndr * dr)
        # stability -> body axes (rotation by alpha about y)
        return CL, CD, CY, Cl * ca - Cn * sa, Cm, Cl * sa + Cn * ca
