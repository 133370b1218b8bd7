"""The outputs of the trajectory generation's step (ROS-free core of traj_gen_node).

:class:`OutputAssembler` turns the footpoint on the planned path into the trajectory
controller's inputs (``TrajectoryData``): the T frame at the footpoint (``chi_T``,
``gamma_T``), the deviations ``dx, dy, dz`` and their rates, the footpoint speed and the
trajectory angles' rates and second derivatives (paper eqs. (1)-(2), (29)-(30); formulas in
docs/trajectory_generation.md, "Footpoint and rates").
"""
import math

import numpy as np

from autoflight_common.state import TrajectoryData

from .geometry import TWO_PI


def segment_kind(seg, prof_dir):
    """The segment's kind, a leg's as 'climb' / 'descent' where the profile climbs / descends."""
    if seg.kind == 'leg' and prof_dir:
        return 'climb' if prof_dir > 0 else 'descent'
    return seg.kind


class OutputAssembler:
    """The step's outputs on the vertical profile ``prof`` (shared with the planner); keeps
    the last step's horizontal footpoint speed ``Sdot`` and profile direction ``prof_dir``."""

    def __init__(self, prof, cfg):
        self.prof = prof
        self.cfg = cfg
        self.prof_dir = 0
        self.Sdot = None

    def assemble(self, t_s, seg, i, s, pn, pe, pd, vn, ve, vd, acc, complete):
        """TrajectoryData of the aircraft at (pn, pe, pd) with velocity (vn, ve, vd) and
        acceleration acc (a 3-tuple, NED) whose footpoint is s on segment seg (index i)."""
        n, e, chi, k, dk = seg.eval(s)
        h, h1, h2, h3, pdir = self.prof.eval(seg.S0 + s)
        self.prof_dir = pdir
        ct, st = math.cos(chi), math.sin(chi)
        q = 1.0 + h1 * h1
        cg = 1.0 / math.sqrt(q)
        sgm = h1 * cg
        g1 = h2 / q                                    # dgamma/dS
        g2 = h3 / q - 2.0 * h1 * h2 * h2 / (q * q)     # d2gamma/dS2
        dN, dE, dD = pn - n, pe - e, pd + h
        a_h = dN * ct + dE * st
        dx = cg * a_h - sgm * dD
        dy = -dN * st + dE * ct
        dz = sgm * a_h + cg * dD
        vt = vn * ct + ve * st
        vy = -vn * st + ve * ct
        Vx = cg * vt - sgm * vd
        Vz = sgm * vt + cg * vd
        den = 1.0 / cg - k * cg * dy + g1 * dz
        dmin = self.cfg.min_denominator
        if den < dmin:
            den = dmin
        Sd = Vx / den                                  # horizontal footpoint speed dS/dt
        dx_dot = Sd * (-g1 * dz + cg * k * dy) + Vx - Sd / cg
        dy_dot = vy - k * Sd * (cg * dx + sgm * dz)
        dz_dot = Vz + Sd * (g1 * dx + k * sgm * dy)
        chi_dot = k * Sd
        gam_dot = g1 * Sd
        an, ae, ad = acc
        Ax = cg * (an * ct + ae * st) - sgm * ad
        Nd = Sd * (-g1 * Vz + cg * k * vy) + Ax
        Dd = Sd * (sgm / (cg * cg) * g1 - dk * cg * dy + k * sgm * g1 * dy + g2 * dz) \
            - k * cg * dy_dot + g1 * dz_dot
        Sdd = (Nd - Sd * Dd) / den
        chi_ddot = dk * Sd * Sd + k * Sdd
        gam_ddot = g2 * Sd * Sd + g1 * Sdd
        VF_dot = Sdd / cg + Sd * Sd * sgm * g1 / (cg * cg)
        self.Sdot = Sd
        return TrajectoryData(
            t_s=t_s, dx=dx, dy=dy, dz=dz, dx_dot=dx_dot, dy_dot=dy_dot, dz_dot=dz_dot,
            chi_T=(chi + math.pi) % TWO_PI - math.pi, gamma_T=math.atan(h1),
            chi_T_dot=chi_dot, gamma_T_dot=gam_dot, chi_T_ddot=chi_ddot, gamma_T_ddot=gam_ddot,
            V_K_F_dot=VF_dot, ref_pos_ned=np.array([n, e, -h]), segment=i,
            segment_kind=segment_kind(seg, pdir), complete=complete)
