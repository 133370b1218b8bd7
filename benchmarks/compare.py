"""`make compare`: the baseline guidance laws against the NDI, same aircraft, plans and winds.

Flies the triangle, the spiral and a plan with a 150° turn (benchmarks/plans/sharp.yaml) at 0, 20
and 40 kt of wind (from 180°) and at 20 kt with light turbulence, with ndi, ndi_i, pd, l1 and npfg
(published defaults) and l1/npfg after one documented tuning pass for this aircraft: a sweep of
the period on the triangle at 20 kt, keeping the value with the smallest RMS |Δy|.
Writes docs/results.md#comparison (appended section) and docs/figures/compare_*.png.

Both stages are campaigns (`autoflight campaign`, docs/campaigns.md) on a local Dask cluster of
`--jobs` worker processes: the tuning pass (`OUT/tuning`: the l1 and npfg periods as controller
variants on the triangle at 20 kt) and the comparison (`OUT/comparison`: the factorial of plans x
controllers x winds, the winds as the spec's `cases:`), whose specs compare.py writes from
benchmarks/compare.yaml and the tuning's result (`OUT/tuning.yaml`, `OUT/comparison.yaml`). The
section is rendered from the campaigns' rows (results.parquet), the figures from their kept
timeseries (every flight's).

`--nodes single` (default) flies every case through the node graph (`mode: graph`, each flight on
a ROS domain of its own); `--nodes none` runs the same per-step code headless (bit-identical
results, tests/test_headless.py) in a fraction of the time. `--plan [NAME=]PATH` and
`--wind KT[@FROM_DEG][:TURBULENCE]` (repeatable) replace the plans and winds (the section then
goes to OUT/comparison.md); `--tuned-periods L1_S,NPFG_S` skips the tuning pass. `--resume` goes
on with the campaigns in OUT (only the missing rows; refused when the code changed, unless
`--resume-any-src`); without it, an earlier compare's campaigns in OUT are replaced.
"""
import argparse
import json
import math
import os
import shutil
import sys
import time

import yaml

from sections import replace_section      # (benchmarks/, beside this script)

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


#: the campaign mode of --nodes
MODE = {'single': 'graph', 'processes': 'graph_processes', 'none': 'headless'}
#: the controllers of the comparison besides the tuned ones (benchmarks/compare.yaml)
SPEC_FILE = os.path.join(ROOT, 'benchmarks', 'compare.yaml')


def _winds_cases(winds, seed):
    return [{'wind_speed_kt': kt, 'wind_from_deg': frm, 'turbulence': turb}
            for (_, kt, turb, frm) in winds], {'turbulence_seed': {'fixed': seed}}


def _base():
    with open(SPEC_FILE) as f:
        return yaml.safe_load(f)


def tuning_spec(nodes, seed):
    """The tuning pass as a campaign spec: each period of the sweep a variant ``tune_<law>_<p>``
    (the published default too, with its own value), on the triangle at 20 kt from 180°."""
    base = _base()
    ctrls = []
    for law, (p0, periods) in (('l1', (L1_DEFAULT_PERIOD_S, L1_PERIODS)),
                               ('npfg', (NPFG_DEFAULT_PERIOD_S, NPFG_PERIODS))):
        for p in periods:
            ctrls.append({'name': f'tune_{law}_{p:g}', 'controller': law,
                          'params': {'traj_ctrl_node': {law: {'period_s': float(p)}}}})
    cases, disp = _winds_cases([('20kt', 20.0, 'none', 180.0)], seed)
    return {'name': 'compare_tuning', 'plans': [{'name': 'triangle', 'file': PLANS['triangle']}],
            'controllers': ctrls, 'samples': 1, 'seed': base.get('seed', 1), 'cases': cases,
            'dispersions': disp, 'keep': len(ctrls), 'mode': MODE[nodes],
            'log_rate_hz': base.get('log_rate_hz', 20.0)}


def comparison_spec(plans, winds, seed, nodes, best):
    """The comparison as a campaign spec: benchmarks/compare.yaml's controllers and the tuned l1
    and npfg (``best``: {law: period}) over ``plans`` x ``winds`` (the cases)."""
    base = _base()
    ctrls = list(base['controllers'])
    for law in ('l1', 'npfg'):
        ctrls.append({'name': f'{law}_tuned', 'controller': law,
                      'params': {'traj_ctrl_node': {law: {'period_s': float(best[law])}}}})
    cases, disp = _winds_cases(winds, seed)
    n = len(plans) * len(ctrls) * len(winds)
    return {'name': 'compare', 'plans': [{'name': k, 'file': v} for k, v in plans.items()],
            'controllers': ctrls, 'samples': 1, 'seed': base.get('seed', 1), 'cases': cases,
            'dispersions': disp, 'keep': n, 'mode': MODE[nodes],
            'log_rate_hz': base.get('log_rate_hz', 20.0)}


def names_of(ctrls):
    return [c if isinstance(c, str) else c['name'] for c in ctrls]


class Stage:
    """One campaign of the compare under OUT/<name>: flown (or gone on with, ``resume``) on a
    local cluster of ``jobs`` workers; ``rows()``: {key: result} of its finished rows, the key
    ``<plan>_<wind label>_<controller>`` (the tuning's ``tune_<law>_<p>``)."""

    def __init__(self, out_root, name, spec):
        self.dir = os.path.join(out_root, name)
        self.spec_path = os.path.join(out_root, f'{name}.yaml')
        self.name, self.spec = name, spec
        self.done_before = 0

    def check(self):
        """Every problem of the spec (as `autoflight campaign` names them) before anything is
        written: exit 2."""
        from autoflight_bringup.campaign.spec import SpecError, spec_from_dict
        try:
            spec_from_dict(self.spec, source=self.spec_path)
        except SpecError as e:
            for p in e.problems:
                print(f'compare: error: {self.name}: {p}', file=sys.stderr)
            raise SystemExit(2) from None

    def fly(self, jobs, resume):
        from autoflight_bringup import cli
        from autoflight_bringup.campaign.run import finished_rows
        self.check()
        os.makedirs(os.path.dirname(self.spec_path), exist_ok=True)
        with open(self.spec_path, 'w') as f:
            yaml.safe_dump(self.spec, f, sort_keys=False)
        held = os.path.isfile(os.path.join(self.dir, 'campaign.json'))
        argv = ['campaign', self.spec_path, '--out', self.dir, '--workers', str(jobs)]
        if resume and held:
            self.done_before = len(finished_rows(self.dir))
            argv += ['--resume'] + (['--resume-any-src'] if resume == 'any' else [])
        elif held:
            print(f'compare: replacing the earlier {self.name} campaign in {self.dir} '
                  '(--resume goes on with it)', flush=True)
            shutil.rmtree(self.dir)
        elif os.path.exists(self.dir) and os.listdir(self.dir):
            raise SystemExit(f'compare: error: {self.dir} exists and holds no campaign: '
                             'another --out')
        rc = cli.main(argv)
        if rc != 0:
            raise SystemExit(rc)

    def rows(self, key):
        """{key(row): (row, timeseries path or None)} of the finished rows."""
        from autoflight_bringup.campaign.run import TIMESERIES, finished_rows
        out = {}
        for i, r in sorted(finished_rows(self.dir).items()):
            ts = os.path.join(self.dir, TIMESERIES, f'row-{i:07d}.csv')
            out[key(r)] = (r, ts if os.path.isfile(ts) else None)
        return out


def result_of(row):
    """compare's result of a campaign row (the fields of metrics.json the section uses)."""
    nested = {}
    for k, v in row.items():
        head, _, last = k.partition('.')
        if last and head in ('lateral_deviation_m', 'vertical_deviation_m', 'envelope'):
            nested.setdefault(head, {})[last] = v
    sim, wall = row.get('sim_time_s') or 0.0, row.get('wall_time_s') or math.nan
    return dict(nested, completed=bool(row['completed']), failure=row.get('failure') or None,
                sim_time_s=sim, wall_time_s=wall,
                realtime_factor=sim / wall if wall and wall > 0 else math.nan,
                src_version=row.get('src_version'))


def case_key(row):
    return f"{row['plan']}_{wind_label(row['wind_speed_kt'], row['turbulence'], row['wind_from_deg'])}_{row['controller']}"


def tuning_key(row):
    return row['controller']


def src_trees(results):
    """{source version or None: number of the flights}."""
    out = {}
    for r in results:
        out[r.get('src_version')] = out.get(r.get('src_version'), 0) + 1
    return out


def _trees_text(trees):
    if not trees or len(trees) < 2:
        return ''
    parts = [f'{n} with {t}' if t else f'{n} unrecorded'
             for t, n in sorted(trees.items(), key=lambda kv: -kv[1])]
    return ('The flights come from more than one version of the code (`--resume-any-src`; '
            'the source version per flight: ' + ', '.join(parts) + '); the cross-check below '
            'compares each with the same flight headless. ')


FIELDS = (('lateral_deviation_m', 'max_abs'), ('lateral_deviation_m', 'rms'),
          ('vertical_deviation_m', 'max_abs'), ('vertical_deviation_m', 'rms'))


def cross_check(own, ref):
    """Every flight of ``own`` ({key: result}) against the same key flown headless (``ref``):
    (number compared, [(key, field, value, headless value)] that differ)."""
    n, diffs = 0, []
    for key, r in sorted(own.items()):
        h = ref.get(key)
        if h is None:
            continue
        n += 1
        for a, b in FIELDS:
            if r[a][b] != h[a][b] or r['completed'] != h['completed']:
                diffs.append((key, f'{a}.{b}', r[a][b], h[a][b]))
    return n, diffs


def _load_ref(ref_dir):
    """{key: result} of a headless compare's campaigns (--headless-ref)."""
    out = {}
    for name, key in (('tuning', tuning_key), ('comparison', case_key)):
        st = Stage(ref_dir, name, None)
        out.update({k: result_of(r) for k, (r, _) in st.rows(key).items()})
    return out


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument('--nodes', default='single', choices=['single', 'processes', 'none'])
    ap.add_argument('--jobs', type=int, default=2, help='Dask worker processes (default 2)')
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
                    help='go on with the campaigns in --out (only their missing rows: an '
                         'interrupted `make compare` goes on where it stopped)')
    ap.add_argument('--resume-any-src', action='store_true',
                    help='as --resume, also when the code changed since (the section lists the '
                         'source versions its flights were flown with; use --headless-ref to '
                         'check each flight)')
    ap.add_argument('--headless-ref', metavar='DIR',
                    help='the --out of a `--nodes none` compare: every flight is checked against '
                         'the same flight flown headless (the section says which agree)')
    ap.add_argument('--partial', action='store_true',
                    help='fly nothing: write the section from the finished rows in --out; cases '
                         'not flown yet are taken from --headless-ref and marked')
    args = ap.parse_args(argv)
    if args.partial and not args.headless_ref:
        ap.error('--partial needs --headless-ref (where the cases not flown yet come from)')
    if args.headless_ref and not os.path.isdir(args.headless_ref):
        ap.error(f'--headless-ref {args.headless_ref}: no such directory')
    if args.seed < 0:
        ap.error(f'--seed must be non-negative, got {args.seed}')
    if not 1 <= args.jobs <= 64:
        ap.error(f'--jobs must be 1..64, got {args.jobs}')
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
    except ValueError as e:
        ap.error(str(e))
    custom = bool(args.plan or args.wind)
    doc = args.doc or (os.path.join(args.out, 'comparison.md') if custom else
                       os.path.join(ROOT, 'docs', 'results.md'))
    ref = _load_ref(args.headless_ref) if args.headless_ref else {}
    resume = 'any' if args.resume_any_src else args.resume
    t0 = time.monotonic()
    own, marked, reused, series = {}, set(), 0, {}

    def stage(name, spec, key):
        nonlocal reused
        st = Stage(args.out, name, spec)
        if not args.partial:
            st.fly(args.jobs, resume)
            reused += st.done_before
        got = st.rows(key)
        for k, (r, ts) in got.items():
            own[k] = result_of(r)
            if ts:
                series[k] = ts
        return {k: v[0] for k, v in got.items()}

    def result(k):
        if k in own:
            return own[k]
        if k in ref:
            marked.add(k)
            return ref[k]
        raise SystemExit(f'compare: error: {k} has neither a finished row in {args.out} nor one '
                         'in the headless reference')

    # every plan in every wind, before anything flies (the tuned periods do not change that)
    Stage(args.out, 'comparison', comparison_spec(
        plans, winds, args.seed, args.nodes,
        {'l1': L1_DEFAULT_PERIOD_S, 'npfg': NPFG_DEFAULT_PERIOD_S})).check()
    # 1. the tuning pass (triangle, 20 kt): the smallest RMS |Δy| of each law's sweep
    if periods:
        tune, best = {}, {'l1': periods[0], 'npfg': periods[1]}
    else:
        ts = tuning_spec(args.nodes, args.seed)
        stage('tuning', ts, tuning_key)
        tune = {n: result(n) for n in names_of(ts['controllers'])}
        best = {}
        for law, periods_s in (('l1', L1_PERIODS), ('npfg', NPFG_PERIODS)):
            ok = [(tune[f'tune_{law}_{p:g}']['lateral_deviation_m']['rms'], p) for p in periods_s
                  if tune[f'tune_{law}_{p:g}']['completed']]
            if not ok:
                raise SystemExit(f'compare: error: no {law} flight of the tuning pass completed')
            best[law] = min(ok)[1]
    # 2. every case
    cs = comparison_spec(plans, winds, args.seed, args.nodes, best)
    stage('comparison', cs, case_key)
    names = names_of(cs['controllers'])
    keys = [f'{plan}_{w[0]}_{n}' for plan in plans for w in winds for n in names]
    res = {k: result(k) for k in keys}
    wall = time.monotonic() - t0
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, 'compare.json'), 'w') as f:
        json.dump({'tuning': tune, 'best': best, 'runs': res, 'timeseries': series},
                  f, indent=1, default=float)
    os.makedirs(os.path.dirname(os.path.abspath(doc)), exist_ok=True)
    figs = plot_overlays(series, os.path.join(os.path.dirname(os.path.abspath(doc)), 'figures'),
                         names, plans, winds)
    flights = list(own.values())
    check = cross_check(own, ref) if ref and not args.partial else None
    ctrls = [(n, None, None) for n in names]
    write_doc(doc, res, tune, best, ctrls, args.nodes, wall, figs,
              flights=flights, reused=reused, marked=marked, check=check,
              total=len(keys) + len(tune), trees=src_trees(flights), plans=plans, winds=winds,
              seed=args.seed, tuned_given=bool(periods), options=_options_text(args))
    print(f'wrote {doc}#comparison ({len(flights) - reused} flights flown, {reused} reused)')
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


def plot_overlays(series, figdir, names, plans=None, winds=None):
    """One figure per plan and wind: the flown paths over each other and Δy(t) of every
    controller (``series``: {key: the flight's timeseries csv}); returns {(plan, wind): file}."""
    from autoflight_bringup import outputs
    plt = outputs.pyplot()
    os.makedirs(figdir, exist_ok=True)
    figs = {}
    for plan in plans or PLANS:
        for (w, *_rest) in winds or WINDS:
            fig, ax = plt.subplots(1, 2, figsize=(14, 5.5), gridspec_kw={'width_ratios': [1, 1.6]})
            ymax = 1.0
            for i, n in enumerate(names):
                f = series.get(f'{plan}_{w}_{n}')
                if not f or not os.path.exists(f):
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
    text = (f'Generated by `make compare` (`benchmarks/compare.py --nodes {nodes}{options}`, two '
            'campaigns on Dask: benchmarks/compare.yaml, docs/campaigns.md): '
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
    worst = '; '.join(f"{d[0]} {d[1]} {d[2]:.9g} vs {d[3]:.9g}" for d in diffs[:6])
    k = len({d[0] for d in diffs})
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
    lines = [_how_flown(nodes, wall, flights, reused, total or len(flights), options) +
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
    replace_section(path, '## Comparison', lines, title='# Controller comparison')


if __name__ == '__main__':
    sys.exit(main())
