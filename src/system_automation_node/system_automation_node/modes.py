"""The auto-flight mode logic as an explicit state machine (paper Fig. 1, "system automation").

ROS-free.  Diagram, transition table and reasons: docs/modes.md.

Operator modes (requested by the operator or the plan's ``events:`` list, a request dict
``{mode, heading_rad, alt_m, airspeed_kt}`` as ``traj_gen_node.plan.PlanEvent``)::

    standby              not engaged: wings level, 1 g (u = [NaN, 0, 0]), autothrust
    waypoint_nav         trajectory controller on traj_gen's trajectory (the flight plan)
    loiter_hold          trajectory controller on traj_gen's loiter about the present position
    heading_hold         heading (course) hold; altitude hold at the altitude held on entry
    altitude_hold        altitude hold (trajectory controller on a level line); heading hold
    flight_level_change  speed by pitch at fixed thrust to alt_m, heading hold; captures into
                         altitude_hold automatically

Failsafe modes (entered only on validity, never on request)::

    failsafe_trajectory  trajectory data invalid or stale while a mode needs it: wings-level
                         heading hold on the course at the failure + altitude hold at the
                         altitude at the failure; when the trajectory has been valid for
                         ``recover_after_s`` the previous mode is re-engaged
    failsafe_plant       plant data invalid or stale (any mode): hold the last valid commands
                         with wings-level limits; when the plant data has been valid for
                         ``recover_after_s``: back to the previous mode (or to
                         failsafe_trajectory if the trajectory is still needed and invalid)
    dead_reckoning       the navigation's GNSS lost (``--sensors``) while waypoint_nav or
                         loiter_hold flies: the trajectory goes on, flown on the navigation
                         solution dead-reckoned on air data, heading and the last wind
                         estimate; when the GNSS has been valid for ``recover_after_s`` the
                         previous mode is re-engaged (the route goes on: no re-plan)

Every transition is recorded as ``{t_s, mode, reason, previous}`` in ``transitions``; an
invalid request raises :class:`RequestRejected` (a ValueError) with the reason, and is recorded
in ``rejected`` as ``{t_s, request, reason}``.
"""
import math

from autoflight_common.frames import wrap_pi
from autoflight_common.params import finite_float

from autoflight_common.modes import (  # noqa: F401 - the shared vocabulary, re-exported
    ALTITUDE_HOLD, DEAD_RECKONING, FAILSAFE_MODES, FAILSAFE_PLANT, FAILSAFE_TRAJECTORY,
    FLIGHT_LEVEL_CHANGE,
    HEADING_HOLD, LAWS, LOITER_HOLD, MODES, NEEDS_TRAJECTORY, OPERATOR_MODES, STANDBY,
    WAYPOINT_NAV, hold_command,
    APPROACH, CLIMB_OUT, FLARE, GO_AROUND, GROUND_MODES, ROLLOUT, ROTATE, STOPPED,
    TAKEOFF_LANDING_MODES, TAKEOFF_ROLL)

_AIR_OPERATOR = (STANDBY, HEADING_HOLD, ALTITUDE_HOLD, FLIGHT_LEVEL_CHANGE, LOITER_HOLD)

#: the operator transitions allowed from each operator mode (a mode to itself: new targets).
#: The failsafe modes accept no operator request except those listed here.
ALLOWED = {
    STANDBY: (WAYPOINT_NAV, HEADING_HOLD, ALTITUDE_HOLD, FLIGHT_LEVEL_CHANGE, LOITER_HOLD),
    WAYPOINT_NAV: (STANDBY, LOITER_HOLD, HEADING_HOLD, ALTITUDE_HOLD, FLIGHT_LEVEL_CHANGE),
    LOITER_HOLD: (STANDBY, LOITER_HOLD, WAYPOINT_NAV, HEADING_HOLD, ALTITUDE_HOLD,
                  FLIGHT_LEVEL_CHANGE),
    HEADING_HOLD: (STANDBY, HEADING_HOLD, WAYPOINT_NAV, ALTITUDE_HOLD, FLIGHT_LEVEL_CHANGE,
                   LOITER_HOLD),
    ALTITUDE_HOLD: (STANDBY, ALTITUDE_HOLD, WAYPOINT_NAV, HEADING_HOLD, FLIGHT_LEVEL_CHANGE,
                    LOITER_HOLD),
    FLIGHT_LEVEL_CHANGE: (STANDBY, FLIGHT_LEVEL_CHANGE, WAYPOINT_NAV, HEADING_HOLD,
                          ALTITUDE_HOLD, LOITER_HOLD),
    # in the trajectory failsafe the operator may take over with a mode that does not need
    # the trajectory (or disengage); waypoint_nav / loiter_hold wait for the recovery
    FAILSAFE_TRAJECTORY: (STANDBY, HEADING_HOLD, ALTITUDE_HOLD, FLIGHT_LEVEL_CHANGE),
    FAILSAFE_PLANT: (),
    # dead reckoning: the operator may take over with a mode that does not need the position
    DEAD_RECKONING: (STANDBY, HEADING_HOLD, ALTITUDE_HOLD, FLIGHT_LEVEL_CHANGE),
    # the takeoff and landing phases (entered by the module's phase, docs/modes.md): on the
    # ground no operator mode; in the air the operator may take over, and command a go-around
    # during the approach and the flare
    **{m: () for m in GROUND_MODES},
    CLIMB_OUT: _AIR_OPERATOR + (WAYPOINT_NAV,),
    APPROACH: _AIR_OPERATOR + (WAYPOINT_NAV, GO_AROUND),
    FLARE: (GO_AROUND,),
    GO_AROUND: _AIR_OPERATOR + (WAYPOINT_NAV,),
}

#: the reason recorded when the takeoff and landing module enters a phase (docs/modes.md)
PHASE_REASONS = {
    TAKEOFF_ROLL: 'takeoff: ground roll at takeoff power', ROTATE: 'takeoff: rotation speed',
    CLIMB_OUT: 'takeoff: lift-off', WAYPOINT_NAV: 'handover height: the route rejoined',
    APPROACH: 'final approach captured', FLARE: 'flare height', ROLLOUT: 'touchdown',
    STOPPED: 'stopped on the runway',
    GO_AROUND: 'go-around: approach not stable below the decision height',
}

REQUEST_KEYS = ('mode', 'heading_rad', 'alt_m', 'airspeed_kt', 't_s')


class RequestRejected(ValueError):
    """An operator request that the machine refuses; ``reason`` says why."""

    def __init__(self, reason):
        super().__init__(reason)
        self.reason = reason


def _num(v, name):
    return None if v is None else finite_float(v, name, RequestRejected)


class ModeMachine:
    """The mode state machine.

    Configuration (``from_params`` reads the same keys from a nested dict):

    recover_after_s     validity must have lasted this long before a failsafe is left [s]
    alt_limits_m        (min, max) altitude targets accepted [m MSL]
    airspeed_limits_kt  (min, max) airspeed targets accepted [kt]
    capture_min_m       flight level change: capture into altitude hold when
    capture_tau_s         |h - h_target| < max(capture_min_m, capture_tau_s * |vertical speed|)
                        (same law as autopilot_node.modes.FlightLevelChange.captured)
    airspeed_kt         the initial airspeed target [kt]
    """

    def __init__(self, recover_after_s=2.0, alt_limits_m=(100.0, 6000.0),
                 airspeed_limits_kt=(70.0, 170.0), capture_min_m=30.0, capture_tau_s=4.4,
                 airspeed_kt=90.0, t0_s=0.0):
        self.recover_after_s = float(recover_after_s)
        self.alt_limits_m = (float(alt_limits_m[0]), float(alt_limits_m[1]))
        self.airspeed_limits_kt = (float(airspeed_limits_kt[0]), float(airspeed_limits_kt[1]))
        self.capture_min_m = float(capture_min_m)
        self.capture_tau_s = float(capture_tau_s)
        for nm, v in (('recover_after_s', self.recover_after_s),
                      ('capture_min_m', self.capture_min_m),
                      ('capture_tau_s', self.capture_tau_s)):
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f'parameter {nm} must be finite and >= 0, got {v}')
        for nm, (a, b) in (('alt_limits_m', self.alt_limits_m),
                           ('airspeed_limits_kt', self.airspeed_limits_kt)):
            if not (math.isfinite(a) and math.isfinite(b) and a < b):
                raise ValueError(f'parameter {nm} must be [min, max] with min < max, got {[a, b]}')
        a_kt = float(airspeed_kt)
        if not self.airspeed_limits_kt[0] <= a_kt <= self.airspeed_limits_kt[1]:
            raise ValueError(f'parameter airspeed_kt must be within {list(self.airspeed_limits_kt)}, '
                             f'got {airspeed_kt}')
        self.mode = STANDBY
        self.previous = None                 # the mode to re-engage after a failsafe
        self.targets = {'heading_rad': None, 'alt_m': None, 'airspeed_kt': a_kt}
        self._saved_targets = None           # targets of `previous`
        self.plant_valid = True
        self.traj_valid = True
        self.nav_valid = True                # the navigation's GNSS (--sensors)
        self._valid_since = {'plant': t0_s, 'trajectory': t0_s, 'navigation': t0_s}
        self.nav = {'alt_m': None, 'heading_rad': None, 'vs_mps': None}
        self.transitions = [{'t_s': float(t0_s), 'mode': STANDBY, 'reason': 'start',
                             'previous': None}]
        self.rejected = []
        self.t_s = float(t0_s)

    @classmethod
    def from_params(cls, params, t0_s=0.0):
        keys = ('recover_after_s', 'alt_limits_m', 'airspeed_limits_kt', 'capture_min_m',
                'capture_tau_s', 'airspeed_kt')
        p = dict(params or {})
        bad = sorted(set(p) - set(keys))
        if bad:
            raise ValueError(f'unknown parameter {bad[0]} (known: {", ".join(keys)})')
        for k in ('alt_limits_m', 'airspeed_limits_kt'):
            if k in p:
                v = p[k]
                if not (isinstance(v, (list, tuple)) and len(v) == 2):
                    raise ValueError(f'parameter {k} must be [min, max], got {v!r}')
                try:
                    p[k] = (float(v[0]), float(v[1]))
                except (TypeError, ValueError):
                    raise ValueError(f'parameter {k} must be [min, max] numbers, got {v!r}') from None
        for k in ('recover_after_s', 'capture_min_m', 'capture_tau_s', 'airspeed_kt'):
            if k in p:
                try:
                    p[k] = float(p[k])
                except (TypeError, ValueError):
                    raise ValueError(f'parameter {k} must be a number, got {p[k]!r}') from None
        return cls(t0_s=t0_s, **p)

    # ------------------------------------------------------------------ queries
    @property
    def in_failsafe(self):
        return self.mode in FAILSAFE_MODES

    @property
    def laws(self):
        """(lateral, vertical, thrust) law names of the active mode (see ``LAWS``)."""
        return LAWS[self.mode]

    def active(self):
        """What the auto-flight system flies now: a dict for the node to publish."""
        lat, vert, thr = LAWS[self.mode]
        return {'mode': self.mode, 'lateral': lat, 'vertical': vert, 'thrust': thr,
                'previous': self.previous, 'plant_valid': self.plant_valid,
                'traj_valid': self.traj_valid, **self.targets}

    # ------------------------------------------------------------------ internals
    def _record(self, t_s, mode, reason):
        self.transitions.append({'t_s': float(t_s), 'mode': mode, 'reason': reason,
                                 'previous': self.mode})
        self.mode = mode

    def _reject(self, t_s, req, reason):
        self.rejected.append({'t_s': float(t_s), 'request': dict(req) if isinstance(req, dict)
                              else req, 'reason': reason})
        raise RequestRejected(reason)

    def _current_alt(self):
        return self.nav['alt_m']

    def _current_heading(self):
        return self.nav['heading_rad']

    # ------------------------------------------------------------------ operator requests
    def request(self, t_s, req):
        """Apply an operator request; returns the recorded transition dict.

        ``req`` is a dict (``mode`` plus optional ``heading_rad``, ``alt_m``, ``airspeed_kt``;
        None = not given) or an object with those attributes (``PlanEvent``).  Raises
        :class:`RequestRejected` (ValueError) with the reason when the request is refused;
        the machine is then unchanged."""
        t = float(t_s) if t_s is not None and math.isfinite(float(t_s)) else self.t_s
        if not isinstance(req, dict):
            if hasattr(req, 'mode'):
                req = {k: getattr(req, k, None) for k in REQUEST_KEYS[:4]}
            else:
                self._reject(t, {'request': repr(req)}, f'a request must be a mapping, got {type(req).__name__}')
        bad = sorted(set(req) - set(REQUEST_KEYS))
        if bad:
            self._reject(t, req, f'unknown request field {bad[0]!r}')
        mode = req.get('mode')
        if not isinstance(mode, str) or mode not in MODES:
            self._reject(t, req, f'unknown mode {mode!r} (modes: {", ".join(OPERATOR_MODES)})')
        if mode in FAILSAFE_MODES:
            self._reject(t, req, f'{mode} is entered on invalid data only, not on request')
        if mode in TAKEOFF_LANDING_MODES and mode != GO_AROUND:
            self._reject(t, req, f'{mode} is entered by the takeoff and landing module only')
        try:
            hdg = _num(req.get('heading_rad'), 'heading_rad')
            alt = _num(req.get('alt_m'), 'alt_m')
            spd = _num(req.get('airspeed_kt'), 'airspeed_kt')
        except RequestRejected as e:
            self._reject(t, req, e.reason)
        if mode not in ALLOWED[self.mode]:
            why = {**{g: f'{g}: on the ground, no operator mode' for g in GROUND_MODES},
                   FAILSAFE_PLANT: 'plant data invalid: no mode change until it recovers',
                   FAILSAFE_TRAJECTORY: 'trajectory data invalid: '
                                        f'{mode} needs it (re-engaged on recovery)',
                   DEAD_RECKONING: 'navigation invalid (GNSS lost): '
                                   f'{mode} re-engaged when it recovers'}
            self._reject(t, req, why.get(self.mode, f'transition {self.mode} -> {mode} not allowed'))
        if mode in NEEDS_TRAJECTORY and not self.traj_valid:
            self._reject(t, req, f'trajectory data invalid: {mode} needs it')
        if not self.plant_valid:
            self._reject(t, req, 'plant data invalid')       # (unreachable: failsafe_plant)
        if alt is not None and not self.alt_limits_m[0] <= alt <= self.alt_limits_m[1]:
            self._reject(t, req, f'alt_m {alt:.1f} outside {list(self.alt_limits_m)}')
        if spd is not None and not self.airspeed_limits_kt[0] <= spd <= self.airspeed_limits_kt[1]:
            self._reject(t, req, f'airspeed_kt {spd:.1f} outside {list(self.airspeed_limits_kt)}')
        # targets of the new mode
        tg = dict(self.targets)
        if spd is not None:
            tg['airspeed_kt'] = spd
        if mode in (HEADING_HOLD, ALTITUDE_HOLD, FLIGHT_LEVEL_CHANGE):
            if hdg is not None:
                tg['heading_rad'] = wrap_pi(hdg)
            elif mode != self.mode or tg['heading_rad'] is None:
                cur = self._current_heading()
                if cur is None:
                    self._reject(t, req, f'{mode}: no heading_rad given and no course known yet')
                tg['heading_rad'] = wrap_pi(cur)
            if mode == FLIGHT_LEVEL_CHANGE:
                if alt is None:
                    self._reject(t, req, 'flight_level_change needs alt_m')
                tg['alt_m'] = alt
            elif alt is not None:
                tg['alt_m'] = alt
            elif mode != self.mode or tg['alt_m'] is None:
                cur = self._current_alt()
                if cur is None:
                    self._reject(t, req, f'{mode}: no alt_m given and no altitude known yet')
                tg['alt_m'] = cur
        else:
            if hdg is not None or alt is not None:
                self._reject(t, req, f'{mode} takes no heading_rad / alt_m (the trajectory '
                                     f'or the mode defines them)' if mode != STANDBY else
                             'standby takes no heading_rad / alt_m')
            tg['heading_rad'] = None
            tg['alt_m'] = None
        reason = 'operator request' if mode != self.mode else 'operator request: new targets'
        if self.mode in (FAILSAFE_TRAJECTORY, DEAD_RECKONING):
            reason = ('operator request during trajectory failsafe' if self.mode == FAILSAFE_TRAJECTORY
                      else 'operator request during dead reckoning')
            self.previous, self._saved_targets = None, None
        self.targets = tg
        self._record(t, mode, reason)
        self.t_s = max(self.t_s, t)
        # a flight level change already at its target captures at once
        self._check_capture(t)
        return self.transitions[-1]

    def follow_phase(self, t_s, phase):
        """The takeoff and landing module entered ``phase`` (a TAKEOFF_LANDING_MODES name, or
        'route': its handover to the route, waypoint_nav): the mode follows, with the phase's
        reason, unless a failsafe holds or the module is handing over to the route while the
        mode is not one of its phases.  Returns the transition or None."""
        t = float(t_s)
        target = WAYPOINT_NAV if phase == 'route' else phase
        if target == self.mode or self.mode in FAILSAFE_MODES:
            return None
        if target == WAYPOINT_NAV and self.mode not in TAKEOFF_LANDING_MODES:
            return None
        if target not in TAKEOFF_LANDING_MODES and target != WAYPOINT_NAV:
            return None
        # a landing phase is entered from the route (or the module's own phases), never from
        # an operator mode the operator chose instead
        if target in (APPROACH, FLARE) and self.mode not in (WAYPOINT_NAV,) + TAKEOFF_LANDING_MODES:
            return None
        self.targets = dict(self.targets, heading_rad=None, alt_m=None)
        self._record(t, target, PHASE_REASONS[target])
        self.t_s = max(self.t_s, t)
        return self.transitions[-1]

    def try_request(self, t_s, req):
        """(True, transition) or (False, reason): :meth:`request` without the exception."""
        try:
            return True, self.request(t_s, req)
        except RequestRejected as e:
            return False, e.reason

    # ------------------------------------------------------------------ validity and capture
    def capture_band_m(self, vs_mps):
        return max(self.capture_min_m, self.capture_tau_s * abs(vs_mps))

    def _check_capture(self, t):
        if self.mode != FLIGHT_LEVEL_CHANGE:
            return
        h, vs = self.nav['alt_m'], self.nav['vs_mps']
        if h is None or self.targets['alt_m'] is None:
            return
        dh = self.targets['alt_m'] - h
        if abs(dh) < self.capture_band_m(vs or 0.0):
            self._record(t, ALTITUDE_HOLD, f'altitude captured (|dh| = {abs(dh):.1f} m)')

    def update(self, t_s, plant_valid, traj_valid, alt_m=None, heading_rad=None, vs_mps=None,
               plant_reason='', traj_reason='', nav_valid=True, nav_reason=''):
        """Validity flags (from :class:`..monitor.Monitor` groups) and the navigation state at
        sim time ``t_s``; applies failsafe entry/exit and the FLC capture.  Returns the new
        transitions (list of dicts, usually empty).  ``heading_rad`` is the course (or heading)
        a heading hold holds on engagement; ``vs_mps`` the vertical speed (> 0 climbing);
        ``nav_valid`` False: the navigation's GNSS is lost (dead reckoning)."""
        t = float(t_s)
        n0 = len(self.transitions)
        for k, v in (('alt_m', alt_m), ('heading_rad', heading_rad), ('vs_mps', vs_mps)):
            if v is not None:
                try:
                    x = float(v)
                except (TypeError, ValueError):
                    x = math.nan
                if math.isfinite(x):       # an invalid value never replaces a good one
                    self.nav[k] = x
        plant_valid, traj_valid = bool(plant_valid), bool(traj_valid)
        if plant_valid and not self.plant_valid:
            self._valid_since['plant'] = t
        if traj_valid and not self.traj_valid:
            self._valid_since['trajectory'] = t
        nav_valid = bool(nav_valid)
        if nav_valid and not self.nav_valid:
            self._valid_since['navigation'] = t
        self.plant_valid, self.traj_valid, self.nav_valid = plant_valid, traj_valid, nav_valid
        self.t_s = max(self.t_s, t)

        if not plant_valid:
            if self.mode != FAILSAFE_PLANT:
                if self.mode not in (FAILSAFE_TRAJECTORY, DEAD_RECKONING):
                    self.previous, self._saved_targets = self.mode, dict(self.targets)
                self._record(t, FAILSAFE_PLANT,
                             'plant data invalid' + (f': {plant_reason}' if plant_reason else ''))
            return self.transitions[n0:]

        needs_traj = (self.mode in NEEDS_TRAJECTORY
                      or (self.mode in FAILSAFE_MODES and self.previous in NEEDS_TRAJECTORY))
        if self.mode == FAILSAFE_PLANT:
            if t - self._valid_since['plant'] >= self.recover_after_s:
                if needs_traj and not traj_valid:
                    self._enter_traj_failsafe(t, 'plant data recovered, trajectory data invalid'
                                              + (f': {traj_reason}' if traj_reason else ''))
                elif needs_traj and not nav_valid:
                    self._record(t, DEAD_RECKONING, 'plant data recovered, ' + _dr_reason(nav_reason))
                else:
                    self._reengage(t, 'plant data recovered')
            return self.transitions[n0:]

        if not traj_valid and self.mode in NEEDS_TRAJECTORY:
            if self.mode != DEAD_RECKONING:
                self.previous, self._saved_targets = self.mode, dict(self.targets)
            self._enter_traj_failsafe(t, 'trajectory data invalid'
                                      + (f': {traj_reason}' if traj_reason else ''))
        elif self.mode == FAILSAFE_TRAJECTORY and traj_valid and \
                t - self._valid_since['trajectory'] >= self.recover_after_s:
            if not nav_valid and self.previous in NEEDS_TRAJECTORY:
                self._record(t, DEAD_RECKONING, 'trajectory data recovered, '
                             + _dr_reason(nav_reason))
            else:
                self._reengage(t, 'trajectory data recovered')
        elif not nav_valid and self.mode in (WAYPOINT_NAV, LOITER_HOLD):
            self.previous, self._saved_targets = self.mode, dict(self.targets)
            self._record(t, DEAD_RECKONING, _dr_reason(nav_reason))
        elif self.mode == DEAD_RECKONING and nav_valid and \
                t - self._valid_since['navigation'] >= self.recover_after_s:
            self._reengage(t, 'navigation recovered (GNSS)')
        self._check_capture(t)
        return self.transitions[n0:]

    def _enter_traj_failsafe(self, t, reason):
        # wings-level heading hold on the present course, altitude hold at the present altitude
        tg = dict(self.targets)
        tg['heading_rad'] = self.nav['heading_rad'] if self.nav['heading_rad'] is not None \
            else (tg['heading_rad'] if tg['heading_rad'] is not None else 0.0)
        tg['alt_m'] = self.nav['alt_m'] if self.nav['alt_m'] is not None else tg['alt_m']
        self.targets = tg
        self._record(t, FAILSAFE_TRAJECTORY, reason)

    def _reengage(self, t, reason):
        mode = self.previous if self.previous is not None else STANDBY
        if self._saved_targets is not None:
            self.targets = dict(self._saved_targets)
        if mode in (HEADING_HOLD, ALTITUDE_HOLD, FLIGHT_LEVEL_CHANGE):
            # targets that were captured on entry stay; fill any gap from the present state
            if self.targets.get('heading_rad') is None:
                self.targets['heading_rad'] = self.nav['heading_rad'] or 0.0
            if self.targets.get('alt_m') is None:
                self.targets['alt_m'] = self.nav['alt_m']
        self.previous, self._saved_targets = None, None
        self._record(t, mode, f'{reason}: re-engaged {mode}')


def _dr_reason(nav_reason):
    return ('navigation invalid' + (f': {nav_reason}' if nav_reason else '')
            + ': dead reckoning on air data, heading and the last wind estimate')
