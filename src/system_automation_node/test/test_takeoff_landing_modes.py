"""System automation and the takeoff and landing module: the modes follow the module's phase
changes, the ground is not a plant fault, the operator may command a go-around in the approach
and nothing on the ground."""
import math

import numpy as np

from autoflight_common.modes import MODES, TAKEOFF_LANDING_MODES, TAKEOFF_LANDING_PHASES
from autoflight_common.state import AirData, AircraftState, TrajectoryData
from system_automation_node.modes import ModeMachine
from system_automation_node.step import SystemAutomationStep

DT = 0.01
KT = 1852.0 / 3600.0


def _state(t, north=0.0, alt=500.0, vn=0.0):
    return AircraftState(t_s=t, pos_ned=np.array([north, 0.0, -alt]),
                         quat=np.array([1.0, 0.0, 0.0, 0.0]), vel_ned=np.array([vn, 0.0, 0.0]),
                         omega_b=np.zeros(3), f_b=np.array([0.0, 0.0, -9.81]))


def _air(t, v=0.0):
    return AirData(t, v, v, 0.0, 0.0, 0.5 * 1.2 * v * v, 95000.0, 1.15, 285.0)


def _traj(t):
    return TrajectoryData(t, *([0.0] * 13), ref_pos_ned=np.zeros(3), segment=0,
                          segment_kind='other')


def test_the_phases_are_appended_modes():
    assert MODES[-len(TAKEOFF_LANDING_MODES):] == TAKEOFF_LANDING_MODES
    assert set(TAKEOFF_LANDING_PHASES) == set(TAKEOFF_LANDING_MODES) | {'route'}


def test_takeoff_from_rest_follows_the_phases_without_a_plant_fault():
    sa = SystemAutomationStep({'engage': 'takeoff_roll'})
    assert sa.initial_command().mode == 'takeoff_roll'
    # (until t, phase): at rest at first (frozen position, no airspeed), then rolling
    seq = [(15.0, 'takeoff_roll'), (17.0, 'rotate'), (40.0, 'climb_out'), (45.0, 'route')]
    k, north = 0, 0.0
    for t_end, phase in seq:
        while k * DT < t_end:
            t = k * DT
            v = min(2.5 * max(t - 2.0, 0.0), 42.0)
            north += v * DT
            mc = sa.step(t, _state(t, north=north, vn=v), _air(t, v), _traj(t),
                         (math.nan, 0.0, 0.0), False, None, None, (phase, 40.0))
            k += 1
    modes = [h['mode'] for h in sa.history()]
    assert modes == ['takeoff_roll', 'rotate', 'climb_out', 'waypoint_nav'], sa.history()
    assert mc.mode == 'waypoint_nav'
    assert not any(h['mode'].startswith('failsafe') for h in sa.history())


def test_an_operator_go_around_in_the_approach_and_none_on_the_ground():
    m = ModeMachine()
    m.request(0.0, {'mode': 'waypoint_nav'})
    assert m.follow_phase(1.0, 'approach')['mode'] == 'approach'
    ok, why = m.try_request(2.0, {'mode': 'flare'})
    assert not ok and 'takeoff and landing module' in why
    assert m.request(3.0, {'mode': 'go_around'})['mode'] == 'go_around'
    m.follow_phase(4.0, 'rollout')            # (a module's phase: followed)
    ok, why = m.try_request(5.0, {'mode': 'heading_hold', 'heading_rad': 0.0})
    assert not ok and 'on the ground' in why


def test_an_approach_is_not_entered_from_an_operator_mode():
    m = ModeMachine()
    m.update(0.0, True, True, alt_m=800.0, heading_rad=0.0)
    m.request(0.0, {'mode': 'heading_hold', 'heading_rad': 0.0})
    assert m.follow_phase(1.0, 'approach') is None
    assert m.mode == 'heading_hold'
