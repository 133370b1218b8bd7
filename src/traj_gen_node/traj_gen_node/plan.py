"""Flight-plan loading and validation (ROS-free).

A flight plan is a YAML file (format and rules: ``docs/flight_plans.md``)::

    plan = load_plan('triangle.yaml')              # or parse_plan(obj, source='<string>')
    plan.waypoints[1].pos_ned                      # np.array([north, east, -alt_m])

Everything that is wrong with a plan raises :class:`PlanError`, whose ``str`` is one line
``"<file>: <field>: <problem>"`` and whose ``field`` names the offending entry
(e.g. ``'waypoints[2].lat_deg'``).  No other exception escapes ``load_plan``/``parse_plan``
for any input (checked by property-based tests).

Frames: the NED frame has its origin at the plan origin's latitude/longitude and at mean sea
level (flat earth, ``down = -alt_m`` exactly, docs/architecture.md).  Waypoints given as
lat/lon get their horizontal position from ``pymap3d.geodetic2ned`` at the origin's lat/lon
with altitude 0 for both points; their vertical position is ``-alt_m``.  ``origin.alt_m`` is
kept as the ground/reference elevation of the plan (validated, not used for the NED origin);
use :attr:`FlightPlan.ned_frame` (origin lat/lon at altitude 0) for NED -> geodetic output.
"""
from dataclasses import dataclass, field
import difflib
import math
import numbers
from pathlib import Path

import numpy as np
import yaml

from autoflight_common.geodesy import LocalFrame
from autoflight_common.frames import wrap_pi
from autoflight_common.units import DEG_TO_RAD

__all__ = ['load_plan', 'loads_plan', 'parse_plan', 'FlightPlan', 'Waypoint', 'PlanEvent',
           'PlanError', 'default_turn_radius_m', 'DEFAULT_AIRSPEED_KT',
           'DEFAULT_AIRSPEED_LIMITS_KT', 'DEFAULT_MAX_CLIMB_GRADIENT', 'ALT_LIMITS_M',
           'WAYPOINT_TYPES', 'EVENT_MODES']

DEFAULT_AIRSPEED_KT = 90.0
DEFAULT_AIRSPEED_LIMITS_KT = (70.0, 170.0)   # DA42: stall margin .. V_NE (188 KIAS) margin
DEFAULT_MAX_CLIMB_GRADIENT = 0.10            # |d alt| / horizontal distance between waypoints
DEFAULT_LOITER_TURNS = 2.0
ALT_LIMITS_M = (-100.0, 10000.0)             # MSL; see docs/flight_plans.md
HORIZONTAL_LIMIT_M = 1.0e6                   # |north|, |east| <= 1000 km (flat-earth NED)
HEADING_LIMIT_DEG = 360.0
MIN_WAYPOINT_SPACING_M = 1.0                 # consecutive waypoints closer than this: duplicate

WAYPOINT_TYPES = ('fly_by', 'fly_over', 'loiter')
DIRECTIONS = ('left', 'right')
EVENT_MODES = ('heading_hold', 'altitude_hold', 'flight_level_change', 'waypoint_nav',
               'loiter_hold', 'standby', 'go_around')

_TOP_KEYS = ('name', 'airspeed_kt', 'origin', 'start', 'waypoints', 'events', 'takeoff', 'landing')
_ORIGIN_KEYS = ('lat_deg', 'lon_deg', 'alt_m')
_START_KEYS = ('north_m', 'east_m', 'lat_deg', 'lon_deg', 'alt_m', 'heading_deg')
_WAYPOINT_KEYS = ('north_m', 'east_m', 'lat_deg', 'lon_deg', 'alt_m', 'type', 'radius_m',
                  'direction', 'turns', 'duration_s', 'airspeed_kt')
_LOITER_ONLY_KEYS = ('direction', 'turns', 'duration_s')
_EVENT_KEYS = ('t_s', 'mode', 'heading_deg', 'alt_m', 'airspeed_kt')
# targets each mode uses: required, optional (airspeed_kt is optional for every mode)
_MODE_TARGETS = {
    'heading_hold': (('heading_deg',), ()),
    'flight_level_change': (('alt_m',), ()),
    'altitude_hold': ((), ('alt_m',)),
    'waypoint_nav': ((), ()),
    'loiter_hold': ((), ()),
    'standby': ((), ()),
    # (a landing's go-around, commanded: system automation takes it in the approach and the
    # flare only, docs/modes.md#takeoff-and-landing)
    'go_around': ((), ()),
}


class PlanError(ValueError):
    """A flight plan is unusable.  ``str(e)`` is one line ``"<source>: <field>: <problem>"``,
    for several problems followed by ``" [N problems; also: <field>: <problem> | ...]"``.

    Attributes: ``field`` (e.g. ``'waypoints[2].lat_deg'``, ``''`` for the file as a whole),
    ``problem`` (the message without source and field) and ``source`` (file name) of the first
    problem; ``problems``: every problem, a list of ``(field, problem)`` (one line each: print
    them with :meth:`lines`).
    """

    def __init__(self, field, problem, source='<string>', problems=None):
        self.field = str(field)
        self.problem = _one_line(problem)
        self.source = str(source)
        self.problems = [(str(f), _one_line(p)) for f, p in problems] if problems else \
            [(self.field, self.problem)]
        name = Path(self.source).name or self.source
        if len(self.problems) == 1:
            text = ': '.join([name] + _field_problem(*self.problems[0]))
        else:
            # the first problem first (as for one), then the others
            text = '%s: %s [%d problems; also: %s]' % (
                name, ': '.join(_field_problem(*self.problems[0])), len(self.problems),
                ' | '.join(': '.join(_field_problem(f, p)) for f, p in self.problems[1:]))
        super().__init__(text)

    @classmethod
    def collect(cls, problems, source='<string>'):
        """One PlanError of several ``(field, problem)`` pairs (or PlanErrors), in order."""
        pairs = []
        for p in problems:
            pairs.extend(p.problems if isinstance(p, PlanError) else [p])
        if not pairs:
            raise ValueError('PlanError.collect needs at least one problem')
        return cls(pairs[0][0], pairs[0][1], source, pairs)

    def lines(self):
        """The problems one per line: ``"<field>: <problem>"`` (the CLI prints them so)."""
        return [': '.join(_field_problem(f, p)) for f, p in self.problems]

    def __reduce__(self):
        return (PlanError, (self.field, self.problem, self.source, self.problems))


def _field_problem(fld, problem):
    return [fld, problem] if fld else [problem]


class _Skipped(Exception):
    """Inside the parser: a value that cannot be checked because of a problem already
    reported (e.g. lat/lon of a waypoint when the origin is invalid)."""


def _one_line(text):
    return ' '.join(str(text).split())


def _show(value, limit=60):
    """Short one-line repr of a user value for messages."""
    try:
        text = repr(value)
    except Exception:
        text = '<%s>' % type(value).__name__
    text = _one_line(text)
    return text if len(text) <= limit else text[:limit - 3] + '...'


def default_turn_radius_m(ground_speed_mps, turn_rate_dps=5.0):
    """Turn radius [m] flying ``ground_speed_mps`` at a constant ``turn_rate_dps`` (paper: 5 deg/s).

    r = V_K / chi_dot, e.g. (46.3 + 20.6) m/s / (5 deg/s) = 767 m for 90 kt plus 40 kt tailwind.
    """
    v = float(ground_speed_mps)
    rate = float(turn_rate_dps) * DEG_TO_RAD
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError('ground_speed_mps must be positive and finite, got %r' % ground_speed_mps)
    if not (math.isfinite(rate) and rate > 0.0):
        raise ValueError('turn_rate_dps must be positive and finite, got %r' % turn_rate_dps)
    return v / rate


@dataclass
class Waypoint:
    """One plan waypoint in the NED frame (origin at the plan origin, mean sea level).

    radius_m   fly-by turn radius or loiter radius [m]; None = automatic (5 deg/s rule)
    direction  loiter turn direction 'left' | 'right'
    turns      loiter turns (loiters only; None when duration_s is given)
    duration_s loiter duration [s] (loiters only; None when turns is given)
    index      position in plan.waypoints
    lat_deg, lon_deg   as given in the file, None when the waypoint was given in NED
    """
    north_m: float
    east_m: float
    alt_m: float
    type: str = 'fly_by'
    radius_m: float = None
    direction: str = 'right'
    turns: float = None
    duration_s: float = None
    index: int = 0
    lat_deg: float = None
    lon_deg: float = None
    airspeed_kt: float | None = None

    @property
    def pos_ned(self):
        return np.array([self.north_m, self.east_m, -self.alt_m], dtype=float)

    @property
    def is_loiter(self):
        return self.type == 'loiter'


@dataclass
class PlanEvent:
    """An operator mode request at sim time t_s (targets None when not given)."""
    t_s: float
    mode: str
    heading_rad: float = None
    alt_m: float = None
    airspeed_kt: float = None


@dataclass
class FlightPlan:
    """A validated flight plan.

    origin  LocalFrame(lat_deg, lon_deg, alt_m) of the plan origin (alt_m = ground/reference
            elevation MSL) or None.  The NED frame is at the origin's lat/lon and at MSL: use
            ``ned_frame`` for geodetic conversion of NED points.
    start   dict(north_m, east_m, alt_m, heading_rad) or None (then: trimmed at the first
            waypoint heading to the second, see ``initial_state``)
    """
    name: str
    airspeed_kt: float
    origin: LocalFrame
    start: dict
    waypoints: list
    events: list = field(default_factory=list)
    source: str = '<string>'
    #: the takeoff and landing blocks (traj_gen_node.runway.TakeoffConfig /
    #: LandingConfig, docs/takeoff_landing.md), None without; a landing's final approach (its
    #: FAF and a point on the glide path) is appended to ``waypoints`` (``approach_waypoints``)
    takeoff: object = None
    landing: object = None
    approach_waypoints: int = 0

    @property
    def airspeed_mps(self):
        return self.airspeed_kt * 1852.0 / 3600.0

    @property
    def ned_frame(self):
        """LocalFrame at the origin's lat/lon and altitude 0 (the NED frame), or None."""
        if self.origin is None:
            return None
        return LocalFrame(self.origin.lat_deg, self.origin.lon_deg, 0.0)

    def leg_length_m(self, i):
        """Horizontal length of leg i (from waypoints[i-1] to waypoints[i]), 1 <= i < n."""
        a, b = self.waypoints[i - 1], self.waypoints[i]
        return math.hypot(b.north_m - a.north_m, b.east_m - a.east_m)

    def leg_heading_rad(self, i):
        """Course of leg i (from waypoints[i-1] to waypoints[i]) in [-pi, pi)."""
        a, b = self.waypoints[i - 1], self.waypoints[i]
        return wrap_pi(math.atan2(b.east_m - a.east_m, b.north_m - a.north_m))

    def initial_state(self):
        """The start dict, or the default: at the first waypoint heading to the second."""
        if self.start is not None:
            return dict(self.start)
        w0 = self.waypoints[0]
        return {'north_m': w0.north_m, 'east_m': w0.east_m, 'alt_m': w0.alt_m,
                'heading_rad': self.leg_heading_rad(1)}

    def check_geometry(self, min_leg_fn):
        """Check every leg is long enough for its turns.

        ``min_leg_fn(plan, i)`` returns the horizontal length [m] leg i (from waypoints[i-1] to
        waypoints[i]) needs for the turns at its ends (None: no requirement).  Raises PlanError
        ``"waypoints[i]: leg of 300 m too short for its turns (needs 812 m)"`` (every such leg:
        :meth:`geometry_problems`).  Returns self.
        """
        problems = self.geometry_problems(min_leg_fn)
        if problems:
            raise PlanError.collect(problems, self.source)
        return self

    def geometry_problems(self, min_leg_fn):
        """[(field, problem)] of every leg too short for its turns (see check_geometry)."""
        out = []
        for i in range(1, len(self.waypoints)):
            need = min_leg_fn(self, i)
            if need is None:
                continue
            have = self.leg_length_m(i)
            if have < float(need):
                out.append(('waypoints[%d]' % i, 'leg of %.0f m too short for its turns '
                                                 '(needs %.0f m)' % (have, float(need))))
        return out


# ----------------------------------------------------------------------------- loading

def load_plan(path, airspeed_limits_kt=DEFAULT_AIRSPEED_LIMITS_KT,
              max_climb_gradient=DEFAULT_MAX_CLIMB_GRADIENT, max_descent_gradient=None,
              warnings=None, aircraft=None):
    """Load and validate a flight-plan YAML file (str or Path). Raises PlanError (every
    problem at once). ``max_descent_gradient`` (None: ``max_climb_gradient``) limits the
    descents; ``warnings``: a list to which a leg steeper than the gradient limits is appended
    as a warning (``--adapt``: flown as steep as the aircraft can) instead of an error;
    ``aircraft`` (a ``traj_gen_node.runway.Aircraft``; None: its DA42 defaults) the
    numbers the takeoff and landing blocks are checked against."""
    source = str(path)
    try:
        with open(path, 'r', encoding='utf-8') as f:
            text = f.read()
    except FileNotFoundError:
        raise PlanError('', 'file not found: %s' % source, source) from None
    except IsADirectoryError:
        raise PlanError('', 'is a directory, not a plan file: %s' % source, source) from None
    except UnicodeDecodeError as e:
        raise PlanError('', 'not UTF-8 text (byte %d)' % e.start, source) from None
    except (OSError, TypeError, ValueError) as e:
        raise PlanError('', 'cannot read file: %s' % _one_line(e), source) from None
    return loads_plan(text, source, airspeed_limits_kt, max_climb_gradient,
                      max_descent_gradient, warnings, aircraft)


def loads_plan(text, source='<string>', airspeed_limits_kt=DEFAULT_AIRSPEED_LIMITS_KT,
               max_climb_gradient=DEFAULT_MAX_CLIMB_GRADIENT, max_descent_gradient=None,
               warnings=None, aircraft=None):
    """Parse and validate a flight plan from YAML text. Raises PlanError."""
    if not isinstance(text, str) or not text.strip():
        raise PlanError('', 'empty file', source)
    try:
        obj = yaml.safe_load(text)
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        where = ' at line %d, column %d' % (mark.line + 1, mark.column + 1) if mark else ''
        what = e.problem or e.context or 'syntax error'
        raise PlanError('', 'invalid YAML%s: %s' % (where, _one_line(what)), source) from None
    except yaml.YAMLError as e:
        raise PlanError('', 'invalid YAML: %s' % _one_line(e), source) from None
    except RecursionError:
        raise PlanError('', 'invalid YAML: nested too deeply', source) from None
    if obj is None:
        raise PlanError('', 'empty file (no YAML content)', source)
    return parse_plan(obj, source, airspeed_limits_kt, max_climb_gradient,
                      max_descent_gradient, warnings, aircraft)


def parse_plan(obj, source='<string>', airspeed_limits_kt=DEFAULT_AIRSPEED_LIMITS_KT,
               max_climb_gradient=DEFAULT_MAX_CLIMB_GRADIENT, max_descent_gradient=None,
               warnings=None, aircraft=None):
    """Validate an already-loaded YAML object and build a FlightPlan. Raises PlanError with
    every problem (``problems``); the arguments as for :func:`load_plan`."""
    lo, hi = (float(v) for v in airspeed_limits_kt)
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo < hi):
        raise ValueError('airspeed_limits_kt must be finite with 0 < min < max, got %r'
                         % (airspeed_limits_kt,))
    gmax = float(max_climb_gradient)
    if not (gmax > 0.0 and not math.isnan(gmax)):
        raise ValueError('max_climb_gradient must be positive, got %r' % max_climb_gradient)
    gdes = gmax if max_descent_gradient is None else float(max_descent_gradient)
    if not (gdes > 0.0 and not math.isnan(gdes)):
        raise ValueError('max_descent_gradient must be positive, got %r' % max_descent_gradient)
    try:
        return _Parser(source, (lo, hi), gmax, gdes, warnings, aircraft).plan(obj)
    except RecursionError:
        raise PlanError('', 'nested too deeply', source) from None


# ----------------------------------------------------------------------------- validation

class _Parser:
    """Checks everything it can and collects the problems (``problems``: (field, problem));
    a value that depends on one with a problem is skipped (:class:`_Skipped`)."""

    def __init__(self, source, airspeed_limits_kt, max_climb_gradient,
                 max_descent_gradient=None, warnings=None, aircraft=None):
        self.source = source
        self.aircraft = aircraft
        self.v_min, self.v_max = airspeed_limits_kt
        self.gmax = max_climb_gradient
        self.gmax_descent = max_climb_gradient if max_descent_gradient is None \
            else max_descent_gradient
        self.warnings = warnings
        self.origin = None
        self.origin_bad = False
        self.problems = []

    def err(self, fld, problem):
        return PlanError(fld, problem, self.source)

    def report(self, fld, problem):
        self.problems.append((fld, _one_line(problem)))

    def soft(self, fn, *args, or_else=None, **kw):
        """``fn(*args, **kw)``, its problem recorded (then ``or_else``)."""
        try:
            return fn(*args, **kw)
        except PlanError as e:
            self.problems.extend(e.problems)
        except _Skipped:
            pass
        return or_else

    # --- generic helpers
    def mapping(self, obj, fld, what):
        if not isinstance(obj, dict):
            raise self.err(fld, 'must be a mapping (%s), got %s' % (what, _show(obj)))
        return obj

    def keys(self, obj, allowed, prefix):
        for key in obj:
            if not isinstance(key, str) or key not in allowed:
                name = str(key) if isinstance(key, (str, int, float, bool)) or key is None \
                    else _show(key)
                close = difflib.get_close_matches(str(key), allowed, n=1) \
                    if isinstance(key, str) else []
                hint = "; did you mean '%s'?" % close[0] if close else \
                    '; allowed: %s' % ', '.join(allowed)
                self.report(prefix + _one_line(name)[:60], 'unknown key' + hint)

    def number(self, obj, key, prefix, lo=None, hi=None, unit='', required=True, default=None):
        fld = prefix + key
        if key not in obj or obj[key] is None:
            if required:
                raise self.err(fld, 'missing (required)')
            return default
        v = obj[key]
        if isinstance(v, bool) or not isinstance(v, numbers.Real):
            raise self.err(fld, 'must be a number, got %s' % _show(v))
        try:
            x = float(v)
        except (OverflowError, ValueError, TypeError):
            raise self.err(fld, 'must be a finite number, got %s' % _show(v)) from None
        if not math.isfinite(x):
            raise self.err(fld, 'must be a finite number, got %s' % _show(v))
        if lo is not None and x < lo:
            raise self.err(fld, 'must be >= %g%s, got %g' % (lo, unit, x))
        if hi is not None and x > hi:
            raise self.err(fld, 'must be <= %g%s, got %g' % (hi, unit, x))
        return x

    def altitude(self, obj, key, prefix, required=True):
        return self.number(obj, key, prefix, ALT_LIMITS_M[0], ALT_LIMITS_M[1], ' m MSL',
                           required=required)

    def heading(self, obj, key, prefix, required=True):
        deg = self.number(obj, key, prefix, -HEADING_LIMIT_DEG, HEADING_LIMIT_DEG, ' deg',
                          required=required)
        return None if deg is None else float(wrap_pi(deg * DEG_TO_RAD))

    def choice(self, obj, key, prefix, choices, default):
        fld = prefix + key
        v = obj.get(key)
        if v is None:
            return default
        if not isinstance(v, str) or v not in choices:
            close = difflib.get_close_matches(v, choices, n=1) if isinstance(v, str) else []
            hint = " (did you mean '%s'?)" % close[0] if close else ''
            raise self.err(fld, 'must be one of %s, got %s%s'
                           % (' | '.join(choices), _show(v), hint))
        return v

    def airspeed(self, obj, key, prefix, required, default=None):
        fld = prefix + key
        v = self.number(obj, key, prefix, required=required, default=default)
        if v is None:
            return None
        if v < self.v_min:
            raise self.err(fld, '%g kt is below the minimum airspeed of %g kt '
                                '(airspeed_limits_kt, stall margin)' % (v, self.v_min))
        if v > self.v_max:
            raise self.err(fld, '%g kt is above the maximum airspeed of %g kt '
                                '(airspeed_limits_kt, V_NE margin)' % (v, self.v_max))
        return v

    def position(self, obj, prefix, required=True):
        """(north_m, east_m, lat_deg, lon_deg) of a mapping with north/east or lat/lon."""
        ned = [k for k in ('north_m', 'east_m') if obj.get(k) is not None]
        geo = [k for k in ('lat_deg', 'lon_deg') if obj.get(k) is not None]
        where = prefix.rstrip('.') or 'position'
        if ned and geo:
            raise self.err(where, 'give either north_m/east_m or lat_deg/lon_deg, not both '
                                  '(got %s)' % ', '.join(ned + geo))
        if not ned and not geo:
            if not required:
                return None
            raise self.err(where, 'missing position: give north_m and east_m, '
                                  'or lat_deg and lon_deg')
        if ned:
            pair = ('north_m', 'east_m')
        else:
            pair = ('lat_deg', 'lon_deg')
        for k in pair:
            if k not in (ned or geo):
                other = pair[1] if k == pair[0] else pair[0]
                raise self.err(prefix + k, 'missing (%s is given)' % other)
        if ned:
            lim = HORIZONTAL_LIMIT_M
            n = self.soft(self.number, obj, 'north_m', prefix, -lim, lim, ' m')
            e = self.soft(self.number, obj, 'east_m', prefix, -lim, lim, ' m')
            if n is None or e is None:
                raise _Skipped
            return n, e, None, None
        lat = self.soft(self.number, obj, 'lat_deg', prefix, -90.0, 90.0, ' deg')
        lon = self.soft(self.number, obj, 'lon_deg', prefix, -180.0, 180.0, ' deg')
        if lat is None or lon is None or (self.origin is None and self.origin_bad):
            raise _Skipped                      # (an invalid origin is reported once)
        if self.origin is None:
            raise self.err(prefix + 'lat_deg', 'lat_deg/lon_deg need a plan origin '
                                               '(add origin: {lat_deg: .., lon_deg: ..})')
        frame = LocalFrame(self.origin.lat_deg, self.origin.lon_deg, 0.0)
        try:
            n, e, d = frame.to_ned(lat, lon, 0.0)
            n, e, d = float(n), float(e), float(d)
        except Exception as ex:
            raise self.err(prefix + 'lat_deg', 'cannot convert to NED: %s' % _one_line(ex)) \
                from None
        # straight-line distance incl. the tangent-plane 'down' (large for far-away points,
        # whose horizontal NED coordinates alone can be small, e.g. near the antipode)
        if not all(math.isfinite(x) for x in (n, e, d)) or \
                max(abs(n), abs(e), math.sqrt(n * n + e * e + d * d)) > HORIZONTAL_LIMIT_M:
            raise self.err(prefix + 'lat_deg', 'more than %g km from the origin (flat-earth '
                                               'NED frame)' % (HORIZONTAL_LIMIT_M / 1e3))
        return n, e, lat, lon

    # --- sections
    def plan(self, obj):
        try:
            plan = self.parse(obj)
        except PlanError as e:
            self.problems.extend(e.problems)
        except _Skipped:
            pass
        if self.problems:
            raise PlanError.collect(self.problems, self.source)
        return plan

    def parse(self, obj):
        if not isinstance(obj, dict):
            raise self.err('', 'top level must be a mapping (name, airspeed_kt, origin, start, '
                               'waypoints, events), got %s' % _show(obj))
        self.keys(obj, _TOP_KEYS, '')
        name = obj.get('name')
        if name is None:
            stem = Path(self.source).stem
            name = stem if stem and not self.source.startswith('<') else 'unnamed'
        elif not isinstance(name, str):
            self.report('name', 'must be a string, got %s' % _show(name))
        airspeed = self.soft(self.airspeed, obj, 'airspeed_kt', '', required=False,
                             default=DEFAULT_AIRSPEED_KT)
        n0 = len(self.problems)
        self.origin = self.soft(self.parse_origin, obj.get('origin'))
        self.origin_bad = len(self.problems) > n0
        waypoints = self.soft(self.parse_waypoints, obj.get('waypoints'), 'waypoints' in obj,
                              1 if obj.get('landing') is not None else 2)
        start = self.soft(self.parse_start, obj.get('start'), waypoints)
        events = self.soft(self.parse_events, obj.get('events'))
        takeoff = landing = None
        if obj.get('takeoff') is not None or obj.get('landing') is not None:
            takeoff, landing = self.soft(self.parse_blocks, obj, or_else=(None, None))
        if self.problems:
            raise _Skipped
        n_app = 0
        if landing is not None:
            from .runway import approach_route_points
            pts = approach_route_points(landing)
            waypoints = list(waypoints) + [
                Waypoint(n, e, a, type='fly_by' if i == 0 else 'fly_over', index=len(waypoints) + i)
                for i, (n, e, a) in enumerate(pts)]
            n_app = len(pts)
        return FlightPlan(name=name, airspeed_kt=airspeed, origin=self.origin, start=start,
                          waypoints=waypoints, events=events, source=self.source,
                          takeoff=takeoff, landing=landing, approach_waypoints=n_app)

    def parse_blocks(self, obj):
        """The takeoff: and landing: blocks (traj_gen_node.runway.parse_blocks: the
        runway, the profile and what the aircraft can do on it), every problem reported."""
        from .runway import BlockError, parse_blocks
        origin = None
        if self.origin is not None:
            origin = {'lat_deg': self.origin.lat_deg, 'lon_deg': self.origin.lon_deg}
        try:
            return parse_blocks(obj, origin, self.aircraft)
        except BlockError as e:
            for line in e.problems:
                fld, _, problem = line.partition(': ')
                self.report(fld, problem or fld)
            raise _Skipped from None

    def parse_origin(self, obj):
        if obj is None:
            return None
        n0 = len(self.problems)
        self.mapping(obj, 'origin', 'lat_deg, lon_deg, alt_m')
        self.keys(obj, _ORIGIN_KEYS, 'origin.')
        lat = self.soft(self.number, obj, 'lat_deg', 'origin.', -90.0, 90.0, ' deg')
        lon = self.soft(self.number, obj, 'lon_deg', 'origin.', -180.0, 180.0, ' deg')
        alt = self.soft(self.altitude, obj, 'alt_m', 'origin.', required=False)
        if len(self.problems) > n0:
            raise _Skipped
        return LocalFrame(lat, lon, 0.0 if alt is None else alt)

    def parse_waypoints(self, obj, present, min_n=2):
        """The route's waypoints: two or more, one or more with a landing: block (which adds
        its final approach fix and a point on the glide path)."""
        n_txt = 'two or more' if min_n == 2 else 'one or more'
        if obj is None:
            raise self.err('waypoints', 'missing (a list of %s waypoints)' % n_txt
                           if not present else 'empty (need %s waypoints)' % n_txt)
        if not isinstance(obj, list):
            raise self.err('waypoints', 'must be a list of %s waypoints, got %s'
                           % (n_txt, _show(obj)))
        if len(obj) < min_n:
            raise self.err('waypoints', 'need %s waypoints, got %d' % (n_txt, len(obj)))
        wps = [self.soft(self.parse_waypoint, w, i) for i, w in enumerate(obj)]
        for i in range(1, len(wps)):
            a, b = wps[i - 1], wps[i]
            if a is None or b is None:
                continue
            dist = math.hypot(b.north_m - a.north_m, b.east_m - a.east_m)
            if dist < MIN_WAYPOINT_SPACING_M:
                self.report('waypoints[%d]' % i, 'duplicate of waypoints[%d] (%.2f m apart '
                                                 'horizontally, need >= %g m)'
                            % (i - 1, dist, MIN_WAYPOINT_SPACING_M))
                continue
            grad = (b.alt_m - a.alt_m) / dist
            limit = self.gmax if grad > 0 else self.gmax_descent
            if abs(grad) > limit:
                fld = 'waypoints[%d].alt_m' % i
                problem = ('leg waypoints[%d] -> waypoints[%d]: %s gradient of %.1f %% '
                           '(%+.0f m over %.0f m) exceeds the maximum of %g %%'
                           % (i - 1, i, 'climb' if grad > 0 else 'descent',
                              abs(grad) * 100.0, b.alt_m - a.alt_m, dist, limit * 100.0))
                if self.warnings is None:
                    self.report(fld, problem)
                else:                            # adapt: flown as steep as the aircraft can
                    self.warnings.append('%s: %s: accepted (adapt), flown at the steepest '
                                         'planned angle with the altitude reached late'
                                         % (fld, problem))
        if any(w is None for w in wps):
            raise _Skipped
        return wps

    def parse_waypoint(self, obj, i):
        prefix = 'waypoints[%d].' % i
        self.mapping(obj, 'waypoints[%d]' % i, 'a waypoint with north_m/east_m or '
                                               'lat_deg/lon_deg and alt_m')
        n0 = len(self.problems)
        self.keys(obj, _WAYPOINT_KEYS, prefix)
        n, e, lat, lon = self.soft(self.position, obj, prefix, or_else=(None,) * 4)
        alt = self.soft(self.altitude, obj, 'alt_m', prefix)
        wtype = self.soft(self.choice, obj, 'type', prefix, WAYPOINT_TYPES, 'fly_by')
        radius = self.soft(self.number, obj, 'radius_m', prefix, required=False)
        if radius is not None and radius <= 0.0:
            self.report(prefix + 'radius_m', 'must be positive, got %g' % radius)
        if wtype is not None and wtype != 'loiter':
            for k in _LOITER_ONLY_KEYS:
                if obj.get(k) is not None:
                    self.report(prefix + k, "only valid for type loiter (this waypoint is "
                                            "'%s')" % wtype)
        direction = self.soft(self.choice, obj, 'direction', prefix, DIRECTIONS, 'right')
        turns = self.soft(self.number, obj, 'turns', prefix, required=False)
        duration = self.soft(self.number, obj, 'duration_s', prefix, required=False)
        if turns is not None and turns <= 0.0:
            self.report(prefix + 'turns', 'must be positive, got %g' % turns)
        if duration is not None and duration <= 0.0:
            self.report(prefix + 'duration_s', 'must be positive, got %g' % duration)
        if turns is not None and duration is not None:
            self.report(prefix + 'duration_s', 'give either turns or duration_s, not both')
        if len(self.problems) > n0 or n is None or alt is None:
            raise _Skipped
        if wtype == 'loiter' and turns is None and duration is None:
            turns = DEFAULT_LOITER_TURNS
        airspeed = self.airspeed(obj, 'airspeed_kt', prefix, required=False)
        return Waypoint(north_m=n, east_m=e, alt_m=alt, type=wtype, radius_m=radius,
                        direction=direction, turns=turns, duration_s=duration, index=i,
                        lat_deg=lat, lon_deg=lon, airspeed_kt=airspeed)

    def parse_start(self, obj, wps):
        if obj is None:
            return None
        self.mapping(obj, 'start', 'north_m, east_m, alt_m, heading_deg')
        n0 = len(self.problems)
        self.keys(obj, _START_KEYS, 'start.')
        bad = object()
        pos = self.soft(self.position, obj, 'start.', required=False, or_else=bad)
        alt = self.soft(self.altitude, obj, 'alt_m', 'start.', required=False)
        heading = self.soft(self.heading, obj, 'heading_deg', 'start.', required=False)
        if len(self.problems) > n0 or pos is bad or not wps:
            raise _Skipped
        w0 = wps[0]
        n, e = (w0.north_m, w0.east_m) if pos is None else pos[:2]
        if heading is None:
            if math.hypot(w0.north_m - n, w0.east_m - e) >= MIN_WAYPOINT_SPACING_M:
                heading = math.atan2(w0.east_m - e, w0.north_m - n)   # towards waypoints[0]
            elif len(wps) > 1:
                heading = math.atan2(wps[1].east_m - w0.east_m, wps[1].north_m - w0.north_m)
            else:                   # one waypoint before a landing's approach: north
                heading = 0.0
            heading = float(wrap_pi(heading))
        return {'north_m': n, 'east_m': e, 'alt_m': w0.alt_m if alt is None else alt,
                'heading_rad': heading}

    def parse_events(self, obj):
        if obj is None:
            return []
        if not isinstance(obj, list):
            raise self.err('events', 'must be a list of events, got %s' % _show(obj))
        events, prev = [], None
        for i, ev in enumerate(obj):
            event = self.soft(self.parse_event, ev, i, prev)
            if event is not None:
                events.append(event)
                prev = (i, event.t_s)
        return events

    def parse_event(self, ev, i, prev):
        """events[i]; ``prev``: (index, t_s) of the last valid event before it, or None."""
        prefix = 'events[%d].' % i
        self.mapping(ev, 'events[%d]' % i, 't_s, mode and the mode\'s targets')
        n0 = len(self.problems)
        self.keys(ev, _EVENT_KEYS, prefix)
        t = self.soft(self.number, ev, 't_s', prefix, lo=0.0, unit=' s')
        if t is not None and prev is not None and t <= prev[1]:
            self.report(prefix + 't_s', 'must be later than events[%d].t_s (%g s), got '
                                        '%g s (events must be in increasing time)'
                        % (prev[0], prev[1], t))
        mode = None
        if ev.get('mode') is None:
            self.report(prefix + 'mode', 'missing (one of %s)' % ' | '.join(EVENT_MODES))
        else:
            mode = self.soft(self.choice, ev, 'mode', prefix, EVENT_MODES, None)
        if mode is not None:
            required, optional = _MODE_TARGETS[mode]
            for k in ('heading_deg', 'alt_m'):
                if ev.get(k) is not None and k not in required + optional:
                    self.report(prefix + k, "not used by mode '%s'" % mode)
                if k in required and ev.get(k) is None:
                    self.report(prefix + k, "missing (mode '%s' needs %s)" % (mode, k))
        heading = self.soft(self.heading, ev, 'heading_deg', prefix, required=False)
        alt = self.soft(self.altitude, ev, 'alt_m', prefix, required=False)
        airspeed = self.soft(self.airspeed, ev, 'airspeed_kt', prefix, required=False)
        if len(self.problems) > n0 or mode is None:
            raise _Skipped
        return PlanEvent(t_s=t, mode=mode, heading_rad=heading, alt_m=alt, airspeed_kt=airspeed)
