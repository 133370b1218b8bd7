"""Optional lockstep inputs (a dead publisher) and fault-injection specifications."""
import math

import pytest

from autoflight_common.faults import (ALL_KINDS, SENSOR_KINDS, Fault, FaultSchedule,
                                     faults_from_param, parse_fault, sensor_faults, to_param)
from autoflight_common.lockstep import StampSync
from autoflight_common.modes import (MODES, ModeCommand, hold_command, mode_cmd_from_dict,
                                     mode_cmd_values, MODE_CMD_NAMES, mode_name)


def test_optional_input_is_waited_for_until_expired():
    s = StampSync(['a', 'b'], optional=['b'])
    assert s.put('a', 1, 'a1') is None                 # b never seen: waited for, not expirable
    assert s.expire() is None
    assert s.put('b', 1, 'b1') == {'a': 'a1', 'b': 'b1'}
    assert s.put('a', 2, 'a2') is None
    assert s.waiting_on() == (2, ['b'])
    assert s.expire() == {'a': 'a2'}                    # b seen before: absent now
    assert s.absent == {'b'}
    assert s.put('a', 3, 'a3') == {'a': 'a3'}           # not waited for while absent
    assert s.put('b', 3, 'b3') is None                  # late for 3: back from the next stamp
    assert s.absent == set()
    assert s.put('a', 4, 'a4') is None
    assert s.put('b', 4, 'b4') == {'a': 'a4', 'b': 'b4'}


def test_required_inputs_never_expire():
    s = StampSync(['a', 'b'], optional=['b'])
    s.put('a', 1, 1)
    s.put('b', 1, 1)
    assert s.put('b', 2, 2) is None
    assert s.waiting_on() is None                        # a (required) is missing
    assert s.expire() is None


def test_repeat_of_a_done_stamp():
    s = StampSync(['a'], optional=())
    assert s.put('a', 5, 1) == {'a': 1}
    assert s.put('a', 5, 1) == 'repeat'
    assert s.put('a', 4, 1) is None


def test_unknown_optional_name():
    with pytest.raises(KeyError):
        StampSync(['a'], optional=['x'])


@pytest.mark.parametrize('spec,exp', [
    ('kill:traj_ctrl_node@60+5', Fault('kill', 'traj_ctrl_node', 60.0, 5.0)),
    ('nan:/traj_gen/trajectory@10.5+3', Fault('nan', '/traj_gen/trajectory', 10.5, 3.0)),
    ('drop:plant_sim_node@1', Fault('drop', 'plant_sim_node', 1.0, math.inf)),
    ('freeze:traj_gen_node@0+0.5', Fault('freeze', 'traj_gen_node', 0.0, 0.5)),
])
def test_parse_fault(spec, exp):
    f = parse_fault(spec, nodes=['traj_ctrl_node', 'plant_sim_node', 'traj_gen_node'],
                    topics={'/traj_gen/trajectory'})
    assert f == exp
    assert parse_fault(f.spec()) == f


@pytest.mark.parametrize('spec,msg', [
    ('kill', 'expected KIND:TARGET@T'), ('boom:x@1', 'unknown kind'),
    ('kill:/traj_gen/trajectory@1', 'needs a node name'), ('nan:nosuch_node@1', 'unknown node'),
    ('nan:/no/such@1', 'unknown topic'), ('nan:traj_gen_node@x', 'T must be a number'),
    ('nan:traj_gen_node@-1', 'T must be'), ('nan:traj_gen_node@1+0', 'DUR must be > 0'),
    ('nan:traj_gen_node@1+nan', 'finite'), ('nan:traj gen@1', 'expected'),
])
def test_parse_fault_errors(spec, msg):
    with pytest.raises(ValueError, match=msg):
        parse_fault(spec, nodes=['traj_gen_node'], topics={'/traj_gen/trajectory'})


def test_schedule_actions_by_node_and_topic():
    fs = [parse_fault('nan:traj_gen_node@10+2'), parse_fault('drop:/plant/odom@5+1'),
          parse_fault('freeze:traj_gen_node@11+5'), parse_fault('kill:traj_gen_node@1+1')]
    sch = FaultSchedule(fs, 'traj_gen_node')
    assert sch.action(9.99, '/traj_gen/trajectory') is None
    assert sch.action(10.0, '/traj_gen/trajectory') == 'nan'
    assert sch.action(11.5, '/traj_gen/trajectory') == 'nan'      # nan wins over freeze
    assert sch.action(12.0, '/traj_gen/trajectory') == 'freeze'
    assert sch.action(16.0, '/traj_gen/trajectory') is None
    assert sch.action(1.5, '/traj_gen/trajectory') is None        # kill is the runner's
    plant = FaultSchedule(fs, 'plant_sim_node')
    assert plant.action(5.5, '/plant/odom') == 'drop'
    assert plant.action(5.5, '/plant/imu') is None
    assert FaultSchedule.from_param(to_param(fs), 'traj_gen_node').faults == sch.faults
    assert not FaultSchedule.from_param('', 'x')
    with pytest.raises(ValueError, match='JSON'):
        FaultSchedule.from_param('nan:x@1', 'x')


@pytest.mark.parametrize('spec,exp', [
    ('gnss_loss@60+30', Fault('gnss_loss', 'sensors_node', 60.0, 30.0)),
    ('pitot_freeze@10', Fault('pitot_freeze', 'sensors_node', 10.0, math.inf)),
    ('pitot_block@5.5+2', Fault('pitot_block', 'sensors_node', 5.5, 2.0)),
    ('gyro_bias:0.01@30', Fault('gyro_bias', 'sensors_node', 30.0, math.inf, 0.01)),
    ('accel_bias:-0.5@1+2', Fault('accel_bias', 'sensors_node', 1.0, 2.0, -0.5)),
    ('mag_offset:2e-6@0', Fault('mag_offset', 'sensors_node', 0.0, math.inf, 2e-6)),
    ('baro_drift:1.25@100+50', Fault('baro_drift', 'sensors_node', 100.0, 50.0, 1.25)),
])
def test_parse_sensor_fault(spec, exp):
    f = parse_fault(spec, nodes=['plant_sim_node', 'sensors_node'])
    assert f == exp and f.is_sensor and not f.is_topic
    assert parse_fault(f.spec()) == f
    assert f.as_dict()['value'] == exp.value and f.as_dict()['spec'] == f.spec()


@pytest.mark.parametrize('spec,msg', [
    ('gyro_bias@1', 'gyro_bias needs a VALUE'), ('gyro_bias:@1', 'needs a VALUE'),
    ('gnss_loss:1@1', 'gnss_loss takes no VALUE'),
    ('gnss_loss:sensors_node@1', 'takes no VALUE'),
    ('gyro_bias:nan@1', 'must be finite'), ('accel_bias:inf@1', 'must be finite'),
    ('mag_offset:x@1', 'must be a number'), ('gyro_bias:0.1@-1', 'T must be'),
    ('gnss_loss@1+0', 'DUR must be > 0'), ('gnss_loss', 'expected a sensor fault'),
    ('boom@1', 'unknown kind'), ('gnss_lost@1', 'unknown kind'),
])
def test_parse_sensor_fault_errors(spec, msg):
    with pytest.raises(ValueError, match=msg) as e:
        parse_fault(spec)
    assert '\n' not in str(e.value)


def test_unknown_kind_lists_every_kind():
    with pytest.raises(ValueError) as e:
        parse_fault('boom:x@1')
    assert all(k in str(e.value) for k in ALL_KINDS)
    assert set(SENSOR_KINDS) <= set(ALL_KINDS)


def test_sensor_fault_needs_the_sensors_node():
    with pytest.raises(ValueError, match='needs sensors_node'):
        parse_fault('gnss_loss@1', nodes=['plant_sim_node'])


def test_schedule_ignores_sensor_faults():
    fs = [parse_fault('gnss_loss@1'), parse_fault('gyro_bias:0.1@0'),
          parse_fault('nan:sensors_node@2+1')]
    sch = FaultSchedule(fs, 'sensors_node')
    assert sch.faults == [fs[2]]
    assert sch.action(1.5, '/sensors/imu') is None and sch.action(2.5, '/sensors/imu') == 'nan'
    assert not FaultSchedule(fs[:2], 'sensors_node')
    assert faults_from_param(to_param(fs)) == fs
    assert sensor_faults(fs) == fs[:2]


def test_mode_command_wire_roundtrip():
    mc = ModeCommand('heading_hold', 1.25, 1500.0, 46.3, True, False, 7)
    d = dict(zip(MODE_CMD_NAMES, mode_cmd_values(mc)))
    assert mode_cmd_from_dict(d) == mc
    mc2 = ModeCommand('waypoint_nav')
    assert mode_cmd_from_dict(dict(zip(MODE_CMD_NAMES, mode_cmd_values(mc2)))) == mc2
    for bad in (math.nan, -1, len(MODES), 1.5, 'x'):
        with pytest.raises(ValueError):
            mode_name(bad)
    with pytest.raises(ValueError, match='lacks'):
        mode_cmd_from_dict({'mode_code': 0})


def test_hold_command_wings_level_limits():
    assert hold_command((math.nan, 0.5, 0.3)) == (pytest.approx(math.nan, nan_ok=True), 0.0, 0.05)
    u = hold_command((0.0, 0.2, -0.01), bank_limit_rad=math.radians(10))
    assert u[1] == pytest.approx(math.tan(math.radians(10))) and u[2] == -0.01
    assert hold_command(None)[1:] == (0.0, 0.0)
    assert hold_command((1, math.nan, math.inf))[1:] == (0.0, 0.0)


def test_wait_clock_expires_after_the_timeout_only():
    s = StampSync(['a', 'b'], optional=['b'])
    s.put('a', 1, 1)
    s.put('b', 1, 1)
    assert s.put('a', 2, 2) is None
    s.note_wait(10.0)
    assert s.wait_since == 10.0
    s.note_wait(10.3)                       # already waiting: the clock is not restarted
    assert s.expire_due(10.4, 0.5) is None
    assert s.expire_due(10.5, 0.5) == ({'a': 2}, ['b'])
    assert s.wait_since is None
    s.put('a', 3, 3)                        # b absent: not waited for
    assert s.put('b', 4, 4) is None
    s.note_wait(11.0)
    assert s.wait_since is None             # b back; stamp 4 waits for a (required): no clock
    assert s.expire_due(20.0, 0.5) is None


def test_inner_loop_cmd_says_what_was_transformed():
    from autoflight_common import wire
    names, vals = wire.inner_loop_cmd_to_wire(0.1, 1.2, (math.nan, 0.3, -0.02), 'mixed')
    d = wire.named_dict(names, vals)
    assert wire.wire_to_inner_loop_cmd(d) == (0.1, 1.2)
    u, src = wire.wire_to_inner_loop_selection(d)
    assert src == 'mixed' and u[1:] == (0.3, -0.02) and math.isnan(u[0])
    # a publisher that does not say (the step-response commander)
    assert wire.wire_to_inner_loop_selection(wire.named_dict(*wire.inner_loop_cmd_to_wire(0.0, 1.0))) is None
    for bad_index in (math.nan, -1.0, 4.0, 0.5):
        assert wire.wire_to_inner_loop_selection(dict(d, cmd_source=bad_index))[1] is None
    with pytest.raises(ValueError, match='source'):
        wire.inner_loop_cmd_to_wire(0.0, 1.0, (0.0, 0.0, 0.0), 'trajectory')


def test_a_starved_caller_restarts_the_wait_instead_of_expiring():
    """Checks that come late (the process had no CPU, the input may be in its queue) do not
    declare an input absent: the wait starts again."""
    s = StampSync(['a', 'b'], optional=['b'])
    s.put('a', 1, 1)
    s.put('b', 1, 1)
    s.put('a', 2, 2)
    s.note_wait(10.0)
    assert s.expire_due(10.1, 0.5) is None
    assert s.expire_due(11.0, 0.5) is None and s.starved == 1     # 0.9 s without a check
    assert s.wait_since == 11.0
    assert s.expire_due(11.3, 0.5, max_gap_s=0.25) is None and s.starved == 2
    for t in (11.4, 11.5, 11.6, 11.7):
        assert s.expire_due(t, 0.5) is None
    assert s.expire_due(11.8, 0.5) == ({'a': 2}, ['b'])             # 0.5 s of checks on time
    assert s.put('b', 2, 2) is None                                  # (stale: already done)


def test_a_late_check_of_a_busy_process_is_not_excused():
    """CheckGap: a check late because the process did not run (starved, suspended) restarts
    the caller's time-outs; one late because the process was busy the whole gap (e.g. flooded
    with messages: its CPU time went on) does not, or a flood would hold a stall off for ever."""
    from autoflight_common.lockstep import CheckGap
    g = CheckGap(1.0)
    assert g.late(0.0, cpu_s=0.0) == 0.0
    assert g.late(0.5, cpu_s=0.4) == 0.0                    # on time
    assert g.late(3.0, cpu_s=0.5) == 2.5 and g.count == 1   # did not run: excused
    assert g.late(6.0, cpu_s=3.2) == 0.0 and g.busy == 1    # busy for 3 s: not excused
    assert g.late(9.0) == 3.0 and g.count == 2              # no CPU time given: as before
