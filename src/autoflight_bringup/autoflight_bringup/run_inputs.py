"""The inputs of an ``autoflight fly`` run, checked before any node starts.

Every problem of a plan or an option is a ValueError naming the option (``autoflight``: exit
2), raised before a results directory is touched.
"""
import math

from autoflight_common import faults as faultmod, registry
from autoflight_common.lockstep import check_divides
from autoflight_common.units import KT_TO_MPS

from . import config, graph

CLOCKS = ('lockstep', 'realtime')
CONTROLLERS = registry.CONTROLLER_VARIANTS
TURBULENCE = ('none', 'light', 'moderate', 'severe')
MAX_WIND_KT = 80.0                     # --wind-kt's upper bound


def validate(plan_path, controller, wind_kt, wind_from_deg, turbulence, seed, nodes, max_sim_s,
             aircraft, log_rate_hz, airspeed_kt=None, airborne=False):
    """Everything checked before a node starts; returns (plan, parameter files).
    ``airspeed_kt`` (``--airspeed-kt``) replaces the plan's commanded airspeed (e.g. for an
    aircraft whose speed range excludes it) and is checked against the aircraft's limits."""
    plan, files, _ = validate_run(plan_path, controller, wind_kt, wind_from_deg, turbulence, seed,
                                  nodes, max_sim_s, aircraft, log_rate_hz, airspeed_kt, airborne)
    return plan, files


def validate_run(plan_path, controller, wind_kt, wind_from_deg, turbulence, seed, nodes,
                 max_sim_s, aircraft, log_rate_hz, airspeed_kt=None, airborne=False):
    """:func:`validate` and the warnings of the plan (what the translation of a mission file,
    QGC .plan or WPL, dropped or adapted; ``airborne``: its takeoff and landing dropped)."""
    from traj_gen_node.generator import GeneratorConfig, min_leg_fn
    from traj_gen_node.mission_files import load_flight_plan
    from traj_gen_node.planner import with_airspeed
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
        plan, warnings = load_flight_plan(plan_path, (float(lim[0]), float(lim[1])),
                                          airborne=airborne)
    else:
        if not (math.isfinite(airspeed_kt) and float(lim[0]) <= airspeed_kt <= float(lim[1])):
            raise ValueError(f'--airspeed-kt must be within {float(lim[0]):g}..{float(lim[1]):g} kt '
                             f'for aircraft {aircraft}, got {airspeed_kt:g}')
        plan, warnings = load_flight_plan(plan_path, (1.0, 1000.0), airborne=airborne)
        plan = with_airspeed(plan, airspeed_kt)
    gcfg = GeneratorConfig(**{k: float(v) for k, v in (tg.get('generator') or {}).items()})
    plan.check_geometry(min_leg_fn(gcfg, wind_kt * KT_TO_MPS))
    return plan, files, warnings


def outer_rate(files, outer_rate_hz=None):
    """The outer loops' rate [Hz]: ``--outer-rate-hz`` or the aircraft file's outer_rate_hz,
    checked to divide the plant's rate (ValueError naming the option)."""
    plant = config.load_node_params(files, 'plant_sim_node')
    base = config.plant_rate_hz(files)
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


def parse_injections(specs, nodes):
    """[Fault] from the repeatable ``--inject`` option (ValueError naming the problem)."""
    # topic targets are named as in the root namespace ('/plant/odom'), whatever --namespace
    known_topics = {registry.full_name(t.name) for t in registry.TOPICS.values() if t.stamped} | {
        registry.full_name(registry.topic(k)) for k in ('fix', 'wind', 'path', 'status', 'diagnostics')}
    return [faultmod.parse_fault(sp, nodes=nodes, topics=known_topics) for sp in specs or []]


def check_graph_options(namespace, inject, nodes, clock, node_names):
    """``--namespace``, ``--inject`` and ``--clock`` against ``--nodes``; returns (the graph's
    namespace, [Fault] of ``inject`` on ``node_names``)."""
    ns = registry.namespace_of(namespace)
    if ns and not all(part.isidentifier() for part in ns.strip('/').split('/')):
        raise ValueError(f'--namespace {namespace!r} is not a ROS namespace (names of letters, '
                         'digits and _ separated by /, not starting with a digit)')
    faults = parse_injections(inject, node_names)
    if faults and nodes == 'none':
        raise ValueError('--inject needs a node graph (--nodes processes or single): '
                         '--nodes none runs no nodes to fail')
    if clock not in CLOCKS:
        raise ValueError(f'--clock must be one of {", ".join(CLOCKS)}, got {clock!r}')
    if clock == 'realtime' and nodes == 'none':
        raise ValueError('--clock realtime needs a node graph (--nodes processes or single)')
    return ns, faults
