"""`make landing` (and the end of `make paper`): automatic takeoff and landing (issue 18) ->
the section "Takeoff and landing" of docs/results.md and OUT/summary.json.

Every flight is `run_fly` headless (`--nodes none`): the circuit (takeoff, pattern, landing to
a stop) in calm air; landing_08 calm and in a 15 kt direct crosswind from 350 deg (from the
left for runway 08) with light turbulence; takeoff_08 calm and in that crosswind; unstable
approaches that must end in a go-around (landing_08 with a 30 kt tailwind, from 260 deg; and,
when it trips the go-around window, a sensor fault below the decision height); and a small
dispersion of DISPERSION_N landings of landing_08 (crosswind 0-15 kt from 350 or 170 deg, no or
light turbulence, turbulence seed: numpy Generator with the fixed seed DISPERSION_SEED).

Bounds (the issue's, DA42 plant): calm air: touchdown within +-60 m of the module's computed
touchdown point (LandingConfig.touchdown_m) and 1.5 m of the centre line, sink <= 0.6 m/s,
|bank| <= 3 deg, |heading - runway| <= 3 deg, stop on the runway, rollout within 2 m of the
centre line; 15 kt crosswind with light turbulence: +-100 m, 3 m, 1.0 m/s, 5 deg, 5 deg.
Takeoff: centre line within 2 m on the ground roll (crosswind: 3 m), lift-off within 3 kt of
V_R, ground roll within +-20 % of the flight manual's figure (not verified in this project:
the flown figure is reported against the module's own estimate, marked unverified).
`--rewrite` renders the section again from OUT/summary.json, flying nothing.
"""
import argparse
import concurrent.futures as cf
import json
import os
import shutil
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PLANS = os.path.join(ROOT, 'src', 'autoflight_bringup', 'plans')
TPLANS = os.path.join(ROOT, 'tests', 'plans')
sys.path.insert(0, os.path.join(ROOT, 'benchmarks'))
HEADING = '## Takeoff and landing'

CIRCUIT = os.path.join(PLANS, 'circuit.yaml')
LANDING = os.path.join(TPLANS, 'landing_08.yaml')
TAKEOFF = os.path.join(TPLANS, 'takeoff_08.yaml')

#: key, plan, wind_kt, wind_from_deg, turbulence, seed, sensors, inject, bounds ('calm' |
#: 'crosswind' | 'go_around'), plots
CASES = [
    ('circuit_calm', CIRCUIT, 0.0, 0.0, 'none', 0, 'ideal', [], 'calm', True),
    ('landing_08_calm', LANDING, 0.0, 0.0, 'none', 0, 'ideal', [], 'calm', True),
    ('landing_08_xwind15_350_light', LANDING, 15.0, 350.0, 'light', 0, 'ideal', [], 'crosswind', True),
    ('takeoff_08_calm', TAKEOFF, 0.0, 0.0, 'none', 0, 'ideal', [], 'calm', True),
    ('takeoff_08_xwind15_350_light', TAKEOFF, 15.0, 350.0, 'light', 0, 'ideal', [], 'crosswind', True),
    ('landing_08_tailwind30_260', LANDING, 30.0, 260.0, 'none', 0, 'ideal', [], 'go_around', True),
]
#: the forced deviation (headless --inject has only the sensor faults: a node fault needs a
#: node graph); added to CASES by main() when FORCED is not None
FORCED = None

DISPERSION_N = 20
DISPERSION_SEED = 18

BOUNDS = {
    'calm': {'along_m': 60.0, 'centreline_m': 1.5, 'sink_mps': 0.6, 'bank_deg': 3.0,
             'heading_deg': 3.0, 'rollout_m': 2.0, 'ground_centreline_m': 2.0},
    'crosswind': {'along_m': 100.0, 'centreline_m': 3.0, 'sink_mps': 1.0, 'bank_deg': 5.0,
                  'heading_deg': 5.0, 'rollout_m': None, 'ground_centreline_m': 3.0},
}
VR_TOL_KT = 3.0
ROLL_TOL = 0.20


def dispersion_draws(n=DISPERSION_N, seed=DISPERSION_SEED):
    """[(key, wind_kt, wind_from_deg, turbulence, seed)] of the dispersion (deterministic)."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        kt = float(np.round(rng.uniform(0.0, 15.0), 2))
        frm = float(rng.choice([350.0, 170.0]))
        turb = str(rng.choice(['none', 'light']))
        sd = int(rng.integers(0, 2 ** 31 - 1))
        out.append((f'disp_{i:02d}', kt, frm, turb, sd))
    return out


def _fly(job):
    key, plan, wind, wind_from, turb, seed, sensors, inject, plots, out_root = job
    from autoflight_bringup.fly_experiment import run_fly
    res = run_fly(plan, os.path.join(out_root, key), wind_kt=wind, wind_from_deg=wind_from,
                  turbulence=turb, seed=seed, nodes='none', record=False, sensors=sensors,
                  inject=inject, plots=plots)
    return key, res


def _configs(plan):
    from traj_gen_node.plan import load_plan
    p = load_plan(plan)
    return p.takeoff, p.landing


def fmt(x, n=2):
    return 'n/a' if x is None or x != x else f'{x:.{n}f}'


def _check(value, bound, ok=None):
    if value is None:
        return 'FAIL (none)'
    if ok is None:
        ok = abs(value) <= bound
    return 'pass' if ok else 'FAIL'


def landing_rows(key, res, td_m, bounds):
    """[(case, quantity, value, bound, status)] of the first landing of ``res``."""
    b = BOUNDS[bounds]
    lnds = res.get('landings') or []
    if not lnds or not lnds[0].get('touched_down'):
        return [(key, 'touchdown', 'no touchdown' + (' (go-around)' if lnds and lnds[0].get(
            'go_around') else ''), 'a landing', 'FAIL')]
    L = lnds[0]
    d = L['touchdown_along_m'] - td_m
    rows = [
        (key, 'touchdown along past the threshold [m] (− computed touchdown '
              f'{td_m:.0f} m)', f"{L['touchdown_along_m']:.1f} ({d:+.1f})", f"±{b['along_m']:g}",
         _check(d, b['along_m'])),
        (key, 'touchdown centre line [m]', fmt(L['touchdown_centreline_m']),
         f"±{b['centreline_m']:g}", _check(L['touchdown_centreline_m'], b['centreline_m'])),
        (key, 'touchdown sink [m/s]', fmt(L['touchdown_sink_mps']), f"≤ {b['sink_mps']:g}",
         _check(L['touchdown_sink_mps'], b['sink_mps'], L['touchdown_sink_mps'] <= b['sink_mps'])),
        (key, 'touchdown bank [°]', fmt(L['touchdown_bank_deg']), f"±{b['bank_deg']:g}",
         _check(L['touchdown_bank_deg'], b['bank_deg'])),
        (key, 'touchdown heading − runway [°]', fmt(L['touchdown_heading_rel_deg']),
         f"±{b['heading_deg']:g}", _check(L['touchdown_heading_rel_deg'], b['heading_deg'])),
        (key, 'touchdown CAS [kt] / pitch [°]', f"{fmt(L['touchdown_cas_kt'], 1)} / "
         f"{fmt(L['touchdown_pitch_deg'], 1)}", '—', 'info'),
        (key, 'stopped on the runway (stop along / centre line [m])',
         f"{'yes' if L.get('stopped_on_runway') else 'no'} ({fmt(L.get('stop_along_m'), 0)} / "
         f"{fmt(L.get('stop_centreline_m'))})", 'on the runway',
         'pass' if L.get('stopped_on_runway') else 'FAIL'),
    ]
    if b['rollout_m'] is not None:
        rows.append((key, 'rollout max \\|centre line\\| [m]', fmt(L['rollout_max_abs_centreline_m']),
                     f"≤ {b['rollout_m']:g}", _check(L['rollout_max_abs_centreline_m'],
                                                     b['rollout_m'])))
    else:
        rows.append((key, 'rollout max \\|centre line\\| [m]', fmt(L['rollout_max_abs_centreline_m']),
                     '— (no bound in crosswind)', 'info'))
    return rows


def takeoff_rows(key, res, tcfg, bounds):
    b = BOUNDS[bounds]
    tos = res.get('takeoffs') or []
    if not tos or not tos[0].get('lifted_off'):
        return [(key, 'lift-off', 'no lift-off', 'a takeoff', 'FAIL')]
    T = tos[0]
    vr = tcfg.rotation_airspeed_kt
    est = tcfg.ground_roll_m
    rel = T['ground_roll_m'] / est - 1.0
    return [
        (key, 'ground roll max \\|centre line\\| [m]', fmt(T['max_abs_centreline_dev_ground_m']),
         f"≤ {b['ground_centreline_m']:g}", _check(T['max_abs_centreline_dev_ground_m'],
                                                   b['ground_centreline_m'])),
        (key, f'lift-off CAS [kt] (V_R {vr:g})', fmt(T['liftoff_cas_kt'], 1),
         f'{vr - VR_TOL_KT:g}–{vr + VR_TOL_KT:g}', _check(T['liftoff_cas_kt'] - vr, VR_TOL_KT)),
        (key, 'ground roll [m] (vs the module\'s estimate '
              f'{est:.0f} m: the DA42 AFM figure is not verified)', f"{T['ground_roll_m']:.0f} "
         f"({rel:+.0%})", f'AFM ±{ROLL_TOL:.0%} (unverified; estimate ±20 %: '
         f'{est * (1 - ROLL_TOL):.0f}–{est * (1 + ROLL_TOL):.0f})',
         'UNVERIFIED (' + ('within' if abs(rel) <= ROLL_TOL else 'outside') + ' ±20 % of the estimate)'),
    ]


def go_around_rows(key, res):
    lnds = res.get('landings') or []
    ga = bool(lnds) and any(L.get('go_around') for L in lnds)
    g = next((L for L in lnds if L.get('go_around')), {})
    td = any(L.get('touched_down') for L in lnds)
    v = (f"go-around at t = {fmt(g.get('t_go_around_s'), 1)} s, {fmt(g.get('go_around_height_m'), 1)} m "
         f"above the runway" if ga else ('landed' if td else 'no go-around, no landing'))
    reason = next((m['reason'] for m in res.get('mode_history', []) if m['mode'] == 'go_around'), '')
    return [(key, 'unstable approach → go-around', v + (f' ({reason})' if reason else ''),
             'go-around', 'pass' if ga and not td else 'FAIL')]


def case_rows(case, res):
    key, plan, _w, _f, _t, _s, _sens, _inj, bounds, _p = case
    tcfg, lcfg = _configs(plan)
    fail = res.get('failure')
    rows = [(key, 'flight completed', 'yes' if res.get('completed') else
             'no' + (f" ({str(fail).replace('|', '/')})" if fail else ''), 'completed',
             'pass' if res.get('completed') else 'FAIL')]
    if bounds == 'go_around':
        return rows + go_around_rows(key, res)
    if tcfg is not None:
        rows += takeoff_rows(key, res, tcfg, bounds)
        env = res.get('envelope') or {}
        if tcfg is not None and lcfg is None:
            rows.append((key, 'max \\|bank\\| of the flight [°]', fmt(env.get('max_bank_deg'), 1),
                         '—', 'info'))
    if lcfg is not None:
        rows += landing_rows(key, res, lcfg.touchdown_m, bounds)
    return rows


def within(L, td_m, bounds):
    """A dispersion landing within the touchdown bounds ``bounds`` (and stopped on the runway)."""
    b = BOUNDS[bounds]
    return bool(L and L.get('touched_down') and abs(L['touchdown_along_m'] - td_m) <= b['along_m']
                and abs(L['touchdown_centreline_m']) <= b['centreline_m']
                and L['touchdown_sink_mps'] <= b['sink_mps']
                and abs(L['touchdown_bank_deg']) <= b['bank_deg']
                and abs(L['touchdown_heading_rel_deg']) <= b['heading_deg']
                and L.get('stopped_on_runway'))


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument('--out', default=os.path.join(ROOT, 'out', 'landing'))
    ap.add_argument('--jobs', type=int, default=2)
    ap.add_argument('--doc', default=os.path.join(ROOT, 'docs', 'results.md'))
    ap.add_argument('--rewrite', action='store_true',
                    help="write the section again from OUT's summary.json (no flight)")
    args = ap.parse_args(argv)
    from sections import replace_section
    os.makedirs(args.out, exist_ok=True)
    if args.rewrite:
        with open(os.path.join(args.out, 'summary.json')) as f:
            d = json.load(f)
    else:
        t0 = time.monotonic()
        cases = CASES + ([FORCED] if FORCED is not None else [])
        draws = dispersion_draws()
        jobs = [(k, p, w, wf, tb, sd, sens, inj, plots, args.out)
                for (k, p, w, wf, tb, sd, sens, inj, _b, plots) in cases]
        jobs += [(k, LANDING, w, wf, tb, sd, 'ideal', [], False, args.out)
                 for (k, w, wf, tb, sd) in draws]
        runs = {}
        with cf.ProcessPoolExecutor(max_workers=args.jobs) as ex:
            for key, r in ex.map(_fly, jobs):
                runs[key] = r
                L = (r.get('landings') or [{}])[0]
                print(f"{key:32s} completed={r['completed']} touchdown "
                      f"{fmt(L.get('touchdown_along_m'), 1)} m y {fmt(L.get('touchdown_centreline_m'))} "
                      f"sink {fmt(L.get('touchdown_sink_mps'))} go_around={L.get('go_around')}",
                      flush=True)
        d = {'cases': [list(c) for c in cases], 'draws': [list(x) for x in draws],
             'runs': runs, 'wall_s': time.monotonic() - t0,
             'dispersion_seed': DISPERSION_SEED}
        with open(os.path.join(args.out, 'summary.json'), 'w') as f:
            json.dump(d, f, indent=1, default=float)
    figs = copy_figures(args.out, args.doc)
    replace_section(args.doc, HEADING, doc_lines(d, figs, args.out))
    print(f'wrote {args.doc}')
    return 0


#: (case, plot, docs/figures file): the circuit's, and the crosswind landing's top view
FIGURES = (('circuit_calm', 'approach_side', 'landing_approach_side.png'),
           ('circuit_calm', 'approach_top', 'landing_approach_top.png'),
           ('circuit_calm', 'takeoff', 'landing_takeoff.png'),
           ('landing_08_xwind15_350_light', 'approach_top', 'landing_xwind15_approach_top.png'))


def copy_figures(out, doc):
    """The circuit's approach and takeoff plots (and the crosswind landing's top view) copied
    to docs/figures/landing_*.png."""
    figdir = os.path.join(os.path.dirname(os.path.abspath(doc)), 'figures')
    os.makedirs(figdir, exist_ok=True)
    got = []
    for case, src, dst in FIGURES:
        p = os.path.join(out, case, 'plots', src + '.png')
        if os.path.exists(p):
            shutil.copyfile(p, os.path.join(figdir, dst))
            got.append(dst)
    return got


def _stats(vals):
    v = np.array([x for x in vals if x is not None and x == x], float)
    if not len(v):
        return 'n/a', 'n/a', 'n/a'
    return fmt(v.min()), fmt(float(np.median(v))), fmt(v.max())


def doc_lines(d, figs, out):
    runs = d['runs']
    cases = [tuple(c) for c in d['cases']]
    rates = sorted({r['outer_rate_hz'] for r in runs.values() if r.get('outer_rate_hz')})
    L = ['Generated by `make landing` (`benchmarks/landing.py`, also run by `make paper`; '
         '`--rewrite` renders this from `out/landing/summary.json`): automatic takeoff and '
         'landing (issue 18, docs/takeoff_landing.md), every flight headless (`--nodes none`), '
         'NDI trajectory controller, DA42 plant, ideal sensors, outer loops at '
         + (', '.join(f'{x:g}' for x in rates) or 'n/a') + ' Hz (the aircraft file\'s '
         f'`outer_rate_hz`; plant 100 Hz). Wall time {d["wall_s"] / 60:.1f} min on 2 workers. '
         'Runway 08 (heading 080°, 1500 m × 30 m, 500 m MSL, synthetic); wind from 350° is a '
         'direct crosswind from the left, from 170° from the right, from 260° a tailwind. '
         'Touchdown along is measured against the module\'s computed touchdown point '
         '(`LandingConfig.touchdown_m`, the end of the planned flare), not the glide path\'s '
         'aim point.',
         '',
         '| case | wind | quantity | value | bound | result |',
         '|---|---|---|---|---|---|']
    n_fail = 0
    for c in cases:
        key = c[0]
        r = runs[key]
        w = ('calm' if c[2] == 0.0 else f"{c[2]:g} kt from {c[3]:g}°") + (f", {c[4]}" if c[4] != 'none' else '') + (
            f", {c[6]} sensors, inject {' '.join(c[7])}" if c[7] else '')
        for (_k, q, v, b, s) in case_rows(c, r):
            n_fail += s.startswith('FAIL')
            L.append(f'| {key} | {w} | {q} | {v} | {b} | **{s}** |' if s.startswith('FAIL')
                     else f'| {key} | {w} | {q} | {v} | {b} | {s} |')
    L += ['', f'{n_fail} of the checks above FAIL.' if n_fail else 'Every check above passes.',
          '',
          'The ground-roll bound of the issue (±20 % of the flight manual\'s figure) is not '
          'checked: the DA42 AFM take-off ground roll is not verified in this project; the '
          'flown ground roll is shown against the module\'s own estimate '
          '(docs/takeoff_landing.md#performance-estimates-estimates-not-afm-figures). '
          'A forced glide-path deviation is not flown: headless (`--nodes none`) `--inject` has '
          'only the sensor faults, which act on the navigation estimate the go-around monitor '
          'itself uses (tried by hand: `--sensors nominal --inject pitot_block@150` and '
          '`baro_drift:40@140` on landing_08 both landed, no go-around); the node faults '
          '(freeze, nan, drop, kill of a node) need a node graph. The only unstable approach '
          'here is the tailwind.', '']
    # the dispersion
    _tc, lcfg = _configs(LANDING)
    td_m = lcfg.touchdown_m
    draws = [tuple(x) for x in d['draws']]
    lands = [(x, (runs[x[0]].get('landings') or [{}])[0]) for x in draws]
    ok_x = sum(within(l, td_m, 'crosswind') for _x, l in lands)
    ok_c = sum(within(l, td_m, 'calm') for _x, l in lands)
    n_td = sum(bool(l.get('touched_down')) for _x, l in lands)
    n_ga = sum(bool(l.get('go_around')) for _x, l in lands)
    q = lambda k: [l.get(k) for _x, l in lands if l.get('touched_down')]  # noqa: E731
    L += [f'### Dispersion: {len(draws)} landings of landing_08',
          '',
          f'Crosswind uniform 0–15 kt, from 350° or 170° (either side), turbulence none or light, '
          f'turbulence seed: numpy `default_rng({d["dispersion_seed"]})` '
          '(`benchmarks/landing.py` `dispersion_draws`). '
          f'{n_td} of {len(draws)} touched down, {n_ga} went around; '
          f'**{ok_x} of {len(draws)}** within the crosswind bounds (±100 m, 3 m, 1.0 m/s, 5°, 5°, '
          f'stopped on the runway), {ok_c} of {len(draws)} within the calm-air bounds '
          '(±60 m, 1.5 m, 0.6 m/s, 3°, 3°).',
          '',
          '| quantity | min | median | max |',
          '|---|---|---|---|']
    along = [v - td_m for v in q('touchdown_along_m')]
    for name, vals in (('touchdown along − computed touchdown [m]', along),
                       ('touchdown centre line [m]', q('touchdown_centreline_m')),
                       ('\\|touchdown centre line\\| [m]', [abs(v) for v in q('touchdown_centreline_m')]),
                       ('touchdown sink [m/s]', q('touchdown_sink_mps')),
                       ('touchdown bank [°]', q('touchdown_bank_deg')),
                       ('touchdown heading − runway [°]', q('touchdown_heading_rel_deg')),
                       ('rollout max \\|centre line\\| [m]', q('rollout_max_abs_centreline_m'))):
        a, m, b = _stats(vals)
        L.append(f'| {name} | {a} | {m} | {b} |')
    L += ['', '<details><summary>the 20 draws</summary>', '',
          '| flight | wind | turbulence (seed) | along − td [m] | y [m] | sink [m/s] | bank [°] | '
          'heading [°] | stopped on runway | within crosswind bounds |',
          '|---|---|---|---|---|---|---|---|---|---|']
    for (k, w, wf, tb, sd), l in lands:
        if l.get('touched_down'):
            L.append(f"| {k} | {w:g} kt from {wf:g}° | {tb} ({sd}) | "
                     f"{l['touchdown_along_m'] - td_m:+.1f} | {fmt(l['touchdown_centreline_m'])} | "
                     f"{fmt(l['touchdown_sink_mps'])} | {fmt(l['touchdown_bank_deg'])} | "
                     f"{fmt(l['touchdown_heading_rel_deg'])} | {'yes' if l.get('stopped_on_runway') else 'no'} | "
                     f"{'yes' if within(l, td_m, 'crosswind') else '**no**'} |")
        else:
            L.append(f"| {k} | {w:g} kt from {wf:g}° | {tb} ({sd}) | no touchdown"
                     f"{' (go-around)' if l.get('go_around') else ''} | | | | | | **no** |")
    L += ['', '</details>', '']
    if figs:
        L += ['### Figures (the circuit in calm air; the crosswind landing)', '']
        cap = {'landing_approach_side.png': 'Approach, side view: height of the reference point '
               '(CG) above the runway against the distance from the threshold; glide path and '
               'flare (wheel height + the CG height), aim point, planned and flown touchdown.',
               'landing_approach_top.png': 'Approach, top view: cross-track against '
               'along-track, runway outline, touchdown.',
               'landing_takeoff.png': 'Takeoff: height and centre-line deviation against the '
               'distance from the threshold, lift-off, the module\'s ground-roll estimate.',
               'landing_xwind15_approach_top.png': 'landing_08 in 15 kt crosswind from 350° '
               '(from the left) with light turbulence, top view: the drift in the flare and '
               'decrab.'}
        for f in figs:
            L += [f'![{f}](figures/{f})', '', cap.get(f, ''), '']
    return L


if __name__ == '__main__':
    raise SystemExit(main())
