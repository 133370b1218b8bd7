"""Mission items <-> flight plans (traj_gen_node.mission) and the mission files
(traj_gen_node.mission_files): QGC .plan with comments and QGC WPL 110, written here in the
formats' real layout."""
import json
import math
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st
from pymavlink.dialects.v20 import common as mavlink

from traj_gen_node.generator import GeneratorConfig, TrajectoryGenerator
from traj_gen_node.mission import (ASSUMED_RUNWAY_LENGTH_M, Home, MissionError, MissionItem,
                                   items_to_plan, plan_to_items)
from traj_gen_node.mission_files import (detect, export_plan, load_flight_plan, mission_to_plan,
                                         parse_mission, parse_qgc_plan, parse_wpl,
                                         strip_json_comments, write_qgc_plan, write_wpl)
from traj_gen_node.plan import load_plan, parse_plan
from traj_gen_node.planner import leg_airspeeds_kt, min_leg_fn

PLANS = Path(__file__).resolve().parents[2] / 'autoflight_bringup' / 'plans'
HOME = Home(48.25, 11.65, 500.0)
REL, MSL, TERRAIN = (mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, mavlink.MAV_FRAME_GLOBAL,
                     mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT)
MISSION = mavlink.MAV_FRAME_MISSION

# a Mission Planner / ArduPilot mission (.txt): home, a speed change, waypoints in relative and
# terrain frames, a waypoint with a hold time, a DO_JUMP back (once), a camera trigger, a loiter
WPL = '\n'.join('\t'.join(str(v) for v in row) for row in [
    ['QGC WPL 110'],
    [0, 1, 0, 16, 0, 0, 0, 0, 48.25, 11.65, 500, 1],
    [1, 0, 3, 178, 0, 46.3, -1, 0, 0, 0, 0, 1],
    [2, 0, 3, 16, 0, 0, 0, 0, 48.27, 11.65, 500, 1],
    [3, 0, 3, 16, 5, 0, 0, 0, 48.29, 11.70, 500, 1],
    [4, 0, 3, 178, 0, 56.6, -1, 0, 0, 0, 0, 1],
    [5, 0, 10, 16, 0, 0, 0, 0, 48.25, 11.70, 450, 1],
    [6, 0, 2, 177, 2, 1, 0, 0, 0, 0, 0, 1],
    [7, 0, 3, 206, 10, 0, 0, 0, 0, 0, 0, 1],
    [8, 0, 3, 18, 2, 0, -700, 0, 48.25, 11.65, 500, 1],
]) + '\n'

# a QGroundControl .plan with // comments (one with "//" in a string), a takeoff, a loiter
# time, relative and absolute frames, a groundspeed change, a DO_JUMP twice and a servo item
QGC = '''// exported by QGroundControl
{
    "fileType": "Plan",   // the file kind
    "groundStation": "QGroundControl // http://qgroundcontrol.com",
    "version": 1,
    "geoFence": {"circles": [], "polygons": [], "version": 2},
    "rallyPoints": {"points": [], "version": 2},
    "mission": {
        "cruiseSpeed": 15,
        "firmwareType": 3,
        "hoverSpeed": 5,
        "vehicleType": 1,
        "version": 2,
        "plannedHomePosition": [48.25, 11.65, 500],
        "items": [
            {"type": "SimpleItem", "command": 22, "frame": 3, "doJumpId": 1,
             "autoContinue": true, "params": [15, 0, 0, null, 48.25, 11.66, 500]},
            {"type": "SimpleItem", "command": 16, "frame": 3, "doJumpId": 2,
             "autoContinue": true, "params": [0, 0, 0, null, 48.27, 11.66, 500]},
            // the square
            {"type": "SimpleItem", "command": 16, "frame": 0, "doJumpId": 3,
             "autoContinue": true, "params": [0, 0, 0, null, 48.30, 11.66, 1000]},
            {"type": "SimpleItem", "command": 178, "frame": 2, "doJumpId": 4,
             "autoContinue": true, "params": [1, 50, -1, 0, 0, 0, 0]},
            {"type": "SimpleItem", "command": 16, "frame": 3, "doJumpId": 5,
             "autoContinue": true, "params": [0, 0, 0, null, 48.30, 11.72, 500]},
            {"type": "SimpleItem", "command": 183, "frame": 2, "doJumpId": 6,
             "autoContinue": true, "params": [9, 1500, 0, 0, 0, 0, 0]},
            {"type": "SimpleItem", "command": 177, "frame": 2, "doJumpId": 7,
             "autoContinue": true, "params": [3, 2, 0, 0, 0, 0, 0]},
            {"type": "SimpleItem", "command": 19, "frame": 3, "doJumpId": 8,
             "autoContinue": true, "params": [120, 0, -800, 0, 48.27, 11.72, 500]}
        ]
    }
}
'''


def _wpl(rows):
    return 'QGC WPL 110\n' + '\n'.join(' '.join(str(v) for v in r) for r in rows) + '\n'


# ----------------------------------------------------------------------------- reading

def test_detect_by_content_not_extension():
    assert detect(WPL) == 'wpl'
    assert detect('\n\n  QGC WPL 110\n') == 'wpl'
    assert detect(QGC) == 'plan'
    assert detect('{"fileType": "Plan", "mission": {}}') == 'plan'
    assert detect('{"fileType": "Fence"}') is None
    assert detect('name: x\nwaypoints: []\n') is None
    assert detect((PLANS / 'triangle.yaml').read_text()) is None


def test_json_comments_are_stripped_outside_strings_only():
    text = '{"a": "x // y", // comment\n "b": "\\"//\\""}  // end'
    assert json.loads(strip_json_comments(text)) == {'a': 'x // y', 'b': '"//"'}


def test_wpl_mission_translates_with_every_drop_warned():
    m = parse_wpl(WPL, 'ardu.txt')
    assert m.home == Home(48.25, 11.65, 500.0) and len(m.items) == 8
    plan, warnings = mission_to_plan(m)
    wps = plan['waypoints']
    # 2, 3, 5, jump back to 2 once: 2, 3, 5, then the loiter 8
    assert [(w['lat_deg'], w['lon_deg']) for w in wps] == [
        (48.27, 11.65), (48.29, 11.70), (48.25, 11.70)] * 2 + [(48.25, 11.65)]
    assert [w['alt_m'] for w in wps] == [1000.0, 1000.0, 950.0] * 2 + [1000.0]  # rel + terrain
    assert plan['airspeed_kt'] == pytest.approx(90.0, abs=1e-4)      # 46.3 m/s before WP 2
    assert wps[2]['airspeed_kt'] == pytest.approx(110.02, abs=1e-2)  # 56.6 m/s from item 5 on
    assert wps[5]['airspeed_kt'] == wps[2]['airspeed_kt'] and 'airspeed_kt' not in wps[3]
    assert wps[-1] == {'lat_deg': 48.25, 'lon_deg': 11.65, 'alt_m': 1000.0, 'type': 'loiter',
                       'radius_m': 700.0, 'direction': 'left', 'turns': 2.0}
    assert plan['origin'] == {'lat_deg': 48.25, 'lon_deg': 11.65, 'alt_m': 500.0}
    assert plan['start'] == {'lat_deg': 48.25, 'lon_deg': 11.65, 'alt_m': 1000.0}
    text = '\n'.join(warnings)
    assert 'item 6 (DO_JUMP): unrolled 1 time (jump to item 2)' in warnings
    assert 'item 3 (NAV_WAYPOINT): param1 (hold time) 5 dropped' in warnings
    assert 'item 7 (DO_SET_CAM_TRIGG_DIST): dropped' in text
    assert 'item 5 (GLOBAL_TERRAIN_ALT)' in text and 'flat at 500 m MSL' in text
    assert len(warnings) == 4
    p = parse_plan(plan, 'ardu.txt')
    assert [w.type for w in p.waypoints] == ['fly_by'] * 6 + ['loiter']


def test_qgc_plan_with_comments_takeoff_jumps_and_speed():
    m = parse_qgc_plan(QGC, 'survey.plan')
    plan, warnings = mission_to_plan(m)           # the takeoff from home, towards its position
    rwy = plan['takeoff']['runway']
    assert (rwy['lat_deg'], rwy['lon_deg'], rwy['elevation_m']) == (48.25, 11.65, 500.0)
    assert rwy['heading_deg'] == pytest.approx(90.0, abs=0.01)     # 48.25, 11.66: due east
    assert rwy['length_m'] == ASSUMED_RUNWAY_LENGTH_M and 'start' not in plan
    assert plan['takeoff']['handover_height_m'] == 500.0
    assert any('item 1 (NAV_TAKEOFF): taken off from home' in w for w in warnings)
    plan, warnings = mission_to_plan(m, airborne=True)
    wps = plan['waypoints']
    # 2, 3, 5, (jump to 3) x2: 3, 5, 3, 5, then the loiter time 8
    assert [w['lat_deg'] for w in wps] == [48.27, 48.30, 48.30, 48.30, 48.30, 48.30, 48.30,
                                           48.27]
    assert [w['alt_m'] for w in wps][:3] == [1000.0, 1000.0, 1000.0]
    v = 50.0 * 3600.0 / 1852.0
    assert [w.get('airspeed_kt') for w in wps][:3] == [None, None, pytest.approx(v)]
    assert wps[-1]['duration_s'] == 120.0 and wps[-1]['direction'] == 'left'
    text = '\n'.join(warnings)
    for part in ('item 1 (NAV_TAKEOFF): dropped (--airborne', 'item 7 (DO_JUMP): unrolled 2 times',
                 'item 4 (DO_CHANGE_SPEED): groundspeed 50 m/s taken as airspeed',
                 'item 6 (DO_SET_SERVO): dropped'):
        assert part in text, part
    assert len(warnings) == 4


def test_final_and_intermediate_endless_loiters():
    items = [MissionItem(1, REL, mavlink.MAV_CMD_NAV_WAYPOINT, x=48.26, y=11.65, z=500),
             MissionItem(2, REL, mavlink.MAV_CMD_NAV_LOITER_UNLIM, param3=600, x=48.28, y=11.65,
                         z=500),
             MissionItem(3, REL, mavlink.MAV_CMD_NAV_WAYPOINT, x=48.30, y=11.65, z=500)]
    plan, w = items_to_plan(items, HOME)
    assert len(plan['waypoints']) == 2 and plan['waypoints'][1]['type'] == 'loiter'
    assert plan['waypoints'][1]['radius_m'] == 600.0
    assert any('item 2 (NAV_LOITER_UNLIM): endless loiter before the end' in x for x in w)
    assert any(x.startswith('item 3 (NAV_WAYPOINT): after the endless') for x in w)
    plan, w = items_to_plan(items[:2], HOME)
    assert w == ['item 2 (NAV_LOITER_UNLIM): the final loiter (flown on endlessly; the plan '
                 'counts as complete after 2 turns)']


def test_rtl_becomes_a_final_loiter_over_home():
    items = [MissionItem(1, MSL, mavlink.MAV_CMD_NAV_WAYPOINT, x=48.28, y=11.65, z=1200),
             MissionItem(2, MISSION, mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH)]
    plan, w = items_to_plan(items, HOME)
    assert plan['waypoints'][-1] == {'lat_deg': 48.25, 'lon_deg': 11.65, 'alt_m': 1200.0,
                                     'type': 'loiter'}
    assert 'RETURN_TO_LAUNCH' in w[0]


def test_bad_items_every_problem_at_once():
    items = [MissionItem(1, mavlink.MAV_FRAME_LOCAL_NED, mavlink.MAV_CMD_NAV_WAYPOINT, x=48.3,
                         y=11.6, z=500),
             MissionItem(2, REL, mavlink.MAV_CMD_NAV_LOITER_TURNS, param1=0, x=48.3, y=11.7,
                         z=500),
             MissionItem(3, MISSION, mavlink.MAV_CMD_DO_JUMP, param1=9, param2=1),
             MissionItem(4, MISSION, mavlink.MAV_CMD_DO_JUMP, param1=1, param2=-1),
             MissionItem(5, REL, mavlink.MAV_CMD_NAV_WAYPOINT, x=0, y=0, z=500),
             MissionItem(6, REL, mavlink.MAV_CMD_NAV_LAND, x=48.25, y=11.65)]
    with pytest.raises(MissionError) as e:
        items_to_plan(items, HOME, source='bad.plan')
    p = e.value.problems
    assert p == [
        'item 1 (NAV_WAYPOINT): frame LOCAL_NED is not supported (GLOBAL, GLOBAL_RELATIVE_ALT, '
        'GLOBAL_TERRAIN_ALT and their _INT variants)',
        'item 2 (NAV_LOITER_TURNS): turns (param1) must be positive, got 0',
        'item 3 (DO_JUMP): target item 9 (param1) does not exist',
        'item 4 (DO_JUMP): repeat count -1: an endless loop cannot be flown as a plan (give a '
        'repeat count)',
        'item 5 (NAV_WAYPOINT): position lat 0, lon 0 (the current position: not a plan '
        'waypoint)']
    assert str(e.value).startswith('bad.plan: item 1')


def test_bad_wpl_every_line_named():
    text = _wpl([[0, 1, 0, 16, 0, 0, 0, 0, 48.25, 11.65, 500, 1],
                 [1, 0, 3, 16, 0, 0, 0, 0, 48.26, 11.65],
                 [2, 0, 3, 16, 0, 0, 'x', 0, 48.27, 11.65, 500, 1],
                 [4, 0, 3, 16, 0, 0, 0, 0, 48.28, 11.65, 500, 1]])
    with pytest.raises(MissionError) as e:
        parse_wpl(text, 'bad.waypoints')
    assert e.value.problems == [
        'line 3: 10 fields, expected 12 (seq current frame command param1 param2 param3 param4 '
        'x y z autocontinue)',
        "line 4: param3 'x' is not a number",
        'line 5: seq 4, expected 3 (items numbered from 0, home)']
    with pytest.raises(MissionError, match='line 1: the first line must be'):
        parse_wpl('QGC WPL 120\n', 'x')


def test_bad_qgc_plan_every_item_named():
    doc = {'fileType': 'Plan', 'mission': {'plannedHomePosition': [48.25, 11.65], 'items': [
        {'type': 'ComplexItem', 'complexItemType': 'survey'},
        {'type': 'SimpleItem', 'command': 16, 'frame': 3, 'params': [0, 0, 0]},
        {'type': 'SimpleItem', 'command': 'x', 'frame': 3, 'params': [0] * 7}]}}
    with pytest.raises(MissionError) as e:
        parse_qgc_plan(json.dumps(doc), 'bad.plan')
    p = e.value.problems
    assert len(p) == 4
    assert p[0].startswith('mission.plannedHomePosition: must be [lat, lon, alt]')
    assert p[1].startswith("mission.items[0]: ComplexItem 'survey'")
    assert p[2].startswith('mission.items[1].params: must be a list of 7 numbers')
    assert p[3] == "mission.items[2].command: must be a number, got 'x'"
    with pytest.raises(MissionError, match='invalid JSON at line 1'):
        parse_qgc_plan('{"fileType": "Plan", ', 'x.plan')


def test_translated_plan_problems_name_the_items(tmp_path):
    f = tmp_path / 'steep.waypoints'           # 300 m up over 1.1 km: 27 % gradient
    f.write_text(_wpl([[0, 1, 0, 16, 0, 0, 0, 0, 48.25, 11.65, 500, 1],
                       [1, 0, 3, 16, 0, 0, 0, 0, 48.26, 11.65, 500, 1],
                       [2, 0, 3, 206, 10, 0, 0, 0, 0, 0, 0, 1],
                       [3, 0, 3, 16, 0, 0, 0, 0, 48.27, 11.65, 800, 1]]))
    with pytest.raises(MissionError) as e:
        load_flight_plan(f)
    assert e.value.problems == ['item 3 alt_m: leg item 1 -> item 3: climb gradient of 27.0 % '
                                '(+300 m over 1112 m) exceeds the maximum of 10 %']


# ----------------------------------------------------------------------------- export

def _norm(plan):
    """The flown content of a FlightPlan (what a mission holds)."""
    o = plan.origin
    return (plan.airspeed_kt, (o.lat_deg, o.lon_deg, o.alt_m), [
        (w.lat_deg, w.lon_deg, w.alt_m, w.type, w.radius_m, w.direction if w.type == 'loiter'
         else None, w.turns, w.duration_s, w.airspeed_kt) for w in plan.waypoints], plan.start)


def _roundtrip(plan, fmt):
    home, items = plan_to_items(plan)
    text = write_wpl(home, items) if fmt == 'wpl' else write_qgc_plan(home, items)
    obj, _ = mission_to_plan(parse_mission(text, 'x.' + fmt))
    return parse_plan(obj, 'x', airspeed_limits_kt=(1.0, 1000.0), max_climb_gradient=1e9)


@pytest.mark.parametrize('fmt', ['wpl', 'plan'])
def test_import_export_import_is_lossless_for_the_examples(fmt):
    m = parse_wpl(WPL, 'ardu.txt')
    obj, _ = mission_to_plan(m)
    p1 = parse_plan(obj, 'ardu.txt')
    p2 = _roundtrip(p1, fmt)
    assert _norm(p2)[1:] == _norm(p1)[1:]
    assert p2.airspeed_kt == pytest.approx(p1.airspeed_kt, abs=1e-6)
    assert _norm(_roundtrip(p2, fmt)) == _norm(p2)


@pytest.mark.parametrize('name', ['triangle', 'spiral'])
def test_shipped_plans_export_and_import(name, tmp_path):
    plan = load_plan(PLANS / f'{name}.yaml')
    for fmt in ('wpl', 'plan'):
        text, warnings = export_plan(PLANS / f'{name}.yaml', fmt)
        f = tmp_path / f'{name}.{fmt}.txt'
        f.write_text(text)
        back, w = load_flight_plan(f)
        assert w == [] and warnings == []
        assert back.airspeed_kt == pytest.approx(plan.airspeed_kt, abs=1e-6)
        for a, b in zip(plan.waypoints, back.waypoints, strict=True):
            assert (b.north_m, b.east_m) == pytest.approx((a.north_m, a.east_m), abs=1e-6)
            assert (b.alt_m, b.type, b.turns) == (a.alt_m, a.type, a.turns)


def test_export_warns_what_a_mission_cannot_hold():
    plan = {'origin': {'lat_deg': 48.25, 'lon_deg': 11.65, 'alt_m': 500},
            'start': {'north_m': -500, 'east_m': 0, 'alt_m': 1000},
            'waypoints': [{'north_m': 0, 'east_m': 0, 'alt_m': 1000},
                          {'north_m': 5000, 'east_m': 0, 'alt_m': 1000, 'type': 'fly_over'},
                          {'north_m': 5000, 'east_m': 5000, 'alt_m': 1000, 'radius_m': 900}],
            'events': [{'t_s': 10, 'mode': 'altitude_hold'}]}
    w = []
    home, items = plan_to_items(plan, warnings=w)
    assert home == Home(48.25, 11.65, 500.0)
    assert [it.command for it in items] == [mavlink.MAV_CMD_DO_CHANGE_SPEED] + \
        [mavlink.MAV_CMD_NAV_WAYPOINT] * 3
    assert [it.seq for it in items] == [1, 2, 3, 4]
    assert len(w) == 4 and w[0].startswith('start:') and w[1].startswith('events: 1')
    assert 'fly_over' in w[2] and 'radius_m 900' in w[3]
    with pytest.raises(MissionError, match='no origin'):
        plan_to_items({'waypoints': plan['waypoints']})


_lat = st.floats(48.0, 48.5, allow_nan=False)
_lon = st.floats(11.0, 12.0, allow_nan=False)
_wp = st.fixed_dictionaries({'lat_deg': _lat, 'lon_deg': _lon,
                             'alt_m': st.floats(500.0, 3000.0)},
                            optional={'airspeed_kt': st.floats(70.0, 170.0)})
_loiter = st.fixed_dictionaries(
    {'lat_deg': _lat, 'lon_deg': _lon, 'alt_m': st.floats(500.0, 3000.0),
     'type': st.just('loiter'), 'direction': st.sampled_from(['left', 'right'])},
    optional={'radius_m': st.floats(100.0, 3000.0)}).flatmap(
    lambda d: st.one_of(st.floats(0.1, 10.0).map(lambda t: dict(d, turns=t)),
                        st.floats(1.0, 3600.0).map(lambda t: dict(d, duration_s=t))))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(wps=st.lists(st.one_of(_wp, _loiter), min_size=2, max_size=8),
       v=st.floats(70.0, 170.0), fmt=st.sampled_from(['wpl', 'plan']))
def test_roundtrip_property(wps, v, fmt):
    """import -> export -> import is the identity on what the formats hold."""
    raw = {'airspeed_kt': v, 'origin': {'lat_deg': 48.25, 'lon_deg': 11.5, 'alt_m': 400.0},
           'waypoints': wps}
    try:
        p0 = parse_plan(raw, 'r', airspeed_limits_kt=(1.0, 1000.0), max_climb_gradient=1e9)
    except ValueError:
        return                                      # e.g. duplicate waypoints
    p1 = _roundtrip(p0, fmt)
    n0, n1 = _norm(p0), _norm(p1)
    assert n1[1] == n0[1]
    first = p0.waypoints[0].airspeed_kt
    assert p1.airspeed_kt == pytest.approx(v if first is None else first, abs=1e-5)
    for k, (a, b) in enumerate(zip(n0[2], n1[2], strict=True)):
        auto_left = a[3] == 'loiter' and a[4] is None and a[5] == 'left'
        assert a[:5] + a[6:8] == b[:5] + b[6:8]
        assert b[5] == ('right' if auto_left else a[5])
        if k == 0:
            assert b[8] is None                     # the first leg's: the plan's airspeed_kt
        else:
            assert (a[8] is None) == (b[8] is None) and b[8] == pytest.approx(a[8], abs=1e-5)
    p2 = _roundtrip(p1, 'wpl' if fmt == 'plan' else 'plan')
    assert _norm(p2) == n1


# ----------------------------------------------------------------------------- airspeed

def test_waypoint_airspeed_schedule_and_turn_radii():
    raw = {'airspeed_kt': 90, 'waypoints': [
        {'north_m': 0, 'east_m': 0, 'alt_m': 1000},
        {'north_m': 5000, 'east_m': 0, 'alt_m': 1000},
        {'north_m': 5000, 'east_m': 6000, 'alt_m': 1000, 'airspeed_kt': 140},
        {'north_m': 0, 'east_m': 6000, 'alt_m': 1000},
        {'north_m': 0, 'east_m': 12000, 'alt_m': 1000, 'airspeed_kt': 80}]}
    plan = parse_plan(raw)
    assert leg_airspeeds_kt(plan) == [90, 90, 140, 140, 80]
    base = parse_plan(dict(raw, waypoints=[{k: v for k, v in w.items() if k != 'airspeed_kt'}
                                           for w in raw['waypoints']]))
    fn, fn0 = min_leg_fn(), min_leg_fn()
    assert fn(plan, 2) > fn0(base, 2)             # the 140 kt legs need more room
    gen = TrajectoryGenerator(plan, GeneratorConfig())
    ref = TrajectoryGenerator(base, GeneratorConfig())
    V = 90 * 1852 / 3600
    seen = set()
    for g in (gen, ref):
        t, pos = 0.0, [0.0, 0.0, -1000.0]
        # fly the path's footpoint along (the generator plans ahead as it goes)
        for _ in range(2000):
            g.update(t, pos, [V, 0.0, 0.0])
            if g.next_waypoint is None or g.complete:
                break
            if g is gen:
                seen.add((g.next_waypoint.index, g.airspeed_cmd_kt))
            S = g.footpoint_S + V * 1.0
            if S > g.segments[-1].S0 + min(g.segments[-1].length, 1e5) - 1:
                break
            pos = list(g.state_at(S)['pos_ned'])
            t += 1.0
    assert {(1, 90.0), (2, 140.0), (3, 140.0), (4, 80.0)} <= seen
    r, r0 = gen.planned['turn_radii_m'], ref.planned['turn_radii_m']
    assert r[0] > r0[0] * 1.4 and r[1] > r0[1] * 1.4   # turns next to the 140 kt legs
    assert math.isclose(r0[0], r0[1])


def test_a_jump_back_to_the_same_waypoint_is_merged():
    wp = dict(frame=REL, command=mavlink.MAV_CMD_NAV_WAYPOINT, y=11.65, z=500)
    items = [MissionItem(1, x=48.26, **wp), MissionItem(2, x=48.30, **wp),
             MissionItem(3, MISSION, mavlink.MAV_CMD_DO_JUMP, param1=2, param2=2),
             MissionItem(4, x=48.34, **wp)]
    plan, w = items_to_plan(items, HOME)
    assert [p['lat_deg'] for p in plan['waypoints']] == [48.26, 48.30, 48.34]
    assert 'item 2 (NAV_WAYPOINT): at the position of the waypoint before it (item 2): merged' \
        in w and 'item 3 (DO_JUMP): unrolled 2 times (jump to item 2)' in w


def test_the_plan_file_parameter_takes_a_mission_file(tmp_path):
    from traj_gen_node.step import TrajGenStep
    f = tmp_path / 'survey.plan'
    f.write_text(QGC)
    assert TrajGenStep({'plan_file': str(f)}).plan.takeoff is not None      # from the runway
    step = TrajGenStep({'plan_file': str(f), 'airborne': True})
    assert len(step.plan.waypoints) == 8 and len(step.plan_warnings) == 4
    assert step.core.airspeed_cmd_kt == pytest.approx(step.plan.airspeed_kt)
    fast = TrajGenStep({'plan_file': str(f), 'airborne': True, 'airspeed_kt': 120.0})
    assert fast.plan.airspeed_kt == 120.0                 # --airspeed-kt replaces them all
    assert all(w.airspeed_kt is None for w in fast.plan.waypoints)


def _land_mission(p_alt=300.0, p_lat=48.18, land=(48.25, 11.65), frame=REL):
    """TAKEOFF (towards the first waypoint), three waypoints, the last due south of the LAND
    position (a turn of 90 deg onto the final): the final approach is due north onto it."""
    return [MissionItem(1, frame, mavlink.MAV_CMD_NAV_TAKEOFF, z=150.0),
            MissionItem(2, frame, mavlink.MAV_CMD_NAV_WAYPOINT, x=48.30, y=11.65, z=300.0),
            MissionItem(3, frame, mavlink.MAV_CMD_NAV_WAYPOINT, x=48.18, y=11.55, z=300.0),
            MissionItem(4, frame, mavlink.MAV_CMD_NAV_WAYPOINT, x=p_lat, y=11.65, z=p_alt),
            MissionItem(5, frame, mavlink.MAV_CMD_NAV_LAND, x=land[0], y=land[1], z=0.0),
            MissionItem(6, frame, mavlink.MAV_CMD_NAV_WAYPOINT, x=48.31, y=11.65, z=300.0)]


def test_takeoff_and_land_items_become_the_runway_blocks():
    """NAV_TAKEOFF: the runway at home towards the first waypoint, the climb-out to its altitude;
    NAV_LAND: the runway along the line from the waypoint before it, its threshold the default
    aim-point distance before the LAND position, the final approach fix where the 3 deg glide
    path has that waypoint's height; items after LAND dropped; the plan validates and its
    approach joins the glide path (docs/mission_files.md#takeoff-and-landing)."""
    from traj_gen_node.runway import DEFAULT_CG_HEIGHT_M, DEFAULT_TCH_M
    plan, w = items_to_plan(_land_mission(), HOME)
    to, ld = plan['takeoff'], plan['landing']
    assert to['runway']['heading_deg'] == pytest.approx(0.0, abs=1e-6)      # towards item 2
    assert to['handover_height_m'] == 150.0 and 'start' not in plan
    assert ld['runway']['heading_deg'] == pytest.approx(0.0, abs=0.01)      # due north
    assert ld['runway']['elevation_m'] == 500.0
    aim = DEFAULT_TCH_M / math.tan(math.radians(3.0))
    lat_thr = ld['runway']['lat_deg']
    assert (48.25 - lat_thr) * 111_200 == pytest.approx(aim, rel=0.01)      # aim point = LAND
    faf = (300.0 - DEFAULT_CG_HEIGHT_M) / math.tan(math.radians(3.0)) - aim
    assert ld['final_approach_fix_m'] == pytest.approx(faf, abs=0.1)
    assert [x['lat_deg'] for x in plan['waypoints']] == [48.30, 48.18, 48.18]
    assert any(x.startswith('item 6 (NAV_WAYPOINT): after the landing (item 5)') for x in w)
    assert any(x.startswith('item 5 (NAV_LAND): landed to a full stop') for x in w)
    p = parse_plan(plan, 'mission')
    assert p.takeoff is not None and p.landing is not None
    assert p.approach_waypoints == 2 and len(p.waypoints) == 5


def test_a_waypoint_above_the_glide_path_is_lowered_onto_it_after_its_turn():
    plan, w = items_to_plan(_land_mission(p_alt=600.0), HOME)
    last = plan['waypoints'][-1]
    assert last['alt_m'] < 1100.0
    assert any('item 4 (NAV_WAYPOINT): altitude 1100 m MSL lowered to' in x for x in w)
    parse_plan(plan, 'mission')


def test_takeoff_and_land_problems_every_one_at_once():
    items = _land_mission(p_lat=48.245)[:5]          # item 4 too close to the landing
    items[0] = MissionItem(1, REL, mavlink.MAV_CMD_NAV_TAKEOFF, z=5.0)
    with pytest.raises(MissionError) as e:
        items_to_plan(items, HOME)
    p = e.value.problems
    assert len(p) == 2
    assert p[0] == 'item 1 (NAV_TAKEOFF): the climb-out to 5 m above home is outside 15..3000 m'
    assert p[1].startswith('item 5 (NAV_LAND): item 4, the waypoint before it, is ') and \
        'a final approach after its turn of' in p[1]
    low = _land_mission(p_alt=40.0)
    with pytest.raises(MissionError, match=r'item 4 \(NAV_WAYPOINT\): 40 m above the landing '
                                           r'runway, it meets the 3 deg glide path'):
        items_to_plan(low, HOME)
    late = [MissionItem(1, REL, mavlink.MAV_CMD_NAV_WAYPOINT, x=48.30, y=11.65, z=300.0),
            MissionItem(2, REL, mavlink.MAV_CMD_NAV_TAKEOFF, z=150.0),
            MissionItem(3, REL, mavlink.MAV_CMD_NAV_WAYPOINT, x=48.30, y=11.60, z=300.0)]
    with pytest.raises(MissionError, match=r'item 2 \(NAV_TAKEOFF\): a takeoff after item 1'):
        items_to_plan(late, HOME)
    # --airborne: both dropped, warned, the flight in the air as before
    plan, w = items_to_plan(_land_mission(), HOME, airborne=True)
    assert 'takeoff' not in plan and 'landing' not in plan and 'start' in plan
    assert any('item 5 (NAV_LAND): dropped (--airborne' in x for x in w)


# ----------------------------------------------------------------------------- NaN: current

def test_nan_position_or_altitude_is_the_current_one():
    """MAVLink: NaN in a position item's latitude/longitude or altitude is the current value;
    the aircraft is then where the item before it left it."""
    nan = math.nan
    items = [MissionItem(1, REL, mavlink.MAV_CMD_NAV_WAYPOINT, x=48.27, y=11.65, z=300),
             MissionItem(2, MSL, mavlink.MAV_CMD_NAV_WAYPOINT, x=48.29, y=11.70, z=900),
             MissionItem(3, REL, mavlink.MAV_CMD_NAV_LOITER_TURNS, param1=2, x=48.27, y=11.72,
                         z=nan),
             MissionItem(4, REL, mavlink.MAV_CMD_NAV_WAYPOINT, x=48.25, y=11.72, z=300),
             MissionItem(5, REL, mavlink.MAV_CMD_NAV_LOITER_TIME, param1=60, x=nan, y=nan,
                         z=200)]
    plan, warnings = items_to_plan(items, HOME)
    wps = plan['waypoints']
    assert wps[2]['alt_m'] == 900.0 and (wps[2]['lat_deg'], wps[2]['lon_deg']) == (48.27, 11.72)
    assert (wps[3]['lat_deg'], wps[3]['lon_deg'], wps[3]['alt_m'], wps[3]['duration_s']) == \
        (48.25, 11.72, 700.0, 60.0)
    assert 'item 3 (NAV_LOITER_TURNS): altitude not given: the current one, that of item 2, ' \
           '900 m MSL' in warnings
    assert 'item 5 (NAV_LOITER_TIME): position not given: the current one, that of item 4' \
        in warnings
    # ArduPilot: a loiter at lat = lon = 0 loiters where the aircraft is (altitude 0: at its
    # altitude); a waypoint there is still refused (below)
    plan, warnings = items_to_plan(items[:2] + [
        MissionItem(3, REL, mavlink.MAV_CMD_NAV_LOITER_TURNS, param1=1, x=0, y=0, z=0),
        MissionItem(4, REL, mavlink.MAV_CMD_NAV_LOITER_TURNS, param1=1, x=0, y=0, z=100),
        MissionItem(5, REL, mavlink.MAV_CMD_NAV_WAYPOINT, x=48.25, y=11.75, z=300)], HOME)
    # (both about item 2's position, which they make one loiter of two turns: the test below)
    w = plan['waypoints'][1]
    assert (w['lat_deg'], w['lon_deg'], w['alt_m'], w['turns']) == (48.29, 11.70, 600.0, 2.0)
    # after a takeoff: its climb-out altitude
    to = MissionItem(1, REL, mavlink.MAV_CMD_NAV_TAKEOFF, x=48.26, y=11.65, z=150)
    plan, warnings = items_to_plan(
        [to, MissionItem(2, REL, mavlink.MAV_CMD_NAV_WAYPOINT, x=48.30, y=11.65, z=nan),
         MissionItem(3, REL, mavlink.MAV_CMD_NAV_WAYPOINT, x=48.30, y=11.75, z=300)], HOME)
    assert plan['waypoints'][0]['alt_m'] == 650.0
    # nothing before it to hold, half a position, an infinite altitude: every problem at once
    with pytest.raises(MissionError) as e:
        items_to_plan([MissionItem(1, REL, mavlink.MAV_CMD_NAV_WAYPOINT, x=48.27, y=11.65, z=nan),
                       MissionItem(2, REL, mavlink.MAV_CMD_NAV_WAYPOINT, x=nan, y=11.7, z=300),
                       MissionItem(3, REL, mavlink.MAV_CMD_NAV_WAYPOINT, x=48.3, y=11.7,
                                   z=math.inf)], HOME)
    assert e.value.problems == [
        'item 2 (NAV_WAYPOINT): latitude nan, longitude 11.7: one of them not given (NaN: the '
        'current position needs both)',
        'item 3 (NAV_WAYPOINT): altitude inf is not a number']
    with pytest.raises(MissionError) as e:
        items_to_plan([MissionItem(1, REL, mavlink.MAV_CMD_NAV_WAYPOINT, x=48.27, y=11.65, z=nan),
                       MissionItem(2, REL, mavlink.MAV_CMD_NAV_WAYPOINT, x=48.3, y=11.7, z=300)],
                      HOME)
    assert e.value.problems == [
        'item 1 (NAV_WAYPOINT): altitude not given (the current one) and no altitude before it '
        'to hold: give its altitude']


def _qgc_item(seq, cmd, params, frame=3, **extra):
    return dict({'type': 'SimpleItem', 'command': cmd, 'frame': frame, 'doJumpId': seq,
                 'autoContinue': True, 'params': params}, **extra)


def test_qgc_altitude_above_terrain_not_computed_is_taken_above_the_flat_terrain():
    """QGC's "calculated above terrain" altitude (AltitudeMode 3) is written as an MSL altitude
    from its terrain data, null where it had none (as in QGC's own test plans): the item's
    ``Altitude`` above the terrain then, or AMSLAltAboveTerrain where QGC has it."""
    doc = {'fileType': 'Plan', 'version': 1, 'mission': {
        'plannedHomePosition': [48.25, 11.65, 500], 'items': [
            _qgc_item(1, 16, [0, 0, 0, None, 48.27, 11.65, 300]),
            _qgc_item(2, 18, [2, 0, 400, 1, 48.29, 11.70, None], frame=0, AltitudeMode=3,
                      Altitude=150, AMSLAltAboveTerrain=None),
            _qgc_item(3, 16, [0, 0, 0, None, 48.27, 11.72, None], frame=0, AltitudeMode=3,
                      Altitude=150, AMSLAltAboveTerrain=812.5),
            _qgc_item(4, 16, [0, 0, 0, None, 48.25, 11.72, None], frame=0)]}}
    m = parse_qgc_plan(json.dumps(doc), 'terrain.plan')
    assert [(it.frame, it.z) for it in m.items[1:3]] == [
        (mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT, 150.0), (MSL, 812.5)]
    assert any('seq 2' in w and '150 m above the terrain taken' in w for w in m.warnings)
    plan, warnings = mission_to_plan(m, terrain_alt_m=450.0)
    assert [w['alt_m'] for w in plan['waypoints']] == [800.0, 600.0, 812.5, 812.5]
    assert 'item 4 (NAV_WAYPOINT): altitude not given: the current one, that of item 3, ' \
           '812.5 m MSL' in warnings


def test_the_aircraft_checks_of_a_mission_name_its_items(tmp_path):
    """A loiter too tight for the aircraft (feasibility, after the translation): its problem,
    or with --adapt its warning, names the mission item, not the plan's waypoint index."""
    from traj_gen_node.feasibility import load_feasible
    f = tmp_path / 'tight.waypoints'
    f.write_text(_wpl([[0, 1, 0, 16, 0, 0, 0, 0, 48.25, 11.65, 500, 1],
                       [1, 0, 3, 16, 0, 0, 0, 0, 48.27, 11.65, 500, 1],
                       [2, 0, 3, 206, 10, 0, 0, 0, 0, 0, 0, 1],
                       [3, 0, 3, 18, 2, 0, 150, 0, 48.29, 11.70, 500, 1]]))
    with pytest.raises(MissionError) as e:
        load_feasible(f)
    assert len(e.value.problems) == 1 and e.value.problems[0].startswith('item 3 radius_m: ')
    _, warnings = load_feasible(f, adapt=True)
    assert any(w.startswith('item 3 radius_m: loiter radius 150 m raised to') for w in warnings)


def test_wpl_comment_lines_are_skipped():
    """'#' lines between the items, as pymavlink's mavwp, MAVProxy and ArduPilot's autotest
    missions have them."""
    rows = WPL.splitlines()
    text = '\n'.join([rows[0], '# home'] + [r for x in rows[1:] for r in ('# the next item', x)])
    plain, commented = parse_wpl(WPL, 'a.txt'), parse_wpl(text + '\n', 'b.txt')
    assert commented.items == plain.items and commented.home == plain.home


def test_a_loiter_about_the_waypoint_before_it_is_one_loiter():
    """The plan holds one waypoint per position: a loiter where the aircraft is (ArduPilot's
    lat = lon = 0) after a fly-by makes that waypoint the loiter; after a loiter it flies on
    there (turns added, an endless one endlessly, at its altitude, on the first circle)."""
    W, T, U = (mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_LOITER_TURNS,
               mavlink.MAV_CMD_NAV_LOITER_UNLIM)
    first = MissionItem(1, REL, W, x=48.27, y=11.65, z=300)
    plan, warnings = items_to_plan([
        first, MissionItem(2, REL, W, x=48.29, y=11.70, z=300),
        MissionItem(3, REL, T, param1=2, param3=400, x=0, y=0, z=0),
        MissionItem(4, REL, T, param1=1, param3=-300, x=0, y=0, z=400),
        MissionItem(5, REL, W, x=48.25, y=11.75, z=300),
        MissionItem(6, REL, T, param1=1, param3=400, x=48.27, y=11.75, z=300),
        MissionItem(7, REL, U, param3=400, x=0, y=0, z=0)], HOME)
    wps = plan['waypoints']
    assert [w['type'] for w in wps] == ['fly_by', 'loiter', 'fly_by', 'loiter']
    assert wps[1] == {'lat_deg': 48.29, 'lon_deg': 11.70, 'alt_m': 900.0, 'type': 'loiter',
                      'radius_m': 400.0, 'direction': 'right', 'turns': 3.0}
    assert 'turns' not in wps[3] and 'duration_s' not in wps[3]          # endless
    assert 'item 3 (NAV_LOITER_TURNS): at the position of the waypoint before it (item 2): ' \
           'that waypoint is flown as this loiter' in warnings
    assert 'item 4 (NAV_LOITER_TURNS): about the centre of the loiter before it (item 3): ' \
           'merged into it, 3 turns in all at its altitude 900 m MSL (that of item 3, 800 m, ' \
           'dropped), its radius 300 m left dropped (the loiter before it: radius 400 m right)' \
        in warnings
    with pytest.raises(MissionError) as e:            # turns then a time: not one loiter
        items_to_plan([first, MissionItem(2, REL, T, param1=1, x=48.29, y=11.70, z=300),
                       MissionItem(3, REL, mavlink.MAV_CMD_NAV_LOITER_TIME, param1=60, x=0,
                                   y=0, z=0)], HOME)
    assert e.value.problems == [
        'item 3 (NAV_LOITER_TIME): a loiter of time about the centre of the loiter of turns '
        'before it (item 2): the plan cannot add them (give both in turns or both in time)']


def test_do_jump_tag_is_unrolled_to_its_jump_tag():
    """MAV_CMD_DO_JUMP_TAG (p1 the tag, p2 the repeat count) jumps to the first JUMP_TAG of
    that tag, as DO_JUMP to an item; a tag no JUMP_TAG has is refused."""
    W = mavlink.MAV_CMD_NAV_WAYPOINT
    items = [MissionItem(1, REL, W, x=48.27, y=11.65, z=300),
             MissionItem(2, MISSION, mavlink.MAV_CMD_JUMP_TAG, param1=7),
             MissionItem(3, REL, W, x=48.29, y=11.70, z=300),
             MissionItem(4, REL, W, x=48.25, y=11.75, z=300),
             MissionItem(5, MISSION, mavlink.MAV_CMD_DO_JUMP_TAG, param1=7, param2=2),
             MissionItem(6, REL, W, x=48.22, y=11.70, z=300)]
    plan, warnings = items_to_plan(items, HOME)
    assert [(w['lat_deg'], w['lon_deg']) for w in plan['waypoints']] == [
        (48.27, 11.65)] + [(48.29, 11.70), (48.25, 11.75)] * 3 + [(48.22, 11.70)]
    assert 'item 5 (DO_JUMP_TAG): unrolled 2 times (jump to tag 7, item 2)' in warnings
    assert not any('JUMP_TAG)' in w and 'dropped' in w for w in warnings)
    items[4] = MissionItem(5, MISSION, mavlink.MAV_CMD_DO_JUMP_TAG, param1=8, param2=1)
    with pytest.raises(MissionError) as e:
        items_to_plan(items, HOME)
    assert e.value.problems == ['item 5 (DO_JUMP_TAG): no JUMP_TAG with the tag 8 (param1)']


def test_a_problem_of_a_leg_the_jumps_fly_again_is_named_once(tmp_path):
    from traj_gen_node.feasibility import load_feasible
    from traj_gen_node.generator import min_leg_fn as leg_check
    f = tmp_path / 'loop.waypoints'            # a 167 m leg with sharp turns, flown 3 times
    f.write_text(_wpl([[0, 1, 0, 16, 0, 0, 0, 0, 48.25, 11.65, 500, 1],
                       [1, 0, 3, 16, 0, 0, 0, 0, 48.27, 11.65, 500, 1],
                       [2, 0, 3, 16, 0, 0, 0, 0, 48.2715, 11.65, 500, 1],
                       [3, 0, 3, 16, 0, 0, 0, 0, 48.26, 11.66, 500, 1],
                       [4, 0, 3, 177, 1, 2, 0, 0, 0, 0, 0, 1],
                       [5, 0, 3, 16, 0, 0, 0, 0, 48.22, 11.70, 500, 1]]))
    with pytest.raises(MissionError) as e:
        load_feasible(f, min_leg_fn=leg_check())
    p = e.value.problems
    assert len(p) == len(set(p)) and any(x.endswith('(2 times: the jumps fly it again)') for x in p)
    assert all(x.startswith('item ') for x in p)


def test_an_xml_mission_is_named_as_a_format_not_read(tmp_path):
    f = tmp_path / 'inav.mission'
    f.write_text('<?xml version="1.0" encoding="UTF-8"?>\n<mission>\n  <missionitem no="1" '
                 'action="WAYPOINT" lat="52.12" lon="4.12" alt="5000"/>\n</mission>\n')
    with pytest.raises(MissionError, match='XML .* is not a format autoflight reads'):
        load_flight_plan(f)
