"""``autoflight fly``: fly a flight plan through the node graph and write its results.

Validation happens before any node starts: a bad plan or option raises ValueError (exit 2)
and leaves an existing results directory untouched.
"""
import dataclasses
import json
import math
import os
import time

import numpy as np
from std_msgs.msg import String

from autoflight_common import codec, faults as faultmod, frames, registry
from autoflight_common.ros.messages import topic_type
from autoflight_common.lockstep import check_divides, period_ns
from autoflight_common.units import KT_TO_MPS, MPS_TO_KT, RAD_TO_DEG

from . import config, graph, metrics, outputs

FLY_COLUMNS = ['t_s', 'north_m', 'east_m', 'alt_m', 'ref_north_m', 'ref_east_m', 'ref_alt_m',
               'dev_lat_m', 'dev_vert_m', 'chi_deg', 'chi_ref_deg', 'gamma_deg', 'gamma_ref_deg',
               'phi_deg', 'phi_cmd_deg', 'nz', 'nz_cmd', 'airspeed_kt', 'groundspeed_kt',
               'throttle', 'segment', 'mode',
               # beyond the contract
               'segment_kind', 'dev_lat_dot_mps', 'dev_vert_dot_mps', 'chi_ref_dot_dps',
               'gamma_ref_dot_dps', 'f_y_cmd_g', 'df_z_cmd_g', 'theta_deg', 'psi_deg', 'beta_deg',
               'alpha_deg', 'p_dps', 'q_dps', 'r_dps', 'tas_kt', 'elevator_deg', 'aileron_deg',
               'rudder_deg', 'wind_n_mps', 'wind_e_mps', 'traj_active', 'cmd_source',
               'throttle_cmd']

NODES = list(registry.FLY_NODES)
#: the logged topics: sample key -> registry topic key
LOG_KEYS = {'odom': 'odom', 'imu': 'imu', 'air': 'air', 'act': 'act', 'traj': 'traj', 'u': 'u',
            'il': 'il_cmd', 'cmd': 'actuator_cmd', 'mode': 'mode_cmd', 'u_ap': 'u_ap', 'thr': 'thr'}
LOG_TOPICS = {k: (topic_type(t), registry.topic(t)) for k, t in LOG_KEYS.items()}
#: the plant's topics are required for a sample; the others may stay away (a dead node)
OPTIONAL_TOPICS = ('traj', 'u', 'il', 'cmd', 'mode', 'u_ap', 'thr')
#: the outer loops' topics: on the outer grid only (outer_rate_hz), held in between
OUTER_TOPICS = ('traj', 'u', 'il', 'mode', 'u_ap', 'thr')
MODE_TOPIC = registry.topic('mode')
LATCHED = {k: (topic_type(k), registry.topic(k)) for k in ('path', 'status', 'timing')}
CLOCKS = ('lockstep', 'realtime')
#: --clock realtime --nodes processes: the outer loops' processes at a lower priority than the
#: plant's and the inner loop's (rate-monotonic: the inner loop's answer is the deadline)
REALTIME_NICE = {n: 10 for n in registry.FLY_NODES if registry.NODES[n].outer}
CONTROLLERS = registry.CONTROLLER_VARIANTS
TURBULENCE = ('none', 'light', 'moderate', 'severe')
MAX_WIND_KT = 80.0                     # --wind-kt's upper bound


def fly_sample(m, last=None, held=()):
    """The data-model sample of one stamp from the serialized messages of LOG_TOPICS (the
    supervisor's, or a bag's); an optional topic missing from ``m`` (a dead node) takes its
    value from ``last`` (the previous sample), or NaN.  ``held``: the topics not published at
    this stamp (an outer loop's between its stamps): their values are the last ones too."""
    last = last or {}
    air, wind = codec.cdr_to_air_data(m['air'])
    d = {'state': codec.cdr_to_state(m['odom'], m['imu']), 'air': air, 'wind_ned': wind,
         'act': codec.cdr_to_actuators(m['act'])}
    traj = None                      # the trajectory counts as flown when this stamp says so
    if 'traj' in m:
        try:
            traj = codec.cdr_to_trajectory(m['traj'])
        except ValueError:
            pass
    d['traj'] = traj[0] if traj is not None else last.get('traj')
    d['traj_active'] = traj is not None and traj[1]['active']
    if 'traj' in held:
        d['traj_active'] = last.get('traj_active', False)
    conv = {'u': codec.cdr_to_vector3, 'cmd': codec.cdr_to_actuators,
            'mode': codec.cdr_to_mode_cmd, 'u_ap': codec.cdr_to_vector3,
            'thr': codec.cdr_to_autothrust_cmd}
    d['il'], d['il_sel'] = last.get('il'), last.get('il_sel')
    if 'il' in m:
        try:
            d['il'], d['il_sel'] = codec.cdr_to_inner_loop_cmd(m['il'])
        except ValueError:
            pass
    for k, f in conv.items():
        d[k] = last.get(k)
        if k in m:
            try:
                d[k] = f(m[k])
            except ValueError:
                pass
    d['missing'] = [k for k in ('traj', 'il') + tuple(conv) if k not in m and k not in held]
    return d


_NAN3 = (math.nan, math.nan, math.nan)
#: timeseries `cmd_source` of the command transformation's source (wire.CMD_SOURCES)
CMD_SOURCE_COLUMN = {'traj_ctrl': 'trajectory', 'autopilot': 'autopilot', 'mixed': 'mixed',
                     'hold': 'hold'}


def fly_row(stamp_ns, d, mode='waypoint_nav'):
    """One timeseries row from a data-model sample (:func:`fly_sample`, or the headless loop)."""
    s, air, td, act, w = d['state'], d['air'], d['traj'], d['act'], d['wind_ned']
    u = d.get('u')
    mc = d.get('mode')
    if mc is not None:
        mode = mc.mode
    active = d.get('traj_active')
    if active is None:
        ex = d.get('traj_extra')
        active = True if ex is None else bool(ex.get('active', True))
    sel = d.get('il_sel')
    if sel is not None:                  # what the command transformation says it transformed
        u_sel, source = sel[0], CMD_SOURCE_COLUMN.get(sel[1], 'unknown')
    else:                                # a publisher that does not say: the lateral law's
        lat = mc.laws[0] if mc is not None else 'trajectory'
        u_sel = u if (lat == 'trajectory' and u is not None and math.isfinite(u[1])) else d.get('u_ap')
        if u_sel is None:
            u_sel = u if u is not None else _NAN3
        source = 'trajectory' if u_sel is u else 'autopilot'
    phi_cmd, nz_cmd = d['il'] if d.get('il') is not None else (math.nan, math.nan)
    if td is None:
        from autoflight_common.state import TrajectoryData
        td = TrajectoryData.nan(stamp_ns * 1e-9)
    V, chi, gamma = frames.kinematic_angles(s.vel_ned)
    return {
        't_s': stamp_ns * 1e-9, 'north_m': s.pos_ned[0], 'east_m': s.pos_ned[1], 'alt_m': s.alt_m,
        'ref_north_m': td.ref_pos_ned[0], 'ref_east_m': td.ref_pos_ned[1],
        'ref_alt_m': -td.ref_pos_ned[2], 'dev_lat_m': td.dy, 'dev_vert_m': td.dz,
        'chi_deg': chi * RAD_TO_DEG, 'chi_ref_deg': td.chi_T * RAD_TO_DEG,
        'gamma_deg': gamma * RAD_TO_DEG, 'gamma_ref_deg': td.gamma_T * RAD_TO_DEG,
        'phi_deg': s.phi * RAD_TO_DEG, 'phi_cmd_deg': phi_cmd * RAD_TO_DEG,
        'nz': s.nz, 'nz_cmd': nz_cmd, 'airspeed_kt': air.cas_mps * MPS_TO_KT,
        'groundspeed_kt': math.hypot(s.vel_ned[0], s.vel_ned[1]) * MPS_TO_KT,
        'throttle': act.throttle_left, 'segment': td.segment, 'mode': mode,
        'segment_kind': td.segment_kind, 'complete': td.complete,
        'dev_lat_dot_mps': td.dy_dot, 'dev_vert_dot_mps': td.dz_dot,
        'chi_ref_dot_dps': td.chi_T_dot * RAD_TO_DEG, 'gamma_ref_dot_dps': td.gamma_T_dot * RAD_TO_DEG,
        'f_y_cmd_g': u_sel[1], 'df_z_cmd_g': u_sel[2], 'theta_deg': s.theta * RAD_TO_DEG,
        'psi_deg': s.psi * RAD_TO_DEG, 'beta_deg': air.beta_rad * RAD_TO_DEG,
        'alpha_deg': air.alpha_rad * RAD_TO_DEG, 'p_dps': s.omega_b[0] * RAD_TO_DEG,
        'q_dps': s.omega_b[1] * RAD_TO_DEG, 'r_dps': s.omega_b[2] * RAD_TO_DEG,
        'tas_kt': air.tas_mps * MPS_TO_KT, 'elevator_deg': act.elevator * RAD_TO_DEG,
        'aileron_deg': act.aileron * RAD_TO_DEG, 'rudder_deg': act.rudder * RAD_TO_DEG,
        'wind_n_mps': w[0], 'wind_e_mps': w[1], 'traj_active': int(bool(active)),
        'cmd_source': source,
        'throttle_cmd': d['thr'][0] if d.get('thr') is not None else math.nan,
    }


def validate(plan_path, controller, wind_kt, wind_from_deg, turbulence, seed, nodes, max_sim_s,
             aircraft, log_rate_hz, airspeed_kt=None):
    """Everything checked before a node starts; returns (plan, parameter files).
    ``airspeed_kt`` (``--airspeed-kt``) replaces the plan's commanded airspeed (e.g. for an
    aircraft whose speed range excludes it) and is checked against the aircraft's limits."""
    from traj_gen_node.generator import GeneratorConfig, min_leg_fn
    from traj_gen_node.plan import load_plan
    from traj_gen_node.step import SCHEMA as TRAJ_GEN_SCHEMA
    if controller not in CONTROLLERS:
        raise ValueError(f'--controller must be one of {", ".join(CONTROLLERS)}, got {controller!r}')
    for name, v in (('--wind-kt', wind_kt), ('--wind-from-deg', wind_from_deg), ('--max-sim-s', max_sim_s),
                    ('--log-rate-hz', log_rate_hz)):
        if v is not None and not math.isfinite(v):
            raise ValueError(f'{name} must be a finite number, got {v}')
    if not 0.0 <= wind_kt <= MAX_WIND_KT:
        raise ValueError(f'--wind-kt must be within 0..{MAX_WIND_KT:g} kt, got {wind_kt:g}')
    if not 0.0 <= wind_from_deg <= 360.0:
        raise ValueError(f'--wind-from-deg must be within 0..360 deg, got {wind_from_deg:g}')
    if turbulence not in TURBULENCE:
        raise ValueError(f'--turbulence must be one of {", ".join(TURBULENCE)}, got {turbulence!r}')
    if seed < 0:
        raise ValueError(f'--seed must be non-negative, got {seed}')
    if nodes not in graph.MODES:
        raise ValueError(f'--nodes must be one of {", ".join(graph.MODES)}, got {nodes!r}')
    if max_sim_s is not None and max_sim_s <= 0:
        raise ValueError(f'--max-sim-s must be positive, got {max_sim_s:g}')
    if not 1.0 <= log_rate_hz <= 100.0:
        raise ValueError(f'--log-rate-hz must be within 1..100, got {log_rate_hz:g}')
    files = config.aircraft_files(aircraft)
    tg = config.load_node_params(files, 'traj_gen_node')
    lim = tg.get('airspeed_limits_kt', TRAJ_GEN_SCHEMA.default('airspeed_limits_kt'))
    if airspeed_kt is None:
        plan = load_plan(plan_path, airspeed_limits_kt=(float(lim[0]), float(lim[1])))
    else:
        if not (math.isfinite(airspeed_kt) and float(lim[0]) <= airspeed_kt <= float(lim[1])):
            raise ValueError(f'--airspeed-kt must be within {float(lim[0]):g}..{float(lim[1]):g} kt '
                             f'for aircraft {aircraft}, got {airspeed_kt:g}')
        import dataclasses
        plan = load_plan(plan_path, airspeed_limits_kt=(1.0, 1000.0))
        plan = dataclasses.replace(plan, airspeed_kt=float(airspeed_kt))
    gcfg = GeneratorConfig(**{k: float(v) for k, v in (tg.get('generator') or {}).items()})
    plan.check_geometry(min_leg_fn(gcfg, wind_kt * KT_TO_MPS))
    return plan, files


def outer_rate(files, outer_rate_hz=None):
    """The outer loops' rate [Hz]: ``--outer-rate-hz`` or the aircraft file's outer_rate_hz,
    checked to divide the plant's rate (ValueError naming the option)."""
    plant = config.load_node_params(files, 'plant_sim_node')
    base = float(plant.get('rate_hz', registry.NODES['plant_sim_node'].schema().default('rate_hz')))
    r = outer_rate_hz if outer_rate_hz is not None else plant.get('outer_rate_hz', base)
    try:
        r = float(r)
        if not math.isfinite(r) or r <= 0:
            raise ValueError
    except (TypeError, ValueError):
        raise ValueError(f'--outer-rate-hz must be a positive number, got {r!r}') from None
    try:
        check_divides(base, r)
    except ValueError as e:
        raise ValueError('--outer-rate-hz: ' + str(e).replace('parameter outer_rate_hz ', '')) from None
    return r


def crab_heading(course, wind_mps, wind_from_rad, airspeed_mps):
    """Heading [rad] whose air velocity plus the wind tracks ``course``."""
    w = frames.wind_ned_from(wind_mps, wind_from_rad)
    cross = -w[0] * math.sin(course) + w[1] * math.cos(course)
    return frames.wrap_pi(course + math.asin(max(-0.9, min(0.9, -cross / max(airspeed_mps, 1.0)))))


def estimate_duration_s(plan):
    """A generous bound on the plan's flight time (the run stops when the plan is complete)."""
    V = max(float(plan.airspeed_kt) * KT_TO_MPS * 0.5, 15.0)
    dist = sum(plan.leg_length_m(i) for i in range(1, len(plan.waypoints)))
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


def parse_injections(specs, nodes):
    """[Fault] from the repeatable ``--inject`` option (ValueError naming the problem)."""
    # topic targets are named as in the root namespace ('/plant/odom'), whatever --namespace
    known_topics = {registry.full_name(t.name) for t in registry.TOPICS.values() if t.stamped} | {
        registry.full_name(registry.topic(k)) for k in ('fix', 'wind', 'path', 'status', 'diagnostics')}
    return [faultmod.parse_fault(sp, nodes=nodes, topics=known_topics) for sp in specs or []]


def run_fly(plan_path, out_dir, controller='ndi', wind_kt=0.0, wind_from_deg=0.0,
            turbulence='none', seed=0, nodes='processes', max_sim_s=None, aircraft='da42',
            log_rate_hz=20.0, extra_overrides=None, record=True, on_row=None, clock='lockstep',
            inject=(), airspeed_kt=None, progress=None, outer_rate_hz=None, namespace=None,
            mass_kg=None, plots=True):
    """Fly a plan; ``nodes='none'`` runs the headless loop (no ROS graph, ``record`` ignored).
    ``on_row`` is called with every full-rate row; ``inject`` the ``--inject`` fault specs;
    ``progress`` a :class:`progress.Progress`, told the run's duration and fed every row;
    ``outer_rate_hz`` the outer loops' rate (default: the aircraft file's); ``namespace`` the
    graph's namespace (its topics under it: two aircraft on one ROS domain); ``mass_kg`` the
    plant's start mass (``initial.mass_kg``; default the aircraft file's); ``plots=False``
    writes no plots/ (Monte Carlo campaigns)."""
    wall0 = time.monotonic()
    plan, files = validate(plan_path, controller, wind_kt, wind_from_deg, turbulence, seed, nodes,
                           max_sim_s, aircraft, log_rate_hz, airspeed_kt)
    if mass_kg is not None and not (math.isfinite(mass_kg) and mass_kg > 0.0):
        raise ValueError(f'mass_kg must be a positive number, got {mass_kg!r}')
    outer_hz = outer_rate(files, outer_rate_hz)
    ns = registry.namespace_of(namespace)
    if ns and not all(part.isidentifier() for part in ns.strip('/').split('/')):
        raise ValueError(f'--namespace {namespace!r} is not a ROS namespace (names of letters, '
                         'digits and _ separated by /, not starting with a digit)')
    faults = parse_injections(inject, NODES)
    if faults and nodes == 'none':
        raise ValueError('--inject needs a node graph (--nodes processes or single): '
                         '--nodes none runs no nodes to fail')
    if clock not in CLOCKS:
        raise ValueError(f'--clock must be one of {", ".join(CLOCKS)}, got {clock!r}')
    if clock == 'realtime' and nodes == 'none':
        raise ValueError('--clock realtime needs a node graph (--nodes processes or single)')
    t_max = float(max_sim_s) if max_sim_s else estimate_duration_s(plan)
    if progress is not None:
        progress.start(t_max)
        on_row = progress.on_row if on_row is None else (
            lambda r, _f=on_row, _p=progress.on_row: (_f(r), _p(r)))
    start = plan.initial_state()
    heading = float(start['heading_rad'])
    on_leg = plan.start is None or plan.start.get('heading_rad') is None
    if on_leg:
        # the default start flies the first leg: its direction is a course, so crab into the wind
        # (and, in turbulence, into the gust the aircraft starts in: established on the leg)
        heading = crab_heading(heading, wind_kt * KT_TO_MPS, math.radians(wind_from_deg),
                               float(plan.airspeed_kt) * KT_TO_MPS)
    os.makedirs(out_dir, exist_ok=True)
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
                          'airspeed_kt': float(airspeed_kt) if airspeed_kt is not None else 0.0},
        'traj_ctrl_node': {'variant': controller},
        'system_automation_node': {'events': event_params(plan),
                                   'modes': {'airspeed_kt': float(plan.airspeed_kt)}},
    }
    if mass_kg is not None:
        overrides['plant_sim_node']['initial']['mass_kg'] = float(mass_kg)
    if outer_rate_hz is not None:
        for n in NODES:
            overrides.setdefault(n, {})['outer_rate_hz'] = outer_hz
    if clock == 'realtime':             # each node on the plant's stamps as they come
        for n in NODES:
            overrides.setdefault(n, {})['clock'] = clock
    if faults:
        # a topic target is the topic of this graph: under its namespace
        fp = faultmod.to_param([dataclasses.replace(f, target=ns + f.target) if f.is_topic else f
                                for f in faults if f.kind != 'kill'])
        for n in NODES:
            overrides.setdefault(n, {})['faults'] = fp
    if plan.origin is not None:
        overrides['plant_sim_node']['origin'] = {'lat_deg': plan.origin.lat_deg,
                                                 'lon_deg': plan.origin.lon_deg}
    for node, p in (extra_overrides or {}).items():
        overrides.setdefault(node, {}).update(p)
    params = config.write_overrides(os.path.join(out_dir, 'params.yaml'), overrides,
                                    [n for n in NODES if n != 'plant_sim_node'])
    outer_ns = period_ns(outer_hz)
    log = FlightLog(log_rate_hz, on_row=on_row, t_max=t_max, outer_period_ns=outer_ns)
    latest = {}
    error = None
    headless = nodes == 'none'
    if headless:
        record = False
    info = {
        'plan': plan.name or os.path.splitext(os.path.basename(plan_path))[0],
        'plan_file': os.path.abspath(plan_path), 'controller': controller,
        'plant': ('jsbsim:' + aircraft) if config.load_node_params(files, 'plant_sim_node').get(
            'backend') == 'jsbsim' else aircraft,
        'aircraft': aircraft, 'nodes': nodes,
        'wind': {'speed_kt': wind_kt, 'from_deg': wind_from_deg, 'turbulence': turbulence, 'seed': seed},
        'airspeed_cmd_kt': float(plan.airspeed_kt), 'log_rate_hz': log_rate_hz, 'clock': clock,
        'max_sim_s': t_max, 'outer_rate_hz': outer_hz, 'namespace': ns or '/',
        'faults': [f.as_dict() for f in faults],
        'events': json.loads(event_params(plan)),
    }
    kills = [(f.target, f.t_s, None if math.isinf(f.duration_s) else f.t_end_s)
             for f in faults if f.kind == 'kill']
    fault_events = []
    extra_nodes = []
    if record:
        extra_nodes.append(lambda context: _recorder(os.path.join(out_dir, 'bag'), info, context, ns))
    done = lambda: log.ended  # noqa: E731
    hl = None
    try:
        if headless:
            from .headless import run_headless
            hl = run_headless(NODES, [str(f) for f in files] + [params], log.on_sample,
                              done=done, log_topics=LOG_KEYS)
            samples = hl.samples
            pts = hl.side.get('path')
            latest = {'path_pts': np.array(pts if pts else np.zeros((0, 3))).reshape(-1, 3),
                      'planned': json.loads(hl.side['status']['planned'])
                      if 'status' in hl.side else {}}
            sysauto = hl.steps['system_automation_node']
            latest['mode_history'] = sysauto.history()
            latest['rejected_requests'] = list(sysauto.rejected_log)
            latest['replans'] = list(hl.steps['traj_gen_node'].replans)
        else:
            def on_finish(sup):
                latest.update(sup.latest)
                latest['received'] = {sup._topic_of[k]: len(v) for k, v in sup.stamps.items()}
                latest['mode_history'] = mode_history_from_msgs(sup.collected.get('mode', []))
                latest['rejected_requests'] = mode_history_from_msgs(sup.collected.get('mode', []),
                                                                     rejected=True)
            samples, _ = graph.run_graph(
                NODES, [str(f) for f in files] + [params], LOG_TOPICS, log.on_sample,
                done=done, mode=nodes, log_dir=os.path.join(out_dir, 'logs'), latched=LATCHED,
                on_finish=on_finish, extra_nodes=extra_nodes, optional=OPTIONAL_TOPICS,
                collect={'mode': (String, MODE_TOPIC, _mode_qos())}, kills=kills,
                on_event=fault_events.append, periods={k: outer_ns for k in OUTER_TOPICS},
                namespace=ns, nice=REALTIME_NICE if clock == 'realtime' else None,
                realtime=clock == 'realtime')
    except graph.GraphError as e:
        error = str(e)
        samples = len(log.full['t_s'])
    wall = time.monotonic() - wall0
    if progress is not None:
        progress.close()                   # the flight is over (the results follow)
    res = dict(info, sim_time_s=log.t, wall_time_s=wall,
               realtime_factor=log.t / wall if wall > 0 else math.nan, samples=samples)
    if record:
        res['bag'] = os.path.join(out_dir, 'bag')
    if fault_events:
        res['fault_events'] = fault_events
    if latest.get('received'):
        # distinct stamps the supervisor received per topic (a lockstep re-send counts once)
        res['stamps_received'] = latest['received']
    if headless:
        res['record'] = 'not recorded: --nodes none runs no ROS graph (no topics to record)'
        if hl is not None:
            res['headless_us_per_step'] = hl.us_per_step
            res['headless_cpu_us_per_step'] = hl.cpu_us_per_step
    return finalize(out_dir, log, res, latest, error, plots=plots)


class FlightLog:
    """Collects the samples of a flight: full-rate columns for the metrics, rows at the log rate."""

    FULL = ('t_s', 'dev_lat_m', 'dev_vert_m', 'segment', 'segment_kind', 'phi_deg', 'nz',
            'airspeed_kt', 'chi_ref_deg', 'traj_active', 'mode')

    def __init__(self, log_rate_hz=20.0, on_row=None, t_max=math.inf, outer_period_ns=0):
        self.on_row = on_row                   # called with every full-rate row (e.g. Monte Carlo)
        self.outer_period_ns = int(outer_period_ns)   # the outer loops' grid (0: every stamp)
        self.full = {k: [] for k in self.FULL}
        self.rows = []
        self.t = 0.0
        self.complete = False
        self.failure = None
        self.every = max(1, int(round(100.0 / log_rate_hz)))
        self._last = None
        self.missing = {}                      # optional topic -> samples it was missing from
        self._mode = None
        self.t_max = t_max                     # the flight ends here (--max-sim-s), at the plan's
        self.ended = False                     # completion or at a failure: later samples (a
                                               # graph stops a few stamps late) are not the flight

    def on_sample(self, stamp_ns, m):
        """A complete sample of the supervisor's messages (graph, bag)."""
        if self.ended:
            return
        per = self.outer_period_ns
        d = fly_sample(m, self._last, OUTER_TOPICS if per and stamp_ns % per else ())
        self._last = d
        if d['missing']:
            for k in d['missing']:
                self.missing[k] = self.missing.get(k, 0) + 1
        self.on_data(stamp_ns, d)

    def on_data(self, stamp_ns, d):
        """A data-model sample (:func:`fly_sample`; the headless loop calls this directly)."""
        if self.ended:
            return
        r = fly_row(stamp_ns, d)
        if self.on_row is not None:
            self.on_row(r)
        for k in self.full:
            self.full[k].append(r[k])
        k = int(round(stamp_ns / 1e7))
        self.t = r['t_s']
        if r['complete']:
            self.complete = True
        if k % self.every == 0 or self.complete or r['mode'] != self._mode:
            self.rows.append(r)                # (every mode change is in the timeseries)
        self._mode = r['mode']
        if self.failure is None:
            if not all(math.isfinite(r[c]) for c in ('north_m', 'east_m', 'alt_m', 'airspeed_kt')):
                self.failure = f't={r["t_s"]:.2f} s: the flown state is not finite'
            elif r['airspeed_kt'] < 45.0:
                self.failure = f't={r["t_s"]:.2f} s: airspeed {r["airspeed_kt"]:.1f} kt below 45 kt (stall)'
            elif r['alt_m'] < 30.0:
                self.failure = f't={r["t_s"]:.2f} s: altitude {r["alt_m"]:.0f} m (ground)'
            elif r['traj_active'] and abs(r['dev_lat_m']) > 2000.0:
                self.failure = f't={r["t_s"]:.2f} s: lateral deviation {r["dev_lat_m"]:.0f} m'
        self.ended = self.complete or self.failure is not None or self.t >= self.t_max - 1e-6


def finalize(out_dir, log, res, latest, error=None, plots=True):
    """metrics.json, timeseries.csv and plots of a flight log (live or rebuilt from a bag);
    ``plots=False``: no plots/."""
    planned = latest['planned'] if 'planned' in latest else _planned(latest.get('status'))
    path_pts = latest['path_pts'] if 'path_pts' in latest else _path_points(latest.get('path'))
    res = dict(res)
    timing = _diag_values(latest.get('timing'))
    if timing:                                  # --clock realtime: the plant's own measurement
        res.update(latency_ms=timing.get('latency_ms'), deadline_misses=timing.get('deadline_misses'),
                   plant_steps=timing.get('steps'))
    res['completed'] = bool(log.complete) and error is None and log.failure is None
    res['failure'] = error or log.failure
    full = log.full
    res.update(metrics.flight_metrics(full) if full['t_s'] else {})
    res['planned'] = {'turn_radii_m': planned.get('turn_radii_m', []),
                      'loiter_radius_m': planned.get('loiter_radius_m'),
                      'loiter_radii_m': planned.get('loiter_radii_m', [])}
    res['loiter_last_circle_mean_abs_dev_lat_m'] = metrics.last_circle_mean_abs(
        full['t_s'], full['dev_lat_m'], full['chi_ref_deg'], full['segment_kind'])
    res['mode_history'] = latest.get('mode_history') or []
    res['rejected_requests'] = latest.get('rejected_requests') or []
    if latest.get('replans'):
        res['replans'] = latest['replans']
    if getattr(log, 'missing', None):
        res['samples_missing_topics'] = dict(log.missing)
    res['mode_time_s'] = _mode_times(full)
    outputs.write_csv(os.path.join(out_dir, 'timeseries.csv'), log.rows, FLY_COLUMNS)
    outputs.write_json(os.path.join(out_dir, 'metrics.json'), res)
    if not plots:
        return res
    try:
        plot_fly(log.rows, path_pts, os.path.join(out_dir, 'plots'), res)
    except Exception as e:
        res['plot_error'] = str(e)
        outputs.write_json(os.path.join(out_dir, 'metrics.json'), res)
    return res


RUN_INFO_TOPIC = registry.topic('run_info')


def _mode_qos():
    from autoflight_common.ros import qos
    return qos.MODE


def mode_history_from_msgs(msgs, rejected=False):
    """mode_history [{t_s, mode, reason}] from the /autoflight/mode messages (the
    transitions), or with ``rejected`` the rejected requests [{t_s, request, reason}]."""
    out = []
    for m in msgs:
        try:
            d = json.loads(m.data)
        except (ValueError, AttributeError):
            continue
        if 'mode' in d and not rejected:
            out.append({'t_s': d.get('t_s'), 'mode': d['mode'], 'reason': d.get('reason', '')})
        elif rejected and ('rejected' in d or 'request' in d):
            out.append({'t_s': d.get('t_s'), 'request': d.get('request', d.get('rejected')),
                        'reason': d.get('reason', '')})
    return out


def _mode_times(full):
    """Sim time spent in each mode [s]."""
    t, modes = full.get('t_s', []), full.get('mode', [])
    out = {}
    for i in range(1, len(t)):
        out[modes[i - 1]] = out.get(modes[i - 1], 0.0) + (t[i] - t[i - 1])
    return {k: round(v, 3) for k, v in out.items()}


def _recorder(bag_dir, info, context, namespace=''):
    """The rosbag2 recorder of a fly run (all topics, under its namespace), with the run's
    description latched."""
    from std_msgs.msg import String
    from autoflight_common.ros import qos
    from .recorder_node import RecorderNode
    # one line ("recording into OUT/bag"), not one per topic: the topics are in the bag
    rec = RecorderNode(topics=None, out_dir=bag_dir, context=context, include_hidden=False,
                       log_topics=False, namespace=namespace or None)
    pub = rec.create_publisher(String, RUN_INFO_TOPIC, qos.LATCHED)
    pub.publish(String(data=json.dumps(info)))
    rec._run_info_pub = pub
    must = [rec.resolve_topic_name(t) for t in
            [t for _, t in LOG_TOPICS.values()] + [registry.topic('clock'), RUN_INFO_TOPIC]]

    rec.track_stamps([t for _, t in LOG_TOPICS.values()])
    newest = rec.newest_stamp
    state = {'matched': False}

    def ready(stamp_ns, topics):
        # the supervisor's ack gate: every topic has a publisher (start-up: all nodes are up),
        # and the bag already has stamp ``stamp_ns`` on each of ``topics`` (where the supervisor
        # has it). A publisher can reach the supervisor before it has matched the recorder (at
        # start-up, and for a node restarted after a kill): the plant re-sends the stamp and its
        # nodes their answers until the recorder has them; nothing the supervisor saw is lost.
        if not state['matched']:
            subs = rec.subscriptions_by_topic
            state['matched'] = all(t in subs and subs[t].get_publisher_count() > 0 for t in must)
            if not state['matched']:
                return False
        for t in topics:
            got = newest.get(t)
            if got is None or got < stamp_ns:
                return False
        return True
    rec.ready = ready
    return rec


def report(bag_dir, out_dir):
    """``autoflight report``: rebuild metrics.json, timeseries.csv and plots from a bag alone."""
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message
    from . import bag as bagmod
    from .recorder_node import import_message
    meta = bagmod.read_metadata(bag_dir)            # raises BagError (a ValueError) when unreadable
    files = bagmod.mcap_files(bag_dir, meta)
    info, latest = None, {}
    topic_keys = {topic: key for key, (_, topic) in LOG_TOPICS.items()}
    latched_keys = {topic: key for key, (_, topic) in LATCHED.items()}
    per_stamp = {}
    mode_msgs = []
    types = {}

    def typed(schema, data):                # the few non-lockstep messages
        if schema.name not in types:
            types[schema.name] = import_message(schema.name)
        return deserialize_message(data, types[schema.name])

    known = set(topic_keys) | set(latched_keys) | {RUN_INFO_TOPIC, MODE_TOPIC}
    relative = {}

    def rel(topic):                         # the name in the graph's namespace (fly --namespace)
        r = relative.get(topic)
        if r is None:
            parts = topic.strip('/').split('/')
            r = next(('/'.join(parts[i:]) for i in range(len(parts)) if '/'.join(parts[i:]) in known),
                     topic)
            relative[topic] = r
        return r

    for f in files:
        with open(f, 'rb') as fh:
            # the lockstep topics stay serialized: fly_sample decodes them (as the supervisor)
            for schema, channel, m in make_reader(fh).iter_messages():
                topic = rel(channel.topic)
                if topic == RUN_INFO_TOPIC:
                    info = json.loads(typed(schema, m.data).data)
                elif topic == MODE_TOPIC:
                    mode_msgs.append(typed(schema, m.data))
                elif topic in latched_keys:
                    latest[latched_keys[topic]] = typed(schema, m.data)
                elif topic in topic_keys:
                    per_stamp.setdefault(codec.decode_stamp(m.data), {})[topic_keys[topic]] = m.data
    if info is None:
        raise ValueError(f'{bag_dir}: not a bag of `autoflight fly` (no {RUN_INFO_TOPIC})')
    log = FlightLog(info.get('log_rate_hz', 20.0), t_max=float(info.get('max_sim_s') or math.inf),
                    outer_period_ns=period_ns(info.get('outer_rate_hz', 100.0)))
    need = set(LOG_TOPICS) - set(OPTIONAL_TOPICS)
    latest['mode_history'] = mode_history_from_msgs(mode_msgs)
    latest['rejected_requests'] = mode_history_from_msgs(mode_msgs, rejected=True)
    for st in sorted(per_stamp):
        if set(per_stamp[st]) >= need:
            log.on_sample(st, per_stamp[st])
    if not log.full['t_s']:
        raise ValueError(f'{bag_dir}: no complete sample of the logged topics')
    res = dict(info, sim_time_s=log.t, samples=len(log.full['t_s']), rebuilt_from_bag=os.path.abspath(bag_dir))
    os.makedirs(out_dir, exist_ok=True)
    return finalize(out_dir, log, res, latest)


def _diag_values(msg):
    if msg is None:
        return {}
    out = {}
    for st in msg.status:
        for kv in st.values:
            try:
                out[kv.key] = json.loads(kv.value)
            except ValueError:
                out[kv.key] = kv.value
    return out


def _planned(status_msg):
    if status_msg is None:
        return {}
    for st in status_msg.status:
        for kv in st.values:
            if kv.key == 'planned':
                try:
                    return json.loads(kv.value)
                except ValueError:
                    return {}
    return {}


def _path_points(path_msg):
    if path_msg is None:
        return np.zeros((0, 3))
    return np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z] for p in path_msg.poses])


def plot_fly(rows, path_pts, plot_dir, res):
    plt = outputs.pyplot()
    os.makedirs(plot_dir, exist_ok=True)
    t = np.array([r['t_s'] for r in rows])
    col = lambda k: np.array([r[k] for r in rows], float)  # noqa: E731
    title = f"{res['plan']} · {res['controller']} · wind {res['wind']['speed_kt']:g} kt from {res['wind']['from_deg']:g}°"
    # flight path over the plan (Fig. 3, 6)
    fig, ax = plt.subplots(figsize=(8, 8))
    if len(path_pts):
        ax.plot(path_pts[:, 1], path_pts[:, 0], 'k--', lw=1, label='planned trajectory')
    ax.plot(col('east_m'), col('north_m'), 'C0', lw=1.2, label='flown')
    ax.set_xlabel('east [m]')
    ax.set_ylabel('north [m]')
    ax.set_aspect('equal', adjustable='datalim')
    ax.grid(True)
    ax.legend()
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(os.path.join(plot_dir, 'path.png'), dpi=90)
    plt.close(fig)
    # deviations (Fig. 4, 5)
    fig, ax = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    ax[0].plot(t, col('dev_lat_m'))
    ax[0].set_ylabel('Δy [m] (right +)')
    ax[1].plot(t, col('dev_vert_m'))
    ax[1].set_ylabel('Δz [m] (below +)')
    ax[2].plot(t, col('phi_deg'), label='Φ')
    ax[2].plot(t, col('phi_cmd_deg'), '--', label='Φ_cmd')
    ax[2].set_ylabel('roll [deg]')
    ax[2].set_xlabel('t [s]')
    for a in ax:
        a.grid(True)
    ax[2].legend()
    ax[0].set_title(title)
    fig.tight_layout()
    fig.savefig(os.path.join(plot_dir, 'deviations.png'), dpi=90)
    plt.close(fig)
    # course angles and commands (Fig. 7, 8)
    fig, ax = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    ax[0].plot(t, np.degrees(np.unwrap(np.radians(col('chi_deg')))), label='χ_K')
    ax[0].plot(t, np.degrees(np.unwrap(np.radians(col('chi_ref_deg')))), '--', label='χ_T')
    ax[0].set_ylabel('course [deg]')
    ax[0].legend()
    ax[1].plot(t, col('f_y_cmd_g'), label='f_y,cmd/g')
    ax[1].plot(t, col('df_z_cmd_g'), label='Δf_z,cmd/g')
    ax[1].set_ylabel('u_ol,nrm,K [-]')
    ax[1].legend()
    ax[2].plot(t, col('nz'), label='n_z')
    ax[2].plot(t, col('nz_cmd'), '--', label='n_z,cmd')
    ax[2].set_ylabel('n_z [-]')
    ax[2].set_xlabel('t [s]')
    ax[2].legend()
    for a in ax:
        a.grid(True)
    ax[0].set_title(title)
    fig.tight_layout()
    fig.savefig(os.path.join(plot_dir, 'course_commands.png'), dpi=90)
    plt.close(fig)
