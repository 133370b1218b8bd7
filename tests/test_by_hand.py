"""The README's "Starting nodes by hand" commands, run exactly as written (each command its own
process, as in its own terminal), fly: the plant's stamps advance by at least 10 s of sim
time, the state stays finite and the altitude sane; SIGINT stops every process, leaving
nothing in /dev/shm.  Each graph on a private ROS domain (random 200..230, locked for the test as
domain.py locks a run's, so two tests at once never share one; LOCALHOST discovery)."""
import math
import os
import random
import re
import signal
import subprocess
import time
from pathlib import Path

import pytest

from autoflight_bringup import domain as domains

pytestmark = pytest.mark.graph

ROOT = Path(__file__).resolve().parents[1]
SIM_S = 10.0                    # the sim time the plant's stamps must advance by
TIMEOUT_S = 45.0                # wall time for it, start-up included
ASSIGN = re.compile(r'^[A-Za-z_][A-Za-z0-9_]*=\S*$')


def readme_block(tag):
    """(variable assignments, commands) of the README's bash block after ``<!-- by-hand:TAG -->``."""
    text = (ROOT / 'README.md').read_text()
    m = re.search(r'<!-- by-hand:%s -->\s*```bash\n(.*?)```' % re.escape(tag), text, re.S)
    assert m, f'README.md has no block marked <!-- by-hand:{tag} -->'
    lines, cur = [], ''
    for raw in m.group(1).splitlines():
        if raw.rstrip().endswith('\\'):
            cur += raw.rstrip()[:-1] + ' '
            continue
        line = (cur + raw).strip()
        cur = ''
        if line and not line.startswith('#'):
            lines.append(line)
    assigns = [ln for ln in lines if ASSIGN.match(ln)]
    return assigns, [ln for ln in lines if not ASSIGN.match(ln)]


def _quat_roll_deg(q):
    return math.degrees(math.atan2(2 * (q.w * q.x + q.y * q.z), 1 - 2 * (q.x ** 2 + q.y ** 2)))


def _shm_of(pid):
    """The Fast DDS files in /dev/shm a process has mapped or open."""
    out = set()
    try:
        with open(f'/proc/{pid}/maps') as f:
            for line in f:
                path = line.split(None, 5)[-1].strip() if len(line.split(None, 5)) == 6 else ''
                if path.startswith('/dev/shm/'):
                    out.add(path.replace(' (deleted)', ''))
        for fd in os.listdir(f'/proc/{pid}/fd'):
            try:
                t = os.readlink(f'/proc/{pid}/fd/{fd}')
            except OSError:
                continue
            if t.startswith('/dev/shm/'):
                out.add(t)
    except OSError:
        pass
    return {p for p in out if 'fastrtps' in os.path.basename(p) or 'fastdds' in os.path.basename(p)}


def _private_domain():
    """The lock of a free domain of 200..230, tried in random order."""
    # not 100..199: autoflight runs take the first free one of those (docs/interfaces.md)
    for d in random.sample(range(200, 231), 31):
        lock = domains.try_lock(d)
        if lock is not None:
            return lock
    raise AssertionError('no free ROS domain in 200..230')


def _fly_by_hand(tag, tmp_path):
    with _private_domain() as lock:
        return _fly_on(tag, tmp_path, lock.domain)


def _fly_on(tag, tmp_path, domain):
    assigns, cmds = readme_block(tag)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               PYTHONUNBUFFERED='1')
    env.pop('AUTOFLIGHT_PARENT_PID', None)
    procs, logs, shm = [], [], set()
    import rclpy
    from nav_msgs.msg import Odometry
    from autoflight_common.ros import qos
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node('by_hand_probe', context=ctx)
    got = []
    node.create_subscription(Odometry, '/plant/odom', got.append, qos.STREAM)
    # the step command is an optional input of the inner loop: a step_command_node that
    # discovery brings in late joins a flight already under way, so the step's SIM_S count from
    # its first command (seen once in ten runs: the 10 s were over before the step came)
    cmds_in = []
    if tag == 'step':
        from sensor_msgs.msg import JointState
        node.create_subscription(JointState, '/inner_loop/cmd', cmds_in.append, qos.STREAM)
    from rclpy.executors import SingleThreadedExecutor
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)

    def tails():
        return '\n'.join(f'--- {c}\n' + Path(lg).read_text()[-1500:] for c, lg in zip(cmds, logs))

    try:
        for i, cmd in enumerate(cmds):
            log = tmp_path / f'{tag}_{i}.log'
            logs.append(log)
            with open(log, 'w') as out:
                procs.append(subprocess.Popen(['bash', '-c', '; '.join(assigns + ['exec ' + cmd])],
                                              cwd=ROOT, env=env, stdout=out,
                                              stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                              start_new_session=True))
        t0 = time.monotonic()
        t_first = None
        while True:
            executor.spin_once(timeout_sec=0.1)
            stamps = [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in got[-1:]]
            if got and t_first is None and (tag != 'step' or cmds_in):
                first = got[0] if tag != 'step' else got[-1]
                t_first = first.header.stamp.sec + first.header.stamp.nanosec * 1e-9
            if stamps and t_first is not None and stamps[0] - t_first >= SIM_S:
                break
            for p, c in zip(procs, cmds):
                assert p.poll() is None, f'{c!r} exited with {p.returncode}\n{tails()}'
            if time.monotonic() - t0 > 3.0:
                for p in procs:
                    shm |= _shm_of(p.pid)
            last = f'the last state t={stamps[0]:.2f} s' if stamps else 'no state at all'
            assert time.monotonic() - t0 < TIMEOUT_S, \
                f'{tag}: not {SIM_S:g} s of sim time after {TIMEOUT_S:g} s ({last})\n{tails()}'
        for p in procs:
            shm |= _shm_of(p.pid)
    finally:
        for p in procs:                                 # Ctrl-C in every terminal
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGINT)
        deadline = time.monotonic() + 10.0
        for p in procs:
            try:
                p.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGTERM)
        stuck = []
        for p, c in zip(procs, cmds):
            try:
                p.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                stuck.append(c)
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(timeout=5.0)
        executor.remove_node(node)
        node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown(context=ctx)
    assert not stuck, f'not stopped by SIGINT/SIGTERM: {stuck}'
    assert all(p.poll() is not None for p in procs)
    # fastrtps_port7000.. (below the domains' 7400 + 250 d) are shared by every Fast DDS
    # participant on the machine, whatever its domain: not ours to check
    shm = {p for p in shm if not ((m := re.search(r'fastrtps_port(\d+)', p)) and int(m.group(1)) < 7400)}
    assert shm, 'no Fast DDS shared memory seen (the check would prove nothing)'
    left = sorted(p for p in shm if os.path.exists(p))
    # a port segment is shared by every participant of the domain; ours were the only ones
    base = 7400 + 250 * domain
    left += sorted(f for f in os.listdir('/dev/shm')
                   if (m := re.match(r'(?:sem\.)?fastrtps_port(\d+)', f))
                   and base <= int(m.group(1)) < base + 250 and f'/dev/shm/{f}' not in left)
    assert not left, f'left in /dev/shm: {left}'
    return got, t_first, [p.returncode for p in procs], tails()


def _check_flight(got, t_first, alt_range=(950.0, 1050.0)):
    last = got[-1]
    assert last.header.stamp.sec + last.header.stamp.nanosec * 1e-9 - t_first >= SIM_S
    for m in got:
        p, v = m.pose.pose.position, m.twist.twist.linear
        vals = (p.x, p.y, p.z, v.x, v.y, v.z, m.pose.pose.orientation.w)
        assert all(math.isfinite(x) for x in vals), m
        alt = -p.z
        assert alt_range[0] <= alt <= alt_range[1], f'altitude {alt:.0f} m'
        assert 35.0 <= math.sqrt(v.x ** 2 + v.y ** 2 + v.z ** 2) <= 65.0   # about 90 kt
    return last


@pytest.mark.slow
def test_the_step_commands_of_the_readme_fly(tmp_path):
    assigns, cmds = readme_block('step')
    assert len(cmds) == 4 and any('step_command_node' in c for c in cmds)
    got, t0, codes, logs = _fly_by_hand('step', tmp_path)
    last = _check_flight(got, t0)
    # the 30 deg roll step from t = 2 s holds the commanded bank
    assert 25.0 <= _quat_roll_deg(last.pose.pose.orientation) <= 35.0, logs


@pytest.mark.slow
def test_the_fly_commands_of_the_readme_fly_the_plan(tmp_path):
    assigns, cmds = readme_block('fly')
    from autoflight_bringup.fly_experiment import NODES
    for n in NODES:                       # every node of `autoflight fly`, each by itself
        assert sum(f'/{n} ' in c for c in cmds) == 1, n
    assert any('plan_file:=' in c for c in cmds)
    got, t0, codes, logs = _fly_by_hand('fly', tmp_path)
    last = _check_flight(got, t0)
    # along the triangle's first leg: north from the origin, on the leg
    p = last.pose.pose.position
    assert p.x >= 0.8 * SIM_S * 40.0 and abs(p.y) < 20.0, (p.x, p.y, logs)


@pytest.mark.slow
def test_the_fly_commands_on_the_navigation_of_the_readme_fly_the_plan(tmp_path):
    """The README's graph with the sensors and the navigation, by hand: the plant's truth
    (what the probe watches) flies the triangle's first leg on the estimate."""
    assigns, cmds = readme_block('fly-nav')
    from autoflight_common.registry import SENSING_NODES
    from autoflight_bringup.fly_experiment import NODES
    for n in list(NODES) + list(SENSING_NODES):
        assert sum(f'/{n} ' in c for c in cmds) == 1, n
    got, t0, codes, logs = _fly_by_hand('fly-nav', tmp_path)
    last = _check_flight(got, t0)
    p = last.pose.pose.position
    assert p.x >= 0.8 * SIM_S * 40.0 and abs(p.y) < 20.0, (p.x, p.y, logs)
