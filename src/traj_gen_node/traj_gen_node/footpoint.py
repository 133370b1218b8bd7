"""The footpoint search of the trajectory generation (ROS-free core of traj_gen_node).

:class:`FootpointTracker` finds the footpoint F of the aircraft on the planned path (the point
with ``x_T . (r_R - r_F) = 0``): horizontal projection on the active segment (warm-started at
the previous footpoint), then Newton on the 3D condition where the profile is not level, and
switches to the following segments when the footpoint runs beyond the active one's end - only
forward, so a later part of the path that happens to be closer is never jumped to.  See
docs/trajectory_generation.md, "Footpoint and rates".
"""
import math


class FootpointTracker:
    """The active segment ``i`` and the footpoint arclength ``s`` within it, on the planner's
    segment list ``segs`` and vertical profile ``prof`` (shared, they grow as planning goes)."""

    def __init__(self, segs, prof):
        self.segs = segs
        self.prof = prof
        self.i = 0                       # active segment
        self.s = None                    # footpoint arclength within the active segment

    @property
    def S(self):
        """Global horizontal arclength of the footpoint [m] (None before the first update)."""
        if self.s is None:
            return None
        return self.segs[self.i].S0 + self.s

    def start(self, pn, pe, hR):
        """The first footpoint, on segment 0 (no warm start)."""
        self.i, self.s = 0, None
        self.s = self.foot(0, pn, pe, hR, None)

    def foot(self, i, pn, pe, hR, s_guess):
        """Footpoint arclength on segment i of the aircraft at (pn, pe, altitude hR), from
        the horizontal projection (warm start s_guess) and Newton on the 3D condition."""
        seg = self.segs[i]
        s = seg.project((pn, pe), s_guess)
        prof = self.prof
        S0 = seg.S0
        for _ in range(8):
            h, h1, h2, _, _ = prof.eval(S0 + s)
            if h1 == 0.0 and h2 == 0.0:
                break
            n, e, chi, k, _ = seg.eval(s)
            ct, st = math.cos(chi), math.sin(chi)
            dN, dE = pn - n, pe - e
            a_h = dN * ct + dE * st
            dyy = -dN * st + dE * ct
            q = 1.0 + h1 * h1
            cg = 1.0 / math.sqrt(q)
            sgm = h1 * cg
            dD = h - hR
            g = cg * a_h - sgm * dD
            dz = sgm * a_h + cg * dD
            gp = -(h2 / q) * dz + cg * k * dyy - 1.0 / cg
            if gp > -0.2:
                gp = -0.2
            step = -g / gp
            s += step
            if abs(step) < 1e-9:
                break
        return s

    def track(self, pn, pe, hR):
        """(i, s) of the footpoint on the active segment or the following ones (monotone)."""
        i = self.i
        segs = self.segs
        s = self.foot(i, pn, pe, hR, self.s)
        while s > segs[i].length and i < len(segs) - 1:
            i += 1
            s = self.foot(i, pn, pe, hR, 0.0)
        self.i, self.s = i, s
        return i, s
