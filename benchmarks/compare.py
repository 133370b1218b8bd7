"""`make compare`: the baseline guidance laws against the NDI, same aircraft, plans and winds.

Flies the triangle, the spiral and a plan with a 150° turn (benchmarks/plans/sharp.yaml) at 0, 20
and 40 kt of wind (from 180°) and at 20 kt with light turbulence, with ndi, ndi_i, pd, l1 and npfg
(published defaults) and l1/npfg after one documented tuning pass for this aircraft: a sweep of
the period on the triangle at 20 kt, keeping the value with the smallest RMS |Δy|.
Writes docs/results.md#comparison (appended section) and docs/figures/compare_*.png.

`--nodes single` (default) flies every case through the node graph; `--nodes none` runs the same
per-step code headless (bit-identical results, tests/test_headless.py) in a fraction of the time.
`--plan [NAME=]PATH` and `--wind KT[@FROM_DEG][:TURBULENCE]` (repeatable) replace the plans and
winds (the section then goes to OUT/comparison.md); `--tuned-periods L1_S,NPFG_S` skips the
tuning pass.
"""
import argparse
import glob
import concurrent.futures as cf
import json
import multiprocessing
import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PLANS = {
    'triangle': os.path.join(ROOT, 'src', 'autoflight_bringup', 'plans', 'triangle.yaml'),
    'spiral': os.path.join(ROOT, 'src', 'autoflight_bringup', 'plans', 'spiral.yaml'),
    'turn150': os.path.join(ROOT, 'benchmarks', 'plans', 'sharp.yaml'),
}
#: (label, speed [kt], turbulence, from [deg])
WINDS = [('0kt', 0.0, 'none', 180.0), ('20kt', 20.0, 'none', 180.0), ('40kt', 40.0, 'none', 180.0),
         ('20kt_light', 20.0, 'light', 180.0)]
L1_PERIODS = (8.0, 10.0, 12.0, 14.0, 17.0, 20.0)   # 8 s brackets the optimum (6 s: RMS 116 m)
NPFG_PERIODS = (6.0, 8.0, 10.0, 12.0, 15.0)


L1_DEFAULT_PERIOD_S, NPFG_DEFAULT_PERIOD_S = 17.0, 10.0   # docs/baselines.md
#: rough sim duration of one flight per plan [min], to start the longest first
PLAN_MINUTES = {'spiral': 23.0, 'triangle': 11.5, 'turn150': 7.5}


def spec(plan, controller, wind, turb, lat_cfg, nodes, wind_from_deg=180.0, seed=1,
         plan_file=None):
    """What determines a flight (and nothing else): equal specs are flown once.  ``plan_file``
    for a plan that is not one of PLANS (``--plan``)."""
    sp = {'plan': plan, 'controller': controller, 'wind_kt': wind, 'turbulence': turb,
          'lateral': lat_cfg or None, 'nodes': nodes, 'seed': seed, 'wind_from_deg': wind_from_deg}
    if plan_file is not None and PLANS.get(plan) != plan_file:
        sp['plan_file'] = plan_file
    return sp


def wind_label(kt, turb, from_deg):
    """'20kt', '20kt_light', '35kt_from270_moderate' (from 180° is not named)."""
    return (f'{kt:g}kt' + ('' if from_deg == 180.0 else f'_from{from_deg:g}')
            + ('' if turb == 'none' else f'_{turb}'))


def parse_wind(text):
    """``--wind KT[@FROM_DEG][:TURBULENCE]`` -> (label, kt, turbulence, from_deg), within the
    bounds `autoflight fly` has."""
    from autoflight_bringup.fly_experiment import MAX_WIND_KT, TURBULENCE
    t = text.strip()
    turb = 'none'
    if ':' in t:
        t, turb = t.split(':', 1)
    frm = '180'
    if '@' in t:
        t, frm = t.split('@', 1)
    try:
        kt, from_deg = float(t), float(frm)
    except ValueError:
        raise ValueError(f'--wind {text!r}: expected KT[@FROM_DEG][:TURBULENCE], e.g. 20, '
                         '35@270 or 20@180:light') from None
    if not (0.0 <= kt <= MAX_WIND_KT):
        raise ValueError(f'--wind {text!r}: the speed must be within 0..{MAX_WIND_KT:g} kt')
    if not (0.0 <= from_deg <= 360.0):
        raise ValueError(f'--wind {text!r}: the direction must be within 0..360 deg')
    if turb not in TURBULENCE:
        raise ValueError(f'--wind {text!r}: the turbulence must be one of {", ".join(TURBULENCE)}')
    return wind_label(kt, turb, from_deg), kt, turb, from_deg


def parse_plan(text):
    """``--plan [NAME=]PATH`` -> (name, absolute path); NAME defaults to the file's stem."""
    name, path = text.split('=', 1) if '=' in text else (None, text)
    path = os.path.abspath(os.path.expanduser(path))
    name = name or os.path.splitext(os.path.basename(path))[0]
    if not name or not all(c.isalnum() or c in '-_' for c in name):
        raise ValueError(f'--plan {text!r}: the name {name!r} must be letters, digits, - and _ '
                         '(it names run directories and figures)')
    if not os.path.isfile(path):
        raise ValueError(f'--plan {text!r}: no such file {path}')
    return name, path


def check_cases(plans, winds, seed):
    """Every plan loads and suits every wind (as `autoflight fly` checks it), before a flight
    starts: {plan name: flight-time bound [min]} (the longest is flown first)."""
    from autoflight_bringup.fly_experiment import estimate_duration_s, validate
    minutes = {}
    for name, path in plans.items():
        for (w, kt, turb, frm) in winds:
            try:
                plan, _ = validate(path, 'ndi', kt, frm, turb, seed, 'none', None, 'da42', 20.0)
            except (ValueError, OSError) as e:
                raise ValueError(f'plan {name} ({path}), wind {w}: {e}') from None
        minutes[name] = estimate_duration_s(plan) / 60.0
    return minutes


#: ROS domain of the first worker process; each worker takes the next one for all its flights
#: (Fast DDS aborts on a domain above 232, ROS 2 advises 0..101)
DOMAIN_BASE = 70
MAX_JOBS = 30


def _worker_init(counter):
    with counter.get_lock():
        domain = DOMAIN_BASE + counter.value
        counter.value += 1
    os.environ['ROS_DOMAIN_ID'] = str(domain)


def fly(job):
    """Fly one spec in a worker process (its ROS domain is the worker's: _worker_init)."""
    run_dir, sp = job
    from autoflight_bringup.fly_experiment import run_fly
    ctrl, lat = sp['controller'], sp['lateral']
    extra = {'traj_ctrl_node': {ctrl: dict(lat, bank_max_deg=35.0)}} if lat else None
    res = run_fly(sp.get('plan_file') or PLANS[sp['plan']], run_dir, controller=ctrl, wind_kt=sp['wind_kt'],
                  wind_from_deg=sp['wind_from_deg'], turbulence=sp['turbulence'], seed=sp['seed'],
                  nodes=sp['nodes'], record=False, extra_overrides=extra)
    out = {k: res.get(k) for k in ('completed', 'failure', 'lateral_deviation_m',
                                   'vertical_deviation_m', 'envelope', 'realtime_factor',
                                   'sim_time_s', 'wall_time_s')}
    with open(os.path.join(run_dir, 'compare_job.json'), 'w') as f:   # written last: complete
        json.dump({'spec': sp, 'result': out, 'src_tree': src_tree()}, f, indent=1, default=float)
    return run_dir, out


def src_tree():
    """git's hash of src/ (None outside a git checkout): a resumed compare does not mix flights
    of different code."""
    import subprocess
    try:
        return subprocess.run(['git', 'rev-parse', 'HEAD:src'], cwd=ROOT, capture_output=True,
                              text=True, check=True).stdout.strip() or None
    except (OSError, subprocess.CalledProcessError):
        return None


def src_trees(run_dirs):
    """{src/ tree hash or None (not recorded): number of the runs in ``run_dirs``}."""
    out = {}
    for d in run_dirs:
        try:
            with open(os.path.join(d, 'compare_job.json')) as f:
                tree = json.load(f).get('src_tree')
        except (OSError, ValueError):
            tree = None
        out[tree] = out.get(tree, 0) + 1
    return out


def _trees_text(trees):
    if not trees or len(trees) < 2:
        return ''
    parts = [f'{n} with {t[:10]}' if t else f'{n} unrecorded'
             for t, n in sorted(trees.items(), key=lambda kv: -kv[1])]
    return ('The flights come from more than one version of the code (`--resume-any-src`; '
            'git\'s hash of src/ per flight: ' + ', '.join(parts) + '); the cross-check below '
            'compares each with the same flight headless. ')


def _skey(sp):
    return json.dumps(sp, sort_keys=True)


def finished_runs(out_root, tree=None):
    """{spec key: (run dir, result)} of the finished runs under ``out_root`` (their
    compare_job.json, written last); with ``tree``, not those flown with another src/."""
    found = {}
    for d in sorted(glob.glob(os.path.join(out_root, '*', 'compare_job.json'))):
        try:
            with open(d) as f:
                done = json.load(f)
            if tree and done.get('src_tree') and done['src_tree'] != tree:
                continue                   # other code: fly it again
            found.setdefault(_skey(done['spec']), (os.path.dirname(d), done['result']))
        except (OSError, ValueError, KeyError, TypeError):
            continue                       # an unreadable record is a run to fly again
    return found


class Runner:
    """Flies jobs {key: spec} on ``n`` worker processes, each distinct spec once (longest plan
    first).  ``resume``: a finished run under ``out_root`` with the same spec is reused.
    ``resume='any'`` also reuses runs flown with another src/.
    ``fly=False`` flies nothing: a spec without a finished run is taken from ``fallback``
    ({spec key with nodes 'none': (dir, result)}, a headless compare) and its keys are listed in
    ``from_fallback``.  ``dirs[key]`` is the run directory that holds a key's timeseries.csv."""

    def __init__(self, out_root, n, resume=False, fly=True, fallback=None):
        self.out_root, self.n, self.fly = out_root, n, fly
        # flying goes on only from flights of this src/ (resume='any': of any src/); a report
        # (--partial) takes every finished flight (the cross-check against the headless
        # reference says if one differs)
        self.cache = (finished_runs(out_root) if not fly or resume == 'any' else
                      finished_runs(out_root, src_tree()) if resume else {})
        self.fallback = fallback or {}
        self.dirs, self.by_spec, self.reused, self.flown = {}, {}, 0, 0
        self.from_fallback, self.own = set(), set()     # keys from fallback, own spec keys
        if not 1 <= n <= MAX_JOBS:
            raise SystemExit(f'compare: error: --jobs must be 1..{MAX_JOBS}, got {n}')

    def run(self, jobs):
        todo = {}
        for key, sp in jobs.items():
            sk = _skey(sp)
            if sk in self.by_spec or sk in todo:
                continue
            if sk in self.cache:
                self.by_spec[sk] = self.cache[sk]
                self.own.add(sk)
                self.reused += 1
            elif not self.fly:
                ref = self.fallback.get(_skey(dict(sp, nodes='none')))
                if ref is None:
                    raise SystemExit(f'compare: error: {key} has neither a finished run in '
                                     f'{self.out_root} nor one in the headless reference')
                self.by_spec[sk] = ref
            else:
                todo[sk] = (os.path.join(self.out_root, key), sp)
        order = sorted(todo.values(), key=lambda j: -PLAN_MINUTES.get(j[1]['plan'], 10.0))
        if order:
            counter = multiprocessing.Value('i', 0)
            with cf.ProcessPoolExecutor(max_workers=self.n, initializer=_worker_init,
                                        initargs=(counter,)) as ex:
                futs = {ex.submit(fly, (d, sp)): _skey(sp) for d, sp in order}
                for fut in cf.as_completed(futs):
                    run_dir, r = fut.result()
                    self.by_spec[futs[fut]] = (run_dir, r)
                    self.own.add(futs[fut])
                    self.flown += 1
                    print(f"{os.path.basename(run_dir):40s} completed={r['completed']} "
                          f"max|dy| {r['lateral_deviation_m']['max_abs']:.2f} "
                          f"RMS {r['lateral_deviation_m']['rms']:.2f} "
                          f"({r['realtime_factor']:.1f}x real time)", flush=True)
        out = {}
        for key, sp in jobs.items():
            sk = _skey(sp)
            run_dir, r = self.by_spec[sk]
            self.dirs[key] = run_dir
            out[key] = r
            if sk not in self.own:
                self.from_fallback.add(key)
        return out


def cross_check(runner, ref):
    """Every flight of ``runner`` against the same spec flown headless (``ref``): (number
    compared, [(spec, field, graph value, headless value)] that differ)."""
    fields = (('lateral_deviation_m', 'max_abs'), ('lateral_deviation_m', 'rms'),
              ('vertical_deviation_m', 'max_abs'), ('vertical_deviation_m', 'rms'))
    n, diffs = 0, []
    for sk in sorted(runner.own):
        r, sp = runner.by_spec[sk][1], json.loads(sk)
        hit = ref.get(_skey(dict(sp, nodes='none')))
        if hit is None or sp['nodes'] == 'none':
            continue
        n += 1
        for a, b in fields:
            if r[a][b] != hit[1][a][b] or r['completed'] != hit[1]['completed']:
                diffs.append((sp, f'{a}.{b}', r[a][b], hit[1][a][b]))
    return n, diffs


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument('--nodes', default='single', choices=['single', 'processes', 'none'])
    ap.add_argument('--jobs', type=int, default=2)
    ap.add_argument('--out', default=os.path.join(ROOT, 'out', 'compare'))
    ap.add_argument('--doc', default=None,
                    help='the markdown file whose "## Comparison" section is (re)written '
                         '(default docs/results.md; with --plan or --wind OUT/comparison.md)')
    ap.add_argument('--plan', action='append', metavar='[NAME=]PATH', default=None,
                    help='fly this plan instead of the triangle, spiral and turn150 (repeatable; '
                         'NAME defaults to the file name)')
    ap.add_argument('--wind', action='append', metavar='KT[@FROM_DEG][:TURBULENCE]', default=None,
                    help='fly this wind instead of 0, 20, 40 kt and 20 kt light from 180 deg '
                         '(repeatable), e.g. --wind 35@270 --wind 20@90:moderate')
    ap.add_argument('--seed', type=int, default=1, help='turbulence seed of the cases (default 1)')
    ap.add_argument('--tuned-periods', metavar='L1_S,NPFG_S', default=None,
                    help='take these periods for l1_tuned and npfg_tuned instead of flying the '
                         'tuning pass (e.g. 10,12: the pass of docs/results.md#comparison)')
    ap.add_argument('--resume', action='store_true',
                    help='reuse the finished runs in --out that have the same spec '
                         '(an interrupted `make compare` goes on where it stopped)')
    ap.add_argument('--resume-any-src', action='store_true',
                    help='as --resume, and also reuse the finished runs flown with another src/ '
                         '(the section lists the src/ trees its flights were flown with; '
                         'use --headless-ref to check each flight)')
    ap.add_argument('--headless-ref', metavar='DIR',
                    help='the --out of a `--nodes none` compare: every flight is checked against '
                         'the same flight flown headless (the section says which agree)')
    ap.add_argument('--partial', action='store_true',
                    help='fly nothing: write the section from the finished runs in --out; cases '
                         'not flown yet are taken from --headless-ref and marked')
    args = ap.parse_args(argv)
    if args.partial and not args.headless_ref:
        ap.error('--partial needs --headless-ref (where the cases not flown yet come from)')
    if args.headless_ref and not os.path.isdir(args.headless_ref):
        ap.error(f'--headless-ref {args.headless_ref}: no such directory')
    if args.seed < 0:
        ap.error(f'--seed must be non-negative, got {args.seed}')
    try:
        plans = dict(parse_plan(t) for t in args.plan) if args.plan else dict(PLANS)
        if args.plan and len(plans) < len(args.plan):
            raise ValueError('--plan: two plans have the same name (give NAME=PATH)')
        winds = [parse_wind(t) for t in args.wind] if args.wind else list(WINDS)
        if len({w[0] for w in winds}) < len(winds):
            raise ValueError('--wind: a wind is given twice')
        periods = None
        if args.tuned_periods:
            try:
                periods = [float(v) for v in args.tuned_periods.split(',')]
            except ValueError:
                periods = []
            if len(periods) != 2 or not all(2.0 <= v <= 60.0 for v in periods):
                raise ValueError(f'--tuned-periods {args.tuned_periods!r}: expected two periods '
                                 'L1_S,NPFG_S within 2..60 s, e.g. 10,12')
        PLAN_MINUTES.update(check_cases(plans, winds, args.seed))
    except ValueError as e:
        ap.error(str(e))
    custom = bool(args.plan or args.wind)
    doc = args.doc or (os.path.join(args.out, 'comparison.md') if custom else
                       os.path.join(ROOT, 'docs', 'results.md'))
    ref = finished_runs(args.headless_ref, src_tree()) if args.headless_ref else {}
    t0 = time.monotonic()
    resume = 'any' if args.resume_any_src else args.resume
    runner = Runner(args.out, args.jobs, resume, fly=not args.partial, fallback=ref)
    tune_cfg = {}
    if periods:
        # 1. the tuned periods as given (--tuned-periods): no tuning pass
        tune, best = {}, {'l1': periods[0], 'npfg': periods[1]}
        for law, p0 in (('l1', L1_DEFAULT_PERIOD_S), ('npfg', NPFG_DEFAULT_PERIOD_S)):
            tune_cfg[(law, best[law])] = None if best[law] == p0 else {'period_s': best[law]}
    else:
        # 1. the tuning pass (triangle, 20 kt): the published default is the untuned run itself
        sweep = {'l1': (L1_DEFAULT_PERIOD_S, L1_PERIODS), 'npfg': (NPFG_DEFAULT_PERIOD_S, NPFG_PERIODS)}
        tune_jobs = {}
        for law, (p0, periods_s) in sweep.items():
            for p in periods_s:
                cfg = None if p == p0 else {'period_s': p}
                tune_jobs[f'tune_{law}_{p:g}'] = spec('triangle', law, 20.0, 'none', cfg, args.nodes)
                tune_cfg[(law, p)] = cfg
        tune = runner.run(tune_jobs)
        best = {}
        for law, (_, periods_s) in sweep.items():
            ok = [(tune[f'tune_{law}_{p:g}']['lateral_deviation_m']['rms'], p) for p in periods_s
                  if tune[f'tune_{law}_{p:g}']['completed']]
            if not ok:
                raise SystemExit(f'compare: error: no {law} flight of the tuning pass completed')
            best[law] = min(ok)[1]
    # 2. every case (the tuning pass's flights are not flown again)
    ctrls = [('ndi', 'ndi', None), ('ndi_i', 'ndi_i', None), ('pd', 'pd', None), ('l1', 'l1', None),
             ('npfg', 'npfg', None), ('l1_tuned', 'l1', tune_cfg[('l1', best['l1'])]),
             ('npfg_tuned', 'npfg', tune_cfg[('npfg', best['npfg'])])]
    jobs = {f'{plan}_{w}_{name}': spec(plan, ctrl, wkt, turb, cfg, args.nodes, frm,
                                       args.seed if turb != 'none' else 1, plans[plan])
            for plan in plans for (w, wkt, turb, frm) in winds for (name, ctrl, cfg) in ctrls}
    res = runner.run(jobs)
    wall = time.monotonic() - t0
    with open(os.path.join(args.out, 'compare.json'), 'w') as f:
        json.dump({'tuning': tune, 'best': best, 'runs': res, 'dirs': runner.dirs},
                  f, indent=1, default=float)
    os.makedirs(os.path.dirname(os.path.abspath(doc)), exist_ok=True)
    figs = plot_overlays(runner.dirs, os.path.join(os.path.dirname(os.path.abspath(doc)), 'figures'),
                         [c[0] for c in ctrls], plans, winds)
    flights = [runner.by_spec[sk][1] for sk in runner.own]
    check = cross_check(runner, ref) if ref else None
    trees = src_trees(runner.by_spec[sk][0] for sk in runner.own)
    write_doc(doc, res, tune, best, ctrls, args.nodes, wall, figs,
              flights=flights, reused=runner.reused, marked=runner.from_fallback, check=check,
              total=len(runner.by_spec), trees=trees, plans=plans, winds=winds, seed=args.seed,
              tuned_given=bool(periods), options=_options_text(args))
    print(f'wrote {doc}#comparison ({runner.flown} flights flown, {runner.reused} reused)')
    return 0


def _options_text(args):
    """The options that chose the cases, as given (for the section's first line)."""
    out = [f' --plan {p}' for p in args.plan or ()] + [f' --wind {w}' for w in args.wind or ()]
    if args.seed != 1:
        out.append(f' --seed {args.seed}')
    if args.tuned_periods:
        out.append(f' --tuned-periods {args.tuned_periods}')
    return ''.join(out)


def _read_csv(path):
    import csv
    with open(path, newline='') as f:
        rows = list(csv.DictReader(f))
    return rows


def plot_overlays(dirs, figdir, names, plans=None, winds=None):
    """One figure per plan and wind: the flown paths over each other and Δy(t) of every
    controller (from the runs' timeseries.csv); returns {(plan, wind): file name}."""
    from autoflight_bringup import outputs
    plt = outputs.pyplot()
    os.makedirs(figdir, exist_ok=True)
    figs = {}
    for plan in plans or PLANS:
        for (w, *_rest) in winds or WINDS:
            fig, ax = plt.subplots(1, 2, figsize=(14, 5.5), gridspec_kw={'width_ratios': [1, 1.6]})
            ymax = 1.0
            for i, n in enumerate(names):
                f = os.path.join(dirs.get(f'{plan}_{w}_{n}', ''), 'timeseries.csv')
                if not os.path.exists(f):
                    continue
                rows = _read_csv(f)
                col = lambda k: [float(r[k]) for r in rows]  # noqa: E731
                lw = 1.6 if n == 'ndi' else 0.9
                ax[0].plot(col('east_m'), col('north_m'), lw=lw, label=n, color=f'C{i}')
                dy = col('dev_lat_m')
                if n != 'pd':            # the linear PD's turn deviations would hide the others
                    ymax = max(ymax, max(abs(v) for v in dy if v == v))
                ax[1].plot(col('t_s'), dy, lw=lw, label=n, color=f'C{i}')
            ax[1].set_ylim(-1.3 * ymax, 1.3 * ymax)
            ax[0].set_aspect('equal', adjustable='datalim')
            ax[0].set_xlabel('east [m]')
            ax[0].set_ylabel('north [m]')
            ax[1].set_xlabel('t [s]')
            ax[1].set_ylabel('Δy [m] (right +; pd clipped)')
            for a in ax:
                a.grid(True)
            if ax[1].get_lines():
                ax[1].legend(ncol=4, fontsize=8)
            fig.suptitle(f'{plan}, wind {w}' + (' from 180°' if '_from' not in w else ''))
            fig.tight_layout()
            name = f'compare_{plan}_{w}.png'
            fig.savefig(os.path.join(figdir, name), dpi=80)
            plt.close(fig)
            figs[(plan, w)] = name
    return figs


def _how_flown(nodes, wall, flights, reused, total, options=''):
    sim = sum(r.get('sim_time_s') or 0.0 for r in flights)
    fly_wall = sum(r.get('wall_time_s') or 0.0 for r in flights)
    where = ('through the node graph, all nodes in one process' if nodes == 'single' else
             'through the node graph, one process per node' if nodes == 'processes' else
             'headless (the nodes\' per-step code without ROS; bit-identical to the graph, '
             'tests/test_headless.py)')
    n = len(flights)
    text = (f'Generated by `make compare` (`benchmarks/compare.py --nodes {nodes}{options}`): '
            + (f'{n} flights' if n == total else f'{n} of the {total} flights') +
            f' {where}, {sim / 3600:.1f} h of simulated flight in '
            f'{fly_wall / 3600:.1f} h of wall time summed over them')
    if reused:
        text += f' ({reused} of them from earlier invocations, `--resume`)'
    if n < total:
        text += (f'; the other {total - n} (cells marked †) are not flown through the graph yet: '
                 'their numbers are the same flights headless (`--partial --headless-ref`)')
    return text + f'; this invocation {wall / 60:.0f} min. '


def _check_text(check):
    n, diffs = check
    if not n:
        return []
    if not diffs:
        return [f'Cross-check: each of the {n} flights through the graph gives the same max and RMS '
                '|Δy| and |Δz| as the same flight headless, to the last bit.', '']
    def name(sp):
        lat = sp['lateral'] or {}
        return (f"{sp['plan']} {sp['controller']}" + (f" period {lat['period_s']:g} s" if 'period_s' in lat else '')
                + f" {sp['wind_kt']:g} kt {sp['turbulence']}")
    worst = '; '.join(f"{name(d[0])} {d[1]} {d[2]:.9g} vs {d[3]:.9g}" for d in diffs[:6])
    k = len({json.dumps(d[0], sort_keys=True) for d in diffs})
    return [f'Cross-check: of {n} flights through the graph, {k} '
            f'{"differs" if k == 1 else "differ"} from the same flight headless: {worst}.', '']


def _winds_text(winds, seed):
    frm = {w[3] for w in winds}
    text = (f'Wind from {frm.pop():g}°' if len(frm) == 1 else
            'Wind from the direction in each case\'s name (from 180° where none is named)')
    turb = sorted({w[2] for w in winds} - {'none'})
    if turb:
        text += f'; {" and ".join(turb)} turbulence with seed {seed}'
    return text + '. '


def _tuning_text(best, tuned_given):
    if tuned_given:
        return (f'Tuned periods as given (`--tuned-periods`, no tuning pass in this invocation): '
                f'L1 period {best["l1"]:g} s, NPFG period {best["npfg"]:g} s.')
    return ('Tuning pass (triangle, 20 kt, sweep of the period, smallest RMS |Δy|): '
            f'L1 period {best["l1"]:g} s, NPFG period {best["npfg"]:g} s.')


def write_doc(path, res, tune, best, ctrls, nodes, wall, figs=None, flights=(), reused=0,
              marked=(), check=None, total=None, trees=None, plans=None, winds=None, seed=1,
              tuned_given=False, options=''):
    plans = plans or PLANS
    winds = winds or WINDS
    names = [c[0] for c in ctrls]
    mark = lambda k: ' †' if k in marked else ''  # noqa: E731
    lines = ['', '## Comparison', '',
             _how_flown(nodes, wall, flights, reused, total or len(flights), options) +
             _trees_text(trees) +
             _winds_text(winds, seed) + 'Every controller drives the same command '
             'transformation and inner loop; l1 and npfg replace only the lateral law (the vertical '
             'channel is the NDI\'s). Published defaults: L1 period 17 s, damping 0.75; NPFG period 10 s, '
             'damping 0.7. ' + _tuning_text(best, tuned_given), '']
    if tune:
        lines += ['| tuning run | max \\|Δy\\| [m] | RMS Δy [m] |', '|---|---|---|']
    for k, r in tune.items():
        law, p = k.split('_')[1], float(k.split('_')[2])
        dflt = ' (default)' if p == {'l1': L1_DEFAULT_PERIOD_S, 'npfg': NPFG_DEFAULT_PERIOD_S}[law] else ''
        lines.append(f"| {k}{dflt}{mark(k)} | {r['lateral_deviation_m']['max_abs']:.2f} | "
                     f"{r['lateral_deviation_m']['rms']:.2f} |")
    lines += ([''] if tune else []) + [
              '### max \\|Δy\\| / RMS Δy [m], and the ratio RMS(ndi) / RMS(controller)', '',
              '| case | ' + ' | '.join(names) + ' |', '|---|' + '---|' * len(names)]
    for plan in plans:
        for (w, *_rest) in winds:
            base = res[f'{plan}_{w}_ndi']['lateral_deviation_m']['rms']
            cells = []
            for n in names:
                r = res[f'{plan}_{w}_{n}']
                lat = r['lateral_deviation_m']
                flag = '' if r['completed'] else ' (not completed)'
                cells.append(f"{lat['max_abs']:.1f} / {lat['rms']:.2f} ({base / lat['rms']:.2f})"
                             f"{flag}{mark(f'{plan}_{w}_{n}')}")
            lines.append(f'| {plan} {w} | ' + ' | '.join(cells) + ' |')
    goal = []
    for plan in plans:
        for (w, *_rest) in winds:
            nd = res[f'{plan}_{w}_ndi']['lateral_deviation_m']['rms']
            goal.append(nd <= res[f'{plan}_{w}_l1_tuned']['lateral_deviation_m']['rms'] / 3.0
                        and nd <= res[f'{plan}_{w}_npfg_tuned']['lateral_deviation_m']['rms'] / 2.0)
    lines += ['', f'The project\'s goal (NDI RMS ≤ 1/3 of L1\'s and ≤ 1/2 of NPFG\'s, tuned) holds in '
              f'{sum(goal)} of {len(goal)} cases.', '']
    lines += _check_text(check) if check else []
    if figs:
        lines += ['### Overlaid paths and lateral deviations', '']
        for (plan, w), name in figs.items():
            lines.append(f'- {plan}, {w}: ![](figures/{name})')
        lines.append('')
    text = '# Controller comparison\n'
    if os.path.exists(path):
        with open(path) as f:
            text = f.read()
    if '\n## Comparison\n' in text:
        text = text[:text.index('\n## Comparison\n')]
    with open(path, 'w') as f:
        f.write(text.rstrip('\n') + '\n' + '\n'.join(lines))


if __name__ == '__main__':
    sys.exit(main())
