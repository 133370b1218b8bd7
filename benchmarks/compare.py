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
L1_PERIODS = (10.0, 12.0, 14.0, 17.0, 20.0)
NPFG_PERIODS = (6.0, 8.0, 10.0, 12.0, 15.0)


def fly(job):
    key, plan, controller, wind, turb, lat_cfg, nodes, out_root, domain = job
    os.environ['ROS_DOMAIN_ID'] = str(domain)
    from autoflight_bringup.fly_experiment import run_fly
    extra = {'traj_ctrl_node': {controller: dict(lat_cfg, bank_max_deg=35.0)}} if lat_cfg else None
    res = run_fly(PLANS[plan], os.path.join(out_root, key), controller=controller, wind_kt=wind,
                  wind_from_deg=180.0, turbulence=turb, seed=1, nodes=nodes, record=False,
                  extra_overrides=extra)
    return key, {k: res.get(k) for k in ('completed', 'failure', 'lateral_deviation_m',
                                         'vertical_deviation_m', 'envelope', 'realtime_factor')}


def run(jobs, n):
    out = {}
    with cf.ProcessPoolExecutor(max_workers=n) as ex:
        for key, r in ex.map(fly, jobs):
            out[key] = r
            print(f"{key:40s} completed={r['completed']} max|dy| {r['lateral_deviation_m']['max_abs']:.2f} "
                  f"RMS {r['lateral_deviation_m']['rms']:.2f}", flush=True)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument('--nodes', default='single', choices=['single', 'processes', 'none'])
    ap.add_argument('--jobs', type=int, default=2)
    ap.add_argument('--out', default=os.path.join(ROOT, 'out', 'compare'))
    ap.add_argument('--doc', default=os.path.join(ROOT, 'docs', 'results.md'))
    args = ap.parse_args(argv)
    t0 = time.monotonic()
    dom = iter(range(200, 10_000))
    # 1. the tuning pass (triangle, 20 kt)
    tune_jobs = [(f'tune_l1_{p:g}', 'triangle', 'l1', 20.0, 'none', {'period_s': p}, args.nodes, args.out, next(dom))
                 for p in L1_PERIODS]
    tune_jobs += [(f'tune_npfg_{p:g}', 'triangle', 'npfg', 20.0, 'none', {'period_s': p}, args.nodes, args.out, next(dom))
                  for p in NPFG_PERIODS]
    tune = run(tune_jobs, args.jobs)
    best = {}
    for law, periods in (('l1', L1_PERIODS), ('npfg', NPFG_PERIODS)):
        ok = [(tune[f'tune_{law}_{p:g}']['lateral_deviation_m']['rms'], p) for p in periods
              if tune[f'tune_{law}_{p:g}']['completed']]
        best[law] = min(ok)[1]
    # 2. every case
    ctrls = [('ndi', 'ndi', None), ('ndi_i', 'ndi_i', None), ('pd', 'pd', None), ('l1', 'l1', None),
             ('npfg', 'npfg', None), ('l1_tuned', 'l1', {'period_s': best['l1']}),
             ('npfg_tuned', 'npfg', {'period_s': best['npfg']})]
    jobs = [(f'{plan}_{w}_{name}', plan, ctrl, wkt, turb, cfg, args.nodes, args.out, next(dom))
            for plan in PLANS for (w, wkt, turb) in WINDS for (name, ctrl, cfg) in ctrls]
    res = run(jobs, args.jobs)
    with open(os.path.join(args.out, 'compare.json'), 'w') as f:
        json.dump({'tuning': tune, 'best': best, 'runs': res}, f, indent=1, default=float)
    figs = plot_overlays(args.out, os.path.join(os.path.dirname(args.doc), 'figures'),
                         [c[0] for c in ctrls])
    write_doc(args.doc, res, tune, best, ctrls, args.nodes, time.monotonic() - t0, figs)
    print(f'wrote {args.doc}#comparison')
    return 0


def _read_csv(path):
    import csv
    with open(path, newline='') as f:
        rows = list(csv.DictReader(f))
    return rows


def plot_overlays(out_root, figdir, names):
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
                f = os.path.join(out_root, f'{plan}_{w}_{n}', 'timeseries.csv')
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


def write_doc(path, res, tune, best, ctrls, nodes, wall, figs=None):
    names = [c[0] for c in ctrls]
    lines = ['', '## Comparison', '',
             f'Generated by `make compare` (`benchmarks/compare.py --nodes {nodes}`), {wall / 60:.0f} min. '
             'Wind from 180°; light turbulence with seed 1. Every controller drives the same command '
             'transformation and inner loop; l1 and npfg replace only the lateral law (the vertical '
             'channel is the NDI\'s). Published defaults: L1 period 17 s, damping 0.75; NPFG period 10 s, '
             f'damping 0.7. Tuning pass (triangle, 20 kt, sweep of the period, smallest RMS |Δy|): '
             f'L1 period {best["l1"]:g} s, NPFG period {best["npfg"]:g} s.', '',
             '| tuning run | max \\|Δy\\| [m] | RMS Δy [m] |', '|---|---|---|']
    for k, r in tune.items():
        lines.append(f"| {k} | {r['lateral_deviation_m']['max_abs']:.2f} | {r['lateral_deviation_m']['rms']:.2f} |")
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
