"""The parameter overrides of an ``autoflight fly`` run (its ``params.yaml``): the plan's start,
wind, duration and events, the controller, the clock, the outer rate and the injected faults,
on top of the aircraft's parameter files."""
import dataclasses
import json
import math
import os

from autoflight_common import faults as faultmod, frames
from autoflight_common.params import flatten, merge_nested
from autoflight_common.units import KT_TO_MPS, RAD_TO_DEG

from . import config, graph


def crab_heading(course, wind_mps, wind_from_rad, airspeed_mps):
    """Heading [rad] whose air velocity plus the wind tracks ``course``."""
    w = frames.wind_ned_from(wind_mps, wind_from_rad)
    cross = -w[0] * math.sin(course) + w[1] * math.cos(course)
    return frames.wrap_pi(course + math.asin(max(-0.9, min(0.9, -cross / max(airspeed_mps, 1.0)))))


def estimate_duration_s(plan):
    """A generous bound on the plan's flight time (the run stops when the plan is complete);
    at half the slowest commanded airspeed (a waypoint's airspeed_kt included)."""
    from traj_gen_node.planner import leg_airspeeds_kt
    V = max(min([float(plan.airspeed_kt)] + leg_airspeeds_kt(plan)) * KT_TO_MPS * 0.5, 15.0)
    dist = sum(plan.leg_length_m(i) for i in range(1, len(plan.waypoints)))
    if plan.start is not None:                # e.g. a mission's start over home
        w0 = plan.waypoints[0]
        dist += math.hypot(w0.north_m - plan.start['north_m'], w0.east_m - plan.start['east_m'])
    loiter = 0.0
    for w in plan.waypoints:
        if w.type == 'loiter':
            R = w.radius_m or 1500.0
            loiter += w.duration_s if w.duration_s else 2 * math.pi * R * (w.turns or 2.0) / V
    t_events = max([float(e.t_s) for e in getattr(plan, 'events', [])] or [0.0])
    return 120.0 + 2.0 * dist / V + 1.5 * loiter + 1.5 * t_events


def event_params(plan):
    """The plan's ``events:`` as system_automation_node's ``events`` parameter (JSON)."""
    out = []
    for e in plan.events:
        d = {'t_s': float(e.t_s), 'mode': e.mode}
        for k in ('heading_rad', 'alt_m', 'airspeed_kt'):
            v = getattr(e, k, None)
            if v is not None:
                d[k] = float(v)
        out.append(d)
    return json.dumps(out)


def fly_overrides(plan, plan_path, node_names, controller, wind_kt, wind_from_deg, turbulence,
                  seed, t_max, clock, airspeed_kt=None, outer_rate_hz=None, faults=(), ns='',
                  extra_overrides=None, airborne=False, sensors='ideal', sensor_seed=0):
    """{node: {parameter: value}} of a run of ``plan`` (read from ``plan_path``) on the nodes
    ``node_names``: ``t_max`` its duration [s], ``outer_rate_hz`` the checked outer rate where
    ``--outer-rate-hz`` gives one (None: the aircraft file's), ``faults`` the parsed
    ``--inject`` faults (a topic target under the graph's namespace ``ns``); ``sensors`` the
    ``--sensors`` profile (not ideal: the sensor models and the navigation are in
    ``node_names``, :func:`sensing_overrides`); ``extra_overrides`` replace parameters of a
    node last."""
    start = plan.initial_state()
    heading = float(start['heading_rad'])
    on_leg = plan.start is None or plan.start.get('heading_rad') is None
    if on_leg:
        # the default start flies the first leg: its direction is a course, so crab into the wind
        # (and, in turbulence, into the gust the aircraft starts in: established on the leg)
        heading = crab_heading(heading, wind_kt * KT_TO_MPS, math.radians(wind_from_deg),
                               float(plan.airspeed_kt) * KT_TO_MPS)
    overrides = {
        'plant_sim_node': {
            'initial': {'airspeed_kt': float(plan.airspeed_kt), 'alt_m': float(start['alt_m']),
                        'north_m': float(start['north_m']), 'east_m': float(start['east_m']),
                        'heading_deg': heading * RAD_TO_DEG, 'align_course_with_gust': on_leg},
            # the plan's origin.alt_m is its ground elevation: the Dryden intensities and scale
            # lengths depend on the height above ground (docs/wind.md)
            'wind': {'speed_kt': float(wind_kt), 'from_deg': float(wind_from_deg),
                     'turbulence': turbulence, 'seed': int(seed),
                     'ground_alt_m': float(plan.origin.alt_m) if plan.origin is not None else 0.0},
            'max_sim_s': t_max, 'clock': clock,
            # node clocks (use_sim_time) in 0.1 s steps: the lockstep runs on the stamps
            'clock_rate_hz': config.SIM_CLOCK_RATE_HZ,
            # lockstep: the plant also waits for the supervisor's ack (nothing of a run is lost);
            # realtime: it never waits
            'wait_for_acks': [graph.ACK_TOPIC] if clock == 'lockstep' else ['']},
        'autopilot_node': {'cas_cmd_kt': float(plan.airspeed_kt)},
        'traj_gen_node': {'plan_file': os.path.abspath(plan_path),
                          'airspeed_kt': float(airspeed_kt) if airspeed_kt is not None else 0.0,
                          'airborne': bool(airborne)},
        'traj_ctrl_node': {'variant': controller},
        'system_automation_node': {'events': event_params(plan),
                                   'modes': {'airspeed_kt': float(plan.airspeed_kt)}},
    }
    if outer_rate_hz is not None:
        for n in node_names:
            overrides.setdefault(n, {})['outer_rate_hz'] = outer_rate_hz
    if clock == 'realtime':             # each node on the plant's stamps as they come
        for n in node_names:
            overrides.setdefault(n, {})['clock'] = clock
    if faults:
        # a topic target is the topic of this graph: under its namespace
        fp = faultmod.to_param([dataclasses.replace(f, target=ns + f.target) if f.is_topic else f
                                for f in faults if f.kind != 'kill'])
        for n in node_names:
            overrides.setdefault(n, {})['faults'] = fp
    if plan.origin is not None:
        overrides['plant_sim_node']['origin'] = {'lat_deg': plan.origin.lat_deg,
                                                 'lon_deg': plan.origin.lon_deg}
    for node, p in takeoff_landing_overrides(plan, plan_path, node_names).items():
        overrides[node] = merge_nested(overrides.get(node, {}), flatten(p))
    for node, p in sensing_overrides(plan, node_names, sensors, sensor_seed).items():
        overrides[node] = merge_nested(overrides.get(node, {}), flatten(p))
    for node, p in (extra_overrides or {}).items():     # merged per dotted name
        overrides[node] = merge_nested(overrides.get(node, {}), flatten(p))
    return overrides


def takeoff_landing_overrides(plan, plan_path, node_names):
    """{node: {parameter: value}} of a plan with a ``takeoff:`` or ``landing:`` block
    (takeoff_landing_node in ``node_names``): the module's plan, its consumers' inputs of it
    (``takeoff_landing``, registry Input.takeoff_landing), the runway's elevation as the plant's
    ground, and with a takeoff the start at rest on the runway, engaged in takeoff_roll."""
    to, ld = plan.takeoff, plan.landing
    if to is None and ld is None:
        return {}
    from autoflight_common.registry import NODES
    out = {'takeoff_landing_node': {'plan_file': os.path.abspath(plan_path)}}
    for n in node_names:
        if any(i.takeoff_landing for i in NODES[n].inputs):
            out.setdefault(n, {})['takeoff_landing'] = True
    plant = {'ground': {'alt_m': float((to or ld).runway.elevation_m)}}
    if to is not None:
        r = to.runway
        n, e, _ = r.to_ned(float(to.start_along_m), 0.0, 0.0)
        plant['initial'] = {'on_ground': True, 'north_m': float(n), 'east_m': float(e),
                            'heading_deg': float(r.heading_deg), 'align_course_with_gust': False}
        out['system_automation_node'] = dict(out.get('system_automation_node', {}),
                                             engage='takeoff_roll')
    out['plant_sim_node'] = plant
    return out


def sensing_overrides(plan, node_names, sensors, sensor_seed):
    """{node: {parameter: value}} of ``--sensors nominal|degraded``: the sensor models'
    profile and seed, the NED origin of the GNSS (the plan's), and every node that reads the
    aircraft state on the navigation solution (registry ``Input.state``); {} for ideal."""
    if sensors == 'ideal':
        return {}
    from autoflight_common.registry import NODES
    from sensors_node.step import PROFILE_GNSS_RATE_HZ
    # the profile's GNSS rate, the one both the sensors and the navigation must have
    rate = PROFILE_GNSS_RATE_HZ[sensors]
    out = {'sensors_node': {'profile': sensors, 'seed': int(sensor_seed), 'gnss_rate_hz': rate},
           'navigation_node': {'gnss_rate_hz': rate}}
    if plan.origin is not None:
        o = {'lat_deg': plan.origin.lat_deg, 'lon_deg': plan.origin.lon_deg}
        out['sensors_node']['origin'] = dict(o)
        out['navigation_node']['origin'] = dict(o)
    for n in node_names:
        if any(i.state for i in NODES[n].inputs):
            out.setdefault(n, {})['state_source'] = 'navigation'
    return out
