"""Isolation of node graphs (issue 13): the nodes die with `autoflight`, each run has a ROS domain
of its own, and a node says so when it receives a stamp of another run."""
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from autoflight_bringup import domain
from autoflight_bringup.fly_experiment import NODES as FLY_NODES

pytestmark = pytest.mark.graph
HERE = os.path.dirname(os.path.abspath(__file__))
PLAN = os.path.join(HERE, 'plans', 'short_turn_climb.yaml')
FLY = [sys.executable, '-m', 'autoflight_bringup.cli', 'fly', PLAN, '--no-plots']


def _env(**extra):
    """The tests' environment without their session's ROS domain: each run takes a free one."""
    env = {k: v for k, v in os.environ.items() if k != domain.ENV}
    env.update(extra, PYTHONUNBUFFERED='1')
    return env


def _children(ppid):
    """Pids of the live (not zombie) processes whose parent is ``ppid``."""
    out = []
    for d in os.listdir('/proc'):
        if not d.isdigit():
            continue
        try:
            with open(f'/proc/{d}/status') as f:
                st = dict(line.split(':', 1) for line in f if ':' in line)
        except OSError:
            continue
        if int(st.get('PPid', '0')) == ppid and not st.get('State', '').strip().startswith('Z'):
            out.append(int(d))
    return out


def _alive(pid):
    try:
        with open(f'/proc/{pid}/status') as f:
            return not any(line.startswith('State:') and 'Z' in line.split()[1] for line in f)
    except OSError:
        return False


def test_sigkill_of_fly_leaves_no_node_running(tmp_path):
    p = subprocess.Popen(FLY + ['--nodes', 'processes', '--max-sim-s', '200', '--no-record',
                                '--out', str(tmp_path / 'run')],
                         env=_env(), stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, start_new_session=True)
    kids = []
    try:
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline and p.poll() is None:
            kids = _children(p.pid)
            if len(kids) >= len(FLY_NODES):
                break
            time.sleep(0.1)
        assert len(kids) == len(FLY_NODES), (kids, p.poll())
        time.sleep(2.0)                       # the nodes are up (and flying)
        assert all(_alive(k) for k in kids)
        os.kill(p.pid, signal.SIGKILL)        # no chance to stop anything
        p.wait(timeout=5.0)
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and any(_alive(k) for k in kids):
            time.sleep(0.1)
        left = [k for k in kids if _alive(k)]
        assert not left, f'node processes {left} outlived their autoflight'
    finally:
        if p.poll() is None:
            p.kill()
            p.wait(timeout=5.0)
        for k in kids:                        # whatever the outcome: nothing is left behind
            if _alive(k):
                try:
                    os.kill(k, signal.SIGKILL)
                except ProcessLookupError:
                    pass
        p.stderr.close()


def _deviations(out):
    m = json.loads((out / 'metrics.json').read_text())
    return {k: (m[k]['max_abs'], m[k]['rms']) for k in ('lateral_deviation_m', 'vertical_deviation_m')}


@pytest.mark.slow
def test_two_flights_at_once_fly_as_each_alone(tmp_path):
    """Two graphs on one machine at the same time, each in its own ROS domain: each flies what
    the headless loop (bit-identical to a graph alone) flies."""
    args = ['--max-sim-s', '15', '--wind-kt', '15', '--wind-from-deg', '250', '--no-record']
    runs = [subprocess.Popen(FLY + args + ['--nodes', 'single', '--out', str(tmp_path / n)],
                             env=_env(), stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, start_new_session=True)
            for n in ('a', 'b')]
    try:
        alone = subprocess.run(FLY + args + ['--nodes', 'none', '--out', str(tmp_path / 'alone')],
                               env=_env(), capture_output=True, text=True, timeout=120)
        assert alone.returncode == 0, alone.stderr[-2000:]
        errs = []
        for p in runs:
            _, err = p.communicate(timeout=150)
            assert p.returncode == 0, err[-2000:]
            errs.append(err)
    finally:
        for p in runs:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(timeout=5.0)
    used = [[line for line in e.splitlines() if line.startswith('autoflight: ROS domain ')]
            for e in errs]
    assert all(len(u) == 1 for u in used), used
    assert used[0] != used[1], used                 # each run had its own domain
    assert not any('another graph' in e for e in errs)
    ref = _deviations(tmp_path / 'alone')
    assert ref['lateral_deviation_m'][0] > 0.1      # a flight with something to compare
    assert _deviations(tmp_path / 'a') == ref
    assert _deviations(tmp_path / 'b') == ref


# -- the domain allocator (ROS-free) ---------------------------------------------------------

def test_two_allocations_get_different_domains(tmp_path):
    with domain.acquire(directory=str(tmp_path)) as a, domain.acquire(directory=str(tmp_path)) as b:
        assert a.domain != b.domain
        assert {a.domain, b.domain} <= set(domain.DOMAINS)
        c_domain = a.domain
    with domain.acquire(directory=str(tmp_path)) as c:   # released: free again
        assert c.domain == c_domain


def test_a_free_domain_is_found_past_the_held_ones(tmp_path):
    held = [domain.acquire(directory=str(tmp_path), domains=range(5, 8)) for _ in range(3)]
    try:
        assert sorted(h.domain for h in held) == [5, 6, 7]
        with pytest.raises(domain.DomainError, match='no free ROS domain in 5..7'):
            domain.acquire(directory=str(tmp_path), domains=range(5, 8))
    finally:
        for h in held:
            h.release()


def test_an_explicit_domain_held_by_another_process_is_refused(tmp_path):
    holder = subprocess.Popen(
        [sys.executable, '-c', 'import sys; from autoflight_bringup import domain; '
         f'lock = domain.acquire(141, directory={str(tmp_path)!r}); print("held", flush=True); '
         'sys.stdin.read()'],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == 'held'
        with pytest.raises(domain.DomainError) as e:
            domain.acquire_for_run({'ROS_DOMAIN_ID': '141'}, directory=str(tmp_path))
        msg = str(e.value)
        assert '\n' not in msg and 'ROS domain 141' in msg and 'another autoflight run' in msg
        # a free one is still there without ROS_DOMAIN_ID, and 141 is not it
        with domain.acquire_for_run({}, directory=str(tmp_path)) as free:
            assert free.domain != 141 and not free.explicit
    finally:
        holder.stdin.close()
        holder.wait(timeout=10)
    with domain.acquire_for_run({'ROS_DOMAIN_ID': ' 141 '}, directory=str(tmp_path)) as lock:
        assert lock.domain == 141 and lock.explicit     # the holder has died: the lock is gone


@pytest.mark.parametrize('value', ['abc', '-1', '233', '1.5'])
def test_an_invalid_ros_domain_id_is_refused(value):
    with pytest.raises(domain.DomainError, match='ROS_DOMAIN_ID'):
        domain.requested({'ROS_DOMAIN_ID': value})
    assert domain.requested({'ROS_DOMAIN_ID': ''}) is None


def test_fly_refuses_a_domain_another_run_holds(tmp_path):
    """`autoflight fly` with ROS_DOMAIN_ID of another run's domain: exit 2, one line naming it."""
    lock_dir = tmp_path / 'locks'
    lock_dir.mkdir()
    with domain.acquire(domain=173, directory=str(lock_dir)):
        p = subprocess.run(FLY + ['--nodes', 'single', '--max-sim-s', '5', '--no-record',
                                  '--out', str(tmp_path / 'run')],
                           env=_env(ROS_DOMAIN_ID='173', AUTOFLIGHT_LOCK_DIR=str(lock_dir)),
                           capture_output=True, text=True, timeout=60)
    assert p.returncode == 2, p.stderr[-2000:]
    err = [line for line in p.stderr.splitlines() if line.startswith('autoflight: error')]
    assert len(err) == 1 and 'ROS domain 173' in err[0], p.stderr[-2000:]


# -- a stamp of another run ----------------------------------------------------------------

def test_a_node_says_once_that_an_input_is_not_of_its_run(rclpy_context):
    import rclpy
    from autoflight_common.ros import qos
    from autoflight_common.ros.node_base import LockstepNode
    from autoflight_common.ros.time import ns_to_stamp
    from nav_msgs.msg import Odometry
    from autoflight_bringup.graph import make_executor_for

    class Once(LockstepNode):
        def __init__(self, **kw):
            self.steps = []
            super().__init__('isolation_test_node', {'odom': (Odometry, '/iso_test/odom')}, **kw)

        def on_step(self, stamp_ns, msgs):
            self.steps.append(stamp_ns)

    said = []

    class Log:
        def warning(self, m):
            said.append(m)
        info = error = debug = warning

    node = Once(context=rclpy_context)
    node.get_logger = lambda: Log()
    other = rclpy.create_node('isolation_test_pub', context=rclpy_context)
    ex = make_executor_for(rclpy_context)
    try:
        pub = other.create_publisher(Odometry, '/iso_test/odom', qos.STREAM)
        ex.add_node(node)
        ex.add_node(other)
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and pub.get_subscription_count() < 1:
            ex.spin_once(timeout_sec=0.05)
        ms = 1_000_000
        for st in (1000 * ms, 2000 * ms, 2000 * ms, 500 * ms, 3000 * ms, 700 * ms, 4000 * ms):
            m = Odometry()
            m.header.stamp = ns_to_stamp(st)
            pub.publish(m)
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and (not node.steps or node.steps[-1] != 4000 * ms):
            ex.spin_once(timeout_sec=0.05)
    finally:
        ex.shutdown()
        node.destroy_node()
        other.destroy_node()
    assert node.steps == [1000 * ms, 2000 * ms, 3000 * ms, 4000 * ms]   # 2 s again: a re-send
    foreign = [m for m in said if 'another graph' in m]
    assert foreign == ["input odom on /iso_test/odom has stamp t=0.50 s older than this run's "
                       't=2.00 s: another graph on this ROS domain? (ignored; 1 publisher of '
                       '/iso_test/odom)'], said                  # once: not again for 0.7 s


def test_a_node_that_hangs_in_its_teardown_still_ends():
    """node_base's stop watchdog: once the context is shut down (what rclpy's SIGINT/SIGTERM
    handlers do), a process stuck afterwards (as in a middleware teardown that hangs) ends
    within the grace time, status 1, saying so."""
    code = ('import time, rclpy\n'
            'from autoflight_common.ros.node_base import _stop_watchdog\n'
            'ctx = rclpy.Context(); rclpy.init(context=ctx)\n'
            '_stop_watchdog(ctx, "hung_node", 0.5)\n'
            'rclpy.shutdown(context=ctx)\n'
            'time.sleep(60)\n')
    t0 = time.monotonic()
    r = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=30)
    assert r.returncode == 1 and time.monotonic() - t0 < 20.0
    assert 'hung_node: still stopping 0.5 s after the shutdown: exiting' in r.stderr
