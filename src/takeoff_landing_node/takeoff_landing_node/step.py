"""The automatic takeoff and landing's per-step logic, ROS-free: shared by takeoff_landing_node
and the headless loop (once the integrator adds ``NODES['takeoff_landing_node']``).

``TakeoffLandingStep(params)`` reads the plan's ``takeoff:`` and ``landing:`` blocks
(runway.parse_blocks) from the same plan file traj_gen_node flies (parameter ``plan_file``) or
from the YAML text ``plan_yaml``; ``on_msgs(stamp_ns, msgs)`` takes 'odom', 'imu', 'air', 'act'
(the plant's /plant/actuators: the strut compressions) and the optional 'mode' and returns

* ``('traj', bytes)``: a JointState in exactly traj_gen's /traj_gen/trajectory wire form
  (codec.trajectory_to_cdr's names) plus ``phase`` (index into phases.PHASES); ``active`` is 1
  when this module's trajectory is the one to fly (every phase but route), 0 otherwise;
* ``('ground_cmd', bytes)``: a JointState of ACTUATOR_NAMES + GROUND_ACTUATOR_NAMES, NaN where
  the inner loop's own value is kept (ground.GroundLaw), stamped with the inputs' stamp.

``command_go_around()`` commands a go-around (approach or flare); ``phase``, ``transitions``.
``SCHEMA`` declares the node's parameters (autoflight_common.schema).
"""
import math

import numpy as np
import yaml

from autoflight_common import codec, wire
from autoflight_common.frames import wrap_pi
from autoflight_common.modes import GO_AROUND as GO_AROUND_MODE, TAKEOFF_LANDING_MODES
from autoflight_common.params import ConfigError, dataclass_from
from autoflight_common.schema import LOCKSTEP, STATE, Param, Schema, from_dataclass, modes_param
from autoflight_common.units import DEG_TO_RAD, KT_TO_MPS

from .ground import GROUND_CMD_NAMES, GroundGains, GroundInputs, GroundLaw
from .phases import (APPROACH, CLIMB_OUT, FLARE, GO_AROUND, OWN_PHASES, PHASES, ROLLOUT, ROTATE,
                     ROUTE, STOPPED, TAKEOFF_ROLL, MonitorConfig, PhaseInputs, PhaseMachine)
from .profile import Flat, LandingProfile, SlopeBlend, TrajectoryOnProfile
from traj_gen_node.runway import DEFAULT_CG_HEIGHT_M, BlockError, climb_gradient_rad, density_ratio, Aircraft, \
    parse_blocks

NAN = float('nan')
#: the names of the 'traj' output: traj_gen's trajectory wire names, then the phase index
TRAJ_OUT_NAMES = wire.TRAJ_NAMES + wire.TRAJ_OPTIONAL + ('phase',)

_RO = {'read_only': True}

#: GroundGains' fields as parameters: (unit, description)
_GROUND = {
    'k_y': ('rad/m', 'steering per m of centre-line deviation dy'),
    'k_yd': ('rad s/m', 'steering per m/s of dy_dot'),
    'k_psi': ('rad/rad', 'steering per rad of heading error psi - psi_R'),
    'nose_wheel_max_deg': ('deg', 'nose-wheel steering limit'),
    'k_rudder': ('', 'rudder per rad of steering'),
    'k_crosswind': ('rad s/m', 'right rudder per m/s of crosswind from the left (weathercock)'),
    'rudder_max_deg': ('deg', 'rudder limit on the ground'),
    'k_aileron': ('rad s/m', 'aileron into the wind per m/s of crosswind (at low speed)'),
    'aileron_fade_mps': ('m/s', 'the crosswind aileron fades as (this / airspeed)^2 above it'),
    'k_phi': ('rad/rad', 'wings level on the wheels: aileron per rad of bank'),
    'k_p': ('rad s/rad', 'wings level on the wheels: aileron per rad/s of roll rate'),
    'aileron_max_deg': ('deg', 'aileron limit on the ground'),
    'decel_mps2': ('m/s^2', 'target deceleration of the rollout (brake PI)'),
    'k_brake_p': ('s^2/m', 'brake per m/s^2 of deceleration error'),
    'k_brake_i': ('s/m', 'brake per m/s of integrated deceleration error'),
    'takeoff_power': ('', 'throttle lever of takeoff_roll, rotate, climb_out, go_around'),
    'idle': ('', 'throttle lever from the retard height to stopped'),
    'elevator_roll_deg': ('deg', 'elevator of the takeoff roll (negative: nose-up relief)'),
    'rotation_pitch_deg': ('deg', 'pitch attitude target of the rotation'),
    'k_theta': ('rad/rad', 'elevator per rad of pitch error in the rotation'),
    'k_q': ('rad s/rad', 'elevator per rad/s of pitch rate in the rotation'),
    'elevator_max_deg': ('deg', 'elevator limit of the rotation law'),
    'elevator_rollout_deg': ('deg', 'elevator of the rollout and when stopped'),
    'k_decrab': ('rad/rad', 'flare: rudder per rad of heading error to the runway (decrab)'),
    'k_decrab_r': ('rad s/rad', 'flare: rudder per rad/s of yaw rate'),
    'decrab_height_m': ('m', 'flare: the decrab from this wheel height above the runway on'),
    'decrab_wings_level': ('', 'flare: the decrab holds the wings level (the aileron law '
                           'decrab_k_phi, decrab_k_p instead of the trajectory controller\'s bank)'),
    'decrab_k_phi': ('rad/rad', 'flare, decrab: aileron per rad of bank'),
    'decrab_k_p': ('rad s/rad', 'flare, decrab: aileron per rad/s of roll rate'),
}
#: MonitorConfig's fields as parameters: (unit, description)
_MONITOR = {
    'max_dy_m': ('m', 'go-around below DH when |dy| exceeds this'),
    'max_dz_m': ('m', 'go-around below DH when |dz| exceeds this'),
    'cas_below_kt': ('kt', 'go-around below DH when CAS < V_app - this'),
    'cas_above_kt': ('kt', 'go-around below DH when CAS > V_app + this'),
    'confirm_s': ('s', 'a window trip must last this long'),
    'liftoff_confirm_s': ('s', 'no weight on any wheel this long: lift-off'),
    'stop_speed_mps': ('m/s', 'rollout -> stopped below this ground speed'),
    'capture_cross_m': ('m', 'route -> approach: |cross-track| below this'),
    'capture_heading_deg': ('deg', 'route -> approach: |track - runway heading| below this'),
    'capture_before_faf_m': ('m', 'route -> approach: from this far before the FAF on'),
    'capture_height_m': ('m', 'route -> approach: within this of the glide path\'s height'),
    'cas_filter_s': ('s', 'time constant of the CAS the rotation is decided on'),
    'max_tailwind_kt': ('kt', 'go-around below DH when the tailwind component exceeds this'),
    'max_crosswind_kt': ('kt', 'go-around below DH when the crosswind component exceeds this'),
    'rotation_lead_s': ('s', 'the rotation starts this long before the CAS reaches Vr (at its '
                        'present rate): lift-off at about Vr'),
}

#: Aircraft's fields (the performance estimates of the plan check): (unit, description)
_AIRCRAFT = {
    'mass_kg': ('kg', 'mass of the estimates (default: DA42 MTOW 1785 kg)'),
    'wing_area_m2': ('m^2', 'wing area (DA42 AFM 1.4: 16.29)'),
    'aspect_ratio': ('', 'aspect ratio (11.06)'),
    'power_w': ('W', 'both engines\' power (the plant: 2 x 123.4 kW)'),
    'prop_eta': ('', 'propeller efficiency (the plant: 0.8)'),
    'static_thrust_n': ('N', 'both engines\' static thrust (the plant: 2 x 3.29 kN)'),
    'cd0': ('', 'zero-lift drag, gear down (estimate)'),
    'oswald': ('', 'Oswald factor (estimate)'),
    'mu_roll': ('', 'rolling friction coefficient (estimate)'),
    'cl_ground': ('', 'lift coefficient in the ground roll (estimate)'),
    'cl_max': ('', 'CL_max clean (the plant: 1.656)'),
    'cl_max_ldg': ('', 'CL_max flaps LDG (estimate)'),
    'rotation_airspeed_kt': ('kt', 'default V_R of a takeoff block (DA42: 70 KIAS)'),
    'climb_airspeed_kt': ('kt', 'default V_y of a takeoff block and of the go-around (DA42 '
                          'estimate: 82 KIAS)'),
    'approach_airspeed_kt': ('kt', 'default approach speed of a landing block (DA42 estimate: '
                             '82 KIAS)'),
}


def _fields(prefix, cls, table):
    return from_dataclass(prefix, cls, units={k: v[0] for k, v in table.items()},
                          descriptions={k: v[1] for k, v in table.items()},
                          **{k: dict(_RO, min=0.0) if not k.startswith('elevator_')
                             else dict(_RO) for k in table})

SCHEMA = Schema('takeoff_landing_node', LOCKSTEP + STATE + [
    modes_param('follow the auto-flight modes: in a mode that does not fly a trajectory '
                '(not waypoint_nav, loiter_hold, dead_reckoning) both outputs are inactive'),
    Param('plan_file', '', '', 'the flight plan YAML with the takeoff: and landing: blocks (the '
          'file traj_gen_node flies); plan_yaml instead when given', type='str', **_RO),
    Param('plan_yaml', '', '', 'the plan as YAML text (its origin:, takeoff:, landing:); '
          'replaces plan_file when not empty', type='str', **_RO),
    Param('initial_phase', '', '', 'first phase ("": takeoff_roll with a takeoff block, else '
          'route)', choices=('',) + PHASES, **_RO),
    Param('cg_height_m', DEFAULT_CG_HEIGHT_M, 'm', 'height of the reference point (CG) above '
          'the runway with the aircraft on its wheels (estimate)', min=0.0, max=5.0, **_RO),
    Param('accel_filter_s', 0.2, 's', 'time constant of the filtered along-track acceleration '
          'of the brake law', min=0.0, **_RO),
] + _fields('ground', GroundGains, _GROUND) + _fields('go_around', MonitorConfig, _MONITOR)
  + _fields('aircraft', Aircraft, _AIRCRAFT))


def load_plan(params):
    """The plan mapping of the parameters (plan_yaml, else plan_file); ConfigError."""
    text = params.get('plan_yaml') or ''
    src = '<plan_yaml>'
    if not text:
        path = params.get('plan_file') or ''
        if not path:
            raise ConfigError('takeoff_landing_node: give plan_file (the plan YAML) or plan_yaml')
        try:
            with open(path, encoding='utf-8') as f:
                text = f.read()
        except OSError as e:
            raise ConfigError(f'plan_file {path}: {e}') from None
        src = path
    from traj_gen_node.mission import MissionError
    from traj_gen_node.mission_files import detect, mission_to_plan, parse_mission
    if detect(text) is not None:        # a mission file: its TAKEOFF / LAND items' blocks
        try:
            return mission_to_plan(parse_mission(text, src))[0], src
        except MissionError as e:
            raise ConfigError(str(e)) from None
    try:
        plan = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise ConfigError(f'{src}: not valid YAML: {" ".join(str(e).split())}') from None
    if not isinstance(plan, dict):
        raise ConfigError(f'{src}: the plan must be a mapping')
    return plan, src


class TakeoffLandingStep:
    def __init__(self, params, log_error=None, log_info=None):
        self.log_error = log_error or (lambda msg: None)
        self.log_info = log_info or (lambda msg: None)
        self.mode_cmd = None
        plan, src = load_plan(params)
        self.ac = dataclass_from(Aircraft, params.get('aircraft'), 'aircraft')
        try:
            self.takeoff, self.landing = parse_blocks(plan, plan.get('origin'), self.ac)
        except BlockError as e:
            raise ConfigError(f'{src}:\n' + '\n'.join(e.problems)) from None
        if self.takeoff is None and self.landing is None:
            self.log_info(f'{src}: no takeoff: or landing: block (the module stays inactive)')
        self.ground_gains = dataclass_from(GroundGains, params.get('ground'), 'ground')
        self.monitor = dataclass_from(MonitorConfig, params.get('go_around'), 'go_around')
        self.cg = float(params.get('cg_height_m', SCHEMA.default('cg_height_m')))
        self.accel_tau = float(params.get('accel_filter_s', SCHEMA.default('accel_filter_s')))
        self.modes = bool(params.get('modes', SCHEMA.default('modes')))
        init = params.get('initial_phase') or None
        self.machine = PhaseMachine(self.takeoff, self.landing, self.monitor, init)
        ld, to = self.landing, self.takeoff
        self.law = GroundLaw(self.ground_gains,
                             takeoff_flaps=to.flaps if to else 0.0,
                             landing_flaps=ld.flaps if ld else 1.0,
                             go_around_flaps=ld.go_around_flaps if ld else 0.5,
                             retard_height_m=ld.retard_height_m if ld else 5.0)
        self._traj = {}
        self._profile_phase = None
        self._last = None          # (stamp_ns, vel_ned, along speed, filtered accel)
        self.active = False

    # ------------------------------------------------------------------ geometry per phase
    @property
    def phase(self):
        return self.machine.phase

    @property
    def transitions(self):
        return self.machine.transitions

    def command_go_around(self):
        return self.machine.command_go_around()

    def final_approach_fix(self):
        """(north, east, altitude MSL) of the final-approach fix (None without a landing)."""
        if self.landing is None:
            return None
        return LandingProfile(self.landing, self.cg).final_approach_fix()

    def runway_for(self, phase):
        if phase in (TAKEOFF_ROLL, ROTATE, CLIMB_OUT) or self.landing is None:
            return self.takeoff.runway
        return self.landing.runway

    def _tracker(self, rwy):
        key = id(rwy)
        if key not in self._traj:
            self._traj[key] = TrajectoryOnProfile(rwy)
        return self._traj[key]

    def _climb_slope(self, cfg, rwy):
        if getattr(cfg, 'climb_gamma_deg', None):
            return math.tan(cfg.climb_gamma_deg * DEG_TO_RAD)
        g = 0.7 * climb_gradient_rad(self.ac, cfg.climb_airspeed_kt * KT_TO_MPS,
                                     rwy.elevation_m)
        return math.tan(max(g, 1.0 * DEG_TO_RAD))

    def _set_profile(self, phase, tr, pos_ned):
        """The vertical profile of a phase just entered (anchored where the aircraft is)."""
        rwy = tr.line.runway
        h_ground = rwy.elevation_m + self.cg
        prev = tr.prof
        S = tr.line.seg.project((float(pos_ned[0]), float(pos_ned[1]))) if tr.s is None else tr.s
        if phase in (TAKEOFF_ROLL, ROTATE, ROLLOUT, STOPPED):
            prof = Flat(h_ground)               # (the rotation: on the runway until lift-off)
        elif phase == CLIMB_OUT and not isinstance(prev, SlopeBlend):
            # from the lift-off, where the aircraft is: gamma blended up to the climb gradient
            to = self.takeoff
            v = to.rotation_airspeed_kt * KT_TO_MPS / math.sqrt(density_ratio(rwy.elevation_m))
            prof = SlopeBlend.for_rate(S, max(h_ground, -float(pos_ned[2])), 0.0,
                                       self._climb_slope(to, rwy), v,
                                       to.gamma_dot_dps * DEG_TO_RAD)
        elif phase in (APPROACH, FLARE):
            prof = prev if isinstance(prev, LandingProfile) else LandingProfile(self.landing,
                                                                                  self.cg)
        elif phase == GO_AROUND:
            ld = self.landing
            if prev is None:
                prev = LandingProfile(ld, self.cg)
            h0, m0 = prev.eval(S)[:2]
            v = ld.climb_airspeed_kt * KT_TO_MPS / math.sqrt(density_ratio(rwy.elevation_m))
            prof = SlopeBlend.for_rate(S, h0, m0, self._climb_slope(ld, rwy), v,
                                       (self.takeoff.gamma_dot_dps if self.takeoff else 3.0)
                                       * DEG_TO_RAD)
        elif prev is not None:                          # climb_out: the rotation's blend goes on;                          # route: the last curve's values
            prof = prev
        else:
            prof = Flat(h_ground) if phase != ROUTE or self.landing is None else \
                LandingProfile(self.landing, self.cg)
        tr.set_profile(prof)
        self._profile_phase = phase

    def _desired_accel(self, phase):
        if phase in (TAKEOFF_ROLL, ROTATE) and self.takeoff is not None:
            to = self.takeoff
            v = to.rotation_airspeed_kt * KT_TO_MPS / math.sqrt(density_ratio(
                to.runway.elevation_m))
            return v * v / (2.0 * to.ground_roll_m)
        if phase == ROLLOUT:
            return -self.ground_gains.decel_mps2
        return 0.0

    def _airspeed_cmd(self, phase):
        if phase in (TAKEOFF_ROLL, ROTATE, CLIMB_OUT) and self.takeoff is not None:
            return self.takeoff.climb_airspeed_kt * KT_TO_MPS
        if phase == GO_AROUND:
            return self.landing.climb_airspeed_kt * KT_TO_MPS
        if phase in (APPROACH, FLARE):
            return self.landing.approach_airspeed_kt * KT_TO_MPS
        return NAN

    def _trajectory(self, t_s, phase, state, acc):
        rwy = self.runway_for(phase)
        tr = self._tracker(rwy)
        if self._profile_phase != phase or tr.prof is None:
            self._set_profile(phase, tr, state.pos_ned)
        return tr.assemble(t_s, state.pos_ned, state.vel_ned, acc, segment=PHASES.index(phase),
                           v_dot_desired=self._desired_accel(phase)) + (rwy,)

    # ------------------------------------------------------------------ one stamp
    def step(self, stamp_ns, state, air, wind_ned, struts, mode_cmd=None):
        """(TrajectoryData, footpoint speed, active, airspeed_cmd_mps, ground command dict)."""
        t = stamp_ns * 1e-9
        vn, ve, vd = (float(c) for c in state.vel_ned[:3])
        dt = 0.0
        acc = (0.0, 0.0, 0.0)
        if self._last is not None and stamp_ns > self._last[0]:
            dt = (stamp_ns - self._last[0]) * 1e-9
            v0 = self._last[1]
            acc = ((vn - v0[0]) / dt, (ve - v0[1]) / dt, (vd - v0[2]) / dt)
        if self.takeoff is None and self.landing is None:
            td = self._idle_traj(t)
            return td, NAN, False, NAN, dict.fromkeys(GROUND_CMD_NAMES, NAN)
        p0 = self.machine.phase
        td, fs, rwy = self._trajectory(t, p0, state, acc)
        x, y, h = rwy.to_runway(*(float(c) for c in state.pos_ned[:3]))
        xd, yd, _ = rwy.velocity_to_runway(vn, ve, vd)
        gs = math.hypot(vn, ve)
        chi = math.atan2(ve, vn) if gs > 1.0 else state.psi
        ch, sh = math.cos(rwy.heading_rad), math.sin(rwy.heading_rad)
        wn, we = float(wind_ned[0]), float(wind_ned[1])
        u = PhaseInputs(t, float(air.cas_mps), h - self.cg, x, y, wrap_pi(chi - rwy.heading_rad),
                        gs, td.dy, td.dz, struts, tailwind_mps=wn * ch + we * sh,
                        crosswind_mps=-wn * sh + we * ch)
        p1 = self.machine.update(u)
        if p1 != p0 and p1 != ROUTE:
            td, fs, rwy = self._trajectory(t, p1, state, acc)
        # (the stamp the phase leaves for the route is still flown here, with the modes: its
        # trajectory is the phase's own to its end, not the route's, which this module does not
        # fly; it was once the landing runway's profile, 120 m below the climb-out)
        # along-track acceleration for the brakes (first-order filtered)
        a_f = 0.0
        if self._last is not None and dt > 0.0:
            a_raw = (xd - self._last[2]) / dt
            k = dt / (self.accel_tau + dt)
            a_f = self._last[3] + k * (a_raw - self._last[3])
        self._last = (stamp_ns, (vn, ve, vd), xd, a_f)
        wy = -float(wind_ned[0]) * math.sin(rwy.heading_rad) + \
            float(wind_ned[1]) * math.cos(rwy.heading_rad)
        gi = GroundInputs(dy=td.dy, dy_dot=td.dy_dot, heading_err=wrap_pi(state.psi -
                                                                          rwy.heading_rad),
                          crosswind=wy, ground_speed=xd, accel=a_f, theta=state.theta,
                          q=float(state.omega_b[1]), height_m=h - self.cg,
                          r=float(state.omega_b[2]), phi=float(state.phi),
                          p=float(state.omega_b[0]), airspeed_mps=float(air.tas_mps))
        cmd = self.law.command(p1, gi, dt)
        # with the modes: active in the takeoff and landing modes (system automation follows the
        # phase one outer stamp later: the stamp the phase leaves for the route is still flown
        # here, the stamp it captures the approach still by traj_gen); without: in its phases
        if mode_cmd is not None and self.modes:
            active = mode_cmd.mode in TAKEOFF_LANDING_MODES
        else:
            active = p1 in OWN_PHASES
        if not active:
            cmd = dict.fromkeys(GROUND_CMD_NAMES, NAN)
        self.active = active
        return td, fs, active, self._airspeed_cmd(p1), cmd

    @staticmethod
    def _idle_traj(t):
        from autoflight_common.state import TrajectoryData
        return TrajectoryData(t, *([0.0] * len(TrajectoryData.FIELDS)),
                              ref_pos_ned=np.zeros(3), segment=PHASES.index(ROUTE),
                              segment_kind='other')

    def on_msgs(self, stamp_ns, m):
        """One stamp from the serialized inputs: [('traj', bytes), ('ground_cmd', bytes)]."""
        air, wind = codec.cdr_to_air_data(m['air'])
        self.mode_cmd = codec.held_mode_cmd(m, self.mode_cmd, self.log_error)
        state = codec.cdr_to_state(m['odom'], m['imu']) if 'imu' in m else \
            codec.cdr_to_odom_state(m['odom'])
        struts = None
        if 'act' in m:
            try:
                struts = wire.wire_to_struts(codec.cdr_to_named(m['act'])[1])
            except ValueError as e:
                self.log_error(f'{e}; no weight-on-wheels this stamp')
        mc = self.mode_cmd
        if mc is not None and self.modes and mc.mode == GO_AROUND_MODE and \
                self.machine.phase in (APPROACH, FLARE):
            self.command_go_around()               # the operator's (system automation's)
        td, fs, active, v_cmd, cmd = self.step(stamp_ns, state, air, wind, struts, mc)
        traj = codec.named_to_cdr(stamp_ns, codec.TRAJECTORY_FRAME, *wire.trajectory_to_wire(
            td, fs, active, v_cmd, phase=float(self.machine.index)))
        ground = codec.named_to_cdr(stamp_ns, codec.BODY_FRAME, GROUND_CMD_NAMES,
                                    [cmd[n] for n in GROUND_CMD_NAMES])
        return [('traj', traj), ('ground_cmd', ground)]
