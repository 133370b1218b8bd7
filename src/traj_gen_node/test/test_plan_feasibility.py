"""Plans that say what they cannot fly (issue 16): every problem at once, turn radii against the
bank limit in the run's wind, the gradient limits of the aircraft, the plan above its ground."""
import copy
import math
import pickle

import pytest

from autoflight_common.isa import tas_from_cas
from autoflight_common.units import KT_TO_MPS
from traj_gen_node.config import GeneratorConfig
from traj_gen_node.feasibility import (FeasibilityLimits, check_feasible, load_feasible,
                                       min_turn_radius_m)
from traj_gen_node.plan import PlanError, parse_plan
from traj_gen_node.step import SCHEMA, TrajGenStep

ORIGIN = {'lat_deg': 48.25, 'lon_deg': 11.65, 'alt_m': 500.0}
#: the issue's plan: a 250 m fly-by and a 200 m loiter at 90 kt, 1000 m MSL over ground at 500 m
BASE = {'origin': ORIGIN, 'waypoints': [
    {'north_m': 0, 'east_m': 0, 'alt_m': 1000},
    {'north_m': 4000, 'east_m': 0, 'alt_m': 1000, 'radius_m': 250},
    {'north_m': 4000, 'east_m': 4000, 'alt_m': 1000, 'type': 'loiter', 'radius_m': 200}]}


def base():
    return copy.deepcopy(BASE)


def r_min(wind_kt, alt_m=1000.0, cas_kt=90.0, bank_deg=35.0):
    v = float(tas_from_cas(cas_kt * KT_TO_MPS, alt_m)) + wind_kt * KT_TO_MPS
    return math.ceil(v * v / (9.80665 * math.tan(math.radians(bank_deg))))


def test_every_problem_is_reported_at_once():
    obj = {'airspeed_kt': 40, 'origin': {'lat_deg': 95, 'lon_deg': 11},
           'waypoints': [{'north_m': 0, 'east_m': 0, 'alt_m': 1000, 'radius': 3},
                         {'north_m': 'x', 'east_m': 0, 'alt_m': 99999},
                         {'north_m': 5000, 'east_m': 5000, 'alt_m': 1000, 'type': 'hover'},
                         {'lat_deg': 48, 'lon_deg': 11, 'alt_m': 1000}],
           'events': [{'t_s': -1, 'mode': 'heading_hold'}, {'t_s': 5, 'mode': 'barrel_roll'}]}
    with pytest.raises(PlanError) as ei:
        parse_plan(obj, source='m.yaml')
    e = ei.value
    fields = [f for f, _ in e.problems]
    assert fields == ['airspeed_kt', 'origin.lat_deg', 'waypoints[0].radius',
                      'waypoints[1].north_m', 'waypoints[1].alt_m', 'waypoints[2].type',
                      'events[0].t_s', 'events[0].heading_deg', 'events[1].mode']
    # the lat/lon waypoint is not blamed for the invalid origin (reported once)
    assert not any(f.startswith('waypoints[3]') for f in fields)
    # the first problem is e.field/e.problem and the str starts as for one problem; one line
    assert (e.field, e.source) == ('airspeed_kt', 'm.yaml') and 'below the minimum' in e.problem
    text = str(e)
    assert '\n' not in text and text.startswith('m.yaml: airspeed_kt: 40 kt is below')
    assert '[9 problems; also: origin.lat_deg: must be <= 90 deg, got 95 | ' in text
    assert e.lines()[1] == 'origin.lat_deg: must be <= 90 deg, got 95'
    e2 = pickle.loads(pickle.dumps(e))
    assert str(e2) == text and e2.problems == e.problems
    # one problem: as before
    one = base()
    one['waypoints'][1]['alt_m'] = 'high'
    with pytest.raises(PlanError) as ei:
        parse_plan(one, source='o.yaml')
    assert str(ei.value) == "o.yaml: waypoints[1].alt_m: must be a number, got 'high'"
    assert ei.value.problems == [('waypoints[1].alt_m', "must be a number, got 'high'")]


def test_the_bank_limit_bounds_the_radii_in_calm_air_and_in_wind():
    plan = parse_plan(base())
    assert r_min(0.0) == 344                   # 90 kt CAS = 94 kt TAS at 1000 m, 35 deg
    assert min_turn_radius_m(90 * KT_TO_MPS, 35.0) == pytest.approx(312.2, abs=0.1)  # the issue's
    for wind_kt in (0.0, 20.0):
        same, warnings, problems = check_feasible(plan, wind_kt * KT_TO_MPS)
        assert same is plan and warnings == []
        need = r_min(wind_kt)
        assert [f for f, _ in problems] == ['waypoints[1].radius_m', 'waypoints[2].radius_m']
        assert problems[0][1].startswith(f'turn radius 250 m is below {need} m, the minimum for '
                                         'the 35 deg bank limit at 90 kt CAS')
        assert problems[1][1].startswith(f'loiter radius 200 m is below {need} m')
        assert f'radius_m >= {need} or --adapt' in problems[1][1]
        assert ('+ 20 kt wind' in problems[0][1]) == (wind_kt > 0)
    # a larger radius and a shallower bank limit
    big = base()
    big['waypoints'][1]['radius_m'] = big['waypoints'][2]['radius_m'] = 600
    assert check_feasible(parse_plan(big), 20 * KT_TO_MPS)[2] == []
    assert len(check_feasible(parse_plan(big), 40 * KT_TO_MPS,
                              FeasibilityLimits(bank_max_deg=25.0))[2]) == 2
    # automatic radii (5 deg/s at TAS + wind) are checked where they can bank too steeply
    auto = base()
    del auto['waypoints'][1]['radius_m'], auto['waypoints'][2]['radius_m']
    assert check_feasible(parse_plan(auto), 40 * KT_TO_MPS)[2] == []
    # (the generator's own choice: warned, flown with the bank at its limit; adapt: raised)
    _, warnings, problems = check_feasible(parse_plan(auto), 70 * KT_TO_MPS)
    assert problems == [] and len(warnings) == 2
    assert warnings[0].startswith('waypoints[1]: automatic turn radius 969 m (5 deg/s) needs '
                                  '37.0 deg of bank, below 1043 m')
    assert warnings[1].startswith('waypoints[2]: automatic loiter radius 969 m')
    adapted, warnings, _ = check_feasible(parse_plan(auto), 70 * KT_TO_MPS, adapt=True)
    assert [w.radius_m for w in adapted.waypoints] == [None, 1043, 1043]
    assert 'raised to 1043 m' in warnings[0]


def test_adapt_raises_the_radii_with_warnings():
    plan = parse_plan(base())
    adapted, warnings, problems = check_feasible(plan, 20 * KT_TO_MPS, adapt=True)
    need = r_min(20.0)
    assert problems == []
    assert [w.radius_m for w in adapted.waypoints] == [None, need, need]
    assert [w.radius_m for w in plan.waypoints] == [None, 250, 200]       # not changed
    assert warnings[0] == (f'waypoints[1].radius_m: turn radius 250 m raised to {need} m, the '
                           'minimum for the 35 deg bank limit at 90 kt CAS (94 kt TAS at 1000 m) '
                           f'+ 20 kt wind, ground speed up to 58.9 m/s')
    assert warnings[1].startswith(f'waypoints[2].radius_m: loiter radius 200 m raised to {need} m')
    # the adapted plan passes (its radii at the minimum: the bank at its limit, warned); the
    # first waypoint and a last fly-by have no turn of their own
    again, warned, problems = check_feasible(adapted, 20 * KT_TO_MPS)
    assert again is adapted and problems == []
    assert [w.split(':')[0] for w in warned] == ['waypoints[1].radius_m', 'waypoints[2].radius_m']
    assert all('little bank left' in w for w in warned)
    last = base()
    last['waypoints'][2] = {'north_m': 4000, 'east_m': 4000, 'alt_m': 1000, 'radius_m': 10}
    last['waypoints'][0]['radius_m'] = 10
    assert [f for f, _ in check_feasible(parse_plan(last))[2]] == ['waypoints[1].radius_m']


def test_the_gradient_limits_come_from_the_aircraft_and_an_override(tmp_path):
    steep = base()
    steep['waypoints'][1].update(alt_m=1480, radius_m=600)     # +480 m over 4 km: 12 %
    steep['waypoints'][2].update(alt_m=1080, radius_m=600)     # -400 m over 4 km: 10 % descent
    path = tmp_path / 'steep.yaml'
    import yaml
    path.write_text(yaml.safe_dump(steep))
    with pytest.raises(PlanError) as ei:
        load_feasible(path)                                   # default 10 %
    assert [f for f, _ in ei.value.problems] == ['waypoints[1].alt_m']
    assert 'climb gradient of 12.0 %' in ei.value.problem and 'maximum of 10 %' in ei.value.problem
    # a separate descent limit
    with pytest.raises(PlanError) as ei:
        load_feasible(path, limits=FeasibilityLimits(max_climb_gradient=0.15,
                                                     max_descent_gradient=0.08))
    assert ei.value.field == 'waypoints[2].alt_m' and 'descent gradient of 10.0 %' in str(ei.value)
    gen = GeneratorConfig(max_climb_deg=8.0, max_descent_deg=6.0)
    plan, warnings = load_feasible(path, limits=FeasibilityLimits(max_climb_gradient=0.15),
                                   generator=gen)
    assert plan.waypoints[1].alt_m == 1480 and warnings == []
    # adapt: the too steep leg accepted with a warning, and the generator's angle warned
    plan, warnings = load_feasible(path, adapt=True, generator=GeneratorConfig(max_climb_deg=5.0))
    assert warnings[0].startswith('waypoints[1].alt_m: leg waypoints[0] -> waypoints[1]: climb '
                                  'gradient of 12.0 %') and 'accepted (adapt)' in warnings[0]
    assert any(w.startswith('waypoints[1].alt_m: leg waypoints[0] -> waypoints[1]: climb '
                            "gradient of 12.0 % is steeper than the generator's 5 deg (8.7 %): "
                            'flown at 5 deg, 1480 m reached about 1486 m late') for w in warnings)
    # the traj_gen_node parameters (the aircraft file's traj_gen_node section): declared with
    # today's 10 % as default, used when the node loads the plan
    assert SCHEMA.default('max_climb_gradient') == 0.10
    assert SCHEMA.default('max_descent_gradient') == 0.10
    with pytest.raises(Exception, match='climb gradient of 12.0 %'):
        TrajGenStep({'plan_file': str(path)})
    logged = []
    step = TrajGenStep({'plan_file': str(path), 'max_climb_gradient': 0.15}, log_info=logged.append)
    assert step.plan.waypoints[1].alt_m == 1480 and step.plan_warnings == logged == []
    step = TrajGenStep({'plan_file': str(path), 'adapt': True}, log_info=logged.append)
    assert logged and logged[0].startswith('plan: waypoints[1].alt_m: leg')


def test_a_plan_below_its_ground_is_rejected_before_flight():
    low = base()
    low['waypoints'][1].update(radius_m=600)
    low['waypoints'][2].update(radius_m=600, alt_m=520,      # 20 m above the ground at 500 m
                               east_m=9000)                  # (a 5.3 % descent)
    low['start'] = {'alt_m': 510}
    low['events'] = [{'t_s': 10, 'mode': 'flight_level_change', 'alt_m': 400}]
    _, _, problems = check_feasible(parse_plan(low))
    assert problems == [
        ('start.alt_m', '510 m MSL is below 530 m MSL, the ground elevation 500 m MSL '
                        '(origin.alt_m) + min_height_agl_m 30 m'),
        ('waypoints[2].alt_m', '520 m MSL is below 530 m MSL, the ground elevation 500 m MSL '
                               '(origin.alt_m) + min_height_agl_m 30 m'),
        ('events[0].alt_m', '400 m MSL is below 530 m MSL, the ground elevation 500 m MSL '
                            '(origin.alt_m) + min_height_agl_m 30 m')]
    # adapt does not fly into the ground; a lower minimum height accepts the waypoint
    assert len(check_feasible(parse_plan(low), adapt=True)[2]) == 3
    assert [f for f, _ in check_feasible(parse_plan(low),
                                         limits=FeasibilityLimits(min_height_agl_m=10.0))[2]] \
        == ['events[0].alt_m']
    # the ground elevation, not a fixed 30 m MSL: 20 m MSL is 40 m above a ground at -20 m
    nl = {'origin': {'lat_deg': 52.3, 'lon_deg': 4.7, 'alt_m': -20},
          'waypoints': [{'north_m': 0, 'east_m': 0, 'alt_m': 20},
                        {'north_m': 3000, 'east_m': 0, 'alt_m': 20}]}
    assert check_feasible(parse_plan(nl))[2] == []
    nl.pop('origin')                          # no origin: the ground at sea level
    assert [f for f, _ in check_feasible(parse_plan(nl))[2]] == ['waypoints[0].alt_m',
                                                                 'waypoints[1].alt_m']


def test_load_feasible_reports_parse_feasibility_and_leg_problems(tmp_path):
    from traj_gen_node.planner import min_leg_fn
    import yaml
    obj = base()
    obj['origin']['alt_m'] = 980.0                  # the plan 20 m above its ground
    path = tmp_path / 'p.yaml'
    path.write_text(yaml.safe_dump(obj))
    with pytest.raises(PlanError) as ei:
        load_feasible(path, wind_mps=10.0, min_leg_fn=lambda plan, i: 5000.0)
    assert [f for f, _ in ei.value.problems] == [
        'waypoints[1].radius_m', 'waypoints[2].radius_m', 'waypoints[0].alt_m',
        'waypoints[1].alt_m', 'waypoints[2].alt_m', 'waypoints[1]', 'waypoints[2]']
    obj['origin']['alt_m'] = 500.0
    path.write_text(yaml.safe_dump(obj))
    # adapted radii: the legs are checked for the radii flown
    plan, warnings = load_feasible(path, adapt=True, min_leg_fn=min_leg_fn(GeneratorConfig()))
    assert len(warnings) == 2 and plan.waypoints[2].radius_m == r_min(0.0)
    # --airspeed-kt: the radii at that speed
    with pytest.raises(PlanError) as ei:
        load_feasible(path, airspeed_kt=120.0, adapt=False,
                      limits=FeasibilityLimits(bank_max_deg=35.0))
    assert f'below {r_min(0.0, cas_kt=120.0)} m' in ei.value.problem


def test_a_radius_just_above_the_minimum_is_flown_and_warned():
    """At R_min the steady turn takes the whole bank limit: nothing is left to correct a
    deviation with (a 400 m loiter at 97 kt: max |dy| 16 m, bank at 35.1 deg). A radius that
    needs more than 90 % of the limit is flown, and warned; a wider one is not."""
    near = base()
    need = r_min(20.0)
    near['waypoints'][1]['radius_m'] = need + 5            # 34.7 deg of 35
    near['waypoints'][2]['radius_m'] = 2 * need            # 19 deg
    _, warnings, problems = check_feasible(parse_plan(near), 20 * KT_TO_MPS)
    assert problems == [] and len(warnings) == 1
    assert warnings[0].startswith(f'waypoints[1].radius_m: turn radius {need + 5} m needs 34.')
    assert 'of the 35 deg bank limit' in warnings[0] and 'little bank left' in warnings[0]
