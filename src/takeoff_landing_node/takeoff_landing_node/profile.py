"""The takeoff and landing geometry and its trajectory data (ROS-free core of
takeoff_landing_node).

Every curve lies in the vertical plane of the runway centre line: the horizontal path is a
``traj_gen_node.geometry.Line`` from the threshold along the runway heading (horizontal
arclength S = runway-frame x), and the vertical profile ``h(S)`` (altitude MSL of the reference
point) has traj_gen's profile interface ``eval(S) -> (h, h', h'', h''', direction)``.  The
footpoint and the TrajectoryData are computed by traj_gen's own ``FootpointTracker.foot`` and
``OutputAssembler.assemble``, so dx, dy, dz, their rates, chi_T, gamma_T and their derivatives
have exactly traj_gen's definitions and signs (dy > 0 right of the path, dz > 0 below it, rates
in T).  Only ``V_K_F_dot`` is replaced by the phase's *desired* along-track acceleration.

Profiles (x = S, z wheel height = h - elevation - cg_height; docs/takeoff_landing.md):

* ``Flat``: the runway surface (ground roll, rollout): z = 0.
* ``SlopeBlend``: from (S0, h0) with slope m0 to slope m1 over a length L, with the slope a
  smoothstep ``h'(x) = m0 + (m1 - m0)(3u^2 - 2u^3)``, u = x / L, so h'' (hence gamma_T_dot)
  is continuous and zero at both ends; the rotation / climb-out (m0 = 0) and the go-around.
* ``LandingProfile``: the glide path through the aim point at the glide-path angle, the
  exponential flare (slope-continuous at its entry, ending at the touchdown sink rate at
  z = 0), then the runway surface.
"""
import math

from traj_gen_node.config import GeneratorConfig
from traj_gen_node.footpoint import FootpointTracker
from traj_gen_node.geometry import Line
from traj_gen_node.outputs import OutputAssembler

from traj_gen_node.runway import DEFAULT_CG_HEIGHT_M, flare_geometry

DEG = math.pi / 180.0


class Flat:
    """h = const (the reference point on its wheels on the runway)."""

    def __init__(self, h):
        self.h = float(h)

    def eval(self, S):
        return self.h, 0.0, 0.0, 0.0, 0


class SlopeBlend:
    """Level/sloped until S0, then a smoothstep slope change m0 -> m1 over L, then slope m1."""

    def __init__(self, S0, h0, m0, m1, L):
        self.S0, self.h0, self.m0, self.m1, self.L = float(S0), float(h0), float(m0), \
            float(m1), max(float(L), 1e-6)

    @classmethod
    def for_rate(cls, S0, h0, m0, m1, v_mps, gamma_dot_max_rad):
        """The blend whose peak dgamma/dt at v is about gamma_dot_max: max h'' = 1.5 dm / L."""
        L = 1.5 * abs(m1 - m0) * v_mps / max(gamma_dot_max_rad, 1e-6)
        return cls(S0, h0, m0, m1, max(L, 1.0))

    def eval(self, S):
        x = S - self.S0
        m0, dm, L = self.m0, self.m1 - self.m0, self.L
        d = 1 if self.m1 > 0 else -1 if self.m1 < 0 else 0
        if x <= 0.0:
            return self.h0 + m0 * x, m0, 0.0, 0.0, (1 if m0 > 0 else -1 if m0 < 0 else 0)
        if x >= L:
            return self.h0 + m0 * x + dm * L * 0.5 + dm * (x - L), \
                self.m1, 0.0, 0.0, d
        u = x / L
        h = self.h0 + m0 * x + dm * L * (u ** 3 - 0.5 * u ** 4)
        h1 = m0 + dm * (3 * u * u - 2 * u ** 3)
        h2 = dm * (6 * u - 6 * u * u) / L
        h3 = dm * (6 - 12 * u) / (L * L)
        return h, h1, h2, h3, d


class LandingProfile:
    """Glide path -> exponential flare -> runway, as altitude MSL of the reference point."""

    def __init__(self, landing, cg_height_m=DEFAULT_CG_HEIGHT_M, v_mps=None):
        self.cfg = landing
        self.h_ground = landing.runway.elevation_m + cg_height_m
        self.tg = math.tan(landing.glide_path_deg * DEG)
        self.v = landing.approach_tas_mps if v_mps is None else float(v_mps)
        self.tau, self.x_flare, self.x_td, self.lam = flare_geometry(
            landing.glide_path_deg, landing.aim_point_m, landing.flare_height_m,
            landing.touchdown_sink_mps, self.v)
        self.zc = -landing.touchdown_sink_mps * self.tau
        self.A = landing.flare_height_m - self.zc

    def final_approach_fix(self):
        """(north, east, altitude MSL) of the FAF: on the glide path final_approach_fix_m before
        the threshold, reference point (the route's last waypoint for the circuit)."""
        x = -self.cfg.final_approach_fix_m
        n, e, d = self.cfg.runway.to_ned(x, 0.0, self.eval(x)[0] - self.cfg.runway.elevation_m)
        return n, e, -d

    def wheel_height(self, S):
        return self.eval(S)[0] - self.h_ground

    def eval(self, S):
        if S < self.x_flare:
            return self.h_ground + (self.cfg.aim_point_m - S) * self.tg, -self.tg, 0.0, 0.0, -1
        if S < self.x_td:
            ex = self.A * math.exp(-(S - self.x_flare) / self.lam)
            lam = self.lam
            return self.h_ground + ex + self.zc, -ex / lam, ex / lam ** 2, -ex / lam ** 3, -1
        return self.h_ground, 0.0, 0.0, 0.0, 0


class Centreline:
    """The runway centre line as a traj_gen Line segment through the threshold (S = x)."""

    def __init__(self, runway):
        self.runway = runway
        self.seg = Line((runway.north_m, runway.east_m), runway.heading_rad, 1e9)
        self.seg.S0 = 0.0


class TrajectoryOnProfile:
    """Footpoint and TrajectoryData of an aircraft on a vertical profile above the centre line,
    computed by traj_gen's FootpointTracker / OutputAssembler (identical definitions)."""

    def __init__(self, runway, config=None):
        self.line = Centreline(runway)
        self.cfg = config or GeneratorConfig()
        self.prof = None
        self.s = None

    def set_profile(self, prof):
        self.prof = prof

    def footpoint(self, pos_ned):
        """Horizontal arclength S of the footpoint (the 3D condition x_T . (r_R - r_F) = 0)."""
        tr = FootpointTracker([self.line.seg], self.prof)
        self.s = tr.foot(0, float(pos_ned[0]), float(pos_ned[1]), -float(pos_ned[2]), self.s)
        return self.s

    def assemble(self, t_s, pos_ned, vel_ned, acc_ned=(0.0, 0.0, 0.0), segment=0,
                 v_dot_desired=None):
        """(TrajectoryData, footpoint speed dS/dt / cos gamma ... as traj_gen's Sdot)."""
        s = self.footpoint(pos_ned)
        out = OutputAssembler(self.prof, self.cfg)
        pn, pe, pd = (float(c) for c in pos_ned[:3])
        vn, ve, vd = (float(c) for c in vel_ned[:3])
        td = out.assemble(t_s, self.line.seg, segment, s, pn, pe, pd, vn, ve, vd,
                          tuple(float(a) for a in acc_ned), False)
        if v_dot_desired is not None:
            td.V_K_F_dot = float(v_dot_desired)
        td.segment_kind = out_kind(self.prof, s)
        return td, out.Sdot


def out_kind(prof, S):
    """The SEGMENT_KINDS name of the profile at S: 'climb', 'descent' or 'leg'."""
    d = prof.eval(S)[4]
    return 'climb' if d > 0 else 'descent' if d < 0 else 'leg'
