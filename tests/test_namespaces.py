"""Two aircraft on one ROS domain under two namespaces (issue 14): `autoflight fly --namespace`
puts every topic of a graph, and its simulated clock, under its namespace, so two graphs on one
`ROS_DOMAIN_ID` fly at the same time without seeing each other's messages."""
import csv
import json
import os
import subprocess
import sys

import pytest

from autoflight_bringup import domain

pytestmark = pytest.mark.graph
HERE = os.path.dirname(os.path.abspath(__file__))
PLAN = os.path.join(HERE, 'plans', 'short_turn_climb.yaml')
FLY = [sys.executable, '-m', 'autoflight_bringup.cli', 'fly', PLAN, '--quiet', '--max-sim-s', '25',
       '--no-plots']
WIND = {'uav1': ['--wind-kt', '15', '--wind-from-deg', '270'],
        'uav2': ['--wind-kt', '5', '--wind-from-deg', '90']}


def _env(**extra):
    env = {k: v for k, v in os.environ.items() if k != domain.ENV}
    env.update(extra, PYTHONUNBUFFERED='1')
    return env


def _rows(path):
    with open(path, newline='') as f:
        return list(csv.DictReader(f))


def test_two_namespaced_graphs_on_one_domain_fly_as_each_alone(tmp_path):
    with domain.acquire() as probe:          # a domain no run uses now (then released)
        dom = probe.domain
    env = _env(ROS_DOMAIN_ID=str(dom))
    runs = {ns: subprocess.Popen(FLY + WIND[ns] + ['--nodes', 'single', '--namespace', ns,
                                                   '--out', str(tmp_path / ns)],
                                 env=env, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, text=True)
            for ns in WIND}
    for p in runs.values():                  # both hold their namespace on the domain
        head = ''
        while 'ROS domain' not in head:
            line = p.stderr.readline()
            assert line, 'the run ended before it took its domain'
            head += line
    # while they fly, a graph without a namespace on their domain is refused
    root = subprocess.run(FLY + ['--nodes', 'single', '--out', str(tmp_path / 'root')],
                          env=env, capture_output=True, text=True, timeout=120)
    out = {ns: p.communicate(timeout=600) for ns, p in runs.items()}
    for ns, p in runs.items():
        assert p.returncode == 1 or p.returncode == 0, out[ns][1][-2000:]
        assert 'Traceback' not in out[ns][1], out[ns][1][-2000:]
    assert root.returncode == 2 and f'ROS domain {dom}' in root.stderr and 'namespace' in root.stderr
    for ns in WIND:
        # each flew its own wind, exactly as the headless loop flies it alone
        ref = subprocess.run(FLY + WIND[ns] + ['--nodes', 'none', '--out', str(tmp_path / f'{ns}_ref')],
                             env=_env(), capture_output=True, text=True, timeout=600)
        assert ref.returncode in (0, 1), ref.stderr[-2000:]
        assert (tmp_path / ns / 'timeseries.csv').read_bytes() == \
            (tmp_path / f'{ns}_ref' / 'timeseries.csv').read_bytes(), ns
        m = json.loads((tmp_path / ns / 'metrics.json').read_text())
        assert m['namespace'] == f'/{ns}'
        # its bag holds its own topics only, under its namespace, and rebuilds its metrics
        meta = (tmp_path / ns / 'bag' / 'metadata.yaml').read_text()
        other = 'uav2' if ns == 'uav1' else 'uav1'
        assert f'/{ns}/plant/odom' in meta and f'/{ns}/clock' in meta and f'/{other}/' not in meta
        assert set(m['stamps_received']) == {f'/{ns}/{t}' for t in (
            'plant/odom', 'plant/imu', 'plant/air_data', 'plant/actuators', 'traj_gen/trajectory',
            'traj_ctrl/u_ol_nrm_K', 'inner_loop/cmd', 'actuator_cmd', 'autoflight/mode_cmd',
            'autopilot/u_ol_nrm_K', 'autothrust/cmd')}
        rep = subprocess.run([sys.executable, '-m', 'autoflight_bringup.cli', 'report',
                              str(tmp_path / ns / 'bag'), '--out', str(tmp_path / f'{ns}_rep')],
                             env=_env(), capture_output=True, text=True, timeout=300)
        assert rep.returncode in (0, 1), rep.stderr[-2000:]
        assert _rows(tmp_path / f'{ns}_rep' / 'timeseries.csv')[-1]['t_s'] == \
            _rows(tmp_path / ns / 'timeseries.csv')[-1]['t_s']
    a = _rows(tmp_path / 'uav1' / 'timeseries.csv')
    b = _rows(tmp_path / 'uav2' / 'timeseries.csv')
    assert a[-1]['east_m'] != b[-1]['east_m']           # two different flights


def test_a_bad_namespace_is_refused_before_anything_starts(tmp_path):
    p = subprocess.run(FLY + ['--nodes', 'single', '--namespace', '9lives', '--out', str(tmp_path / 'x')],
                       env=_env(), capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and '--namespace' in p.stderr and 'Traceback' not in p.stderr
    assert not (tmp_path / 'x').exists()


def test_namespaces_share_a_domain_and_a_root_graph_owns_it(tmp_path):
    d = str(tmp_path)
    a = domain.acquire(domain=150, directory=d, namespace='uav1')
    b = domain.acquire(domain=150, directory=d, namespace='/uav2/')
    try:
        assert a.domain == b.domain == 150 and len(a.fds) == 2
        with pytest.raises(domain.DomainError, match='namespace /uav1 on ROS domain 150'):
            domain.acquire(domain=150, directory=d, namespace='uav1')
        with pytest.raises(domain.DomainError, match='ROS domain 150'):
            domain.acquire(domain=150, directory=d)          # a root graph would see theirs
        with domain.acquire(directory=d, domains=range(150, 152)) as auto:
            assert auto.domain == 151                            # a free domain: elsewhere
    finally:
        a.release()
        b.release()
    with domain.acquire(domain=150, directory=d):
        with pytest.raises(domain.DomainError, match='without a namespace'):
            domain.acquire(domain=150, directory=d, namespace='uav1')
