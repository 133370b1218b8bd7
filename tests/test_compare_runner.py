"""`make compare` (benchmarks/compare.py): two campaigns on Dask (the tuning pass and the
comparison), --resume, the headless reference for --partial and the cross-check, the options.
Real flights of a short plan headless on a local cluster (no tuning pass: --tuned-periods)."""
import json
import os
import shutil
import sys

import pytest
import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, 'benchmarks'))
import compare  # noqa: E402

PLAN = os.path.join(ROOT, 'tests', 'plans', 'compare_short.yaml')
NAMES = ['ndi', 'ndi_i', 'pd', 'l1', 'npfg', 'l1_tuned', 'npfg_tuned']


def test_the_specs_are_valid_campaigns():
    from autoflight_bringup.campaign.spec import spec_from_dict
    t = spec_from_dict(compare.tuning_spec('single', 1))
    assert t.mode == 'graph' and t.n_rows == len(compare.L1_PERIODS) + len(compare.NPFG_PERIODS)
    assert t.variant('tune_l1_8') == ('l1', {'traj_ctrl_node': {'l1': {'period_s': 8.0}}})
    assert [c['wind_speed_kt'] for c in t.cells] == [20.0] * t.n_rows
    c = spec_from_dict(compare.comparison_spec(dict(compare.PLANS), compare.WINDS, 1, 'none',
                                               {'l1': 10.0, 'npfg': 12.0}))
    assert c.mode == 'headless' and c.controllers == NAMES
    assert list(c.plans) == ['triangle', 'spiral', 'turn150']
    assert c.n_rows == 3 * 7 * 4 and c.keep == c.n_rows          # every timeseries: the figures
    assert {compare.case_key(r) for r in c.rows()} == {
        f'{p}_{w[0]}_{n}' for p in compare.PLANS for w in compare.WINDS for n in NAMES}


def _table_line(doc, case):
    return next(x for x in doc.splitlines() if x.startswith(f'| {case} |'))


@pytest.mark.campaign
@pytest.mark.slow
def test_compare_flies_resumes_takes_the_reference_and_cross_checks(tmp_path, capsys):
    a, b = tmp_path / 'a', tmp_path / 'b'
    base = ['--nodes', 'none', '--plan', f'stc={PLAN}', '--wind', '10@200', '--tuned-periods',
            '10,12', '--jobs', '2']
    assert compare.main(base + ['--out', str(a)]) == 0
    assert '(7 flights flown, 0 reused)' in capsys.readouterr().out
    doc = (a / 'comparison.md').read_text()
    line = _table_line(doc, 'stc 10kt_from200')
    assert line.count('|') == len(NAMES) + 2 and '(not completed)' not in line
    assert 'two campaigns on Dask' in doc and (a / 'figures' / 'compare_stc_10kt_from200.png').is_file()
    spec = yaml.safe_load((a / 'comparison.yaml').read_text())
    assert [c if isinstance(c, str) else c['name'] for c in spec['controllers']] == NAMES
    assert spec['cases'] == [{'wind_speed_kt': 10.0, 'wind_from_deg': 200.0, 'turbulence': 'none'}]
    runs = json.loads((a / 'compare.json').read_text())['runs']
    assert set(runs) == {f'stc_10kt_from200_{n}' for n in NAMES}
    assert all(r['completed'] for r in runs.values())
    # --resume: nothing flown again, the same numbers; with --headless-ref (itself) the
    # cross-check finds every flight equal
    assert compare.main(base + ['--out', str(a), '--resume', '--headless-ref', str(a)]) == 0
    assert '(0 flights flown, 7 reused)' in capsys.readouterr().out
    doc2 = (a / 'comparison.md').read_text()
    assert _table_line(doc2, 'stc 10kt_from200') == line
    assert 'Cross-check: each of the 7 flights' in doc2
    # a reference that differs in one flight is reported
    ref = tmp_path / 'ref'
    shutil.copytree(a, ref)
    part = sorted((ref / 'comparison' / 'parts').glob('row-*.json'))[3]
    row = json.loads(part.read_text())
    row['lateral_deviation_m.rms'] += 1e-9
    part.write_text(json.dumps(row))
    assert compare.main(base + ['--out', str(a), '--resume', '--headless-ref', str(ref)]) == 0
    assert 'differs from the same flight headless: stc_10kt_from200_l1 lateral_deviation_m.rms' \
        in (a / 'comparison.md').read_text()
    # --partial: nothing flown into b, every case from the reference and marked
    assert compare.main(base + ['--out', str(b), '--partial', '--headless-ref', str(a)]) == 0
    pline = _table_line((b / 'comparison.md').read_text(), 'stc 10kt_from200')
    assert pline.count('†') == len(NAMES) and pline.replace(' †', '') == line
    assert not (b / 'comparison' / 'parts').exists()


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
        compare.main(['--plan', str(bad), '--out', str(out)])     # (before the tuning pass)
    err = capsys.readouterr().err
    assert e.value.code == 2 and 'plan bad' in err and 'bad.yaml' in err
    assert 'Traceback' not in err and not out.exists()


