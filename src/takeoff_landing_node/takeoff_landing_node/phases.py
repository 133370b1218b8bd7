"""The takeoff and landing phase machine (ROS-free core of takeoff_landing_node).

Deterministic: :meth:`PhaseMachine.update` takes one stamp's :class:`PhaseInputs` and returns
the phase; every transition is kept in ``transitions`` as (t_s, from, to, reason).

    takeoff_roll --CAS >= Vr--> rotate --no weight on any wheel for liftoff_confirm_s-->
    climb_out --height >= handover--> route
    route --on final (past the FAF, near the centre line, heading within capture_heading)-->
    approach --wheel height <= flare height--> flare --main-wheel contact--> rollout
    --ground speed < stop_speed--> stopped
    approach (below DH) --|dy|, |dz| or CAS out of the window for confirm_s--> go_around
    approach / flare --command_go_around()--> go_around --height >= handover--> route

``route`` is not this module's phase: the route's trajectory (traj_gen) is flown.  Weight on
wheels comes from the strut compressions of /plant/actuators (> 0: weight on that wheel);
``struts`` None (a plant without landing gear) is never on the ground.
"""
import dataclasses
import math

from autoflight_common.units import KT_TO_MPS

from autoflight_common.modes import TAKEOFF_LANDING_PHASES as PHASES  # (the one vocabulary)

(TAKEOFF_ROLL, ROTATE, CLIMB_OUT, ROUTE, APPROACH, FLARE, ROLLOUT, STOPPED,
 GO_AROUND) = PHASES
#: phases in which the aircraft is on its wheels (the ground law steers and brakes)
GROUND_PHASES = (TAKEOFF_ROLL, ROTATE, ROLLOUT, STOPPED)
#: phases whose trajectory is this module's (all but route)
OWN_PHASES = tuple(p for p in PHASES if p != ROUTE)


@dataclasses.dataclass
class MonitorConfig:
    """The automatic go-around's window below the decision height (docs/takeoff_landing.md):
    a trip lasting ``confirm_s`` commands the go-around (above DH it is ignored)."""
    max_dy_m: float = 10.0
    max_dz_m: float = 8.0
    cas_below_kt: float = 5.0        # CAS < V_app - cas_below_kt trips
    cas_above_kt: float = 15.0       # CAS > V_app + cas_above_kt trips
    confirm_s: float = 0.5
    liftoff_confirm_s: float = 0.2   # no weight on any wheel this long: airborne
    stop_speed_mps: float = 0.5
    capture_cross_m: float = 20.0    # on final: |y| below this (established on the centre line)
    capture_heading_deg: float = 10.0
    capture_before_faf_m: float = 200.0  # on final: x >= -(FAF + this), and x < 0
    capture_height_m: float = 40.0   # on final: within this of the glide path's height
    cas_filter_s: float = 0.5        # the rotation's CAS low-passed (a gust does not rotate)
    #: a wind beyond the aircraft's limits below the decision height trips the go-around too
    #: (the stabilised-approach criteria: a typical light-aircraft tailwind limit of 10 kt; the
    #: crosswind: estimate, of the order of the DA42's demonstrated 25 kt)
    max_tailwind_kt: float = 10.0
    max_crosswind_kt: float = 25.0
    #: the rotation starts this long before the CAS, at its present rate, reaches Vr (the
    #: rotation's own time to lift-off): the aircraft lifts off at about Vr
    rotation_lead_s: float = 1.0


@dataclasses.dataclass
class PhaseInputs:
    """One stamp's inputs: time, CAS [m/s], wheel height above the runway [m], runway-frame
    position (x along, y cross) [m], heading error to the runway heading [rad], ground speed
    [m/s], the deviations dy, dz of the current trajectory [m] and the struts (nose, left,
    right) [m] or None."""
    t_s: float
    cas_mps: float
    height_m: float
    x_m: float = 0.0
    y_m: float = 0.0
    track_err_rad: float = 0.0
    ground_speed_mps: float = 0.0
    dy_m: float = 0.0
    dz_m: float = 0.0
    struts: tuple = None
    #: the wind's components along the runway heading (> 0: a tailwind) and across it [m/s]
    tailwind_mps: float = 0.0
    crosswind_mps: float = 0.0

    @property
    def any_wheel(self):
        return self.struts is not None and any(s > 0.0 for s in self.struts)

    @property
    def main_wheels(self):
        return self.struts is not None and (self.struts[1] > 0.0 or self.struts[2] > 0.0)


class PhaseMachine:
    """``takeoff`` / ``landing``: the parsed blocks (runway.TakeoffConfig / LandingConfig, or
    None); ``initial`` the first phase (default: takeoff_roll with a takeoff block, else
    route)."""

    def __init__(self, takeoff=None, landing=None, monitor=None, initial=None):
        self.takeoff = takeoff
        self.landing = landing
        self.mon = monitor or MonitorConfig()
        self.phase = initial or (TAKEOFF_ROLL if takeoff is not None else ROUTE)
        if self.phase not in PHASES:
            raise ValueError(f'unknown phase {self.phase!r} (one of {", ".join(PHASES)})')
        self.transitions = []
        self._trip_since = None
        self._air_since = None
        self._ga_request = False
        self._cas_last = None           # (t, CAS) of the last stamp of the takeoff roll
        self._cas_rate = 0.0            # its rate, low-passed (1 s)
        self.trip_reason = ''
        self.t_s = None

    @property
    def index(self):
        return PHASES.index(self.phase)

    def command_go_around(self):
        """Command a go-around (taken at the next update in approach or flare); False when the
        phase does not allow one (on the ground, or not landing)."""
        if self.phase in (APPROACH, FLARE):
            self._ga_request = True
            return True
        return False

    def command_approach(self):
        """Take the final approach from the route now (without the capture conditions)."""
        if self.phase == ROUTE and self.landing is not None:
            self._go(APPROACH, 'commanded')
            return True
        return False

    def _go(self, to, reason):
        self.transitions.append((self.t_s, self.phase, to, reason))
        self.phase = to
        self._trip_since = None
        self._air_since = None

    def _monitor(self, u):
        """The reason of a go-around window trip, or ''."""
        m, ld = self.mon, self.landing
        v_app = ld.approach_airspeed_kt * KT_TO_MPS
        if abs(u.dy_m) > m.max_dy_m:
            return f'|dy| {abs(u.dy_m):.1f} m > {m.max_dy_m:g} m'
        if abs(u.dz_m) > m.max_dz_m:
            return f'|dz| {abs(u.dz_m):.1f} m > {m.max_dz_m:g} m'
        if u.cas_mps < v_app - m.cas_below_kt * KT_TO_MPS:
            return f'CAS {u.cas_mps / KT_TO_MPS:.1f} kt < V_app - {m.cas_below_kt:g} kt'
        if u.cas_mps > v_app + m.cas_above_kt * KT_TO_MPS:
            return f'CAS {u.cas_mps / KT_TO_MPS:.1f} kt > V_app + {m.cas_above_kt:g} kt'
        if u.tailwind_mps > m.max_tailwind_kt * KT_TO_MPS:
            return f'tailwind {u.tailwind_mps / KT_TO_MPS:.1f} kt > {m.max_tailwind_kt:g} kt'
        if abs(u.crosswind_mps) > m.max_crosswind_kt * KT_TO_MPS:
            return (f'crosswind {abs(u.crosswind_mps) / KT_TO_MPS:.1f} kt > '
                    f'{m.max_crosswind_kt:g} kt')
        return ''

    def _handover(self):
        cfg = self.landing if (self.phase == GO_AROUND or self.takeoff is None) else self.takeoff
        return cfg.handover_height_m if cfg is not None else math.inf

    def update(self, u: PhaseInputs):
        self.t_s = u.t_s
        m, p = self.mon, self.phase
        if p == TAKEOFF_ROLL:
            if self._cas_last is None:
                cas = u.cas_mps
            else:
                dt = u.t_s - self._cas_last[0]
                cas = self._cas_last[1]
                if dt > 0.0:
                    cas += dt / (m.cas_filter_s + dt) * (u.cas_mps - cas)
                    self._cas_rate += dt / (1.0 + dt) * ((cas - self._cas_last[1]) / dt
                                                         - self._cas_rate)
            self._cas_last = (u.t_s, cas)
            # (the low-pass lags the CAS by its rate x its time constant: led by both)
            if cas + max(self._cas_rate, 0.0) * (m.rotation_lead_s + m.cas_filter_s) >= \
                    self.takeoff.rotation_airspeed_kt * KT_TO_MPS:
                self._go(ROTATE, 'CAS >= Vr (less the rotation lead)')
        elif p == ROTATE:
            if not u.any_wheel:
                if self._air_since is None:
                    self._air_since = u.t_s
                if u.t_s - self._air_since >= m.liftoff_confirm_s - 1e-9:
                    self._go(CLIMB_OUT, 'lift-off')
            else:
                self._air_since = None
        elif p in (CLIMB_OUT, GO_AROUND):
            if u.height_m >= self._handover():
                self._go(ROUTE, 'handover height')
        elif p == ROUTE:
            ld = self.landing
            h_gp = (ld.aim_point_m - u.x_m) * math.tan(math.radians(ld.glide_path_deg)) \
                if ld is not None else 0.0
            if ld is not None and -(ld.final_approach_fix_m + m.capture_before_faf_m) <= u.x_m \
                    < 0.0 and abs(u.y_m) <= m.capture_cross_m and \
                    abs(u.track_err_rad) <= math.radians(m.capture_heading_deg) and \
                    abs(u.height_m - h_gp) <= m.capture_height_m:
                self._go(APPROACH, 'on final')
        elif p == APPROACH:
            if self._ga_request:
                self._ga_request = False
                self._go(GO_AROUND, 'commanded')
            elif u.height_m <= self.landing.flare_height_m:
                self._go(FLARE, 'flare height')
            elif u.height_m < self.landing.decision_height_m:
                why = self._monitor(u)
                if why:
                    if self._trip_since is None:
                        self._trip_since = u.t_s
                    if u.t_s - self._trip_since >= m.confirm_s - 1e-9:
                        self.trip_reason = why
                        self._go(GO_AROUND, f'below DH: {why}')
                else:
                    self._trip_since = None
            else:
                self._trip_since = None
        elif p == FLARE:
            if self._ga_request:
                self._ga_request = False
                self._go(GO_AROUND, 'commanded')
            elif u.main_wheels:
                self._go(ROLLOUT, 'main-wheel contact')
        elif p == ROLLOUT:
            if u.ground_speed_mps < m.stop_speed_mps:
                self._go(STOPPED, f'ground speed < {m.stop_speed_mps:g} m/s')
        return self.phase
