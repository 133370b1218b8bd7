"""``autoflight campaign`` (issue 15): specs, sampling, Dask runs, resume, replay.

Real Dask, no mocks: a LocalCluster of one worker process, and a ``dask scheduler`` with two
``dask worker`` processes on localhost (free ports), one of them killed after the first
results; both give the same table.  A campaign interrupted by SIGINT keeps its finished rows,
``--resume`` flies only the missing ones.  Short flights (max_sim_s) keep the file near two
minutes on two cores.  ``-m campaign`` selects these tests.
"""
import contextlib
import json
import math
import os
import signal
import socket
import subprocess
import sys
import time

import pytest
import yaml

from autoflight_bringup import cli
from autoflight_bringup.campaign import report, run as crun
from autoflight_bringup.campaign.spec import SpecError, spec_from_dict

HERE = os.path.dirname(os.path.abspath(__file__))
CLI = [sys.executable, '-m', 'autoflight_bringup.cli', 'campaign']

#: 12 short flights: 2 controllers x 2 turbulence levels x 3 draws
SPEC = {
    'name': 'twelve', 'plans': ['triangle'], 'controllers': ['ndi', 'l1'], 'plants': ['da42'],
    'samples': 3, 'seed': 11, 'sampling': 'lhs',
    'factorial': {'turbulence': ['none', 'light']},
    'dispersions': {'wind_speed_kt': {'uniform': {'lo': 0, 'hi': 30}},
                    'wind_from_deg': {'uniform': {'lo': 0, 'hi': 360}},
                    'airspeed_kt': {'normal': {'mean': 95, 'std': 6, 'lo': 85, 'hi': 110}},
                    'mass_kg': {'choice': {'values': [1550, 1700, 1785], 'weights': [1, 2, 1]}}},
    'max_sim_s': 8, 'keep': 2,
}
#: columns of the machine, not of the flight
MACHINE = set(crun.MACHINE_COLUMNS)


def write_spec(path, spec=SPEC):
    with open(path, 'w') as f:
        yaml.safe_dump(spec, f, sort_keys=False)
    return str(path)


def flight_table(out_dir):
    t = report.read_results(os.path.join(out_dir, 'results.parquet'))
    return {c: v for c, v in t.items() if c not in MACHINE}


def same_tables(a, b):
    assert list(a) == list(b)
    for c in a:
        for x, y in zip(a[c], b[c]):
            assert x == y or (isinstance(x, float) and math.isnan(x) and math.isnan(y)), (c, x, y)
    return True


def snapshot(d):
    """{relative path: (size, mtime_ns)} of every file under d."""
    out = {}
    for root, _, files in os.walk(d):
        for f in files:
            p = os.path.join(root, f)
            st = os.stat(p)
            out[os.path.relpath(p, d)] = (st.st_size, st.st_mtime_ns)
    return out


def free_port():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def processes():
    """A list to put Popen objects in (each in a session of its own); all of them and their
    children are killed at the end, whatever happened."""
    procs = []
    try:
        yield procs
    finally:
        for p in procs:
            if p.poll() is None:
                with contextlib.suppress(ProcessLookupError, PermissionError):
                    os.killpg(p.pid, signal.SIGTERM)
        for p in procs:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError, PermissionError):
                    os.killpg(p.pid, signal.SIGKILL)
                p.wait(timeout=10)
            for s in (p.stdout, p.stderr):
                if s is not None:
                    s.close()


def popen(cmd, **kw):
    return subprocess.Popen(cmd, stdin=subprocess.DEVNULL, start_new_session=True, **kw)


def wait_for_parts(out_dir, n, proc, timeout_s=120):
    d = os.path.join(out_dir, crun.PARTS)
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        if os.path.isdir(d) and len([f for f in os.listdir(d) if f.endswith('.json')]) >= n:
            return
        assert proc.poll() is None, f'the campaign ended early ({proc.returncode})'
        time.sleep(0.05)
    raise AssertionError(f'no {n} finished rows in {timeout_s} s')


@pytest.fixture(scope='module')
def reference(tmp_path_factory):
    """The 12-flight campaign on a LocalCluster of one worker (in this process)."""
    d = tmp_path_factory.mktemp('campaign_ref')
    spec = write_spec(d / 'spec.yaml')
    out = str(d / 'out')
    rc = cli.main(['campaign', spec, '--out', out, '--workers', '1', '--quiet'])
    assert rc == 0
    return {'spec': spec, 'out': out, 'table': flight_table(out)}


# ---------------------------------------------------------------------------
# the spec (no flight)
# ---------------------------------------------------------------------------

def test_sampling_is_reproducible_and_lhs_stratifies():
    a, b = spec_from_dict(dict(SPEC)), spec_from_dict(dict(SPEC))
    assert a.rows() == b.rows() and a.n_rows == 12 and a.digest() == b.digest()
    other = spec_from_dict(dict(SPEC, seed=12))
    assert other.rows() != a.rows() and other.digest() != a.digest()
    assert spec_from_dict(dict(SPEC, sampling='random')).rows() != a.rows()
    # common random numbers: draw j is the same in every cell
    rows = a.rows()
    for r in rows:
        first = rows[r['draw']]
        assert all(r[k] == first[k] for k in ('wind_speed_kt', 'wind_from_deg', 'airspeed_kt',
                                              'mass_kg', 'turbulence_seed'))
        assert r['index'] == r['cell'] * 3 + r['draw']
    # LHS: one draw in each of the n strata of every sampled input
    n = 40
    s = spec_from_dict(dict(SPEC, samples=n, factorial={}, controllers=['ndi']))
    ws = [r['wind_speed_kt'] for r in s.rows()]
    assert sorted(int(w / 30.0 * n) for w in ws) == list(range(n))
    # the truncated normal stays within [lo, hi]; choice takes only its values
    assert all(85 <= r['airspeed_kt'] <= 110 for r in s.rows())
    assert {r['mass_kg'] for r in s.rows()} <= {1550.0, 1700.0, 1785.0}
    assert len({r['turbulence_seed'] for r in s.rows()}) == n


BAD = [
    ({'controlers': ['ndi']}, ['controlers: unknown field (did you mean controllers?)']),
    ({'dispersions': {'wind_speed_kt': {'uniformm': {'lo': 0, 'hi': 3}}}},
     ["dispersions.wind_speed_kt: unknown distribution 'uniformm' (did you mean uniform?)"]),
    ({'dispersions': {'wind_speed_kt': {'uniform': {'lo': 5, 'hi': 3}}}},
     ['dispersions.wind_speed_kt.uniform: lo (5) must be below hi (3)']),
    ({'dispersions': {'airspeed_kt': {'normal': {'mean': 80, 'std': 5, 'lo': 50, 'hi': 100}}}},
     ['dispersions.airspeed_kt: airspeed_kt 50..100 kt is outside the limits of plant da42']),
    ({'dispersions': {'wind_speed_kt': {'uniform': {'lo': 0, 'hi': 90}}}},
     ['dispersions.wind_speed_kt: wind_speed_kt must be within 0..80 kt']),
    ({'plans': ['tight.yaml'], 'dispersions': {'wind_speed_kt': {'uniform': {'lo': 0, 'hi': 30}}}},
     ['dispersions.wind_speed_kt: plan tight on plant da42 (wind up to 30 kt): ',
      'too short for its turns']),
    ({'plans': ['tight.yaml'], 'factorial': {'wind_speed_kt': [0, 5]},
      'dispersions': {'airspeed_kt': {'uniform': {'lo': 80, 'hi': 150}}}},
     ['dispersions.airspeed_kt (at 150 kt; factorial.wind_speed_kt up to 5 kt): plan tight']),
    ({'dispersions': {'mass_kg': {'uniform': {'lo': 1500, 'hi': 1900}}}},
     ['dispersions.mass_kg: mass_kg up to 1900 kg is above the maximum mass of plant da42']),
]


@pytest.mark.parametrize('change,expect', BAD, ids=[str(i) for i in range(len(BAD))])
def test_a_bad_spec_exits_2_naming_the_field_and_leaves_the_folder(tmp_path, capsys, change, expect):
    with open(tmp_path / 'tight.yaml', 'w') as f:
        f.write('name: tight\nairspeed_kt: 90\nwaypoints:\n'
                '  - {north_m: 0, east_m: 0, alt_m: 1000}\n'
                '  - {north_m: 3000, east_m: 0, alt_m: 1000}\n'
                '  - {north_m: 600, east_m: 1400, alt_m: 1000}\n'
                '  - {north_m: 600, east_m: 5000, alt_m: 1000}\n')
    spec = dict(SPEC, **change)
    out = tmp_path / 'out'
    out.mkdir()
    (out / 'results.csv').write_text('an earlier campaign\n')
    before = snapshot(out)
    rc = cli.main(['campaign', write_spec(tmp_path / 'spec.yaml', spec), '--out', str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert len(err) == 1, err
    assert all(e in err[0] for e in expect), err
    assert 'Traceback' not in err[0]
    assert snapshot(out) == before


def test_every_problem_of_a_spec_at_once(tmp_path, capsys):
    spec = dict(SPEC, controlers=['ndi'], sampling='lhc', plants=['da42', 'jsbsim:c999'],
                dispersions={'wind_from_deg': {'gauss': {'mean': 0}},
                             'turbulence': {'choice': {'values': ['none', 'lite']}},
                             'mass': 3})
    out = tmp_path / 'nothing_here'
    rc = cli.main(['campaign', write_spec(tmp_path / 'spec.yaml', spec), '--out', str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    fields = [e.split(': ', 3)[3].split(':')[0] for e in err]
    assert fields == ['controlers', 'plants', 'sampling', 'dispersions.wind_from_deg',
                      'dispersions.turbulence', 'dispersions.mass', 'factorial.turbulence'], err
    assert not out.exists()
    with pytest.raises(SpecError) as e:
        spec_from_dict({'samples': 0})
    assert [p.split(':')[0] for p in e.value.problems] == ['plans', 'samples']


def test_a_failed_flight_is_a_row_with_its_reason():
    """fly_task (what a worker runs) on a row a core refuses: a failed row, not an exception."""
    s = spec_from_dict(dict(SPEC, samples=1, factorial={}, controllers=['ndi']))
    row = s.rows()[0]
    out = crun.fly_task(row, {'max_sim_s': 1.0, 'log_rate_hz': 20.0},
                        'name: broken\nairspeed_kt: 90\nwaypoints: []\n', keep=1)
    r = out['row']
    assert r['failed'] and not r['completed']
    assert r['failure'].startswith('PlanError: ') and 'need two or more waypoints' in r['failure']
    assert r['index'] == 0 and r['src_version'] == crun.source_version()


def test_the_kept_timeseries_do_not_depend_on_the_order(tmp_path):
    rows = [{'index': i, 'failed': i == 3, 'lateral_deviation_m.max_abs': float(v)}
            for i, v in enumerate([5, 1, 7, 2, 7, 3])]
    kept = []
    for order in (rows, rows[::-1], rows[2:] + rows[:2]):
        d = tmp_path / str(len(kept))
        k = crun.Keeper(str(d), 2, 'lateral_deviation_m.max_abs')
        for r in order:
            k.add(r, __import__('gzip').compress(b't_s\n0\n'))
        kept.append(sorted(os.listdir(d / crun.TIMESERIES)))
    assert kept[0] == kept[1] == kept[2] == ['row-0000002.csv', 'row-0000003.csv', 'row-0000004.csv']


# ---------------------------------------------------------------------------
# campaigns on Dask
# ---------------------------------------------------------------------------

@pytest.mark.campaign
@pytest.mark.slow
def test_the_reference_campaign_writes_the_results(reference):
    out, t = reference['out'], reference['table']
    assert t['index'] == list(range(12))
    assert set(t['controller']) == {'ndi', 'l1'} and set(t['turbulence']) == {'none', 'light'}
    assert not any(t['failed']) and not any(t['completed'])      # stopped at max_sim_s
    assert all(v == 8.0 for v in t['sim_time_s'])
    for c in ('lateral_deviation_m.max_abs', 'lateral_deviation_m.rms', 'vertical_deviation_m.max_abs',
              'envelope.max_bank_deg', 'segments.leg.lateral_max_abs_m', 'src_version', 'seed'):
        assert c in t, c
    assert all(math.isfinite(v) and v > 0 for v in t['lateral_deviation_m.max_abs'])
    with open(os.path.join(out, 'results.csv')) as f:
        assert f.readline().startswith('index,cell,draw,plan,controller,plant,wind_speed_kt')
    summary = open(os.path.join(out, 'summary.md')).read()
    assert '| da42 | ndi | 6 |' in summary and '--replay' in summary
    assert sorted(os.listdir(os.path.join(out, 'figures'))) == ['cdf_max_deviation.png',
                                                                 'max_dy_vs_wind.png']
    worst = report.worst(t, 2)
    assert sorted(os.listdir(os.path.join(out, 'timeseries'))) == sorted(
        f'row-{t["index"][i]:07d}.csv' for i in worst)


@pytest.mark.campaign
@pytest.mark.slow
def test_a_scheduler_and_two_workers_one_killed_give_the_same_table(reference, tmp_path):
    port = free_port()
    addr = f'tcp://127.0.0.1:{port}'
    out = str(tmp_path / 'out')
    dask = [sys.executable, '-m', 'dask']
    with processes() as procs:
        procs.append(popen(dask + ['scheduler', '--host', '127.0.0.1', '--port', str(port),
                                   '--no-dashboard'],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        workers = [popen(dask + ['worker', addr, '--nthreads', '1', '--nworkers', '1',
                                 '--no-dashboard', '--name', f'w{i}', '--death-timeout', '60',
                                 '--host', '127.0.0.1'],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) for i in range(2)]
        procs.extend(workers)
        from distributed import Client
        with Client(addr, timeout=60) as c:
            c.wait_for_workers(2, timeout=90)
            w0 = next(a for a, w in c.scheduler_info()['workers'].items() if w['name'] == 'w0')
            camp = popen(CLI + [reference['spec'], '--out', out, '--scheduler', addr, '--quiet'],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            procs.append(camp)
            wait_for_parts(out, 1, camp)
            t_end = time.monotonic() + 30
            while not c.processing(workers=[w0])[w0]:   # (between two of its flights)
                assert time.monotonic() < t_end, 'w0 had no flight to lose'
                time.sleep(0.02)
            os.killpg(workers[0].pid, signal.SIGKILL)     # the worker and its nanny, mid-flight
            stdout, stderr = camp.communicate(timeout=150)
            assert camp.returncode == 0, stderr
            assert len(c.scheduler_info()['workers']) == 1
    assert 'flying 12 on 2 workers' in stdout
    assert same_tables(flight_table(out), reference['table'])


@pytest.mark.campaign
@pytest.mark.slow
def test_an_interrupted_campaign_resumes_with_the_missing_rows_only(reference, tmp_path):
    out = str(tmp_path / 'out')
    with processes() as procs:
        camp = popen(CLI + [reference['spec'], '--out', out, '--workers', '1', '--quiet'],
                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        procs.append(camp)
        wait_for_parts(out, 3, camp)
        camp.send_signal(signal.SIGINT)
        _, stderr = camp.communicate(timeout=60)
    assert camp.returncode == 130, stderr
    assert 'interrupted' in stderr and '--resume' in stderr
    kept = snapshot(os.path.join(out, crun.PARTS))
    n_kept = len(kept)
    assert 3 <= n_kept < 12
    partial = report.read_results(os.path.join(out, 'results.parquet'))
    assert len(partial['index']) == n_kept
    assert 'incomplete' in open(os.path.join(out, 'summary.md')).read()
    # another spec, another source version: refused, the folder untouched
    before = snapshot(out)
    other = write_spec(tmp_path / 'other.yaml', dict(SPEC, seed=12))
    r = subprocess.run(CLI + [other, '--out', out, '--resume'], capture_output=True, text=True)
    assert r.returncode == 2 and 'the spec changed' in r.stderr and len(r.stderr.splitlines()) == 1
    assert snapshot(out) == before
    info_path = os.path.join(out, 'campaign.json')
    info = json.load(open(info_path))
    info['src_version'] = 'src-0123456789abcdef'
    crun.write_json_atomic(info_path, info)
    before = snapshot(out)
    r = subprocess.run(CLI + [reference['spec'], '--out', out, '--resume'], capture_output=True, text=True)
    assert r.returncode == 2 and 'the source version changed' in r.stderr, r.stderr
    assert snapshot(out) == before
    r = subprocess.run(CLI + [reference['spec'], '--out', out], capture_output=True, text=True)
    assert r.returncode == 2 and 'holds a campaign: --resume' in r.stderr
    assert snapshot(out) == before
    # --resume-any-src: only the missing rows fly
    r = subprocess.run(CLI + [reference['spec'], '--out', out, '--resume', '--resume-any-src',
                              '--workers', '2', '--quiet'], capture_output=True, text=True, timeout=150)
    assert r.returncode == 0, r.stderr
    assert f'{n_kept} done, flying {12 - n_kept} on 2 workers' in r.stdout
    assert f'({12 - n_kept} flown' in r.stdout
    after = snapshot(os.path.join(out, crun.PARTS))
    assert all(after[k] == v for k, v in kept.items())           # the kept rows not flown again
    assert same_tables(flight_table(out), reference['table'])


@pytest.mark.campaign
@pytest.mark.slow
def test_replay_gives_the_rows_metrics(reference, tmp_path, capsys):
    t = reference['table']
    k = t['index'][report.worst(t, 1)[0]]
    rc = cli.main(['campaign', reference['out'], '--replay', str(k), '--out', str(tmp_path / 'r'),
                   '--nodes', 'none'])
    out = capsys.readouterr().out
    assert rc == 0
    assert 'columns of the row are the same in the replay' in out, out
    m = json.load(open(tmp_path / 'r' / 'metrics.json'))
    i = t['index'].index(k)
    assert m['lateral_deviation_m']['max_abs'] == t['lateral_deviation_m.max_abs'][i]
    assert m['vertical_deviation_m']['rms'] == t['vertical_deviation_m.rms'][i]
    assert m['wind']['speed_kt'] == t['wind_speed_kt'][i]
    assert cli.main(['campaign', reference['out'], '--replay', '99', '--out', str(tmp_path / 'x')]) == 2
    assert 'is not a row of' in capsys.readouterr().err



@pytest.mark.campaign
@pytest.mark.graph
@pytest.mark.slow
def test_replay_through_the_node_graph_with_a_bag(reference, tmp_path, capfd):
    """The graph (all nodes in one process here; processes by default) flies the row's flight."""
    t = reference['table']
    k = t['index'][-1]
    rc = cli.main(['campaign', reference['out'], '--replay', str(k), '--out', str(tmp_path / 'g'),
                   '--nodes', 'single'])
    out, err = capfd.readouterr()
    assert rc == 0, err
    assert 'columns of the row are the same in the replay' in out, out
    assert (tmp_path / 'g' / 'bag' / 'metadata.yaml').is_file()


def test_the_spec_in_docs_campaigns_md_is_valid():
    text = open(os.path.join(HERE, '..', 'docs', 'campaigns.md')).read()
    block = text.split('## The spec', 1)[1].split('```yaml', 1)[1].split('```', 1)[0]
    docs = os.path.join(HERE, '..', 'docs')
    s = spec_from_dict(yaml.safe_load(block), base_dir=docs, source=os.path.join(docs, 'x.yaml'))
    assert s.n_rows == 3 * 2 * 2 * 3 * 200 and s.sampling == 'lhs'


# ---------------------------------------------------------------------------
# controller variants, cases, mode (make compare's spec)
# ---------------------------------------------------------------------------

VARIANTS = dict(SPEC, samples=2, factorial={}, dispersions={},
                controllers=['ndi', {'name': 'ndi_idle', 'controller': 'ndi',
                                     'params': {'inner_loop_node': {'limits': {'throttle_max': 0.2}}}}],
                cases=[{'wind_speed_kt': 0, 'wind_from_deg': 180},
                       {'wind_speed_kt': 20, 'wind_from_deg': 180, 'turbulence': 'light'}])


def test_variants_and_cases_make_the_cells():
    s = spec_from_dict(VARIANTS)
    assert s.name == 'twelve' and s.controllers == ['ndi', 'ndi_idle']
    assert s.variant('ndi_idle') == ('ndi', {'inner_loop_node': {'limits': {'throttle_max': 0.2}}})
    assert s.variant('ndi') == ('ndi', {})
    cells = s.cells
    assert len(cells) == 4 and s.n_rows == 8
    # the cases vary fastest, after plan, controller and plant
    assert [(c['controller'], c['wind_speed_kt'], c.get('turbulence')) for c in cells] == [
        ('ndi', 0.0, None), ('ndi', 20.0, 'light'), ('ndi_idle', 0.0, None), ('ndi_idle', 20.0, 'light')]
    rows = s.rows()
    assert [r['turbulence'] for r in rows[:4]] == ['none', 'none', 'light', 'light']
    assert all(r['wind_from_deg'] == 180.0 for r in rows)
    # a spec without them keeps the digest it had (resume of older campaigns)
    plain = spec_from_dict(dict(SPEC))
    assert 'variants' not in plain.canonical() and 'cases' not in plain.canonical()
    assert s.canonical()['variants']['ndi_idle']['controller'] == 'ndi'


def test_bad_variants_and_cases_every_problem_at_once():
    bad = dict(VARIANTS, mode='grap',
               controllers=['ndi', {'name': 'x y', 'controller': 'l2', 'gains': 1,
                                    'params': {'traj_ctrl_nod': {}, 'traj_ctrl_node': {'l1': {'period': 3}}}},
                            {'name': 'ndi', 'controller': 'ndi'}],
               cases=[{'wind_speed_kt': 90}, {'wind_sped_kt': 1}, 'calm'])
    with pytest.raises(SpecError) as e:
        spec_from_dict(bad)
    text = '\n'.join(e.value.problems)
    for want in ("controllers[1].name: expected a name", "controllers[1].controller: expected one of",
                 'controllers[1].params.traj_ctrl_nod: no such node (did you mean traj_ctrl_node?)',
                 'controllers[1].params.traj_ctrl_node: unknown parameter l1.period (did you mean l1.period_s?)',
                 'controllers[1].gains: unknown field', 'controllers: a name is given twice',
                 'mode: expected one of headless, graph', 'cases[0].wind_speed_kt: wind_speed_kt must be within',
                 'cases[1].wind_sped_kt: unknown input (did you mean wind_speed_kt?)',
                 'cases[2]: expected a mapping'):
        assert want in text, (want, text)


def test_a_variant_flies_with_its_parameters():
    """fly_task of the same row as the plain controller and as a variant whose inner loop may
    give 20 % throttle at most: the variant's parameters reach the nodes (the airspeed drops)."""
    s = spec_from_dict(dict(VARIANTS, max_sim_s=20.0, cases=[{'wind_speed_kt': 0}]))
    info = {'max_sim_s': 20.0, 'log_rate_hz': 20.0, 'variants': s.variants, 'nodes': s.nodes}
    plain, idle = (crun.fly_task(r, info, s.plan_texts['triangle'], keep=0)['row']
                   for r in (s.rows()[0], s.rows()[2]))
    assert plain['controller'] == 'ndi' and idle['controller'] == 'ndi_idle'
    assert not plain['failed'], plain['failure']
    assert idle['envelope.min_airspeed_kt'] < plain['envelope.min_airspeed_kt'] - 2.0, \
        (idle['envelope.min_airspeed_kt'], plain['envelope.min_airspeed_kt'])


@pytest.mark.campaign
@pytest.mark.slow
def test_mode_graph_flies_the_rows_of_the_headless_campaign(tmp_path):
    """``mode: graph``: each flight through the node graph (``--nodes single``, a ROS domain of
    its own) on a LocalCluster; the metrics are those of the same rows flown headless."""
    base = dict(plans=['triangle'], controllers=['ndi', 'l1'], samples=1, keep=0, max_sim_s=4,
                cases=[{'wind_speed_kt': 15, 'wind_from_deg': 240}])
    tables = {}
    for mode in ('headless', 'graph'):
        out = str(tmp_path / mode)
        rc = cli.main(['campaign', write_spec(tmp_path / f'{mode}.yaml', dict(base, mode=mode)),
                       '--out', out, '--workers', '1', '--quiet'])
        assert rc == 0
        tables[mode] = flight_table(out)
    t = tables['graph']
    assert t['controller'] == ['ndi', 'l1'] and not any(t['failed'])
    assert same_tables({c: v for c, v in tables['headless'].items() if c != 'src_version'},
                       {c: v for c, v in t.items() if c != 'src_version'})


WPL_WITH_TAKEOFF = '\n'.join([
    'QGC WPL 110',
    '0\t1\t0\t16\t0\t0\t0\t0\t48.25\t11.65\t500\t1',
    '1\t0\t3\t22\t15\t0\t0\t0\t48.25\t11.65\t150\t1',
    '2\t0\t3\t16\t0\t0\t0\t0\t48.30\t11.65\t500\t1',
    '3\t0\t3\t16\t0\t0\t0\t0\t48.30\t11.75\t500\t1', ''])


def test_a_mission_with_a_takeoff_flies_it_or_drops_it_when_airborne(tmp_path):
    """A campaign over a mission file (ArduPilot's .txt): its takeoff is flown from the runway
    at home, or dropped when the spec says ``airborne: true`` (fly --airborne)."""
    (tmp_path / 'mission.txt').write_text(WPL_WITH_TAKEOFF)
    raw = dict(plans=['mission.txt'], samples=1, max_sim_s=5.0, keep=0)
    s = spec_from_dict(dict(raw), base_dir=str(tmp_path))
    info = {'max_sim_s': 5.0, 'log_rate_hz': 20.0}
    r = crun.fly_task(s.rows()[0], info, s.plan_texts['mission'], keep=0)['row']
    assert not r['failed'], r['failure']
    with pytest.raises(SpecError) as e:
        spec_from_dict(dict(raw, airborne='yes', adapt=1), base_dir=str(tmp_path))
    assert [p for p in e.value.problems if p.startswith(('airborne:', 'adapt:'))] == [
        "airborne: expected true or false, got 'yes'", 'adapt: expected true or false, got 1']
    s = spec_from_dict(dict(raw, airborne=True), base_dir=str(tmp_path))
    assert s.airborne and s.canonical()['airborne'] is True and 'adapt' not in s.canonical()
    info = {'max_sim_s': 5.0, 'log_rate_hz': 20.0, 'airborne': True}
    r = crun.fly_task(s.rows()[0], info, s.plan_texts['mission'], keep=0)['row']
    assert not r['failed'], r['failure']
