"""System automation's per-step logic, ROS-free: shared by system_automation_node and the
headless loop (paper Fig. 1, "input monitoring and system automation").

``SystemAutomationStep(params)``; every lockstep stamp k: ``step(t_s, state, air, traj, u)``
monitors the signals the controllers use (``state``/``air`` the plant's, ``traj`` the
trajectory data and ``u`` the trajectory controller's output; None = not received for this
stamp, an Exception = unreadable), applies the plan's scheduled events and the operator
requests (:meth:`request`), runs the mode machine, and returns the :class:`ModeCommand` the
consumers apply at the *next* stamp k+1 (so the mode never adds a hop to the lockstep chain).

Staleness is judged twice per stamp: before the new samples are taken (a gap in the stamps,
e.g. the plant's outputs were not delivered, shows as a stale signal at the first stamp after
it) and after (NaN, range, frozen, a signal that did not come).

``SCHEMA`` declares the node's parameters (autoflight_common.schema); ``signals.<name>.<key>``
of every monitored signal of SIGNALS, with its values as the defaults.
"""
import copy
import inspect
import json
import math

from autoflight_common import codec, frames
from autoflight_common.modes import (FAILSAFE_MODES, GROUND_MODES, NEEDS_TRAJECTORY, STANDBY,
                                     TAKEOFF_LANDING_MODES, TAKEOFF_LANDING_PHASES, TAKEOFF_ROLL,
                                     WAYPOINT_NAV, ModeCommand)
from autoflight_common.lockstep import outer_rate_hz
from autoflight_common.params import ConfigError
from autoflight_common.schema import LOCKSTEP, STATE, NO_DEFAULT, Param, Schema
from autoflight_common.units import KT_TO_MPS

from .modes import ModeMachine, RequestRejected
from .monitor import _SIGNAL_KEYS, ERROR, Monitor, SignalMonitor

#: the monitored signals and their vectors (docs/modes.md#input-monitoring):
#: odom = [north, east, down, vn, ve, vd, p, q, r], imu = specific force f_B,
#: air_data = [tas, cas, alpha, beta], trajectory = [dy, dz, dy_dot, dz_dot, chi_T, gamma_T,
#: chi_T_dot, gamma_T_dot, ref_north, ref_east] (the footpoint moves while the aircraft flies:
#: a frozen trajectory is caught), traj_ctrl = [f_y/g, df_z/g] of u_ol_nrm_K.
SIGNALS = {
    'odom': {'group': 'plant', 'period_s': 0.01, 'stale_after_s': 0.1, 'frozen_after_s': 0.5,
             'lo': [-1e6, -1e6, -1.5e4, -150.0, -150.0, -60.0, -3.0, -3.0, -3.0],
             'hi': [1e6, 1e6, 100.0, 150.0, 150.0, 60.0, 3.0, 3.0, 3.0]},
    'imu': {'group': 'plant', 'period_s': 0.01, 'stale_after_s': 0.1,
            'lo': [-80.0, -80.0, -80.0], 'hi': [80.0, 80.0, 80.0]},
    'air_data': {'group': 'plant', 'period_s': 0.01, 'stale_after_s': 0.1,
                 'lo': [15.0, 15.0, -0.5, -0.5], 'hi': [130.0, 130.0, 0.5, 0.5]},
    'trajectory': {'group': 'trajectory', 'period_s': 0.01, 'stale_after_s': 0.1,
                   'frozen_after_s': 1.0,
                   'lo': [-5000.0, -5000.0, -150.0, -150.0, -7.0, -1.0, -1.0, -1.0, -1e6, -1e6],
                   'hi': [5000.0, 5000.0, 150.0, 150.0, 7.0, 1.0, 1.0, 1.0, 1e6, 1e6]},
    'traj_ctrl': {'group': 'trajectory', 'period_s': 0.01, 'stale_after_s': 0.1,
                  'lo': [-3.0, -3.0], 'hi': [3.0, 3.0]},
    # the navigation's health (nav/health; state_source: navigation only): nav_gnss = [gnss_ok]
    # (a GNSS loss: dead reckoning), nav_solution = [att_std_rad, vel_std_mps, rejected] (the
    # estimate's own 1-sigma and the measurements its innovation gates rejected in the last
    # second: beyond these, the state the controllers fly on is not usable: failsafe_plant),
    # nav_airspeed = [airspeed_valid] (the pitot disagrees with GNSS and wind: the navigation
    # then gives the airspeed from them; reported, no mode change)
    'nav_gnss': {'group': 'navigation', 'period_s': 0.01, 'stale_after_s': 0.1,
                 'lo': [0.5], 'hi': [1.5]},
    'nav_solution': {'group': 'plant', 'period_s': 0.01, 'stale_after_s': 0.1,
                     'lo': [0.0, 0.0, 0.0], 'hi': [0.15, 10.0, 300.0]},
    'nav_airspeed': {'group': 'advisory', 'period_s': 0.01, 'stale_after_s': 0.1,
                     'lo': [0.5], 'hi': [1.5]},
}
#: the signals of the navigation's health (monitored with state_source: navigation only)
NAV_SIGNALS = ('nav_gnss', 'nav_solution', 'nav_airspeed')

#: the signals a suspended trajectory (an operator mode that does not fly it) stops monitoring
TRAJECTORY_SIGNALS = ('trajectory', 'traj_ctrl')

#: engage: the mode engaged at the first stamp ('' and standby: none; takeoff_roll: a plan
#: that starts with a takeoff from the runway, flown by the takeoff and landing module)
ENGAGE = ('', STANDBY, WAYPOINT_NAV, TAKEOFF_ROLL)
#: on the ground (the takeoff and landing module's ground phases) these signals' range and
#: frozen checks are not judged: air data below the flight range, a position at rest
GROUND_UNJUDGED = ('air_data', 'odom')


def _defaults(fn):
    return {k: p.default for k, p in inspect.signature(fn).parameters.items()
            if p.default is not inspect.Parameter.empty}


#: the keys of a monitored signal: (unit, description, type, further Param arguments)
_SIGNAL = {
    'group': ('', 'the validity the signal counts for: plant (failsafe_plant), trajectory '
              '(failsafe_trajectory), navigation (dead_reckoning) or advisory (reported only)',
              'str', {}),
    'period_s': ('s', 'expected sample period', 'float', {'min': 0.0}),
    'lo': ('', 'lower bound per component (the signal\'s units: docs/modes.md#input-monitoring)',
           'float[]', {}),
    'hi': ('', 'upper bound per component (the signal\'s units: docs/modes.md#input-monitoring)',
           'float[]', {}),
    'stale_after_s': ('s', 'a last sample older than this is an error (stale)', 'float',
                      {'min': 0.0}),
    'frozen_after_s': ('s', 'every component unchanged for longer than this is an error (frozen; '
                       'absent: not checked)', 'float', {'min': 0.0}),
    'frozen_tol': ('', 'a change within this does not count as a change (frozen check)', 'float',
                   {'min': 0.0}),
    'warn_late_periods': ('', 'a last sample older than this many periods is a warning (late)',
                          'float', {'min': 0.0}),
}
assert set(_SIGNAL) == set(_SIGNAL_KEYS)
_SIGNAL_DEFAULT = dict(_defaults(SignalMonitor), period_s=NO_DEFAULT, lo=NO_DEFAULT,
                       hi=NO_DEFAULT, stale_after_s=NO_DEFAULT)


def _signal_params():
    """signals.<name>.<key> of every monitored signal, with SIGNALS' values as defaults."""
    out = []
    for name, sig in SIGNALS.items():
        for key, (unit, desc, typ, kw) in _SIGNAL.items():
            default = copy.deepcopy(sig.get(key, _SIGNAL_DEFAULT[key]))
            if typ == 'float[]' and default is not NO_DEFAULT:
                kw = dict(kw, length=len(default))      # one bound per component
            out.append(Param(f'signals.{name}.{key}', default, unit, f'{name}: {desc}', type=typ,
                             read_only=True, **kw))
    return out


_MODES = {
    'recover_after_s': ('s', 'validity must have lasted this long before a failsafe is left',
                        {'min': 0.0}),
    'alt_limits_m': ('m', '[min, max] altitude targets accepted (MSL)', {'length': 2}),
    'airspeed_limits_kt': ('kt', '[min, max] airspeed targets accepted', {'min': 0.0,
                                                                         'length': 2}),
    'capture_min_m': ('m', 'flight level change: capture into altitude hold when |h - h_target| '
                      '< max(capture_min_m, capture_tau_s |h_dot|)', {'min': 0.0}),
    'capture_tau_s': ('s', 'flight level change: capture into altitude hold when |h - h_target| '
                      '< max(capture_min_m, capture_tau_s |h_dot|)', {'min': 0.0}),
    'airspeed_kt': ('kt', 'the initial airspeed target (autoflight fly: the plan\'s)',
                    {'min': 0.0}),
}
_MODES_DEFAULT = _defaults(ModeMachine)

SCHEMA = Schema('system_automation_node', LOCKSTEP + STATE + [
    Param('rate_hz', NO_DEFAULT, 'Hz', 'the node\'s own rate: where given, it must equal '
          'outer_rate_hz (an outer loop computes at outer_rate_hz)', type='float', min=1e-3,
          read_only=True),
    Param('engage', WAYPOINT_NAV, '', 'the mode engaged at the first stamp: waypoint_nav (the '
          'flight plan), standby, \'\' (none) or takeoff_roll (a takeoff from the runway, '
          'flown by takeoff_landing_node)', choices=ENGAGE, read_only=True),
    Param('events', '', '', 'the plan\'s scheduled mode requests: a JSON list of {t_s, mode, '
          'heading_rad?, alt_m?, airspeed_kt?} (\'\': none; autoflight fly: the plan\'s events)'),
] + [Param(f'modes.{k}', _MODES_DEFAULT[k], unit, desc, read_only=True, **kw)
     for k, (unit, desc, kw) in _MODES.items()]
  + _signal_params())


def _ignore(msg):
    pass


def parse_events(text):
    """The ``events`` parameter: a JSON list of ``{t_s, mode, heading_rad?, alt_m?,
    airspeed_kt?}`` sorted by t_s ('' = none); ConfigError naming the problem."""
    text = (text or '').strip() if isinstance(text, str) else text
    if not text:
        return []
    try:
        evs = json.loads(text) if isinstance(text, str) else text
    except ValueError:
        raise ConfigError(f'parameter events must be a JSON list, got {text!r}') from None
    if not isinstance(evs, list):
        raise ConfigError('parameter events must be a JSON list of mode requests')
    out = []
    for i, e in enumerate(evs):
        if not isinstance(e, dict) or 'mode' not in e or 't_s' not in e:
            raise ConfigError(f'events[{i}] must be a mapping with t_s and mode, got {e!r}')
        try:
            t = float(e['t_s'])
        except (TypeError, ValueError):
            raise ConfigError(f'events[{i}].t_s must be a number, got {e["t_s"]!r}') from None
        if not (math.isfinite(t) and t >= 0):
            raise ConfigError(f'events[{i}].t_s must be finite and >= 0, got {e["t_s"]!r}')
        out.append(dict(e, t_s=t))
    return sorted(out, key=lambda e: e['t_s'])


class SystemAutomationStep:
    def __init__(self, params, log_error=None, log_info=None):
        self.log_error = log_error or _ignore
        self.log_info = log_info or _ignore
        self.configure(params)

    def configure(self, params):
        p = dict(params or {})
        try:
            rate = outer_rate_hz(p)                   # an outer loop (docs/architecture.md)
            if not (math.isfinite(rate) and rate > 0):
                raise ValueError(f'parameter rate_hz must be > 0, got {rate}')
            sig = copy.deepcopy(SIGNALS)
            for name, over in (p.get('signals') or {}).items():
                if name not in sig:
                    raise ValueError(f'unknown parameter signals.{name} (signals: {", ".join(sig)})')
                sig[name].update(over or {})
            self.navigation = p.get('state_source', 'plant') == 'navigation'
            if not self.navigation:             # flown on the truth: no navigation to monitor
                for n in NAV_SIGNALS:
                    sig.pop(n, None)
            monitor = Monitor.from_params({'signals': sig})
            machine = ModeMachine.from_params(p.get('modes') or {})
            engage = str(p.get('engage', SCHEMA.default('engage')))
            if engage not in ENGAGE:
                raise ValueError(f"parameter engage must be 'waypoint_nav', 'standby', "
                                 f"'takeoff_roll' or '', got {engage!r}")
            events = parse_events(p.get('events', SCHEMA.default('events')))
        except ConfigError:
            raise
        except (TypeError, ValueError) as e:
            raise ConfigError(str(e)) from None
        if getattr(self, 'machine', None) is not None:
            # a run-time parameter change: keep the mode state, take new events only
            self.events = [e for e in events if e['t_s'] > self.machine.t_s]
            return
        self.dt = 1.0 / rate
        self.dt_ns = int(round(1e9 / rate))
        self.monitor = monitor
        self.machine = machine
        self.engage = engage
        self.events = events
        self.requests = []               # operator requests waiting for the next step
        self.new_transitions = []        # transitions of the last step (for the mode topic)
        self.rejections = []             # [{t_s, request, reason}] of the last step
        self.rejected_log = []           # ... of the whole run
        self.status_changed = True
        self._next_diag_ns = 0
        self._levels = None
        self._t_last = None
        #: the stamp at which a mode that flies the trajectory was last engaged (from one that
        #: does not): traj_ctrl's first answers may still be its not-controlling NaN
        self._t_engaged = None
        self.epoch = 0
        self._plan_airspeed_kt = None    # the plan's commanded airspeed last applied
        self._tl_phase = None            # the takeoff and landing module's last phase

    # ------------------------------------------------------------------ operator requests
    def request(self, req):
        """Queue an operator request (dict: mode, heading_deg|heading_rad, alt_m,
        airspeed_kt); it is applied at the next step."""
        self.requests.append(req)

    def request_text(self, text):
        """Queue an operator request given as JSON/YAML text (/autoflight/mode_request); returns
        None, or the rejection ({rejected, reason}) of text that is not a mapping."""
        import yaml
        try:
            req = yaml.safe_load(text)
        except yaml.YAMLError as e:
            return {'rejected': text, 'reason': f'not JSON/YAML: {e}'.splitlines()[0]}
        if not isinstance(req, dict):
            return {'rejected': text, 'reason': f'not a mapping: {text!r}'}
        self.request(req)
        return None

    def mode_request(self, text):
        """/autoflight/mode_request (registry.Request): queue the request for the next step;
        text that is not a mapping is refused at once: [('mode', {rejected, reason})]."""
        rejected = self.request_text(text)
        if rejected is None:
            return []
        self.log_error(f'mode request rejected: {rejected["reason"]}')
        return [('mode', rejected)]

    @staticmethod
    def _normalize(req):
        if not isinstance(req, dict):
            raise RequestRejected(f'a mode request must be a mapping, got {req!r}')
        r = dict(req)
        r.pop('t_s', None)
        if 'heading_deg' in r:
            h = r.pop('heading_deg')
            if h is not None:
                try:
                    r['heading_rad'] = math.radians(float(h))
                except (TypeError, ValueError):
                    raise RequestRejected(f'heading_deg must be a number, got {h!r}') from None
        return r

    def _apply(self, t, req, source):
        tr = self.machine.transitions
        n = len(tr)
        try:
            self.machine.request(t, self._normalize(req))
            if source != 'operator':         # the request's transition (a capture may follow)
                tr[n] = dict(tr[n], reason=f'{source}: {tr[n]["reason"]}')
        except RequestRejected as e:
            rj = {'t_s': t, 'request': req, 'reason': e.reason}
            self.rejections.append(rj)
            self.rejected_log.append(rj)
            self.log_error(f'{source} mode request {req} rejected: {e.reason}')

    # ------------------------------------------------------------------ the step
    def _values(self, state, air, traj, u, nav=None):
        out = {}
        if nav is not None:
            if isinstance(nav, Exception):
                out['nav_gnss'], out['nav_solution'] = [math.nan], [math.nan] * 3
                out['nav_airspeed'] = [math.nan]
            else:
                g = nav.get
                out['nav_gnss'] = [g('gnss_ok', math.nan)]
                out['nav_solution'] = [g('att_std_rad', math.nan), g('vel_std_mps', math.nan),
                                       g('rejected', math.nan)]
                out['nav_airspeed'] = [g('airspeed_valid', math.nan)]
        if state is not None and not isinstance(state, Exception):
            out['odom'] = list(state.pos_ned) + list(state.vel_ned) + list(state.omega_b)
            out['imu'] = list(state.f_b)
        if air is not None and not isinstance(air, Exception):
            out['air_data'] = [air.tas_mps, air.cas_mps, air.alpha_rad, air.beta_rad]
        if traj is not None:
            if isinstance(traj, Exception):
                out['trajectory'] = [math.nan] * 10
            else:
                out['trajectory'] = [traj.dy, traj.dz, traj.dy_dot, traj.dz_dot, traj.chi_T,
                                     traj.gamma_T, traj.chi_T_dot, traj.gamma_T_dot,
                                     traj.ref_pos_ned[0], traj.ref_pos_ned[1]]
        if u is not None:
            out['traj_ctrl'] = [u[1], u[2]] if not isinstance(u, Exception) else [math.nan] * 2
        return out

    def step(self, t_s, state, air, traj=None, u=None, traj_active=None, plan_airspeed_mps=None,
             nav=None, tl=None):
        """Monitor, events, requests, mode machine at stamp ``t_s``; returns the ModeCommand
        for the next stamp.  ``traj_active`` False: traj_gen reports its trajectory suspended
        by the mode (an operator mode that does not fly it): its signals are then not judged;
        None: judged from the mode of this stamp.  ``plan_airspeed_mps``: the plan's commanded
        airspeed on the active leg (traj_gen; a waypoint's airspeed_kt): in waypoint_nav a
        change of it becomes the airspeed target (an operator's target holds until the plan's
        next change).  ``nav``: the navigation's health ({name: value} of nav/health; flown on the
        navigation solution only).  ``tl``: (phase, airspeed_cmd_mps) of the takeoff and
        landing module (takeoff_landing/trajectory): the mode follows its phase changes
        (``ModeMachine.follow_phase``), its airspeed is the target in its phases."""
        t = float(t_s)
        m = self.machine
        if traj_active is None:
            traj_active = m.mode in NEEDS_TRAJECTORY or m.mode in FAILSAFE_MODES or \
                self._t_last is None
        self.new_transitions, self.rejections = [], []
        n0 = len(m.transitions)
        mode0 = m.mode
        mon = self.monitor
        first = self._t_last is None
        # 1. a gap since the last stamp: signals stale before the new samples are taken
        gaps = {}
        if not first:
            for n, sm in mon.monitors.items():
                if sm.t_last is not None and t - sm.t_last > sm.stale_after_s:
                    gaps[n] = (f'stale: last sample {t - sm.t_last:.3f} s old '
                               f'(limit {sm.stale_after_s:.3f} s)')
        vals = self._values(state, air, traj, u, nav)
        for name, v in vals.items():
            mon.update(name, t, v)
        levels = {}
        for n, lv, r in mon.check(t):
            if n in gaps and lv != ERROR:
                lv, r = ERROR, gaps[n]                 # the gap is the fault of this stamp
            levels[n] = (lv, r)
        if m.mode in GROUND_MODES or (first and self.engage == TAKEOFF_ROLL):
            for n in GROUND_UNJUDGED:               # at rest or slow on the runway
                lv, r = levels.get(n, ('OK', ''))
                if lv == ERROR and (r.startswith('value') or r.startswith('frozen')):
                    levels[n] = ('OK', f'on the ground: {r.split()[0]} not judged')
        if not traj_active:
            for n in TRAJECTORY_SIGNALS:
                levels[n] = ('OK', 'suspended by the mode')
        elif self._engaging(t, u) and levels.get('traj_ctrl', ('OK',))[0] == ERROR:
            # (real time: traj_ctrl's answer to the last suspended trajectory, NaN = not
            # controlled, may come after the mode that engages it; lockstep: never)
            levels['traj_ctrl'] = ('OK', 'engaging: not controlling yet')
        def failing(group, start=False):
            # the group's signals at ERROR (at the first stamp not those with no data yet)
            return [(n, r) for n, (lv, r) in levels.items() if mon.monitors[n].group == group
                    and lv == ERROR and not (start and r.startswith('no data'))]
        plant = failing('plant', first)
        trajg = failing('trajectory')
        navg = failing('navigation', first)
        nav_valid = not navg
        nvr = '; '.join(f'{n}: {r}' for n, r in navg)
        plant_valid = not plant
        traj_valid = not trajg
        pr = '; '.join(f'{n}: {r}' for n, r in plant)
        tr = '; '.join(f'{n}: {r}' for n, r in trajg)
        # 2. navigation state for the mode targets
        alt = hdg = vs = None
        if state is not None and not isinstance(state, Exception) and 'odom' in vals and \
                all(math.isfinite(x) for x in vals['odom']):
            _, chi, _ = frames.kinematic_angles(state.vel_ned)
            alt, hdg, vs = -float(state.pos_ned[2]), float(chi), -float(state.vel_ned[2])
        # 3. engage the plan (or the takeoff) at the first stamp
        if first and self.engage == TAKEOFF_ROLL:
            m.update(t, plant_valid, True, alt_m=alt, heading_rad=hdg, vs_mps=vs)
            m.follow_phase(t, TAKEOFF_ROLL)
        if first and self.engage == WAYPOINT_NAV:
            m.update(t, plant_valid, True, alt_m=alt, heading_rad=hdg, vs_mps=vs)
            ok, res = m.try_request(t, {'mode': WAYPOINT_NAV})
            if ok:
                m.transitions[-1] = dict(m.transitions[-1], reason='flight plan engaged')
        # 4. scheduled events and operator requests.  A suspended trajectory is re-planned
        # by traj_gen at the next stamp when a mode engages it: it counts as valid until then.
        pending = []
        while self.events and self.events[0]['t_s'] <= t + 1e-9:
            ev = self.events.pop(0)
            pending.append((ev, f'plan event at t={ev["t_s"]:g} s'))
        pending += [(r, 'operator') for r in self.requests]
        self.requests = []
        for req, source in pending:
            m.update(t, plant_valid, traj_valid or not traj_active, alt_m=alt, heading_rad=hdg,
                     vs_mps=vs, nav_valid=nav_valid)
            self._apply(t, req, source)
        if tl is not None:
            self._follow_takeoff_landing(t, *tl)
        if not traj_active and m.mode in NEEDS_TRAJECTORY:
            traj_valid, tr = True, ''
        self._plan_airspeed(t, plan_airspeed_mps, traj_active)
        # 5. validity -> failsafes, capture
        m.update(t, plant_valid, traj_valid, alt_m=alt, heading_rad=hdg, vs_mps=vs,
                 plant_reason=pr, traj_reason=tr, nav_valid=nav_valid, nav_reason=nvr)
        self.new_transitions = m.transitions[n0:]
        self.epoch += len(self.new_transitions)
        for trn in self.new_transitions:
            self.log_info(f't={trn["t_s"]:.2f} s: {trn["previous"]} -> {trn["mode"]} ({trn["reason"]})')
        key = tuple(sorted((n, lv) for n, (lv, _) in levels.items()))
        self.status_changed = key != self._levels or bool(self.new_transitions)
        self._levels = key
        self.levels = levels
        self._t_last = t
        if m.mode in NEEDS_TRAJECTORY and mode0 not in NEEDS_TRAJECTORY:
            self._t_engaged = t
        return self.mode_command()

    def _engaging(self, t, u):
        """Is ``u`` traj_ctrl's not-controlling answer (f_y and df_z NaN) within its stale
        limit after a trajectory mode was engaged?"""
        sm = self.monitor.monitors.get('traj_ctrl')
        if self._t_engaged is None or sm is None or u is None or isinstance(u, Exception):
            return False
        return t - self._t_engaged <= sm.stale_after_s + 1e-9 and \
            math.isnan(u[1]) and math.isnan(u[2])

    def _follow_takeoff_landing(self, t, phase, v_mps):
        """The module's phase changes become modes; in its phases its airspeed is the target."""
        if phase != self._tl_phase:
            self._tl_phase = phase
            self.machine.follow_phase(t, phase)
        if self.machine.mode in TAKEOFF_LANDING_MODES and v_mps is not None and math.isfinite(v_mps):
            self.machine.targets['airspeed_kt'] = float(v_mps) / KT_TO_MPS

    def _plan_airspeed(self, t, v_mps, traj_active):
        """The plan's airspeed change (a waypoint's airspeed_kt) as the target in waypoint_nav."""
        if v_mps is None or not math.isfinite(v_mps) or not traj_active or \
                self.machine.mode != WAYPOINT_NAV:
            return
        kt = round(float(v_mps) / KT_TO_MPS, 9)
        if kt == self._plan_airspeed_kt:
            return
        first = self._plan_airspeed_kt is None
        self._plan_airspeed_kt = kt
        lo, hi = self.machine.airspeed_limits_kt
        if not lo <= kt <= hi:
            rj = {'t_s': t, 'request': {'plan_airspeed_kt': kt},
                  'reason': f'airspeed_kt {kt:.1f} outside {[lo, hi]}'}
            self.rejections.append(rj)
            self.rejected_log.append(rj)
            self.log_error(f'plan airspeed {kt:.1f} kt rejected: {rj["reason"]}')
            return
        if first and abs(kt - self.machine.targets['airspeed_kt']) < 1e-6:
            return
        self.machine.targets['airspeed_kt'] = kt
        self.log_info(f't={t:.2f} s: plan airspeed {kt:.1f} kt')

    def initial_msgs(self, stamp_ns):
        """The first stamp's mode command, published before any step (registry 'mode_cmd')."""
        return [('mode_cmd', codec.mode_cmd_to_cdr(self.initial_command(), stamp_ns))]

    def on_msgs(self, stamp_ns, m):
        """One stamp k from the serialized inputs: [('mode_cmd', bytes stamped k + 1 outer
        period)], then ('mode', dict) per transition and rejected request, and
        ('diagnostics', the status) when it changed and once per simulated second."""
        state = codec.cdr_to_state(m['odom'], m['imu'])
        air = codec.cdr_to_air_data(m['air'])[0]
        traj = u = active = v_plan = None
        if 'traj' in m:
            try:
                traj, extra = codec.cdr_to_trajectory(m['traj'])
                active = extra['active']
                v_plan = extra.get('airspeed_cmd_mps')
            except ValueError as e:
                traj = e
        if 'u' in m:
            u = codec.cdr_to_vector3(m['u'])
        tl = None
        if 'tl' in m:
            try:
                _, tx = codec.cdr_to_trajectory(m['tl'])
                code = tx.get('phase', math.nan)
                if math.isfinite(code) and 0 <= int(code) < len(TAKEOFF_LANDING_PHASES):
                    tl = (TAKEOFF_LANDING_PHASES[int(code)], tx.get('airspeed_cmd_mps'))
            except ValueError as e:
                self.log_error(f'takeoff_landing/trajectory unreadable: {e}')
        nav = None
        if 'nav' in m:
            try:
                nav = codec.cdr_to_named(m['nav'])[1]
            except ValueError as e:
                nav = e
        mc = self.step(stamp_ns * 1e-9, state, air, traj, u, active, v_plan, nav, tl)
        out = [('mode_cmd', codec.mode_cmd_to_cdr(mc, stamp_ns + self.dt_ns))]
        out += [('mode', tr) for tr in self.new_transitions]
        out += [('mode', rj) for rj in self.rejections]
        if self.status_changed or stamp_ns >= self._next_diag_ns:
            self._next_diag_ns = stamp_ns + 1_000_000_000
            out.append(('diagnostics', {'signals': self.status(), 'mode': self.machine.mode,
                                        'failsafe': self.in_failsafe,
                                        'reason': self.machine.transitions[-1]['reason']}))
        return out

    @property
    def started(self):
        """A step has been computed (the first stamp's data have been seen)."""
        return self._t_last is not None

    def initial_command(self):
        """The mode command of the first stamp, before any data (the consumers' stamp 0 must
        not wait for the trajectory chain that needs it): what the first step engages."""
        if self.engage in (WAYPOINT_NAV, TAKEOFF_ROLL):
            return ModeCommand(self.engage, None, None, self.machine.targets['airspeed_kt'] * KT_TO_MPS,
                               True, True, 1)
        return self.mode_command()

    def mode_command(self):
        a = self.machine.active()
        spd = a.get('airspeed_kt')
        return ModeCommand(a['mode'], a.get('heading_rad'), a.get('alt_m'),
                           None if spd is None else spd * KT_TO_MPS, a['plant_valid'],
                           a['traj_valid'], self.epoch)

    @property
    def in_failsafe(self):
        return self.machine.mode in FAILSAFE_MODES

    def history(self):
        """mode_history: [{t_s, mode, reason}] of every transition so far (after the
        machine's construction in standby)."""
        return [{'t_s': tr['t_s'], 'mode': tr['mode'], 'reason': tr['reason']}
                for tr in self.machine.transitions[1:]]

    def status(self):
        """[(signal, level, reason)] of the last step (the DiagnosticArray content)."""
        return [(n, lv, r) for n, (lv, r) in sorted(self.levels.items())]
