"""The auto-flight modes' shared vocabulary (ROS-free): names, wire codes, and what each flies.

The mode logic itself is ``system_automation_node.modes.ModeMachine`` (docs/modes.md); the
consumers of ``/autoflight/mode_cmd`` (autopilot_node, traj_gen_node, cmd_transform_node and
the headless loop) only need this table, so it lives here and is imported, never copied.
"""
import math

STANDBY = 'standby'
WAYPOINT_NAV = 'waypoint_nav'
ALTITUDE_HOLD = 'altitude_hold'
HEADING_HOLD = 'heading_hold'
FLIGHT_LEVEL_CHANGE = 'flight_level_change'
LOITER_HOLD = 'loiter_hold'
FAILSAFE_TRAJECTORY = 'failsafe_trajectory'
FAILSAFE_PLANT = 'failsafe_plant'
#: the navigation's GNSS is lost (`--sensors`): the trajectory is flown on the dead-reckoned
#: navigation solution (air data, heading and the last wind estimate) until the GNSS is back
DEAD_RECKONING = 'dead_reckoning'

#: the phases of the automatic takeoff and landing module (takeoff_landing_node, docs/modes.md,
#: docs/takeoff_landing.md): entered when the module's phase changes (the route between them is
#: waypoint_nav); go_around also on an operator's request during the approach or the flare
TAKEOFF_ROLL = 'takeoff_roll'
ROTATE = 'rotate'
CLIMB_OUT = 'climb_out'
APPROACH = 'approach'
FLARE = 'flare'
ROLLOUT = 'rollout'
STOPPED = 'stopped'
GO_AROUND = 'go_around'

OPERATOR_MODES = (STANDBY, WAYPOINT_NAV, ALTITUDE_HOLD, HEADING_HOLD, FLIGHT_LEVEL_CHANGE,
                  LOITER_HOLD)
FAILSAFE_MODES = (FAILSAFE_TRAJECTORY, FAILSAFE_PLANT, DEAD_RECKONING)  # (codes: appended)
TAKEOFF_LANDING_MODES = (TAKEOFF_ROLL, ROTATE, CLIMB_OUT, APPROACH, FLARE, ROLLOUT, STOPPED,
                         GO_AROUND)                                      # (codes: appended)
#: the takeoff and landing phases on the ground (the ground-roll law steers; no route)
GROUND_MODES = (TAKEOFF_ROLL, ROTATE, ROLLOUT, STOPPED)
MODES = OPERATOR_MODES + FAILSAFE_MODES + TAKEOFF_LANDING_MODES
#: the module's phases, its wire code the index (takeoff_landing/trajectory ``phase``): its
#: modes, and 'route' (not the module's: traj_gen's route is flown, waypoint_nav)
ROUTE_PHASE = 'route'
TAKEOFF_LANDING_PHASES = (TAKEOFF_ROLL, ROTATE, CLIMB_OUT, ROUTE_PHASE, APPROACH, FLARE, ROLLOUT,
                          STOPPED, GO_AROUND)

#: modes that fly traj_gen's trajectory (and so need valid trajectory data)
NEEDS_TRAJECTORY = (WAYPOINT_NAV, LOITER_HOLD, DEAD_RECKONING)

#: what each mode flies: (lateral law, vertical law, thrust)
LAWS = {
    STANDBY: ('wings_level', 'one_g', 'autothrust'),
    WAYPOINT_NAV: ('trajectory', 'trajectory', 'autothrust'),
    LOITER_HOLD: ('trajectory', 'trajectory', 'autothrust'),
    HEADING_HOLD: ('heading_hold', 'altitude_hold', 'autothrust'),
    ALTITUDE_HOLD: ('heading_hold', 'altitude_hold', 'autothrust'),
    FLIGHT_LEVEL_CHANGE: ('heading_hold', 'flight_level_change', 'fixed'),
    FAILSAFE_TRAJECTORY: ('heading_hold', 'altitude_hold', 'autothrust'),
    FAILSAFE_PLANT: ('hold_wings_level', 'hold', 'hold'),
    DEAD_RECKONING: ('trajectory', 'trajectory', 'autothrust'),
    # the takeoff and landing module's trajectory (traj_ctrl flies the active source; the
    # module's ground command overrides the throttle in the takeoff, the flare and the rollout,
    # and every flight channel on the ground)
    **{m: ('trajectory', 'trajectory', 'autothrust') for m in TAKEOFF_LANDING_MODES},
}

#: names of the per-step named vector /autoflight/mode_cmd (sensor_msgs/JointState)
MODE_CMD_NAMES = ('mode_code', 'heading_rad', 'alt_m', 'airspeed_mps', 'plant_valid',
                  'traj_valid', 'epoch')


#: the default of the node parameter ``modes``
MODES_DEFAULT = True


def uses_modes(params):
    """The node parameter ``modes`` (default true): follow /autoflight/mode_cmd."""
    from .params import ConfigError
    v = params.get('modes', MODES_DEFAULT)
    if not isinstance(v, bool):
        raise ConfigError(f'parameter modes must be true or false, got {v!r}')
    return v


def mode_code(name):
    """The wire code of a mode name (its index in ``MODES``)."""
    try:
        return MODES.index(name)
    except ValueError:
        raise ValueError(f'unknown mode {name!r} (modes: {", ".join(MODES)})') from None


def mode_name(code):
    """The mode name of a wire code; ValueError for anything else (NaN, out of range)."""
    try:
        c = float(code)
    except (TypeError, ValueError):
        raise ValueError(f'mode code must be a number, got {code!r}') from None
    if not (math.isfinite(c) and c == int(c) and 0 <= int(c) < len(MODES)):
        raise ValueError(f'invalid mode code {code!r}')
    return MODES[int(c)]


class ModeCommand:
    """The active mode and its targets as the consumers read them (None: no target).

    ``epoch`` counts the mode transitions: a consumer sees a (re-)engagement of the same mode
    name as a change of epoch (e.g. traj_gen re-plans when waypoint_nav is engaged again)."""

    __slots__ = ('mode', 'heading_rad', 'alt_m', 'airspeed_mps', 'plant_valid', 'traj_valid',
                 'epoch')

    def __init__(self, mode=WAYPOINT_NAV, heading_rad=None, alt_m=None, airspeed_mps=None,
                 plant_valid=True, traj_valid=True, epoch=0):
        if mode not in MODES:
            raise ValueError(f'unknown mode {mode!r}')
        self.mode = mode
        self.heading_rad = heading_rad
        self.alt_m = alt_m
        self.airspeed_mps = airspeed_mps
        self.plant_valid = bool(plant_valid)
        self.traj_valid = bool(traj_valid)
        self.epoch = int(epoch)

    @property
    def laws(self):
        return LAWS[self.mode]

    def __eq__(self, other):
        return isinstance(other, ModeCommand) and all(
            _same(getattr(self, k), getattr(other, k)) for k in self.__slots__)

    def __repr__(self):
        return 'ModeCommand(' + ', '.join(f'{k}={getattr(self, k)!r}' for k in self.__slots__) + ')'


def _same(a, b):
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def _opt(v):
    return math.nan if v is None else float(v)


def mode_cmd_values(mc):
    """The values of /autoflight/mode_cmd (``MODE_CMD_NAMES`` order; NaN: no target)."""
    return (float(mode_code(mc.mode)), _opt(mc.heading_rad), _opt(mc.alt_m), _opt(mc.airspeed_mps),
            1.0 if mc.plant_valid else 0.0, 1.0 if mc.traj_valid else 0.0, float(mc.epoch))


_MODE_CMD_SET = frozenset(MODE_CMD_NAMES)


def mode_cmd_from_dict(d):
    """ModeCommand from the received named vector (a dict); ValueError when malformed."""
    if not d.keys() >= _MODE_CMD_SET:
        missing = [n for n in MODE_CMD_NAMES if n not in d]
        raise ValueError(f'mode command lacks {missing}')

    def tgt(k):
        v = float(d[k])
        return v if math.isfinite(v) else None
    ep = float(d['epoch'])
    if not math.isfinite(ep):
        raise ValueError(f'invalid mode epoch {d["epoch"]!r}')
    return ModeCommand(mode_name(d['mode_code']), tgt('heading_rad'), tgt('alt_m'),
                       tgt('airspeed_mps'), float(d['plant_valid']) > 0.5,
                       float(d['traj_valid']) > 0.5, int(ep))


def hold_command(u_last, bank_limit_rad=0.0, dfz_limit_g=0.05, gamma_K=0.0):
    """The plant failsafe's outer-loop command: the last valid ``u_ol_nrm_K`` held with
    wings-level limits (|bank| <= ``bank_limit_rad``, 0 = wings level; |df_z/g| <=
    ``dfz_limit_g``).  A missing or non-finite last command gives wings level, 1 g."""
    try:
        fy = float(u_last[1])
        dfz = float(u_last[2])
    except (TypeError, ValueError, IndexError):
        fy, dfz = 0.0, 0.0
    fy = fy if math.isfinite(fy) else 0.0
    dfz = dfz if math.isfinite(dfz) else 0.0
    fy_max = math.tan(max(0.0, min(float(bank_limit_rad), 1.4))) * math.cos(gamma_K)
    fy = min(max(fy, -fy_max), fy_max)
    dfz = min(max(dfz, -dfz_limit_g), dfz_limit_g)
    return (math.nan, fy, dfz)
