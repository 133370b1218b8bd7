"""`autoflight fly|step` progress on stderr when it is not a terminal (headless runs, fast)."""
import os
import subprocess
import sys
import time

from autoflight_bringup import cli
from autoflight_bringup.progress import INTERVAL_ENV

PLAN = os.path.join(os.path.dirname(__file__), '..', 'src', 'autoflight_bringup', 'plans',
                    'triangle.yaml')


def test_fly_prints_plain_progress_lines_when_not_a_terminal(tmp_path):
    """The installed command, stderr a pipe: plain lines, one per interval (here 0.3 s instead
    of 10 s), with sim time of the plan's duration (--max-sim-s), real-time factor, segment,
    mode; stdout keeps its one summary line."""
    env = dict(os.environ, **{INTERVAL_ENV: '0.3'})
    p = subprocess.run([sys.executable, '-m', 'autoflight_bringup.cli', 'fly', PLAN,
                        '--nodes', 'none', '--max-sim-s', '10', '--out', str(tmp_path / 'f')],
                       capture_output=True, text=True, env=env, timeout=120)
    assert p.returncode == 0, p.stderr
    lines = [ln for ln in p.stderr.splitlines() if ln.startswith('fly: t ')]
    assert lines, p.stderr
    assert '\r' not in p.stderr and '\x1b' not in p.stderr
    first = lines[0]
    assert ' / 10 s (' in first and 'x real time' in first
    assert 'segment 0 (leg)' in first and first.endswith('waypoint_nav')
    t = [float(ln.split()[2]) for ln in lines]
    assert t == sorted(t) and t[-1] <= 10.0
    assert len(p.stdout.strip().splitlines()) == 2      # the summary and the --max-sim-s note


def test_quiet_and_the_default_interval(tmp_path, capsys, monkeypatch):
    """--quiet prints no progress at all; without it, a run shorter than the interval (10 s by
    default) prints none either when stderr is not a terminal."""
    monkeypatch.setenv(INTERVAL_ENV, '0.01')
    assert cli.main(['fly', PLAN, '--nodes', 'none', '--max-sim-s', '3', '--quiet',
                     '--out', str(tmp_path / 'q')]) == 0
    assert 't ' not in capsys.readouterr().err
    monkeypatch.delenv(INTERVAL_ENV)
    t0 = time.monotonic()
    assert cli.main(['step', '--axis', 'roll', '--amplitude', '10', '--airspeed-kt', '90',
                     '--duration', '1', '--nodes', 'none', '--out', str(tmp_path / 's')]) == 0
    if time.monotonic() - t0 < 10.0:
        assert 'step: t' not in capsys.readouterr().err
