"""The ground-station link's per-input logic, ROS-free: what gcs_link_node does with each
message it observes, and its timer (registry.NODES['gcs_link_node']: not a lockstep node, it
never holds up the graph).

``GcsLinkStep(params)`` opens the link (:class:`gcs_link_node.link.GcsLink`);
``on_input(key, value)`` takes one observed message (the serialized bytes of a lockstep topic:
``odom``, ``air``, ``traj``, ``thr``, ``mode_cmd``; the plain value of the others: ``fix``
(lat_deg, lon_deg, alt_m), ``wind`` (bytes, Vector3Stamped), ``mode`` / ``plan_ack`` (the JSON
text), ``status`` ({key: value})) and sends the telemetry due on the plant's simulated time
(the odometry's stamps: lockstep and real time alike); ``on_timer()`` serves the ground station
(missions, commands, time-outs).  Both return the requests to publish: ``[('mode_request',
dict), ('plan_request', dict)]``.  ``SCHEMA`` declares the node's parameters.
"""
import json

import yaml

from autoflight_common import codec
from autoflight_common.params import ConfigError, nest
from autoflight_common.schema import NO_DEFAULT, Param, Schema

from .link import RATES_HZ, GcsLink, LinkConfig, LinkError, load_key, mission_of_plan, parse_host_port

SCHEMA = Schema('gcs_link_node', [
    Param('port', 14551, '', 'UDP port the link listens on (0: any free one)', min=0,
          max=65535, read_only=True),
    Param('bind', '127.0.0.1', '', 'address the link listens on (a non-local one only with '
          'allow_remote)', read_only=True),
    Param('allow_remote', False, '', 'allow a bind address that is not local (127.x)',
          read_only=True),
    Param('target', '127.0.0.1:14550', '', 'HOST:PORT the telemetry goes to (the ground '
          'station; answers also go to every peer heard from)', read_only=True),
    Param('key_file', '', '', 'MAVLink 2 signing key file (64 hex digits, 32 bytes, or a '
          'passphrase: its SHA-256); \'\': no signing', read_only=True),
    Param('system_id', 1, '', 'MAVLink system id of the aircraft', min=1, max=255,
          read_only=True),
    Param('component_id', 1, '', 'MAVLink component id (1: MAV_COMP_ID_AUTOPILOT1)', min=1,
          max=255, read_only=True),
    Param('poll_period_s', 0.02, 's', 'wall-time period of serving the ground station',
          min=0.001, max=1.0, read_only=True),
    Param('plan_file', NO_DEFAULT, '', 'the flight plan flown (autoflight fly sets it): its '
          'mission is what a download gives before any upload', type='str', read_only=True),
    Param('origin.lat_deg', 48.25, 'deg', 'the home position: the NED origin (autoflight fly: '
          'the plant\'s, the plan origin)', min=-90.0, max=90.0, read_only=True),
    Param('origin.lon_deg', 11.65, 'deg', 'the home position: the NED origin', min=-180.0,
          max=180.0, read_only=True),
    Param('origin.alt_m', 0.0, 'm', 'the home elevation MSL (the plan origin\'s alt_m)',
          read_only=True),
] + [Param(f'rates_hz.{g}', hz, 'Hz', f'rate of the {g} telemetry on simulated time (0: off)',
           min=0.0, max=100.0, read_only=True) for g, hz in RATES_HZ.items()])


def _ignore(msg):
    pass


class GcsLinkStep:
    def __init__(self, params, log_error=None, log_info=None):
        from traj_gen_node.mission import Home
        self.log_error = log_error or _ignore
        self.log_info = log_info or _ignore
        # the given parameters over the declared defaults
        p = nest(SCHEMA.declared(SCHEMA.validate_nested(params or {}, what='node gcs_link_node')))
        try:
            target = parse_host_port(p['target'])
            key = load_key(p['key_file']) if p['key_file'] else None
        except LinkError as e:
            raise ConfigError(str(e)) from None
        o = p['origin']
        self.home = Home(float(o['lat_deg']), float(o['lon_deg']), float(o['alt_m']))
        mission, why = None, None
        if p.get('plan_file'):
            mission, why = self._mission_of(p['plan_file'])
        cfg = LinkConfig(port=int(p['port']), bind=p['bind'], target=target,
                         system_id=int(p['system_id']), component_id=int(p['component_id']),
                         rates_hz={g: float(v) for g, v in p['rates_hz'].items()}, key=key,
                         allow_remote=bool(p['allow_remote']))
        self.out = []
        try:
            self.link = GcsLink(cfg, self.home, request_mode=self._mode_request,
                                request_plan=self._plan_request, mission=mission,
                                mission_error=why, log=self.log_error)
        except LinkError as e:
            raise ConfigError(str(e)) from None
        self.poll_period_s = float(p['poll_period_s'])
        self.log_info(f'MAVLink on {cfg.bind}:{self.link.port} -> {target[0]}:{target[1]}'
                      + (' (signed)' if key is not None else ''))

    def _mission_of(self, plan_file):
        """The flown plan's mission (its YAML mapping, with the home as origin if it has none)."""
        try:
            with open(plan_file) as f:
                plan = yaml.safe_load(f)
        except (OSError, yaml.YAMLError) as e:
            return None, f'plan file {plan_file}: {e}'
        if isinstance(plan, dict) and plan.get('origin') is None:
            plan = dict(plan, origin={'lat_deg': self.home.lat_deg, 'lon_deg': self.home.lon_deg,
                                      'alt_m': self.home.alt_m})
        return mission_of_plan(plan)

    def configure(self, params):
        pass                                # every parameter is read-only

    def _mode_request(self, req):
        self.out.append(('mode_request', dict(req)))

    def _plan_request(self, rid, plan):
        self.out.append(('plan_request', {'id': int(rid), 'plan': plan}))

    def _take(self):
        out, self.out = self.out, []
        return out

    def on_input(self, key, value):
        """One observed message; returns the requests to publish."""
        link = self.link
        try:
            if key == 'odom':
                if link.due(codec.decode_stamp(value) * 1e-9):     # decoded when needed
                    link.update_state(codec.cdr_to_odom_state(value))
                    link.tick()
            elif key == 'air':
                air, wind = codec.cdr_to_air_data(value)
                link.update_air(air, wind)
            elif key == 'traj':
                td, extra = codec.cdr_to_trajectory(value)
                link.update_traj(td, extra.get('active', 1.0) > 0.5)
            elif key == 'thr':
                link.update_throttle(codec.cdr_to_autothrust_cmd(value)[0])
            elif key == 'mode_cmd':
                link.update_mode(codec.cdr_to_mode_cmd(value))
            elif key == 'wind':
                link.update_wind(codec.cdr_to_vector3(value))
            elif key == 'fix':
                link.update_fix(*value)
            elif key == 'status':
                link.update_status(value)
            elif key == 'mode':
                link.on_mode_event(json.loads(value))
            elif key == 'plan_ack':
                link.on_plan_ack(json.loads(value))
        except (ValueError, TypeError, KeyError, IndexError) as e:
            self.log_error(f'gcs_link_node: input {key} unreadable: {e} (ignored)')
        return self._take()

    def on_timer(self):
        """Serve the ground station; returns the requests to publish."""
        self.link.poll()
        return self._take()

    def close(self):
        st = self.link.stats()
        self.log_info('MAVLink: ' + ', '.join(f'{k} {v}' for k, v in st.items())
                      + (' (refused: unsigned or badly signed)' if st['refused'] else ''))
        self.link.close()
