"""Flying a campaign's rows on Dask (``distributed``): headless flights by default.

Each task flies one row headless (``run_fly(..., nodes='none')``; with the spec's ``mode:
graph`` through the node graph, ``nodes='single'``, on a ROS domain of its own) in a worker process, in a
temporary folder of that worker, and returns the row: its inputs, completed / failure reason,
the metrics of metrics.json flattened, the source version of the worker's code, and the
timeseries (gzip) where the campaign may keep it.  The client writes each finished row at once
to ``DIR/parts/row-K.json`` (written whole, then renamed), so an interruption keeps every
finished row and ``--resume`` flies only the missing ones.  A flight that fails is a row with
its reason; the campaign goes on.  Tasks are keyed by the campaign's digest and the row index:
the scheduler reruns the tasks of a lost worker elsewhere (and ``retries`` times a task that
raised), a row is never flown twice into the table.
"""
import functools
import gzip
import hashlib
import heapq
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

from ..progress import clear_line
from .spec import INPUT_COLUMNS

#: the project's packages whose installed sources make the source version
SOURCE_PACKAGES = ('autoflight_common', 'autoflight_bringup', 'plant_sim_node', 'inner_loop_node',
                   'cmd_transform_node', 'autopilot_node', 'traj_gen_node', 'traj_ctrl_node',
                   'system_automation_node', 'gcs_link_node', 'sensors_node', 'navigation_node')
#: keys of run_fly's result that are no metric of the flight (inputs, or of the machine)
NOT_METRICS = {'plan', 'plan_file', 'runways', 'takeoff_landing', 'controller', 'plant', 'aircraft', 'nodes', 'wind',
               'log_rate_hz', 'clock', 'max_sim_s', 'outer_rate_hz',
               'namespace', 'faults', 'events', 'record', 'bag', 'realtime_factor',
               'headless_us_per_step', 'headless_cpu_us_per_step', 'planned', 'mode_history',
               'rejected_requests', 'replans', 'segments', 'completed', 'failure', 'samples',
               'wall_time_s', 'sim_time_s', 'stamps_received', 'fault_events', 'plot_error',
               'samples_missing_topics'}
#: the columns of the machine, not of the flight: they differ between two runs of one spec
MACHINE_COLUMNS = ('wall_time_s',)
PARTS = 'parts'
#: the failure reasons of rows the cluster lost, not the flight (--resume flies them again)
DASK_FAILURE = 'dask: '
TIMESERIES = 'timeseries'


@functools.lru_cache(maxsize=None)
def source_version():
    """'src-<hash>': a hash of the installed sources (.py) of the project's packages and of the
    configuration and plans autoflight_bringup installs; the same code gives the same hash on
    every machine."""
    import importlib.util
    from .. import config
    h = hashlib.sha256()
    for pkg in SOURCE_PACKAGES:
        spec = importlib.util.find_spec(pkg)
        if spec is None or not spec.submodule_search_locations:
            h.update(f'{pkg}: missing\n'.encode())
            continue
        root = list(spec.submodule_search_locations)[0]
        for dirpath, dirs, files in os.walk(root):
            dirs[:] = sorted(d for d in dirs if d != '__pycache__')
            for f in sorted(files):
                if f.endswith('.py'):
                    p = os.path.join(dirpath, f)
                    h.update(f'{pkg}/{os.path.relpath(p, root)}\n'.encode())
                    with open(p, 'rb') as fh:
                        h.update(fh.read())
    share = config.share_dir()
    for sub in ('config', 'plans'):
        for p in sorted((share / sub).glob('*.yaml')):
            h.update(f'{sub}/{p.name}\n'.encode())
            h.update(p.read_bytes())
    return 'src-' + h.hexdigest()[:16]


def git_describe(path=None):
    """``git describe --always --dirty`` of the source checkout (None outside one)."""
    here = path or os.path.dirname(os.path.abspath(__file__))
    try:
        return subprocess.run(['git', 'describe', '--always', '--dirty'], cwd=here,
                              capture_output=True, text=True, check=True,
                              timeout=10).stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def flatten_metrics(res):
    """The metrics of run_fly's result as flat columns: nested mappings joined with '.'
    (``lateral_deviation_m.max_abs``), the segments by kind (``segments.<kind>.lateral_max_abs_m``,
    the largest; ``...lateral_rms_m``, the RMS over that kind's time)."""
    out = {}

    def put(prefix, v):
        if isinstance(v, dict):
            for k, x in v.items():
                put(f'{prefix}.{k}' if prefix else str(k), x)
        elif isinstance(v, bool):
            out[prefix] = v
        elif isinstance(v, (int, float)) or v is None:
            out[prefix] = math.nan if v is None else float(v)
    for k, v in res.items():
        if k not in NOT_METRICS:
            put(k, v)
    # a flight with takeoffs and landings (metrics.json lists): the first takeoff, the last
    # landing attempt (the one that touched down, if any) and the number of go-arounds
    tos, lds = res.get('takeoffs') or [], res.get('landings') or []
    if tos:
        put('takeoff', tos[0])
    if lds:
        put('landing', lds[-1])
        out['landing.go_arounds'] = float(sum(1 for x in lds if x.get('go_around')))
    kinds = {}
    for s in res.get('segments') or []:
        kinds.setdefault(s['kind'], []).append(s)
    for kind, segs in sorted(kinds.items()):
        dur = [max(s['t_end_s'] - s['t_start_s'], 0.0) for s in segs]
        for axis in ('lateral', 'vertical'):
            mx = [s[f'{axis}_max_abs_m'] for s in segs if s[f'{axis}_max_abs_m'] is not None
                  and math.isfinite(s[f'{axis}_max_abs_m'])]
            out[f'segments.{kind}.{axis}_max_abs_m'] = max(mx) if mx else math.nan
            num = sum(d * s[f'{axis}_rms_m'] ** 2 for d, s in zip(dur, segs)
                      if s[f'{axis}_rms_m'] is not None and math.isfinite(s[f'{axis}_rms_m']))
            tot = sum(dur)
            out[f'segments.{kind}.{axis}_rms_m'] = math.sqrt(num / tot) if tot > 0 else math.nan
        out[f'segments.{kind}.count'] = float(len(segs))
    return out


def fly_kwargs(row, spec_info):
    """run_fly's arguments of a row (without plan and folder); ``spec_info``: the campaign's
    info (campaign.json: max_sim_s, log_rate_hz, the controller variants)."""
    plant = row['plant']
    aircraft = plant.split(':', 1)[1] if plant.startswith('jsbsim:') else plant
    v = (spec_info.get('variants') or {}).get(row['controller'])
    law, params = (row['controller'], None) if v is None else (v['controller'], v['params'] or None)
    flags = {k: True for k in ('airborne', 'adapt') if spec_info.get(k)}
    return dict(controller=law, extra_overrides=params, wind_kt=row['wind_speed_kt'], **flags,
                wind_from_deg=row['wind_from_deg'], turbulence=row['turbulence'],
                seed=int(row['turbulence_seed']), max_sim_s=spec_info['max_sim_s'],
                aircraft=aircraft, log_rate_hz=spec_info['log_rate_hz'],
                airspeed_kt=row['airspeed_kt'], mass_kg=row['mass_kg'],
                sensors=row.get('sensors') or 'ideal', sensor_seed=int(row.get('sensor_seed') or 0))


def result_row(row, res, error, src, max_sim_s):
    """The row of the table from a flight's result (``res``, or None and ``error``)."""
    out = {k: row[k] for k in INPUT_COLUMNS}
    out['src_version'] = src
    if res is None:
        out.update(completed=False, failed=True, failure=error, sim_time_s=math.nan)
        return out
    failure = res.get('failure')
    if failure is None and not res.get('completed') and max_sim_s is None:
        failure = 'the plan was not completed within the time limit'
    out.update(completed=bool(res.get('completed')), failed=failure is not None,
               failure=failure or '', sim_time_s=float(res.get('sim_time_s', math.nan)))
    out.update(flatten_metrics(res))
    return out


def fly_task(row, spec_info, plan_text, keep):
    """The Dask task: fly one row headless in a temporary folder of this worker; returns
    {'row': the table row, 'timeseries': gzip of timeseries.csv (with ``keep`` > 0 or a
    failure: the client keeps it if the flight is among the worst)}.
    A failure of the flight (bad input in a core, an exception, a failure in flight) is a row
    with its reason; only a problem of the worker itself raises (Dask retries it)."""
    from ..fly_experiment import run_fly
    wall0 = time.monotonic()
    src = source_version()
    tmp = tempfile.mkdtemp(prefix=f'autoflight-campaign-{row["index"]}-')
    try:
        plan_path = os.path.join(tmp, f'{row["plan"]}.yaml')
        with open(plan_path, 'w') as f:
            f.write(plan_text)
        out_dir = os.path.join(tmp, 'flight')
        res, error = None, None
        try:
            res = run_fly(plan_path, out_dir, nodes=spec_info.get('nodes', 'none'), record=False,
                          plots=False, **fly_kwargs(row, spec_info))
        except Exception as e:          # a core refused the input or failed: the row says so
            error = f'{type(e).__name__}: {str(e).splitlines()[0] if str(e) else ""}'.rstrip(': ')
        r = result_row(row, res, error, src, spec_info['max_sim_s'])
        r['wall_time_s'] = time.monotonic() - wall0
        ts = None
        if (keep or r['failed']) and os.path.isfile(os.path.join(out_dir, 'timeseries.csv')):
            with open(os.path.join(out_dir, 'timeseries.csv'), 'rb') as f:
                ts = gzip.compress(f.read(), compresslevel=5)
        return {'row': r, 'timeseries': ts}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


# ---------------------------------------------------------------------------
# the results folder
# ---------------------------------------------------------------------------

def part_path(out_dir, index):
    return os.path.join(out_dir, PARTS, f'row-{index:07d}.json')


def write_json_atomic(path, obj):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    tmp = path + '.tmp'
    with open(tmp, 'w') as f:
        json.dump(obj, f, sort_keys=True)
        f.write('\n')
    os.replace(tmp, path)


def finished_rows(out_dir):
    """{index: row} of the parts in ``out_dir`` (a part that cannot be read is flown again)."""
    out = {}
    d = os.path.join(out_dir, PARTS)
    if not os.path.isdir(d):
        return out
    for f in sorted(os.listdir(d)):
        if not (f.startswith('row-') and f.endswith('.json')):
            continue
        try:
            with open(os.path.join(d, f)) as fh:
                r = json.load(fh)
            out[int(r['index'])] = r
        except (OSError, ValueError, KeyError, TypeError):
            continue
    return out


class Keeper:
    """The timeseries kept: every failed flight's and the ``n`` worst by ``by`` (ties: the lower
    index is the worse), whatever the order the rows finish in."""

    def __init__(self, out_dir, n, by):
        self.dir = os.path.join(out_dir, TIMESERIES)
        self.n, self.by = n, by
        self.heap = []                   # (score, -index): the smallest is the first to go

    def path(self, index):
        return os.path.join(self.dir, f'row-{index:07d}.csv')

    def _score(self, row):
        v = row.get(self.by, math.nan)
        return v if isinstance(v, float) and math.isfinite(v) else -math.inf

    def wants(self, row):
        if row.get('failed'):
            return True
        if self.n <= 0:
            return False
        return len(self.heap) < self.n or (self._score(row), -row['index']) > self.heap[0]

    def add(self, row, ts_gz):
        """Keep ``row``'s timeseries if it is among the worst so far (or failed); drop the one
        it replaces."""
        keep_it = self.wants(row)
        if not row.get('failed') and self.n > 0 and keep_it:
            if self._push(row) == row['index']:
                return
        if keep_it and ts_gz is not None:
            os.makedirs(self.dir, exist_ok=True)
            tmp = self.path(row['index']) + '.tmp'
            with open(tmp, 'wb') as f:
                f.write(gzip.decompress(ts_gz))
            os.replace(tmp, self.path(row['index']))

    def restore(self, rows):
        """The worst so far from the rows of an interrupted campaign (--resume)."""
        for r in sorted(rows, key=lambda r: r['index']):
            if not r.get('failed') and self.n > 0:
                self._push(r)

    def _push(self, row):
        """Count ``row`` among the worst; the index of the one no longer kept (its timeseries
        removed), or None."""
        heapq.heappush(self.heap, (self._score(row), -row['index']))
        if len(self.heap) <= self.n:
            return None
        _, neg = heapq.heappop(self.heap)
        try:
            os.remove(self.path(-neg))
        except FileNotFoundError:
            pass
        return -neg


# ---------------------------------------------------------------------------
# the client
# ---------------------------------------------------------------------------

class CampaignProgress:
    """done / failed / running, flights per minute, ETA and the dashboard, on stderr: on a
    terminal one line rewritten in place, otherwise one line every 10 s
    (``AUTOFLIGHT_PROGRESS_INTERVAL_S``), as progress.Progress."""

    def __init__(self, total, already=0, dashboard=None, stream=None, quiet=False, clock=time.monotonic):
        from ..progress import TTY_INTERVAL_S, _isatty, default_interval_s
        self.stream = sys.stderr if stream is None else stream
        self.quiet = quiet
        self.tty = _isatty(self.stream)
        self.interval_s = TTY_INTERVAL_S * 4 if self.tty else default_interval_s()
        self.total, self.already = total, already
        self.dashboard = dashboard
        self.clock = clock
        self.t0 = clock()
        self._next = self.t0 + (0.0 if self.tty else self.interval_s)
        self.done = self.failed = self.running = 0
        self._shown = False

    def line(self, now=None):
        now = self.clock() if now is None else now
        mins = max(now - self.t0, 1e-9) / 60.0
        rate = self.done / mins if self.done else 0.0
        left = self.total - self.already - self.done
        eta = f'ETA {_duration(left / rate * 60.0)}' if rate > 0 else 'ETA -'
        parts = [f'{self.already + self.done}/{self.total} done', f'{self.failed} failed',
                 f'{self.running} running', f'{rate:.1f} flights/min', eta]
        if self.dashboard:
            parts.append(f'dashboard {self.dashboard}')
        return 'campaign: ' + ', '.join(parts)

    def update(self, done, failed, running, force=False):
        self.done, self.failed, self.running = done, failed, running
        if self.quiet:
            return
        now = self.clock()
        if not force and now < self._next:
            return
        self._next = now + self.interval_s
        try:
            if self.tty:
                self.stream.write('\r' + self.line(now) + '\x1b[K')
                self._shown = True
            else:
                self.stream.write(self.line(now) + '\n')
            self.stream.flush()
        except (OSError, ValueError):
            self.quiet = True

    def close(self):
        if self._shown and not self.quiet:
            clear_line(self.stream)
        self._shown = False


def _duration(s):
    if not math.isfinite(s):
        return '-'
    s = int(round(s))
    return f'{s // 3600}h{(s % 3600) // 60:02d}m' if s >= 3600 else f'{s // 60}m{s % 60:02d}s'


def start_client(workers=None, scheduler=None):
    """(client, cluster or None, dashboard link or None): a LocalCluster of processes (one per
    core, or ``workers``), one thread each, or the scheduler at ``scheduler``."""
    import logging
    from distributed import Client, LocalCluster
    logging.getLogger('distributed').setLevel(logging.ERROR)
    if scheduler:
        try:
            client = Client(scheduler, timeout=15)
        except (OSError, TimeoutError) as e:
            raise ValueError(f'--scheduler {scheduler}: cannot connect ({e})') from None
        cluster = None
    else:
        n = workers or os.cpu_count() or 1
        # the worker processes ignore SIGINT (inherited: Python then installs no handler of its
        # own): Ctrl-C on a terminal interrupts the campaign, which closes them, instead of
        # each of them dying with a traceback
        main = threading.current_thread() is threading.main_thread()
        old = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
        try:
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                   dashboard_address=':0', scheduler_port=0,
                                   silence_logs=logging.ERROR)
        finally:
            if main:
                signal.signal(signal.SIGINT, old)
        client = Client(cluster)
    services = client.scheduler_info().get('services', {})
    dash = client.dashboard_link if 'dashboard' in services else None
    return client, cluster, dash


def run_rows(spec, rows, out_dir, client, progress=None, on_row=None):
    """Fly ``rows`` on ``client``; each finished row written to DIR/parts at once.
    Returns (number finished, number failed)."""
    from distributed import as_completed
    info = {'max_sim_s': spec.max_sim_s, 'log_rate_hz': spec.log_rate_hz,
            'variants': spec.variants, 'nodes': spec.nodes, 'airborne': spec.airborne,
            'adapt': spec.adapt}
    keeper = Keeper(out_dir, spec.keep, spec.worst_by)
    keeper.restore(finished_rows(out_dir).values())
    digest = spec.digest()
    by_index = {r['index']: r for r in rows}
    futs = []
    for r in rows:
        futs.append(client.submit(fly_task, r, info, spec.plan_texts[r['plan']], spec.keep,
                                  key=f'autoflight-flight-{digest}-{r["index"]}', pure=False,
                                  retries=spec.retries))
    mine = {f.key for f in futs}
    done = failed = 0
    ac = as_completed(futs)
    last_poll = 0.0
    # Ctrl-C (SIGINT) sets a flag the loop checks: a KeyboardInterrupt raised wherever the
    # signal lands (inside distributed's calls it can be swallowed) would not always stop it
    interrupted = threading.Event()
    main = threading.current_thread() is threading.main_thread()
    old = signal.signal(signal.SIGINT, lambda *_: interrupted.set()) if main else None
    try:
        while not ac.is_empty():
            if interrupted.is_set():
                raise KeyboardInterrupt
            batch = ac.next_batch(block=False)
            for fut in batch:
                exc = None
                if fut.status != 'finished':
                    # a result lost with the worker that held it (killed after the flight, before
                    # the client took it) is computed again: exception() waits for that
                    try:
                        exc = fut.exception()
                    except Exception as e:  # e.g. cancelled
                        exc = e
                if exc is None and fut.status == 'finished':
                    out = fut.result()
                    row, ts = out['row'], out['timeseries']
                else:                       # lost more often than allowed (KilledWorker), ...
                    idx = int(fut.key.rsplit('-', 1)[1])
                    row = result_row(by_index[idx], None, f'{DASK_FAILURE}{type(exc).__name__}: {exc}',
                                     None, spec.max_sim_s)
                    row['wall_time_s'] = math.nan
                    ts = None
                write_json_atomic(part_path(out_dir, row['index']), row)
                keeper.add(row, ts)
                done += 1
                failed += bool(row['failed'])
                if on_row is not None:
                    on_row(row)
                fut.release()
            now = time.monotonic()
            if progress is not None and (batch or now - last_poll > 1.0):
                last_poll = now
                progress.update(done, failed, _running(client, mine), force=bool(batch) and progress.tty)
            if not batch:
                time.sleep(0.1)
    finally:
        if main:
            signal.signal(signal.SIGINT, old)
        if progress is not None:
            progress.close()
    return done, failed


def _running(client, keys):
    """The campaign's flights running now: its tasks the scheduler has given the workers, at
    most as many per worker as it has threads (the others wait there)."""
    try:
        proc = client.processing()
        threads = {w: v.get('nthreads', 1) for w, v in client.scheduler_info()['workers'].items()}
    except Exception:
        return 0
    return sum(min(sum(1 for k in ks if k in keys), threads.get(w, 1)) for w, ks in proc.items())

