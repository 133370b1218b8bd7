"""``autoflight fly``: fly a flight plan through the node graph and write its results.

Validation happens before any node starts: a bad plan or option raises ValueError (exit 2)
and leaves an existing results directory untouched.

:func:`run_fly` puts the jobs of a run together: ``run_inputs`` (the checks of the plan and
the options), ``run_overrides`` (the run's parameters), ``graph``/``headless`` (the flight),
``fly_samples`` (the logged topics, decoded), ``flight_log`` (samples -> timeseries rows,
failures), ``fly_report`` (metrics.json, timeseries.csv, ``fly_plots``; ``autoflight report``
from a bag), and the bag recorder (``recorder_node``, gating the supervisor's acks).
"""
import json
import math
import os
import sys
import time

import numpy as np
from std_msgs.msg import String
from traj_gen_node.feasibility import ground_elevation_m

from autoflight_common import registry
from autoflight_common.lockstep import period_ns

from . import config, graph
from .flight_log import FailureLimits, FlightLog, mode_wait_s
from .fly_report import finalize
from .fly_samples import (LATCHED, LOG_KEYS, LOG_TOPICS, MODE_TOPIC, OPTIONAL_TOPICS,  # noqa: F401
                          OUTER_TOPICS, RUN_INFO_TOPIC, log_keys, log_topics,
                          mode_history_from_msgs, mode_qos)
from .run_inputs import (check_graph_options, check_sensors, outer_rate,  # noqa: F401
                         plan_check_overrides, validate, validate_run)
from .run_overrides import estimate_duration_s, event_params, fly_overrides

# The public API of this module (other code, the benchmarks and the tests import it from
# here): run_fly, NODES, _recorder, and, re-exported from the modules of their jobs, FlightLog,
# finalize, LOG_TOPICS, validate, outer_rate, estimate_duration_s (used here) and these:
from .flight_log import FLY_COLUMNS  # noqa: F401
from .fly_report import report  # noqa: F401
from .run_inputs import CONTROLLERS, MAX_WIND_KT, TURBULENCE  # noqa: F401

NODES = list(registry.FLY_NODES)
#: --clock realtime --nodes processes: the outer loops' processes and the runner's (recorder,
#: supervisor) at a lower priority than the plant's and the inner loop's, which run higher
#: where the system permits it (rate-monotonic: the inner loop's answer is the deadline)
REALTIME_NICE = dict({n: 10 for n in registry.FLY_NODES if registry.NODES[n].outer},
                     plant_sim_node=-5, inner_loop_node=-5, **{graph.RUNNER: 5},
                     # (--sensors: the measurements and the estimate are in the inner loop's path)
                     **{n: -5 for n in registry.SENSING_NODES})
#: real time, where the OS permits it: the nodes of the deadline's path (the state chain and
#: the inner loop) at SCHED_FIFO (run_fly ``rt_priority``, --rt-priority; 50 as ros2_control's
#: control loop); the nice values above are the fall-back and order the rest
REALTIME_PATH = ('plant_sim_node', 'inner_loop_node') + registry.SENSING_NODES
RT_PRIORITY = 50


def run_fly(plan_path, out_dir, controller='ndi', wind_kt=0.0, wind_from_deg=0.0,
            turbulence='none', seed=0, nodes='processes', max_sim_s=None, aircraft='da42',
            log_rate_hz=20.0, extra_overrides=None, record=True, on_row=None, clock='lockstep',
            inject=(), airspeed_kt=None, progress=None, outer_rate_hz=None, namespace=None,
            mass_kg=None, plots=True, airborne=False, adapt=False, max_gradient=None,
            on_warning=None, mavlink=None, sensors='ideal', sensor_seed=0,
            rt_priority=RT_PRIORITY):
    """Fly a plan; ``nodes='none'`` runs the headless loop (no ROS graph, ``record`` ignored).
    ``on_row`` is called with every full-rate row; ``inject`` the ``--inject`` fault specs;
    ``progress`` a :class:`progress.Progress`, told the run's duration and fed every row;
    ``outer_rate_hz`` the outer loops' rate (default: the aircraft file's); ``namespace`` the
    graph's namespace (its topics under it: two aircraft on one ROS domain); ``mass_kg`` the
    plant's start mass (``initial.mass_kg``; default the aircraft file's); ``plots=False``
    writes no plots/ (Monte Carlo campaigns); ``airborne``: a mission file's takeoff and
    landing are dropped (warned) instead of flown; ``adapt`` (``--adapt``) flies what the
    aircraft can of the plan (radii raised to the bank limit's minimum, steeper legs accepted),
    ``max_gradient`` (``--max-gradient`` CLIMB[,DESCENT] %) replaces the aircraft file's
    gradient limits; the plan's warnings (what a mission file's translation dropped or adapted,
    what --adapt changed) are passed to ``on_warning`` (one line each) and kept in
    metrics.json ``planned.warnings``; ``mavlink`` adds the ground-station link
    (gcs_link_node) to the graph: a dict of its options ``port``, ``target`` ('HOST:PORT'),
    ``key_file``, ``bind``, ``rates`` (['GROUP=HZ', ...]) (docs/ground_station.md), checked
    before anything starts.  ``sensors`` (``--sensors``): ideal (the controllers fly on the
    plant's truth) or the sensor models' profile nominal|degraded, flown on the navigation
    solution (sensors_node and navigation_node added to the graph, the state's consumers on
    ``state_source: navigation``; truth and estimate both logged, metrics.json
    ``navigation``), ``sensor_seed`` the sensor models' seed.  ``rt_priority`` (--rt-priority):
    with ``clock='realtime'`` in node processes, the SCHED_FIFO priority of REALTIME_PATH's
    nodes where the OS permits it (0: the nice values only)."""
    wall0 = time.monotonic()
    if isinstance(rt_priority, bool) or not (isinstance(rt_priority, int) and 0 <= rt_priority <= 99):
        raise ValueError(f'--rt-priority must be an integer within 0..99 (0: no SCHED_FIFO), '
                         f'got {rt_priority!r}')
    plan, files, plan_warnings, limits = validate_run(
        plan_path, controller, wind_kt, wind_from_deg, turbulence, seed, nodes, max_sim_s,
        aircraft, log_rate_hz, airspeed_kt, airborne, adapt, max_gradient)
    if mass_kg is not None and not (math.isfinite(mass_kg) and mass_kg > 0.0):
        raise ValueError(f'mass_kg must be a positive number, got {mass_kg!r}')
    outer_hz = outer_rate(files, outer_rate_hz)
    check_sensors(sensors, sensor_seed)
    sensing = sensors != 'ideal'
    #: a plan with a takeoff or a landing: takeoff_landing_node flies them
    takeoff_landing = plan.takeoff is not None or plan.landing is not None
    fly_nodes = registry.lockstep_order(
        NODES + (list(registry.SENSING_NODES) if sensing else [])
        + (list(registry.TAKEOFF_LANDING_NODES) if takeoff_landing else []))
    ns, faults = check_graph_options(namespace, inject, nodes, clock, fly_nodes)
    link = _mavlink_overrides(mavlink, nodes, plan, plan_path, files) if mavlink is not None else None
    t_max = float(max_sim_s) if max_sim_s else estimate_duration_s(plan)
    if progress is not None:
        progress.start(t_max)
        on_row = progress.on_row if on_row is None else (
            lambda r, _f=on_row, _p=progress.on_row: (_f(r), _p(r)))
    overrides = fly_overrides(plan, plan_path, fly_nodes, controller, wind_kt, wind_from_deg, turbulence,
                              seed, t_max, clock, airspeed_kt=airspeed_kt,
                              outer_rate_hz=outer_hz if outer_rate_hz is not None else None,
                              faults=faults, ns=ns, extra_overrides=_with_plan_checks(
                                  extra_overrides, plan_check_overrides(limits, wind_kt, adapt)),
                              airborne=airborne, sensors=sensors, sensor_seed=sensor_seed)
    if mass_kg is not None:
        overrides['plant_sim_node']['initial']['mass_kg'] = float(mass_kg)
    graph_nodes = list(fly_nodes)
    if link is not None:
        overrides['gcs_link_node'] = link
        graph_nodes.append('gcs_link_node')
    if clock == 'realtime' and nodes != 'none':
        # the plant starts when every subscriber of its state is matched (one matched in
        # flight stalls the state ~0.33 s): the graph's nodes, and this process's recorder or
        # supervisor
        overrides['plant_sim_node']['min_state_subscribers'] = 1 + registry.subscriptions(
            'odom', {n: config.merged_node_params(files, overrides, n)
                     for n in graph_nodes if n != 'plant_sim_node'})
    os.makedirs(out_dir, exist_ok=True)
    params = config.write_overrides(os.path.join(out_dir, 'params.yaml'), overrides,
                                    [n for n in fly_nodes if n != 'plant_sim_node'])
    outer_ns = period_ns(outer_hz)
    # the samples come at the plant's rate of this run (its files and overrides)
    ground_alt_m = ground_elevation_m(plan)
    log = FlightLog(log_rate_hz, on_row=on_row, t_max=t_max, outer_period_ns=outer_ns,
                    rate_hz=config.plant_rate_hz([str(f) for f in files] + [params]),
                    limits=FailureLimits(ground_alt_m=ground_alt_m,
                                         min_height_agl_m=limits.min_height_agl_m),
                    mode_wait_s=mode_wait_s(clock))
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
        'ground_alt_m': ground_alt_m, 'min_height_agl_m': limits.min_height_agl_m,
        'adapt': bool(adapt), 'plan_warnings': list(plan_warnings),
        'sensors': sensors, **({'sensor_seed': int(sensor_seed)} if sensing else {}),
        **({'rt_priority': int(rt_priority)} if clock == 'realtime' and nodes == 'processes' else {}),
    }
    if takeoff_landing:                         # the runways of the takeoff and landing metrics
        from .landing_metrics import block_dicts, runway_dict
        info['runways'] = {k: runway_dict(b.runway) for k, b in (('takeoff', plan.takeoff),
                                                                  ('landing', plan.landing))
                           if b is not None}
        # the blocks as flown (the aircraft file's numbers): the plots' profiles, a bag's report
        info['takeoff_landing'] = block_dicts(plan, config.load_node_params(
            files, 'takeoff_landing_node').get('cg_height_m'))
    for w in plan_warnings if on_warning is not None else ():
        on_warning(w)
    kills = [(f.target, f.t_s, None if math.isinf(f.duration_s) else f.t_end_s)
             for f in faults if f.kind == 'kill']
    fault_events = []
    extra_nodes = []
    if record:
        extra_nodes.append(lambda context: _recorder(os.path.join(out_dir, 'bag'), info, context, ns,
                                                     sensing, takeoff_landing))
    done = lambda: log.ended  # noqa: E731
    hl = None
    try:
        if headless:
            from .headless import run_headless
            hl = run_headless(fly_nodes, [str(f) for f in files] + [params], log.on_sample,
                              done=done, log_topics=log_keys(sensing, takeoff_landing))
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
                latest['received'] = {sup._topic_of[k]: n for k, n in sup.received.items()}
                latest['mode_history'] = mode_history_from_msgs(sup.collected.get('mode', []))
                latest['rejected_requests'] = mode_history_from_msgs(sup.collected.get('mode', []),
                                                                     rejected=True)
            if link is not None:
                print(f"autoflight: MAVLink on {link['bind']}:{link['port']} -> {link['target']}"
                      + (' (signed)' if link.get('key_file') else ''), file=sys.stderr)
            samples, _ = graph.run_graph(
                graph_nodes, [str(f) for f in files] + [params], log_topics(sensing, takeoff_landing), log.on_sample,
                done=done, mode=nodes, log_dir=os.path.join(out_dir, 'logs'), latched=LATCHED,
                on_finish=on_finish, extra_nodes=extra_nodes,
                optional=[k for k in OPTIONAL_TOPICS if k in log_keys(sensing, takeoff_landing)],
                collect={'mode': (String, MODE_TOPIC, mode_qos())}, kills=kills,
                on_event=fault_events.append, periods={k: outer_ns for k in OUTER_TOPICS if k in log_keys(sensing, takeoff_landing)},
                namespace=ns, nice=REALTIME_NICE if clock == 'realtime' else None,
                realtime=clock == 'realtime',
                rt_priority={n: int(rt_priority) for n in REALTIME_PATH}
                if clock == 'realtime' and rt_priority else None)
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


def _mavlink_overrides(opts, nodes, plan, plan_path, files):
    """gcs_link_node's parameters of a run (``--mavlink``), every problem of the options at
    once as one ValueError (before anything starts)."""
    from gcs_link_node.link import RATES_HZ, LinkError, load_key, parse_host_port
    from autoflight_common.params import closest
    opts = dict(opts or {})
    problems = []
    rates = {}
    for r in opts.get('rates') or ():
        group, sep, hz = str(r).partition('=')
        try:
            v = float(hz)
        except ValueError:
            v = math.nan
        if group not in RATES_HZ:
            c = closest(group, RATES_HZ)
            problems.append(f'--mavlink-rate {r}: no telemetry group {group!r}'
                            + (f' (did you mean {c}?)' if c else f' (groups: {", ".join(RATES_HZ)})'))
        elif not sep or not (math.isfinite(v) and 0.0 <= v <= 100.0):
            problems.append(f'--mavlink-rate {r}: HZ must be a number 0..100')
        else:
            rates[group] = v
    if nodes == 'none':
        problems.append('--mavlink needs the node graph (--nodes processes|single), not --nodes none')
    port = opts.get('port', 14551)
    if not isinstance(port, int) or not 0 <= port <= 65535:
        problems.append(f'--mavlink-port must be 0..65535, got {port!r}')
    target = str(opts.get('target') or '127.0.0.1:14550')
    key_file = str(opts.get('key_file') or '')
    bind = str(opts.get('bind') or '127.0.0.1')
    import socket
    try:
        socket.gethostbyname(parse_host_port(target, '--mavlink-target')[0])
    except LinkError as e:
        problems.append(str(e))
    except OSError:
        problems.append(f'--mavlink-target {target}: unknown host')
    if key_file:
        try:
            load_key(key_file)
            key_file = os.path.abspath(key_file)
        except LinkError as e:
            problems.append(f'--mavlink-key: {e}')
    if not problems and isinstance(port, int) and port:
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            s.bind((bind, port))
        except OSError as e:
            import errno
            problems.append(f'--mavlink-port {port}: cannot listen on {bind}:{port} '
                            f'({e.strerror or e})' + (': another flight or ground station uses '
                                                      'it?' if e.errno == errno.EADDRINUSE else ''))
        finally:
            s.close()
    if problems:
        raise ValueError('; '.join(problems))
    if plan.origin is not None:
        origin = {'lat_deg': plan.origin.lat_deg, 'lon_deg': plan.origin.lon_deg,
                  'alt_m': plan.origin.alt_m}
    else:                           # the plant's NED origin (its parameters)
        po = config.load_node_params([str(f) for f in files], 'plant_sim_node').get('origin') or {}
        origin = {k: float(po[k]) for k in ('lat_deg', 'lon_deg') if k in po}
        origin['alt_m'] = 0.0
    return {'port': int(port), 'target': target, 'key_file': key_file, 'bind': bind,
            'allow_remote': bool(opts.get('allow_remote', bind != '127.0.0.1' and
                                          not bind.startswith('127.'))),
            'plan_file': os.path.abspath(plan_path), 'origin': origin,
            **({'rates_hz': rates} if rates else {})}


def _with_plan_checks(extra_overrides, checks):
    """The run's extra overrides with traj_gen_node's plan checks first (theirs win)."""
    out = {k: dict(v) for k, v in (extra_overrides or {}).items()}
    out['traj_gen_node'] = dict(checks, **out.get('traj_gen_node', {}))
    return out


def _recorder(bag_dir, info, context, namespace='', sensing=False, takeoff_landing=False):
    """The rosbag2 recorder of a fly run (all topics, under its namespace), with the run's
    description latched; its :attr:`~recorder_node.RecorderNode.gate` is the supervisor's ack
    gate (``recorder_node.StampGate``): every logged stamp the supervisor acknowledges is in the
    bag, once all the logged topics, /clock and the run's description have a publisher."""
    from autoflight_common.ros import qos
    from .recorder_node import RecorderNode
    # one line ("recording into OUT/bag"), not one per topic: the topics are in the bag
    rec = RecorderNode(topics=None, out_dir=bag_dir, context=context, include_hidden=False,
                       log_topics=False, namespace=namespace or None)
    pub = rec.create_publisher(String, RUN_INFO_TOPIC, qos.LATCHED)
    pub.publish(String(data=json.dumps(info)))
    rec._run_info_pub = pub
    rec.make_gate([t for _, t in log_topics(sensing, takeoff_landing).values()],
                  required=[registry.topic('clock'), RUN_INFO_TOPIC])
    return rec
