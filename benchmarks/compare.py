"""`make compare`: the baseline guidance laws against the NDI, same aircraft, plans and winds.

Flies the triangle, the spiral and a plan with a 150° turn (benchmarks/plans/sharp.yaml) at 0, 20
and 40 kt of wind (from 180°) and at 20 kt with light turbulence, with ndi, ndi_i, pd, l1 and npfg
(published defaults) and l1/npfg after one documented tuning pass for this aircraft: a sweep of
the period on the triangle at 20 kt, keeping the value with the smallest RMS |Δy|.
Writes docs/results.md#comparison (appended section) and docs/figures/compare_*.png.

`--nodes single` (default) flies every case through the node graph; `--nodes none` runs the same
per-step code headless (bit-identical results, tests/test_headless.py) in a fraction of the time.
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
WINDS = [('0kt', 0.0, 'none'), ('20kt', 20.0, 'none'), ('40kt', 40.0, 'none'), ('20kt_light', 20.0, 'light')]
L1_PERIODS = (8.0, 10.0, 12.0, 14.0, 17.0, 20.0)   # 8 s brackets the optimum (6 s: RMS 116 m)
NPFG_PERIODS = (6.0, 8.0, 10.0, 12.0, 15.0)


L1_DEFAULT_PERIOD_S, NPFG_DEFAULT_PERIOD_S = 17.0, 10.0   # docs/baselines.md
#: rough sim duration of one flight per plan [min], to start the longest first
PLAN_MINUTES = {'spiral': 23.0, 'triangle': 11.5, 'turn150': 7.5}


def spec(plan, controller, wind, turb, lat_cfg, nodes):
    """What determines a flight (and nothing else): equal specs are flown once."""
    return {'plan': plan, 'controller': controller, 'wind_kt': wind, 'turbulence': turb,
            'lateral': lat_cfg or None, 'nodes': nodes, 'seed': 1, 'wind_from_deg': 180.0}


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
    res = run_fly(PLANS[sp['plan']], run_dir, controller=ctrl, wind_kt=sp['wind_kt'],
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
        order = sorted(todo.values(), key=lambda j: -PLAN_MINUTES[j[1]['plan']])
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
    ap.add_argument('--doc', default=os.path.join(ROOT, 'docs', 'results.md'))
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
    ref = finished_runs(args.headless_ref, src_tree()) if args.headless_ref else {}
    t0 = time.monotonic()
    resume = 'any' if args.resume_any_src else args.resume
    runner = Runner(args.out, args.jobs, resume, fly=not args.partial, fallback=ref)
    # 1. the tuning pass (triangle, 20 kt): the published default is the untuned run itself
    sweep = {'l1': (L1_DEFAULT_PERIOD_S, L1_PERIODS), 'npfg': (NPFG_DEFAULT_PERIOD_S, NPFG_PERIODS)}
    tune_jobs, tune_cfg = {}, {}
    for law, (p0, periods) in sweep.items():
        for p in periods:
            cfg = None if p == p0 else {'period_s': p}
            tune_jobs[f'tune_{law}_{p:g}'] = spec('triangle', law, 20.0, 'none', cfg, args.nodes)
            tune_cfg[(law, p)] = cfg
    tune = runner.run(tune_jobs)
    best = {}
    for law, (_, periods) in sweep.items():
        ok = [(tune[f'tune_{law}_{p:g}']['lateral_deviation_m']['rms'], p) for p in periods
              if tune[f'tune_{law}_{p:g}']['completed']]
        best[law] = min(ok)[1]
    # 2. every case (the tuning pass's flights are not flown again)
    ctrls = [('ndi', 'ndi', None), ('ndi_i', 'ndi_i', None), ('pd', 'pd', None), ('l1', 'l1', None),
             ('npfg', 'npfg', None), ('l1_tuned', 'l1', tune_cfg[('l1', best['l1'])]),
             ('npfg_tuned', 'npfg', tune_cfg[('npfg', best['npfg'])])]
    jobs = {f'{plan}_{w}_{name}': spec(plan, ctrl, wkt, turb, cfg, args.nodes)
            for plan in PLANS for (w, wkt, turb) in WINDS for (name, ctrl, cfg) in ctrls}
    res = runner.run(jobs)
    wall = time.monotonic() - t0
    with open(os.path.join(args.out, 'compare.json'), 'w') as f:
        json.dump({'tuning': tune, 'best': best, 'runs': res, 'dirs': runner.dirs},
                  f, indent=1, default=float)
    figs = plot_overlays(runner.dirs, os.path.join(os.path.dirname(args.doc), 'figures'),
                         [c[0] for c in ctrls])
    flights = [runner.by_spec[sk][1] for sk in runner.own]
    check = cross_check(runner, ref) if ref else None
    trees = src_trees(runner.by_spec[sk][0] for sk in runner.own)
    write_doc(args.doc, res, tune, best, ctrls, args.nodes, wall, figs,
              flights=flights, reused=runner.reused, marked=runner.from_fallback, check=check,
              total=len(runner.by_spec), trees=trees)
    print(f'wrote {args.doc}#comparison ({runner.flown} flights flown, {runner.reused} reused)')
    return 0


def _read_csv(path):
    import csv
    with open(path, newline='') as f:
        rows = list(csv.DictReader(f))
    return rows


def plot_overlays(dirs, figdir, names):
    """One figure per plan and wind: the flown paths over each other and Δy(t) of every
    controller (from the runs' timeseries.csv); returns {(plan, wind): file name}."""
    from autoflight_bringup import outputs
    plt = outputs.pyplot()
    os.makedirs(figdir, exist_ok=True)
    figs = {}
    for plan in PLANS:
        for (w, _, _) in WINDS:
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
            ax[1].legend(ncol=4, fontsize=8)
            fig.suptitle(f'{plan}, wind {w} from 180°')
            fig.tight_layout()
            name = f'compare_{plan}_{w}.png'
            fig.savefig(os.path.join(figdir, name), dpi=80)
            plt.close(fig)
            figs[(plan, w)] = name
    return figs


def _how_flown(nodes, wall, flights, reused, total):
    sim = sum(r.get('sim_time_s') or 0.0 for r in flights)
    fly_wall = sum(r.get('wall_time_s') or 0.0 for r in flights)
    where = ('through the node graph, all nodes in one process' if nodes == 'single' else
             'through the node graph, one process per node' if nodes == 'processes' else
             'headless (the nodes\' per-step code without ROS; bit-identical to the graph, '
             'tests/test_headless.py)')
    n = len(flights)
    text = (f'Generated by `make compare` (`benchmarks/compare.py --nodes {nodes}`): '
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


def write_doc(path, res, tune, best, ctrls, nodes, wall, figs=None, flights=(), reused=0,
              marked=(), check=None, total=None, trees=None):
    names = [c[0] for c in ctrls]
    mark = lambda k: ' †' if k in marked else ''  # noqa: E731
    lines = ['', '## Comparison', '',
             _how_flown(nodes, wall, flights, reused, total or len(flights)) + _trees_text(trees) +
             'Wind from 180°; light turbulence with seed 1. Every controller drives the same command '
             'transformation and inner loop; l1 and npfg replace only the lateral law (the vertical '
             'channel is the NDI\'s). Published defaults: L1 period 17 s, damping 0.75; NPFG period 10 s, '
             f'damping 0.7. Tuning pass (triangle, 20 kt, sweep of the period, smallest RMS |Δy|): '
             f'L1 period {best["l1"]:g} s, NPFG period {best["npfg"]:g} s.', '',
             '| tuning run | max \\|Δy\\| [m] | RMS Δy [m] |', '|---|---|---|']
    for k, r in tune.items():
        law, p = k.split('_')[1], float(k.split('_')[2])
        dflt = ' (default)' if p == {'l1': L1_DEFAULT_PERIOD_S, 'npfg': NPFG_DEFAULT_PERIOD_S}[law] else ''
        lines.append(f"| {k}{dflt}{mark(k)} | {r['lateral_deviation_m']['max_abs']:.2f} | "
                     f"{r['lateral_deviation_m']['rms']:.2f} |")
    lines += ['', '### max \\|Δy\\| / RMS Δy [m], and the ratio RMS(ndi) / RMS(controller)', '',
              '| case | ' + ' | '.join(names) + ' |', '|---|' + '---|' * len(names)]
    for plan in PLANS:
        for (w, _, _) in WINDS:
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
    for plan in PLANS:
        for (w, _, _) in WINDS:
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
    with open(path) as f:
        text = f.read()
    if '\n## Comparison\n' in text:
        text = text[:text.index('\n## Comparison\n')]
    with open(path, 'w') as f:
        f.write(text.rstrip('\n') + '\n' + '\n'.join(lines))


if __name__ == '__main__':
    sys.exit(main())
