"""Swap the plant: a JSBSim aircraft behind the same topics, with no change to any controller node."""
import os
import re

import pytest

from autoflight_bringup.fly_experiment import run_fly

pytestmark = pytest.mark.graph
HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
PLAN = os.path.join(HERE, 'plans', 'short_turn_climb.yaml')
CONTROLLER_PACKAGES = ('autopilot_node', 'inner_loop_node', 'cmd_transform_node', 'traj_gen_node',
                       'traj_ctrl_node', 'system_automation_node', 'autoflight_common')


def test_no_controller_package_imports_jsbsim_or_branches_on_the_plant():
    pat = re.compile(r'^\s*(import|from)\s+jsbsim|jsbsim_plant|backend', re.M)
    for pkg in CONTROLLER_PACKAGES:
        base = os.path.join(ROOT, 'src', pkg, pkg)
        for dirpath, _, files in os.walk(base):
            for f in files:
                if f.endswith('.py'):
                    text = open(os.path.join(dirpath, f)).read()
                    assert not pat.search(text), f'{pkg}/{f} refers to the plant backend'


@pytest.mark.slow
def test_c172p_flies_the_plan_through_the_graph(tmp_path):
    """The same executables with another parameter file fly a JSBSim c172p in 15 kt of wind
    through the graph: 90 s of the plan, its first turn and climb (the whole plan, and the c172p's
    takeoff, circuit and landing: headless, tests/test_takeoff_landing_c172p.py; headless = the
    graph: tests/test_headless.py)."""
    res = run_fly(PLAN, str(tmp_path), controller='ndi', wind_kt=15.0, wind_from_deg=250.0,
                  nodes='single', aircraft='c172p', record=False, max_sim_s=90.0,
                  plots=False)
    assert res['plant'] == 'jsbsim:c172p'
    assert res['failure'] is None and res['sim_time_s'] >= 89.9, res.get('failure')
    assert res['lateral_deviation_m']['max_abs'] <= 15.0
    assert res['lateral_deviation_m']['rms'] <= 3.0
    assert res['vertical_deviation_m']['max_abs'] <= 8.0
    assert res['envelope']['max_bank_deg'] <= 35.0


@pytest.mark.slow
def test_c310_flies_a_plan_at_its_own_speed(tmp_path):
    """The c310 (JSBSim) at 120 kt, inside its speed range: the plan's 90 kt replaced by
    --airspeed-kt; headless (the graph's per-step code, bit-identical to it)."""
    res = run_fly(PLAN, str(tmp_path), controller='ndi', wind_kt=10.0, wind_from_deg=200.0,
                  nodes='none', aircraft='c310', airspeed_kt=120.0, plots=False)
    assert res['plant'] == 'jsbsim:c310' and res['airspeed_cmd_kt'] == 120.0
    assert res['completed'], res.get('failure')
    assert res['lateral_deviation_m']['max_abs'] <= 15.0
    assert res['lateral_deviation_m']['rms'] <= 3.0
    assert res['vertical_deviation_m']['max_abs'] <= 8.0
    assert res['envelope']['max_bank_deg'] <= 35.0
    assert 110.0 <= res['envelope']['min_airspeed_kt'] and res['envelope']['max_airspeed_kt'] <= 130.0


def test_airspeed_outside_the_aircraft_range_is_bad_input(tmp_path):
    with pytest.raises(ValueError, match='--airspeed-kt must be within 100..145'):
        run_fly(PLAN, str(tmp_path / 'o'), nodes='none', aircraft='c310', airspeed_kt=90.0)
    with pytest.raises(ValueError, match='airspeed_kt'):
        run_fly(PLAN, str(tmp_path / 'o'), nodes='none', aircraft='c310')   # the plan's 90 kt
    assert not (tmp_path / 'o').exists()
