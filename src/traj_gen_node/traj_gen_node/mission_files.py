"""Mission files (ROS-free): QGroundControl ``.plan`` (JSON) and ``QGC WPL 110`` (the text
format of QGC, Mission Planner and ArduPilot), read and written, and flight plans loaded
from any of them.

    kind = detect(text)                       # 'plan' | 'wpl' | None (by content, any extension)
    m = read_mission(path)                    # Mission(home, items, name, source, warnings)
    plan, warnings = load_flight_plan(path)   # a FlightPlan from a YAML plan or a mission file
    text = write_qgc_plan(home, items)        # export
    text = write_wpl(home, items)

A file is recognised by its content: a first non-blank line ``QGC WPL 110``, or JSON (``//``
comments allowed, as QGC's own files have them) with ``"fileType": "Plan"``; anything else
is a flight-plan YAML (docs/flight_plans.md).  A bad mission file raises
:class:`~.mission.MissionError` with every problem at once (line or item numbers).
"""
import json
import math
import re
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from .mission import (DO_CHANGE_SPEED, Home, MissionError, MissionItem, mavlink, plan_to_items,
                      translate)

__all__ = ['detect', 'read_mission', 'parse_mission', 'parse_qgc_plan', 'parse_wpl', 'Mission',
           'strip_json_comments', 'write_qgc_plan', 'write_wpl', 'load_flight_plan',
           'mission_to_plan', 'plan_yaml', 'export_plan', 'WPL_HEADER', 'mission_problems',
           'name_items']

WPL_HEADER = 'QGC WPL 110'
_WPL_FIELDS = ('seq', 'current', 'frame', 'command', 'param1', 'param2', 'param3', 'param4',
               'x', 'y', 'z', 'autocontinue')


@dataclass
class Mission:
    """A mission file read: home, its items (seq 0 = home is not among them), the warnings of
    reading (fields ignored)."""
    home: Home
    items: list
    name: str
    source: str
    kind: str                        # 'plan' | 'wpl'
    warnings: list = field(default_factory=list)


def _read_text(path):
    source = str(path)
    try:
        with open(path, 'r', encoding='utf-8') as f:
            return f.read()
    except FileNotFoundError:
        raise MissionError(['file not found: %s' % source], source) from None
    except IsADirectoryError:
        raise MissionError(['is a directory, not a mission file: %s' % source], source) from None
    except UnicodeDecodeError as e:
        raise MissionError(['not UTF-8 text (byte %d)' % e.start], source) from None
    except (OSError, TypeError, ValueError) as e:
        raise MissionError(['cannot read file: %s' % e], source) from None


def strip_json_comments(text):
    """The text with ``//`` comments (to the end of the line) outside JSON strings removed."""
    out = []
    i, n = 0, len(text)
    in_str = False
    while i < n:
        c = text[i]
        if in_str:
            out.append(c)
            if c == '\\' and i + 1 < n:
                out.append(text[i + 1])
                i += 2
                continue
            if c == '"':
                in_str = False
            i += 1
            continue
        if c == '"':
            in_str = True
        elif c == '/' and i + 1 < n and text[i + 1] == '/':
            j = text.find('\n', i)
            i = n if j < 0 else j
            continue
        out.append(c)
        i += 1
    return ''.join(out)


def detect(text):
    """'wpl', 'plan' (QGC JSON with fileType Plan) or None (a YAML flight plan)."""
    if not isinstance(text, str):
        return None
    for line in text.splitlines():
        if line.strip():
            if line.strip().split() == WPL_HEADER.split():
                return 'wpl'
            break
    stripped = text.lstrip()
    if stripped.startswith('{') or stripped.startswith('//'):
        try:
            obj = json.loads(strip_json_comments(text))
        except ValueError:
            # JSON that names itself a plan but is broken is still a .plan (its errors are
            # reported as such); other broken JSON is left to the YAML reader
            return 'plan' if '"fileType"' in text and '"Plan"' in text else None
        if isinstance(obj, dict) and obj.get('fileType') == 'Plan':
            return 'plan'
    return None


def read_mission(path):
    """The Mission of a file (``.plan`` or WPL, by content). Raises MissionError."""
    text = _read_text(path)
    return parse_mission(text, str(path))


def parse_mission(text, source='<mission>'):
    kind = detect(text)
    if kind == 'wpl':
        return parse_wpl(text, source)
    if kind == 'plan':
        return parse_qgc_plan(text, source)
    raise MissionError(['not a mission file: neither a first line %r nor QGC JSON with '
                        '"fileType": "Plan"' % WPL_HEADER], source)


def _stem(source):
    stem = Path(source).stem
    return stem if stem and not source.startswith('<') else 'mission'


# ----------------------------------------------------------------------------- QGC .plan

def _number(v, what, problems, required=True):
    if v is None:
        if required:
            problems.append('%s: missing' % what)
        return math.nan
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        problems.append('%s: must be a number, got %r' % (what, v))
        return math.nan
    return float(v)


#: QGC's item field ``AltitudeMode``: "calculated above terrain" (QGC computes the MSL altitude
#: from its terrain data into params[6], frame GLOBAL, and keeps ``Altitude`` above the terrain
#: and the terrain's MSL altitude + it in ``AMSLAltAboveTerrain``; null where it had no data)
QGC_ALT_CALC_ABOVE_TERRAIN = 3


def _calc_above_terrain(it, where, seq, frame, warnings):
    """(frame, altitude) of a QGC item above terrain whose MSL altitude QGC did not compute
    (params[6] null): AMSLAltAboveTerrain where QGC has it, else its ``Altitude`` above the
    terrain (frame GLOBAL_TERRAIN_ALT: the translation's flat terrain); as it is if neither."""
    amsl, above = it.get('AMSLAltAboveTerrain'), it.get('Altitude')

    def num(v):
        return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
    if num(amsl):
        warnings.append('%s (seq %d): altitude from AMSLAltAboveTerrain, %s m MSL (params[6] '
                        'null)' % (where, seq, amsl))
        return float(mavlink.MAV_FRAME_GLOBAL), float(amsl)
    if num(above):
        warnings.append('%s (seq %d): its altitude above terrain (QGC AltitudeMode 3) was not '
                        'computed in the file (params[6] and AMSLAltAboveTerrain null): %s m above '
                        'the terrain taken' % (where, seq, above))
        return float(mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT), float(above)
    return frame, math.nan


def parse_qgc_plan(text, source='<mission>'):
    """A QGroundControl ``.plan`` (JSON; ``//`` comments allowed). Raises MissionError."""
    try:
        obj = json.loads(strip_json_comments(text))
    except json.JSONDecodeError as e:
        raise MissionError(['invalid JSON at line %d, column %d: %s' % (e.lineno, e.colno, e.msg)],
                           source) from None
    except (ValueError, RecursionError) as e:
        raise MissionError(['invalid JSON: %s' % e], source) from None
    problems, warnings = [], []
    if not isinstance(obj, dict) or obj.get('fileType') != 'Plan':
        raise MissionError(['not a QGC plan: the top level must be an object with '
                            '"fileType": "Plan"'], source)
    mission = obj.get('mission')
    if not isinstance(mission, dict):
        raise MissionError(['mission: missing or not an object'], source)
    hp = mission.get('plannedHomePosition')
    if not (isinstance(hp, list) and len(hp) >= 3):
        problems.append('mission.plannedHomePosition: must be [lat, lon, alt], got %r' % (hp,))
        home = Home(math.nan, math.nan, math.nan)
    else:
        home = Home(*(_number(v, 'mission.plannedHomePosition[%d]' % k, problems)
                      for k, v in enumerate(hp[:3])))
    # cruiseSpeed / hoverSpeed are QGC's speeds for its time estimates, not commands (the
    # plan flies airspeed_kt and the DO_CHANGE_SPEEDs): not read (docs/flight_plans.md)
    for key in ('geoFence', 'rallyPoints'):
        sec = obj.get(key)
        if isinstance(sec, dict) and any(sec.get(k) for k in ('polygons', 'circles', 'points')):
            warnings.append('%s: ignored (the flight plan has no %s)'
                            % (key, 'geofence' if key == 'geoFence' else 'rally points'))
    raw = mission.get('items')
    if not isinstance(raw, list):
        problems.append('mission.items: missing or not a list')
        raw = []
    items = []
    for k, it in enumerate(raw):
        where = 'mission.items[%d]' % k
        if not isinstance(it, dict):
            problems.append('%s: must be an object, got %r' % (where, it))
            continue
        typ = it.get('type')
        if typ == 'ComplexItem':
            problems.append('%s: ComplexItem %r (a survey / corridor pattern) cannot be flown as a '
                            'plan: convert it to waypoints in QGC' % (where, it.get('complexItemType')))
            continue
        if typ != 'SimpleItem':
            problems.append('%s: unknown item type %r (SimpleItem or ComplexItem)' % (where, typ))
            continue
        n0 = len(problems)
        cmd = _number(it.get('command'), where + '.command', problems)
        frame = _number(it.get('frame'), where + '.frame', problems)
        params = it.get('params')
        if not (isinstance(params, list) and len(params) == 7):
            problems.append('%s.params: must be a list of 7 numbers (null allowed), got %r'
                            % (where, params))
            params = [None] * 7
        p = [_number(v, '%s.params[%d]' % (where, j), problems, required=False)
             for j, v in enumerate(params)]
        seq = it.get('doJumpId', k + 1)
        if isinstance(seq, bool) or not isinstance(seq, int):
            problems.append('%s.doJumpId: must be a whole number, got %r' % (where, seq))
            seq = k + 1
        ac = it.get('autoContinue', True)
        if len(problems) > n0:
            continue
        if not float(cmd).is_integer() or not float(frame).is_integer():
            problems.append('%s: command and frame must be whole numbers' % where)
            continue
        if ac is False:
            warnings.append('%s (seq %d): autoContinue false ignored (the plan flies on)'
                            % (where, seq))
        if math.isnan(p[6]) and it.get('AltitudeMode') == QGC_ALT_CALC_ABOVE_TERRAIN:
            frame, p[6] = _calc_above_terrain(it, where, seq, frame, warnings)
        items.append(MissionItem(seq=int(seq), frame=int(frame), command=int(cmd),
                                 param1=p[0], param2=p[1], param3=p[2], param4=p[3],
                                 x=p[4], y=p[5], z=p[6], autocontinue=0 if ac is False else 1))
    if problems:
        raise MissionError(problems, source)
    return Mission(home, items, _stem(source), source, 'plan', warnings)


def write_qgc_plan(home, items, cruise_speed_mps=None):
    """A QGroundControl ``.plan`` (JSON text) of home and the items."""
    out_items = []
    for it in items:
        params = [it.param1, it.param2, it.param3, it.param4, it.x, it.y, it.z]
        out_items.append({
            'AMSLAltAboveTerrain': None, 'Altitude': it.z, 'AltitudeMode': 1,
            'autoContinue': bool(it.autocontinue), 'command': int(it.command),
            'doJumpId': int(it.seq), 'frame': int(it.frame),
            'params': [None if not math.isfinite(v) else float(v) for v in params],
            'type': 'SimpleItem'})
    if cruise_speed_mps is None:                 # QGC's time estimates: the first speed set
        cruise_speed_mps = next((float(it.param2) for it in items
                                 if it.command == DO_CHANGE_SPEED and it.param2 > 0), 15.0)
    mission = {'cruiseSpeed': cruise_speed_mps,
               'firmwareType': 3, 'hoverSpeed': 5, 'items': out_items,
               'plannedHomePosition': [float(home.lat_deg), float(home.lon_deg),
                                       float(home.alt_m)],
               'vehicleType': 1, 'version': 2}
    doc = {'fileType': 'Plan', 'geoFence': {'circles': [], 'polygons': [], 'version': 2},
           'groundStation': 'autoflight', 'mission': mission,
           'rallyPoints': {'points': [], 'version': 2}, 'version': 1}
    return json.dumps(doc, indent=4) + '\n'


# ----------------------------------------------------------------------------- QGC WPL 110

def parse_wpl(text, source='<mission>'):
    """A ``QGC WPL 110`` file (tab or space separated; item 0 is home). Raises MissionError."""
    lines = text.splitlines()
    problems, warnings = [], []
    rows = []
    header_seen = False
    n_item = 0
    seq_problems = []
    for ln, line in enumerate(lines, start=1):
        s = line.strip()
        if not s:
            continue
        if not header_seen:
            if s.split() != WPL_HEADER.split():
                raise MissionError(['line %d: the first line must be %r' % (ln, WPL_HEADER)],
                                   source)
            header_seen = True
            continue
        if s.startswith('#'):
            continue            # a comment line (pymavlink's mavwp, MAVProxy and ArduPilot's own)
        f = s.split()
        n_item += 1
        try:
            seq = float(f[0])
        except ValueError:
            seq = None
        if seq is not None and seq != n_item - 1:
            seq_problems.append('line %d: seq %s, expected %d (items numbered from 0, home)'
                                % (ln, f[0], n_item - 1))
        if len(f) != len(_WPL_FIELDS):
            problems.append('line %d: %d fields, expected %d (%s)'
                            % (ln, len(f), len(_WPL_FIELDS), ' '.join(_WPL_FIELDS)))
            continue
        vals = []
        bad = []
        for name, v in zip(_WPL_FIELDS, f):
            try:
                x = float(v)
            except ValueError:
                bad.append('%s %r is not a number' % (name, v))
                x = math.nan
            vals.append(x)
        for name, x in zip(('seq', 'current', 'frame', 'command', 'autocontinue'),
                           (vals[0], vals[1], vals[2], vals[3], vals[11])):
            if math.isfinite(x) and not x.is_integer():
                bad.append('%s %s is not a whole number' % (name, x))
            elif not math.isfinite(x) and not any(b.startswith(name + ' ') for b in bad):
                bad.append('%s is not a number' % name)
        if bad:
            problems.append('line %d: %s' % (ln, '; '.join(bad)))
            continue
        rows.append((ln, vals))
    if not header_seen:
        raise MissionError(['empty file'], source)
    problems = sorted(problems + seq_problems, key=lambda p: int(p.split(':')[0].split()[1]))
    if not rows and not problems:
        problems.append('no items (item 0, home, is required)')
    if problems:
        raise MissionError(problems, source)
    h = rows[0][1]
    home = Home(h[8], h[9], h[10])
    for ln, v in rows[1:]:
        if int(v[11]) == 0:
            warnings.append('line %d (seq %d): autocontinue 0 ignored (the plan flies on)'
                            % (ln, int(v[0])))
    items = [MissionItem(seq=int(v[0]), frame=int(v[2]), command=int(v[3]), param1=v[4],
                         param2=v[5], param3=v[6], param4=v[7], x=v[8], y=v[9], z=v[10],
                         current=int(v[1]), autocontinue=int(v[11])) for _, v in rows[1:]]
    return Mission(home, items, _stem(source), source, 'wpl', warnings)


def _g(x):
    return repr(float(x)) if math.isfinite(x) else 'nan'


def write_wpl(home, items):
    """``QGC WPL 110`` text (tab separated) of home (item 0, frame GLOBAL) and the items."""
    rows = [[0, 1, 0, 16, 0.0, 0.0, 0.0, 0.0, home.lat_deg, home.lon_deg, home.alt_m, 1]]
    for it in items:
        rows.append([it.seq, it.current, it.frame, it.command, it.param1, it.param2, it.param3,
                     it.param4, it.x, it.y, it.z, it.autocontinue])
    out = [WPL_HEADER]
    for r in rows:
        out.append('\t'.join([str(int(v)) for v in r[:4]] + [_g(v) for v in r[4:11]]
                             + [str(int(r[11]))]))
    return '\n'.join(out) + '\n'


# ----------------------------------------------------------------------------- plans

def mission_to_plan(mission, airborne=False, terrain_alt_m=None, airspeed_kt=None):
    """(plan mapping, warnings) of a Mission (the reading's and the translation's warnings)."""
    plan, warnings, _ = _translate(mission, airborne, terrain_alt_m, airspeed_kt)
    return plan, warnings


def _translate(mission, airborne, terrain_alt_m, airspeed_kt=None):
    plan, warnings, seqs = translate(mission.items, mission.home, name=mission.name,
                                     source=mission.source, airborne=airborne,
                                     airspeed_kt=airspeed_kt, terrain_alt_m=terrain_alt_m)
    return plan, list(mission.warnings) + warnings, seqs


def load_flight_plan(path, airspeed_limits_kt=None, max_climb_gradient=None, airborne=False,
                     terrain_alt_m=None, max_descent_gradient=None, warnings=None,
                     aircraft=None, seqs=None):
    """(FlightPlan, warnings) of a flight-plan YAML or a mission file (by content).

    A mission file is translated (``mission.items_to_plan``) and validated as a plan; its
    warnings list everything dropped or adapted (a YAML plan has none).  The gradients and
    ``warnings`` (a list: gradient problems become warnings in it, ``--adapt``) are
    ``plan.parse_plan``'s.  Raises PlanError or MissionError (both ValueError) naming every
    problem of a mission file.  ``seqs`` (a list): filled, for a mission file, with the item
    each plan waypoint comes from (:func:`mission_problems` names them in later checks)."""
    from .plan import (DEFAULT_AIRSPEED_LIMITS_KT, DEFAULT_MAX_CLIMB_GRADIENT, PlanError,
                       load_plan, parse_plan)
    lim = DEFAULT_AIRSPEED_LIMITS_KT if airspeed_limits_kt is None else airspeed_limits_kt
    grad = DEFAULT_MAX_CLIMB_GRADIENT if max_climb_gradient is None else max_climb_gradient
    kw = dict(max_descent_gradient=max_descent_gradient, warnings=warnings, aircraft=aircraft)
    source = str(path)
    try:
        text = _read_text(path)
    except MissionError:
        return load_plan(path, lim, grad, **kw), []     # its own message for a missing file
    if detect(text) is None:
        if text.lstrip().startswith('<'):          # YAML would say 'not a mapping'
            raise MissionError(['XML (e.g. an INAV .mission, a KML file) is not a format '
                                'autoflight reads: a QGC .plan, a QGC WPL 110 mission or a '
                                'flight-plan YAML (docs/flight_plans.md)'], source)
        return load_plan(path, lim, grad, **kw), []
    mission = parse_mission(text, source)
    obj, found, item_seqs = _translate(mission, airborne, terrain_alt_m)
    if seqs is not None:
        seqs[:] = item_seqs
    try:
        plan = parse_plan(obj, source=source, airspeed_limits_kt=lim, max_climb_gradient=grad, **kw)
    except PlanError as e:
        raise mission_problems(e, item_seqs, source) from None
    return plan, found


def mission_problems(e, seqs, source):
    """The MissionError of a PlanError of a translated mission: each problem named by the
    mission items its waypoints come from (``seqs``, :func:`load_flight_plan`)."""
    from .plan import PlanError
    counts = Counter(_item_problem(PlanError(f, p, source), seqs)    # (in order: a leg the
                     for f, p in (e.problems or [(e.field, e.problem)]))   # jumps fly again once)
    return MissionError([x if n == 1 else '%s (%d times: the jumps fly it again)' % (x, n)
                         for x, n in counts.items()], source)


def _item_problem(e, seqs):
    """A PlanError of the translated plan named by the mission items it comes from."""
    return name_items('%s: %s' % (e.field, e.problem) if e.field else e.problem, seqs)


def name_items(text, seqs):
    """``text`` (a problem or warning of a translated mission's plan) with each
    ``waypoints[k]`` named by the mission item it comes from (``seqs``: load_flight_plan)."""
    def item(m):
        k = int(m.group(1))
        if not 0 <= k < len(seqs):
            return m.group(0)
        return 'item %d%s' % (seqs[k], ' ' if m.group(2) else '')
    return re.sub(r'waypoints\[(\d+)\](\.)?', item, text)


def plan_yaml(plan, warnings=(), source=None):
    """YAML text of a plan mapping with a comment header listing the warnings."""
    head = ['# flight plan translated from %s by autoflight import' % (source or 'a mission'),
            '# (format: docs/flight_plans.md)']
    if warnings:
        head.append('# warnings (dropped or adapted):')
        head += ['#   - %s' % w for w in warnings]
    else:
        head.append('# nothing dropped or adapted')
    body = yaml.safe_dump(plan, sort_keys=False, default_flow_style=None, width=100)
    return '\n'.join(head) + '\n' + body


def export_plan(path, fmt, airspeed_limits_kt=(1.0, 1000.0)):
    """(text, warnings) of the plan at ``path`` (YAML or a mission file) as ``fmt`` ('plan':
    QGC .plan, 'wpl': QGC WPL 110). Raises PlanError / MissionError."""
    plan, warnings = load_flight_plan(path, airspeed_limits_kt, 1.0e9, airborne=True,
                                      aircraft=False)    # (blocks: their geometry only)
    warnings = list(warnings)
    home, items = plan_to_items(plan, warnings=warnings)
    if fmt == 'plan':
        return write_qgc_plan(home, items), warnings
    if fmt == 'wpl':
        return write_wpl(home, items), warnings
    raise ValueError('--format must be plan or wpl, got %r' % (fmt,))
