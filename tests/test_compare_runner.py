"""`make compare`'s bookkeeping (benchmarks/compare.py), without flying: each distinct flight once,
--resume, the headless reference for --partial and the cross-check."""
import json
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, 'benchmarks'))
import compare  # noqa: E402


def _fake_fly(job):
    """Writes what compare.fly writes, with a result made from the spec (a different number
    per spec, 'nodes' left out so a graph and a headless flight agree)."""
    run_dir, sp = job
    os.makedirs(run_dir, exist_ok=True)
    with open(os.path.join(run_dir, 'domain'), 'w') as f:
        f.write(os.environ['ROS_DOMAIN_ID'])
    v = (len(json.dumps(dict(sp, nodes=None), sort_keys=True)) % 97) / 10.0
    res = {'completed': True, 'failure': None, 'realtime_factor': 3.0, 'sim_time_s': 60.0,
           'wall_time_s': 20.0, 'envelope': {},
           'lateral_deviation_m': {'max_abs': v + 1.0, 'rms': v + 0.5},
           'vertical_deviation_m': {'max_abs': v, 'rms': v / 2}}
    with open(os.path.join(run_dir, 'compare_job.json'), 'w') as f:
        json.dump({'spec': sp, 'result': res, 'src_tree': compare.src_tree()}, f)
    with open(os.path.join(run_dir, 'flown'), 'a') as f:
        f.write('x')
    return run_dir, res


@pytest.fixture
def fake(monkeypatch):
    monkeypatch.setattr(compare, 'fly', _fake_fly)


def _jobs(nodes):
    s = compare.spec
    return {'tune_l1_17': s('triangle', 'l1', 20.0, 'none', None, nodes),
            'tune_l1_10': s('triangle', 'l1', 20.0, 'none', {'period_s': 10.0}, nodes),
            'triangle_20kt_l1': s('triangle', 'l1', 20.0, 'none', None, nodes),
            'triangle_20kt_l1_tuned': s('triangle', 'l1', 20.0, 'none', {'period_s': 10.0}, nodes),
            'spiral_0kt_ndi': s('spiral', 'ndi', 0.0, 'none', None, nodes)}


def test_each_distinct_flight_is_flown_once_and_resumed(tmp_path, fake):
    r = compare.Runner(str(tmp_path), 1)
    res = r.run(_jobs('single'))
    assert r.flown == 3 and set(res) == set(_jobs('single'))
    assert res['triangle_20kt_l1'] == res['tune_l1_17']
    assert r.dirs['triangle_20kt_l1_tuned'] == r.dirs['tune_l1_10']
    again = compare.Runner(str(tmp_path), 1, resume=True)
    assert again.run(_jobs('single')) == res and again.flown == 0 and again.reused == 3
    assert all(open(os.path.join(d, 'flown')).read() == 'x' for d in set(r.dirs.values()))
    # a record of another src/ is flown again, an unreadable one too
    rec = os.path.join(r.dirs['spiral_0kt_ndi'], 'compare_job.json')
    with open(rec) as f:
        d = json.load(f)
    with open(rec, 'w') as f:
        json.dump(dict(d, src_tree='0' * 40), f)
    with open(os.path.join(r.dirs['tune_l1_17'], 'compare_job.json'), 'w') as f:
        f.write('{not json')
    anysrc = compare.Runner(str(tmp_path), 1, resume='any')   # --resume-any-src
    anysrc.run(_jobs('single'))
    assert anysrc.flown == 1 and anysrc.reused == 2
    trees = compare.src_trees(anysrc.by_spec[sk][0] for sk in anysrc.own)
    assert trees == {'0' * 40: 1, compare.src_tree(): 2}
    assert '1 with 0000000000' in compare._trees_text(trees)
    with open(rec, 'w') as f:
        json.dump(dict(d, src_tree='0' * 40), f)
    third = compare.Runner(str(tmp_path), 1, resume=True)
    third.run(_jobs('single'))
    assert third.flown == 1 and third.reused == 2


def test_partial_takes_the_headless_reference_and_cross_checks(tmp_path, fake):
    ref_dir, graph_dir = tmp_path / 'ref', tmp_path / 'graph'
    compare.Runner(str(ref_dir), 1).run(_jobs('none'))
    g = compare.Runner(str(graph_dir), 1)
    g.run({'spiral_0kt_ndi': _jobs('single')['spiral_0kt_ndi']})      # one flown so far
    ref = compare.finished_runs(str(ref_dir))
    p = compare.Runner(str(graph_dir), 1, fly=False, fallback=ref)
    res = p.run(_jobs('single'))
    assert p.flown == 0 and set(res) == set(_jobs('single'))
    assert p.from_fallback == set(_jobs('single')) - {'spiral_0kt_ndi'}
    n, diffs = compare.cross_check(p, ref)
    assert n == 1 and diffs == []
    # a graph flight that differs from its headless twin is reported
    rec = os.path.join(p.dirs['spiral_0kt_ndi'], 'compare_job.json')
    with open(rec) as f:
        d = json.load(f)
    d['result']['lateral_deviation_m']['rms'] += 1e-9
    with open(rec, 'w') as f:
        json.dump(d, f)
    p2 = compare.Runner(str(graph_dir), 1, fly=False, fallback=ref)
    p2.run(_jobs('single'))
    n, diffs = compare.cross_check(p2, ref)
    assert n == 1 and [x[1] for x in diffs] == ['lateral_deviation_m.rms']
    assert 'differ' in compare._check_text((n, diffs))[0]
    # nothing to take a missing flight from: a clear error
    with pytest.raises(SystemExit, match='neither a finished run'):
        compare.Runner(str(tmp_path / 'empty'), 1, fly=False, fallback={}).run(_jobs('single'))


def test_each_worker_has_its_own_valid_ros_domain(tmp_path, fake):
    """Fast DDS aborts the process on a domain above 232: the domain is the worker's, not the
    job's (a long compare once ran out of them)."""
    r = compare.Runner(str(tmp_path), 2)
    r.run(_jobs('single'))
    domains = {open(os.path.join(d, 'domain')).read() for d in set(r.dirs.values())}
    assert domains and all(compare.DOMAIN_BASE <= int(x) < compare.DOMAIN_BASE + 2 for x in domains)
    with pytest.raises(SystemExit):
        compare.Runner(str(tmp_path), compare.MAX_JOBS + 1)


@pytest.mark.parametrize('text, exp', [
    ('20', ('20kt', 20.0, 'none', 180.0)),
    ('0', ('0kt', 0.0, 'none', 180.0)),
    ('35@270', ('35kt_from270', 35.0, 'none', 270.0)),
    ('20@180:light', ('20kt_light', 20.0, 'light', 180.0)),
    ('12.5@45:moderate', ('12.5kt_from45_moderate', 12.5, 'moderate', 45.0)),
])
def test_parse_wind(text, exp):
    assert compare.parse_wind(text) == exp
    assert compare.wind_label(exp[1], exp[2], exp[3]) == exp[0]


def test_the_default_winds_keep_their_labels():
    assert [compare.wind_label(kt, t, f) for _, kt, t, f in compare.WINDS] == [
        w[0] for w in compare.WINDS]


@pytest.mark.parametrize('text, msg', [
    ('fast', 'expected KT'), ('20@west', 'expected KT'), ('90', '0..80 kt'),
    ('20@400', '0..360 deg'), ('20:gusty', 'one of none, light'), ('nan', '0..80 kt')])
def test_parse_wind_errors(text, msg):
    with pytest.raises(ValueError, match=msg):
        compare.parse_wind(text)


def test_parse_plan(tmp_path):
    p = tmp_path / 'my_plan.yaml'
    p.write_text('x')
    assert compare.parse_plan(str(p)) == ('my_plan', str(p))
    assert compare.parse_plan(f'hills={p}') == ('hills', str(p))
    with pytest.raises(ValueError, match='no such file'):
        compare.parse_plan(str(tmp_path / 'nope.yaml'))
    with pytest.raises(ValueError, match='letters, digits'):
        compare.parse_plan(f'a b={p}')


@pytest.mark.parametrize('argv, msg', [
    (['--wind', '20', '--wind', '20@180'], 'a wind is given twice'),
    (['--wind', 'strong'], "--wind 'strong'"),
    (['--tuned-periods', '10'], '--tuned-periods'),
    (['--tuned-periods', '10,x'], '--tuned-periods'),
    (['--seed', '-1'], '--seed must be non-negative'),
])
def test_bad_case_options_are_named(argv, msg, capsys, tmp_path):
    with pytest.raises(SystemExit) as e:
        compare.main(argv + ['--out', str(tmp_path)])
    assert e.value.code == 2
    assert msg in capsys.readouterr().err
    assert not os.listdir(tmp_path)                       # nothing flown


def test_a_malformed_plan_is_named_before_any_flight(capsys, tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('name: bad\nairspeed_kt: 95\nwaypoints:\n  - {north_m: 0, east_m: 0}\n')
    out = tmp_path / 'out'
    with pytest.raises(SystemExit) as e:
        compare.main(['--plan', str(bad), '--out', str(out), '--tuned-periods', '10,12'])
    err = capsys.readouterr().err
    assert e.value.code == 2 and 'plan bad' in err and 'bad.yaml' in err
    assert 'Traceback' not in err and not out.exists()


def test_custom_plans_and_winds_write_their_own_section(tmp_path, fake, monkeypatch):
    """--plan/--wind: the cases are the product of the given plans and winds (each flown once,
    with its plan file, wind direction and seed), written to OUT/comparison.md, not docs/."""
    plan = os.path.join(ROOT, 'tests', 'plans', 'short_turn_climb.yaml')
    out = tmp_path / 'out'
    assert compare.main(['--plan', plan, '--wind', '25@270:light', '--wind', '10',
                         '--seed', '4', '--tuned-periods', '10,12', '--out', str(out),
                         '--nodes', 'none', '--jobs', '1']) == 0
    doc = (out / 'comparison.md').read_text()
    assert '--plan ' + plan in doc and '--wind 25@270:light --wind 10' in doc
    assert '| short_turn_climb 25kt_from270_light |' in doc and '| short_turn_climb 10kt |' in doc
    assert 'light turbulence with seed 4' in doc and 'tuning run' not in doc
    assert 'L1 period 10 s, NPFG period 12 s' in doc
    specs = [json.load(open(f))['spec'] for f in
             sorted(out.glob('*/compare_job.json'))]
    assert len(specs) == 14                               # 7 controllers x 2 winds, no tuning
    assert {s['plan_file'] for s in specs} == {plan}
    assert {(s['wind_kt'], s['wind_from_deg'], s['seed']) for s in specs} == {
        (25.0, 270.0, 4), (10.0, 180.0, 1)}
    tuned = [s['lateral'] for s in specs if s['controller'] == 'l1' and s['lateral']]
    assert tuned and all(t['period_s'] == 10.0 for t in tuned)
    assert not [s for s in specs if s['controller'] == 'npfg' and s['lateral'] and
                s['lateral'].get('period_s') != 12.0]
