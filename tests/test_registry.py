"""The one registry (autoflight_common.registry): docs/interfaces.md names what it names, every
node module is a declaration over it, and every consumer reads it."""
import importlib
import os
import re

import pytest

from autoflight_common import registry

DOCS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), 'docs')


def _doc_topics():
    rows = {}
    with open(os.path.join(DOCS, 'interfaces.md')) as f:
        for line in f:
            m = re.match(r'^\| `([a-z_][^`]*)` \| ([a-z_]+/[A-Za-z0-9]+) \|', line)
            if m:
                rows[m.group(1)] = m.group(2)
    return rows


def test_every_registry_topic_is_in_the_interface_table_with_its_type():
    doc = _doc_topics()
    for key, t in registry.TOPICS.items():
        assert t.name in doc, f'{key} {t.name} is not in docs/interfaces.md'
        pkg, _, name = t.type.split('/')
        assert doc[t.name] == f'{pkg}/{name}', (t.name, doc[t.name], t.type)


def test_every_input_and_output_names_a_registry_topic_and_every_node_set_is_known():
    for spec in registry.NODES.values():
        for x in spec.inputs + spec.outputs:
            assert x.topic in registry.TOPICS, (spec.name, x)
        assert len({i.key for i in spec.inputs}) == len(spec.inputs), spec.name
    assert registry.lockstep_order(registry.FLY_NODES)[0] == 'plant_sim_node'
    order = registry.lockstep_order(registry.STEP_NODES)
    assert order.index('step_command_node') < order.index('inner_loop_node')
    with pytest.raises(ValueError, match='unknown node'):
        registry.lockstep_order(['plant_sim_node', 'no_such_node'])


def test_same_stamp_inputs_come_from_nodes_earlier_in_the_lockstep_order():
    """The headless loop runs the nodes in the registry's order: an input of the same stamp
    must be published by a node before its consumer (a next-stamp output may come after)."""
    for names in (registry.FLY_NODES, registry.STEP_NODES):
        order = registry.lockstep_order(names)
        producer = {}
        for n in order:
            for o in registry.NODES[n].outputs:
                if not o.next_stamp:
                    producer.setdefault(o.topic, n)
        for n in order:
            for i in registry.NODES[n].inputs:
                p = producer.get(i.topic)
                if p is not None and n != 'plant_sim_node':
                    assert order.index(p) < order.index(n), (n, i.key, p)


def test_modes_dependent_wiring_follows_the_parameter():
    ap = registry.NODES['autopilot_node']
    ins, opt = ap.triggers({'modes': True})
    assert 'mode' in ins and opt == ('mode',)
    ins, opt = ap.triggers({'modes': False})
    assert 'mode' not in ins and opt == ()
    assert set(ap.outputs_for({'modes': False})) == {'thr'}
    ct = registry.NODES['cmd_transform_node']
    assert set(ct.triggers({})[1]) == {'u', 'mode'}          # modes default: true
    assert ct.triggers({'modes': False})[1] == ()
    # system automation's own `modes` section is not the flag: its wiring does not depend on it
    sa = registry.NODES['system_automation_node']
    assert set(sa.triggers({'modes': {'airspeed_kt': 90.0}})[0]) == {'odom', 'imu', 'air', 'traj', 'u'}


@pytest.mark.graph
def test_node_modules_are_declarations_over_the_registry():
    from autoflight_bringup import graph
    from autoflight_common.ros.node_base import ObserverNode, StepNode
    assert graph.NODES == {n: (s.module, s.cls) for n, s in registry.NODES.items()}
    for name, spec in registry.NODES.items():
        cls = getattr(importlib.import_module(spec.module), spec.cls)
        step = spec.step_class()
        if name == 'plant_sim_node':
            assert hasattr(step, 'output_msgs') and hasattr(step, 'step_msg')
            continue
        if not spec.lockstep:           # an observer outside the lockstep (gcs_link_node)
            assert issubclass(cls, ObserverNode) and cls.SPEC is spec, name
            assert callable(getattr(step, 'on_input', None)), name
            assert name not in registry.lockstep_order(registry.NODES)
            continue
        assert issubclass(cls, StepNode) and cls.SPEC is spec, name
        assert cls.OUTER == spec.outer
        assert callable(getattr(step, 'on_msgs', None)), name
    from traj_ctrl_node.step import VARIANTS
    from autoflight_bringup.fly_experiment import CONTROLLERS, LOG_TOPICS
    assert VARIANTS == CONTROLLERS == registry.CONTROLLER_VARIANTS
    assert {t for _, t in LOG_TOPICS.values()} <= {t.name for t in registry.TOPICS.values()}
