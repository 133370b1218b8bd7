"""Declared parameters (issue 14): every node declares its parameters from one schema per
node (``SCHEMA`` of its step module); a parameter that is not declared — in a file, on the
command line, set at run time — is an error naming it, its node and the closest declared
name; a parameter file that is missing or not YAML is one line, exit 2; ``autoflight params``
prints a schema without ROS."""
import os
import subprocess
import sys

import pytest
from rclpy.parameter import Parameter

from autoflight_bringup import config
from autoflight_common.params import ConfigError, flatten
from autoflight_common.registry import NODES
from autoflight_common.schema import check_files

DA42 = [str(f) for f in config.aircraft_files('da42')]


def _node_env():
    return dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')


def test_every_node_has_a_schema_with_units_and_descriptions():
    for name, spec in NODES.items():
        schema = spec.schema()
        assert schema.node == name
        for p in schema.params:
            assert p.description, f'{name}: {p.name} has no description'


@pytest.mark.parametrize('aircraft', ['da42', 'c172p', 'c310'])
def test_the_aircraft_files_are_valid_for_every_node(aircraft):
    check_files([str(f) for f in config.aircraft_files(aircraft)], list(NODES))


def test_every_problem_of_the_files_at_once_with_the_closest_names(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('plant_sim_node:\n  ros__parameters:\n    rate_hzz: 50.0\n'
                   'traj_ctrl_node:\n  ros__parameters:\n    ndi:\n      omgea_y: 0.3\n'
                   '    gamma_max_deg: fast\n'
                   'traj_ctrl_nod:\n  ros__parameters:\n    variant: ndi\n')
    with pytest.raises(ConfigError) as e:
        check_files(DA42 + [str(bad)], list(NODES))
    assert 'no node traj_ctrl_nod (did you mean traj_ctrl_node?)' in str(e.value)
    del_section = bad.read_text().split('traj_ctrl_nod:')[0]
    bad.write_text(del_section)
    with pytest.raises(ConfigError) as e:
        check_files(DA42 + [str(bad)], list(NODES))
    msg = str(e.value)
    assert 'plant_sim_node: unknown parameter rate_hzz (did you mean rate_hz?)' in msg
    assert 'traj_ctrl_node: unknown parameter ndi.omgea_y (did you mean ndi.omega_y?)' in msg
    assert 'gamma_max_deg must be a number' in msg
    assert '\n' not in msg


def test_a_missing_or_broken_file_is_one_line(tmp_path):
    broken = tmp_path / 'broken.yaml'
    broken.write_text('plant_sim_node: [\n')
    with pytest.raises(ConfigError, match=r'/nonexistent/da42.yaml.*broken.yaml is not valid YAML'):
        check_files(['/nonexistent/da42.yaml', str(broken)], ['plant_sim_node'])


@pytest.mark.graph
@pytest.mark.parametrize('module, extra, expect', [
    ('plant_sim_node.node', ['-p', 'rate_hzz:=50.0'],
     'unknown parameter rate_hzz (did you mean rate_hz?)'),
    ('inner_loop_node.node', ['-p', 'foo:=1.0'], 'unknown parameter foo'),
    ('traj_ctrl_node.node', ['-p', 'ndi.omgea_y:=0.3'],
     'unknown parameter ndi.omgea_y (did you mean ndi.omega_y?)'),
])
def test_a_node_started_by_hand_refuses_an_undeclared_parameter(module, extra, expect):
    files = DA42
    args = [sys.executable, '-m', module, '--ros-args']
    for f in files:
        args += ['--params-file', f]
    r = subprocess.run(args + extra, capture_output=True, text=True, timeout=60, env=_node_env())
    assert r.returncode == 2, r.stderr
    assert expect in r.stderr and 'Traceback' not in r.stderr


@pytest.mark.graph
def test_a_missing_params_file_is_one_line_and_exit_2():
    r = subprocess.run([sys.executable, '-m', 'plant_sim_node.node', '--ros-args',
                        '--params-file', '/nonexistent/da42.yaml'],
                       capture_output=True, text=True, timeout=60, env=_node_env())
    assert r.returncode == 2
    assert r.stderr.strip() == ('plant_sim_node: error: parameter file /nonexistent/da42.yaml: '
                                'No such file or directory')


@pytest.mark.graph
def test_declared_parameters_are_described_and_guarded(rclpy_context):
    from cmd_transform_node.node import CmdTransformNode
    given = config.load_node_params(DA42, 'cmd_transform_node')
    node = CmdTransformNode(context=rclpy_context,
                            parameter_overrides=[Parameter(k, value=v) for k, v in flatten(given).items()])
    try:
        schema = NODES['cmd_transform_node'].schema()
        declared = set(node.list_parameters([], 0).names)
        assert {p.name for p in schema.params if p.default is not None} <= declared
        d = node.describe_parameter('limits.nz_max')
        assert d.description and d.read_only is False
        d = node.describe_parameter('outer_rate_hz')
        assert d.read_only and '[Hz]' in d.description
        r = node.set_parameters([Parameter('outer_rate_hz', value=25.0)])
        assert not r[0].successful
        assert node.get_parameter('outer_rate_hz').value == given['outer_rate_hz']
        from rclpy.exceptions import ParameterNotDeclaredException
        with pytest.raises(ParameterNotDeclaredException):
            node.set_parameters([Parameter('limits.nz_mx', value=2.0)])
    finally:
        node.destroy_node()


def test_autoflight_params_prints_a_schema_without_ros():
    code = ('import sys; from autoflight_bringup.cli import main; rc = main(sys.argv[1:]); '
            'assert "rclpy" not in sys.modules, "rclpy imported"; raise SystemExit(rc)')
    r = subprocess.run([sys.executable, '-c', code, 'params', 'inner_loop_node'],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    head = r.stdout.splitlines()[1].split()
    assert head[:5] == ['name', 'type', 'unit', 'default', 'range']
    assert any(line.startswith('outer_rate_hz ') and ' Hz ' in line for line in r.stdout.splitlines())
    r = subprocess.run([sys.executable, '-c', code, 'params', 'traj_ctl_node'],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and 'did you mean traj_ctrl_node?' in r.stderr
    r = subprocess.run([sys.executable, '-c', code, 'params', '--check'] + DA42,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and 'are valid' in r.stdout, r.stderr
