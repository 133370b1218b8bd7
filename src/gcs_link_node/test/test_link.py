"""The ground-station link's core (no ROS) against a real pymavlink client over UDP on
localhost: telemetry, the mission protocol (upload, download, refusal, clear, set current,
time-outs), commands and signing."""
import math
import os
import sys
import time

import numpy as np

os.environ['MAVLINK20'] = '1'      # the pymavlink client speaks MAVLink 2 (signing needs it)
import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as M

from autoflight_common import frames
from autoflight_common.state import AircraftState, AirData
from gcs_link_node.link import (CUSTOM_MODES, GcsLink, LinkConfig, LinkError, load_key,
                                parse_host_port)
from traj_gen_node.mission import Home

sys.path.insert(0, os.path.dirname(__file__))

HOME = Home(48.25, 11.65, 500.0)


class Client:
    """A pymavlink GCS on an ephemeral localhost port."""

    def __init__(self, key=None):
        self.conn = mavutil.mavlink_connection('udpin:127.0.0.1:0', source_system=255,
                                               source_component=190, dialect='ardupilotmega')
        self.port = self.conn.port.getsockname()[1]
        if key is not None:
            self.conn.setup_signing(key, sign_outgoing=True)
        self.mav = self.conn.mav
        self.seen = []                   # every message received (recv_match drops the others)

    def recv(self, types=None, timeout=0.01):
        m = self.conn.recv_match(blocking=True, timeout=timeout)
        if m is None:
            return None
        self.seen.append(m)
        if types is None or m.get_type() in ([types] if isinstance(types, str) else types):
            return m
        return None

    def texts(self):
        """The STATUSTEXTs received, chunks (same id) joined."""
        out, by_id = [], {}
        for m in self.seen:
            if m.get_type() != 'STATUSTEXT':
                continue
            if m.id == 0:
                out.append(m.text)
            elif m.id in by_id:
                out[by_id[m.id]] += m.text
            else:
                by_id[m.id] = len(out)
                out.append(m.text)
        return out

    def close(self):
        self.conn.close()


@pytest.fixture
def rig():
    made = []

    def make(key=None, client_key=None, wall=time.monotonic, **kw):
        c = Client(client_key)
        requests, plans = [], []
        link = GcsLink(LinkConfig(port=0, target=('127.0.0.1', c.port), key=key, **kw), HOME,
                       request_mode=requests.append,
                       request_plan=lambda rid, plan: plans.append((rid, plan)), wall=wall)
        made.append((c, link))
        return c, link, requests, plans
    yield make
    for c, link in made:
        c.close()
        link.close()


def pump(link, client, types, timeout_s=3.0, cond=None):
    """Poll the link and read the client until a message of ``types`` (matching cond) comes."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        link.poll()
        m = client.recv(types)
        if m is not None and (cond is None or cond(m)):
            return m
    return None


def hello(link, client):
    """The client learns the link's address from its telemetry (as a GCS does)."""
    link.t_s = 0.0
    link.tick(0.0)
    assert pump(link, client, 'HEARTBEAT') is not None


def feed(link, t=10.0, pos=(1000.0, -200.0, -1234.5), vel=(50.0, 5.0, -2.0),
         euler=(math.radians(30.0), math.radians(3.0), math.radians(-10.0))):
    q = frames.quat_from_euler(*euler)
    link.update_state(AircraftState(t, np.array(pos), np.array(vel), np.array(q),
                                    np.array([0.01, 0.02, -0.03]), np.array([0.0, 0.0, -9.8])))
    link.update_air(AirData(t, 51.0, 47.0, 0.05, 0.0, 1500.0, 87000.0, 1.05, 280.0),
                    (3.0, -4.0, 0.0))
    lat, lon, _ = frames_geo(pos)
    link.update_fix(lat, lon, -pos[2])
    link.update_throttle(0.62)


def frames_geo(pos):
    from autoflight_common.geodesy import LocalFrame
    return LocalFrame(HOME.lat_deg, HOME.lon_deg, 0.0).to_geodetic(pos[0], pos[1], 0.0)


def test_telemetry_units_and_heartbeat(rig):
    c, link, _, _ = rig()
    feed(link)
    from autoflight_common.modes import ModeCommand
    link.update_mode(ModeCommand('heading_hold', 0.5, 1234.5, 46.3))
    link.tick(10.0)
    got = {}
    end = time.monotonic() + 3.0
    want = {'HEARTBEAT', 'SYS_STATUS', 'GPS_RAW_INT', 'GLOBAL_POSITION_INT', 'ATTITUDE', 'VFR_HUD',
            'HOME_POSITION', 'WIND', 'MISSION_CURRENT'}
    while time.monotonic() < end and not want <= set(got):
        m = c.recv(timeout=0.05)
        if m is not None:
            got[m.get_type()] = m
    assert want <= set(got), sorted(want - set(got))
    hb = got['HEARTBEAT']
    assert hb.type == M.MAV_TYPE_FIXED_WING and hb.autopilot == M.MAV_AUTOPILOT_GENERIC
    assert hb.base_mode & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert hb.custom_mode == CUSTOM_MODES['heading_hold'] and hb.get_srcSystem() == 1
    lat, lon, _ = frames_geo((1000.0, -200.0, 0.0))
    gp = got['GLOBAL_POSITION_INT']
    assert gp.lat == round(lat * 1e7) and gp.lon == round(lon * 1e7)
    assert gp.alt == 1234500 and gp.relative_alt == 734500
    assert (gp.vx, gp.vy, gp.vz) == (5000, 500, -200) and gp.hdg == 3000
    assert gp.time_boot_ms == 10000
    att = got['ATTITUDE']
    assert att.roll == pytest.approx(math.radians(-10.0), abs=1e-6)
    assert att.yaw == pytest.approx(math.radians(30.0), abs=1e-6)
    hud = got['VFR_HUD']
    assert hud.airspeed == pytest.approx(47.0) and hud.throttle == 62 and hud.heading == 30
    assert hud.alt == pytest.approx(1234.5) and hud.climb == pytest.approx(2.0)
    assert hud.groundspeed == pytest.approx(math.hypot(50.0, 5.0), rel=1e-6)
    w = got['WIND']     # from (3, -4) m/s blowing north-west: from the south-east
    assert w.speed == pytest.approx(5.0) and w.direction == pytest.approx(
        math.degrees(math.atan2(4.0, -3.0)) % 360.0, abs=1e-3)
    assert got['HOME_POSITION'].altitude == 500000
    assert got['GPS_RAW_INT'].alt == 1234500 and got['GPS_RAW_INT'].fix_type == 3
    # rates: nothing more is due 0.05 s later, the attitude (10 Hz) 0.1 s later
    link.tick(10.05)
    link.tick(10.1)
    types = []
    end = time.monotonic() + 0.3
    while time.monotonic() < end:
        m = c.recv(timeout=0.05)
        if m is not None:
            types.append(m.get_type())
    assert types == ['ATTITUDE']


def test_nav_controller_output(rig):
    from autoflight_common.state import TrajectoryData
    c, link, _, _ = rig()
    feed(link)
    td = TrajectoryData(10.0, 0.0, 12.5, -3.25, 0.0, 0.0, 0.0, math.radians(80.0), 0.0, 0.0, 0.0,
                        0.0, 0.0, 0.0, np.array([1000.0, -210.0, -1237.0]))
    link.update_traj(td)
    link.tick(10.0)
    m = pump(link, c, 'NAV_CONTROLLER_OUTPUT')
    assert m.xtrack_error == pytest.approx(12.5) and m.alt_error == pytest.approx(-3.25)
    assert m.nav_bearing == 80


def upload(link, c, items, timeout_s=3.0):
    """The GCS side of a mission upload; returns the MISSION_ACK (None: none came)."""
    c.mav.mission_count_send(1, 1, len(items), M.MAV_MISSION_TYPE_MISSION)
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        link.poll()
        m = c.recv(['MISSION_REQUEST_INT', 'MISSION_REQUEST', 'MISSION_ACK'])
        if m is None:
            continue
        if m.get_type() == 'MISSION_ACK':
            return m
        it = items[m.seq]
        c.mav.mission_item_int_send(1, 1, m.seq, it[0], M.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, 0,
                                    it[1], it[2], it[3], M.MAV_MISSION_TYPE_MISSION)
    return None


def download(link, c):
    c.mav.mission_request_list_send(1, 1, M.MAV_MISSION_TYPE_MISSION)
    cnt = pump(link, c, 'MISSION_COUNT')
    out = []
    for seq in range(cnt.count):
        c.mav.mission_request_int_send(1, 1, seq, M.MAV_MISSION_TYPE_MISSION)
        m = pump(link, c, 'MISSION_ITEM_INT', cond=lambda m, s=seq: m.seq == s)
        out.append((m.frame, m.x, m.y, m.z))
    c.mav.mission_ack_send(1, 1, M.MAV_MISSION_ACCEPTED, M.MAV_MISSION_TYPE_MISSION)
    return out


WPS = [(M.MAV_FRAME_GLOBAL_RELATIVE_ALT, 482600000, 116500000, 500.0),
       (M.MAV_FRAME_GLOBAL_RELATIVE_ALT, 482700000, 116600000, 550.0),
       (M.MAV_FRAME_GLOBAL_RELATIVE_ALT, 482600000, 116700000, 600.0)]


def test_upload_accepted_after_traj_gen_then_download_identical(rig):
    c, link, _, plans = rig()
    hello(link, c)
    c.mav.mission_count_send(1, 1, len(WPS), M.MAV_MISSION_TYPE_MISSION)
    # the items, one request each; no MISSION_ACK before traj_gen has answered
    for seq in range(len(WPS)):
        r = pump(link, c, 'MISSION_REQUEST_INT')
        assert r.seq == seq
        it = WPS[seq]
        c.mav.mission_item_int_send(1, 1, seq, it[0], M.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, 0,
                                    it[1], it[2], it[3], M.MAV_MISSION_TYPE_MISSION)
    assert pump(link, c, 'MISSION_ACK', timeout_s=0.3) is None
    (rid, plan), = plans
    from traj_gen_node.plan import parse_plan
    fp = parse_plan(plan)                   # what traj_gen validates
    assert (fp.origin.lat_deg, fp.origin.lon_deg) == (HOME.lat_deg, HOME.lon_deg)
    assert [w.alt_m for w in fp.waypoints] == pytest.approx([1000.0, 1050.0, 1100.0])
    link.on_plan_ack({'id': rid, 'accepted': True, 'reasons': [], 'warnings': []})
    ack = pump(link, c, 'MISSION_ACK')
    assert ack.type == M.MAV_MISSION_ACCEPTED
    assert download(link, c) == [(f, x, y, z) for f, x, y, z in WPS]


def test_bad_mission_refused_with_reasons_old_kept(rig):
    c, link, _, plans = rig()
    hello(link, c)
    assert upload(link, c, WPS[:1]).type == M.MAV_MISSION_INVALID     # one waypoint
    assert any(t.startswith('mission refused') for t in c.texts())
    assert plans == [] and download(link, c) == []
    # traj_gen refuses: MISSION_ACK error with its reasons; the old mission stays
    ack = []
    c.mav.mission_count_send(1, 1, 2, M.MAV_MISSION_TYPE_MISSION)
    for seq in range(2):
        pump(link, c, 'MISSION_REQUEST_INT')
        it = WPS[seq]
        c.mav.mission_item_int_send(1, 1, seq, it[0], M.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, 0,
                                    it[1], it[2], it[3], M.MAV_MISSION_TYPE_MISSION)
    end = time.monotonic() + 2
    while not plans and time.monotonic() < end:
        link.poll()
    link.on_plan_ack({'id': plans[-1][0], 'accepted': False,
                      'reasons': ['waypoints[1].alt_m: 9999 above the ceiling']})
    ack = pump(link, c, 'MISSION_ACK')
    assert ack.type == M.MAV_MISSION_INVALID
    assert any('ceiling' in t for t in c.texts())
    assert download(link, c) == []


def test_upload_times_out_with_retries():
    now = [0.0]
    c = Client()
    link = GcsLink(LinkConfig(port=0, target=('127.0.0.1', c.port)), HOME, wall=lambda: now[0])
    try:
        hello(link, c)
        c.mav.mission_count_send(1, 1, 2, M.MAV_MISSION_TYPE_MISSION)
        asks = []
        for _ in range(7):
            r = pump(link, c, ['MISSION_REQUEST_INT', 'MISSION_ACK'], timeout_s=1.0)
            asks.append(r.get_type())
            if r.get_type() == 'MISSION_ACK':
                assert r.type == M.MAV_MISSION_OPERATION_CANCELLED
                break
            now[0] += 1.6                   # the GCS never answers
        assert asks == ['MISSION_REQUEST_INT'] * 6 + ['MISSION_ACK']
    finally:
        c.close()
        link.close()


def test_mode_commands_and_acks(rig):
    c, link, requests, _ = rig()
    hello(link, c)
    feed(link)

    def cmd(command, *p):
        p = list(p) + [0.0] * (7 - len(p))
        c.mav.command_long_send(1, 1, command, 0, *p)
        return pump(link, c, 'COMMAND_ACK', cond=lambda m: m.command == command)

    assert cmd(M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
               CUSTOM_MODES['altitude_hold']).result == M.MAV_RESULT_ACCEPTED
    assert requests[-1] == {'mode': 'altitude_hold'}
    assert cmd(M.MAV_CMD_CONDITION_YAW, 270.0).result == M.MAV_RESULT_ACCEPTED
    assert requests[-1] == {'mode': 'heading_hold', 'heading_deg': 270.0}
    link.mode = 'heading_hold'
    assert cmd(M.MAV_CMD_DO_CHANGE_SPEED, 0, 51.4444).result == M.MAV_RESULT_ACCEPTED
    assert requests[-1]['mode'] == 'heading_hold'
    assert requests[-1]['airspeed_kt'] == pytest.approx(100.0, abs=1e-3)
    assert cmd(M.MAV_CMD_DO_CHANGE_ALTITUDE, 1200.0, M.MAV_FRAME_GLOBAL).result == M.MAV_RESULT_ACCEPTED
    assert requests[-1] == {'mode': 'flight_level_change', 'alt_m': 1200.0}
    assert cmd(M.MAV_CMD_NAV_LOITER_UNLIM).result == M.MAV_RESULT_ACCEPTED
    assert requests[-1] == {'mode': 'loiter_hold'}
    assert cmd(M.MAV_CMD_MISSION_START).result == M.MAV_RESULT_ACCEPTED
    assert requests[-1] == {'mode': 'waypoint_nav'}
    n = len(requests)
    assert cmd(M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 42).result == M.MAV_RESULT_DENIED
    assert cmd(M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
               CUSTOM_MODES['failsafe_plant']).result == M.MAV_RESULT_DENIED
    assert cmd(M.MAV_CMD_DO_CHANGE_SPEED, 0, -3.0).result == M.MAV_RESULT_DENIED
    assert cmd(M.MAV_CMD_DO_FLIGHTTERMINATION, 1).result == M.MAV_RESULT_UNSUPPORTED
    assert cmd(M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION).result == M.MAV_RESULT_ACCEPTED
    v = pump(link, c, 'AUTOPILOT_VERSION')
    assert v.capabilities & M.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    assert len(requests) == n
    assert any('FLIGHTTERMINATION not supported' in t for t in c.texts())
    # SET_MODE (MAVProxy's ``mode CRUISE``: ArduPlane's numbers where they fit)
    c.mav.set_mode_send(1, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 7)
    end = time.monotonic() + 2
    while len(requests) == n and time.monotonic() < end:
        link.poll()
    assert requests[-1] == {'mode': 'heading_hold'}
    # a refusal by system automation comes back as a STATUSTEXT
    link.on_mode_event({'t_s': 3.0, 'request': {'mode': 'loiter_hold'}, 'reason': 'trajectory data invalid'})
    assert pump(link, c, 'STATUSTEXT', cond=lambda m: 'trajectory data invalid' in m.text)
    # COMMAND_INT: altitude relative to home
    c.mav.command_int_send(1, 1, M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_CMD_DO_CHANGE_ALTITUDE,
                           0, 0, 300.0, 0, 0, 0, 0, 0, 0)
    assert pump(link, c, 'COMMAND_ACK').result == M.MAV_RESULT_ACCEPTED
    assert requests[-1] == {'mode': 'flight_level_change', 'alt_m': 800.0}


def test_return_to_origin_is_a_plan_then_waypoint_nav(rig):
    c, link, requests, plans = rig()
    hello(link, c)
    feed(link)
    link.mode = 'heading_hold'
    c.mav.command_long_send(1, 1, M.MAV_CMD_NAV_RETURN_TO_LAUNCH, 0, 0, 0, 0, 0, 0, 0, 0)
    end = time.monotonic() + 2
    while not plans and time.monotonic() < end:
        link.poll()
    (rid, plan), = plans
    assert plan['waypoints'][-1]['type'] == 'loiter'
    assert (plan['waypoints'][-1]['north_m'], plan['waypoints'][-1]['east_m']) == (0.0, 0.0)
    from traj_gen_node.plan import parse_plan
    parse_plan(plan)                        # a valid plan
    link.on_plan_ack({'id': rid, 'accepted': True})
    assert pump(link, c, 'COMMAND_ACK').result == M.MAV_RESULT_ACCEPTED
    assert requests[-1] == {'mode': 'waypoint_nav'}
    # ``mode RTL`` (custom mode 11) is the return too
    c.mav.command_long_send(1, 1, M.MAV_CMD_DO_SET_MODE, 0, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                            11, 0, 0, 0, 0, 0)
    end = time.monotonic() + 2
    while len(plans) < 2 and time.monotonic() < end:
        link.poll()
    assert plans[-1][1]['name'] == 'return_to_origin'


def test_signing_refuses_unsigned_and_wrong_key(rig, tmp_path):
    key = bytes(range(32))
    c, link, requests, _ = rig(key=key, client_key=key)
    hello(link, c)
    c.mav.command_long_send(1, 1, M.MAV_CMD_NAV_LOITER_UNLIM, 0, 0, 0, 0, 0, 0, 0, 0)
    assert pump(link, c, 'COMMAND_ACK').result == M.MAV_RESULT_ACCEPTED
    assert link.refused == 0 and len(requests) == 1
    c.mav.signing.sign_outgoing = False                 # unsigned
    c.mav.command_long_send(1, 1, M.MAV_CMD_NAV_LOITER_UNLIM, 0, 0, 0, 0, 0, 0, 0, 0)
    c.mav.mission_count_send(1, 1, 2, M.MAV_MISSION_TYPE_MISSION)
    assert pump(link, c, ['COMMAND_ACK', 'MISSION_REQUEST_INT'], timeout_s=0.5) is None
    assert link.refused == 2 and len(requests) == 1
    c.mav.signing.sign_outgoing = True
    c.mav.signing.secret_key = bytes(32)                # the wrong key
    c.mav.command_long_send(1, 1, M.MAV_CMD_NAV_LOITER_UNLIM, 0, 0, 0, 0, 0, 0, 0, 0)
    assert pump(link, c, 'COMMAND_ACK', timeout_s=0.5) is None
    assert link.refused == 3 and len(requests) == 1
    # a download (read-only) works unsigned
    c.mav.signing.sign_outgoing = False
    c.mav.signing.secret_key = key           # (to read the link's signed answers)
    c.mav.mission_request_list_send(1, 1, M.MAV_MISSION_TYPE_MISSION)
    assert pump(link, c, 'MISSION_COUNT') is not None
    # the key files
    (tmp_path / 'hex').write_text(key.hex() + '\n')
    (tmp_path / 'bin').write_bytes(key)
    (tmp_path / 'pass').write_text('secret phrase\n')
    import hashlib
    assert load_key(tmp_path / 'hex') == key == load_key(tmp_path / 'bin')
    assert load_key(tmp_path / 'pass') == hashlib.sha256(b'secret phrase').digest()
    with pytest.raises(LinkError, match='missing'):
        load_key(tmp_path / 'missing')


def test_clear_and_set_current(rig):
    c, link, requests, plans = rig()
    hello(link, c)
    c.mav.mission_count_send(1, 1, len(WPS), M.MAV_MISSION_TYPE_MISSION)
    for seq in range(len(WPS)):
        pump(link, c, 'MISSION_REQUEST_INT')
        it = WPS[seq]
        c.mav.mission_item_int_send(1, 1, seq, it[0], M.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, 0,
                                    it[1], it[2], it[3], M.MAV_MISSION_TYPE_MISSION)
    end = time.monotonic() + 2
    while not plans and time.monotonic() < end:
        link.poll()
    link.on_plan_ack({'id': plans[-1][0], 'accepted': True})
    assert pump(link, c, 'MISSION_ACK').type == M.MAV_MISSION_ACCEPTED
    c.mav.mission_set_current_send(1, 1, 1)
    end = time.monotonic() + 2
    while len(plans) < 2 and time.monotonic() < end:
        link.poll()
    assert len(plans[-1][1]['waypoints']) == 2           # from item 1 on
    link.on_plan_ack({'id': plans[-1][0], 'accepted': True})
    assert pump(link, c, 'MISSION_CURRENT', cond=lambda m: m.seq == 1) is not None
    c.mav.mission_clear_all_send(1, 1, M.MAV_MISSION_TYPE_MISSION)
    assert pump(link, c, 'MISSION_ACK').type == M.MAV_MISSION_ACCEPTED
    assert requests[-1] == {'mode': 'loiter_hold'}
    assert download(link, c) == []


def test_bad_setup_is_one_line():
    with pytest.raises(LinkError, match='not local'):
        GcsLink(LinkConfig(port=0, bind='8.8.8.8'), HOME)
    with pytest.raises(LinkError, match='HOST:PORT'):
        parse_host_port('localhost')
    assert parse_host_port('127.0.0.1:14550') == ('127.0.0.1', 14550)
    a = GcsLink(LinkConfig(port=0), HOME)
    try:
        with pytest.raises(LinkError, match='cannot listen'):
            GcsLink(LinkConfig(port=a.port), HOME)
    finally:
        a.close()


def test_item_0_at_home_is_home_not_a_waypoint(rig):
    """MAVProxy and Mission Planner upload ArduPilot's home as item 0 (at home's position and
    elevation): it is home, the waypoints are the items from 1 on; a download gives it back."""
    c, link, _, plans = rig()
    hello(link, c)
    home = (M.MAV_FRAME_GLOBAL, round(HOME.lat_deg * 1e7), round(HOME.lon_deg * 1e7), HOME.alt_m)
    assert upload(link, c, [home] + WPS, timeout_s=0.5) is None     # (traj_gen answers first)
    (rid, plan), = plans
    from traj_gen_node.plan import parse_plan
    assert [w.alt_m for w in parse_plan(plan).waypoints] == pytest.approx([1000.0, 1050.0, 1100.0])
    link.on_plan_ack({'id': rid, 'accepted': True, 'reasons': [], 'warnings': []})
    assert pump(link, c, 'MISSION_ACK').type == M.MAV_MISSION_ACCEPTED
    assert download(link, c) == [home] + WPS
