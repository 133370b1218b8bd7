"""`make bench`: speed of the plant and of the graph (not a test: prints measured numbers).

Printed in one run, on this machine, side by side:

- the plant core alone (calm air and light turbulence);
- the recorder at 20 000 msgs/s (tests/test_recorder.py's burst test at that rate);
- ``--sim-s`` of the triangle plan as ``autoflight fly`` runs it by default (recording the bag)
  and with ``--no-record``, in ``--nodes none`` (headless), ``single`` and ``processes``, at the
  outer-loop rates of ``--outer-rates`` (the first is the aircraft file's default); real-time
  factor = simulated s / wall s from the start of the run to its end (start-up, bag and plots
  included);
- the **floor**: the same graph, topology and messages, every node passing the stamp on
  (``floor`` parameter: each node re-publishes its first step's outputs with the new stamp, the
  plant advances without integrating), in ``single`` and ``processes``: the cost of the messages
  alone; next to each graph row its ratio to floor + the headless computation time;
- ``--clock realtime --nodes processes`` (the plant steps on the wall clock at 100 Hz): latency
  of the inner loop's answer p50/p99/max and deadline misses over ``--realtime-s`` (default 600 s),
  on an idle machine, with one core busy with an unrelated CPU hog, and the floor (idle: the
  same graph, every node passing the stamp on) — the latency of the messages alone;
- campaign throughput (``--campaign-flights`` flights of ``--campaign-sim-s`` of the triangle in a
  dispersed wind, ``autoflight campaign`` on a local cluster of 1 and 2 workers, the cluster's
  start included) next to one such flight headless alone: the campaign machinery's overhead
  (w workers against w times the flight alone) and the 2-worker speed-up.
"""
import argparse
import multiprocessing
import os
import platform
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TRIANGLE = os.path.join(ROOT, 'src', 'autoflight_bringup', 'plans', 'triangle.yaml')


def plant_rtf(sim_s=60.0):
    from autoflight_common import isa
    from autoflight_common.units import KT_TO_MPS
    from autoflight_bringup import config
    from plant_sim_node.aircraft import load_aircraft
    from plant_sim_node.dynamics import Plant
    from plant_sim_node.trim import trim_level
    from plant_sim_node.wind import WindModel
    params = load_aircraft(str(config.aircraft_files('da42')[0]))
    out = {}
    for turb in ('none', 'light'):
        tp = trim_level(params, isa.tas_from_cas(90 * KT_TO_MPS, 1000.0), 1000.0)
        plant = Plant(params, dt=0.01, wind=WindModel(speed_mps=5.0, from_rad=1.0, turbulence=turb, seed=1))
        plant.reset(tp)
        n = int(sim_s / 0.01)
        t0 = time.perf_counter()
        for _ in range(n):
            plant.step(tp.command)
            _ = plant.state, plant.air_data
        wall = time.perf_counter() - t0
        out[turb] = (sim_s / wall, wall / n * 1e6)
    return out


def recorder_burst():
    r = subprocess.run([sys.executable, '-m', 'pytest', '-q', '-s', '-p', 'no:cacheprovider',
                        os.path.join(ROOT, 'tests', 'test_recorder.py'), '-k', 'burst'],
                       capture_output=True, text=True, env=dict(os.environ, AUTOFLIGHT_BURST_RATE_HZ='10000'))
    line = next((x for x in r.stdout.splitlines() if x.startswith('burst:')), r.stdout.strip()[-200:])
    return r.returncode == 0, line


def fly(mode, sim_s, clock='lockstep', record=False, floor=False, outer_rate_hz=None):
    from autoflight_bringup.fly_experiment import NODES, run_fly
    extra = {n: {'floor': True} for n in NODES} if floor else None
    with tempfile.TemporaryDirectory() as d:
        t0 = time.monotonic()
        cpu0 = _children_cpu()
        res = run_fly(TRIANGLE, d, nodes=mode, max_sim_s=sim_s, record=record, clock=clock,
                      extra_overrides=extra, outer_rate_hz=outer_rate_hz)
        res['wall_total_s'] = time.monotonic() - t0
        res['cpu_s'] = _children_cpu() - cpu0
    return res


def campaign_throughput(n_flights, sim_s, workers):
    """``autoflight campaign`` of ``n_flights`` flights of ``sim_s`` of the triangle (dispersed
    wind) on a local cluster of ``workers``: (simulated seconds per wall second of the whole
    command, start of the cluster included; the mean wall time of one flight in a worker)."""
    import yaml
    from autoflight_bringup import cli
    from autoflight_bringup.campaign import report
    spec = {'name': 'bench', 'plans': ['triangle'], 'controllers': ['ndi'], 'samples': n_flights,
            'seed': 3, 'max_sim_s': sim_s, 'keep': 0,
            'dispersions': {'wind_speed_kt': {'uniform': {'lo': 0, 'hi': 30}},
                            'wind_from_deg': {'uniform': {'lo': 0, 'hi': 360}}}}
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, 'spec.yaml')
        with open(path, 'w') as f:
            yaml.safe_dump(spec, f)
        t0 = time.monotonic()
        rc = cli.main(['campaign', path, '--out', os.path.join(d, 'out'), '--workers', str(workers),
                       '--quiet'])
        wall = time.monotonic() - t0
        if rc != 0:
            raise SystemExit(f'bench: the campaign failed ({rc})')
        t = report.read_results(os.path.join(d, 'out', 'results.parquet'))
    sim = sum(t['sim_time_s'])
    return sim / wall, sum(t['wall_time_s']) / len(t['wall_time_s'])


def _children_cpu():
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _hog(stop):
    while not stop.is_set():
        sum(i * i for i in range(10000))


def _row(label, res):
    return (f'{label:52s} real-time factor {res["realtime_factor"]:6.1f}  '
            f'({res["wall_time_s"]:6.1f} s wall, {res["cpu_s"]:6.1f} s CPU)')


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument('--sim-s', type=float, default=300.0, help='simulated seconds of the triangle')
    ap.add_argument('--realtime-s', type=float, default=600.0, help='length of each real-time run')
    ap.add_argument('--outer-rates', default='100,50',
                    help='outer-loop rates [Hz] to measure, comma separated (default 100,50)')
    ap.add_argument('--realtime-rates', default=None,
                    help='outer-loop rates [Hz] of the real-time runs (default: --outer-rates)')
    ap.add_argument('--campaign-flights', type=int, default=40,
                    help='flights of the campaign throughput rows (0: none; default 40)')
    ap.add_argument('--campaign-sim-s', type=float, default=60.0,
                    help='simulated seconds of each campaign flight (default 60)')
    ap.add_argument('--campaign-only', action='store_true',
                    help='the campaign throughput rows alone (not the plant, graph and real-time rows)')
    ap.add_argument('--realtime-only', action='store_true',
                    help='the real-time rows alone (idle, CPU hog, floor)')
    args = ap.parse_args(argv)
    rates = [float(r) for r in args.outer_rates.split(',') if r.strip()]
    rt_rates = rates if args.realtime_rates is None else [
        float(r) for r in args.realtime_rates.split(',') if r.strip()]
    print(f'machine: {platform.machine()} cores={os.cpu_count()} python={platform.python_version()}', flush=True)
    if args.campaign_only:
        rates, rt_rates = [], []
    if args.realtime_only:
        rates, args.campaign_flights = [], 0
    quick = args.campaign_only or args.realtime_only
    for turb, (rtf, us) in ({} if quick else plant_rtf()).items():
        print(f'plant alone (turbulence {turb}): real-time factor {rtf:7.1f}  ({us:6.1f} us/step)', flush=True)
    if not quick:
        ok, line = recorder_burst()
        print(f"recorder at 20 000 msgs/s: {'nothing lost' if ok else 'LOST MESSAGES'} ({line})", flush=True)
    S = f'triangle {args.sim_s:.0f} s'
    for rate in rates:
        hl = fly('none', args.sim_s, outer_rate_hz=rate)
        comp_s = hl['headless_us_per_step'] * 1e-6 * hl['samples']   # the computation alone
        print(_row(f'{S} @{rate:g} Hz, --nodes none (headless)', hl)
              + f'  {hl["headless_us_per_step"]:.0f} us/step in the loop', flush=True)
        for mode in ('single', 'processes'):
            floor = fly(mode, args.sim_s, record=True, floor=True, outer_rate_hz=rate)
            print(_row(f'{S} @{rate:g} Hz, --nodes {mode}, floor (recording)', floor), flush=True)
            bound = floor['wall_time_s'] + comp_s
            for record in (True, False):
                res = fly(mode, args.sim_s, record=record, outer_rate_hz=rate)
                print(_row(f'{S} @{rate:g} Hz, --nodes {mode}, ' + ('recording' if record else '--no-record'), res)
                      + f'  {res["wall_time_s"] / bound:.2f} x (floor + headless computation)',
                      flush=True)
    if args.campaign_flights:
        n, cs = args.campaign_flights, args.campaign_sim_s
        fly('none', cs)                             # (warm: the imports and caches of a worker)
        one = fly('none', cs)
        one_rtf = cs / one['wall_total_s']          # one `autoflight fly` headless, start-up included
        loop_rtf = cs / one['wall_time_s']
        print(f'campaign flights: triangle {cs:.0f} s headless alone: real-time factor {one_rtf:.1f} '
              f'(the flight loop {loop_rtf:.1f})', flush=True)
        rtfs = {}
        for w in (1, 2):
            rtfs[w], per = campaign_throughput(n, cs, w)
            print(f'campaign of {n} flights of {cs:.0f} s, {w} worker{"s" if w > 1 else ""}: '
                  f'{rtfs[w]:.1f} simulated s per wall s; a flight in a worker {per:.2f} s wall '
                  f'(alone {one["wall_total_s"]:.2f} s); overhead of the campaign '
                  f'{100.0 * (one_rtf * w / rtfs[w] - 1.0):.0f} % '
                  f'(target <= 10 %)', flush=True)
        print(f'campaign: 2 workers {rtfs[2] / rtfs[1]:.2f} x one worker (target >= 1.8)', flush=True)
    for rate in rt_rates:
        for hog, floor in ((False, False), (True, False), (False, True)):
            stop = multiprocessing.Event()
            p = None
            if hog:
                p = multiprocessing.Process(target=_hog, args=(stop,), daemon=True)
                p.start()
            try:
                res = fly('processes', args.realtime_s, clock='realtime', outer_rate_hz=rate,
                          floor=floor)
            finally:
                stop.set()
                if p is not None:
                    p.join(5)
            lat = res.get('latency_ms') or {}
            n = res.get('plant_steps') or 0
            miss = res.get('deadline_misses') or 0
            print(f'--clock realtime, --nodes processes, --no-record, plant and inner loop 100 Hz, outer loops '
                  f'{rate:g} Hz, {args.realtime_s:.0f} s{", one core busy (CPU hog)" if hog else ""}'
                  f'{", floor (every node passes the stamp on)" if floor else ""}: '
                  f'latency p50 {lat.get("p50", float("nan")):.2f} ms, '
                  f'p99 {lat.get("p99", float("nan")):.2f} ms, max {lat.get("max", float("nan")):.2f} ms, '
                  f'deadline misses {miss} of {n} steps ({100.0 * miss / max(n, 1):.2f} %)'
                  + (f' at t = {res.get("deadline_miss_t_s")} s' if miss else '')
                  + (f', SCHED_FIFO {res["rt_priority"]}' if res.get('rt_priority') else ''),
                  flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
