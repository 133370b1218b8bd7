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
    from takeoff_landing_node.runway import parse_blocks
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
