"""The declared parameters (autoflight_common.schema) of traj_gen_node, traj_ctrl_node,
autopilot_node and system_automation_node, ROS-free (no node, no rclpy.init): every aircraft
file's section and every override the runners write validates, each parameter is described, a
misspelt name gets its did-you-mean, a wrong type is reported, and the defaults are the cores'
(a step built from the declared defaults is the step built without them)."""
import glob
import math
import os
import sys

import pytest
import yaml

from autoflight_common.params import flatten, nest
from autoflight_common.registry import NODES
from autoflight_common.schema import ROS_OWN

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONFIG = os.path.join(ROOT, 'src', 'autoflight_bringup', 'config')
TRIANGLE = os.path.join(ROOT, 'src', 'autoflight_bringup', 'plans', 'triangle.yaml')
B_NODES = ('traj_gen_node', 'traj_ctrl_node', 'autopilot_node', 'system_automation_node')
AIRCRAFT = ('c172p', 'c310', 'da42')
#: what a step needs beyond the defaults
REQUIRED = {'traj_gen_node': {'plan_file': TRIANGLE},
            'autopilot_node': {'autothrust.kp': 0.27, 'autothrust.ki': 0.05}}


def schema(node):
    return NODES[node].schema()


def _sections():
    """(file name, node) of every node section of ours in the config files."""
    out = []
    for path in sorted(glob.glob(os.path.join(CONFIG, '*.yaml'))):
        with open(path) as f:
            data = yaml.safe_load(f) or {}
        out += [(os.path.basename(path), n) for n in B_NODES
                if (data.get(n) or {}).get('ros__parameters')]
    return out


SECTIONS = _sections()


def test_every_aircraft_has_a_section_of_each_node():
    for ac in AIRCRAFT:
        assert {n for f, n in SECTIONS if f == f'{ac}.yaml'} == set(B_NODES)


@pytest.mark.parametrize('fname, node', SECTIONS)
def test_config_file_sections_validate(fname, node):
    with open(os.path.join(CONFIG, fname)) as f:
        sec = yaml.safe_load(f)[node]['ros__parameters']
    _, problems = schema(node).check(flatten(sec))
    assert problems == []


@pytest.mark.parametrize('node', B_NODES)
def test_every_parameter_is_described(node):
    s = schema(node)
    assert s.node == node
    for p in s.params:
        assert isinstance(p.description, str) and p.description.strip(), p.name
        assert '\n' not in p.description, p.name
        assert isinstance(p.unit, str), p.name
        if p.default is not None and '*' not in p.name:
            p.coerce(p.default)                 # a default passes its own checks


# --------------------------------------------------------------- the runners' overrides
class _Written(Exception):
    pass


@pytest.fixture
def written(monkeypatch):
    """The overrides a runner writes (config.write_overrides), the run stopped there (the
    runner modules import the message packages: nothing starts, nothing is initialised)."""
    pytest.importorskip('rclpy')
    from autoflight_bringup import config
    got = []

    def capture(path, overrides, sim_time_nodes):
        got.append({n: dict(flatten(p), **({'use_sim_time': True} if n in sim_time_nodes else {}))
                    for n, p in overrides.items()})
        raise _Written
    monkeypatch.setattr(config, 'write_overrides', capture)
    return got


def _check_overrides(over):
    checked = 0
    for node in B_NODES:
        if node in over:
            _, problems = schema(node).check(over[node])
            assert problems == [], (node, over[node])
            checked += 1
    return checked


FLY_CASES = [
    {},
    {'controller': 'pd', 'aircraft': 'c172p', 'airspeed_kt': 100.0},
    {'controller': 'l1', 'outer_rate_hz': 50.0, 'clock': 'realtime',
     'inject': ['nan:traj_gen_node@40+3', 'drop:plant_sim_node@40+1'], 'wind_kt': 20.0},
    {'controller': 'npfg', 'aircraft': 'c310', 'airspeed_kt': 120.0, 'nodes': 'none'},
]


@pytest.mark.parametrize('kw', FLY_CASES)
def test_fly_overrides_validate(written, tmp_path, kw):
    from autoflight_bringup.fly_experiment import run_fly
    with pytest.raises(_Written):
        run_fly(TRIANGLE, str(tmp_path), **kw)
    over = written[0]
    assert _check_overrides(over) == 4
    assert over['traj_ctrl_node']['variant'] == kw.get('controller', 'ndi')
    assert 'modes.airspeed_kt' in over['system_automation_node']


def _benchmark(name):
    sys.path.insert(0, os.path.join(ROOT, 'benchmarks'))
    try:
        import importlib
        return importlib.import_module(name)
    finally:
        sys.path.pop(0)


def test_benchmark_overrides_validate(written, tmp_path):
    from autoflight_bringup.fly_experiment import NODES as FLY_NODES, run_fly
    paper = _benchmark('paper')
    extras = [e for *_, e in paper.RUNS if e]
    extras.append({n: {'floor': True} for n in FLY_NODES})                   # run.py --floor
    for extra in extras:
        with pytest.raises(_Written):
            run_fly(TRIANGLE, str(tmp_path), extra_overrides=extra)
    # make compare's controller variants (campaign specs: the tuned periods), as a flight
    # of the campaign applies them (campaign.run.fly_kwargs)
    from autoflight_bringup.campaign.run import fly_kwargs
    from autoflight_bringup.campaign.spec import spec_from_dict
    compare = _benchmark('compare')
    cs = spec_from_dict(compare.comparison_spec({'triangle': TRIANGLE}, compare.WINDS[1:2], 1,
                                                'none', {'l1': 12.0, 'npfg': 8.0}))
    rows = [r for r in cs.rows() if r['controller'] in ('l1_tuned', 'npfg_tuned')]
    info = {'max_sim_s': None, 'log_rate_hz': 20.0, 'variants': cs.variants}
    for r in rows:
        with pytest.raises(_Written):
            run_fly(TRIANGLE, str(tmp_path / r['controller']), **fly_kwargs(r, info))
    assert len(written) == len(extras) + 2
    for over in written:
        assert _check_overrides(over) == 4
    assert written[-1]['traj_ctrl_node']['npfg.period_s'] == 8.0


def test_step_overrides_validate(written, tmp_path):
    from autoflight_bringup.step_experiment import run_step
    with pytest.raises(_Written):
        run_step('roll', 30.0, 90.0, nodes='none', out_dir=str(tmp_path))
    over = written[0]
    assert _check_overrides(over) == 1
    assert over['autopilot_node']['modes'] is False


# --------------------------------------------------------------- problems reported
@pytest.mark.parametrize('node, name, meant', [
    ('traj_ctrl_node', 'ndi.omgea_y', 'ndi.omega_y'),
    ('traj_ctrl_node', 'npfg.perod_s', 'npfg.period_s'),
    ('traj_ctrl_node', 'gamma_max', 'gamma_max_deg'),
    ('traj_gen_node', 'generator.turn_rate_dsp', 'generator.turn_rate_dps'),
    ('traj_gen_node', 'plan', 'plan_file'),
    ('autopilot_node', 'autothrust.k_gama_ff', 'autothrust.k_gamma_ff'),
    ('autopilot_node', 'energy_protection.v_s', 'energy_protection.v_s_kt'),
    ('system_automation_node', 'signals.odmo.period_s', 'signals.odom.period_s'),
    ('system_automation_node', 'modes.recover_after', 'modes.recover_after_s'),
])
def test_a_misspelt_name_is_reported_with_the_right_one(node, name, meant):
    _, problems = schema(node).check({name: 1.0})
    assert problems == [f'unknown parameter {name} (did you mean {meant}?)']


@pytest.mark.parametrize('node, name, value, says', [
    ('traj_ctrl_node', 'ndi.omega_y', 'fast', 'ndi.omega_y must be a number'),
    ('traj_ctrl_node', 'variant', 'stanley', 'variant must be one of ndi, pd, ndi_i, l1, npfg'),
    ('traj_ctrl_node', 'ndi.dob_y_model_s', [1.0], 'ndi.dob_y_model_s must have 2 values'),
    ('traj_ctrl_node', 'l1.vertical_variant', 'l1', 'l1.vertical_variant must be one of'),
    ('traj_ctrl_node', 'ndi.reset_on_segment', 1, 'ndi.reset_on_segment must be true or false'),
    ('traj_gen_node', 'plan_file', 3, 'plan_file must be a string'),
    ('traj_gen_node', 'airspeed_limits_kt', 70.0, 'airspeed_limits_kt must be a list of numbers'),
    ('autopilot_node', 'modes', 'yes', 'modes must be true or false'),
    ('autopilot_node', 'cas_cmd_kt', 300.0, 'cas_cmd_kt must be <= 250'),
    ('autopilot_node', 'energy_protection.engines', 1.5, 'energy_protection.engines must be an integer'),
    ('autopilot_node', 'energy_protection.estimator', 'guess',
     'energy_protection.estimator must be one of measured, model'),
    ('system_automation_node', 'engage', 'loiter_hold', 'engage must be one of'),
    ('system_automation_node', 'events', [], 'events must be a string'),
    ('system_automation_node', 'signals.odom.lo', [0.0], 'signals.odom.lo must have 9 values'),
    ('system_automation_node', 'modes.alt_limits_m', 'low', 'modes.alt_limits_m must be a list'),
])
def test_a_wrong_value_is_reported(node, name, value, says):
    _, problems = schema(node).check({name: value})
    assert len(problems) == 1 and problems[0].startswith(says), problems


def test_every_problem_at_once():
    _, problems = schema('traj_ctrl_node').check(
        {'variant': 'ndi', 'ndi.omgea_y': 0.3, 'pd.omega_z': 'x', 'gamma_min_deg': -100.0,
         'use_sim_time': True})
    assert len(problems) == 3


def test_ros_own_names_are_not_declared():
    for node in B_NODES:
        assert not any(schema(node).find(n) for n in ROS_OWN)


# --------------------------------------------------------------- defaults are the cores'
def _step(node, params):
    return NODES[node].step_class()(params)


def _declared(node, flat):
    """The nested parameters a node gets when its schema's defaults are declared as well."""
    s = schema(node)
    return nest(s.declared(s.validate(flat)))


def _ctrl(core):
    """(lateral law's config or None, NDI config) of a trajectory controller core."""
    return getattr(core, 'lat_cfg', None), getattr(core, 'ndi_cfg', None) or core.cfg


def _signals(sa):
    return {n: vars(m) for n, m in sa.monitor.monitors.items()}


def _machine(sa):
    m = sa.machine
    return (m.recover_after_s, m.alt_limits_m, m.airspeed_limits_kt, m.capture_min_m,
            m.capture_tau_s, m.targets)


def _autopilot(ap):
    at = ap.core
    return (ap.cas_cmd_mps, ap.dt, ap.k_gamma_ff, ap.v_ref_mps, ap.modes, at.kp, at.ki,
            at.throttle_min, at.throttle_max, at.rate_limit_ps, at.tau_f, ap.heading_hold.cfg,
            ap.flc.cfg, ap.energy.cfg, ap.alt_ctrl.cfg, ap.gamma_limits)


def _same(node, a, b):
    if node == 'traj_gen_node':
        assert a.core.cfg == b.core.cfg
        assert (a.plan.airspeed_kt, a.plan.waypoints) == (b.plan.airspeed_kt, b.plan.waypoints)
    elif node == 'traj_ctrl_node':
        assert (a.variant, a.gamma_min, a.gamma_max) == (b.variant, b.gamma_min, b.gamma_max)
        assert _ctrl(a.core) == _ctrl(b.core)
    elif node == 'autopilot_node':
        assert _autopilot(a) == _autopilot(b)
    else:
        assert (a.engage, a.events, a.dt) == (b.engage, b.events, b.dt)
        assert _machine(a) == _machine(b)
        assert _signals(a) == _signals(b)


@pytest.mark.parametrize('node', B_NODES)
def test_the_declared_defaults_are_what_the_core_uses(node):
    flat = dict(REQUIRED.get(node, {}))
    _same(node, _step(node, nest(flat)), _step(node, _declared(node, flat)))


@pytest.mark.parametrize('variant', NODES['traj_ctrl_node'].schema().find('variant').choices)
def test_the_declared_gains_of_each_variant_are_the_cores(variant):
    flat = {'variant': variant}
    a, b = _step('traj_ctrl_node', nest(flat)), _step('traj_ctrl_node', _declared('traj_ctrl_node', flat))
    _same('traj_ctrl_node', a, b)


@pytest.mark.parametrize('aircraft', AIRCRAFT)
@pytest.mark.parametrize('node', B_NODES)
def test_an_aircraft_file_with_the_declared_defaults_flies_the_same(aircraft, node):
    from autoflight_bringup import config
    given = config.load_node_params(config.aircraft_files(aircraft), node)
    flat = flatten(given)
    if node == 'traj_gen_node':
        flat['plan_file'] = TRIANGLE            # as autoflight fly --airspeed-kt sets them
        flat['airspeed_kt'] = sum(flat['airspeed_limits_kt']) / 2
    _same(node, _step(node, nest(flat)), _step(node, _declared(node, flat)))


def test_schema_defaults_name_the_cores_constants():
    from autopilot_node.autothrust import Autothrust
    from system_automation_node.modes import ModeMachine
    from system_automation_node.step import SIGNALS
    from traj_ctrl_node.ndi import ControllerConfig
    from traj_gen_node.generator import GeneratorConfig
    tc = _step('traj_ctrl_node', {})
    s = schema('traj_ctrl_node')
    assert tc.variant == s.default('variant')
    assert tc.gamma_min == pytest.approx(math.radians(s.default('gamma_min_deg')))
    assert tc.gamma_max == pytest.approx(math.radians(s.default('gamma_max_deg')))
    assert tc.core.cfg == ControllerConfig()
    tg = _step('traj_gen_node', {'plan_file': TRIANGLE})
    assert tg.core.cfg == GeneratorConfig()
    ap = _step('autopilot_node', nest(REQUIRED['autopilot_node']))
    s = schema('autopilot_node')
    assert ap.cas_cmd_mps == pytest.approx(s.default('cas_cmd_kt') * 0.514444, rel=1e-5)
    at = Autothrust(0.27, 0.05)
    assert (ap.core.throttle_min, ap.core.throttle_max, ap.core.rate_limit_ps, ap.core.tau_f) == \
        (at.throttle_min, at.throttle_max, at.rate_limit_ps, at.tau_f)
    assert ap.alt_ctrl.cfg == ControllerConfig()
    sa = _step('system_automation_node', {})
    s = schema('system_automation_node')
    assert sa.engage == s.default('engage') and sa.events == []
    assert _machine(sa) == _machine(_step('system_automation_node', {'modes': {}}))
    m = ModeMachine()
    assert s.default('modes.alt_limits_m') == list(m.alt_limits_m)
    assert s.default('modes.airspeed_kt') == m.targets['airspeed_kt']
    for name, sig in SIGNALS.items():
        for k, v in sig.items():
            assert s.default(f'signals.{name}.{k}') == v
