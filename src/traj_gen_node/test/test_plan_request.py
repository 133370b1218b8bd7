"""Route replacement in flight (traj_gen/plan_request): validated like a plan file, flown from
the present state when valid, refused with the reasons otherwise (the old route goes on)."""
import json
import math

import numpy as np

from autoflight_common import codec, frames
from autoflight_common.modes import ModeCommand
from autoflight_common.state import AircraftState, AirData
from traj_gen_node.step import TrajGenStep

PLAN = """name: straight
airspeed_kt: 90
origin: {lat_deg: 48.25, lon_deg: 11.65, alt_m: 0}
waypoints:
  - {north_m: 0, east_m: 0, alt_m: 1000}
  - {north_m: 20000, east_m: 0, alt_m: 1000}
"""
V = 46.3


def _msgs(t, north, east=0.0, mode=None):
    ns = int(round(t * 1e9))
    st = AircraftState(t, np.array([north, east, -1000.0]), np.array([V, 0.0, 0.0]),
                       np.array(frames.quat_from_euler(0.0, 0.0, 0.0)), np.zeros(3),
                       np.array([0.0, 0.0, -9.81]))
    odom, _ = codec.state_to_cdr(st, ns)
    air = codec.air_data_to_cdr(AirData(t, V, V, 0.0, 0.0, 1000.0, 9e4, 1.1, 280.0), ns,
                                (0.0, 0.0, 0.0))
    m = {'odom': odom, 'air': air}
    if mode is not None:
        m['mode'] = codec.mode_cmd_to_cdr(ModeCommand(mode, epoch=1), ns)
    return ns, m


def _fly(step, t0, t1, mode='waypoint_nav'):
    outs = []
    t = t0
    while t < t1 - 1e-9:
        ns, m = _msgs(t, V * t, mode=mode)
        outs.append((t, step.on_msgs(ns, m)))
        t += 0.1
    return outs


def _traj(out):
    return codec.cdr_to_trajectory(dict(out)['traj'])[0]


def test_valid_request_replaces_the_route_from_here(tmp_path):
    f = tmp_path / 'p.yaml'
    f.write_text(PLAN)
    step = TrajGenStep({'plan_file': str(f)})
    _fly(step, 0.0, 5.0)
    new = {'name': 'east', 'origin': {'lat_deg': 48.25, 'lon_deg': 11.65, 'alt_m': 0},
           'waypoints': [{'north_m': 3000.0, 'east_m': 0.0, 'alt_m': 1000.0},
                         {'north_m': 3000.0, 'east_m': 6000.0, 'alt_m': 1000.0}]}
    assert step.plan_request(json.dumps({'id': 7, 'plan': new})) == []
    (_, out), = _fly(step, 5.0, 5.05)
    acks = [v for k, v in out if k == 'plan_ack']
    assert acks == [dict(acks[0], id=7, accepted=True, reasons=[])]
    assert any(k == 'path' for k, _ in out) and step.replans[-1]['kind'] == 'replace'
    assert step.plan.name == 'east'
    # the footpoint is on the new route: at 3 km north it turns east
    outs = _fly(step, 5.1, 120.0)
    ref = [_traj(o).ref_pos_ned for _, o in outs]
    assert max(r[1] for r in ref) > 100.0          # the old route stays at east = 0
    assert dict(outs[-1][1]).get('plan_ack') is None


def test_invalid_request_refused_old_route_goes_on(tmp_path):
    f = tmp_path / 'p.yaml'
    f.write_text(PLAN)
    step = TrajGenStep({'plan_file': str(f)})
    _fly(step, 0.0, 2.0)
    bad = {'origin': {'lat_deg': 48.25, 'lon_deg': 11.65},
           'waypoints': [{'north_m': 3000.0, 'east_m': 0.0}]}
    step.plan_request(json.dumps({'id': 3, 'plan': bad}))
    other = {'origin': {'lat_deg': 40.0, 'lon_deg': 11.65},
             'waypoints': [{'north_m': 0, 'east_m': 0, 'alt_m': 1000},
                           {'north_m': 3000.0, 'east_m': 0.0, 'alt_m': 1000}]}
    step.plan_request(json.dumps({'id': 4, 'plan': other}))
    step.plan_request('not json')
    (_, out), = _fly(step, 2.0, 2.05)
    acks = [v for k, v in out if k == 'plan_ack']
    assert [(a['id'], a['accepted']) for a in acks] == [(3, False), (4, False), (None, False)]
    assert 'two or more' in acks[0]['reasons'][0] and 'origin' in acks[1]['reasons'][0]
    assert step.plan.name == 'straight' and not step.replans
    outs = _fly(step, 2.1, 30.0)
    assert all(abs(_traj(o).ref_pos_ned[1]) < 1e-6 for _, o in outs)


def test_request_in_heading_hold_waits_for_waypoint_nav(tmp_path):
    f = tmp_path / 'p.yaml'
    f.write_text(PLAN)
    step = TrajGenStep({'plan_file': str(f)})
    _fly(step, 0.0, 1.0)
    _fly(step, 1.0, 2.0, mode='heading_hold')
    new = {'origin': {'lat_deg': 48.25, 'lon_deg': 11.65},
           'waypoints': [{'north_m': 3000.0, 'east_m': 0.0, 'alt_m': 1000.0},
                         {'north_m': 3000.0, 'east_m': 6000.0, 'alt_m': 1000.0}]}
    step.plan_request(json.dumps({'id': 1, 'plan': new}))
    (_, out), = _fly(step, 2.0, 2.05, mode='heading_hold')
    ack, = [v for k, v in out if k == 'plan_ack']
    assert ack['accepted'] and 'waypoint_nav' in ack['warnings'][0]
    assert not step.replans
    _fly(step, 2.1, 2.2)                       # waypoint_nav again: the new route
    assert step.replans[-1]['kind'] == 'replace'
    assert math.isfinite(step.status(_traj(_fly(step, 2.2, 2.3)[0][1]))['waypoint'])
