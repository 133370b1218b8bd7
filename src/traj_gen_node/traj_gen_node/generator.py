"""Online waypoint trajectory generation and T-frame deviations (ROS-free core of traj_gen_node).

::

    gen = TrajectoryGenerator(plan, GeneratorConfig())
    data = gen.update(t_s, pos_ned, vel_ned, wind_ned_est, tas_mps)   # TrajectoryData
    gen.path_points(ds_m=20.0)   # (N, 3) NED of the trajectory planned so far
    gen.planned                  # {'turn_radii_m': [...], 'loiter_radius_m': ..., ...}
    gen.rejoin(t_s, pos_ned, vel_ned)        # new generator: present state -> rest of the plan
    gen.loiter_here(t_s, pos_ned, vel_ned)   # new generator: endless loiter entered from here
    gen.replace_plan(plan, t_s, pos_ned, vel_ned)   # new generator: present state -> another plan

:class:`TrajectoryGenerator` composes the parts, one job a module: planner.py (``PathPlanner``:
the segments and the vertical profile built incrementally from the plan, the plan's progress),
footpoint.py (``FootpointTracker``: the footpoint on the active segment, segment switching),
outputs.py (``OutputAssembler``: T frame, deviations, trajectory angles and rates ->
``TrajectoryData``) and replan.py (rejoin / loiter here); config.py has ``GeneratorConfig``.
See docs/trajectory_generation.md for the constructions and the footpoint / rate formulas.
"""
import numpy as np

from . import replan
from .config import GeneratorConfig
from .footpoint import FootpointTracker
from .outputs import OutputAssembler, segment_kind
from .planner import PathPlanner, min_leg_fn

__all__ = ['GeneratorConfig', 'TrajectoryGenerator', 'min_leg_fn']


def _xyz(v):
    """The first three components of a vector as Python floats."""
    if isinstance(v, np.ndarray):
        return v.tolist()[:3]
    return float(v[0]), float(v[1]), float(v[2])


class TrajectoryGenerator:
    """Plans the path online and computes the trajectory controller's inputs (TrajectoryData)."""

    def __init__(self, plan, config=None):
        self.plan = plan
        self.cfg = config if config is not None else GeneratorConfig()
        self._planner = pl = PathPlanner(plan, self.cfg)
        self._tracker = FootpointTracker(pl.segs, pl.prof)
        self._out = OutputAssembler(pl.prof, self.cfg)
        self._initialized = False
        self._t_prev = None
        self._v_prev = None
        self._acc = (0.0, 0.0, 0.0)
        self.warnings = pl.warnings
        self.planned = pl.planned

    # ------------------------------------------------------------------ properties
    @property
    def complete(self):
        return self._planner.complete

    @property
    def segment_index(self):
        return self._tracker.i

    @property
    def segment_kind(self):
        segs = self._planner.segs
        if not segs:
            return ''
        return segment_kind(segs[self._tracker.i], self._out.prof_dir)

    @property
    def segments(self):
        """The planned horizontal segments (read-only use)."""
        return list(self._planner.segs)

    @property
    def profile(self):
        return self._planner.prof

    @property
    def footpoint_S(self):
        """Global horizontal arclength of the footpoint [m] (None before the first update)."""
        return self._tracker.S

    @property
    def footpoint_speed(self):
        """Horizontal footpoint speed dS/dt of the last update [m/s]."""
        return self._out.Sdot

    @property
    def airspeed_cmd_kt(self):
        """The commanded airspeed [kt] from the plan: of the leg to the next waypoint (a
        waypoint's ``airspeed_kt`` holds from its leg on; after the last: the last leg's)."""
        pl = self._planner
        j = pl.seg_tgt[self._tracker.i] if self._initialized else 0
        return pl.airspeed_cmd_kt(j)

    @property
    def next_waypoint(self):
        """The plan waypoint not yet reached on the active segment (None when none is left).

        A fly-by counts as reached when its turn ends, a fly-over when it is overflown, a
        loiter when its exit clothoid begins (a final loiter is never left)."""
        pl = self._planner
        j = pl.seg_tgt[self._tracker.i] if self._initialized else 0
        return pl.targets[j].wp if j < len(pl.targets) else None

    # ------------------------------------------------------------------ update
    def update(self, t_s, pos_ned, vel_ned, wind_ned_est=None, tas_mps=None, acc_ned=None):
        """Footpoint, deviations and T-frame rates for the aircraft state (see module doc).

        t_s [s], pos_ned [m], vel_ned [m/s] kinematic velocity, wind_ned_est [m/s] (horizontal
        part used for planning), tas_mps true airspeed (None: the plan's airspeed),
        acc_ned optional kinematic acceleration (default: finite difference of vel_ned).
        """
        pn, pe, pd = _xyz(pos_ned)
        vn, ve, vd = _xyz(vel_ned)
        pl = self._planner
        if wind_ned_est is not None:
            pl.wind = (float(wind_ned_est[0]), float(wind_ned_est[1]))
        if tas_mps is not None and tas_mps > 0.0:
            pl.tas = float(tas_mps)
        if acc_ned is not None:
            self._acc = (float(acc_ned[0]), float(acc_ned[1]), float(acc_ned[2]))
        elif self._t_prev is not None and t_s > self._t_prev:
            dt = t_s - self._t_prev
            v0 = self._v_prev
            self._acc = ((vn - v0[0]) / dt, (ve - v0[1]) / dt, (vd - v0[2]) / dt)
        self._t_prev, self._v_prev = t_s, (vn, ve, vd)
        hR = -pd

        ft = self._tracker
        if not self._initialized:
            pl.initial_plan()
            self._initialized = True
            ft.start(pn, pe, hR)
        i, s = ft.track(pn, pe, hR)
        while not pl.planning_done and i >= len(pl.segs) - 2:
            pl.plan_next()
            i, s = ft.track(pn, pe, hR)

        seg = pl.segs[i]
        if seg.kind == 'loiter':
            pl.loiter_progress(t_s, i, s)
        if pl.ext_index is not None and i >= pl.ext_index:
            pl.complete = True

        return self._out.assemble(t_s, seg, i, s, pn, pe, pd, vn, ve, vd, self._acc,
                                  pl.complete)

    # ------------------------------------------------------------------ the planned path
    def state_at(self, S):
        """Planned trajectory at global horizontal arclength S (within the planned part):
        dict(pos_ned, chi, gamma, kappa, dkappa, dgamma_dS, segment, s)."""
        return self._planner.state_at(S)

    def path_points(self, ds_m=20.0):
        """(N, 3) NED points of the trajectory planned so far (inf segments: one circle of a
        loiter, 1 km of the final extension line)."""
        return self._planner.path_points(ds_m)

    # ------------------------------------------------------------------ re-planning
    def rejoin(self, t_s, pos_ned, vel_ned, wind_ned_est=None, tas_mps=None):
        """A new generator from the present state on to the rest of the plan.

        The new plan (``dataclasses.replace`` of this plan) starts at the present position
        and altitude (-pos_ned[2]) on the course atan2(v_E, v_N) and has the waypoints from
        :attr:`next_waypoint` on, so the start capture turn (``geo.capture_turn``) turns onto
        the leg to it; then it flies on exactly like this plan (types, loiters, altitudes,
        config, airspeed).  A loiter being flown is rejoined with the turns / duration still
        to fly.  The trajectory starts at the present altitude (dz = 0); the climb/descent
        to the next waypoint's altitude runs on the capture leg.  Point waypoints (but the
        last) closer than the capture turn radius are skipped (warning).  After the plan is
        complete the new generator is complete from the start (on the final loiter, or
        straight on from the present state).  Radii use this generator's wind estimate and TAS
        (or wind_ned_est / tas_mps if given); the new generator has already processed
        (t_s, pos_ned, vel_ned).
        See docs/trajectory_generation.md, "Re-planning for the auto-flight modes".
        """
        return replan.rejoin(self, t_s, pos_ned, vel_ned, wind_ned_est, tas_mps)

    def replace_plan(self, plan, t_s, pos_ned, vel_ned, wind_ned_est=None, tas_mps=None):
        """A new generator from the present state on to another plan (a FlightPlan): the
        route replaced in flight (a mission uploaded by the ground station), joined like
        :meth:`rejoin` (capture turn onto the leg to its first waypoint not closer than the
        capture radius); its ``start`` is ignored.  See ``replan.replace_plan``."""
        return replan.replace_plan(self, plan, t_s, pos_ned, vel_ned, wind_ned_est, tas_mps)

    def loiter_here(self, t_s, pos_ned, vel_ned, radius_m=None, direction='right',
                    wind_ned_est=None, tas_mps=None):
        """A new generator that loiters about a centre abeam the present state, never complete.

        Plan: start = present state, one loiter waypoint at the present altitude with
        duration_s = inf.  The centre lies R + p to the ``direction`` side and m ahead
        (``geo.clothoid_shift``), so the path starts at the aircraft with its course and zero
        curvature and the loiter-entry clothoid ends on the circle of radius R (footpoint
        distance from the centre <= sqrt((R + p)^2 + m^2), R from the circle entry on).
        R: radius_m, default the 5 deg/s rule at V_a + |w| with the current wind (like the
        plan's loiters).  Wind/TAS estimates as in :meth:`rejoin`.
        """
        return replan.loiter_here(self, t_s, pos_ned, vel_ned, radius_m, direction,
                                  wind_ned_est, tas_mps)
