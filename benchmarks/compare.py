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
import concurrent.futures as cf
import json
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


def fly(job):
    run_dir, sp, domain = job
    os.environ['ROS_DOMAIN_ID'] = str(domain)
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
        json.dump({'spec': sp, 'result': out}, f, indent=1, default=float)
    return run_dir, out


class Runner:
    """Flies jobs {key: spec} on ``n`` worker processes, each distinct spec once (longest plan
    first); with ``resume`` a run directory whose compare_job.json has the same spec is reused.
    ``dirs[key]`` is the run directory that holds a key's timeseries.csv."""

    def __init__(self, out_root, n, resume=False):
        self.out_root, self.n, self.resume = out_root, n, resume
        self.dirs, self.by_spec, self.reused, self.flown = {}, {}, 0, 0
        self._domain = iter(range(200, 10_000))

    def _cached(self, run_dir, sp):
        try:
            with open(os.path.join(run_dir, 'compare_job.json')) as f:
                done = json.load(f)
        except (OSError, ValueError):
            return None
        return done['result'] if done.get('spec') == sp else None

    def run(self, jobs):
        todo = {}
        for key, sp in jobs.items():
            sk = json.dumps(sp, sort_keys=True)
            if sk in self.by_spec or sk in todo:
                continue
            run_dir = os.path.join(self.out_root, key)
            hit = self._cached(run_dir, sp) if self.resume else None
            if hit is not None:
                self.by_spec[sk] = (run_dir, hit)
                self.reused += 1
            else:
                todo[sk] = (run_dir, sp)
        order = sorted(todo.values(), key=lambda j: -PLAN_MINUTES[j[1]['plan']])
        with cf.ProcessPoolExecutor(max_workers=self.n) as ex:
            futs = {ex.submit(fly, (d, sp, next(self._domain))): json.dumps(sp, sort_keys=True)
                    for d, sp in order}
            for fut in cf.as_completed(futs):
                run_dir, r = fut.result()
                self.by_spec[futs[fut]] = (run_dir, r)
                self.flown += 1
                print(f"{os.path.basename(run_dir):40s} completed={r['completed']} "
                      f"max|dy| {r['lateral_deviation_m']['max_abs']:.2f} "
                      f"RMS {r['lateral_deviation_m']['rms']:.2f} "
                      f"({r['realtime_factor']:.1f}x real time)", flush=True)
        out = {}
        for key, sp in jobs.items():
            run_dir, r = self.by_spec[json.dumps(sp, sort_keys=True)]
            self.dirs[key] = run_dir
            out[key] = r
        return out


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument('--nodes', default='single', choices=['single', 'processes', 'none'])
    ap.add_argument('--jobs', type=int, default=2)
    ap.add_argument('--out', default=os.path.join(ROOT, 'out', 'compare'))
    ap.add_argument('--doc', default=os.path.join(ROOT, 'docs', 'results.md'))
    ap.add_argument('--resume', action='store_true',
                    help='reuse the finished runs in --out that have the same spec '
                         '(an interrupted `make compare` goes on where it stopped)')
    args = ap.parse_args(argv)
    t0 = time.monotonic()
    runner = Runner(args.out, args.jobs, args.resume)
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
    flights = [r for _, r in runner.by_spec.values()]
    write_doc(args.doc, res, tune, best, ctrls, args.nodes, wall, figs,
              flights=flights, reused=runner.reused)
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


def _how_flown(nodes, wall, flights, reused):
    sim = sum(r.get('sim_time_s') or 0.0 for r in flights)
    fly_wall = sum(r.get('wall_time_s') or 0.0 for r in flights)
    where = ('through the node graph, all nodes in one process' if nodes == 'single' else
             'through the node graph, one process per node' if nodes == 'processes' else
             'headless (the nodes\' per-step code without ROS; bit-identical to the graph, '
             'tests/test_headless.py)')
    text = (f'Generated by `make compare` (`benchmarks/compare.py --nodes {nodes}`): '
            f'{len(flights)} flights {where}, {sim / 3600:.1f} h of simulated flight in '
            f'{fly_wall / 3600:.1f} h of wall time summed over the flights')
    if reused:
        text += f' ({reused} of them from an interrupted run, `--resume`)'
    return text + f'; this invocation {wall / 60:.0f} min. '


def write_doc(path, res, tune, best, ctrls, nodes, wall, figs=None, flights=(), reused=0):
    names = [c[0] for c in ctrls]
    lines = ['', '## Comparison', '',
             _how_flown(nodes, wall, flights, reused) +
             'Wind from 180°; light turbulence with seed 1. Every controller drives the same command '
             'transformation and inner loop; l1 and npfg replace only the lateral law (the vertical '
             'channel is the NDI\'s). Published defaults: L1 period 17 s, damping 0.75; NPFG period 10 s, '
             f'damping 0.7. Tuning pass (triangle, 20 kt, sweep of the period, smallest RMS |Δy|): '
             f'L1 period {best["l1"]:g} s, NPFG period {best["npfg"]:g} s.', '',
             '| tuning run | max \\|Δy\\| [m] | RMS Δy [m] |', '|---|---|---|']
    for k, r in tune.items():
        law, p = k.split('_')[1], float(k.split('_')[2])
        dflt = ' (default)' if p == {'l1': L1_DEFAULT_PERIOD_S, 'npfg': NPFG_DEFAULT_PERIOD_S}[law] else ''
        lines.append(f"| {k}{dflt} | {r['lateral_deviation_m']['max_abs']:.2f} | {r['lateral_deviation_m']['rms']:.2f} |")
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
                cells.append(f"{lat['max_abs']:.1f} / {lat['rms']:.2f} ({base / lat['rms']:.2f}){flag}")
            lines.append(f'| {plan} {w} | ' + ' | '.join(cells) + ' |')
    goal = []
    for plan in PLANS:
        for (w, _, _) in WINDS:
            nd = res[f'{plan}_{w}_ndi']['lateral_deviation_m']['rms']
            goal.append(nd <= res[f'{plan}_{w}_l1_tuned']['lateral_deviation_m']['rms'] / 3.0
                        and nd <= res[f'{plan}_{w}_npfg_tuned']['lateral_deviation_m']['rms'] / 2.0)
    lines += ['', f'The project\'s goal (NDI RMS ≤ 1/3 of L1\'s and ≤ 1/2 of NPFG\'s, tuned) holds in '
              f'{sum(goal)} of {len(goal)} cases.', '']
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
