"""benchmarks/landing.py (make landing): the dispersion's draws are deterministic and the
section renders every case against its bounds from a summary, a failed bound as FAIL (no
flight: synthetic metrics)."""
import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, 'benchmarks'))
import landing  # noqa: E402


def _landing(along=440.0, y=0.2, sink=0.4, bank=1.0, hdg=0.5, stopped=True):
    return {'touched_down': True, 'go_around': False, 'touchdown_along_m': along,
            'touchdown_centreline_m': y, 'touchdown_sink_mps': sink, 'touchdown_bank_deg': bank,
            'touchdown_heading_rel_deg': hdg, 'touchdown_cas_kt': 72.0, 'touchdown_pitch_deg': 3.0,
            'rollout_max_abs_centreline_m': 0.5, 'stopped_on_runway': stopped,
            'stop_along_m': 700.0, 'stop_centreline_m': 0.1}


def test_the_draws_are_deterministic_and_in_range():
    a, b = landing.dispersion_draws(), landing.dispersion_draws()
    assert a == b and len(a) == landing.DISPERSION_N
    assert all(0.0 <= w <= 15.0 and f in (350.0, 170.0) and t in ('none', 'light')
               for _k, w, f, t, _s in a)


def test_the_section_renders_pass_and_fail(tmp_path):
    takeoff = {'lifted_off': True, 'ground_roll_m': 250.0, 'liftoff_cas_kt': 69.0,
               'max_abs_centreline_dev_ground_m': 0.5, 'liftoff_along_m': 250.0}
    runs = {}
    for c in landing.CASES:
        key, bounds = c[0], c[8]
        r = {'completed': True, 'failure': None, 'outer_rate_hz': 100.0, 'mode_history': []}
        if bounds == 'go_around':
            r['landings'] = [{'go_around': True, 'touched_down': False, 't_go_around_s': 150.0,
                              'go_around_height_m': 40.0}]
        else:
            r['landings'] = [_landing(y=3.5 if key == 'landing_08_calm' else 0.2)]
            r['takeoffs'] = [takeoff]
        runs[key] = r
    draws = landing.dispersion_draws()
    for i, (k, *_x) in enumerate(draws):
        runs[k] = {'completed': True, 'landings': [_landing(sink=1.2 if i == 0 else 0.4)]}
    out = tmp_path / 'out'
    out.mkdir()
    (out / 'summary.json').write_text(json.dumps(
        {'cases': [list(c) for c in landing.CASES], 'draws': [list(x) for x in draws],
         'runs': runs, 'wall_s': 60.0, 'dispersion_seed': landing.DISPERSION_SEED}))
    doc = tmp_path / 'results.md'
    doc.write_text('# Results\n\n## Other\n\nkept\n')
    assert landing.main(['--rewrite', '--out', str(out), '--doc', str(doc)]) == 0
    text = doc.read_text()
    assert '## Other\n\nkept' in text and landing.HEADING in text
    assert '| landing_08_calm | calm | touchdown centre line [m] | 3.50 | ±1.5 | **FAIL** |' in text
    assert '| landing_08_tailwind30_260 |' in text and 'go-around at t = 150.0 s' in text
    assert f'**{landing.DISPERSION_N - 1} of {landing.DISPERSION_N}** within the crosswind' in text
    assert 'outer loops at 100 Hz' in text
