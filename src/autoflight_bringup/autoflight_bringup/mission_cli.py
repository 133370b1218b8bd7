"""``autoflight import`` and ``autoflight export``: mission files (QGC ``.plan``, ``QGC WPL
110``) to a flight-plan YAML and back (traj_gen_node.mission_files; docs/flight_plans.md,
"Mission files").  Exit codes: 0 done, 2 bad input (every problem listed, nothing written).
"""
import os
import sys

from .errors import error_lines


def add_parsers(sub):
    im = sub.add_parser('import', help='translate a mission file (QGC .plan or QGC WPL 110, by '
                                       'content) into a flight-plan YAML to see and edit')
    im.add_argument('file', help='mission file (.plan, .waypoints, .txt, ...)')
    im.add_argument('--out', required=True, help='the flight-plan YAML to write')
    im.add_argument('--airborne', action='store_true',
                    help='drop TAKEOFF / LAND items (warned) instead of refusing them')
    im.add_argument('--terrain-alt-m', type=float, default=None,
                    help='terrain elevation [m MSL] for GLOBAL_TERRAIN_ALT items (default: home)')
    im.add_argument('--force', action='store_true', help='overwrite an existing --out')
    ex = sub.add_parser('export', help='write a flight plan (YAML or mission file) as a QGC '
                                       '.plan or QGC WPL 110 mission')
    ex.add_argument('plan', help='flight plan YAML (or a mission file)')
    ex.add_argument('--format', required=True, choices=['plan', 'wpl'],
                    help='plan: QGroundControl .plan (JSON) | wpl: QGC WPL 110 text')
    ex.add_argument('--out', default=None, help='file to write (default: stdout)')
    ex.add_argument('--force', action='store_true', help='overwrite an existing --out')


def _fail(e):
    for line in error_lines(e):
        print(f'autoflight: error: {line}', file=sys.stderr)
    return 2


def _warn(warnings):
    for w in warnings:
        print(f'autoflight: warning: {w}', file=sys.stderr)


def _write(path, text, force):
    if os.path.isdir(path):
        raise ValueError(f'--out {path} is a directory')
    if os.path.exists(path) and not force:
        raise ValueError(f'--out {path} exists (--force overwrites it)')
    with open(path, 'w', encoding='utf-8') as f:
        f.write(text)


def import_main(args):
    from traj_gen_node.mission import MissionError
    from traj_gen_node.mission_files import mission_to_plan, plan_yaml, read_mission
    from traj_gen_node.plan import PlanError, parse_plan
    try:
        mission = read_mission(args.file)
        obj, warnings = mission_to_plan(mission, airborne=args.airborne,
                                        terrain_alt_m=args.terrain_alt_m)
        try:
            parse_plan(obj, source=args.file)
        except PlanError as e:
            from traj_gen_node.mission_files import _item_problem
            seqs = _waypoint_seqs(mission, args)
            raise MissionError([_item_problem(e, seqs)], args.file) from None
        if os.path.exists(args.out) and not args.force:
            raise ValueError(f'--out {args.out} exists (--force overwrites it)')
        text = plan_yaml(obj, warnings, os.path.basename(args.file))
        _write(args.out, text, args.force)
    except (MissionError, PlanError, ValueError, OSError) as e:
        return _fail(e)
    _warn(warnings)
    print(f'{args.file}: {len(obj["waypoints"])} waypoints, {len(warnings)} warning'
          f'{"" if len(warnings) == 1 else "s"}; written to {args.out}')
    return 0


def _waypoint_seqs(mission, args):
    from traj_gen_node.mission import translate
    return translate(mission.items, mission.home, airborne=args.airborne,
                     terrain_alt_m=args.terrain_alt_m)[2]


def export_main(args):
    from traj_gen_node.mission import MissionError
    from traj_gen_node.mission_files import export_plan
    from traj_gen_node.plan import PlanError
    try:
        text, warnings = export_plan(args.plan, args.format)
        if args.out is not None:
            _write(args.out, text, args.force)
    except (MissionError, PlanError, ValueError, OSError) as e:
        return _fail(e)
    _warn(warnings)
    if args.out is None:
        sys.stdout.write(text)
    else:
        print(f'{args.plan}: written to {args.out} ({args.format})', file=sys.stderr)
    return 0
