"""The automatic takeoff and landing with the JSBSim c172p (issue 18: "jsbsim:c172p: takeoff,
circuit and landing complete with the same controller executables (bounds twice the DA42's)";
docs/takeoff_landing.md#jsbsim-c172p).  Headless (``--nodes none``): the graph's per-step code.

The c172p's numbers are parameters of its aircraft file (config/c172p.yaml, the
takeoff_landing_node section: the blocks' speed defaults V_R 55, V_y 74, approach 65 KIAS, the
CG height, the rotation lead); the controller code is the DA42's."""
import math
import os

from autoflight_bringup.fly_experiment import run_fly

HERE = os.path.dirname(os.path.abspath(__file__))
TAKEOFF = os.path.join(HERE, 'plans', 'takeoff_08.yaml')
LANDING = os.path.join(HERE, 'plans', 'landing_08_c172p.yaml')

#: the DA42's bounds (docs/takeoff_landing.md) doubled
TOUCHDOWN_AIM_M = 2 * 60.0       # +- of the module's computed touchdown point
TOUCHDOWN_CENTRE_M = 2 * 1.5
SINK_MPS = 2 * 0.6
BANK_DEG = 2 * 3.0
HEADING_DEG = 2 * 3.0
ROLLOUT_CENTRE_M = 2 * 2.0
GROUND_CENTRE_M = 2 * 2.0
LIFTOFF_KT = 2 * 3.0


def _touchdown_aim_m():
    """The module's computed touchdown point of the landing plan with the c172p's numbers."""
    import yaml

    from autoflight_bringup import config
    from autoflight_bringup.run_inputs import takeoff_landing_aircraft
    from traj_gen_node.runway import parse_blocks
    with open(LANDING) as f:
        plan = yaml.safe_load(f)
    _, ld = parse_blocks(plan, None, takeoff_landing_aircraft(config.aircraft_files('c172p')))
    return ld.touchdown_m, ld.approach_airspeed_kt


def test_c172p_takes_off_on_the_centre_line_at_vr(tmp_path):
    res = run_fly(TAKEOFF, str(tmp_path), nodes='none', aircraft='c172p', max_sim_s=30.0,
                  plots=False)
    assert res['plant'] == 'jsbsim:c172p'
    assert res.get('failure') is None, res.get('failure')
    to = res['takeoffs'][0]
    assert to['lifted_off'], to
    assert 100.0 < to['ground_roll_m'] < 400.0, to          # C172P POH ~270-300 m (approx.)
    assert to['max_abs_centreline_dev_ground_m'] <= GROUND_CENTRE_M, to
    assert abs(to['liftoff_cas_kt'] - 55.0) <= LIFTOFF_KT, to   # V_R of c172p.yaml
    modes = [m['mode'] for m in res['mode_history']]
    assert modes[:3] == ['takeoff_roll', 'rotate', 'climb_out'], modes


def test_c172p_lands_and_stops_within_twice_the_da42_bounds(tmp_path):
    aim, v_app = _touchdown_aim_m()
    assert v_app == 65.0
    res = run_fly(LANDING, str(tmp_path), nodes='none', aircraft='c172p', plots=False)
    assert res['completed'], res.get('failure')
    ld = res['landings'][0]
    assert ld['touched_down'] and not ld['go_around'], ld
    assert abs(ld['touchdown_along_m'] - aim) <= TOUCHDOWN_AIM_M, (ld, aim)
    assert abs(ld['touchdown_centreline_m']) <= TOUCHDOWN_CENTRE_M, ld
    assert 0.0 < ld['touchdown_sink_mps'] <= SINK_MPS, ld
    assert abs(ld['touchdown_bank_deg']) <= BANK_DEG, ld
    assert abs(ld['touchdown_heading_rel_deg']) <= HEADING_DEG, ld
    assert ld['stopped'] and ld['stopped_on_runway'], ld
    assert ld['rollout_max_abs_centreline_m'] <= ROLLOUT_CENTRE_M, ld
    assert math.isfinite(ld['stop_distance_m']) and ld['stop_distance_m'] > 0.0, ld


def test_the_blocks_take_the_aircraft_files_speeds_and_checks():
    """The blocks' speed defaults and performance checks are the aircraft file's
    (takeoff_landing_node.aircraft); the DA42's numbers refuse the c172p's speeds; traj_gen_node
    checks the geometry only (aircraft=False)."""
    import yaml

    from autoflight_bringup import config
    from autoflight_bringup.run_inputs import takeoff_landing_aircraft
    from traj_gen_node.runway import BlockError, parse_blocks
    from traj_gen_node.plan import load_plan
    circuit = os.path.join(os.path.dirname(HERE), 'src', 'autoflight_bringup', 'plans',
                           'circuit_c172p.yaml')
    c172p = takeoff_landing_aircraft(config.aircraft_files('c172p'))
    with open(TAKEOFF) as f:
        to, _ = parse_blocks(yaml.safe_load(f), None, c172p)
    assert (to.rotation_airspeed_kt, to.climb_airspeed_kt) == (55.0, 74.0)
    with open(circuit) as f:
        obj = yaml.safe_load(f)
    to, ld = parse_blocks(obj, None, c172p)
    assert ld.approach_airspeed_kt == 65.0 and to.ground_roll_m * 1.5 < 1500.0
    try:
        parse_blocks(obj, None, takeoff_landing_aircraft(config.aircraft_files('da42')))
    except BlockError as e:
        assert any('rotation_airspeed_kt' in p for p in e.problems), e.problems
    else:
        raise AssertionError('the DA42 numbers accepted a V_R of 55 kt')
    plan = load_plan(circuit, (60.0, 120.0), 0.10, aircraft=False)
    assert plan.landing is not None and plan.approach_waypoints == 2
