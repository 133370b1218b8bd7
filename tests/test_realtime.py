"""--clock realtime: the plant's timing report, the start that waits for every subscriber of the
state, SCHED_FIFO for the deadline's path, and the real-time graph in node processes."""
import os
import random

import pytest

from autoflight_common import registry
from autoflight_bringup.fly_experiment import REALTIME_PATH, run_fly

HERE = os.path.dirname(os.path.abspath(__file__))
PLAN = os.path.join(HERE, 'plans', 'short_turn_climb.yaml')


def test_timing_summary_is_the_sorted_definition():
    from plant_sim_node.node import RealtimeStats
    rng = random.Random(3)
    st = RealtimeStats()
    lat = [rng.uniform(0.5e-3, 9e-3) for _ in range(2345)]
    for x in lat:
        st.answered(x)
    idx = [st.missed(0.01 * k, 1e-4 * k) for k in range(30)]
    st.late(3, 0.0123)
    st.late(25, 0.5)                                # not recorded: ignored
    s = st.summary()
    srt = sorted(lat)
    assert s['latency_ms']['p50'] == pytest.approx(1e3 * srt[int(0.5 * len(srt))], abs=0)
    assert s['latency_ms']['p99'] == pytest.approx(1e3 * srt[int(0.99 * len(srt))], abs=0)
    assert s['latency_ms']['max'] == pytest.approx(1e3 * srt[-1], abs=0)
    assert s['deadline_misses'] == 30 and s['steps'] == 2345 + 30
    # the first MAX_MISS_STAMPS stamps of the misses, to tell a burst from scattered ones
    n = RealtimeStats.MAX_MISS_STAMPS
    assert s['deadline_miss_t_s'] == [round(0.01 * k, 3) for k in range(n)]
    assert idx == list(range(n)) + [-1] * (30 - n)
    assert s['deadline_miss_tick_late_ms'] == [round(0.1 * k, 2) for k in range(n)]
    assert s['deadline_miss_answer_ms'] == [None] * 3 + [12.3] + [None] * (n - 4)
    one = RealtimeStats()
    one.answered(2e-3)
    assert one.summary()['latency_ms'] == {'p50': 2.0, 'p99': 2.0, 'max': 2.0}
    empty = RealtimeStats().summary()['latency_ms']
    assert all(v != v for v in empty.values())       # nan: nothing answered


def test_subscriptions_of_the_state_follow_the_wiring():
    nodes = [n for n in registry.FLY_NODES if n != 'plant_sim_node']
    n_odom = registry.subscriptions('odom', {n: {} for n in nodes})
    takes = [n for n in nodes if any(i.topic == 'odom' for i in registry.NODES[n].triggers({})[0].values())]
    # every consumer of the truth's state, and system automation's first-state subscription
    assert n_odom == len(takes) + 1 and 'inner_loop_node' in takes
    # on the navigation solution the controllers take nav_odom: only the sensor models (and what
    # still watches the truth) take the plant's
    nav = {n: {'state_source': 'navigation'} for n in nodes}
    nav.update({n: {} for n in registry.SENSING_NODES})
    assert registry.subscriptions('odom', nav) < n_odom + len(registry.SENSING_NODES)
    assert registry.subscriptions('nav_odom', nav) >= 4
    assert registry.subscriptions('act', {'inner_loop_node': {}}) == 1


@pytest.mark.serial
def test_realtime_graph_in_node_processes(tmp_path, capfd):
    """The real-time graph as `autoflight fly --clock realtime` runs it: the plant waits for every
    subscriber of its state before its warm-up and its wall clock, the deadline's path runs at
    SCHED_FIFO where the OS permits it (said on stderr either way), and it flies."""
    res = run_fly(PLAN, str(tmp_path), nodes='processes', max_sim_s=4.0, record=False,
                  clock='realtime', plots=False)
    err = capfd.readouterr().err
    assert 'autoflight: real-time scheduling: ' in err
    line = next(x for x in err.splitlines() if 'real-time scheduling' in x)
    assert ('SCHED_FIFO 50' in line and all(n in line for n in ('plant_sim_node', 'inner_loop_node'))) \
        or 'SCHED_FIFO refused' in line, line
    assert res['rt_priority'] == 50 and res['failure'] is None
    with open(tmp_path / 'logs' / 'plant_sim_node.log') as f:
        log = f.read()
    # it started on every subscriber it was told of, not on the 20 s time-out
    assert 'starting with' not in log, log
    assert res['wall_time_s'] < 60.0
    assert res['plant_steps'] >= 300 and 0 <= res['deadline_misses'] <= res['plant_steps']
    assert len(res['deadline_miss_t_s']) == min(res['deadline_misses'], 20)
    assert len(res['deadline_miss_tick_late_ms']) == len(res['deadline_miss_answer_ms']) \
        == len(res['deadline_miss_t_s'])
    assert 0.0 <= res['tick_late_max_ms'] < 1e3 * res['wall_time_s']
    assert [h['mode'] for h in res['mode_history']] == ['waypoint_nav'], res['mode_history']
    # the warm-up's steps are not counted: the wall clock starts when the loop is closed
    assert res['plant_steps'] <= 400 - 9
    assert set(REALTIME_PATH) >= {'plant_sim_node', 'inner_loop_node'}


def test_rt_priority_is_checked(tmp_path):
    for bad in (-1, 100, 1.5, 'high'):
        with pytest.raises(ValueError, match='--rt-priority'):
            run_fly(PLAN, str(tmp_path / 'x'), clock='realtime', rt_priority=bad)
