"""Re-planning for the auto-flight modes (ROS-free core of traj_gen_node).

:func:`rejoin`, :func:`loiter_here` and :func:`replace_plan` build a new generator (of the old one's class, with its
configuration) on a plan that starts at the present state: on to the rest of the old one's plan,
or into an endless loiter entered from here, or on to a new plan (a route uploaded in flight).  ``TrajectoryGenerator.rejoin`` / ``loiter_here``
are these, with their documentation; see docs/trajectory_generation.md, "Re-planning for the
auto-flight modes".
"""
import copy
import dataclasses
import math

from . import geometry as geo
from .geometry import TWO_PI
from .planner import start_speed_mps


def rejoin(gen, t_s, pos_ned, vel_ned, wind_ned_est=None, tas_mps=None):
    """``gen.rejoin(...)``: a new generator from the present state on to the rest of the plan."""
    pl, ft = gen._planner, gen._tracker
    start = _present(pos_ned, vel_ned)
    est = _estimates(pl, wind_ned_est, tas_mps)
    if pl.complete:
        return _completed(gen, t_s, pos_ned, vel_ned, start, est)
    if not gen._initialized:
        wps = list(gen.plan.waypoints) if gen.plan.start is None else \
            [tg.wp for tg in pl.targets]
    else:
        j = pl.seg_tgt[ft.i]
        wps = [tg.wp for tg in pl.targets[j:]]
        if wps and pl.targets[j].type == 'loiter' and \
                pl.segs[ft.i].kind in ('loiter_entry', 'loiter'):
            wps[0] = _loiter_rest(pl, ft, t_s, pl.targets[j])
    if not wps:
        return _completed(gen, t_s, pos_ned, vel_ned, start, est)
    warnings = []
    P = (start['north_m'], start['east_m'])
    R_cap, _ = pl.turn_params(est[2])         # the start capture turn's radius

    def dist(w):
        return math.hypot(w.north_m - P[0], w.east_m - P[1])

    while len(wps) > 1 and wps[0].type != 'loiter' and dist(wps[0]) < R_cap:
        warnings.append('rejoin: waypoint %s only %.0f m away (capture radius %.0f m); '
                        'skipped' % (wps[0].index, dist(wps[0]), R_cap))
        wps.pop(0)
    if wps[0].type == 'loiter':
        wps[0] = _loiter_join(pl, wps[0], start, est, warnings)
    elif dist(wps[0]) < 1.0:            # over the last waypoint: the plan is complete
        return _completed(gen, t_s, pos_ned, vel_ned, start, est)
    return _spawn(gen, _replace(gen.plan, airspeed_kt=gen.airspeed_cmd_kt, start=start,
                                  waypoints=wps), t_s, pos_ned, vel_ned,
                  est, warnings)


def replace_plan(gen, plan, t_s, pos_ned, vel_ned, wind_ned_est=None, tas_mps=None):
    """``gen.replace_plan(...)``: a new generator from the present state on to ``plan`` (a
    FlightPlan, e.g. a mission uploaded in flight), joined as :func:`rejoin` joins the rest of
    a plan: a capture turn from the present position and course onto the leg to its first
    waypoint (point waypoints closer than the capture radius skipped, with a warning), then
    the new plan as it is.  The plan's own ``start`` is ignored (the aircraft is flying);
    gen's wind and TAS estimates, configuration and acceleration estimate carry over."""
    fresh = type(gen)(_replace(plan, start=None), gen.cfg)
    fresh._planner.wind, fresh._planner.tas = gen._planner.wind, gen._planner.tas
    fresh._t_prev, fresh._v_prev, fresh._acc = gen._t_prev, gen._v_prev, gen._acc
    return rejoin(fresh, t_s, pos_ned, vel_ned, wind_ned_est, tas_mps)


def loiter_here(gen, t_s, pos_ned, vel_ned, radius_m=None, direction='right',
                wind_ned_est=None, tas_mps=None):
    """``gen.loiter_here(...)``: a new generator that loiters about a centre abeam the present
    state, never complete."""
    if direction not in ('left', 'right'):
        raise ValueError("direction must be 'left' or 'right', got %r" % (direction,))
    start = _present(pos_ned, vel_ned)
    est = _estimates(gen._planner, wind_ned_est, tas_mps)
    c, R = _here_centre(gen._planner, start, direction, radius_m, est)
    base = gen.plan.waypoints[-1]
    # held where the present climb or descent levels off (the new planner's level-off at its
    # start speed and vertical rate limit), not back at the present altitude
    V = start_speed_mps(est[1], gen.airspeed_cmd_kt, est[0])
    alt = start['alt_m'] + geo.VerticalProfile.level_off_height(
        math.tan(start['gamma_rad']), gen._planner._vert_accel(V))
    wp = _replace(base, north_m=c[0], east_m=c[1], alt_m=alt, type='loiter',
                  radius_m=R, direction=direction, turns=None, duration_s=math.inf,
                  index=None, airspeed_kt=None)
    return _spawn(gen, _replace(gen.plan, airspeed_kt=gen.airspeed_cmd_kt, start=start,
                                  waypoints=[wp]), t_s, pos_ned, vel_ned,
                  est)


def _present(pos_ned, vel_ned):
    """Start dict of the present state (course from the horizontal velocity, the flight-path
    angle ``gamma_rad`` the vertical profile begins on)."""
    vn, ve, vd = float(vel_ned[0]), float(vel_ned[1]), float(vel_ned[2])
    return {'north_m': float(pos_ned[0]), 'east_m': float(pos_ned[1]),
            'alt_m': -float(pos_ned[2]), 'heading_rad': math.atan2(ve, vn),
            'gamma_rad': math.atan2(-vd, math.hypot(vn, ve))}


def _estimates(pl, wind_ned_est, tas_mps):
    """(wind_ne, tas, V_a + |w|) for re-planning: the given estimates, else the planner pl's;
    V_a + |w| is the speed of the start capture turn and of loiters."""
    wind = pl.wind if wind_ned_est is None else \
        (float(wind_ned_est[0]), float(wind_ned_est[1]))
    tas = float(tas_mps) if tas_mps is not None and tas_mps > 0.0 else pl.tas
    return wind, tas, max(tas, pl.airspeed_cmd) + math.hypot(*wind)


def _here_centre(pl, start, direction, radius_m, est):
    """(centre, R) of the loiter circle entered tangentially from the start state: the
    entry clothoid (0 -> 1/R over L) starts there, the centre lies m + 1 cm ahead and
    R + p to the turn side (geo.clothoid_shift; the 1 cm keeps the entry from starting
    behind the leg start by round-off)."""
    R, L = pl.turn_params(est[2], radius_m)
    p, m = geo.clothoid_shift(R, L)
    sg = -1.0 if direction == 'left' else 1.0
    chi = start['heading_rad']
    a, b = m + 0.01, sg * (R + p)
    return (start['north_m'] + a * math.cos(chi) - b * math.sin(chi),
            start['east_m'] + a * math.sin(chi) + b * math.cos(chi)), R


def _loiter_join(pl, wp, start, est, warnings):
    """The loiter waypoint to capture first: re-centred onto the tangential entry from the
    start state if that moves it by less than R/4 (the aircraft is flying the circle
    already; the capture turn would loop or find no tangent), moved 1 m if the start is
    over its centre (the generator would take it for the start point)."""
    c, R = _here_centre(pl, start, getattr(wp, 'direction', 'right'),
                        getattr(wp, 'radius_m', None), est)
    shift = math.hypot(c[0] - wp.north_m, c[1] - wp.east_m)
    if shift < 0.25 * R:
        warnings.append('rejoin: loiter %s re-centred by %.0f m for a tangential entry'
                        % (wp.index, shift))
        return _replace(wp, north_m=c[0], east_m=c[1])
    if math.hypot(wp.north_m - start['north_m'], wp.east_m - start['east_m']) < 1.0:
        chi = start['heading_rad']
        warnings.append('rejoin: over the centre of loiter %s; centre moved 1 m' % wp.index)
        return _replace(wp, north_m=wp.north_m + math.cos(chi),
                        east_m=wp.east_m + math.sin(chi))
    return wp


def _loiter_rest(pl, ft, t_s, tg):
    """Loiter waypoint of target tg with the turns / duration still to fly (counted from
    the circle entry, like the plan's)."""
    if pl.segs[ft.i].kind != 'loiter':
        return tg.wp                     # still on the entry clothoid: all of it
    turns, dur = pl.loiter_amount(tg)
    if dur is not None:
        t0 = pl.loiter_t0 if pl.loiter_t0 is not None else t_s
        return _replace(tg.wp, duration_s=max(dur - (t_s - t0), 0.0), turns=None)
    flown = max(ft.s, 0.0) / (TWO_PI * tg.R)
    return _replace(tg.wp, turns=max(turns - flown, 0.0), duration_s=None)


def _completed(gen, t_s, pos_ned, vel_ned, start, est):
    """A complete generator: on the final loiter, or straight on from the present state (that
    one level from the start, a hold at the present altitude)."""
    targets = gen._planner.targets
    last = targets[-1].wp if targets else gen.plan.waypoints[-1]
    warnings = []
    if last.type == 'loiter':
        wp = _replace(_loiter_join(gen._planner, last, start, est, warnings), airspeed_kt=None)
    else:
        start = {k: v for k, v in start.items() if k != 'gamma_rad'}
        chi = start['heading_rad']
        wp = _replace(last, north_m=start['north_m'] + 1000.0 * math.cos(chi),
                      east_m=start['east_m'] + 1000.0 * math.sin(chi),
                      alt_m=start['alt_m'], type='fly_by', radius_m=None, airspeed_kt=None)
    return _spawn(gen, _replace(gen.plan, airspeed_kt=gen.airspeed_cmd_kt, start=start,
                                  waypoints=[wp]), t_s, pos_ned, vel_ned,
                  est, warnings, complete=True)


def _spawn(gen, plan, t_s, pos_ned, vel_ned, est, warnings=(), complete=False):
    """New generator on plan with gen's class and config and the wind/TAS estimates est,
    updated once with the present state.  The acceleration estimate (finite difference
    of vel_ned) carries over if gen was updated within the last 0.5 s (not after a pause,
    e.g. while the trajectory was suspended in heading hold)."""
    new = type(gen)(plan, gen.cfg)
    new._planner.wind, new._planner.tas = est[0], est[1]
    if gen._t_prev is not None and 0.0 <= t_s - gen._t_prev <= 0.5:
        new._t_prev, new._v_prev, new._acc = gen._t_prev, gen._v_prev, gen._acc
    new.warnings.extend(warnings)                # the planner's list (still empty)
    new._planner.complete = bool(complete)
    new.update(t_s, pos_ned, vel_ned)
    return new


def _replace(obj, **changes):
    """dataclasses.replace, or a shallow copy with the changes for other plan/waypoint types."""
    if dataclasses.is_dataclass(obj):
        return dataclasses.replace(obj, **changes)
    new = copy.copy(obj)
    for k, v in changes.items():
        setattr(new, k, v)
    return new
