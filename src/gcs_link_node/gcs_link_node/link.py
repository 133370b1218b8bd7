"""The MAVLink 2 ground-station link (ROS-free core of gcs_link_node; pymavlink).

::

    link = GcsLink(LinkConfig(port=14551, target=('127.0.0.1', 14550)), home,
                   request_mode=..., request_plan=...)
    link.update_state(state); link.update_air(air, wind_ned); link.update_fix(lat, lon, alt)
    link.update_traj(td); link.update_mode(mode_cmd); link.on_mode_event(event)
    link.on_plan_ack(ack)        # traj_gen's answer to a plan request
    link.tick(t_sim_s)           # the telemetry due at this simulated time
    link.poll()                  # receive and serve (missions, commands), time-outs (wall time)

One UDP socket, bound to ``bind`` (127.0.0.1 unless told otherwise) and ``port`` (0: any free
one), sends everything to ``target`` (the GCS, 127.0.0.1:14550 like SITL) and to every peer it
has heard from.  The telemetry is built from the data model (autoflight_common.state) on the
plant's simulated time; every MAVLink unit (degE7, mm, cdeg, cm/s) is converted here in
``_deg_e7``, ``_mm``, ``_cdeg``, ``_cm_s`` only.  The mission protocol and the commands are
served as a vehicle (docs/ground_station.md); a mission becomes a flight plan through
``traj_gen_node.mission`` (items_to_plan / plan_to_items) and is flown only when traj_gen has
accepted it (``on_plan_ack``).  With a signing key, a command or mission message that is not
signed with it is refused and counted (``refused``).
"""
import hashlib
import json
import math
import socket
import time
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autoflight_common import frames
from autoflight_common.modes import (GO_AROUND, TAKEOFF_LANDING_MODES, ALTITUDE_HOLD, DEAD_RECKONING, FAILSAFE_MODES, FAILSAFE_PLANT,
                                     FAILSAFE_TRAJECTORY, FLIGHT_LEVEL_CHANGE, HEADING_HOLD,
                                     LOITER_HOLD, MODES, STANDBY, WAYPOINT_NAV)
from autoflight_common.units import KT_TO_MPS

#: HEARTBEAT custom_mode of each auto-flight mode (docs/ground_station.md; a public contract):
#: ArduPlane's number of the mode that flies alike where there is one (so MAVProxy and QGC,
#: which read a fixed wing's custom modes as ArduPlane's, show STABILIZE, AUTO, FBWB, CRUISE,
#: LOITER and their ``mode AUTO`` ... commands work), numbers of our own above ArduPlane's else
CUSTOM_MODES = {STANDBY: 2, WAYPOINT_NAV: 10, ALTITUDE_HOLD: 6, HEADING_HOLD: 7,
                FLIGHT_LEVEL_CHANGE: 30, LOITER_HOLD: 12, FAILSAFE_TRAJECTORY: 31,
                FAILSAFE_PLANT: 32, DEAD_RECKONING: 33,
                # the takeoff and landing phases (project numbers, after the failsafes')
                **{m: 34 + i for i, m in enumerate(TAKEOFF_LANDING_MODES)}}
assert set(CUSTOM_MODES) == set(MODES)
MODE_OF_CUSTOM = {v: k for k, v in CUSTOM_MODES.items()}
#: the custom mode of a request only (ArduPlane's RTL): return to the origin (a route there)
RETURN_CUSTOM_MODE = 11

#: the telemetry groups and their default rates [Hz of simulated time]
RATES_HZ = {'heartbeat': 1.0, 'status': 1.0, 'position': 4.0, 'attitude': 10.0, 'hud': 4.0,
            'nav': 4.0, 'mission': 1.0, 'home': 0.2, 'wind': 1.0}

#: messages accepted unsigned when a key is set (they change nothing; everything else is refused)
UNSIGNED_OK = frozenset({mavlink.MAVLINK_MSG_ID_HEARTBEAT, mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_LIST,
                         mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_INT, mavlink.MAVLINK_MSG_ID_MISSION_REQUEST,
                         mavlink.MAVLINK_MSG_ID_MISSION_ACK, mavlink.MAVLINK_MSG_ID_RADIO_STATUS})

#: the mission protocol's time-out per item and retries (MAVLink mission protocol)
ITEM_TIMEOUT_S = 1.5
ITEM_RETRIES = 5
#: how long (wall time) traj_gen may take to answer a plan request
PLAN_ACK_TIMEOUT_S = 5.0
#: the addresses sent to: the target and the latest ground stations heard from
MAX_PEERS = 8
#: the refusals by signing are said at most once in this long (wall time; all are counted)
REFUSAL_TEXT_PERIOD_S = 5.0
#: MAVLink signing timestamps count 10 us since 2015-01-01 00:00 UTC
SIGNING_EPOCH_S = 1420070400

_NAV_COMMANDS = frozenset({mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_LOITER_UNLIM,
                           mavlink.MAV_CMD_NAV_LOITER_TURNS, mavlink.MAV_CMD_NAV_LOITER_TIME,
                           mavlink.MAV_CMD_NAV_LOITER_TO_ALT})


class LinkError(ValueError):
    """A link that cannot be set up (bad address, key file, port in use): one line."""


# --------------------------------------------------------------------------- MAVLink units
def _deg_e7(deg):
    return int(round(float(deg) * 1e7))


def _mm(m):
    return int(round(float(m) * 1000.0))


def _cm_s(mps):
    return int(round(float(mps) * 100.0))


def _cdeg(rad, wrap=True):
    d = math.degrees(float(rad))
    return int(round(d % 360.0 * 100.0)) % 36000 if wrap else int(round(d * 100.0))


def _deg360(rad):
    return math.degrees(float(rad)) % 360.0


def _clip(v, lo, hi):
    return max(lo, min(hi, v))


def _finite(*vs):
    return all(v is not None and math.isfinite(float(v)) for v in vs)


def parse_host_port(text, what='target'):
    """(host, port) of 'HOST:PORT' (LinkError naming ``what``)."""
    host, sep, port = str(text).rpartition(':')
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise LinkError(f'{what} must be HOST:PORT (e.g. 127.0.0.1:14550), got {text!r}')
    return host, int(port)


def load_key(path):
    """The 32-byte signing key of a key file: 64 hex digits, 32 raw bytes, or a passphrase
    (its SHA-256, as MAVProxy's ``signing setup PASSPHRASE``).  LinkError when unreadable/empty."""
    try:
        with open(path, 'rb') as f:
            data = f.read()
    except OSError as e:
        raise LinkError(f'mavlink key file {path}: {e.strerror or e}') from None
    text = data.strip()
    if len(text) == 64:
        try:
            return bytes.fromhex(text.decode('ascii'))
        except (UnicodeDecodeError, ValueError):
            pass
    if len(data) == 32 and not all(32 <= b < 127 for b in data):
        return data                        # a binary key
    if not text:
        raise LinkError(f'mavlink key file {path} is empty')
    return hashlib.sha256(text).digest()


@dataclass
class LinkConfig:
    port: int = 14551                      # the port listened on (0: any free one)
    bind: str = '127.0.0.1'                # the address listened on
    target: tuple = ('127.0.0.1', 14550)   # where telemetry goes (the GCS)
    system_id: int = 1
    component_id: int = mavlink.MAV_COMP_ID_AUTOPILOT1
    rates_hz: dict = field(default_factory=lambda: dict(RATES_HZ))
    key: bytes = None                      # the signing key (None: no signing)
    allow_remote: bool = False             # bind a non-local address


class _Out:
    """The file pymavlink writes to: every datagram to the target and the peers."""

    def __init__(self, link):
        self.link = link

    def write(self, buf):
        self.link._send_raw(bytes(buf))


class GcsLink:
    def __init__(self, cfg, home, request_mode=None, request_plan=None, mission=None,
                 mission_error=None, log=None, wall=time.monotonic):
        """``home``: traj_gen_node.mission.Home (the plan's origin); ``request_mode(dict)``:
        an operator mode request ({mode, heading_deg?, alt_m?, airspeed_kt?});
        ``request_plan(id, plan mapping)``: a route replacement for traj_gen; ``mission``:
        (Home, [MissionItem]) of the flown plan (the download before any upload), or None
        (``mission_error``: why)."""
        self.cfg = cfg
        self.home = home
        self.request_mode = request_mode or (lambda req: None)
        self.request_plan = request_plan or (lambda rid, plan: None)
        self.log = log or (lambda msg: None)
        self.wall = wall
        self._check_bind(cfg)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self.sock.bind((cfg.bind, int(cfg.port)))
        except OSError as e:
            self.sock.close()
            raise LinkError(f'mavlink: cannot listen on {cfg.bind}:{cfg.port}: '
                            f'{e.strerror or e}') from None
        self.sock.setblocking(False)
        self.port = self.sock.getsockname()[1]
        try:
            self.target = (socket.gethostbyname(cfg.target[0]), int(cfg.target[1]))
        except OSError:
            self.sock.close()
            raise LinkError(f'mavlink target host {cfg.target[0]!r} is not known') from None
        self.peers = [self.target]
        self.mav = mavlink.MAVLink(_Out(self), cfg.system_id, cfg.component_id)
        self.rx = mavlink.MAVLink(None, cfg.system_id, cfg.component_id)
        self.refused = 0                   # commands/mission messages refused by signing
        if cfg.key is not None:
            for m in (self.mav, self.rx):
                m.signing.secret_key = cfg.key
                m.signing.link_id = 0
                m.signing.timestamp = int((time.time() - SIGNING_EPOCH_S) * 1e5)
                m.signing.allow_unsigned_callback = self._allow_unsigned
            self.mav.signing.sign_outgoing = True
        self._refused_now = False
        self._refusal_said = -math.inf
        # the data model's latest values
        self.t_s = None
        self.state = self.air = self.wind = self.fix = self.traj = None
        self.throttle = None
        self.mode = None
        self.mode_cmd = None
        self.segment = {}
        # telemetry schedule
        self._next = {}
        self._boot_wall = wall()
        # missions
        self.mission = mission             # (Home, [MissionItem]) of the plan flown, or None
        self._mission_error = mission_error   # why the flown plan has no mission form
        self.current_base = 0              # MISSION_SET_CURRENT: items before it not flown
        self.waypoint = 0                  # the plan's next waypoint (traj_gen status)
        self._upload = None
        self._pending = {}                 # plan request id -> what to do with the answer
        self._next_id = 1
        self.counts = {'rx': 0, 'tx': 0, 'bad': 0}

    # ------------------------------------------------------------------ socket
    @staticmethod
    def _check_bind(cfg):
        try:
            addr = socket.gethostbyname(cfg.bind)
        except OSError:
            raise LinkError(f'mavlink bind address {cfg.bind!r} is not an address') from None
        if not addr.startswith('127.') and not cfg.allow_remote:
            raise LinkError(f'mavlink bind address {cfg.bind} is not local: refused unless '
                            'allowed (parameter allow_remote, --mavlink-bind)')

    def close(self):
        self.sock.close()

    def _send_raw(self, buf):
        for p in self.peers:
            try:
                self.sock.sendto(buf, p)
                self.counts['tx'] += 1
            except OSError:
                pass                       # nobody there (ICMP unreachable): telemetry is lossy

    def _allow_unsigned(self, mav, msg_id):
        if msg_id in UNSIGNED_OK:
            return True
        self.refused += 1
        self._refused_now = True
        return False

    def poll(self, max_datagrams=200):
        """Receive and serve what has come; the mission protocol's time-outs."""
        for _ in range(max_datagrams):
            try:
                data, addr = self.sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:
                break
            if addr not in self.peers:      # answer it too (the 7 latest besides the target)
                self.peers = [self.target] + [p for p in self.peers[1:]][-(MAX_PEERS - 2):] + [addr]
            self._on_datagram(data)
        self._timeouts()

    def _on_datagram(self, data):
        """One datagram (whole messages: as pymavlink's UDP link, parsed at once)."""
        rx = self.rx
        self._refused_now = False
        try:
            msgs = rx.parse_buffer(data) or []
        except mavlink.MAVError as e:
            rx.buf, rx.buf_index = bytearray(), 0        # the rest of this datagram is lost
            rx.expected_length = mavlink.HEADER_LEN_V1 + 2
            if self._refused_now:
                now = self.wall()
                if now - self._refusal_said >= REFUSAL_TEXT_PERIOD_S:     # not a flood
                    self._refusal_said = now
                    self.statustext(f'refused unsigned/badly signed message ({self.refused} '
                                    'so far)', mavlink.MAV_SEVERITY_WARNING)
            else:
                self.counts['bad'] += 1
                self.log(f'mavlink: bad message: {e}')
            return
        for msg in msgs:
            if msg.get_type() != 'BAD_DATA':
                self.counts['rx'] += 1
                self._dispatch(msg)

    def _for_us(self, msg):
        ts = getattr(msg, 'target_system', 0)
        return ts in (0, self.cfg.system_id)

    def _dispatch(self, msg):
        t = msg.get_type()
        if t == 'HEARTBEAT' or not self._for_us(msg):
            return
        fn = getattr(self, '_on_' + t.lower(), None)
        if fn is not None:
            fn(msg)

    # ------------------------------------------------------------------ data model in
    def update_state(self, state):
        """AircraftState (odometry): position, velocity, attitude, rates; its t_s."""
        self.state = state
        self.t_s = float(state.t_s)

    def update_air(self, air, wind_ned=None):
        self.air = air
        if wind_ned is not None:
            self.wind = tuple(float(w) for w in wind_ned)

    def update_wind(self, wind_ned):
        self.wind = tuple(float(w) for w in wind_ned)

    def update_fix(self, lat_deg, lon_deg, alt_m):
        self.fix = (float(lat_deg), float(lon_deg), float(alt_m))

    def update_traj(self, td, active=True):
        self.traj = (td, bool(active))

    def update_throttle(self, throttle):
        self.throttle = float(throttle)

    def update_mode(self, mode_cmd):
        """The mode command (autoflight_common.modes.ModeCommand) in force."""
        self.mode_cmd = mode_cmd
        self.mode = mode_cmd.mode

    def update_status(self, status):
        """traj_gen's status values ({'segment': .., 'waypoint': .., ...})."""
        self.segment = dict(status)
        try:
            self.waypoint = int(status.get('waypoint', self.waypoint))
        except (TypeError, ValueError):
            pass

    def on_mode_event(self, ev):
        """A transition {t_s, mode, previous, reason} or a rejected request {t_s, request,
        reason} of /autoflight/mode: a STATUSTEXT."""
        if 'request' in ev:
            self.statustext(f'refused: {ev.get("reason", "")}', mavlink.MAV_SEVERITY_WARNING)
            return
        mode = ev.get('mode', '')
        sev = mavlink.MAV_SEVERITY_CRITICAL if mode in FAILSAFE_MODES else mavlink.MAV_SEVERITY_NOTICE
        self.statustext(f'{ev.get("previous", "")} -> {mode}: {ev.get("reason", "")}', sev)
        if mode:
            self.mode = mode

    # ------------------------------------------------------------------ telemetry
    def due(self, t_s):
        """Some telemetry group is due at simulated time ``t_s`` (or time went back)."""
        for g, hz in self.cfg.rates_hz.items():
            if hz and hz > 0:
                d = self._next.get(g)
                if d is None or t_s >= d or t_s < d - 2.0 / hz:
                    return True
        return False

    def tick(self, t_s=None):
        """Send the telemetry groups due at simulated time ``t_s`` (default: the state's)."""
        t = self.t_s if t_s is None else float(t_s)
        if t is None:
            return
        for group, hz in self.cfg.rates_hz.items():
            if not hz or hz <= 0:
                continue
            due = self._next.get(group)
            if due is not None and t < due and t >= due - 2.0 / hz:
                continue
            self._next[group] = t + 1.0 / hz
            getattr(self, '_send_' + group)()

    def _time_boot_ms(self):
        return int(max(self.t_s or 0.0, 0.0) * 1000.0) & 0xFFFFFFFF

    def _send_heartbeat(self):
        mode = self.mode or STANDBY
        base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        if mode in (WAYPOINT_NAV, LOITER_HOLD):
            base |= mavlink.MAV_MODE_FLAG_AUTO_ENABLED | mavlink.MAV_MODE_FLAG_GUIDED_ENABLED
        if mode != STANDBY:
            base |= mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED
        status = mavlink.MAV_STATE_CRITICAL if mode in FAILSAFE_MODES else mavlink.MAV_STATE_ACTIVE
        self.mav.heartbeat_send(mavlink.MAV_TYPE_FIXED_WING, mavlink.MAV_AUTOPILOT_GENERIC, base,
                                CUSTOM_MODES.get(mode, 0), status)

    def _send_status(self):
        sensors = (mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
                   | mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
                   | mavlink.MAV_SYS_STATUS_SENSOR_DIFFERENTIAL_PRESSURE
                   | mavlink.MAV_SYS_STATUS_SENSOR_GPS | mavlink.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
                   | mavlink.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
                   | mavlink.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
                   | mavlink.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL)
        health = sensors
        mc = self.mode_cmd
        if mc is not None and not mc.plant_valid:
            health &= ~(mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO | mavlink.MAV_SYS_STATUS_SENSOR_GPS)
        if mc is not None and not mc.traj_valid:
            health &= ~mavlink.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
        self.mav.sys_status_send(sensors, sensors, health, 0, 65535, -1, -1, 0, 0, 0, 0, 0, 0)

    def _ground(self):
        """(ground speed [m/s], course [rad]) of the state."""
        v = self.state.vel_ned
        return math.hypot(float(v[0]), float(v[1])), math.atan2(float(v[1]), float(v[0]))

    def _send_position(self):
        if self.fix is None or self.state is None:
            return
        lat, lon, alt = self.fix
        if not _finite(lat, lon, alt):
            return
        gs, chi = self._ground()
        v = [float(x) for x in self.state.vel_ned]
        psi = self._euler()[0]
        t_us = int(max(self.t_s, 0.0) * 1e6)
        self.mav.gps_raw_int_send(t_us, mavlink.GPS_FIX_TYPE_3D_FIX, _deg_e7(lat), _deg_e7(lon),
                                  _mm(alt), 65535, 65535, _clip(_cm_s(gs), 0, 65534),
                                  _cdeg(chi), 255)
        self.mav.global_position_int_send(
            self._time_boot_ms(), _deg_e7(lat), _deg_e7(lon), _mm(alt), _mm(alt - self.home.alt_m),
            _clip(_cm_s(v[0]), -32767, 32767), _clip(_cm_s(v[1]), -32767, 32767),
            _clip(_cm_s(v[2]), -32767, 32767), _cdeg(psi))

    def _euler(self):
        st = self.state
        if st.euler is not None:
            return tuple(float(x) for x in st.euler)
        return frames.euler_from_quat(st.quat)

    def _send_attitude(self):
        if self.state is None:
            return
        psi, theta, phi = self._euler()
        p, q, r = (float(x) for x in self.state.omega_b)
        self.mav.attitude_send(self._time_boot_ms(), phi, theta, psi, p, q, r)

    def _send_hud(self):
        if self.state is None:
            return
        gs, _ = self._ground()
        cas = float(self.air.cas_mps) if self.air is not None else math.nan
        thr = self.throttle if self.throttle is not None and math.isfinite(self.throttle) else 0.0
        self.mav.vfr_hud_send(cas if math.isfinite(cas) else 0.0, gs,
                              int(round(_deg360(self._euler()[0]))) % 360,
                              int(_clip(round(thr * 100.0), 0, 100)),
                              -float(self.state.pos_ned[2]), -float(self.state.vel_ned[2]))

    def _send_nav(self):
        if self.traj is None or self.state is None:
            return
        td, active = self.traj
        if not active or not _finite(td.dy, td.dz, td.chi_T):
            return
        psi, theta, phi = self._euler()
        wp = self._next_wp_ned()
        dist = 0.0
        brg = td.chi_T
        if wp is not None:
            dn, de = wp[0] - float(self.state.pos_ned[0]), wp[1] - float(self.state.pos_ned[1])
            dist, brg = math.hypot(dn, de), math.atan2(de, dn)
        aspd_err = 0.0
        mc = self.mode_cmd
        if mc is not None and mc.airspeed_mps is not None and self.air is not None:
            aspd_err = float(mc.airspeed_mps) - float(self.air.cas_mps)
        self.mav.nav_controller_output_send(
            math.degrees(phi), math.degrees(theta), int(round(_deg360(td.chi_T))) % 360,
            int(round(_deg360(brg))) % 360, int(_clip(round(dist), 0, 65535)), float(td.dz),
            aspd_err, float(td.dy))

    def _nav_items(self):
        """[(seq, MissionItem)] of the mission's navigation items (one per plan waypoint; an
        item 0 that is home, the ArduPilot convention, is none)."""
        if self.mission is None:
            return []
        return [(i, it) for i, it in enumerate(self.mission[1]) if it.command in _NAV_COMMANDS
                and not (i == 0 and is_home_item(it, self.home))]

    def _current_seq(self):
        nav = self._nav_items()
        if not nav:
            return 0
        base = next((k for k, (i, _) in enumerate(nav) if i >= self.current_base), 0)
        k = min(base + max(self.waypoint, 0), len(nav) - 1)
        return nav[k][0]

    def _next_wp_ned(self):
        nav = self._nav_items()
        if not nav:
            return None
        it = self.mission[1][self._current_seq()]
        try:
            n, e, _ = self._ned_frame().to_ned(it.x, it.y, 0.0)
        except (TypeError, ValueError):
            return None
        return float(n), float(e)

    def _ned_frame(self):
        from autoflight_common.geodesy import LocalFrame
        return LocalFrame(self.home.lat_deg, self.home.lon_deg, 0.0)

    def _send_mission(self):
        n = len(self.mission[1]) if self.mission is not None else 0
        state = mavlink.MISSION_STATE_NO_MISSION if n == 0 else mavlink.MISSION_STATE_ACTIVE
        if n and self.segment.get('complete') in ('true', True):
            state = mavlink.MISSION_STATE_COMPLETE
        in_mission = 1 if self.mode == WAYPOINT_NAV else 2
        self.mav.mission_current_send(self._current_seq() if n else 0, n, state, in_mission)

    def _send_home(self):
        h = self.home
        self.mav.home_position_send(_deg_e7(h.lat_deg), _deg_e7(h.lon_deg), _mm(h.alt_m),
                                    0.0, 0.0, -float(h.alt_m), [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0)

    def _send_wind(self):
        if self.wind is None:
            return
        wn, we, wd = self.wind
        # direction: where the wind comes FROM [deg], speed horizontal, speed_z (up +)
        self.mav.wind_send(math.degrees(math.atan2(-we, -wn)) % 360.0, math.hypot(wn, we), -wd)

    def statustext(self, text, severity=mavlink.MAV_SEVERITY_INFO):
        """STATUSTEXT (50 characters a chunk; longer texts in chunks with one id)."""
        raw = str(text).encode('utf-8', 'replace')
        if len(raw) <= 50:
            self.mav.statustext_send(severity, raw)
            return
        self._text_id = (getattr(self, '_text_id', 0) % 65535) + 1
        for k in range(0, min(len(raw), 50 * 20), 50):
            self.mav.statustext_send(severity, raw[k:k + 50], self._text_id, k // 50)

    # ------------------------------------------------------------------ commands
    def _ack(self, msg, result, text=None):
        if text:
            sev = mavlink.MAV_SEVERITY_INFO if result == mavlink.MAV_RESULT_ACCEPTED \
                else mavlink.MAV_SEVERITY_WARNING
            self.statustext(text, sev)
        self.mav.command_ack_send(msg.command, result, 0, 0, msg.get_srcSystem(),
                                  msg.get_srcComponent())

    def _ack_or_text(self, msg, result, text):
        if msg is not None:
            self._ack(msg, result, text)
        else:
            self.statustext(text, mavlink.MAV_SEVERITY_INFO if result == mavlink.MAV_RESULT_ACCEPTED
                            else mavlink.MAV_SEVERITY_WARNING)

    def _on_command_long(self, msg):
        self._command(msg, (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5,
                            msg.param6, msg.param7), None)

    def _on_command_int(self, msg):
        self._command(msg, (msg.param1, msg.param2, msg.param3, msg.param4, msg.x * 1e-7,
                            msg.y * 1e-7, msg.z), msg.frame)

    def _alt_of(self, z, frame):
        """Altitude MSL [m] of a command's z in its frame (relative: above home)."""
        rel = (mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
        return float(z) + (self.home.alt_m if frame in rel else 0.0)

    def _command(self, msg, p, frame):
        c = msg.command
        M = mavlink
        try:
            if c == M.MAV_CMD_DO_SET_MODE:
                if not int(p[0]) & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
                    raise _Denied('DO_SET_MODE: only custom modes (base mode with CUSTOM_MODE_ENABLED)')
                if int(p[1]) == RETURN_CUSTOM_MODE:
                    self._return_to_origin(msg)
                    return                          # acknowledged when traj_gen has answered
                self._set_custom_mode(int(p[1]))
            elif c == M.MAV_CMD_NAV_LOITER_UNLIM:
                self._mode({'mode': LOITER_HOLD})
            elif c == M.MAV_CMD_DO_GO_AROUND:
                self._mode({'mode': GO_AROUND})     # (system automation: approach or flare only)
            elif c == M.MAV_CMD_MISSION_START:
                self._mode({'mode': WAYPOINT_NAV})
            elif c == M.MAV_CMD_NAV_RETURN_TO_LAUNCH:
                self._return_to_origin(msg)
                return                              # acknowledged when traj_gen has answered
            elif c == M.MAV_CMD_CONDITION_YAW:
                if not _finite(p[0]):
                    raise _Denied('CONDITION_YAW: param1 (heading, deg) must be a number')
                hdg = float(p[0]) if not p[3] else (_deg360(self._euler()[0]) + float(p[0]) *
                                                   (-1.0 if p[2] < 0 else 1.0))
                self._mode({'mode': HEADING_HOLD, 'heading_deg': hdg % 360.0})
            elif c == M.MAV_CMD_DO_CHANGE_SPEED:
                if int(p[0]) not in (0, 1) or not _finite(p[1]) or p[1] <= 0:
                    raise _Denied('DO_CHANGE_SPEED: param1 0 (airspeed) or 1 (ground speed), '
                                  'param2 > 0 m/s')
                self._mode({'mode': self._operator_mode(), 'airspeed_kt': float(p[1]) / KT_TO_MPS})
            elif c == M.MAV_CMD_DO_CHANGE_ALTITUDE:
                if not _finite(p[0]):
                    raise _Denied('DO_CHANGE_ALTITUDE: param1 (altitude, m) must be a number')
                fr = int(p[1]) if frame is None else frame
                self._mode({'mode': FLIGHT_LEVEL_CHANGE, 'alt_m': self._alt_of(p[0], fr)})
            elif c == M.MAV_CMD_DO_SET_MISSION_CURRENT:
                self._set_current(int(p[0]), msg)
                return
            elif c == M.MAV_CMD_REQUEST_MESSAGE:
                self._ack(msg, M.MAV_RESULT_ACCEPTED)
                self._send_requested(int(p[0]))
                return
            elif c == M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
                self._ack(msg, M.MAV_RESULT_ACCEPTED)
                self._send_version()
                return
            elif c == M.MAV_CMD_COMPONENT_ARM_DISARM:
                if p[0] >= 0.5:
                    self._ack(msg, M.MAV_RESULT_ACCEPTED)           # always armed in flight
                else:
                    self._ack(msg, M.MAV_RESULT_DENIED, 'refused: no disarm in flight')
                return
            else:
                self._ack(msg, M.MAV_RESULT_UNSUPPORTED,
                          f'refused: command {_cmd_name(c)} not supported')
                return
        except _Denied as e:
            self._ack(msg, M.MAV_RESULT_DENIED, f'refused: {e}')
            return
        self._ack(msg, M.MAV_RESULT_ACCEPTED)

    def _send_version(self):
        """AUTOPILOT_VERSION: the protocols served (MISSION_INT and MISSION_FLOAT items,
        COMMAND_INT, MAVLink 2)."""
        caps = (mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
                | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT | mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2)
        self.mav.autopilot_version_send(caps, 0, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0, 0)

    def _send_requested(self, msg_id):
        if msg_id == mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            self._send_version()
            return
        group = {mavlink.MAVLINK_MSG_ID_HOME_POSITION: 'home', mavlink.MAVLINK_MSG_ID_HEARTBEAT: 'heartbeat',
                 mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 'position',
                 mavlink.MAVLINK_MSG_ID_MISSION_CURRENT: 'mission'}.get(msg_id)
        if group is not None:
            getattr(self, '_send_' + group)()

    def _on_set_mode(self, msg):
        """SET_MODE (MAVProxy's ``mode``): custom modes only; answered by a STATUSTEXT."""
        if not msg.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            self.statustext('refused: SET_MODE without CUSTOM_MODE_ENABLED', mavlink.MAV_SEVERITY_WARNING)
            return
        try:
            if int(msg.custom_mode) == RETURN_CUSTOM_MODE:
                self._return_to_origin(None)
            else:
                self._set_custom_mode(int(msg.custom_mode))
        except _Denied as e:
            self.statustext(f'refused: {e}', mavlink.MAV_SEVERITY_WARNING)

    def _operator_mode(self):
        m = self.mode or WAYPOINT_NAV
        return HEADING_HOLD if m in FAILSAFE_MODES else m

    def _set_custom_mode(self, custom):
        mode = MODE_OF_CUSTOM.get(custom)
        if mode is None:
            known = ', '.join(f'{v} {k}' for k, v in CUSTOM_MODES.items() if k not in FAILSAFE_MODES)
            raise _Denied(f'custom mode {custom} unknown ({known}, {RETURN_CUSTOM_MODE} return)')
        if mode in FAILSAFE_MODES:
            raise _Denied(f'{mode} is entered on invalid data only')
        self._mode({'mode': mode})

    def _mode(self, req):
        """An operator mode request (system automation decides; a refusal comes back on
        /autoflight/mode and becomes a STATUSTEXT)."""
        if self.mode in (FAILSAFE_PLANT,):
            raise _Denied('plant data invalid: no mode change until it recovers')
        self.request_mode(req)

    def _return_to_origin(self, msg):
        """A plan from the present position to a loiter over the origin, at the present
        altitude (there is no return mode: the route is replaced, then waypoint_nav).  ``msg``:
        the command to acknowledge (None: SET_MODE, answered by STATUSTEXT only)."""
        if self.state is None:
            self._ack_or_text(msg, mavlink.MAV_RESULT_TEMPORARILY_REJECTED, 'refused: no position yet')
            return
        pos = [float(x) for x in self.state.pos_ned]
        alt = -pos[2]
        spd = self.mode_cmd.airspeed_mps / KT_TO_MPS if self.mode_cmd is not None and \
            self.mode_cmd.airspeed_mps is not None else None
        plan = {'name': 'return_to_origin',
                'origin': {'lat_deg': self.home.lat_deg, 'lon_deg': self.home.lon_deg,
                           'alt_m': self.home.alt_m},
                'waypoints': [{'north_m': pos[0], 'east_m': pos[1], 'alt_m': alt},
                              {'north_m': 0.0, 'east_m': 0.0, 'alt_m': alt, 'type': 'loiter',
                               'duration_s': 1e6}]}
        if spd is not None:
            plan['airspeed_kt'] = spd
        self._plan(plan, ('rtl', msg), mission=mission_of_plan(plan))

    # ------------------------------------------------------------------ plan requests
    def _plan(self, plan, what, mission):
        rid = self._next_id
        self._next_id += 1
        self._pending[rid] = (what, mission, self.wall() + PLAN_ACK_TIMEOUT_S)
        self.request_plan(rid, plan)
        return rid

    def on_plan_ack(self, ack):
        """traj_gen's answer {id, accepted, reasons, warnings} to a plan request."""
        try:
            rid = int(ack.get('id'))
        except (TypeError, ValueError):
            return
        p = self._pending.pop(rid, None)
        if p is None:
            return
        (kind, ctx), mission, _ = p
        ok = bool(ack.get('accepted'))
        reasons = [str(r) for r in ack.get('reasons') or []]
        for w in (ack.get('warnings') or [])[:3]:
            self.statustext(f'plan: {w}', mavlink.MAV_SEVERITY_NOTICE)
        if kind == 'upload':
            sysid, compid = ctx
            if ok:
                self.mission, self.current_base, self.waypoint = mission, 0, 0
                self.statustext(f'mission accepted: {len(mission[1])} items, flown from here')
                self._mission_ack(sysid, compid, mavlink.MAV_MISSION_ACCEPTED)
                if self.mode in (LOITER_HOLD,):
                    pass                    # the new route waits for resume (MISSION_START)
            else:
                self._refuse_mission(sysid, compid, reasons or ['refused by traj_gen'])
        elif kind == 'rtl':
            if ok:
                self._ack_or_text(ctx, mavlink.MAV_RESULT_ACCEPTED, 'returning to the origin')
                self.mission, self._mission_error = mission
                self.current_base, self.waypoint = 0, 0
                if self.mode != WAYPOINT_NAV:
                    self.request_mode({'mode': WAYPOINT_NAV})
            else:
                self._ack_or_text(ctx, mavlink.MAV_RESULT_DENIED, 'refused: ' + '; '.join(reasons[:2]))
        elif kind == 'current':
            seq, msg = ctx
            if ok:
                self.current_base, self.waypoint = seq, 0
                if msg is not None:
                    self._ack(msg, mavlink.MAV_RESULT_ACCEPTED)
                self._send_mission()
            else:
                text = 'refused: ' + '; '.join(reasons[:2])
                if msg is not None:
                    self._ack(msg, mavlink.MAV_RESULT_DENIED, text)
                else:
                    self.statustext(text, mavlink.MAV_SEVERITY_WARNING)

    def _refuse_mission(self, sysid, compid, reasons, result=mavlink.MAV_MISSION_INVALID):
        self.statustext('mission refused: ' + '; '.join(reasons[:3]), mavlink.MAV_SEVERITY_ERROR)
        self._mission_ack(sysid, compid, result)

    def _mission_ack(self, sysid, compid, result):
        self.mav.mission_ack_send(sysid, compid, result, mavlink.MAV_MISSION_TYPE_MISSION)

    # ------------------------------------------------------------------ mission upload
    def _on_mission_count(self, msg):
        if getattr(msg, 'mission_type', 0) != mavlink.MAV_MISSION_TYPE_MISSION:
            self._mission_ack(msg.get_srcSystem(), msg.get_srcComponent(), mavlink.MAV_MISSION_UNSUPPORTED)
            return
        if msg.count == 0:
            self._refuse_mission(msg.get_srcSystem(), msg.get_srcComponent(),
                                 ['an empty mission (use MISSION_CLEAR_ALL to clear)'])
            return
        if self._upload is not None:
            self.statustext('mission upload restarted', mavlink.MAV_SEVERITY_NOTICE)
        self._upload = {'count': int(msg.count), 'items': [], 'peer': (msg.get_srcSystem(), msg.get_srcComponent()),
                        'retries': 0, 'due': 0.0}
        self._request_item()

    def _request_item(self):
        u = self._upload
        u['due'] = self.wall() + ITEM_TIMEOUT_S
        self.mav.mission_request_int_send(u['peer'][0], u['peer'][1], len(u['items']),
                                          mavlink.MAV_MISSION_TYPE_MISSION)

    def _on_mission_item_int(self, msg, scale=1e-7):
        u = self._upload
        if u is None:
            return
        if getattr(msg, 'mission_type', 0) != mavlink.MAV_MISSION_TYPE_MISSION:
            return
        if msg.seq != len(u['items']):
            self._request_item()            # out of order: ask again for the one expected
            return
        from traj_gen_node.mission import MissionItem
        it = MissionItem(seq=msg.seq, frame=msg.frame, command=msg.command, param1=msg.param1,
                         param2=msg.param2, param3=msg.param3, param4=msg.param4,
                         x=msg.x * scale, y=msg.y * scale, z=float(msg.z), current=msg.current,
                         autocontinue=msg.autocontinue)
        u['items'].append(it)
        u['retries'] = 0
        if len(u['items']) < u['count']:
            self._request_item()
            return
        self._upload = None
        self._take_mission(u['items'], u['peer'])

    def _on_mission_item(self, msg):
        """The deprecated float MISSION_ITEM (x, y in degrees)."""
        self._on_mission_item_int(msg, scale=1.0)

    def _translate(self, items):
        """(plan, warnings) of items, or raises _Refused with the reasons.  An item 0 at home
        (ArduPilot's convention: MAVProxy and Mission Planner upload home as item 0) is home,
        not a waypoint."""
        from traj_gen_node import mission
        items = list(items)
        head = []
        if items and is_home_item(items[0], self.home):
            items = items[1:]
            head = ['item 0: taken as home (ArduPilot\'s convention), not flown']
        try:
            plan, warnings = mission.items_to_plan(items, self.home, name='mission',
                                                   source='MAVLink mission', airborne=True)
            return plan, head + list(warnings)
        except mission.MissionError as e:
            raise _Refused(e.problems or [str(e)], mavlink.MAV_MISSION_INVALID) from None
        except (TypeError, ValueError, KeyError) as e:
            raise _Refused([f'mission not translatable: {e}'], mavlink.MAV_MISSION_INVALID) from None

    def _take_mission(self, items, peer):
        try:
            plan, warnings = self._translate(items)
        except _Refused as e:
            self._refuse_mission(peer[0], peer[1], e.reasons, e.result)
            return
        for w in list(warnings)[:3]:
            self.statustext(f'mission: {w}', mavlink.MAV_SEVERITY_NOTICE)
        self._plan(plan, ('upload', peer), mission=(self.home, list(items)))

    # ------------------------------------------------------------------ download, clear, current
    def _download_items(self):
        """The items to download: the mission flown (the last accepted upload as uploaded;
        before any, plan_to_items of the flight's plan), [] when there is none."""
        if self.mission is None:
            return []
        return list(self.mission[1])

    def _on_mission_request_list(self, msg):
        if getattr(msg, 'mission_type', 0) != mavlink.MAV_MISSION_TYPE_MISSION:
            self.mav.mission_count_send(msg.get_srcSystem(), msg.get_srcComponent(), 0,
                                        msg.mission_type)
            return
        if self._mission_error is not None and self.mission is None:
            self.statustext(f'mission download: {self._mission_error}', mavlink.MAV_SEVERITY_WARNING)
        self.mav.mission_count_send(msg.get_srcSystem(), msg.get_srcComponent(),
                                    len(self._download_items()), mavlink.MAV_MISSION_TYPE_MISSION)

    def _on_mission_request_int(self, msg, use_int=True):
        if getattr(msg, 'mission_type', 0) != mavlink.MAV_MISSION_TYPE_MISSION:
            return
        items = self._download_items()
        if not 0 <= msg.seq < len(items):
            self._mission_ack(msg.get_srcSystem(), msg.get_srcComponent(), mavlink.MAV_MISSION_INVALID_SEQUENCE)
            return
        it = items[msg.seq]
        cur = 1 if msg.seq == self._current_seq() else 0
        if use_int:
            self.mav.mission_item_int_send(
                msg.get_srcSystem(), msg.get_srcComponent(), msg.seq, it.frame, it.command, cur,
                it.autocontinue, it.param1, it.param2, it.param3, it.param4, _deg_e7(it.x),
                _deg_e7(it.y), float(it.z), mavlink.MAV_MISSION_TYPE_MISSION)
        else:
            self.mav.mission_item_send(
                msg.get_srcSystem(), msg.get_srcComponent(), msg.seq, it.frame, it.command, cur,
                it.autocontinue, it.param1, it.param2, it.param3, it.param4, float(it.x),
                float(it.y), float(it.z), mavlink.MAV_MISSION_TYPE_MISSION)

    def _on_mission_request(self, msg):
        self._on_mission_request_int(msg, use_int=False)

    def _on_mission_ack(self, msg):
        pass                                # the end of a download (nothing to do)

    def _on_mission_clear_all(self, msg):
        """Clear: the route is given up for a loiter here (the aircraft must fly something)."""
        if getattr(msg, 'mission_type', 0) != mavlink.MAV_MISSION_TYPE_MISSION:
            self._mission_ack(msg.get_srcSystem(), msg.get_srcComponent(), mavlink.MAV_MISSION_UNSUPPORTED)
            return
        try:
            self._mode({'mode': LOITER_HOLD})
        except _Denied as e:
            self._refuse_mission(msg.get_srcSystem(), msg.get_srcComponent(), [str(e)],
                                 mavlink.MAV_MISSION_DENIED)
            return
        self.mission, self.current_base, self.waypoint = (self.home, []), 0, 0
        self.statustext('mission cleared: loitering here')
        self._mission_ack(msg.get_srcSystem(), msg.get_srcComponent(), mavlink.MAV_MISSION_ACCEPTED)

    def _on_mission_set_current(self, msg):
        self._set_current(int(msg.seq), None)

    def _set_current(self, seq, cmd_msg):
        """Fly the mission from item ``seq`` on: the items from there become the route."""
        items = self._download_items()
        nav = [i for i, it in enumerate(items) if it.command in _NAV_COMMANDS]
        text = None
        if not 0 <= seq < len(items):
            text = f'refused: no mission item {seq} (0..{len(items) - 1})'
        elif not any(i >= seq for i in nav):
            text = f'refused: no navigation item from {seq} on'
        if text is None:
            rest = [_renumber(it, k) for k, it in enumerate(items[seq:])]
            try:
                plan, _ = self._translate(rest)
            except _Refused as e:
                text = 'refused: ' + '; '.join(e.reasons[:2])
        if text is not None:
            if cmd_msg is not None:
                self._ack(cmd_msg, mavlink.MAV_RESULT_DENIED, text)
            else:
                self.statustext(text, mavlink.MAV_SEVERITY_WARNING)
            return
        self._plan(plan, ('current', (seq, cmd_msg)), mission=None)

    # ------------------------------------------------------------------ time-outs
    def _timeouts(self):
        now = self.wall()
        u = self._upload
        if u is not None and now >= u['due']:
            if u['retries'] >= ITEM_RETRIES:
                self._upload = None
                self._refuse_mission(u['peer'][0], u['peer'][1],
                                     [f'upload timed out waiting for item {len(u["items"])}'],
                                     mavlink.MAV_MISSION_OPERATION_CANCELLED)
            else:
                u['retries'] += 1
                self._request_item()
        for rid, ((kind, ctx), mission, due) in list(self._pending.items()):
            if now >= due:
                self.on_plan_ack({'id': rid, 'accepted': False,
                                  'reasons': [f'traj_gen did not answer within {PLAN_ACK_TIMEOUT_S:g} s']})

    def stats(self):
        """Counters: received, sent, malformed, refused by signing."""
        d = dict(self.counts, refused=self.refused)
        if self.cfg.key is not None:
            s = self.rx.signing
            d.update(goodsig=s.goodsig_count, badsig=s.badsig_count)
        return d


class _Denied(Exception):
    pass


class _Refused(Exception):
    def __init__(self, reasons, result):
        super().__init__('; '.join(reasons))
        self.reasons = list(reasons)
        self.result = result


def _renumber(it, seq):
    import dataclasses
    return dataclasses.replace(it, seq=seq, current=0)


def _cmd_name(c):
    e = mavlink.enums['MAV_CMD'].get(c)
    return e.name.replace('MAV_CMD_', '') if e is not None else str(c)


#: an item 0 within these of home (horizontally, and in altitude above it) is home
HOME_ITEM_TOLERANCE_M = 10.0


def is_home_item(it, home):
    """Is mission item ``it`` (a MissionItem at seq 0) the home position, ArduPilot's item 0: a
    NAV_WAYPOINT at home's position and elevation (no waypoint can be flown there: it is on the
    ground)?"""
    if it.seq != 0 or it.command != mavlink.MAV_CMD_NAV_WAYPOINT or home is None:
        return False
    rel = it.frame in (mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                       mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT, mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT)
    from autoflight_common.geodesy import LocalFrame
    try:
        dz = float(it.z) if rel else float(it.z) - float(home.alt_m)
        dn, de, _ = LocalFrame(home.lat_deg, home.lon_deg, 0.0).to_ned(float(it.x), float(it.y), 0.0)
    except (TypeError, ValueError):
        return False
    tol = HOME_ITEM_TOLERANCE_M
    return abs(dz) <= tol and math.hypot(dn, de) <= tol


def home_item(home):
    """Home as mission item 0 (MAV_FRAME_GLOBAL, the elevation MSL)."""
    from traj_gen_node.mission import MissionItem
    return MissionItem(seq=0, frame=mavlink.MAV_FRAME_GLOBAL, command=mavlink.MAV_CMD_NAV_WAYPOINT,
                       x=float(home.lat_deg), y=float(home.lon_deg), z=float(home.alt_m))


def mission_of_plan(plan):
    """(Home, items) of a plan (mapping or FlightPlan) for the download before any upload:
    home as item 0, the plan's items from 1 (ArduPilot's numbering, as plan_to_items gives
    them), or (None, reason) when it cannot be translated."""
    from traj_gen_node import mission
    try:
        home, items = mission.plan_to_items(plan)
        return (home, [home_item(home)] + list(items)), None
    except (mission.MissionError, TypeError, ValueError, KeyError) as e:
        return None, f'the plan flown has no mission form: {e}'


def plan_request_json(rid, plan):
    """The traj_gen/plan_request String: {id, plan} (JSON; non-finite numbers as JSON allows
    in Python: Infinity)."""
    return json.dumps({'id': int(rid), 'plan': plan}, default=float)
