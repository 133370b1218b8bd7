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
             aircraft, log_rate_hz, airspeed_kt=None, adapt=False, max_gradient=None,
             warnings=None, airborne=False):
    """Everything checked before a node starts; returns (plan, parameter files).
    ``airspeed_kt`` (``--airspeed-kt``) replaces the plan's commanded airspeed (e.g. for an
    aircraft whose speed range excludes it) and is checked against the aircraft's limits.
    The plan is checked against the aircraft (traj_gen_node.feasibility: the turn radii at the
    bank limit in ``wind_kt``, the climb/descent gradients of the aircraft file or
    ``max_gradient`` (``--max-gradient`` CLIMB[,DESCENT] in %), the height above its ground
    elevation) and the legs against their turns, every problem in one PlanError; ``adapt``
    (``--adapt``) flies what it can instead (the plan returned is the one flown); the plan's
    warnings are appended to the list ``warnings``."""
    plan, files, found, _ = validate_run(plan_path, controller, wind_kt, wind_from_deg,
                                         turbulence, seed, nodes, max_sim_s, aircraft, log_rate_hz,
                                         airspeed_kt, airborne, adapt, max_gradient)
    if warnings is not None:
        warnings.extend(found)
    return plan, files


def validate_run(plan_path, controller, wind_kt, wind_from_deg, turbulence, seed, nodes,
                 max_sim_s, aircraft, log_rate_hz, airspeed_kt=None, airborne=False, adapt=False,
                 max_gradient=None):
    """(plan, parameter files, warnings, FeasibilityLimits): :func:`validate`, the warnings of
    the plan (what the translation of a mission file, QGC .plan or WPL by content, dropped or
    adapted, ``airborne``: its takeoff and landing dropped; what ``adapt`` changed or a steep
    leg will fly late) and the limits the plan was checked against."""
    from traj_gen_node.feasibility import load_feasible
    from traj_gen_node.generator import GeneratorConfig, min_leg_fn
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
    gradient = parse_max_gradient(max_gradient)
    files = config.aircraft_files(aircraft)
    tg = config.load_node_params(files, 'traj_gen_node')
    lim = tg.get('airspeed_limits_kt', TRAJ_GEN_SCHEMA.default('airspeed_limits_kt'))
    if airspeed_kt is not None:
        if not (math.isfinite(airspeed_kt) and float(lim[0]) <= airspeed_kt <= float(lim[1])):
            raise ValueError(f'--airspeed-kt must be within {float(lim[0]):g}..{float(lim[1]):g} kt '
                             f'for aircraft {aircraft}, got {airspeed_kt:g}')
    gcfg = GeneratorConfig(**{k: float(v) for k, v in (tg.get('generator') or {}).items()})
    limits = feasibility_limits(files, controller, gradient)
    plan, found = load_feasible(plan_path, (float(lim[0]), float(lim[1])), limits,
                                wind_kt * KT_TO_MPS, adapt, gcfg, airspeed_kt=airspeed_kt,
                                min_leg_fn=min_leg_fn(gcfg, wind_kt * KT_TO_MPS), airborne=airborne,
                                aircraft=takeoff_landing_aircraft(files))
    return plan, files, found, limits


def takeoff_landing_aircraft(files):
    """The takeoff and landing blocks' aircraft numbers (traj_gen_node.runway.Aircraft)
    of the aircraft files' ``takeoff_landing_node.aircraft`` (the node's defaults: the DA42's)."""
    from autoflight_common.params import dataclass_from
    from traj_gen_node.runway import Aircraft
    tl = config.load_node_params(files, 'takeoff_landing_node')
    return dataclass_from(Aircraft, tl.get('aircraft'), 'takeoff_landing_node.aircraft')


def parse_max_gradient(value):
    """``--max-gradient`` CLIMB[,DESCENT] in percent (a number or the text; None: the aircraft
    file's) -> (climb, descent) as fractions, or None."""
    if value is None:
        return None
    parts = [value] if isinstance(value, (int, float)) else str(value).split(',')
    try:
        pct = [float(p) for p in parts]
        if not 1 <= len(pct) <= 2 or not all(math.isfinite(p) and 0.0 < p <= 100.0 for p in pct):
            raise ValueError
    except (TypeError, ValueError):
        raise ValueError(f'--max-gradient must be CLIMB[,DESCENT] in percent (each in (0, 100]), '
                         f'e.g. 15 or 15,10, got {value!r}') from None
    return pct[0] / 100.0, pct[-1] / 100.0


def bank_limit_deg(files, controller):
    """The bank limit [deg] the plan's turns are checked against: the smaller of the trajectory
    controller variant's ``bank_max_deg`` and the command transformation's ``bank_max_rad``
    (where the aircraft files give them; the trajectory generation's declared default else)."""
    from traj_gen_node.step import SCHEMA as TRAJ_GEN_SCHEMA
    found = []
    ctrl = (config.load_node_params(files, 'traj_ctrl_node').get(controller) or {})
    if ctrl.get('bank_max_deg') is not None:
        found.append(float(ctrl['bank_max_deg']))
    ct = (config.load_node_params(files, 'cmd_transform_node').get('limits') or {})
    if ct.get('bank_max_rad') is not None:
        found.append(math.degrees(float(ct['bank_max_rad'])))
    return min(found) if found else float(TRAJ_GEN_SCHEMA.default('bank_max_deg'))


def feasibility_limits(files, controller, gradient=None):
    """The traj_gen_node.feasibility.FeasibilityLimits of a run: the aircraft files'
    traj_gen_node gradients and min_height_agl_m (``gradient``: (climb, descent) overriding
    them) and the controllers' bank limit."""
    from traj_gen_node.feasibility import FeasibilityLimits
    from traj_gen_node.step import SCHEMA as TRAJ_GEN_SCHEMA
    tg = config.load_node_params(files, 'traj_gen_node')

    def get(k):
        return float(tg.get(k, TRAJ_GEN_SCHEMA.default(k)))
    climb, descent = gradient if gradient is not None else (
        get('max_climb_gradient'), get('max_descent_gradient'))
    return FeasibilityLimits(bank_max_deg=bank_limit_deg(files, controller),
                             max_climb_gradient=climb, max_descent_gradient=descent,
                             min_height_agl_m=get('min_height_agl_m'))


def plan_check_overrides(limits, wind_kt, adapt):
    """traj_gen_node's parameters that make it check (and adapt) the plan as ``validate`` did."""
    return {'bank_max_deg': float(limits.bank_max_deg),
            'max_climb_gradient': float(limits.max_climb_gradient),
            'max_descent_gradient': float(limits.descent_gradient),
            'min_height_agl_m': float(limits.min_height_agl_m),
            'check_wind_kt': float(wind_kt), 'adapt': bool(adapt)}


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
    out, problems = [], []
    for sp in specs or []:
        try:
            out.append(faultmod.parse_fault(sp, nodes=nodes, topics=known_topics))
        except ValueError as e:
            problems.append(str(e))
    if len(problems) > 1:                           # every bad --inject at once
        raise InjectError(problems)
    if problems:
        raise ValueError(problems[0])
    return out


class InjectError(ValueError):
    """Several bad ``--inject`` options: ``problems``, one line each (errors.error_lines)."""

    def __init__(self, problems):
        super().__init__('; '.join(problems))
        self.problems = list(problems)
        self.source = '--inject'


#: --sensors: ideal (the controllers fly on the plant's truth) or the sensor models'
#: profiles, flown on the navigation solution (docs/sensors.md, docs/navigation.md)
SENSORS = ('ideal', 'nominal', 'degraded')


def check_sensors(sensors, sensor_seed):
    """``--sensors`` and ``--sensor-seed`` (ValueError naming the problem)."""
    if sensors not in SENSORS:
        raise ValueError(f'--sensors must be one of {", ".join(SENSORS)}, got {sensors!r}')
    if not isinstance(sensor_seed, int) or isinstance(sensor_seed, bool) or sensor_seed < 0:
        raise ValueError(f'--sensor-seed must be a non-negative integer, got {sensor_seed!r}')


def check_graph_options(namespace, inject, nodes, clock, node_names):
    """``--namespace``, ``--inject`` and ``--clock`` against ``--nodes``; returns (the graph's
    namespace, [Fault] of ``inject`` on ``node_names``)."""
    ns = registry.namespace_of(namespace)
    if ns and not all(part.isidentifier() for part in ns.strip('/').split('/')):
        raise ValueError(f'--namespace {namespace!r} is not a ROS namespace (names of letters, '
                         'digits and _ separated by /, not starting with a digit)')
    faults = parse_injections(inject, node_names)
    graph_faults = [f for f in faults if f.kind not in faultmod.SENSOR_KINDS]
    if graph_faults and nodes == 'none':
        raise ValueError(f'--inject {graph_faults[0].spec()} needs a node graph (--nodes '
                         'processes or single): --nodes none runs no nodes to fail (the sensor '
                         f'faults {", ".join(faultmod.SENSOR_KINDS)} fly headless too)')
    sensor_faults = [f for f in faults if f.kind in faultmod.SENSOR_KINDS]
    if sensor_faults and 'sensors_node' not in node_names:
        raise ValueError(f'--inject {sensor_faults[0].spec()}: a sensor fault needs the sensor '
                         'models (--sensors nominal or degraded; ideal sensors are the truth)')
    if clock not in CLOCKS:
        raise ValueError(f'--clock must be one of {", ".join(CLOCKS)}, got {clock!r}')
    if clock == 'realtime' and nodes == 'none':
        raise ValueError('--clock realtime needs a node graph (--nodes processes or single)')
    return ns, faults
