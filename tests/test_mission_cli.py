"""``autoflight import`` / ``export`` and ``autoflight fly`` of mission files (headless): exit 2
with every problem listed and nothing written on bad files, the warnings on the console and in
metrics.json ``planned.warnings``, a waypoint's airspeed_kt flown from its leg on."""
import csv
import json
import os

import yaml

from autoflight_bringup import cli

HOME = (48.25, 11.65, 500)


def _wpl(rows):
    return 'QGC WPL 110\n' + '\n'.join('\t'.join(str(v) for v in r) for r in rows) + '\n'


#: an ArduPilot mission (.txt): takeoff, waypoints (relative frame), a camera item, a loiter
MISSION = _wpl([
    [0, 1, 0, 16, 0, 0, 0, 0, *HOME, 1],
    [1, 0, 3, 22, 15, 0, 0, 0, 48.25, 11.65, 500, 1],
    [2, 0, 3, 16, 0, 0, 0, 0, 48.2635, 11.65, 500, 1],
    [3, 0, 3, 206, 25, 0, 0, 0, 0, 0, 0, 1],
    [4, 0, 3, 16, 0, 0, 0, 0, 48.30, 11.65, 500, 1],
    [5, 0, 3, 16, 0, 0, 0, 0, 48.30, 11.75, 500, 1],
    [6, 0, 3, 17, 0, 0, -800, 0, 48.25, 11.75, 500, 1],
])

#: the same mission as a QGC .plan with // comments
QGC_MISSION = '''// QGroundControl mission
{
    "fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
    "geoFence": {"circles": [], "polygons": [], "version": 2},
    "rallyPoints": {"points": [], "version": 2},
    "mission": {
        "cruiseSpeed": 15, "firmwareType": 3, "hoverSpeed": 5, "vehicleType": 1, "version": 2,
        "plannedHomePosition": [48.25, 11.65, 500],   // home: the plan's origin
        "items": [
            {"type": "SimpleItem", "autoContinue": true, "command": 22, "doJumpId": 1,
             "frame": 3, "params": [15, 0, 0, null, 48.25, 11.65, 500]},
            {"type": "SimpleItem", "autoContinue": true, "command": 16, "doJumpId": 2,
             "frame": 3, "params": [0, 0, 0, null, 48.2635, 11.65, 500]},
            {"type": "SimpleItem", "autoContinue": true, "command": 206, "doJumpId": 3,
             "frame": 2, "params": [25, 0, 0, 0, 0, 0, 0]},     // camera: dropped
            {"type": "SimpleItem", "autoContinue": true, "command": 16, "doJumpId": 4,
             "frame": 3, "params": [0, 0, 0, null, 48.30, 11.65, 500]},
            {"type": "SimpleItem", "autoContinue": true, "command": 16, "doJumpId": 5,
             "frame": 3, "params": [0, 0, 0, null, 48.30, 11.75, 500]},
            {"type": "SimpleItem", "autoContinue": true, "command": 17, "doJumpId": 6,
             "frame": 3, "params": [0, 0, -800, null, 48.25, 11.75, 500]}
        ]
    }
}
'''

#: a QGC .plan with comments and two bad items
BAD_PLAN = '''// QGC plan
{"fileType": "Plan", "version": 1,
 "mission": {"plannedHomePosition": [48.25, 11.65, 500], "items": [
   {"type": "SimpleItem", "command": 16, "frame": 1, "doJumpId": 1,
    "params": [0, 0, 0, null, 48.26, 11.65, 500]},
   {"type": "SimpleItem", "command": 177, "frame": 2, "doJumpId": 2,
    "params": [7, -1, 0, 0, 0, 0, 0]},   // forever
   {"type": "SimpleItem", "command": 16, "frame": 3, "doJumpId": 3,
    "params": [0, 0, 0, null, 48.30, 11.65, 500]}]}}
'''


def _run(capsys, *argv):
    rc = cli.main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_import_writes_the_yaml_with_the_warnings(tmp_path, capsys):
    src = tmp_path / 'ardu.txt'
    src.write_text(MISSION)
    out = tmp_path / 'plan.yaml'
    took = tmp_path / 'takeoff.yaml'          # the takeoff item: a runway at home
    rc, so, err = _run(capsys, 'import', str(src), '--out', str(took))
    assert rc == 0, err
    assert yaml.safe_load(took.read_text())['takeoff']['runway']['heading_deg'] == 0.0
    assert 'item 1 (NAV_TAKEOFF): taken off from home' in err
    rc, so, err = _run(capsys, 'import', str(src), '--out', str(out), '--airborne')
    assert rc == 0, err
    text = out.read_text()
    plan = yaml.safe_load(text)
    assert len(plan['waypoints']) == 4 and plan['waypoints'][-1]['type'] == 'loiter'
    warnings = [ln for ln in err.splitlines() if ln.startswith('autoflight: warning: ')]
    assert len(warnings) == 3
    for w in warnings:                     # on the console and in the file's header
        assert '#   - ' + w[len('autoflight: warning: '):] in text
    assert 'item 3 (DO_SET_CAM_TRIGG_DIST): dropped' in err
    rc, _, err = _run(capsys, 'import', str(src), '--out', str(out), '--airborne')
    assert rc == 2 and 'exists (--force overwrites it)' in err and out.read_text() == text
    # export back, and import the export: the same plan
    rc, so, err = _run(capsys, 'export', str(out), '--format', 'wpl')
    assert rc == 0 and so.startswith('QGC WPL 110\n')
    again = tmp_path / 'again.waypoints'
    assert _run(capsys, 'export', str(out), '--format', 'plan', '--out', str(again))[0] == 0
    assert json.loads(again.read_text())['fileType'] == 'Plan'
    out2 = tmp_path / 'plan2.yaml'
    assert _run(capsys, 'import', str(again), '--out', str(out2))[0] == 0
    p2 = yaml.safe_load(out2.read_text())
    assert p2['waypoints'] == [dict(w, **({} if w['type'] != 'loiter' else {'turns': 2.0}))
                               for w in plan['waypoints']]
    assert (p2['origin'], p2['start']) == (plan['origin'], plan['start'])


def test_bad_files_exit_2_with_every_problem_and_nothing_touched(tmp_path, capsys):
    bad = tmp_path / 'bad.plan'
    bad.write_text(BAD_PLAN)
    res = tmp_path / 'results'
    res.mkdir()
    (res / 'keep.txt').write_text('mine')
    for argv in (['import', str(bad), '--out', str(res / 'p.yaml')],
                 ['fly', str(bad), '--nodes', 'none', '--out', str(res)]):
        rc, _, err = _run(capsys, *argv)
        assert rc == 2
        lines = err.strip().splitlines()
        assert lines == [f'autoflight: error: {bad.name}: 3 problems:',
                         'autoflight: error:   item 1 (NAV_WAYPOINT): frame LOCAL_NED is not '
                         'supported (GLOBAL, GLOBAL_RELATIVE_ALT, GLOBAL_TERRAIN_ALT and their '
                         '_INT variants)',
                         'autoflight: error:   item 2 (DO_JUMP): target item 7 (param1) does not '
                         'exist',
                         'autoflight: error:   item 2 (DO_JUMP): repeat count -1: an endless '
                         'loop cannot be flown as a plan (give a repeat count)']
        assert sorted(os.listdir(res)) == ['keep.txt']
    wpl = tmp_path / 'bad.waypoints'
    wpl.write_text('QGC WPL 110\n0 1 0 16 0 0 0 0 48.25 11.65 500\n1 0 3 16 a 0 0 0 48.3 11.6 5 1\n')
    rc, _, err = _run(capsys, 'fly', str(wpl), '--nodes', 'none', '--no-plots', '--out', str(res))
    assert rc == 2 and 'line 2: 11 fields, expected 12' in err and "line 3: param1 'a'" in err
    assert sorted(os.listdir(res)) == ['keep.txt']
    rc, _, err = _run(capsys, 'export', str(wpl), '--format', 'plan')
    assert rc == 2 and 'line 2:' in err


def test_fly_a_mission_file_headless_with_its_warnings(tmp_path, capsys):
    src = tmp_path / 'mission.plan'
    src.write_text(QGC_MISSION)
    rc, _, err = _run(capsys, 'fly', str(src), '--nodes', 'none', '--no-plots', '--max-sim-s', '20',
                      '--out', str(tmp_path / 'r0'), '--quiet')
    assert rc == 0, err                       # a takeoff from home's runway, 20 s of it
    m0 = json.loads((tmp_path / 'r0' / 'metrics.json').read_text())
    assert m0['mode_history'][0]['mode'] == 'takeoff_roll' and m0['takeoffs'][0]['lifted_off']
    rc, so, err = _run(capsys, 'fly', str(src), '--nodes', 'none', '--no-plots', '--max-sim-s', '20',
                       '--airborne', '--out', str(tmp_path / 'r'), '--quiet')
    assert rc == 0, err
    warned = [ln[len('autoflight: warning: '):] for ln in err.splitlines()
              if ln.startswith('autoflight: warning: ')]
    m = json.loads((tmp_path / 'r' / 'metrics.json').read_text())
    assert m['planned']['warnings'] == warned and len(warned) == 3
    assert any('NAV_TAKEOFF' in w for w in warned)
    assert m['sim_time_s'] >= 19.9 and m['failure'] is None


def test_a_waypoint_airspeed_is_flown_from_its_leg_on(tmp_path, capsys):
    plan = tmp_path / 'speed.yaml'
    plan.write_text(yaml.safe_dump({
        'name': 'speed', 'airspeed_kt': 90, 'waypoints': [
            {'north_m': 0, 'east_m': 0, 'alt_m': 1000},
            {'north_m': 1000, 'east_m': 0, 'alt_m': 1000},
            {'north_m': 6000, 'east_m': 0, 'alt_m': 1000, 'airspeed_kt': 105},
            {'north_m': 9000, 'east_m': 0, 'alt_m': 1000}]}))
    rc, _, err = _run(capsys, 'fly', str(plan), '--nodes', 'none', '--no-plots', '--max-sim-s', '40',
                      '--log-rate-hz', '2', '--out', str(tmp_path / 'r'), '--quiet')
    assert rc == 0, err
    with open(tmp_path / 'r' / 'timeseries.csv') as f:
        rows = list(csv.DictReader(f))
    before = [r for r in rows if float(r['north_m']) < 990]
    after = [r for r in rows if float(r['north_m']) > 1060]
    assert before and after
    assert all(float(r['airspeed_cmd_kt']) == 90.0 for r in before)
    assert all(abs(float(r['airspeed_cmd_kt']) - 105.0) < 1e-9 for r in after)
    assert float(after[-1]['airspeed_kt']) > 100.0          # and the aircraft speeds up
    m = json.loads((tmp_path / 'r' / 'metrics.json').read_text())
    assert m['planned']['warnings'] == []


#: a QGC .plan that ends with a landing: the runway from its items (no takeoff: it starts in
#: the air over home, 7 km south of the landing), a DO_LAND_START marker as PX4 and ArduPilot
#: missions have
LAND_MISSION = '''// QGroundControl: an approach from the south and a landing due north
{"fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
 "geoFence": {"circles": [], "polygons": [], "version": 2},
 "rallyPoints": {"points": [], "version": 2},
 "mission": {"cruiseSpeed": 45, "firmwareType": 12, "hoverSpeed": 5, "vehicleType": 1,
   "version": 2, "plannedHomePosition": [48.185, 11.65, 500],
   "items": [
     {"type": "SimpleItem", "autoContinue": true, "command": 16, "doJumpId": 1, "frame": 3,
      "params": [0, 0, 0, null, 48.19, 11.65, 200]},
     {"type": "SimpleItem", "autoContinue": true, "command": 189, "doJumpId": 2, "frame": 2,
      "params": [0, 0, 0, 0, 0, 0, 0]},
     {"type": "SimpleItem", "autoContinue": true, "command": 16, "doJumpId": 3, "frame": 3,
      "params": [0, 0, 0, null, 48.21, 11.65, 200]},
     {"type": "SimpleItem", "autoContinue": true, "command": 21, "doJumpId": 4, "frame": 3,
      "params": [0, 0, 0, null, 48.25, 11.65, 0]}
   ]}}
'''


def test_a_mission_with_a_land_item_lands_to_a_full_stop(tmp_path, capsys):
    """NAV_LAND of a QGC .plan: the runway along the approach, the glide path's aim point at the
    LAND position; flown (headless) to a stop on the runway within the calm-air bounds."""
    src = tmp_path / 'land.plan'
    src.write_text(LAND_MISSION)
    rc, _, err = _run(capsys, 'fly', str(src), '--nodes', 'none', '--no-plots', '--out', str(tmp_path / 'r'),
                      '--quiet')
    assert rc == 0, err
    assert 'item 4 (NAV_LAND): landed to a full stop' in err
    assert 'item 3 (NAV_WAYPOINT): altitude 700 m MSL lowered to' in err
    m = json.loads((tmp_path / 'r' / 'metrics.json').read_text())
    assert m['completed'], m.get('failure')
    (ld,) = m['landings']
    assert ld['touched_down'] and not ld['go_around'] and ld['stopped_on_runway']
    assert abs(ld['touchdown_centreline_m']) <= 1.5 and ld['touchdown_sink_mps'] <= 0.6
    # the LAND position is the glide path's aim point, 291 m past the threshold; the flare
    # ends past it
    assert 291.0 <= ld['touchdown_along_m'] <= 291.0 + 250.0
    assert [h['mode'] for h in m['mode_history']][-3:] == ['flare', 'rollout', 'stopped']
