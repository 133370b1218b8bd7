"""``autoflight fly`` on plans the aircraft cannot fly (issue 16): every problem at once (one per
line, exit 2, nothing written), ``--adapt``, ``--max-gradient`` and the ground check from the
plan's ground elevation."""
import csv
import json
import os
import subprocess
import sys

import pytest

ORIGIN = 'origin: {lat_deg: 48.25, lon_deg: 11.65, alt_m: 500}\n'
#: a 250 m fly-by and a 200 m loiter at 90 kt: below the 35 deg bank limit's 344 m (94 kt TAS)
SMALL = ORIGIN + ('waypoints:\n'
                  '  - {north_m: 0, east_m: 0, alt_m: 1000}\n'
                  '  - {north_m: 2500, east_m: 0, alt_m: 1000, radius_m: 250}\n'
                  '  - {north_m: 2500, east_m: 2500, alt_m: 1000, type: loiter, radius_m: 200, '
                  'turns: 0.25}\n')


def _autoflight(*args):
    return subprocess.run([sys.executable, '-m', 'autoflight_bringup.cli', *args],
                          capture_output=True, text=True, timeout=180)


def _plan(tmp_path, text, name='p.yaml'):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def _bad(tmp_path, plan, *args):
    """exit 2, no traceback, the results directory untouched; the stderr lines."""
    out = tmp_path / 'results'
    out.mkdir(exist_ok=True)
    (out / 'keep.txt').write_text('earlier results')
    r = _autoflight('fly', plan, '--out', str(out), '--nodes', 'none', '--quiet', '--no-plots', *args)
    assert r.returncode == 2 and 'Traceback' not in r.stderr, r.stderr
    assert sorted(os.listdir(out)) == ['keep.txt']
    return r.stderr.strip().splitlines()


def test_every_problem_is_listed_one_per_line(tmp_path):
    plan = _plan(tmp_path, ORIGIN + 'waypoints:\n'
                 '  - {north_m: 0, east_m: 0, alt_m: 1000, radius: 3}\n'
                 '  - {north_m: 4000, east_m: abc, alt_m: 1000}\n'
                 '  - {north_m: 4000, east_m: 4000, alt_m: 99999, type: hover}\n'
                 'events:\n  - {t_s: -1, mode: heading_hold}\n', 'bad.yaml')
    lines = _bad(tmp_path, plan)
    assert lines == [
        'autoflight: error: bad.yaml: 6 problems:',
        "autoflight: error:   waypoints[0].radius: unknown key; did you mean 'radius_m'?",
        "autoflight: error:   waypoints[1].east_m: must be a number, got 'abc'",
        'autoflight: error:   waypoints[2].alt_m: must be <= 10000 m MSL, got 99999',
        "autoflight: error:   waypoints[2].type: must be one of fly_by | fly_over | loiter, got 'hover' (did you "
        "mean 'fly_over'?)",
        'autoflight: error:   events[0].t_s: must be >= 0 s, got -1',
        "autoflight: error:   events[0].heading_deg: missing (mode 'heading_hold' needs heading_deg)"]
    # what the aircraft cannot fly: both radii (calm and in wind) and the ground, at once
    plan = _plan(tmp_path, SMALL.replace('alt_m: 1000, type: loiter', 'alt_m: 520, type: loiter')
                 .replace('2500, east_m: 2500', '2500, east_m: 8000'), 'small.yaml')
    lines = _bad(tmp_path, plan, '--wind-kt', '20')
    assert lines[0] == 'autoflight: error: small.yaml: 3 problems:'
    assert lines[1].startswith('autoflight: error:   waypoints[1].radius_m: turn radius 250 m is below 505 m, the '
                               'minimum for the 35 deg bank limit at 90 kt CAS')
    assert '+ 20 kt wind' in lines[1] and 'or --adapt' in lines[1]
    assert lines[2].startswith('autoflight: error:   waypoints[2].radius_m: loiter radius 200 m is below 486 m')  # 520 m
    assert lines[3] == ('autoflight: error:   waypoints[2].alt_m: 520 m MSL is below 530 m MSL, the ground '
                        'elevation 500 m MSL (origin.alt_m) + min_height_agl_m 30 m')
    # one problem: one line, as before
    lines = _bad(tmp_path, _plan(tmp_path, SMALL, 'small.yaml'), '--controller', 'ndi',
                 '--max-gradient', 'steep')
    assert len(lines) == 1 and '--max-gradient must be CLIMB[,DESCENT] in percent' in lines[0]


def test_max_gradient_overrides_the_aircrafts_limit(tmp_path):
    steep = _plan(tmp_path, ORIGIN + 'waypoints:\n'
                  '  - {north_m: 0, east_m: 0, alt_m: 1000}\n'
                  '  - {north_m: 3000, east_m: 0, alt_m: 1360}\n', 'steep.yaml')   # 12 %
    lines = _bad(tmp_path, steep)
    assert len(lines) == 1 and 'steep.yaml: waypoints[1].alt_m: leg waypoints[0] -> ' \
        'waypoints[1]: climb gradient of 12.0 % (+360 m over 3000 m) exceeds the maximum of ' \
        '10 %' in lines[0]
    assert 'maximum of 11 %' in _bad(tmp_path, steep, '--max-gradient', '11,5')[0]
    r = _autoflight('fly', steep, '--out', str(tmp_path / 'o'), '--nodes', 'none', '--quiet',
                    '--max-gradient', '15', '--max-sim-s', '2')
    assert r.returncode == 0, r.stderr
    # flown at the generator's 5 deg (8.7 %): warned
    assert "autoflight: warning: waypoints[1].alt_m: leg waypoints[0] -> waypoints[1]: climb " \
        "gradient of 12.0 % is steeper than the generator's 5 deg (8.7 %)" in r.stderr


@pytest.mark.slow
def test_adapt_flies_the_plan_with_the_radii_raised(tmp_path):
    plan = _plan(tmp_path, SMALL, 'small.yaml')
    assert 'radius 250 m is below 344 m' in _bad(tmp_path, plan)[1]
    out = tmp_path / 'adapted'
    r = _autoflight('fly', plan, '--out', str(out), '--nodes', 'none', '--quiet', '--adapt',
                    '--no-plots')
    assert r.returncode == 0, r.stderr
    warned = [w for w in r.stderr.splitlines() if w.startswith('autoflight: warning: ')]
    assert len(warned) == 2 and 'turn radius 250 m raised to 344 m' in warned[0]
    m = json.loads((out / 'metrics.json').read_text())
    assert m['completed'] and m['adapt'] is True
    assert m['planned']['turn_radii_m'] == [344.0] and m['planned']['loiter_radius_m'] == 344.0
    assert [w for w in m['planned']['warnings']] == [w[len('autoflight: warning: '):]
                                                     for w in warned]
    with open(out / 'timeseries.csv') as f:
        phi = [abs(float(row['phi_deg'])) for row in csv.DictReader(f)]
    assert max(phi) < 36.0                   # within the bank limit (at it in the turns)


@pytest.mark.graph
def test_the_graph_node_checks_the_plan_as_fly_did(tmp_path):
    """The node in the graph gets the run's checks (bank limit, wind, adapt) as parameters."""
    out = tmp_path / 'g'
    r = _autoflight('fly', _plan(tmp_path, SMALL, 'small.yaml'), '--out', str(out), '--nodes',
                    'single', '--quiet', '--adapt', '--no-record', '--max-sim-s', '3')
    assert r.returncode == 0, r.stderr
    assert "[traj_gen_node]: plan: waypoints[1].radius_m: turn radius 250 m raised to 344 m" \
        in r.stderr
    params = (out / 'params.yaml').read_text()
    assert 'adapt: true' in params and 'bank_max_deg: 35.0' in params
    assert json.loads((out / 'metrics.json').read_text())['planned']['loiter_radius_m'] == 344.0


def test_the_ground_check_uses_the_plans_ground_elevation(tmp_path):
    # 20 m MSL is 40 m above a ground at -20 m MSL: flies (it failed at t=0 below a fixed 30 m)
    low = _plan(tmp_path, 'origin: {lat_deg: 52.3, lon_deg: 4.7, alt_m: -20}\nwaypoints:\n'
                '  - {north_m: 0, east_m: 0, alt_m: 20}\n'
                '  - {north_m: 3000, east_m: 0, alt_m: 20}\n', 'low.yaml')
    out = tmp_path / 'low'
    r = _autoflight('fly', low, '--out', str(out), '--nodes', 'none', '--quiet')
    assert r.returncode == 0, r.stderr
    m = json.loads((out / 'metrics.json').read_text())
    assert m['completed'] and m['failure'] is None
    assert (m['ground_alt_m'], m['min_height_agl_m']) == (-20.0, 30.0)
    # a plan ending at its ground elevation (500 m): rejected before flight, not "completed"
    ground = _plan(tmp_path, ORIGIN + 'waypoints:\n'
                   '  - {north_m: 0, east_m: 0, alt_m: 800}\n'
                   '  - {north_m: 3000, east_m: 0, alt_m: 700}\n'
                   '  - {north_m: 6000, east_m: 0, alt_m: 500}\n', 'ground.yaml')
    lines = _bad(tmp_path, ground)
    assert lines == ['autoflight: error: ground.yaml: waypoints[2].alt_m: 500 m MSL is below '
                     '530 m MSL, the ground elevation 500 m MSL (origin.alt_m) + '
                     'min_height_agl_m 30 m']
