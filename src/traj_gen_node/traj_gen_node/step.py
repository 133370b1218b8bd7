"""The trajectory generation's per-step logic, ROS-free: shared by traj_gen_node and the
headless loop.

``TrajGenStep(params)`` loads the flight plan and the generator configuration from the node's
nested parameters; ``step(stamp_ns, state, air, wind_ned)`` returns ``(TrajectoryData,
footpoint_speed)`` and sets ``path_changed`` (planning added to the path: publish it) and
``status_changed`` (segment, warnings or completion changed: publish the status).
``on_msgs(stamp_ns, msgs)`` is the lockstep step on the serialized inputs (registry.NODES): the
trajectory's bytes, and the planned path (points every PATH_SPACING_M) and the status (a dict)
when they changed; the last mode command is kept while system automation is silent.
``plan_request(text)`` queues a route replacement (traj_gen/plan_request, JSON ``{id, plan}``:
a plan mapping in the YAML format, e.g. a mission uploaded by the ground station); the next
step validates it like a plan file and, when valid, flies it from the present state
(``TrajectoryGenerator.replace_plan``; in a mode that does not fly the route, from the next
engagement of waypoint_nav), and answers ``('plan_ack', {id, accepted, reasons, warnings,
t_s})`` either way.
``SCHEMA`` declares the node's parameters (autoflight_common.schema).
"""
import dataclasses
import json
import math

from autoflight_common import codec
from autoflight_common.modes import FAILSAFE_MODES, LOITER_HOLD, NEEDS_TRAJECTORY, WAYPOINT_NAV
from autoflight_common.params import ConfigError, dataclass_from
from autoflight_common.units import KT_TO_MPS
from autoflight_common.schema import LOCKSTEP, STATE, NO_DEFAULT, Param, Schema, from_dataclass, modes_param

from .feasibility import (DEFAULT_BANK_MAX_DEG, DEFAULT_MIN_HEIGHT_AGL_M, FeasibilityLimits,
                          load_feasible, require_feasible)
from .generator import GeneratorConfig, TrajectoryGenerator
from .mission import MissionError
from .plan import DEFAULT_AIRSPEED_LIMITS_KT, DEFAULT_MAX_CLIMB_GRADIENT, PlanError, parse_plan

#: GeneratorConfig's fields as parameters: (unit, description, further Param arguments)
_GENERATOR = {
    'turn_rate_dps': ('deg/s', 'design turn rate of fly-by / fly-over turns and loiters (paper: 5)',
                      {'min': 0.0}),
    'roll_rate_max_dps': ('deg/s', 'roll-rate limit of the inner loop (the clothoid length)',
                          {'min': 0.0}),
    'roll_time_constant_s': ('s', 'roll-mode time constant tau of the inner loop', {'min': 0.0}),
    'clothoid_tau_factor': ('', 'the bank builds over at least clothoid_tau_factor * tau',
                            {'min': 0.0}),
    'max_gamma_dot_dps': ('deg/s', 'limit of the flight-path-angle rate in the vertical blends '
                          '(absent: max_vert_accel_g instead)', {'min': 0.0}),
    'max_vert_accel_g': ('g', 'vertical acceleration of the vertical blends (h\'\' = a g / V^2)',
                         {'min': 0.0}),
    'max_climb_deg': ('deg', 'steepest flight-path angle of a climb on a leg', {'min': 0.0,
                                                                               'max': 90.0}),
    'max_descent_deg': ('deg', 'steepest descent angle (absent: max_climb_deg); not steeper than '
                        'the idle glide', {'min': 0.0, 'max': 90.0}),
    'g': ('m/s^2', 'gravity', {'min': 0.0}),
    'flyover_intercept_deg': ('deg', 'largest intercept angle of the fly-over rejoin',
                              {'min': 0.0, 'max': 180.0}),
    'min_radius_factor': ('', 'a fly-by radius may be shrunk to this fraction to fit a short leg',
                          {'min': 0.0}),
    'max_flyby_turn_deg': ('deg', 'larger course changes at fly-by waypoints are flown as '
                           'fly-over', {'min': 0.0, 'max': 180.0}),
    'default_loiter_turns': ('', 'turns of a loiter with neither turns nor duration_s',
                             {'min': 0.0}),
    'min_denominator': ('', 'lower bound of the footpoint-speed denominator (1 - kappa dy ...)',
                        {'min': 0.0}),
}

#: read-only: a change at run time is not applied (configure keeps flying the plan; a new
#: plan_file starts its generator with these values as they were at the start)
_WITH_PLAN = {'read_only': True}

SCHEMA = Schema('traj_gen_node', LOCKSTEP + STATE + [
    modes_param('follow the auto-flight modes (the mode command in: suspend, rejoin, '
          'loiter here)'),
    Param('plan_file', NO_DEFAULT, '', 'the flight plan: YAML, QGC .plan or QGC WPL 110 mission '
          '(by content; autoflight fly sets it); required', type='str'),
    Param('airborne', False, '', 'a mission file\'s TAKEOFF / LAND items are dropped (warned) '
          'instead of flown as takeoff: / landing: blocks (autoflight fly --airborne)',
          **_WITH_PLAN),
    Param('airspeed_limits_kt', list(DEFAULT_AIRSPEED_LIMITS_KT), 'kt', '[min, max] of the '
          'plan\'s commanded airspeed (and of airspeed_kt)', min=0.0, length=2, **_WITH_PLAN),
    Param('airspeed_kt', 0.0, 'kt', 'replaces the plan\'s commanded airspeed (autoflight fly '
          '--airspeed-kt; 0: the plan\'s)', min=0.0, **_WITH_PLAN),
    # what the plan is checked against when it is loaded (traj_gen_node.feasibility)
    Param('max_climb_gradient', DEFAULT_MAX_CLIMB_GRADIENT, '', 'steepest climb |d alt| / '
          'horizontal distance between waypoints the plan may ask (autoflight fly --max-gradient)',
          min=0.0, **_WITH_PLAN),
    Param('max_descent_gradient', DEFAULT_MAX_CLIMB_GRADIENT, '', 'the same for descents',
          min=0.0, **_WITH_PLAN),
    Param('min_height_agl_m', DEFAULT_MIN_HEIGHT_AGL_M, 'm', 'lowest height of the plan (and of '
          'the flight) above its ground elevation origin.alt_m', min=0.0, **_WITH_PLAN),
    Param('bank_max_deg', DEFAULT_BANK_MAX_DEG, 'deg', 'bank limit the turn radii are checked '
          'against (autoflight fly: the trajectory controller\'s and command transformation\'s)',
          min=0.0, max=89.0, **_WITH_PLAN),
    Param('check_wind_kt', 0.0, 'kt', 'wind speed the turn radii are checked at (autoflight fly: '
          '--wind-kt)', min=0.0, **_WITH_PLAN),
    Param('adapt', False, '', 'fly what the aircraft can: a radius below the bank limit\'s '
          'minimum raised to it, a leg steeper than max_climb/descent_gradient accepted '
          '(warned; autoflight fly --adapt)', **_WITH_PLAN),
] + from_dataclass('generator', GeneratorConfig,
                   units={k: v[0] for k, v in _GENERATOR.items()},
                   descriptions={k: v[1] for k, v in _GENERATOR.items()},
                   **{k: dict(v[2], **_WITH_PLAN) for k, v in _GENERATOR.items()}))


def generator_config(d):
    return dataclass_from(GeneratorConfig, d, 'generator')


def feasibility_limits(params):
    """The FeasibilityLimits of the node's parameters (ValueError on a bad value)."""
    return FeasibilityLimits(**{k: float(params.get(k, SCHEMA.default(k))) for k in (
        'bank_max_deg', 'max_climb_gradient', 'max_descent_gradient', 'min_height_agl_m')})


#: spacing [m] of the points of the planned path (/traj_gen/path)
PATH_SPACING_M = 25.0


class TrajGenStep:
    def __init__(self, params, log_error=None, log_info=None):
        self.log_error = log_error or (lambda msg: None)
        self.log_info = log_info or (lambda msg: None)
        self.plan_warnings = []
        self.mode_cmd = None
        self.core = None
        self._plan_file = None
        self._n_segments = -1
        self._status_key = None
        self.path_changed = False
        self.status_changed = False
        self.active = True
        self._op_mode = None
        self._op_epoch = None
        self._last = None
        self.replans = []
        self.plan_requests = []        # route replacements waiting for the next step
        self._pending_route = None     # a replacement accepted in a mode that does not fly it
        self.configure(params)

    def configure(self, params):
        plan_file = params.get('plan_file')
        if not plan_file:
            raise ConfigError('missing parameter plan_file (the flight plan YAML)')
        lim = params.get('airspeed_limits_kt', SCHEMA.default('airspeed_limits_kt'))
        lo, hi = float(lim[0]), float(lim[1])
        try:
            v_over = float(params.get('airspeed_kt', SCHEMA.default('airspeed_kt')) or 0.0)
        except (TypeError, ValueError):
            raise ConfigError(f'parameter airspeed_kt must be a number, got {params.get("airspeed_kt")!r}') from None
        airborne = bool(params.get('airborne', SCHEMA.default('airborne')))
        if v_over and not lo <= v_over <= hi:   # the plan's airspeed replaced (--airspeed-kt)
            raise ConfigError(f'parameter airspeed_kt {v_over:g} outside {lo:g}..{hi:g} kt')
        gcfg = generator_config(params.get('generator'))
        try:
            limits = feasibility_limits(params)
            wind_kt = float(params.get('check_wind_kt', SCHEMA.default('check_wind_kt')))
        except (TypeError, ValueError) as e:
            raise ConfigError(f'traj_gen_node parameters: {e}') from None
        try:
            plan, warnings = load_feasible(
                plan_file, (lo, hi), limits, wind_kt * KT_TO_MPS,
                bool(params.get('adapt', SCHEMA.default('adapt'))), gcfg,
                airspeed_kt=v_over or None, airborne=airborne,
                aircraft=False)   # blocks: geometry only (takeoff_landing_node knows the aircraft)
        except (PlanError, MissionError) as e:
            raise ConfigError(str(e)) from None
        if self.core is not None and self._plan_file == plan_file:
            return                               # a run-time parameter change: keep flying the plan
        for w in warnings:
            self.log_info(f'plan: {w}')
        self.plan_warnings = warnings
        core = TrajectoryGenerator(plan, gcfg)
        self._limits_kt = (lo, hi)
        #: what an uploaded route (plan_request) is checked against, as the plan file was
        self._feasibility = (limits, wind_kt * KT_TO_MPS,
                             bool(params.get('adapt', SCHEMA.default('adapt'))), gcfg)
        self._plan_file = plan_file
        self.plan = plan
        self.plan_warnings = warnings     # what a mission file's translation dropped or adapted
        self.core = core

    def _follow_mode(self, t, state, mc):
        """Re-plan on the operator's mode changes (failsafes keep what is flown)."""
        op = self._op_mode if mc.mode in FAILSAFE_MODES else mc.mode
        if self._op_mode is None or op is None:
            self._op_mode, self._op_epoch = op, mc.epoch
            return
        new_loiter = op == LOITER_HOLD and mc.mode == LOITER_HOLD and mc.epoch != self._op_epoch
        if op != self._op_mode or new_loiter:
            if op == WAYPOINT_NAV and self._pending_route is not None:
                self.core = self.core.replace_plan(self._pending_route, t, state.pos_ned,
                                                   state.vel_ned)
                self.replans.append({'t_s': t, 'kind': 'replace'})
                self._pending_route = None
            elif op == WAYPOINT_NAV:
                self.core = self.core.rejoin(t, state.pos_ned, state.vel_ned)
                self.replans.append({'t_s': t, 'kind': 'rejoin'})
            elif op == LOITER_HOLD:
                self.core = self.core.loiter_here(t, state.pos_ned, state.vel_ned)
                self.replans.append({'t_s': t, 'kind': 'loiter_here'})
            self._n_segments = -1                    # a new path: publish it
        self._op_mode = op
        if mc.mode not in FAILSAFE_MODES:
            self._op_epoch = mc.epoch

    def step(self, stamp_ns, state, air, wind_ned, mode_cmd=None):
        """(TrajectoryData, footpoint speed); ``mode_cmd`` (autoflight_common.modes.ModeCommand,
        None: no mode logic) suspends the trajectory in the operator modes that do not fly
        it (``active`` False: the last values are repeated) and re-plans when waypoint_nav
        (rejoin from where the aircraft is) or loiter_hold (loiter here) is engaged."""
        if mode_cmd is not None:
            self._follow_mode(stamp_ns * 1e-9, state, mode_cmd)
            self.active = self._op_mode in NEEDS_TRAJECTORY or self._op_mode is None
            if not self.active and self._last is not None:
                self.path_changed = False
                self.status_changed = False
                return dataclasses.replace(self._last[0], t_s=stamp_ns * 1e-9), self._last[1]
        core = self.core
        td = core.update(stamp_ns * 1e-9, state.pos_ned, state.vel_ned,
                         wind_ned_est=wind_ned, tas_mps=air.tas_mps)
        n = len(core.segments)
        self.path_changed = n != self._n_segments
        self._n_segments = n
        key = (td.segment, len(core.warnings), td.complete)
        self.status_changed = key != self._status_key
        self._status_key = key
        self._last = (td, core.footpoint_speed)
        return td, core.footpoint_speed

    # ------------------------------------------------------------------ route replacement
    def plan_request(self, text):
        """Queue a route replacement (the text of traj_gen/plan_request); applied and answered
        at the next step.  Returns the outputs to publish at once (none)."""
        self.plan_requests.append(text)
        return []

    def _check_request(self, text):
        """(id, FlightPlan) of a request, or raises ValueError with every problem ('; ')."""
        try:
            req = json.loads(text)
        except (TypeError, ValueError) as e:
            raise ValueError(f'not JSON: {e}') from None
        if not isinstance(req, dict) or not isinstance(req.get('plan'), dict):
            raise ValueError('a plan request is a mapping {id, plan: {...}}')
        rid = req.get('id')
        limits, wind, adapt, gcfg = self._feasibility
        try:
            plan = parse_plan(req['plan'], source='plan_request', airspeed_limits_kt=self._limits_kt,
                              max_climb_gradient=limits.max_climb_gradient,
                              max_descent_gradient=limits.max_descent_gradient,
                              warnings=[] if adapt else None, aircraft=False)
        except PlanError as e:
            raise _Refused(rid, e.lines()) from None
        # what the aircraft can fly (turn radii at the bank limit, the ground), as a plan file
        problems = []
        try:
            plan, _ = require_feasible(plan, wind, limits, adapt, gcfg)
        except PlanError as e:
            problems = e.lines()
        mine, new = self.plan.origin, plan.origin
        if mine is not None and new is not None and (
                abs(mine.lat_deg - new.lat_deg) > 1e-7 or abs(mine.lon_deg - new.lon_deg) > 1e-7):
            problems.append(f'origin {new.lat_deg:.7f}, {new.lon_deg:.7f} is not the flown '
                            f'plan\'s {mine.lat_deg:.7f}, {mine.lon_deg:.7f} (the NED frame '
                            'cannot move in flight)')
        if any(not math.isfinite(w.alt_m) for w in plan.waypoints):
            problems.append('a waypoint altitude is not finite')
        if problems:
            raise _Refused(rid, problems)
        return rid, plan

    def _apply_requests(self, stamp_ns, state, air, wind):
        out = []
        t = stamp_ns * 1e-9
        for text in self.plan_requests:
            rid = None
            try:
                rid, plan = self._check_request(text)
            except _Refused as e:
                rid, reasons = e.rid, e.reasons
            except ValueError as e:
                reasons = [str(e)]
            else:
                reasons = None
            if reasons is not None:
                self.log_error(f'plan request {rid} refused: {"; ".join(reasons)}')
                out.append(('plan_ack', {'id': rid, 'accepted': False, 'reasons': reasons,
                                         'warnings': [], 't_s': t}))
                continue
            warnings = []
            if self._op_mode in (None, WAYPOINT_NAV) or self.mode_cmd is None:
                self.core = self.core.replace_plan(plan, t, state.pos_ned, state.vel_ned,
                                                   wind_ned_est=wind, tas_mps=air.tas_mps)
                self._pending_route = None
                self.replans.append({'t_s': t, 'kind': 'replace'})
                self._n_segments = -1                # a new path: publish it
                warnings = list(self.core.warnings)
            else:
                self._pending_route = plan
                warnings = [f'flown when waypoint_nav is engaged (now {self._op_mode})']
            self.plan = plan
            self._status_key = None                  # a new status
            out.append(('plan_ack', {'id': rid, 'accepted': True, 'reasons': [],
                                     'warnings': warnings, 't_s': t}))
        self.plan_requests = []
        return out

    def path_points(self, ds_m=PATH_SPACING_M):
        return self.core.path_points(ds_m=ds_m)

    def planned_json(self):
        """The planned radii as the status message carries them (JSON)."""
        return json.dumps(self.core.planned, default=float)

    def warnings_json(self):
        return json.dumps(list(self.core.warnings))

    def status(self, td):
        """The status of the last step (the /traj_gen/status content)."""
        wp = self.core.next_waypoint
        return {'plan': self.plan.name or 'plan', 'segment': td.segment,
                'waypoint': -1 if wp is None or wp.index is None else int(wp.index),
                'segment_kind': td.segment_kind, 'complete': bool(td.complete),
                'warned': bool(self.core.warnings), 'planned': self.planned_json(),
                'warnings': self.warnings_json()}

    def on_msgs(self, stamp_ns, m):
        """One stamp from the serialized inputs: [('traj', bytes)], then ('path', [(n, e, d)])
        and ('status', dict) when they changed."""
        air, wind = codec.cdr_to_air_data(m['air'])
        self.mode_cmd = codec.held_mode_cmd(m, self.mode_cmd, self.log_error)
        state = codec.cdr_to_odom_state(m['odom'])
        acks = self._apply_requests(stamp_ns, state, air, wind) if self.plan_requests else []
        td, fs = self.step(stamp_ns, state, air, wind, self.mode_cmd)
        out = [('traj', codec.trajectory_to_cdr(td, stamp_ns, fs, self.active,
                                                self.core.airspeed_cmd_kt * KT_TO_MPS))]
        if self.path_changed:
            out.append(('path', [tuple(float(c) for c in p) for p in self.path_points()]))
        if self.status_changed:
            out.append(('status', self.status(td)))
        return out + acks


class _Refused(ValueError):
    def __init__(self, rid, reasons):
        super().__init__('; '.join(reasons))
        self.rid = rid
        self.reasons = list(reasons)
