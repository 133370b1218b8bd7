"""What a validated plan asks of the aircraft (ROS-free): turn radii against the bank limit at
the run's wind, climbs and descents against the generator's steepest angles, and the plan's
height above its ground elevation.

:func:`check_feasible` returns ``(plan, warnings, problems)``: ``problems`` (``(field,
problem)`` pairs, see ``plan.PlanError.collect``) are what the aircraft cannot fly;
``adapt=True`` raises a radius below the minimum to the minimum (a warning) instead.
:func:`load_feasible` is the one call of the run's checks (``autoflight fly`` before any node
starts, traj_gen_node when it loads the plan): the plan file parsed with the gradient limits
(``adapt``: a steeper leg is a warning), then :func:`check_feasible`, every problem in one
:class:`~traj_gen_node.plan.PlanError`.

The minimum radius of a turn flown at the ground speed V_K and bank limit phi_max is
``R_min = V_K,max^2 / (g tan(phi_max))``, V_K,max = TAS + |wind| (the TAS of the commanded
CAS at the waypoint's altitude, ISA; the turn sweeps the downwind course).
"""
import dataclasses
import math

from autoflight_common.isa import tas_from_cas
from autoflight_common.units import KT_TO_MPS, MPS_TO_KT

from .config import GeneratorConfig
from .plan import DEFAULT_AIRSPEED_LIMITS_KT, DEFAULT_MAX_CLIMB_GRADIENT, PlanError

__all__ = ['FeasibilityLimits', 'check_feasible', 'load_feasible', 'min_turn_radius_m',
           'DEFAULT_BANK_MAX_DEG', 'DEFAULT_MIN_HEIGHT_AGL_M']

DEFAULT_BANK_MAX_DEG = 35.0        # the trajectory controllers' bank limit (aircraft files)
DEFAULT_MIN_HEIGHT_AGL_M = 30.0    # below the ground elevation + this: the ground
#: a turn that needs more than this fraction of the bank limit in the steady turn leaves little
#: bank to correct a deviation with: flown, and warned
BANK_MARGIN = 0.9


@dataclasses.dataclass(frozen=True)
class FeasibilityLimits:
    """What the aircraft can fly (SI unless the name says otherwise).

    bank_max_deg          bank limit of the trajectory control (the turn radii)
    max_climb_gradient    |d alt| / horizontal distance of a climb between waypoints
    max_descent_gradient  the same for descents (None: max_climb_gradient)
    min_height_agl_m      lowest height of the plan above its ground elevation (origin.alt_m)
    """
    bank_max_deg: float = DEFAULT_BANK_MAX_DEG
    max_climb_gradient: float = DEFAULT_MAX_CLIMB_GRADIENT
    max_descent_gradient: float = None
    min_height_agl_m: float = DEFAULT_MIN_HEIGHT_AGL_M

    def __post_init__(self):
        if not (math.isfinite(self.bank_max_deg) and 0.0 < self.bank_max_deg < 90.0):
            raise ValueError(f'bank_max_deg must be within (0, 90) deg, got {self.bank_max_deg!r}')
        for k in ('max_climb_gradient', 'max_descent_gradient'):
            v = getattr(self, k)
            if v is not None and not (v > 0.0 and not math.isnan(v)):
                raise ValueError(f'{k} must be positive, got {v!r}')
        if not (math.isfinite(self.min_height_agl_m) and self.min_height_agl_m >= 0.0):
            raise ValueError(f'min_height_agl_m must be a non-negative number, '
                             f'got {self.min_height_agl_m!r}')

    @property
    def descent_gradient(self):
        return self.max_climb_gradient if self.max_descent_gradient is None \
            else self.max_descent_gradient


def min_turn_radius_m(ground_speed_mps, bank_max_deg, g=9.80665):
    """R_min = V_K^2 / (g tan(phi_max)): the tightest turn at that ground speed."""
    return ground_speed_mps ** 2 / (g * math.tan(math.radians(bank_max_deg)))


def ground_elevation_m(plan):
    """The plan's ground elevation [m MSL]: ``origin.alt_m`` (0 without an origin)."""
    return float(plan.origin.alt_m) if plan.origin is not None else 0.0


def _cas_kt(plan, i):
    """The largest commanded CAS [kt] near waypoint i: the legs to and from it
    (planner.leg_airspeeds_kt: a waypoint's ``airspeed_kt`` holds from its leg on, else the
    plan's) and the events'."""
    from .planner import leg_airspeeds_kt
    sp = leg_airspeeds_kt(plan)
    v = sp[i:i + 2]
    v += [float(e.airspeed_kt) for e in plan.events if e.airspeed_kt]
    return max(v)


def _turns_at(plan, i):
    """True where the path turns with waypoints[i]'s radius: every loiter; a fly-by or
    fly-over between two legs."""
    w = plan.waypoints[i]
    return w.is_loiter or 0 < i < len(plan.waypoints) - 1


def check_feasible(plan, wind_mps=0.0, limits=FeasibilityLimits(), adapt=False, generator=None):
    """(plan, warnings, problems) of ``plan`` flown in a wind of ``wind_mps`` (any direction).

    - a ``radius_m`` below the bank limit's minimum (loiters, fly-by / fly-over turns): a
      problem naming ``waypoints[i].radius_m`` (``adapt``: raised to the minimum, warned); an
      automatic radius (5 deg/s rule at TAS + wind) below it is a warning naming
      ``waypoints[i]`` (the generator's own choice, flown with the bank at its limit;
      ``adapt``: radius_m set to the minimum);
    - a leg steeper than the generator's ``max_climb_deg`` / ``max_descent_deg``: a warning (it
      is flown at that angle, the altitude reached late);
    - a waypoint, the start or an event altitude below the ground elevation (origin.alt_m)
      + ``min_height_agl_m``: a problem naming that ``alt_m``.
    ``generator``: the GeneratorConfig (turn rate, g, steepest angles; None: its defaults).
    """
    gcfg = generator if generator is not None else GeneratorConfig()
    g = float(gcfg.g) if gcfg.g else 9.80665
    warnings, problems = [], []
    wind = max(float(wind_mps), 0.0)
    wps = list(plan.waypoints)
    phi = float(limits.bank_max_deg)
    rate = math.radians(gcfg.turn_rate_dps) if gcfg.turn_rate_dps else None
    wind_txt = f' + {wind * MPS_TO_KT:.0f} kt wind' if wind > 0.0 else ''
    for i, w in enumerate(wps):
        if not _turns_at(plan, i):
            continue
        cas = _cas_kt(plan, i)
        tas = float(tas_from_cas(cas * KT_TO_MPS, w.alt_m))
        vk = tas + wind
        r_min = float(math.ceil(min_turn_radius_m(vk, phi, g)))   # whole metres, up
        why = (f'the minimum for the {phi:g} deg bank limit at {cas:g} kt CAS '
               f'({tas * MPS_TO_KT:.0f} kt TAS at {w.alt_m:.0f} m){wind_txt}, '
               f'ground speed up to {vk:.1f} m/s')
        kind = 'loiter' if w.is_loiter else 'turn'
        if w.radius_m is not None:
            if w.radius_m >= r_min:
                bank = math.degrees(math.atan(vk * vk / (g * w.radius_m)))
                if bank > BANK_MARGIN * phi:
                    warnings.append(f'waypoints[{i}].radius_m: {kind} radius {w.radius_m:.0f} m '
                                    f'needs {bank:.1f} deg of the {phi:g} deg bank limit at ground '
                                    f'speed {vk:.1f} m/s: little bank left to correct deviations '
                                    f'with (more than {BANK_MARGIN:.0%} of the limit)')
                continue
            fld = f'waypoints[{i}].radius_m'
            if adapt:
                warnings.append(f'{fld}: {kind} radius {w.radius_m:.0f} m raised to {r_min:.0f} m, '
                                f'{why}')
            else:
                problems.append((fld, f'{kind} radius {w.radius_m:.0f} m is below {r_min:.0f} m, '
                                      f'{why} (give radius_m >= {r_min:.0f} or --adapt)'))
                continue
        else:
            r_auto = vk / rate if rate else math.inf
            if r_auto >= r_min:
                continue
            fld = f'waypoints[{i}]'
            if adapt:
                warnings.append(f'{fld}: automatic {kind} radius {r_auto:.0f} m '
                                f'({gcfg.turn_rate_dps:g} deg/s) raised to {r_min:.0f} m, {why}')
            else:                  # the generator's own choice: flown, the bank at its limit
                bank = math.degrees(math.atan(vk * vk / (g * r_auto)))
                warnings.append(f'{fld}: automatic {kind} radius {r_auto:.0f} m '
                                f'({gcfg.turn_rate_dps:g} deg/s) needs {bank:.1f} deg of bank, '
                                f'below {r_min:.0f} m, {why}: flown with the bank at its limit '
                                f'(give radius_m >= {r_min:.0f} or --adapt)')
                continue
        wps[i] = dataclasses.replace(w, radius_m=r_min)
    # climbs and descents steeper than the generator flies them
    climb = gcfg.max_climb_deg
    descent = gcfg.max_descent_deg if gcfg.max_descent_deg is not None else climb
    for i in range(1, len(wps)):
        a, b = wps[i - 1], wps[i]
        dist = math.hypot(b.north_m - a.north_m, b.east_m - a.east_m)
        dh = b.alt_m - a.alt_m
        if dist <= 0.0 or dh == 0.0:
            continue
        steep = climb if dh > 0 else descent
        if not steep:
            continue
        slope = math.tan(math.radians(steep))
        if abs(dh) / dist > slope:
            late = abs(dh) / slope - dist
            warnings.append(f'waypoints[{i}].alt_m: leg waypoints[{i - 1}] -> waypoints[{i}]: '
                            f'{"climb" if dh > 0 else "descent"} gradient of '
                            f'{abs(dh) / dist * 100.0:.1f} % is steeper than the generator\'s '
                            f'{steep:g} deg ({slope * 100.0:.1f} %): flown at {steep:g} deg, '
                            f'{b.alt_m:.0f} m reached about {late:.0f} m late')
    # the ground
    ground = ground_elevation_m(plan)
    floor = ground + float(limits.min_height_agl_m)
    where = (f'the ground elevation {ground:.0f} m MSL '
             f'({"origin.alt_m" if plan.origin is not None else "no origin: sea level"}) '
             f'+ min_height_agl_m {limits.min_height_agl_m:g} m')
    alts = [(f'waypoints[{i}].alt_m', w.alt_m) for i, w in enumerate(wps)]
    if plan.start is not None:
        alts.insert(0, ('start.alt_m', plan.start['alt_m']))
    alts += [(f'events[{i}].alt_m', e.alt_m) for i, e in enumerate(plan.events)
             if e.alt_m is not None]
    for fld, alt in alts:
        if alt < floor:
            problems.append((fld, f'{alt:.0f} m MSL is below {floor:.0f} m MSL, {where}'))
    if wps != list(plan.waypoints):
        plan = dataclasses.replace(plan, waypoints=wps)
    return plan, warnings, problems


def require_feasible(plan, wind_mps=0.0, limits=FeasibilityLimits(), adapt=False, generator=None,
                     min_leg_fn=None):
    """(plan as flown, warnings) of :func:`check_feasible`, with the leg check ``min_leg_fn``
    (``planner.min_leg_fn``) on the plan as flown; every problem in one PlanError.  What a plan
    file and an uploaded route (traj_gen's plan_request) both go through."""
    plan, warnings, problems = check_feasible(plan, wind_mps, limits, adapt, generator)
    if min_leg_fn is not None:
        problems += plan.geometry_problems(min_leg_fn)
    if problems:
        raise PlanError.collect(problems, plan.source)
    return plan, warnings


def load_feasible(path, airspeed_limits_kt=DEFAULT_AIRSPEED_LIMITS_KT, limits=FeasibilityLimits(),
                  wind_mps=0.0, adapt=False, generator=None, airspeed_kt=None, min_leg_fn=None,
                  airborne=False, aircraft=None):
    """(plan, warnings): the plan file (a flight-plan YAML or a mission file, by content:
    mission_files.load_flight_plan, ``airborne`` dropping its takeoff and landing) parsed and
    checked against the aircraft (every problem in one PlanError, or a mission file's in one
    MissionError). ``airspeed_kt``: replaces the plan's commanded airspeeds, every waypoint's
    too (checked by the caller against the limits; the plan's own are then not checked);
    ``min_leg_fn``: the leg check (``planner.min_leg_fn``) run on the plan as flown (radii
    adapted); ``aircraft``: the takeoff and landing blocks' numbers (plan.load_plan).  The
    warnings: the mission translation's, then the adaptations'."""
    from .mission_files import load_flight_plan, mission_problems, name_items
    from .planner import with_airspeed
    warnings = [] if adapt else None
    lim = (1.0, 1000.0) if airspeed_kt is not None else airspeed_limits_kt
    seqs = []
    plan, translated = load_flight_plan(path, airspeed_limits_kt=lim,
                                        max_climb_gradient=limits.max_climb_gradient,
                                        max_descent_gradient=limits.max_descent_gradient,
                                        warnings=warnings, airborne=airborne,
                                        aircraft=aircraft, seqs=seqs)
    if airspeed_kt is not None:
        plan = with_airspeed(plan, float(airspeed_kt))
    warnings = list(translated) + (warnings or [])
    try:
        plan, more = require_feasible(plan, wind_mps, limits, adapt, generator, min_leg_fn)
    except PlanError as e:
        if seqs:                    # a mission file: its items, not the plan's waypoints
            raise mission_problems(e, seqs, str(path)) from None
        raise
    return plan, warnings + [name_items(w, seqs) for w in more]
