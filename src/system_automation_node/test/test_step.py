"""SystemAutomationStep: monitoring -> mode machine -> the next stamp's mode command."""
import math

import numpy as np
import pytest

from autoflight_common.params import ConfigError
from autoflight_common.state import AirData, AircraftState, TrajectoryData
from system_automation_node.step import SystemAutomationStep, parse_events

DT = 0.01


def state(t, north=0.0, alt=1000.0, vn=46.0, ve=0.0):
    return AircraftState(t_s=t, pos_ned=np.array([north, 0.0, -alt]),
                         quat=np.array([1.0, 0.0, 0.0, 0.0]), vel_ned=np.array([vn, ve, 0.0]),
                         omega_b=np.zeros(3), f_b=np.array([0.0, 0.0, -9.81]))


def air(t):
    return AirData(t, 46.3, 45.0, 0.08, 0.0, 1300.0, 89000.0, 1.11, 281.0)


def traj(t, dy=0.0, north=0.0):
    return TrajectoryData(t, 0.0, dy, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                          ref_pos_ned=np.array([north, 0.0, -1000.0]), segment=1,
                          segment_kind='leg')


def fly(sa, t0, t1, traj_fn=None, u_fn=None, plant=True, active=True):
    out = None
    n0, n1 = int(round(t0 / DT)), int(round(t1 / DT))
    for k in range(n0, n1):
        t = k * DT
        td = traj(t, north=46.0 * t) if traj_fn is None else traj_fn(t)
        u = (math.nan, 0.0, 0.0) if u_fn is None else u_fn(t)
        if plant:
            out = sa.step(t, state(t, north=46.0 * t), air(t), td, u, active)
    return out


def test_engages_the_plan_at_the_first_stamp():
    sa = SystemAutomationStep({})
    assert sa.initial_command().mode == 'waypoint_nav'
    mc = sa.step(0.0, state(0.0), air(0.0), traj(0.0), (math.nan, 0.0, 0.0), True)
    assert mc.mode == 'waypoint_nav' and mc.epoch == 1 == sa.initial_command().epoch
    assert [h['mode'] for h in sa.history()] == ['waypoint_nav']


def test_scheduled_events_and_rejoin():
    sa = SystemAutomationStep({'events': '[{"t_s": 1.0, "mode": "heading_hold", "heading_rad": 1.0},'
                                         ' {"t_s": 2.0, "mode": "flight_level_change", "alt_m": 1300},'
                                         ' {"t_s": 3.0, "mode": "waypoint_nav"}]'})
    mc = fly(sa, 0.0, 1.5)
    assert mc.mode == 'heading_hold' and mc.heading_rad == pytest.approx(1.0)
    assert mc.alt_m == pytest.approx(1000.0)               # altitude held on entry
    # the trajectory is suspended in heading hold: its (stale, NaN) signals are not judged
    mc = fly(sa, 1.5, 2.5, u_fn=lambda t: (math.nan,) * 3, active=False)
    assert mc.mode == 'flight_level_change' and mc.alt_m == 1300.0
    assert dict((n, lv) for n, lv, _ in sa.status())['traj_ctrl'] == 'OK'
    mc = fly(sa, 2.5, 3.5, u_fn=lambda t: (math.nan,) * 3 if t < 3.0 else (math.nan, 0.0, 0.0),
             active=True)
    assert mc.mode == 'waypoint_nav'
    assert [h['mode'] for h in sa.history()][-3:] == ['heading_hold', 'flight_level_change',
                                                      'waypoint_nav']


def test_nan_trajectory_failsafe_and_recovery():
    sa = SystemAutomationStep({})
    fly(sa, 0.0, 1.0)
    bad = lambda t: traj(t, dy=math.nan) if 1.0 <= t < 2.0 else traj(t, north=46.0 * t)  # noqa: E731
    mc = fly(sa, 1.0, 1.5, traj_fn=bad)
    assert mc.mode == 'failsafe_trajectory' and not mc.traj_valid
    assert mc.heading_rad == pytest.approx(0.0) and mc.alt_m == pytest.approx(1000.0)
    mc = fly(sa, 1.5, 3.9, traj_fn=bad)
    assert mc.mode == 'failsafe_trajectory'               # valid for < recover_after_s
    mc = fly(sa, 3.9, 4.1, traj_fn=bad)
    assert mc.mode == 'waypoint_nav'
    h = sa.history()
    assert 'non-finite' in h[-2]['reason'] and 'recovered' in h[-1]['reason']


def test_gap_in_the_plant_stamps_is_a_plant_failsafe():
    sa = SystemAutomationStep({})
    fly(sa, 0.0, 1.0)
    mc = fly(sa, 2.0, 2.05)                               # a 1 s gap (the plant's outputs dropped)
    assert mc.mode == 'failsafe_plant'
    assert 'stale' in sa.history()[-1]['reason']
    mc = fly(sa, 2.05, 4.1)
    assert mc.mode == 'waypoint_nav' and 'plant data recovered' in sa.history()[-1]['reason']


def test_missing_trajectory_controller_output_goes_stale():
    sa = SystemAutomationStep({})
    fly(sa, 0.0, 1.0)
    for k in range(100, 130):
        t = k * DT
        mc = sa.step(t, state(t, north=46 * t), air(t), traj(t, north=46 * t), None, True)
    assert mc.mode == 'failsafe_trajectory' and 'traj_ctrl: stale' in sa.history()[-1]['reason']


def test_operator_request_rejected_with_reason():
    sa = SystemAutomationStep({})
    fly(sa, 0.0, 0.1)
    sa.request({'mode': 'flight_level_change'})           # no alt_m
    sa.request({'mode': 'heading_hold', 'heading_deg': 'north'})
    fly(sa, 0.1, 0.2)
    assert [r['reason'] for r in sa.rejections] == []     # of the last step only
    assert sa.machine.mode == 'waypoint_nav'
    assert [r['reason'] for r in sa.rejected_log] == [
        'flight_level_change needs alt_m', "heading_deg must be a number, got 'north'"]
    sa.request({'mode': 'heading_hold', 'heading_deg': 90})
    mc = fly(sa, 0.2, 0.3)
    assert mc.mode == 'heading_hold' and mc.heading_rad == pytest.approx(math.pi / 2)


@pytest.mark.parametrize('bad', ['[1, 2]', '{"t_s": 1}', '[{"mode": "standby"}]',
                                 '[{"t_s": -1, "mode": "standby"}]', 'not json'])
def test_bad_events_parameter(bad):
    with pytest.raises(ConfigError, match='events'):
        parse_events(bad)


def test_bad_parameters():
    with pytest.raises(ConfigError, match='signals.nope'):
        SystemAutomationStep({'signals': {'nope': {}}})
    with pytest.raises(ConfigError, match='engage'):
        SystemAutomationStep({'engage': 'loiter_hold'})
    with pytest.raises(ConfigError, match='rate_hz'):
        SystemAutomationStep({'rate_hz': 0})


def test_the_plans_airspeed_changes_become_the_target_in_waypoint_nav():
    kt = 1852.0 / 3600.0
    sa = SystemAutomationStep({'events': '[{"t_s": 2.0, "mode": "altitude_hold", '
                                         '"airspeed_kt": 100}, '
                                         '{"t_s": 2.5, "mode": "waypoint_nav"}]'})

    def run(t0, t1, v_kt):
        """Steps from t0 up to t1 with the plan's airspeed v_kt; the last command's [kt]."""
        for k in range(int(round(t0 / DT)), int(round(t1 / DT)) + 1):
            t = k * DT
            mc = sa.step(t, state(t, north=46.0 * t), air(t), traj(t, north=46.0 * t),
                         (math.nan, 0.0, 0.0), True, v_kt * kt)
        return mc.airspeed_mps / kt

    assert run(0.0, 0.99, 90.0) == pytest.approx(90.0)       # the plan's, unchanged
    assert run(1.0, 1.99, 110.0) == pytest.approx(110.0)     # a waypoint's leg
    assert run(2.0, 2.49, 130.0) == pytest.approx(100.0)     # not in altitude hold
    assert run(2.5, 2.99, 110.0) == pytest.approx(100.0)     # an event's holds ...
    assert run(3.0, 3.99, 120.0) == pytest.approx(120.0)     # ... to the plan's next change
    assert run(4.0, 4.99, 400.0) == pytest.approx(120.0)     # outside the limits: rejected
    assert sa.rejected_log[-1]['reason'] == 'airspeed_kt 400.0 outside [70.0, 170.0]'
    assert len(sa.rejected_log) == 1
    assert run(5.0, 5.5, math.nan) == pytest.approx(120.0)   # none sent


def test_mode_request_topic_queues_a_mapping_and_refuses_other_text_at_once():
    """/autoflight/mode_request through the registry's Request (SystemAutomationStep.mode_request)."""
    errors = []
    sa = SystemAutomationStep({}, log_error=errors.append)
    assert sa.mode_request('{"mode": "heading_hold", "heading_deg": 90}') == []
    assert sa.requests == [{'mode': 'heading_hold', 'heading_deg': 90}]
    (key, rj), = sa.mode_request('[1, 2]')
    assert key == 'mode' and rj['rejected'] == '[1, 2]' and 'not a mapping' in rj['reason']
    assert errors and 'rejected' in errors[0] and len(sa.requests) == 1


def test_traj_ctrl_not_controlling_just_after_the_trajectory_is_engaged_is_no_fault():
    """Real time: traj_ctrl's NaN answer (not controlled) to the last suspended trajectory can
    arrive after waypoint_nav is engaged again; within traj_ctrl's stale limit (0.1 s) that is
    no fault, longer it is."""
    def run(nan_for_s):
        sa = SystemAutomationStep({'events': '[{"t_s": 1.0, "mode": "heading_hold", "heading_rad": 1.0},'
                                             ' {"t_s": 2.0, "mode": "waypoint_nav"}]'})
        fly(sa, 0.0, 1.0, u_fn=lambda t: (0.0, 0.0, 0.0))
        fly(sa, 1.0, 2.01, u_fn=lambda t: (math.nan,) * 3, active=False)   # (the request at 2.0)
        mc = fly(sa, 2.01, 2.5, u_fn=lambda t: (math.nan,) * 3 if t < 2.0 + nan_for_s - 1e-9
                 else (0.0, 0.0, 0.0))
        return mc.mode, [h['mode'] for h in sa.history()]
    assert run(0.05) == ('waypoint_nav', ['waypoint_nav', 'heading_hold', 'waypoint_nav'])
    mode, hist = run(0.3)
    assert 'failsafe_trajectory' in hist
