"""The takeoff and landing metrics of a flight (metrics.json ``takeoffs`` and ``landings``),
from the flight log's full-rate columns and the runways of the plan (ROS-free).

Weight on a wheel is its strut compression > 0 (``strut_*_m`` of /plant/actuators).  Per
takeoff: where the roll started, the ground roll (start to the last main-wheel contact), the
lift-off CAS and the largest centre-line deviation on the ground.  Per landing: the touchdown
(the first main-wheel contact after the approach: its distance past the threshold, from the
centre line, sink rate, CAS, pitch, bank and heading relative to the runway), the largest
centre-line deviation of the rollout, where the aircraft stopped (on the runway or not) and the
stop distance from the touchdown.  docs/takeoff_landing.md#metrics.
"""
import dataclasses
import math

from autoflight_common.frames import wrap_pi
from autoflight_common.modes import (APPROACH, CLIMB_OUT, FLARE, GO_AROUND, ROLLOUT, ROTATE,
                                     STOPPED, TAKEOFF_ROLL)

__all__ = ('block_dicts', 'runway_dict', 'runway_frame', 'takeoff_metrics', 'landing_metrics',
           'flight_takeoff_landing')

DEG = math.pi / 180.0


def runway_dict(rwy):
    """The runway of a plan block as the plain mapping run_info keeps (``runway_frame``)."""
    return {'north_m': float(rwy.north_m), 'east_m': float(rwy.east_m),
            'elevation_m': float(rwy.elevation_m), 'heading_deg': float(rwy.heading_deg),
            'length_m': float(rwy.length_m), 'width_m': float(rwy.width_m)}


def block_dicts(plan, cg_height_m=None):
    """run_info ``takeoff_landing``: the plan's takeoff and landing blocks as parsed for the
    flight (TakeoffConfig / LandingConfig as mappings; the landing with its approach TAS) and
    the reference point's height on the wheels ``cg_height_m`` (None: the module's default)."""
    from traj_gen_node.runway import DEFAULT_CG_HEIGHT_M
    out = {'cg_height_m': float(DEFAULT_CG_HEIGHT_M if cg_height_m is None else cg_height_m)}
    if plan.takeoff is not None:
        out['takeoff'] = dataclasses.asdict(plan.takeoff)
    if plan.landing is not None:
        out['landing'] = dict(dataclasses.asdict(plan.landing),
                              approach_tas_mps=plan.landing.approach_tas_mps)
    return out


def runway_frame(r):
    """(x along from the threshold, y right of the centre line) of a point (north, east)."""
    c, s = math.cos(r['heading_deg'] * DEG), math.sin(r['heading_deg'] * DEG)

    def xy(n, e):
        dn, de = n - r['north_m'], e - r['east_m']
        return dn * c + de * s, -dn * s + de * c
    return xy


def _wow(full, i, idx=(1, 2)):
    names = ('strut_nose_m', 'strut_left_m', 'strut_right_m')
    return any(full[names[k]][i] > 0.0 for k in idx)


def _segments(modes, wanted):
    """[(first, last)] index ranges of consecutive rows whose mode is in ``wanted``."""
    out, start = [], None
    for i, m in enumerate(modes):
        if m in wanted and start is None:
            start = i
        elif m not in wanted and start is not None:
            out.append((start, i - 1))
            start = None
    if start is not None:
        out.append((start, len(modes) - 1))
    return out


def takeoff_metrics(full, rwy):
    """[{...}] per takeoff (a run of takeoff_roll/rotate/climb_out)."""
    xy = runway_frame(rwy)
    out = []
    for a, b in _segments(full['mode'], (TAKEOFF_ROLL, ROTATE, CLIMB_OUT)):
        x0, y0 = xy(full['north_m'][a], full['east_m'][a])
        lift = None
        for i in range(a, b + 1):              # the last main-wheel contact
            if _wow(full, i, (0, 1, 2)):
                lift = i
        rec = {'t_start_s': full['t_s'][a], 'start_along_m': x0}
        if lift is None or math.isnan(full['strut_left_m'][a]):
            rec['lifted_off'] = False
            out.append(rec)
            continue
        xl, _ = xy(full['north_m'][lift], full['east_m'][lift])
        ys = [abs(xy(full['north_m'][i], full['east_m'][i])[1]) for i in range(a, lift + 1)]
        rec.update(lifted_off=lift < b or full['mode'][b] == CLIMB_OUT,
                   t_liftoff_s=full['t_s'][lift], ground_roll_m=xl - x0,
                   liftoff_cas_kt=full['airspeed_kt'][lift],
                   max_abs_centreline_dev_ground_m=max(ys),
                   liftoff_along_m=xl)
        out.append(rec)
    return out


def landing_metrics(full, rwy):
    """[{...}] per landing attempt (a run of approach/flare/rollout/stopped/go_around)."""
    xy = runway_frame(rwy)
    hdg = rwy['heading_deg'] * DEG
    out = []
    for a, b in _segments(full['mode'], (APPROACH, FLARE, ROLLOUT, STOPPED, GO_AROUND)):
        modes = full['mode'][a:b + 1]
        rec = {'t_approach_s': full['t_s'][a], 'go_around': GO_AROUND in modes}
        if rec['go_around']:
            i = a + modes.index(GO_AROUND)
            rec['t_go_around_s'] = full['t_s'][i]
            rec['go_around_height_m'] = full['alt_m'][i] - rwy['elevation_m']
        td = next((i for i in range(a, b + 1) if not math.isnan(full['strut_left_m'][i])
                   and _wow(full, i)), None)
        rec['touched_down'] = td is not None and not rec['go_around']
        if td is None or rec['go_around']:
            out.append(rec)
            continue
        x, y = xy(full['north_m'][td], full['east_m'][td])
        rec.update(t_touchdown_s=full['t_s'][td], touchdown_along_m=x, touchdown_centreline_m=y,
                   touchdown_sink_mps=-full['vs_mps'][td],
                   touchdown_cas_kt=full['airspeed_kt'][td],
                   touchdown_pitch_deg=full['theta_deg'][td],
                   touchdown_bank_deg=full['phi_deg'][td],
                   touchdown_heading_rel_deg=wrap_pi(full['psi_deg'][td] * DEG - hdg) / DEG)
        ys = [xy(full['north_m'][i], full['east_m'][i])[1] for i in range(td, b + 1)]
        rec['rollout_max_abs_centreline_m'] = max(abs(v) for v in ys)
        stop = next((i for i in range(td, b + 1) if full['mode'][i] == STOPPED), None)
        rec['stopped'] = stop is not None
        if stop is not None:
            xs, ys_ = xy(full['north_m'][stop], full['east_m'][stop])
            rec.update(t_stop_s=full['t_s'][stop], stop_along_m=xs, stop_centreline_m=ys_,
                       stop_distance_m=xs - x,
                       stopped_on_runway=0.0 <= xs <= rwy['length_m']
                       and abs(ys_) <= 0.5 * rwy['width_m'])
        out.append(rec)
    return out


def flight_takeoff_landing(full, runways):
    """{'takeoffs': [...], 'landings': [...]} of a flight with the plan's ``runways``
    ({'takeoff': runway_dict, 'landing': runway_dict}, either absent); {} without."""
    if not runways or not full.get('t_s'):
        return {}
    out = {}
    if runways.get('takeoff'):
        out['takeoffs'] = takeoff_metrics(full, runways['takeoff'])
    if runways.get('landing'):
        out['landings'] = landing_metrics(full, runways['landing'])
    return out
