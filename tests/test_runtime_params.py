"""Parameters changed on a running node (ros2 param set / SetParameters): the aircraft YAML
declares every tunable, a valid change takes effect, a bad one is refused with its reason and
changes nothing."""
import pytest
from rclpy.parameter import Parameter

from autoflight_bringup import config
from autoflight_bringup.graph import NODES
from autoflight_common.params import flatten

pytestmark = pytest.mark.graph


def _overrides(node_name, **extra):
    params = config.load_node_params(config.aircraft_files('da42'), node_name)
    params.update(extra)
    return [Parameter(k, value=v) for k, v in flatten(params).items()]


@pytest.mark.parametrize('variant, period', [('l1', 12.0), ('npfg', 15.0)])
def test_a_baseline_period_can_be_changed_in_flight(rclpy_context, variant, period):
    from traj_ctrl_node.node import TrajCtrlNode
    node = TrajCtrlNode(context=rclpy_context,
                        parameter_overrides=_overrides('traj_ctrl_node', variant=variant))
    try:
        law = node.core.core
        default = law.cfg.period_s
        assert default == {'l1': 17.0, 'npfg': 10.0}[variant]       # the published defaults
        r = node.set_parameters([Parameter(f'{variant}.period_s', value=period)])
        assert r[0].successful, r[0].reason
        assert node.core.core.cfg.period_s == period
        r = node.set_parameters([Parameter(f'{variant}.period_s', value=-1.0)])
        assert not r[0].successful and 'period' in r[0].reason
        assert node.core.core.cfg.period_s == period                  # the refused one changed nothing
        assert node.get_parameter(f'{variant}.period_s').value == period
    finally:
        node.destroy_node()


def test_a_change_of_another_parameter_keeps_the_controller_state(rclpy_context):
    """Re-configuring with the same controller settings (e.g. the gamma limits) keeps the
    running controller (its filters and integrators) instead of starting a new one."""
    from traj_ctrl_node.node import TrajCtrlNode
    node = TrajCtrlNode(context=rclpy_context,
                        parameter_overrides=_overrides('traj_ctrl_node', variant='ndi'))
    try:
        core = node.core.core
        r = node.set_parameters([Parameter('gamma_max_deg', value=6.0)])
        assert r[0].successful, r[0].reason
        assert node.core.core is core
        assert node.core.gamma_max == pytest.approx(0.10471975511965977)
        r = node.set_parameters([Parameter('ndi.omega_y', value=0.3)])
        assert r[0].successful and node.core.core is not core
    finally:
        node.destroy_node()


@pytest.mark.parametrize('node_name, name, good, bad, reason', [
    ('cmd_transform_node', 'limits.bank_max_rad', 0.5, -1.0, 'bank_max_rad'),
    ('cmd_transform_node', 'limits.nz_max', 2.2, float('nan'), 'nz_max'),
    ('inner_loop_node', 'limits.aileron_max', 0.3, -0.3, 'aileron_max'),
])
def test_limits_of_other_nodes_at_run_time(rclpy_context, node_name, name, good, bad, reason):
    import importlib
    module, cls = NODES[node_name]
    node_cls = getattr(importlib.import_module(module), cls)
    node = node_cls(context=rclpy_context, parameter_overrides=_overrides(node_name))
    try:
        r = node.set_parameters([Parameter(name, value=good)])
        assert r[0].successful, r[0].reason
        r = node.set_parameters([Parameter(name, value=bad)])
        assert not r[0].successful and reason in r[0].reason
        assert node.get_parameter(name).value == good
    finally:
        node.destroy_node()
