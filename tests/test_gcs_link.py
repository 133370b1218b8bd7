"""The MAVLink ground-station link in a flying graph (``autoflight fly --mavlink``, nodes in this
process, lockstep): a pymavlink client over UDP sees heartbeat and telemetry consistent with the
plant, uploads a mission mid-flight that is then flown (the footpoint moves to the new route),
downloads it back identical, has bad missions refused while the old route goes on, commands a
mode that shows in mode_history, and has an unsigned command refused (signing on)."""
import json
import math
import os
import threading
import time

import pytest

os.environ['MAVLINK20'] = '1'      # the pymavlink client speaks MAVLink 2 (signing needs it)

from autoflight_common.geodesy import LocalFrame
from gcs_link_node.link import CUSTOM_MODES

pytestmark = pytest.mark.graph


ORIGIN = (48.25, 11.65)
PLAN = f"""name: north
airspeed_kt: 90
origin: {{lat_deg: {ORIGIN[0]}, lon_deg: {ORIGIN[1]}, alt_m: 0}}
waypoints:
  - {{north_m: 0, east_m: 0, alt_m: 1000}}
  - {{north_m: 9000, east_m: 0, alt_m: 1000}}
"""
NED = LocalFrame(ORIGIN[0], ORIGIN[1], 0.0)
KEY = bytes(range(1, 33))
T_CMD_S = 32.0          # the mode command, sim time
MAX_SIM_S = 40.0


def _wp(n, e, alt=1000.0):
    lat, lon, _ = NED.to_geodetic(n, e, 0.0)
    return (3, round(lat * 1e7), round(lon * 1e7), alt)     # MAV_FRAME_GLOBAL_RELATIVE_ALT


NEW_ROUTE = [_wp(1000.0, 0.0), _wp(1000.0, 5000.0)]


class Gcs(threading.Thread):
    """The ground station: a pymavlink client that runs the scenario against the flying graph."""

    def __init__(self):
        super().__init__(daemon=True)
        from pymavlink import mavutil
        self.conn = mavutil.mavlink_connection('udpin:127.0.0.1:0', source_system=255,
                                               source_component=190, dialect='ardupilotmega')
        self.conn.setup_signing(KEY, sign_outgoing=True)
        self.port = self.conn.port.getsockname()[1]
        self.mav = self.conn.mav
        self.t = -1.0                       # the latest simulated time seen [s]
        self.positions = []                 # (t, lat, lon, alt) of GLOBAL_POSITION_INT
        self.heartbeats = []
        self.texts = []
        self.r = {}
        self.error = None
        self.stop = False

    def recv(self, types=(), timeout_s=5.0, cond=None):
        end = time.monotonic() + timeout_s
        while time.monotonic() < end and not self.stop:
            m = self.conn.recv_match(blocking=True, timeout=0.05)
            if m is None:
                continue
            k = m.get_type()
            if k == 'GLOBAL_POSITION_INT':
                self.t = m.time_boot_ms * 1e-3
                self.positions.append((self.t, m.lat * 1e-7, m.lon * 1e-7, m.alt * 1e-3))
            elif k == 'HEARTBEAT':
                self.heartbeats.append((self.t, m))
            elif k == 'STATUSTEXT':
                self.texts.append(m.text)
            if k in types and (cond is None or cond(m)):
                return m
        return None

    def until(self, t_s):
        while self.t < t_s and not self.stop:
            self.recv(timeout_s=0.2)

    def upload(self, items):
        from pymavlink.dialects.v20 import ardupilotmega as M
        self.mav.mission_count_send(1, 1, len(items), M.MAV_MISSION_TYPE_MISSION)
        while True:
            m = self.recv(('MISSION_REQUEST_INT', 'MISSION_ACK'), 10.0)
            if m is None or m.get_type() == 'MISSION_ACK':
                return m
            f, x, y, z = items[m.seq]
            self.mav.mission_item_int_send(1, 1, m.seq, f, M.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0,
                                           0, 0, x, y, z, M.MAV_MISSION_TYPE_MISSION)

    def download(self):
        from pymavlink.dialects.v20 import ardupilotmega as M
        self.mav.mission_request_list_send(1, 1, M.MAV_MISSION_TYPE_MISSION)
        n = self.recv(('MISSION_COUNT',)).count
        out = []
        for seq in range(n):
            self.mav.mission_request_int_send(1, 1, seq, M.MAV_MISSION_TYPE_MISSION)
            m = self.recv(('MISSION_ITEM_INT',), cond=lambda m, s=seq: m.seq == s)
            out.append((m.frame, m.x, m.y, m.z))
        self.mav.mission_ack_send(1, 1, M.MAV_MISSION_ACCEPTED, M.MAV_MISSION_TYPE_MISSION)
        return out

    def run(self):
        try:
            self.scenario()
        except Exception as e:              # reported by the test
            self.error = f'{type(e).__name__}: {e}'

    def scenario(self):
        from pymavlink.dialects.v20 import ardupilotmega as M
        r = self.r
        self.until(1.0)
        r['initial'] = self.download()
        r['bad_one'] = self.upload(NEW_ROUTE[:1]).type                 # the link refuses
        r['bad_alt'] = self.upload([_wp(1000.0, 0.0, 20000.0), NEW_ROUTE[1]]).type  # traj_gen
        r['t_bad'] = self.t
        self.until(4.0)
        r['t_upload'] = self.t
        r['good'] = self.upload(NEW_ROUTE).type
        r['t_accepted'] = self.t
        r['download'] = self.download()
        self.until(T_CMD_S)
        self.mav.signing.sign_outgoing = False                           # unsigned: refused
        self.mav.command_long_send(1, 1, M.MAV_CMD_CONDITION_YAW, 0, 180.0, 0, 0, 0, 0, 0, 0)
        r['unsigned_ack'] = self.recv(('COMMAND_ACK',), 1.0)
        self.mav.signing.sign_outgoing = True
        r['t_cmd'] = self.t
        self.mav.command_long_send(1, 1, M.MAV_CMD_CONDITION_YAW, 0, 90.0, 0, 0, 0, 0, 0, 0)
        r['signed_ack'] = self.recv(('COMMAND_ACK',), 5.0).result
        m = self.recv(('HEARTBEAT',), 10.0, cond=lambda m: m.custom_mode == CUSTOM_MODES['heading_hold'])
        r['hb_mode'] = None if m is None else m.custom_mode
        while not self.stop:
            self.recv(timeout_s=0.2)


def test_ground_station_link_in_flight(tmp_path, monkeypatch):
    from pymavlink.dialects.v20 import ardupilotmega as M
    from autoflight_bringup.fly_experiment import run_fly
    plan = tmp_path / 'north.yaml'
    plan.write_text(PLAN)
    key = tmp_path / 'key'
    key.write_text(KEY.hex())
    gcs = Gcs()
    gcs.start()
    try:
        res = run_fly(str(plan), str(tmp_path / 'out'), nodes='single', max_sim_s=MAX_SIM_S,
                      record=False, plots=False,
                      mavlink={'port': 0, 'target': f'127.0.0.1:{gcs.port}', 'key_file': str(key)})
    finally:
        gcs.stop = True
        gcs.join(10.0)
        gcs.conn.close()
    assert gcs.error is None, gcs.error
    r = gcs.r
    # heartbeat: a fixed wing, generic autopilot, waypoint_nav then heading_hold
    hb = next(m for t, m in gcs.heartbeats if t >= 1.0)      # (at t = 0: standby, no mode yet)
    assert hb.type == M.MAV_TYPE_FIXED_WING and hb.autopilot == M.MAV_AUTOPILOT_GENERIC
    assert hb.base_mode & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED and hb.custom_mode == CUSTOM_MODES['waypoint_nav']
    assert r['hb_mode'] == CUSTOM_MODES['heading_hold']
    # positions consistent with the plant's: the timeseries (odometry) at the same stamps
    import csv
    with open(tmp_path / 'out' / 'timeseries.csv') as f:
        rows = [{k: float(v) for k, v in row.items() if k in ('t_s', 'north_m', 'east_m', 'alt_m',
                                                                'ref_east_m')}
                for row in csv.DictReader(f)]
    by_t = {round(row['t_s'], 2): row for row in rows}
    checked = 0
    for t, lat, lon, alt in gcs.positions:
        row = by_t.get(round(t, 2))
        if row is None:
            continue
        n, e, _ = NED.to_ned(lat, lon, 0.0)
        # /plant/fix comes at 10 Hz: at most 0.1 s (5 m) older than the odometry's stamp
        assert math.hypot(n - row['north_m'], e - row['east_m']) < 6.0, (t, n, e, row)
        assert abs(alt - row['alt_m']) < 1.0
        checked += 1
    assert checked > 20
    # the initial mission is the plan's; bad missions refused, the old route going on
    import yaml
    from traj_gen_node import mission
    from gcs_link_node.link import home_item
    home, items = mission.plan_to_items(yaml.safe_load(PLAN))
    items = [home_item(home)] + list(items)           # item 0: home (ArduPilot's numbering)
    assert [(f, x, y) for f, x, y, _ in r['initial']] == [
        (it.frame, round(it.x * 1e7), round(it.y * 1e7)) for it in items]
    assert [z for *_, z in r['initial']] == pytest.approx([it.z for it in items])
    assert r['bad_one'] == M.MAV_MISSION_INVALID and r['bad_alt'] == M.MAV_MISSION_INVALID
    assert sum(t.startswith('mission refused') for t in gcs.texts) >= 2, gcs.texts
    # the good one accepted, flown (the footpoint leaves the old route east = 0), downloaded
    # back identical
    assert r['good'] == M.MAV_MISSION_ACCEPTED
    assert r['download'] == NEW_ROUTE
    before = [row['ref_east_m'] for row in rows if row['t_s'] < r['t_upload']]
    after = [row['ref_east_m'] for row in rows if r['t_accepted'] + 1.0 < row['t_s'] < r['t_cmd']]
    assert before and max(abs(x) for x in before) < 1e-3
    assert after and max(after) > 100.0
    # the mode command: one heading hold (the unsigned one refused, not acknowledged)
    assert r['unsigned_ack'] is None
    assert r['signed_ack'] == M.MAV_RESULT_ACCEPTED
    assert any('refused unsigned' in t for t in gcs.texts)
    with open(tmp_path / 'out' / 'metrics.json') as f:
        hist = json.load(f)['mode_history']
    holds = [h for h in hist if h['mode'] == 'heading_hold']
    assert len(holds) == 1 and holds[0]['t_s'] >= T_CMD_S, hist
    assert res['sim_time_s'] >= MAX_SIM_S - 1.0


def test_bad_mavlink_options_exit_2_in_one_line(tmp_path, capsys):
    from autoflight_bringup.cli import main
    plan = tmp_path / 'north.yaml'
    plan.write_text(PLAN)
    out = tmp_path / 'out'
    assert main(['fly', str(plan), '--nodes', 'none', '--mavlink', '--out', str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ['autoflight: error: --mavlink needs the node graph (--nodes processes|single), '
                   'not --nodes none']
    assert main(['fly', str(plan), '--mavlink', '--mavlink-target', 'nowhere', '--mavlink-key',
                 str(tmp_path / 'nokey'), '--mavlink-rate', 'atitude=5', '--out', str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'HOST:PORT' in err[0] and 'nokey' in err[0]
    assert 'did you mean attitude' in err[0]
    assert main(['fly', str(plan), '--mavlink-port', '5', '--out', str(out)]) == 2
    assert 'without --mavlink' in capsys.readouterr().err
    assert not out.exists()
