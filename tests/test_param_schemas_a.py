"""The declared parameters (autoflight_common.schema) of plant_sim_node, inner_loop_node,
step_command_node and cmd_transform_node (ROS-free, fast): every aircraft file and every
override the bringup writes validates, each parameter says what it is, a misspelt name or a
wrong type is reported, and the declared defaults are the ones the cores use."""
import ast
import glob
import math
import os

import pytest
import yaml

from autoflight_bringup import config
from autoflight_common.params import flatten, load_params_files, nest
from autoflight_common.registry import FLY_NODES, NODES
from autoflight_common.schema import NO_DEFAULT

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
CONFIG = os.path.join(ROOT, 'src', 'autoflight_bringup', 'config')
PLANS = os.path.join(ROOT, 'src', 'autoflight_bringup', 'plans')
MINE = ('plant_sim_node', 'inner_loop_node', 'step_command_node', 'cmd_transform_node')
YAMLS = sorted(glob.glob(os.path.join(CONFIG, '*.yaml')))


def _sections():
    """(file name, node, its ros__parameters) of every section of these nodes in the files."""
    out = []
    for path in YAMLS:
        with open(path) as f:
            data = yaml.safe_load(f) or {}
        for node in MINE:
            sec = (data.get(node) or {}).get('ros__parameters')
            if sec is not None:
                out.append(pytest.param(node, sec, id=f'{os.path.basename(path)}:{node}'))
    return out


def schema(node):
    return NODES[node].schema()


def problems(node, dotted):
    return schema(node).check(dotted)[1]


@pytest.mark.parametrize('node', MINE)
def test_every_parameter_says_what_it_is(node):
    s = schema(node)
    assert s.node == node
    for p in s.params:
        assert p.description.strip(), p.name
        assert '\n' not in p.description, p.name
        assert isinstance(p.unit, str), p.name
        if p.default is not NO_DEFAULT:             # a default passes its own check
            if not (isinstance(p.default, float) and math.isinf(p.default)):
                assert p.coerce(p.default) == p.default, p.name


def test_the_plant_never_reconfigures_so_all_its_parameters_are_read_only():
    assert all(p.read_only for p in schema('plant_sim_node').params)


@pytest.mark.parametrize('node, section', _sections())
def test_every_aircraft_file_section_validates(node, section):
    assert problems(node, flatten(section)) == []


def test_every_aircraft_file_has_the_sections():
    got = {(p.values[0], p.id.split(':')[0]) for p in _sections()}
    for path in YAMLS:
        f = os.path.basename(path)
        if f.endswith('_inner_loop.yaml'):
            assert ('inner_loop_node', f) in got
        else:
            assert all((n, f) in got for n in MINE), f


@pytest.mark.parametrize('aircraft', config.available_aircraft())
@pytest.mark.parametrize('node', MINE)
def test_the_merged_aircraft_files_validate(aircraft, node):
    p = load_params_files([str(f) for f in config.aircraft_files(aircraft)], node)
    assert problems(node, flatten(p)) == []


class _Written(Exception):
    pass


def _written_overrides(monkeypatch, run):
    """{node: dotted parameters} of the overrides file a run writes (stopped right after)."""
    real = config.write_overrides
    out = {}

    def capture(path, overrides, sim_time_nodes):
        real(path, overrides, sim_time_nodes)
        for node in MINE:
            out[node] = flatten(load_params_files([path], node))
        raise _Written
    monkeypatch.setattr(config, 'write_overrides', capture)
    with pytest.raises(_Written):
        run()
    return out


FLY_CASES = {
    'default': dict(),
    'wind_turbulence': dict(wind_kt=15.0, wind_from_deg=250.0, turbulence='light', seed=3),
    'realtime': dict(clock='realtime', nodes='single'),
    'faults_outer_rate': dict(nodes='single', outer_rate_hz=50.0,
                              inject=['drop:plant_sim_node@50+1', 'nan:inner_loop_node@20+1']),
    'floor': dict(nodes='single', max_sim_s=10.0,        # benchmarks/run.py --floor
                  extra_overrides={n: {'floor': True} for n in FLY_NODES}),
    'c172p': dict(aircraft='c172p'),
    'c310': dict(aircraft='c310', airspeed_kt=120.0),
}


@pytest.mark.parametrize('case', sorted(FLY_CASES))
def test_the_fly_overrides_validate(case, tmp_path, monkeypatch):
    from autoflight_bringup.fly_experiment import run_fly
    kw = dict(nodes='none', record=False)
    kw.update(FLY_CASES[case])
    written = _written_overrides(monkeypatch, lambda: run_fly(
        os.path.join(PLANS, 'triangle.yaml'), str(tmp_path), **kw))
    assert 'initial.airspeed_kt' in written['plant_sim_node']
    for node, dotted in written.items():
        assert problems(node, dotted) == [], node


@pytest.mark.parametrize('axis, amplitude', [('roll', 30.0), ('nz', 0.3)])
def test_the_step_overrides_validate(axis, amplitude, tmp_path, monkeypatch):
    from autoflight_bringup.step_experiment import run_step
    written = _written_overrides(monkeypatch, lambda: run_step(
        axis, amplitude, 90.0, nodes='none', out_dir=str(tmp_path)))
    assert written['step_command_node']['step.axis'] == axis
    for node, dotted in written.items():
        assert problems(node, dotted) == [], node


def test_the_parameters_the_tests_give_the_plant_validate():
    # tests/test_lockstep_node.py, tests/test_modes_faults.py
    assert problems('plant_sim_node', {'wait_for_acks': ['/t/ack']}) == []
    assert problems('plant_sim_node', {'resend_timeout_s': 0.2, 'wait_for_acks': ['']}) == []
    # tests/test_runtime_params.py: the good values of a change at run time
    assert problems('cmd_transform_node', {'limits.bank_max_rad': 0.5, 'limits.nz_max': 2.2}) == []
    assert problems('inner_loop_node', {'limits.aileron_max': 0.3}) == []


@pytest.mark.parametrize('node, name, suggestion', [
    ('plant_sim_node', 'rate_hzz', 'rate_hz'),
    ('plant_sim_node', 'wind.turbulance', 'wind.turbulence'),
    ('plant_sim_node', 'initial.airspeed_kts', 'initial.airspeed_kt'),
    ('plant_sim_node', 'aircraft.Cm_alfa', 'aircraft.Cm_alpha'),
    ('plant_sim_node', 'jsbsim.substep', 'jsbsim.substeps'),
    ('inner_loop_node', 'rate_hzz', 'rate_hz'),
    ('inner_loop_node', 'limits.aileron_mx', 'limits.aileron_max'),
    ('inner_loop_node', 'schedule.k_nzz', 'schedule.k_nz'),
    ('inner_loop_node', 'design_speed_kt', 'design_speeds_kt'),
    ('cmd_transform_node', 'limits.nz_mx', 'limits.nz_max'),
    ('cmd_transform_node', 'limits.bank_max_deg', 'limits.bank_max_rad'),
    ('step_command_node', 'step.amplitud', 'step.amplitude'),
    ('step_command_node', 'step.t_back', 'step.t_back_s'),
])
def test_a_misspelt_name_is_reported_with_the_closest_declared_one(node, name, suggestion):
    assert problems(node, {name: 1.0}) == [f'unknown parameter {name} (did you mean {suggestion}?)']


@pytest.mark.parametrize('node, name, value, text', [
    ('plant_sim_node', 'rate_hz', 'fast', 'rate_hz must be a number'),
    ('plant_sim_node', 'rate_hz', True, 'rate_hz must be a number'),
    ('plant_sim_node', 'min_state_subscribers', 1.5, 'min_state_subscribers must be an integer'),
    ('plant_sim_node', 'wait_for_acks', '/autoflight/ack', 'wait_for_acks must be a list of strings'),
    ('plant_sim_node', 'initial.align_course_with_gust', 1, 'must be true or false'),
    ('plant_sim_node', 'backend', 'xplane', 'backend must be one of native, jsbsim'),
    ('plant_sim_node', 'wind.turbulence', 'strong', 'wind.turbulence must be one of'),
    ('plant_sim_node', 'jsbsim.aircraft', 'b747', 'jsbsim.aircraft must be one of c172p, c310'),
    ('plant_sim_node', 'aircraft.Cm_alpha', 0.5, 'aircraft.Cm_alpha must be <= 0'),
    ('inner_loop_node', 'schedule.cas_kt', [60.0, 'x'], 'schedule.cas_kt must be a list of numbers'),
    ('inner_loop_node', 'schedule.k_nz', 0.5, 'schedule.k_nz must be a list of numbers'),
    ('inner_loop_node', 'limits.aileron_max', -0.3, 'limits.aileron_max must be >= 0'),
    ('inner_loop_node', 'rate_hz', 0.0, 'rate_hz must be >= 0.001'),
    ('cmd_transform_node', 'limits.nz_max', 'high', 'limits.nz_max must be a number'),
    ('cmd_transform_node', 'limits.nz_max', float('nan'), 'limits.nz_max must be finite'),
    ('cmd_transform_node', 'modes', 'yes', 'modes must be true or false'),
    ('step_command_node', 'step.axis', 'yaw', 'step.axis must be one of roll, nz'),
    ('step_command_node', 'step.amplitude', '30', 'step.amplitude must be a number'),
])
def test_a_wrong_value_is_reported(node, name, value, text):
    got = problems(node, {name: value})
    assert len(got) == 1 and text in got[0], got


def test_every_problem_at_once():
    got = problems('cmd_transform_node', {'limits.nz_mx': 2.0, 'limits.bank_max_rad': 'x',
                                          'outer_rate_hz': 50})
    assert len(got) == 2


def _da42(node):
    return load_params_files([str(f) for f in config.aircraft_files('da42')], node)


def _with_defaults(node, given_nested):
    """What the node's core gets once the node declares its schema: the declared defaults and
    the given values."""
    return nest(schema(node).declared(flatten(given_nested)))


def test_the_plant_defaults_are_the_cores():
    from plant_sim_node.step import PlantSimStep
    aircraft = {'aircraft': _da42('plant_sim_node')['aircraft']}
    bare = PlantSimStep(aircraft)
    D = schema('plant_sim_node').default
    assert bare.rate_hz == D('rate_hz') and bare.max_sim_s == D('max_sim_s')
    assert bare.backend == D('backend') and bare.floor == D('floor')
    assert bare.alt == D('initial.alt_m')
    assert bare.origin_deg == (D('origin.lat_deg'), D('origin.lon_deg'))
    assert bare.plant.wind.turbulence == D('wind.turbulence')
    full = PlantSimStep(_with_defaults('plant_sim_node', aircraft))
    assert full.output_msgs() == bare.output_msgs()
    for _ in range(3):
        bare.step(None)
        full.step(None)
    assert full.output_msgs() == bare.output_msgs()


def test_the_jsbsim_section_declares_the_jsbsim_plants_parameters():
    from plant_sim_node.jsbsim_plant import _DEFAULTS
    s = schema('plant_sim_node')
    names = {p.name.split('.', 1)[1] for p in s.params if p.name.startswith('jsbsim.')}
    assert names == set(_DEFAULTS) | {'aircraft', 'wingspan_m'}
    for k, v in _DEFAULTS.items():
        assert s.default(f'jsbsim.{k}') == v


def test_the_jsbsim_plant_with_the_declared_defaults_is_the_same():
    pytest.importorskip('jsbsim')
    from plant_sim_node.step import PlantSimStep
    given = {'backend': 'jsbsim', 'jsbsim': {'aircraft': 'c172p'}}
    bare = PlantSimStep(given)
    full = PlantSimStep(_with_defaults('plant_sim_node', given))
    assert full.plant.m.p == bare.plant.m.p
    # (JSBSim's trim is not bit-reproducible in one process: its cached model, ~1e-15)
    for k in ('theta', 'alpha', 'elevator', 'aileron', 'rudder', 'throttle', 'mass_kg'):
        assert getattr(full.trim, k) == pytest.approx(getattr(bare.trim, k), abs=1e-9), k


def test_the_inner_loop_defaults_are_the_cores():
    from inner_loop_node.control import InnerLoopLimits
    from inner_loop_node.step import InnerLoopStep
    given = {'schedule': load_params_files([os.path.join(CONFIG, 'da42_inner_loop.yaml')],
                                           'inner_loop_node')['schedule']}
    bare = InnerLoopStep(given)
    D = schema('inner_loop_node').default
    assert bare.core.dt == 1.0 / D('rate_hz')
    assert bare.core.limits == InnerLoopLimits()
    full = InnerLoopStep(_with_defaults('inner_loop_node', given))
    assert full.core.limits == bare.core.limits and full.core.dt == bare.core.dt


def test_the_command_transform_defaults_are_the_cores():
    from cmd_transform_node.step import CmdTransformStep
    from cmd_transform_node.transform import CommandTransformConfig
    bare = CmdTransformStep({})
    assert bare.core.config == CommandTransformConfig()
    assert CmdTransformStep(_with_defaults('cmd_transform_node', {})).core.config == bare.core.config
    spec = NODES['cmd_transform_node']          # the wiring's default: the modes
    assert spec.triggers({}) == spec.triggers({'modes': schema('cmd_transform_node').default('modes')})


def test_the_step_command_defaults_are_the_cores():
    from autoflight_bringup.step_command import StepCommandStep, StepConfig
    bare = StepCommandStep({})
    assert bare.core.cfg == StepConfig()
    assert StepCommandStep(_with_defaults('step_command_node', {})).core.cfg == bare.core.cfg


def _reads(path):
    """(name, default node or None) of every num/get(p, 'name'[, default]) call of a module."""
    with open(path) as f:
        tree = ast.parse(f.read())
    out = []
    for n in ast.walk(tree):
        if (isinstance(n, ast.Call) and isinstance(n.func, ast.Name) and n.func.id in ('num', 'get')
                and len(n.args) >= 2 and isinstance(n.args[1], ast.Constant)):
            out.append((n.args[1].value, n.args[2] if len(n.args) > 2 else None))
    return out


@pytest.mark.parametrize('module', ['step.py', 'node.py'])
def test_every_parameter_the_plant_reads_is_declared_with_its_default_written_once(module):
    s = schema('plant_sim_node')
    reads = _reads(os.path.join(ROOT, 'src', 'plant_sim_node', 'plant_sim_node', module))
    assert len(reads) > 5
    for name, default in reads:
        p = s.find(name)
        if p is None:                               # a section (aircraft, jsbsim)
            assert any(q.name.startswith(name + '.') for q in s.params), name
            continue
        if p.default is not NO_DEFAULT and not p.is_list:
            # the schema's default, not a second literal
            assert not isinstance(default, ast.Constant), name
