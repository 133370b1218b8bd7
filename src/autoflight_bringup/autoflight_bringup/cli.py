"""The ``autoflight`` command: run experiments on the node graph (and the design tools of
other packages, see ``PLUGIN_GROUP``).

Exit codes: 0 done, 2 bad input (one-line message naming the problem), 1 failure in flight.
"""
import argparse
import functools
import os
import sys

from .errors import error_lines


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.print_usage(sys.stderr)
        print(f'{self.prog}: error: {message}', file=sys.stderr)
        raise SystemExit(2)


def print_error(e):
    """``autoflight: error: ...`` on stderr: one line, or a plan's or a mission's several
    problems one per line under the file's name (errors.error_lines)."""
    for line in error_lines(e):
        print(f'autoflight: error: {line}', file=sys.stderr)


def build_parser():
    p = _Parser(prog='autoflight', description='Modular NDI auto-flight system on ROS 2 (after Schatz & Holzapfel).')
    sub = p.add_subparsers(dest='command', required=True, parser_class=_Parser)

    s = sub.add_parser('step', help='trim, then step the inner-loop command through the node graph')
    s.add_argument('--axis', choices=['roll', 'nz'], required=True)
    s.add_argument('--amplitude', type=float, required=True, help='deg (roll) or g (nz)')
    s.add_argument('--airspeed-kt', type=float, required=True, help='calibrated airspeed of the trim')
    s.add_argument('--alt-m', type=float, default=1000.0)
    s.add_argument('--duration', type=float, default=None,
                   help='how long the step is held [s] (default 25 roll, 10 nz); then it steps back')
    s.add_argument('--nodes', choices=['processes', 'single', 'none'], default='processes',
                   help='processes | single | none (headless: no ROS graph, one Python loop)')
    s.add_argument('--aircraft', default='da42', help='configuration config/<aircraft>.yaml')
    s.add_argument('--plant', default=None, help='da42 (native 6-DOF) | jsbsim:c172p | jsbsim:c310 '
                                                 '(selects the configuration of that plant)')
    s.add_argument('--out', required=True, help='results directory')
    s.add_argument('--quiet', action='store_true', help='no progress line on stderr')

    f = sub.add_parser('fly', help='fly a flight plan through the node graph')
    f.add_argument('plan', help='flight plan YAML, or a mission file (QGC .plan, QGC WPL 110; '
                                'recognised by content)')
    f.add_argument('--airborne', action='store_true',
                   help="a mission file's TAKEOFF / LAND items are dropped (warned): the "
                        "flight starts and ends in the air (default: flown from and to the "
                        "runways they give, docs/flight_plans.md)")
    f.add_argument('--out', required=True, help='results directory')
    f.add_argument('--controller', default='ndi', help='ndi | pd | ndi_i | l1 | npfg')
    f.add_argument('--wind-kt', type=float, default=0.0)
    f.add_argument('--wind-from-deg', type=float, default=0.0, help='direction the wind blows from')
    f.add_argument('--turbulence', default='none', help='none | light | moderate | severe')
    f.add_argument('--seed', type=int, default=0, help='turbulence seed')
    f.add_argument('--nodes', default='processes',
                   help='processes | single | none (headless: no ROS graph, one Python loop; no bag)')
    f.add_argument('--max-sim-s', type=float, default=None, help='stop after this much simulated time')
    f.add_argument('--aircraft', default='da42', help='configuration config/<aircraft>.yaml')
    f.add_argument('--plant', default=None, help='da42 (native 6-DOF) | jsbsim:c172p | jsbsim:c310 '
                                                 '(selects the configuration of that plant)')
    f.add_argument('--log-rate-hz', type=float, default=20.0, help='timeseries.csv rate (metrics use every step)')
    f.add_argument('--no-record', action='store_true', help='do not record the graph into OUT/bag')
    f.add_argument('--no-plots', action='store_true',
                   help='write no OUT/plots/ (scripted runs; `autoflight report` draws them from the bag)')
    f.add_argument('--airspeed-kt', type=float, default=None,
                   help="commanded CAS instead of the plan's airspeed_kt (within the aircraft's limits)")
    f.add_argument('--adapt', action='store_true',
                   help='fly what the aircraft can of the plan: a turn or loiter radius below the '
                        "bank limit's minimum (at --wind-kt) raised to it, a leg steeper than the "
                        'gradient limit flown as steep as it can with the altitude reached late '
                        '(each warned)')
    f.add_argument('--max-gradient', default=None, metavar='CLIMB[,DESCENT]',
                   help="steepest climb (and descent) gradient between waypoints in %% (default: "
                        "the aircraft file's max_climb_gradient / max_descent_gradient, 10 %%)")
    f.add_argument('--sensors', default='ideal', metavar='ideal|nominal|degraded',
                   help="ideal (default): the controllers fly on the plant's truth; nominal, "
                        'degraded: on the navigation solution of the sensor models of that '
                        "profile (the aircraft file's sensors_node and navigation_node; "
                        'docs/sensors.md, docs/navigation.md)')
    f.add_argument('--sensor-seed', type=int, default=0, metavar='N',
                   help="the sensor models' random seed (default 0)")
    f.add_argument('--inject', action='append', default=[], metavar='KIND:TARGET@T[+DUR]',
                   help='inject a fault (repeatable): KIND kill|nan|freeze|drop, TARGET a node '
                        'name or a topic, at sim time T [s] for DUR [s] (default: to the end); '
                        'with --sensors nominal|degraded also the sensor faults KIND[:VALUE]@T[+DUR] '
                        '(gnss_loss, pitot_freeze, pitot_block, gyro_bias:RAD_S, accel_bias:M_S2, '
                        'mag_offset:TESLA, baro_drift:PA_S; headless too)')
    f.add_argument('--namespace', default=None, metavar='NS',
                   help='run the graph under this ROS namespace (its topics /NS/plant/odom, ...; '
                        'two aircraft on one ROS domain)')
    f.add_argument('--outer-rate-hz', type=float, default=None,
                   help="the outer loops' rate (trajectory generation and control, command "
                        "transformation, autopilot, system automation); divides the plant's "
                        "100 Hz; the inner loop holds their commands in between (default: the "
                        "aircraft file's outer_rate_hz, 100)")
    f.add_argument('--clock', default='lockstep',
                   help='lockstep (default: as fast as possible, deterministic) | realtime (the plant '
                        'steps on the wall clock and never waits; metrics report latency and deadline misses)')
    f.add_argument('--rt-priority', type=int, default=50, metavar='N',
                   help='--clock realtime, --nodes processes: the SCHED_FIFO priority (1-99) of '
                        'the nodes on the deadline path (the plant, the sensing chain, the inner '
                        'loop) where the OS permits it (root, CAP_SYS_NICE or ulimit -r; else '
                        'nice values, said on stderr); 0: nice values only (default 50)')
    f.add_argument('--quiet', action='store_true',
                   help='no progress on stderr (on a terminal one line rewritten in place, '
                        'otherwise a line every 10 s)')
    f.add_argument('--mavlink', action='store_true',
                   help='add the MAVLink 2 ground-station link (gcs_link_node; e.g. '
                        'mavproxy.py --master udp:127.0.0.1:14550; docs/ground_station.md)')
    f.add_argument('--mavlink-port', type=int, default=14551, metavar='N',
                   help='UDP port the link listens on (default 14551; 0: any free one)')
    f.add_argument('--mavlink-target', default='127.0.0.1:14550', metavar='HOST:PORT',
                   help='where the telemetry goes (default 127.0.0.1:14550, like SITL)')
    f.add_argument('--mavlink-key', default=None, metavar='FILE',
                   help='MAVLink 2 signing key file: unsigned or wrongly signed commands and '
                        'mission uploads are refused (and counted)')
    f.add_argument('--mavlink-rate', action='append', default=[], metavar='GROUP=HZ',
                   help='rate of a telemetry group on simulated time (repeatable; heartbeat, '
                        'status, position, attitude, hud, nav, mission, home, wind; 0: off)')
    f.add_argument('--mavlink-bind', default='127.0.0.1', metavar='ADDR',
                   help='address the link listens on (default 127.0.0.1; another one exposes '
                        'the aircraft to the network)')

    rp = sub.add_parser('report', help='rebuild metrics.json, timeseries.csv and plots from a bag of a fly run')
    rp.add_argument('bag')
    rp.add_argument('--out', required=True)

    pa = sub.add_parser('params', help='print the declared parameters of a node (name, type, unit, '
                                       'default, range, description), or check parameter files')
    pa.add_argument('node', nargs='*', help='node name(s) (none: list the nodes)')
    pa.add_argument('--check', nargs='+', metavar='FILE',
                    help='check ROS parameter files against the schemas of the nodes named '
                         '(default: of every node with a section in them); exit 2 on a problem')

    from .campaign.cli import add_parser as add_campaign_parser
    add_campaign_parser(sub)
    from .mission_cli import add_parsers as add_mission_parsers
    add_mission_parsers(sub)

    r = sub.add_parser('record', add_help=False,
                       help='record topics into a rosbag2 (MCAP) bag: autoflight record --out DIR [TOPIC ...]')
    r.add_argument('rest', nargs=argparse.REMAINDER)
    i = sub.add_parser('info', add_help=False, help='print topics, types, counts and duration of a bag')
    i.add_argument('rest', nargs=argparse.REMAINDER)

    for name, ep in sorted(plugin_commands().items()):
        if name in BUILTIN_COMMANDS:
            continue
        d = sub.add_parser(name, add_help=False,
                           help=f'{PLUGIN_HELP.get(name, "")}(from {_package_of(ep)}; '
                                f'options: see autoflight {name} --help)')
        d.add_argument('rest', nargs=argparse.REMAINDER)
    return p


#: entry-point group through which other packages add subcommands to ``autoflight``: the
#: design tools (package autoflight_design: ``design-inner-loop``) are not part of the flying
#: graph, so this package does not depend on them; each entry point is ``main(argv) -> exit code``
PLUGIN_GROUP = 'autoflight.commands'
#: the packages that provide the known plugin commands (for the message when one is missing)
PLUGIN_PACKAGES = {'design-inner-loop': 'autoflight_design'}
PLUGIN_HELP = {'design-inner-loop': 'design the gain-scheduled inner loop from the plant linearization '}
#: the commands of this package (no plugin replaces them)
BUILTIN_COMMANDS = ('step', 'fly', 'report', 'record', 'info', 'params', 'campaign', 'import',
                    'export')


@functools.lru_cache(maxsize=None)
def plugin_commands():
    """{name: entry point} of the installed ``autoflight`` subcommands of other packages."""
    from importlib.metadata import entry_points
    return {ep.name: ep for ep in entry_points(group=PLUGIN_GROUP)}


def _package_of(ep):
    return ep.value.split(':')[0].split('.')[0]


def params_main(args):
    """``autoflight params``: the schemas, without ROS."""
    from autoflight_common.params import ConfigError, closest, read_params_file
    from autoflight_common.registry import NODES
    from autoflight_common.schema import check_files, section_node
    unknown = [n for n in args.node if n not in NODES]
    if unknown:
        for n in unknown:
            c = closest(n, NODES)
            print(f'autoflight: error: no node {n}' + (f' (did you mean {c}?)' if c else '')
                  + f'; the nodes: {", ".join(NODES)}', file=sys.stderr)
        return 2
    if args.check:
        names = args.node
        if not names:
            names = set()
            for f in args.check:
                try:
                    names |= {section_node(k) for k in read_params_file(f)} & set(NODES)
                except ConfigError:
                    continue                        # check_files names it
            names = [n for n in NODES if n in names]
        try:
            check_files(args.check, names)
        except ConfigError as e:
            print(f'autoflight: error: {e}', file=sys.stderr)
            return 2
        print(f'{", ".join(args.check)}: parameters of {", ".join(names) or "no node"} are valid')
        return 0
    if not args.node:
        for n, spec in NODES.items():
            print(f'{n:24s} {len(spec.schema().params):3d} parameters   (autoflight params {n})')
        return 0
    for i, n in enumerate(args.node):
        if i:
            print()
        print(f'{n} (ros2 param describe /{n} NAME):')
        print(NODES[n].schema().table())
    return 0


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and not argv[0].startswith('-') and argv[0] not in BUILTIN_COMMANDS:
        plugins = plugin_commands()
        if argv[0] in plugins:
            return plugins[argv[0]].load()(argv[1:])
        if argv[0] in PLUGIN_PACKAGES:
            pkg = PLUGIN_PACKAGES[argv[0]]
            print(f'autoflight: error: {argv[0]} is a command of the package {pkg}, which is not '
                  f'installed (colcon build --packages-up-to {pkg})', file=sys.stderr)
            return 2
    if argv and argv[0] == 'record':
        from .recorder_node import record_main
        return record_main(argv[1:])
    if argv and argv[0] == 'info':
        from .bag import info_main
        return info_main(argv[1:])
    args = build_parser().parse_args(argv)
    if args.command == 'params':
        try:
            return params_main(args)
        except BrokenPipeError:             # e.g. | head: the reader has what it wanted
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return 0
    if args.command in ('import', 'export'):
        from . import mission_cli
        return (mission_cli.import_main if args.command == 'import' else mission_cli.export_main)(args)
    if args.command == 'campaign':
        from .campaign.cli import main as campaign_main
        try:
            return campaign_main(args)
        except KeyboardInterrupt:
            print('autoflight: interrupted', file=sys.stderr)
            return 130
        except (ValueError, FileNotFoundError) as e:
            print_error(e)
            return 2
        except Exception as e:
            from .errors import GraphError
            if isinstance(e, GraphError):
                print(f'autoflight: failure in flight: {e}', file=sys.stderr)
                return 1
            raise
    if getattr(args, 'plant', None):
        # the plant is chosen by its configuration: the controller nodes are the same executables
        plant = args.plant
        args.aircraft = plant.split(':', 1)[1] if plant.startswith('jsbsim:') else plant
        if not args.aircraft:
            print(f'autoflight: error: --plant: expected da42 or jsbsim:<aircraft>, got {plant!r}',
                  file=sys.stderr)
            return 2
    progress = None
    if args.command in ('step', 'fly'):
        from .progress import Progress
        progress = Progress(label=args.command, quiet=args.quiet)
    try:
        if args.command == 'step':
            from .step_experiment import run_step
            res = run_step(args.axis, args.amplitude, args.airspeed_kt, alt_m=args.alt_m,
                           duration_s=args.duration, nodes=args.nodes, out_dir=args.out,
                           aircraft=args.aircraft, progress=progress)
            st = res['step']
            print(f"{args.axis} step {args.amplitude:g}: rise(90%) {st['rise_time_90_s']:.2f} s, "
                  f"overshoot {st['overshoot_pct']:.1f} %, settling {st['settling_time_s']:.2f} s, "
                  f"real-time factor {res['realtime_factor']:.1f}; results in {args.out}")
        elif args.command == 'report':
            from .fly_report import report
            res = report(args.bag, args.out)
            lat = res.get('lateral_deviation_m', {})
            print(f"rebuilt {res['plan']} ({res['controller']}) from {args.bag}: {res['samples']} samples, "
                  f"max |dy| {lat.get('max_abs', float('nan')):.2f} m; results in {args.out}")
        elif args.command == 'fly':
            from .fly_experiment import run_fly
            res = run_fly(args.plan, args.out, controller=args.controller, wind_kt=args.wind_kt,
                          wind_from_deg=args.wind_from_deg, turbulence=args.turbulence,
                          seed=args.seed, nodes=args.nodes, max_sim_s=args.max_sim_s,
                          aircraft=args.aircraft, log_rate_hz=args.log_rate_hz,
                          record=not args.no_record, clock=args.clock, inject=args.inject,
                          airspeed_kt=args.airspeed_kt, outer_rate_hz=args.outer_rate_hz, progress=progress,
                          namespace=args.namespace, airborne=args.airborne, adapt=args.adapt,
                          max_gradient=args.max_gradient,
                          on_warning=lambda w: print(f'autoflight: warning: {w}', file=sys.stderr),
                          mavlink=_mavlink_args(args), sensors=args.sensors,
                          rt_priority=args.rt_priority, plots=not args.no_plots,
                          sensor_seed=args.sensor_seed)
            lat, ver = res.get('lateral_deviation_m', {}), res.get('vertical_deviation_m', {})
            print(f"{res['plan']} with {res['controller']}: "
                  f"{'completed' if res['completed'] else 'NOT completed'} in {res['sim_time_s']:.0f} s "
                  f"(real-time factor {res['realtime_factor']:.1f}); max |dy| {lat.get('max_abs', float('nan')):.2f} m, "
                  f"RMS dy {lat.get('rms', float('nan')):.2f} m, max |dz| {ver.get('max_abs', float('nan')):.2f} m; "
                  f"results in {args.out}")
            nav = res.get('navigation')
            if nav:                     # flown on the navigation solution (--sensors)
                tl, tv = nav['truth']['lateral_deviation_m'], nav['truth']['vertical_deviation_m']
                print(f"  true position ({args.sensors} sensors): max |dy| {tl['max_abs']:.2f} m, "
                      f"RMS dy {tl['rms']:.2f} m, max |dz| {tv['max_abs']:.2f} m; navigation "
                      f"error RMS {nav['position_error_m']['rms']:.2f} m, wind error RMS "
                      f"{nav['wind_error_mps']['rms']:.2f} m/s")
            if res.get('failure'):
                print(f"autoflight: failure in flight: {res['failure']}", file=sys.stderr)
                return 1
            if not res['completed']:
                if args.max_sim_s is not None:      # the user's limit, not a failure
                    print(f'autoflight: stopped at --max-sim-s {args.max_sim_s:g} before the plan was complete')
                    return 0
                print('autoflight: failure in flight: the plan was not completed within the time limit',
                      file=sys.stderr)
                return 1
        return 0
    except KeyboardInterrupt:
        if progress is not None:
            progress.close()
        print('autoflight: interrupted', file=sys.stderr)
        return 130
    except (ValueError, FileNotFoundError) as e:
        if progress is not None:
            progress.close()
        print_error(e)
        return 2
    except Exception as e:
        if progress is not None:
            progress.close()
        from .graph import GraphError
        if isinstance(e, GraphError):
            print(f'autoflight: failure in flight: {e}', file=sys.stderr)
            return 1
        raise


def _mavlink_args(args):
    """run_fly's ``mavlink`` options of ``fly --mavlink ...`` (None without --mavlink; a
    --mavlink-* option without --mavlink is an error)."""
    given = [o for o, v, d in (('--mavlink-port', args.mavlink_port, 14551),
                               ('--mavlink-target', args.mavlink_target, '127.0.0.1:14550'),
                               ('--mavlink-key', args.mavlink_key, None),
                               ('--mavlink-bind', args.mavlink_bind, '127.0.0.1'),
                               ('--mavlink-rate', args.mavlink_rate, [])) if v != d]
    if not args.mavlink:
        if given:
            raise ValueError(f'{", ".join(given)} without --mavlink')
        return None
    return {'port': args.mavlink_port, 'target': args.mavlink_target,
            'key_file': args.mavlink_key or '', 'bind': args.mavlink_bind,
            'rates': list(args.mavlink_rate)}


if __name__ == '__main__':
    raise SystemExit(main())
