"""``autoflight campaign``: run a campaign spec on Dask, resume it, replay one of its rows.

Exit codes: 0 done (failed flights are rows of the table), 2 bad input (every problem of a spec
at once, one line each, before anything flies; an existing results folder is left untouched),
130 interrupted (every finished row is kept: ``--resume`` goes on).
"""
import json
import math
import os
import shutil
import sys
import time

from . import report
from .spec import SpecError, load_spec

CAMPAIGN_FILE = 'campaign.json'


def _err(msg):
    print(f'autoflight: error: {msg}', file=sys.stderr)
    return 2


def add_parser(sub):
    c = sub.add_parser('campaign', help='a Monte Carlo campaign on Dask: fly the rows of a spec '
                                        'headless, resume it, or replay one of its rows')
    c.add_argument('spec', help='campaign spec YAML (with --replay: the results folder of a campaign)')
    c.add_argument('--out', required=True, help='results folder (with --replay: of the replayed flight)')
    c.add_argument('--workers', type=int, default=None,
                   help='local worker processes (default: one per core), one thread each')
    c.add_argument('--scheduler', default=None, metavar='ADDR',
                   help='a running Dask scheduler (tcp://HOST:PORT) instead of a local cluster')
    c.add_argument('--resume', action='store_true',
                   help='fly only the rows missing from --out (the same spec and source version)')
    c.add_argument('--resume-any-src', action='store_true',
                   help='with --resume: go on even if the source version changed')
    c.add_argument('--replay', type=int, default=None, metavar='K',
                   help='re-fly row K of the campaign folder SPEC through the node graph, with a '
                        'bag, and print its metrics next to the row\'s')
    c.add_argument('--nodes', default='processes',
                   help='with --replay: processes | single | none (default processes)')
    c.add_argument('--quiet', action='store_true', help='no progress on stderr')
    return c


def main(args):
    if args.replay is not None:
        return replay(args)
    return run(args)


def _campaign_info(spec, src, git):
    return {'name': spec.name, 'digest': spec.digest(), 'spec': spec.canonical(),
            'spec_file': spec.source, 'seed': spec.seed, 'sampling': spec.sampling,
            'max_sim_s': spec.max_sim_s, 'log_rate_hz': spec.log_rate_hz, 'keep': spec.keep,
            'worst_by': spec.worst_by, 'rows': spec.n_rows, 'cells': len(spec.cells),
            'samples': spec.samples, 'src_version': src, 'git': git,
            'variants': spec.variants, 'mode': spec.mode, 'airborne': spec.airborne,
            'adapt': spec.adapt,
            'plans': {n: f'plans/{n}.yaml' for n in spec.plans}}


def run(args):
    from .run import (DASK_FAILURE, finished_rows, git_describe, run_rows, source_version,
                      start_client)
    try:
        spec = load_spec(args.spec)
    except SpecError as e:
        for p in e.problems:
            print(f'autoflight: error: {args.spec}: {p}', file=sys.stderr)
        return 2
    if args.workers is not None and args.workers < 1:
        return _err(f'--workers must be at least 1, got {args.workers}')
    if args.workers is not None and args.scheduler:
        return _err('--workers starts a local cluster; --scheduler uses the workers of a running '
                    'one: give one of them')
    if args.resume_any_src and not args.resume:
        return _err('--resume-any-src goes with --resume')
    out = args.out
    info_path = os.path.join(out, CAMPAIGN_FILE)
    src = source_version()
    if args.resume:
        try:
            with open(info_path) as f:
                old = json.load(f)
        except FileNotFoundError:
            return _err(f'--resume: {out} holds no campaign ({CAMPAIGN_FILE} missing)')
        except (OSError, ValueError) as e:
            return _err(f'--resume: {info_path} cannot be read ({e})')
        if old.get('digest') != spec.digest():
            return _err(f'--resume: the spec changed since {out} was started (digest '
                        f'{old.get("digest")} there, {spec.digest()} now): the same spec, or '
                        'another --out')
        if old.get('src_version') != src and not args.resume_any_src:
            return _err(f'--resume: the source version changed since {out} was started '
                        f'({old.get("src_version")} there, {src} now): --resume-any-src to go '
                        'on with mixed versions, or another --out')
        info = old
    else:
        if os.path.exists(out) and (not os.path.isdir(out) or os.listdir(out)):
            what = ('holds a campaign: --resume to go on with it, or another --out'
                    if os.path.isfile(info_path) else 'exists and is not an empty folder: another --out')
            return _err(f'--out {out} {what}')
        info = _campaign_info(spec, src, git_describe())
    if args.scheduler is None:
        try:
            import distributed  # noqa: F401
        except ImportError:
            return _err('autoflight campaign needs dask and distributed (pip install -r requirements.txt)')
    rows = spec.rows()
    # a row the cluster lost (not the flight: 'dask: KilledWorker ...') is flown again
    done_before = {k: r for k, r in finished_rows(out).items()
                   if not str(r.get('failure') or '').startswith(DASK_FAILURE)} if args.resume else {}
    todo = [r for r in rows if r['index'] not in done_before]
    def prepare():                              # once the workers are there
        if not args.resume:
            os.makedirs(os.path.join(out, 'plans'), exist_ok=True)
            for n, text in spec.plan_texts.items():
                with open(os.path.join(out, 'plans', f'{n}.yaml'), 'w') as f:
                    f.write(text)
            if spec.source:
                shutil.copyfile(spec.source, os.path.join(out, 'spec.yaml'))
            _write_info(info_path, info)
        elif info.get('src_version') != src:
            info.setdefault('resumed_with_src', []).append(src)
            _write_info(info_path, info)
    t0 = time.monotonic()
    interrupted, flown = False, 0
    if todo:
        client = cluster = None
        try:
            client, cluster, dash = start_client(args.workers, args.scheduler)
            other = {w: v for w, v in client.run(source_version).items() if v != src}
            if other:                           # a worker machine built from other code
                w, v = sorted(other.items())[0]
                print(f'autoflight: error: --scheduler: {len(other)} worker(s) run another source '
                      f'version than this client ({w}: {v}, here {src}): build the same '
                      'code on every machine', file=sys.stderr)
                return 2
            prepare()
            nw = len(client.scheduler_info().get('workers', {}))
            where = f'scheduler {args.scheduler}' if args.scheduler else 'a local cluster'
            print(f'campaign {spec.name}: {spec.n_rows} rows ({len(spec.cells)} cells x '
                  f'{spec.samples} samples), {len(done_before)} done, flying {len(todo)} on {nw} '
                  f'worker{"s" if nw != 1 else ""} of {where}'
                  + (f'; dashboard {dash}' if dash else '; no dashboard (pip install bokeh for it)'),
                  flush=True)
            from .run import CampaignProgress
            progress = CampaignProgress(spec.n_rows, already=len(done_before), dashboard=dash,
                                        quiet=args.quiet)
            flown, _ = run_rows(spec, todo, out, client, progress=progress)
        except KeyboardInterrupt:
            interrupted = True
        except ValueError as e:                 # the scheduler cannot be reached
            print(f'autoflight: error: {e}', file=sys.stderr)
            return 2
        finally:
            try:
                _close(client, cluster)
            except KeyboardInterrupt:
                interrupted = True
        if not os.path.isfile(info_path):       # interrupted before the workers were there
            print('autoflight: interrupted before anything flew', file=sys.stderr)
            return 130
    else:
        prepare()
        print(f'campaign {spec.name}: all {spec.n_rows} rows done; writing the results')
    rows_done = finished_rows(out)
    t = report.write_results(out, list(rows_done.values()), spec.seed) if rows_done else None
    report.write_summary(out, t, info, spec.n_rows, spec.keep, spec.worst_by)
    if interrupted:
        print(f'autoflight: interrupted: {len(rows_done)} of {spec.n_rows} rows kept in {out} '
              f'(autoflight campaign {args.spec} --out {out} --resume flies the rest)', file=sys.stderr)
        return 130
    n_failed = sum(bool(v) for v in t['failed']) if t else 0
    wall = time.monotonic() - t0
    print(f'campaign {spec.name}: {len(rows_done)} of {spec.n_rows} rows ({flown} flown in '
          f'{wall:.0f} s, {n_failed} failed); results in {out}/results.parquet, results.csv, '
          'summary.md')
    return 0


def _write_info(path, info):
    from .run import write_json_atomic
    write_json_atomic(path, info)


def _close(client, cluster):
    for what in (client, cluster):
        if what is None:
            continue
        try:
            what.close(timeout=20)
        except Exception:
            pass


#: the metrics the replay prints next to the row's
REPLAY_SHOWN = ('completed', 'failure', 'sim_time_s', 'lateral_deviation_m.max_abs',
                'lateral_deviation_m.rms', 'vertical_deviation_m.max_abs', 'vertical_deviation_m.rms',
                'envelope.max_bank_deg', 'envelope.min_airspeed_kt', 'envelope.max_airspeed_kt')


def replay(args):
    """Re-fly row K of a campaign folder (``nodes`` processes by default, with a bag)."""
    from ..fly_experiment import run_fly
    from .run import fly_kwargs, part_path, result_row, source_version
    d = args.spec
    try:
        with open(os.path.join(d, CAMPAIGN_FILE)) as f:
            info = json.load(f)
    except FileNotFoundError:
        return _err(f'--replay: {d} is not a campaign folder ({CAMPAIGN_FILE} missing)')
    except (OSError, ValueError) as e:
        return _err(f'--replay: {d}/{CAMPAIGN_FILE} cannot be read ({e})')
    k = args.replay
    if not 0 <= k < int(info.get('rows', 0)):
        return _err(f'--replay: row {k} is not a row of {d} (0..{int(info.get("rows", 0)) - 1})')
    try:
        with open(part_path(d, k)) as f:
            row = json.load(f)
    except FileNotFoundError:
        return _err(f'--replay: row {k} of {d} has not been flown yet (--resume flies it)')
    if args.nodes not in ('processes', 'single', 'none'):
        return _err(f'--nodes must be one of processes, single, none, got {args.nodes!r}')
    if os.path.exists(args.out) and os.listdir(args.out):
        return _err(f'--out {args.out} exists and is not an empty folder: another --out')
    plan = os.path.join(d, info['plans'][row['plan']])
    kw = fly_kwargs(row, info)
    res = run_fly(plan, args.out, nodes=args.nodes, record=args.nodes != 'none', **kw)
    again = result_row(row, res, None, source_version(), info['max_sim_s'])
    print(f'row {k} of {d}: {row["plan"]}, {row["controller"]}, {row["plant"]}, wind '
          f'{row["wind_speed_kt"]:.1f} kt from {row["wind_from_deg"]:.0f} deg, turbulence '
          f'{row["turbulence"]} (seed {row["turbulence_seed"]}); replayed with --nodes {args.nodes} '
          f'into {args.out}')
    print(f'{"metric":34s} {"campaign row":>20s} {"replay":>20s}')
    for m in REPLAY_SHOWN:
        print(f'{m:34s} {_show(row.get(m)):>20s} {_show(again.get(m)):>20s}')
    metrics = sorted(set(row) | set(again))
    skip = {'wall_time_s', 'src_version'}
    diff = [m for m in metrics if m not in skip and not _same(row.get(m), again.get(m))]
    if diff:
        print(f'differ: {", ".join(diff)}' + (f' (row flown with {row.get("src_version")}, '
                                              f'replayed with {again["src_version"]})'
                                              if row.get('src_version') != again['src_version'] else ''))
    else:
        print(f'all {len(metrics) - len(skip & set(metrics))} columns of the row are the same in the replay')
    return 0


def _show(v):
    if isinstance(v, float):
        return 'nan' if math.isnan(v) else f'{v:.6g}'
    return str(v)


def _same(a, b):
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return float(a) == float(b)
    return a == b
