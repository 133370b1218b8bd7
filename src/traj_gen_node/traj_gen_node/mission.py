"""MAVLink mission items <-> flight plans (ROS-free): the one translation that both the mission
files (QGroundControl ``.plan``, ``QGC WPL 110``; ``mission_files``) and the ground-station
link's mission protocol (``gcs_link_node``) use.

    plan, warnings = items_to_plan(items, home)   # a plan mapping in the YAML format of
                                                  # docs/flight_plans.md, and what was adapted
    home, items = plan_to_items(plan)             # back (lossless for what MAVLink holds)

Items are :class:`MissionItem` (MISSION_ITEM_INT's fields with x/y in degrees, z in metres in
the item's frame).  Every item or field that is dropped or adapted is one warning string naming
the item (``'item 4 (DO_JUMP): unrolled 2 times'``).  A mission that cannot become a plan raises
:class:`MissionError` with every problem at once (``problems``: one line each).
"""
import math
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

from autoflight_common.frames import wrap_pi

__all__ = ['MissionItem', 'Home', 'MissionError', 'items_to_plan', 'plan_to_items', 'translate',
           'command_name', 'MAX_UNROLLED_ITEMS']


@dataclass(frozen=True)
class MissionItem:
    """One MAVLink mission item (MISSION_ITEM_INT, with x = latitude [deg], y = longitude [deg]
    for global frames, z = altitude [m] in ``frame``)."""
    seq: int
    frame: int                 # MAV_FRAME_*
    command: int               # MAV_CMD_*
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    current: int = 0
    autocontinue: int = 1


@dataclass(frozen=True)
class Home:
    """The home position: the plan's origin (alt_m: its ground elevation, m MSL)."""
    lat_deg: float
    lon_deg: float
    alt_m: float


class MissionError(ValueError):
    """A mission that cannot be flown as a plan; ``problems``: every problem, one line each."""

    def __init__(self, problems, source='<mission>'):
        self.problems = [str(p) for p in problems]
        self.source = str(source)
        super().__init__('%s: %s' % (self.source, '; '.join(self.problems)))


KT_PER_MPS = 3600.0 / 1852.0
#: a mission whose DO_JUMPs unroll to more executed items than this is refused
MAX_UNROLLED_ITEMS = 10000

_C = mavlink
NAV_WAYPOINT = _C.MAV_CMD_NAV_WAYPOINT
LOITER_UNLIM = _C.MAV_CMD_NAV_LOITER_UNLIM
LOITER_TURNS = _C.MAV_CMD_NAV_LOITER_TURNS
LOITER_TIME = _C.MAV_CMD_NAV_LOITER_TIME
LOITER_TO_ALT = _C.MAV_CMD_NAV_LOITER_TO_ALT
RETURN_TO_LAUNCH = _C.MAV_CMD_NAV_RETURN_TO_LAUNCH
TAKEOFF = _C.MAV_CMD_NAV_TAKEOFF
LAND = _C.MAV_CMD_NAV_LAND
DO_JUMP = _C.MAV_CMD_DO_JUMP
JUMP_TAG = _C.MAV_CMD_JUMP_TAG          # a label (p1 the tag) DO_JUMP_TAG jumps to
DO_JUMP_TAG = _C.MAV_CMD_DO_JUMP_TAG    # p1 the tag, p2 the repeat count
#: the jumps and their labels: unrolled, nothing of their own to fly
_JUMPS = (DO_JUMP, DO_JUMP_TAG, JUMP_TAG)
DO_CHANGE_SPEED = _C.MAV_CMD_DO_CHANGE_SPEED
_NAV_POSITION = (NAV_WAYPOINT, LOITER_UNLIM, LOITER_TURNS, LOITER_TIME, LOITER_TO_ALT)
_LOITERS = (LOITER_UNLIM, LOITER_TURNS, LOITER_TIME, LOITER_TO_ALT)
_TAKEOFF_LAND = (TAKEOFF, LAND)

#: frames of positions: (altitude reference, the MAV_FRAME values)
_FRAMES_MSL = (_C.MAV_FRAME_GLOBAL, _C.MAV_FRAME_GLOBAL_INT)
_FRAMES_REL = (_C.MAV_FRAME_GLOBAL_RELATIVE_ALT, _C.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
_FRAMES_TERRAIN = (_C.MAV_FRAME_GLOBAL_TERRAIN_ALT, _C.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT)

#: per command: the parameters the plan takes (index 1..4); any other non-zero one is dropped
#: with a warning naming it
_PARAM_NAMES = {
    NAV_WAYPOINT: {1: 'hold time', 2: 'acceptance radius', 3: 'pass radius', 4: 'yaw'},
    LOITER_UNLIM: {4: 'yaw'},
    LOITER_TURNS: {2: 'heading required', 4: 'exit xtrack'},
    LOITER_TIME: {2: 'heading required', 4: 'exit xtrack'},
    LOITER_TO_ALT: {1: 'heading required', 4: 'exit xtrack'},
    DO_CHANGE_SPEED: {3: 'throttle', 4: 'relative'},
    DO_JUMP: {},
    DO_JUMP_TAG: {},
    JUMP_TAG: {},
    RETURN_TO_LAUNCH: {},
    TAKEOFF: {1: 'minimum pitch', 4: 'yaw'},
    LAND: {1: 'abort altitude', 2: 'precision land mode', 4: 'yaw'},
}
_USED = {
    NAV_WAYPOINT: (), LOITER_UNLIM: (3,), LOITER_TURNS: (1, 3), LOITER_TIME: (1, 3),
    LOITER_TO_ALT: (2,), DO_CHANGE_SPEED: (1, 2), DO_JUMP: (1, 2), DO_JUMP_TAG: (1, 2),
    JUMP_TAG: (1,), RETURN_TO_LAUNCH: (),
    TAKEOFF: (), LAND: (),
}
#: the runway a TAKEOFF or LAND item is flown on, which a mission does not describe: its length
#: and width are assumed (warned), its heading comes from the items (docs/mission_files.md)
ASSUMED_RUNWAY_LENGTH_M = 2000.0
ASSUMED_RUNWAY_WIDTH_M = 30.0
#: a TAKEOFF item closer to home than this has no direction of its own: the runway points to
#: the first waypoint
TAKEOFF_POSITION_MIN_M = 100.0
#: the shortest final approach (from the waypoint before LAND to the threshold) flown
MIN_FINAL_M = 1000.0


def command_name(command):
    """'NAV_WAYPOINT' of MAV_CMD_NAV_WAYPOINT (from pymavlink's enum; 'command N' if unknown)."""
    e = mavlink.enums['MAV_CMD'].get(int(command)) if _is_int(command) else None
    return e.name[len('MAV_CMD_'):] if e is not None else 'command %s' % (command,)


def frame_name(frame):
    e = mavlink.enums['MAV_FRAME'].get(int(frame)) if _is_int(frame) else None
    return e.name[len('MAV_FRAME_'):] if e is not None else 'frame %s' % (frame,)


def _is_int(v):
    try:
        return float(v) == int(v)
    except (TypeError, ValueError, OverflowError):
        return False


def _num(v):
    """v as a float (NaN for None / not a number)."""
    try:
        x = float(v)
    except (TypeError, ValueError, OverflowError):
        return math.nan
    return x


def _set(v):
    """A parameter counts as given when it is finite and non-zero (NaN: 'unchanged')."""
    x = _num(v)
    return math.isfinite(x) and x != 0.0


def _label(it):
    return 'item %d (%s)' % (it.seq, command_name(it.command))


def _fmt(x):
    return ('%.6f' % x).rstrip('0').rstrip('.')


# ----------------------------------------------------------------------------- items -> plan

def items_to_plan(items, home, *, name='mission', source='<mission>', airborne=False,
                  airspeed_kt=None, terrain_alt_m=None):
    """(plan mapping, warnings) of a list of MissionItem flown from ``home`` (a Home).
    ``items``: the mission without home (ArduPilot's seq 0; DO_JUMP targets are seq numbers).
    ``airborne``: takeoff and land items are dropped with a warning (default: the takeoff: and
    landing: blocks of the runways they imply, :func:`_runway_blocks`).
    ``terrain_alt_m``: the terrain elevation assumed for terrain frames (default: home's).
    ``airspeed_kt``: the plan's airspeed where no DO_CHANGE_SPEED precedes the first waypoint
    (None: the plan's default).

    The plan's origin is home (with its elevation); the aircraft starts over home at the
    first waypoint's altitude, heading to it.  DO_JUMPs are unrolled (a repeat count below 0,
    endless, is refused), DO_CHANGE_SPEED becomes ``airspeed_kt`` of the next waypoint (before
    the first waypoint: the plan's ``airspeed_kt``).  Raises MissionError with every problem."""
    plan, warnings, _ = translate(items, home, name=name, source=source, airborne=airborne,
                                  airspeed_kt=airspeed_kt, terrain_alt_m=terrain_alt_m)
    return plan, warnings


def translate(items, home, *, name='mission', source='<mission>', airborne=False,
              airspeed_kt=None, terrain_alt_m=None):
    """:func:`items_to_plan` and the seq of the item each waypoint comes from."""
    problems = []
    warnings = []
    items = list(items)
    h_lat, h_lon, h_alt = _num(home.lat_deg), _num(home.lon_deg), _num(home.alt_m)
    if not (math.isfinite(h_lat) and -90.0 <= h_lat <= 90.0 and math.isfinite(h_lon)
            and -180.0 <= h_lon <= 180.0 and math.isfinite(h_alt)):
        problems.append('home: lat %s, lon %s, alt %s is not a position (lat -90..90, lon '
                        '-180..180 deg, alt a number)' % (home.lat_deg, home.lon_deg, home.alt_m))
    if h_lat == 0.0 and h_lon == 0.0:
        problems.append('home: at lat 0, lon 0 (no home position set)')
    terrain = h_alt if terrain_alt_m is None else _num(terrain_alt_m)
    by_seq = {}
    for k, it in enumerate(items):
        if it.seq in by_seq:
            problems.append('item %d: seq %d appears twice' % (it.seq, it.seq))
        by_seq.setdefault(it.seq, k)
    tags = {}                     # JUMP_TAG tag -> seq of the first item with it
    for it in items:
        if it.command == JUMP_TAG and _is_int(_num(it.param1)):
            tags.setdefault(int(_num(it.param1)), it.seq)
    terrain_items = []
    for it in items:
        problems += _check_item(it, by_seq, airborne, tags)
        if it.command in _NAV_POSITION and it.frame in _FRAMES_TERRAIN:
            terrain_items.append(it.seq)
    if problems:
        raise MissionError(problems, source)
    order, unroll_warnings, unroll_problems = _unroll(items, by_seq, tags)
    if unroll_problems:
        raise MissionError(unroll_problems, source)
    warnings += unroll_warnings
    if terrain_items:
        warnings.append('item%s %s (GLOBAL_TERRAIN_ALT): altitude above terrain; the terrain is '
                        'assumed flat at %s m MSL (%s)'
                        % ('s' if len(terrain_items) > 1 else '',
                           ', '.join(str(s) for s in terrain_items), _fmt(terrain),
                           'the home elevation' if terrain_alt_m is None else 'terrain_alt_m'))

    waypoints = []
    wp_items = []
    takeoff_it = land_it = None
    pending_speed = None          # (airspeed_kt, item) waiting for the next waypoint
    plan_speed = airspeed_kt
    ended_by = None
    for pos in order:
        it = items[pos]
        cmd = it.command
        if ended_by is not None:
            if it.command not in _JUMPS:
                warnings.append('%s: after the %s (item %d), never reached: dropped'
                                % (_label(it), 'landing' if ended_by.command == LAND else
                                   'endless ' + command_name(ended_by.command), ended_by.seq))
            continue
        if not (cmd in _TAKEOFF_LAND and airborne):       # (a dropped item's are moot)
            warnings += _unused_params(it)
        if cmd in _JUMPS:
            continue
        if cmd == DO_CHANGE_SPEED:
            spd = _speed(it, warnings)
            if spd is not None:
                if pending_speed is not None:
                    warnings.append('%s: superseded by item %d before the next waypoint'
                                    % (_label(pending_speed[1]), it.seq))
                pending_speed = (spd, it)
            continue
        if cmd in _TAKEOFF_LAND and airborne:
            warnings.append('%s: dropped (--airborne: %s)'
                            % (_label(it), 'the flight starts in the air' if cmd == TAKEOFF
                               else 'the flight ends in the air'))
            continue
        if cmd == TAKEOFF:
            if takeoff_it is not None or waypoints:
                problems.append('%s: a takeoff after %s: the takeoff must be the first '
                                'position item' % (_label(it), 'item %d' % (
                                    takeoff_it.seq if takeoff_it is not None else wp_items[0])))
            takeoff_it = it
            continue
        if cmd == LAND:
            land_it = it
            ended_by = it
            continue
        if cmd == RETURN_TO_LAUNCH:
            alt = waypoints[-1]['alt_m'] if waypoints else h_alt
            wp = {'lat_deg': h_lat, 'lon_deg': h_lon, 'alt_m': alt, 'type': 'loiter'}
            warnings.append('%s: flown as a final loiter over home at %s m MSL (the last '
                            'altitude; no landing)' % (_label(it), _fmt(alt)))
            ended_by = it
        elif cmd in _NAV_POSITION:
            wp = _waypoint(it, h_alt, terrain)
            _fill_current(wp, it, waypoints, wp_items, takeoff_it, (h_lat, h_lon, h_alt),
                          terrain, warnings, problems)
            if cmd == LOITER_UNLIM:
                if _remaining_nav(items, order, pos):
                    warnings.append('%s: endless loiter before the end of the mission: flown as '
                                    'the final loiter, the items after it are never reached'
                                    % _label(it))
                else:
                    warnings.append('%s: the final loiter (flown on endlessly; the plan counts as '
                                    'complete after %g turns)' % (_label(it), 2.0))
                ended_by = it
            elif cmd == LOITER_TO_ALT:
                wp['turns'] = 1.0
                warnings.append('%s: flown as a loiter of one turn at %s m MSL (the altitude is '
                                'reached on the leg to it)' % (_label(it), _fmt(wp['alt_m'])))
        else:
            warnings.append('%s: dropped (a flight plan cannot hold it)' % _label(it))
            continue
        prev = waypoints[-1] if waypoints else None
        if prev is not None and wp['type'] == 'fly_by' and \
                (wp['lat_deg'], wp['lon_deg']) == (prev['lat_deg'], prev['lon_deg']):
            # e.g. a DO_JUMP back to the waypoint just flown: nothing to fly
            warnings.append('%s: at the position of the waypoint before it (item %d): merged%s'
                            % (_label(it), wp_items[-1], '' if wp['alt_m'] == prev['alt_m']
                               else ' (its altitude %s m MSL dropped)' % _fmt(wp['alt_m'])))
            continue
        if prev is not None and wp['type'] == 'loiter' and \
                (wp['lat_deg'], wp['lon_deg']) == (prev['lat_deg'], prev['lon_deg']):
            # a loiter where the aircraft is (e.g. ArduPilot's at lat = lon = 0): one centre
            if _merge_loiter(waypoints, wp_items, wp, it, warnings, problems):
                if pending_speed is not None:
                    warnings.append('%s: no waypoint follows before the loiter it is merged into: '
                                    'dropped' % _label(pending_speed[1]))
                    pending_speed = None
                continue
        if pending_speed is not None:
            if not waypoints:
                plan_speed = pending_speed[0]
            else:
                wp['airspeed_kt'] = pending_speed[0]
            pending_speed = None
        waypoints.append(wp)
        wp_items.append(it.seq)
    if pending_speed is not None:
        warnings.append('%s: no waypoint follows: dropped' % _label(pending_speed[1]))
    blocks = {}
    if takeoff_it is not None or land_it is not None:
        blocks = _runway_blocks(takeoff_it, land_it, waypoints, wp_items,
                                lambda seq: _label(items[by_seq[seq]]), (h_lat, h_lon, h_alt),
                                terrain, problems, warnings, plan_speed)
    if problems:
        raise MissionError(problems, source)
    need = 1 if land_it is not None else 2        # a landing adds its final approach fix
    if len(waypoints) < need:
        raise MissionError(['the mission has %d waypoint%s to fly%s (need %s)'
                            % (len(waypoints), '' if len(waypoints) == 1 else 's',
                               ' before the final approach' if land_it is not None else '',
                               'one or more' if need == 1 else 'two or more')], source)
    plan = {'name': name}
    if plan_speed is not None:
        plan['airspeed_kt'] = plan_speed
    plan['origin'] = {'lat_deg': h_lat, 'lon_deg': h_lon, 'alt_m': h_alt}
    if takeoff_it is None:
        plan['start'] = {'lat_deg': h_lat, 'lon_deg': h_lon, 'alt_m': waypoints[0]['alt_m']}
    plan.update(blocks)
    plan['waypoints'] = waypoints
    return plan, _unique(warnings), wp_items


def _has_position(it):
    return not (_num(it.x) == 0.0 and _num(it.y) == 0.0)


def _default_aim_m():
    """The glide path's aim point past the threshold of a landing a mission implies (the
    block's default: TCH / tan of the default glide path)."""
    from .runway import DEFAULT_GLIDE_PATH_DEG, DEFAULT_TCH_M
    return DEFAULT_TCH_M / math.tan(math.radians(DEFAULT_GLIDE_PATH_DEG))


def _heading_deg(a, b):
    """The true heading [deg, 0..360) from NE point ``a`` to ``b``, as a block gives it."""
    return round(math.degrees(math.atan2(b[1] - a[1], b[0] - a[0])) % 360.0, 3) % 360.0


def _turn_rad(heading_rad, q, p):
    """The turn at NE point ``p`` from the leg q -> p onto ``heading_rad``."""
    return wrap_pi(heading_rad - math.atan2(p[1] - q[1], p[0] - q[0]))


def _turn_room_m(turn_rad, airspeed_kt):
    """The straight a fly-by turn of ``turn_rad`` needs after its waypoint at ``airspeed_kt``
    (an estimate for any aircraft: radius at 25 deg of bank, 3 s of roll-in, 20 % margin)."""
    v = (airspeed_kt or 90.0) / KT_PER_MPS
    r = v * v / (9.80665 * math.tan(math.radians(25.0)))
    return 1.2 * (r * math.tan(min(abs(turn_rad), math.radians(170.0)) / 2.0) + 3.0 * v)


def _runway_blocks(takeoff_it, land_it, waypoints, wp_items, label_of, home, terrain, problems,
                   warnings, airspeed_kt=None):
    """The plan's takeoff: and landing: blocks of a TAKEOFF and a LAND item (docs/
    mission_files.md#takeoff-and-landing).  A mission names no runway: the takeoff runs from
    home towards the TAKEOFF item's position (or the first waypoint), the landing lands along
    the line from the waypoint before LAND to the LAND position, which is the glide path's aim
    point; lengths and widths are assumed (warned).  The final approach begins at the waypoint
    before LAND: level at its altitude to where the glide path has that height (the final
    approach fix, after the room its turn onto the final needs; a waypoint above the glide path
    is lowered onto it, warned).  ``label_of(seq)``: the label of the item of a waypoint."""
    from autoflight_common.geodesy import LocalFrame
    from .runway import DEFAULT_CG_HEIGHT_M, DEFAULT_GLIDE_PATH_DEG
    h_lat, h_lon, h_alt = home
    frame = LocalFrame(h_lat, h_lon, 0.0)

    def ne(lat, lon):
        n, e, _ = frame.to_ned(lat, lon, 0.0)
        return float(n), float(e)

    out = {}
    dims = '%g m x %g m' % (ASSUMED_RUNWAY_LENGTH_M, ASSUMED_RUNWAY_WIDTH_M)
    if takeoff_it is not None:
        lab = _label(takeoff_it)
        to_alt = _waypoint(takeoff_it, h_alt, terrain)['alt_m']
        if _has_position(takeoff_it) and math.hypot(*ne(takeoff_it.x, takeoff_it.y)) \
                >= TAKEOFF_POSITION_MIN_M:
            target, towards = ne(takeoff_it.x, takeoff_it.y), 'its position'
        elif waypoints:
            target = ne(waypoints[0]['lat_deg'], waypoints[0]['lon_deg'])
            towards = 'item %d, the first waypoint' % wp_items[0]
        else:
            target = None
            problems.append('%s: no position and no waypoint after it: the direction of the '
                            'takeoff is unknown' % lab)
        hand = to_alt - h_alt
        if not 15.0 <= hand <= 3000.0:
            problems.append('%s: the climb-out to %s m above home is outside 15..3000 m'
                            % (lab, _fmt(hand)))
        if target is not None and 15.0 <= hand <= 3000.0:
            hdg = _heading_deg((0.0, 0.0), target)
            out['takeoff'] = {'runway': {'lat_deg': h_lat, 'lon_deg': h_lon, 'elevation_m': h_alt,
                                         'heading_deg': hdg,
                                         'length_m': ASSUMED_RUNWAY_LENGTH_M,
                                         'width_m': ASSUMED_RUNWAY_WIDTH_M},
                              'handover_height_m': round(hand, 3)}
            warnings.append('%s: taken off from home on a runway the mission does not name: '
                            'heading %s deg true (towards %s), %s assumed; the climb-out to %s m '
                            'above it, then the route (a takeoff: block names the runway)'
                            % (lab, _fmt(hdg), towards, dims, _fmt(hand)))
    if land_it is not None:
        lab = _label(land_it)
        if not _has_position(land_it):
            problems.append('%s: no position (lat 0, lon 0): where to land is unknown' % lab)
            return out
        if not waypoints:
            problems.append('%s: no waypoint before it: the direction of the approach is '
                            'unknown' % lab)
            return out
        elev = _waypoint(land_it, h_alt, terrain)['alt_m']
        last = waypoints[-1]
        from_seq = wp_items[-1]
        P, L = ne(last['lat_deg'], last['lon_deg']), ne(land_it.x, land_it.y)
        tg = math.tan(math.radians(DEFAULT_GLIDE_PATH_DEG))
        aim = _default_aim_m()
        d_p = math.hypot(L[0] - P[0], L[1] - P[1]) - aim     # P -> the threshold
        hdg_rad = math.atan2(L[1] - P[1], L[0] - P[0])
        if len(waypoints) > 1:            # the turn at P onto the final needs its room
            Q = ne(waypoints[-2]['lat_deg'], waypoints[-2]['lon_deg'])
        elif takeoff_it is not None:
            Q = (0.0, 0.0)
        else:
            Q = None
        turn = 0.0 if Q is None else _turn_rad(hdg_rad, Q, P)
        room = max(MIN_FINAL_M, _turn_room_m(turn, last.get('airspeed_kt') or airspeed_kt))
        if d_p < room + MIN_FINAL_M:
            problems.append('%s: item %d, the waypoint before it, is %s m from the runway '
                            'threshold (%s m before the landing position): a final approach '
                            'after its turn of %s deg needs %s m or more'
                            % (lab, from_seq, _fmt(round(d_p, 1)), _fmt(round(aim, 1)),
                               _fmt(round(math.degrees(abs(turn)))),
                               _fmt(round(room + MIN_FINAL_M))))
            return out
        # the final: level at P's altitude from P, down the glide path from where it has P's
        # height (the final approach fix), after the room P's turn onto the final needs
        d_faf = (last['alt_m'] - elev - DEFAULT_CG_HEIGHT_M) / tg - aim
        if d_faf < MIN_FINAL_M:
            problems.append('%s: %s m above the landing runway, it meets the %g deg glide path %s '
                            'm before the threshold: too low for a final approach (%g m or more)'
                            % (label_of(from_seq), _fmt(round(last['alt_m'] - elev, 1)),
                               DEFAULT_GLIDE_PATH_DEG, _fmt(round(max(d_faf, 0.0), 1)),
                               MIN_FINAL_M))
            return out
        if d_faf > d_p - room:              # above the glide path: joined after P's turn
            lowered = d_faf > d_p - room + 0.5     # (within 0.5 m: on it, an export's rounding)
            d_faf = d_p - room
            if lowered:
                alt = round(elev + DEFAULT_CG_HEIGHT_M + (aim + d_faf) * tg, 1)
                warnings.append('%s: altitude %s m MSL lowered to %s m: above the %g deg glide '
                                'path at its distance, it joins it %s m after it (the final '
                                'approach fix of the landing, item %d)'
                                % (label_of(from_seq), _fmt(last['alt_m']), _fmt(alt),
                                   DEFAULT_GLIDE_PATH_DEG, _fmt(round(room)), land_it.seq))
                last['alt_m'] = alt
        hdg = _heading_deg(P, L)
        tn, te = L[0] - aim * math.cos(hdg_rad), L[1] - aim * math.sin(hdg_rad)
        t_lat, t_lon = frame.horizontal_to_geodetic(tn, te, 0.0)
        out['landing'] = {'runway': {'lat_deg': round(t_lat, 9), 'lon_deg': round(t_lon, 9),
                                     'elevation_m': elev, 'heading_deg': hdg,
                                     'length_m': ASSUMED_RUNWAY_LENGTH_M,
                                     'width_m': ASSUMED_RUNWAY_WIDTH_M},
                          'final_approach_fix_m': round(d_faf, 1)}
        warnings.append('%s: landed to a full stop on a runway the mission does not name: '
                        'heading %s deg true (from item %d), its threshold %s m before the '
                        'landing position (the glide path\'s aim point), %s assumed (a landing: '
                        'block names the runway); the final approach fix %s m before the '
                        'threshold' % (lab, _fmt(hdg), from_seq, _fmt(round(aim, 1)), dims,
                                       _fmt(round(d_faf, 1))))
    return out


def _unique(seq):
    out = []
    for s in seq:
        if s not in out:
            out.append(s)
    return out


def _remaining_nav(items, order, pos):
    k = order.index(pos)
    return any(items[p].command in _NAV_POSITION + (RETURN_TO_LAUNCH,) for p in order[k + 1:])


def _check_item(it, by_seq, airborne, tags=None):
    """The problems of one item (before unrolling); ``tags``: {JUMP_TAG tag: seq}."""
    out = []
    lab = _label(it)
    cmd = it.command
    if cmd in _NAV_POSITION or (cmd in _TAKEOFF_LAND and not airborne):
        if it.frame not in _FRAMES_MSL + _FRAMES_REL + _FRAMES_TERRAIN:
            out.append('%s: frame %s is not supported (GLOBAL, GLOBAL_RELATIVE_ALT, '
                       'GLOBAL_TERRAIN_ALT and their _INT variants)' % (lab, frame_name(it.frame)))
        lat, lon, z = _num(it.x), _num(it.y), _num(it.z)
        # NaN (QGC: null) in a position item's latitude, longitude or altitude is MAVLink's
        # "current value": the translation takes the position or altitude before the item
        current = cmd in _NAV_POSITION
        if not (math.isfinite(lat) and -90.0 <= lat <= 90.0) and not (current and math.isnan(lat)):
            out.append('%s: latitude %s outside -90..90 deg' % (lab, it.x))
        if not (math.isfinite(lon) and -180.0 <= lon <= 180.0) and not (current and math.isnan(lon)):
            out.append('%s: longitude %s outside -180..180 deg' % (lab, it.y))
        if current and math.isnan(lat) != math.isnan(lon):
            out.append('%s: latitude %s, longitude %s: one of them not given (NaN: the current '
                       'position needs both)' % (lab, _fmt(lat), _fmt(lon)))
        if lat == 0.0 and lon == 0.0 and cmd == NAV_WAYPOINT:
            out.append('%s: position lat 0, lon 0 (the current position: not a plan waypoint)'
                       % lab)
        if not math.isfinite(z) and not (current and math.isnan(z)):
            out.append('%s: altitude %s is not a number' % (lab, it.z))
    if cmd == LOITER_TURNS and not _num(it.param1) > 0.0:
        out.append('%s: turns (param1) must be positive, got %s' % (lab, _fmt(_num(it.param1))))
    if cmd == LOITER_TIME and not _num(it.param1) > 0.0:
        out.append('%s: time (param1) must be positive, got %s s' % (lab, _fmt(_num(it.param1))))
    if cmd == JUMP_TAG and not _is_int(_num(it.param1)):
        out.append('%s: tag (param1) must be a whole number, got %s' % (lab, _fmt(_num(it.param1))))
    if cmd in (DO_JUMP, DO_JUMP_TAG):
        tgt, rep = _num(it.param1), _num(it.param2)
        if cmd == DO_JUMP_TAG:
            if not _is_int(tgt) or int(tgt) not in (tags or {}):
                out.append('%s: no JUMP_TAG with the tag %s (param1)' % (lab, _fmt(tgt)))
        elif not _is_int(tgt) or int(tgt) not in by_seq:
            out.append('%s: target item %s (param1) does not exist' % (lab, _fmt(tgt)))
        elif int(tgt) == it.seq:
            out.append('%s: jumps to itself' % lab)
        if not _is_int(rep):
            out.append('%s: repeat count (param2) must be a whole number, got %s'
                       % (lab, _fmt(rep)))
        elif rep < 0:
            out.append('%s: repeat count %d: an endless loop cannot be flown as a plan (give a '
                       'repeat count)' % (lab, int(rep)))
    return out


def _unroll(items, by_seq, tags=None):
    """(positions in flown order, warnings, problems): the DO_JUMPs (and DO_JUMP_TAGs, to the
    first JUMP_TAG of their tag: ``tags``) executed as an autopilot does (each jump item's
    counter counts down once for the whole mission)."""
    def target(it):
        t = int(_num(it.param1))
        return tags[t] if it.command == DO_JUMP_TAG else t
    left = {k: int(_num(it.param2)) for k, it in enumerate(items)
            if it.command in (DO_JUMP, DO_JUMP_TAG)}
    done = dict.fromkeys(left, 0)
    order, pc = [], 0
    while pc < len(items):
        if len(order) > MAX_UNROLLED_ITEMS:
            return order, [], ['the DO_JUMPs unroll to more than %d items' % MAX_UNROLLED_ITEMS]
        it = items[pc]
        order.append(pc)
        if pc in left and left[pc] > 0:
            left[pc] -= 1
            done[pc] += 1
            pc = by_seq[target(it)]
            continue
        pc += 1
    warnings = []
    for k, n in done.items():
        it = items[k]
        tgt = target(it)
        if n:
            warnings.append('%s: unrolled %d time%s (jump to %sitem %d)'
                            % (_label(it), n, '' if n == 1 else 's',
                               'tag %d, ' % int(_num(it.param1)) if it.command == DO_JUMP_TAG
                               else '', tgt))
        else:
            warnings.append('%s: repeat count 0, never jumps: dropped' % _label(it))
    flown = set(order)
    for k, it in enumerate(items):
        if k not in flown:
            warnings.append('%s: skipped by a jump, never reached: dropped' % _label(it))
    return order, warnings, []


def _unused_params(it):
    names = _PARAM_NAMES.get(it.command)
    if names is None:
        return []
    used = _USED.get(it.command, ())
    out = []
    for i in range(1, 5):
        v = getattr(it, 'param%d' % i)
        if it.command == DO_CHANGE_SPEED and i == 3 and _num(v) == -1.0:
            continue                                  # throttle -1: no change
        if i not in used and _set(v):
            out.append('%s: param%d (%s) %s dropped' % (_label(it), i, names.get(i, 'unused'),
                                                        _fmt(_num(v))))
    return out


def _speed(it, warnings):
    """The airspeed [kt] a DO_CHANGE_SPEED sets, or None (warned)."""
    kind, v = _num(it.param1), _num(it.param2)
    lab = _label(it)
    if not math.isfinite(v) or v <= 0.0:
        warnings.append('%s: no speed change (param2 %s): dropped' % (lab, _fmt(v)))
        return None
    if kind == mavlink.SPEED_TYPE_GROUNDSPEED:
        warnings.append('%s: groundspeed %s m/s taken as airspeed (the plan commands '
                        'airspeed)' % (lab, _fmt(v)))
    elif kind not in (mavlink.SPEED_TYPE_AIRSPEED,):
        warnings.append('%s: speed type %s (climb/descent speed) dropped' % (lab, _fmt(kind)))
        return None
    return round(v * KT_PER_MPS, 6)


def _fill_current(wp, it, waypoints, wp_items, takeoff_it, home, terrain, warnings, problems):
    """A position item's latitude/longitude or altitude not given (NaN; QGC: null) is MAVLink's
    "current value": where the aircraft is when the item begins, i.e. the waypoint before it,
    after a takeoff its climb-out (the takeoff item's position, or home, at its altitude),
    before anything home's position; an altitude there is none of is a problem.  A loiter at
    lat = lon = 0 is ArduPilot's loiter where the aircraft is (with altitude 0: at its
    altitude too)."""
    lab = _label(it)
    if it.command in _LOITERS and _num(it.x) == 0.0 and _num(it.y) == 0.0:
        wp['lat_deg'] = wp['lon_deg'] = math.nan
        if _num(it.z) == 0.0:
            wp['alt_m'] = math.nan
    if waypoints:
        lat, lon, alt = (waypoints[-1][k] for k in ('lat_deg', 'lon_deg', 'alt_m'))
        where = 'item %d' % wp_items[-1]
    elif takeoff_it is not None:
        to = _waypoint(takeoff_it, home[2], terrain)
        lat, lon, alt = to['lat_deg'], to['lon_deg'], to['alt_m']
        if math.isnan(lat) or not _has_position(takeoff_it):
            lat, lon = home[0], home[1]
        where = 'the takeoff (item %d)' % takeoff_it.seq
    else:
        lat, lon, alt = home[0], home[1], math.nan
        where = 'home'
    if math.isnan(wp['lat_deg']):
        wp['lat_deg'], wp['lon_deg'] = lat, lon
        warnings.append('%s: position not given: the current one, that of %s' % (lab, where))
    if math.isnan(wp['alt_m']):
        if math.isnan(alt):
            problems.append('%s: altitude not given (the current one) and no altitude before it '
                            'to hold: give its altitude' % lab)
            wp['alt_m'] = 0.0
        else:
            wp['alt_m'] = alt
            warnings.append('%s: altitude not given: the current one, that of %s, %s m MSL'
                            % (lab, where, _fmt(alt)))


def _merge_loiter(waypoints, wp_items, wp, it, warnings, problems):
    """A loiter ``wp`` (item ``it``) about the position of the waypoint before it, the last of
    ``waypoints`` (the plan holds one waypoint per position): a fly-by there becomes the loiter
    (its airspeed kept); a loiter there flies on, its turns or time added (an endless one: the
    loiter goes on endlessly), at the later altitude, on the earlier circle (warned). Returns
    False where that cannot be (a problem added: turns after a time or the reverse)."""
    prev = waypoints[-1]
    lab, seq = _label(it), wp_items[-1]
    if prev['type'] == 'fly_by':
        warnings.append('%s: at the position of the waypoint before it (item %d): that waypoint '
                        'is flown as this loiter' % (lab, seq))
        if 'airspeed_kt' in prev:
            wp['airspeed_kt'] = prev['airspeed_kt']
        waypoints[-1], wp_items[-1] = wp, it.seq
        return True
    geo = ''
    if any(prev.get(k) != wp.get(k) for k in ('radius_m', 'direction')):
        def circle(w):
            return ('radius %s m %s' % (_fmt(w['radius_m']), w.get('direction', 'right'))
                    if 'radius_m' in w else 'the automatic radius')
        geo = ', its %s dropped (the loiter before it: %s)' % (circle(wp), circle(prev))
    endless = not any(k in wp for k in ('turns', 'duration_s'))
    if endless:
        prev.pop('turns', None)
        prev.pop('duration_s', None)
        how = 'flown on endlessly'
    elif 'turns' in wp and 'turns' in prev:
        prev['turns'] = prev['turns'] + wp['turns']
        how = '%g turns in all' % prev['turns']
    elif 'duration_s' in wp and 'duration_s' in prev:
        prev['duration_s'] = prev['duration_s'] + wp['duration_s']
        how = '%g s in all' % prev['duration_s']
    elif not any(k in prev for k in ('turns', 'duration_s')):
        how = 'the loiter before it is endless'
    else:
        problems.append('%s: a loiter of %s about the centre of the loiter of %s before it (item '
                        '%d): the plan cannot add them (give both in turns or both in time)'
                        % (lab, 'turns' if 'turns' in wp else 'time',
                           'turns' if 'turns' in prev else 'time', seq))
        return False
    alt = ''
    if wp['alt_m'] != prev['alt_m']:
        alt = ' at its altitude %s m MSL (that of item %d, %s m, dropped)' % (
            _fmt(wp['alt_m']), seq, _fmt(prev['alt_m']))
        prev['alt_m'] = wp['alt_m']
    warnings.append('%s: about the centre of the loiter before it (item %d): merged into it, '
                    '%s%s%s' % (lab, seq, how, alt, geo))
    return True


def _waypoint(it, h_alt, terrain):
    lat, lon, z = float(it.x), float(it.y), float(it.z)
    if it.frame in _FRAMES_REL:
        alt = z + h_alt
    elif it.frame in _FRAMES_TERRAIN:
        alt = z + terrain
    else:
        alt = z
    wp = {'lat_deg': lat, 'lon_deg': lon, 'alt_m': alt}
    cmd = it.command
    if cmd == NAV_WAYPOINT:
        wp['type'] = 'fly_by'
        return wp
    wp['type'] = 'loiter'
    r = _num(it.param2 if cmd == LOITER_TO_ALT else it.param3)
    if math.isfinite(r) and r != 0.0:
        wp['radius_m'] = abs(r)
        wp['direction'] = 'right' if r > 0 else 'left'
    if cmd == LOITER_TURNS:
        wp['turns'] = float(it.param1)
    elif cmd == LOITER_TIME:
        wp['duration_s'] = float(it.param1)
    return wp


# ----------------------------------------------------------------------------- plan -> items

def _import_start(plan):
    """The start is the one an imported mission gets (over the origin at the first
    waypoint's altitude, heading to it)."""
    st, w0 = plan.start, plan.waypoints[0]
    if math.hypot(st['north_m'], st['east_m']) > 0.01 or abs(st['alt_m'] - w0.alt_m) > 1e-6:
        return False
    if math.hypot(w0.north_m, w0.east_m) < 1.0:
        w0, w1 = w0, plan.waypoints[1]
        chi = math.atan2(w1.east_m - w0.east_m, w1.north_m - w0.north_m)
    else:
        chi = math.atan2(w0.east_m, w0.north_m)
    return abs(math.remainder(st['heading_rad'] - chi, 2.0 * math.pi)) < 1e-6


def plan_to_items(plan, *, warnings=None):
    """(Home, [MissionItem]) of a plan mapping (the YAML format) or a FlightPlan.

    Home is the plan's origin (required); the items are numbered from seq 1 (seq 0 is home in
    WPL files and ArduPilot's mission protocol): a DO_CHANGE_SPEED with the plan's airspeed,
    then per waypoint (a DO_CHANGE_SPEED before it where it has ``airspeed_kt``) a NAV_WAYPOINT
    or a loiter (LOITER_TURNS / LOITER_TIME, radius signed by direction), all in MAV_FRAME_GLOBAL
    (MSL).  What MAVLink cannot hold (start, events, fly_over, fly-by radius_m) is appended to
    ``warnings`` (a list) when given.  Raises MissionError (PlanError for a bad mapping)."""
    from .plan import FlightPlan, parse_plan
    warn = warnings if warnings is not None else []
    if not isinstance(plan, FlightPlan):
        plan = parse_plan(plan, source='<plan>', airspeed_limits_kt=(1.0, 1000.0),
                          max_climb_gradient=1.0e9)
    if plan.origin is None:
        raise MissionError(['the plan has no origin: a mission needs home (origin: {lat_deg, '
                            'lon_deg, alt_m})'], plan.source)
    home = Home(float(plan.origin.lat_deg), float(plan.origin.lon_deg), float(plan.origin.alt_m))
    frame = plan.ned_frame
    to, ld = plan.takeoff, plan.landing
    if to is not None:                 # the takeoff starts at home (the import's convention)
        lat, lon, _ = to.runway.to_geodetic(to.start_along_m, 0.0, 0.0, frame)
        if math.hypot(*frame.to_ned(lat, lon, 0.0)[:2]) > 1.0:
            warn.append('origin: exported as home at the takeoff runway\'s start (%s, %s; the '
                        'plan\'s origin is not held by a mission)' % (_fmt(lat), _fmt(lon)))
        home = Home(float(lat), float(lon), float(to.runway.elevation_m))
    if plan.start is not None and not _import_start(plan):
        warn.append('start: not held by a mission (an imported mission starts over home at '
                    'the first waypoint\'s altitude)')
    if plan.events:
        warn.append('events: %d operator event%s not held by a mission: dropped'
                    % (len(plan.events), '' if len(plan.events) == 1 else 's'))
    items = []

    def add(command, **kw):
        kw.setdefault('frame', mavlink.MAV_FRAME_MISSION)
        items.append(MissionItem(seq=len(items) + 1, command=command, **kw))

    wps = plan.waypoints[:len(plan.waypoints) - (plan.approach_waypoints if ld is not None
                                                  else 0)]
    first = wps[0].airspeed_kt if wps and wps[0].airspeed_kt is not None else plan.airspeed_kt
    add(DO_CHANGE_SPEED, param1=float(mavlink.SPEED_TYPE_AIRSPEED),
        param2=float(first) / KT_PER_MPS, param3=-1.0)
    if to is not None:
        lat, lon, _ = to.runway.to_geodetic(to.start_along_m + 1000.0, 0.0, 0.0, frame)
        add(TAKEOFF, frame=mavlink.MAV_FRAME_GLOBAL, x=lat, y=lon,
            z=float(to.runway.elevation_m + to.handover_height_m))
        warn.append('takeoff: exported as NAV_TAKEOFF from home towards the runway heading; the '
                    'runway\'s length and width, the flaps and the speeds are not held by a '
                    'mission (imported back: %g m x %g m, the defaults)'
                    % (ASSUMED_RUNWAY_LENGTH_M, ASSUMED_RUNWAY_WIDTH_M))
    for k, w in enumerate(wps):
        if k > 0 and w.airspeed_kt is not None:
            add(DO_CHANGE_SPEED, param1=float(mavlink.SPEED_TYPE_AIRSPEED),
                param2=float(w.airspeed_kt) / KT_PER_MPS, param3=-1.0)
        if w.lat_deg is not None:
            lat, lon = float(w.lat_deg), float(w.lon_deg)
        else:
            lat, lon = frame.horizontal_to_geodetic(w.north_m, w.east_m)
        pos = dict(frame=mavlink.MAV_FRAME_GLOBAL, x=lat, y=lon, z=float(w.alt_m))
        if w.type == 'loiter':
            r = float(w.radius_m or 0.0) * (-1.0 if w.direction == 'left' else 1.0)
            if not w.radius_m and w.direction == 'left':
                r = 0.0
                warn.append('waypoints[%d]: a left loiter with the automatic radius: MAVLink\'s '
                            'radius 0 has no direction (imported back as right)' % k)
            if w.duration_s is not None:
                add(LOITER_TIME, param1=float(w.duration_s), param3=r, **pos)
            else:
                add(LOITER_TURNS, param1=float(w.turns), param3=r, **pos)
            continue
        if w.type == 'fly_over':
            warn.append('waypoints[%d]: fly_over exported as NAV_WAYPOINT (MAVLink has no '
                        'fly-over)' % k)
        if w.radius_m is not None:
            warn.append('waypoints[%d]: radius_m %s not held by NAV_WAYPOINT: dropped'
                        % (k, _fmt(w.radius_m)))
        add(NAV_WAYPOINT, **pos)
    if ld is not None:
        _export_landing(plan, ld, wps, float(first), add, warn)
    return home, items


def _export_landing(plan, ld, wps, airspeed_kt, add, warn):
    """A landing: block as the waypoint its import turns onto the final at (on the extended
    centre line, the room of that turn before the FAF, at the FAF's height) and NAV_LAND at the
    glide path's aim point: imported back, the same runway heading, elevation and FAF."""
    from .runway import DEFAULT_CG_HEIGHT_M, DEFAULT_GLIDE_PATH_DEG
    frame, r = plan.ned_frame, ld.runway
    tg = math.tan(math.radians(ld.glide_path_deg))
    faf_h = DEFAULT_CG_HEIGHT_M + (ld.aim_point_m + ld.final_approach_fix_m) * tg
    room = MIN_FINAL_M
    for _ in range(4):                 # the turn at the waypoint, which the room places
        n0, e0, _ = r.to_ned(-(ld.final_approach_fix_m + room), 0.0, faf_h)
        turn = 0.0 if not wps else _turn_rad(r.heading_rad, (wps[-1].north_m, wps[-1].east_m),
                                              (n0, e0))
        room = max(MIN_FINAL_M, _turn_room_m(turn, airspeed_kt))
    lat, lon, alt = r.to_geodetic(-(ld.final_approach_fix_m + room), 0.0, faf_h, frame)
    add(NAV_WAYPOINT, frame=mavlink.MAV_FRAME_GLOBAL, x=lat, y=lon, z=float(alt))
    lat, lon, _ = r.to_geodetic(ld.aim_point_m, 0.0, 0.0, frame)
    add(LAND, frame=mavlink.MAV_FRAME_GLOBAL, x=lat, y=lon, z=float(r.elevation_m))
    lost = []
    if abs(ld.glide_path_deg - DEFAULT_GLIDE_PATH_DEG) > 1e-9:
        lost.append('the glide path angle %s deg (imported back: %g)'
                    % (_fmt(ld.glide_path_deg), DEFAULT_GLIDE_PATH_DEG))
    aim0 = _default_aim_m()
    if abs(ld.aim_point_m - aim0) > 0.05:
        lost.append('the aim point %s m past the threshold (imported back: %s m)'
                    % (_fmt(ld.aim_point_m), _fmt(round(aim0, 1))))
    warn.append('landing: exported as a waypoint on the extended centre line %s m before its '
                'final approach fix and NAV_LAND at the glide path\'s aim point; the runway\'s '
                'length and width, the flare, the speeds and the flaps%s are not held by a mission '
                '(imported back: %g m x %g m, the defaults)'
                % (_fmt(round(room)), ''.join(', ' + x for x in lost), ASSUMED_RUNWAY_LENGTH_M,
                   ASSUMED_RUNWAY_WIDTH_M))
