import copy
import math
import os
import sys

import pytest
import yaml

from autoflight_common.geodesy import LocalFrame
from traj_gen_node.runway import (DEFAULT_TCH_M, BlockError, Runway, parse_blocks,
                                         takeoff_ground_roll_m, Aircraft)

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
#: the runway and a plan with both blocks (takeoff_landing_node's tests fly the same)
RUNWAY = dict(north_m=100.0, east_m=-50.0, elevation_m=200.0, heading_deg=60.0, length_m=1500.0,
              width_m=30.0)
PLAN = dict(origin=dict(lat_deg=47.0, lon_deg=15.4, alt_m=200.0), takeoff=dict(runway=RUNWAY),
            landing=dict(runway=RUNWAY))


def plan(**over):
    return copy.deepcopy(dict(PLAN, **over))


def test_defaults():
    to, ld = parse_blocks(PLAN)
    assert to.rotation_airspeed_kt == 70.0 and to.handover_height_m == 120.0
    assert ld.glide_path_deg == 3.0 and ld.threshold_crossing_height_m == DEFAULT_TCH_M
    assert ld.aim_point_m == pytest.approx(DEFAULT_TCH_M / math.tan(math.radians(3.0)))
    assert ld.decision_height_m == 60.0 and ld.final_approach_fix_m == 6000.0
    assert ld.flaps == 1.0 and to.flaps == 0.0
    assert 0.0 < to.ground_roll_m < 600.0
    assert ld.touchdown_m > ld.aim_point_m and ld.landing_distance_m < RUNWAY['length_m']


def test_no_blocks():
    assert parse_blocks({'origin': PLAN['origin']}) == (None, None)


def test_every_problem_at_once():
    short = dict(RUNWAY, length_m=600.0)
    bad = plan(landing={'runway': short, 'glide_path_deg': 7.0, 'flare': {'height_m': 100.0},
                        'decision_height_m': 5.0, 'colour': 'red'},
               takeoff={'runway': dict(RUNWAY, length_m=200.0, heading_deg=400.0, width_m=-1),
                        'flaps': 'HALF', 'climb_airspeed_kt': 'fast'})
    with pytest.raises(BlockError) as ei:
        parse_blocks(bad)
    probs = ei.value.problems
    assert isinstance(ei.value, ValueError)
    text = '\n'.join(probs)
    for field in ('landing.glide_path_deg: 7 is outside 2-6', 'landing.flare.height_m',
                  'landing.decision_height_m', 'landing.colour: unknown key',
                  'takeoff.runway.heading_deg: 400 deg is outside 0-360',
                  'takeoff.runway.width_m', 'takeoff.flaps', 'takeoff.climb_airspeed_kt'):
        assert field in text, field
    assert all('\n' not in p for p in probs)


def test_runway_too_short():
    with pytest.raises(BlockError) as ei:
        parse_blocks(plan(landing={'runway': dict(RUNWAY, length_m=600.0)},
                          takeoff={'runway': dict(RUNWAY, length_m=250.0)}))
    p = ei.value.problems
    assert any(x.startswith('landing.runway.length_m: 600 m is shorter than the computed '
                            'landing distance') for x in p), p
    assert any(x.startswith('takeoff.runway.length_m: 250 m is shorter than the computed '
                            'takeoff ground roll') for x in p), p


def test_ground_roll_grows_with_elevation():
    ac = Aircraft()
    assert takeoff_ground_roll_m(ac, 36.0, 2000.0) > takeoff_ground_roll_m(ac, 36.0, 0.0)


def test_lat_lon_needs_origin_and_matches_ned():
    fr = LocalFrame(47.0, 15.4, 0.0)
    lat, lon = fr.horizontal_to_geodetic(100.0, -50.0)
    rwy = dict(RUNWAY)
    del rwy['north_m'], rwy['east_m']
    rwy.update(lat_deg=lat, lon_deg=lon)
    to, _ = parse_blocks(plan(takeoff={'runway': rwy}, landing=None))
    assert to.runway.north_m == pytest.approx(100.0, abs=1e-3)
    assert to.runway.east_m == pytest.approx(-50.0, abs=1e-3)
    with pytest.raises(BlockError, match='need a plan origin'):
        parse_blocks({'takeoff': {'runway': rwy}})


def test_frame_round_trip_ned():
    r = Runway(100.0, -50.0, 200.0, 60.0, 1500.0, 30.0)
    for x, y, h in ((0, 0, 0), (500.0, 12.0, 30.0), (-3000.0, -40.0, 157.0)):
        n, e, d = r.to_ned(x, y, h)
        assert r.to_runway(n, e, d) == pytest.approx((x, y, h), abs=1e-9)
    # along the heading 60 deg: x grows to the north-east, y to the south-east
    n, e, d = r.to_ned(100.0, 0.0, 0.0)
    assert n - 100.0 == pytest.approx(50.0) and e + 50.0 == pytest.approx(100 * math.sin(
        math.radians(60.0)))
    x, y, _ = r.to_runway(100.0 + math.cos(math.radians(150.0)),
                          -50.0 + math.sin(math.radians(150.0)), -200.0)
    assert y == pytest.approx(1.0) and x == pytest.approx(0.0, abs=1e-12)   # right of it
    assert d == -200.0


def test_frame_round_trip_geodetic():
    fr = LocalFrame(47.0, 15.4, 0.0)
    r = Runway(100.0, -50.0, 200.0, 60.0, 1500.0, 30.0)
    for x, y, h in ((0.0, 0.0, 0.0), (1200.0, -15.0, 50.0), (-6000.0, 30.0, 315.0)):
        lat, lon, alt = r.to_geodetic(x, y, h, fr)
        assert r.from_geodetic(lat, lon, alt, fr) == pytest.approx((x, y, h), abs=1e-4)


def test_speeds_against_the_stall_and_aircraft_parameters():
    with pytest.raises(BlockError) as ei:
        parse_blocks(plan(takeoff={'runway': dict(RUNWAY), 'rotation_airspeed_kt': 55},
                          landing={'runway': dict(RUNWAY), 'approach_airspeed_kt': 60}))
    p = ei.value.problems
    assert any(x.startswith('takeoff.rotation_airspeed_kt: 55 kt is below 1.05 x the '
                            'estimated stall speed') for x in p), p
    assert any(x.startswith('landing.approach_airspeed_kt: 60 kt is below 1.3 x') for x in p), p
    # a heavier, weaker aircraft needs more runway
    heavy = Aircraft(mass_kg=2500.0, static_thrust_n=4000.0, power_w=150e3)
    assert takeoff_ground_roll_m(heavy, 36.0, 0.0) > takeoff_ground_roll_m(Aircraft(), 36.0, 0.0)
    with pytest.raises(BlockError, match='takeoff ground roll'):
        parse_blocks(plan(takeoff={'runway': dict(RUNWAY, length_m=600.0)}, landing=None),
                     aircraft=heavy)


def test_a_plan_with_blocks_exports_takeoff_and_land_items_that_import_back():
    """The blocks become NAV_TAKEOFF (home at the runway's start) and, for the landing, a
    waypoint on the extended centre line before the FAF and NAV_LAND at the aim point; what a
    mission cannot hold (runway length, width, flaps, speeds) is said in a warning each.  Imported
    back: the same runway headings, elevations, climb-out height and FAF.  The c172p's plan
    exports although its speeds are below the DA42's (geometry only)."""
    from traj_gen_node.mission_files import export_plan, mission_to_plan, parse_mission
    from traj_gen_node.plan import parse_plan
    plans = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'autoflight_bringup',
                         'plans')
    for name in ('circuit.yaml', 'circuit_c172p.yaml'):
        src = os.path.join(plans, name)
        text, warnings = export_plan(src, 'plan')
        assert any(w.startswith('takeoff: exported as NAV_TAKEOFF') for w in warnings), warnings
        assert any(w.startswith('landing: exported as a waypoint') for w in warnings), warnings
        back, w2 = mission_to_plan(parse_mission(text, 'back.plan'))
        assert not any('lowered' in w for w in w2), w2
        a = parse_plan(back, 'back', aircraft=False)
        with open(src) as f:
            b = parse_plan(yaml.safe_load(f), name, aircraft=False)
        for x, y in ((a.takeoff, b.takeoff), (a.landing, b.landing)):
            assert x.runway.heading_deg == pytest.approx(y.runway.heading_deg, abs=1e-6)
            assert x.runway.elevation_m == y.runway.elevation_m
            assert x.runway.north_m == pytest.approx(y.runway.north_m, abs=0.01)
            assert x.runway.east_m == pytest.approx(y.runway.east_m, abs=0.01)
        assert a.takeoff.handover_height_m == b.takeoff.handover_height_m
        assert a.landing.final_approach_fix_m == pytest.approx(b.landing.final_approach_fix_m,
                                                               abs=0.1)
