"""The plant's per-step logic, ROS-free: shared by plant_sim_node and the headless loop.

``PlantSimStep(params)`` builds the plant from the node's nested parameter dict (trim, wind,
initial position), ``outputs()`` gives what the node publishes for the current step k (state,
air data, steady wind, actuator positions) and ``step(cmd)`` integrates t_k -> t_k+1 holding
the last valid command when ``cmd`` is not finite (or None: an unreadable command).
``SCHEMA`` declares the node's parameters (this step's and ``node.py``'s), with the defaults
both read.
"""
import dataclasses
import re

from autoflight_common import codec, isa
from autoflight_common.lockstep import check_divides
from autoflight_common.params import ConfigError, get, num
from autoflight_common.schema import LOCKSTEP, NO_DEFAULT, Param, Schema, from_dataclass
from autoflight_common.units import DEG_TO_RAD, KT_TO_MPS

from .aircraft import _SPEC as AIRCRAFT_SPEC, AircraftParams
from .dynamics import Plant
from .jsbsim_adapter import _DEFAULTS as JSBSIM_DEFAULTS, AIRCRAFT as JSBSIM_AIRCRAFT, TURBULENCE_SOURCES
from .trim import trim_level, trim_on_ground
from .wind import TURBULENCE_LEVELS, WindModel


def _ignore(msg):
    pass


BACKENDS = ('native', 'jsbsim')

# ---------------------------------------------------------------------------------------------
# The declared parameters of plant_sim_node: this step's and its node module's (node.py).  The
# plant is built once (the node never re-configures), so every one of them is read-only.

#: the unit of an aircraft parameter from its name's suffix (the rest: [unit] in its description)
_SUFFIX_UNITS = (('_kgm2', 'kg m^2'), ('_kg', 'kg'), ('_m2', 'm^2'), ('_m', 'm'), ('_deg', 'deg'),
                 ('_w', 'W'), ('_mps', 'm/s'), ('_radps', 'rad/s'), ('_dps', 'deg/s'),
                 ('_ps', '1/s'), ('_s', 's'))
#: AircraftParams.from_dict's constraints as ranges (it checks the strict ones itself)
_SPEC_RANGES = {'pos': {'min': 0.0}, 'nonneg': {'min': 0.0}, 'neg': {'max': 0.0},
                'unit': {'min': 0.0, 'max': 1.0}, 'any': {}}


def _aircraft_params():
    """``aircraft.*``: the native plant's AircraftParams (no defaults: all required)."""
    units, descriptions = {}, {}
    for name, (text, _) in AIRCRAFT_SPEC.items():
        m = re.fullmatch(r'(.*?)\s*\[([^\]]+)\]', text)
        text, unit = (m.group(1), m.group(2)) if m else (text, '')
        units[name] = next((u for suffix, u in _SUFFIX_UNITS if name.endswith(suffix)), unit)
        descriptions[name] = f'native backend: {text}'
    return from_dataclass('aircraft', AircraftParams, units=units, descriptions=descriptions,
                          **{n: _SPEC_RANGES[c] for n, (_, c) in AIRCRAFT_SPEC.items()})


#: jsbsim.* given to JSBSimPlant (its defaults: jsbsim_adapter._DEFAULTS): unit, description, range
_JSBSIM = {
    'servo_omega_radps': ('rad/s', 'natural frequency of the project servo model in front of '
                          "JSBSim's FCS", {'min': 0.0}),
    'servo_zeta': ('', 'damping ratio of the project servo model', {'min': 0.0}),
    'surface_rate_max_dps': ('deg/s', 'surface rate limit of the servo model', {'min': 0.0}),
    'throttle_rate_max_ps': ('1/s', 'throttle lever rate limit', {'min': 0.0}),
    'throttle_lever_gain_ps': ('1/s', 'throttle lever tracking gain', {'min': 0.0}),
    'advance_cmd_norm': ('', 'propeller advance lever of constant-speed propellers (c310): '
                         'governed rpm 700 + 2000 * advance', {'min': 0.0, 'max': 1.0}),
    'mixture_cmd_norm': ('', 'mixture lever', {'min': 0.0, 'max': 1.0}),
    'substeps': ('', 'JSBSim integration steps per plant step', {'min': 1}),
    'origin_lat_deg': ('deg', "latitude of the JSBSim model's NED origin (origin.lat_deg is not "
                       'passed on)', {'min': -90.0, 'max': 90.0}),
    'origin_lon_deg': ('deg', "longitude of the JSBSim model's NED origin (origin.lon_deg is not "
                       'passed on)', {'min': -180.0, 'max': 180.0}),
    'turbulence': ('', "the gusts: project (the WindModel's Dryden gusts fed as wind) or jsbsim "
                   "(JSBSim's MIL-spec turbulence, turb-type 3, at wind.turbulence's level)",
                   {'choices': TURBULENCE_SOURCES}),
    'mass_kg': ('kg', "the model's mass by point mass 0 (the start takes the trim's mass: "
                'initial.mass_kg)', {'min': 0.0, 'type': 'float'}),
}


def _jsbsim_params():
    out = [Param('jsbsim.aircraft', NO_DEFAULT, '', 'the JSBSim aircraft (required with backend '
                 'jsbsim)', choices=tuple(sorted(JSBSIM_AIRCRAFT)), type='str'),
           Param('jsbsim.wingspan_m', 11.0, 'm', 'wing span b of the Dryden rotational gust filters',
                 min=0.0)]
    for name, (unit, text, kw) in _JSBSIM.items():
        out.append(Param(f'jsbsim.{name}', JSBSIM_DEFAULTS[name], unit, f'JSBSim plant: {text}', **kw))
    return out


_LOCKSTEP = {p.name: p for p in LOCKSTEP}

SCHEMA = Schema('plant_sim_node', [dataclasses.replace(p, read_only=True) for p in [
    Param('rate_hz', 100.0, 'Hz', 'the plant rate: one integration step (and one lockstep stamp) '
          'every 1/rate_hz of simulated time', min=1e-3),
    Param('outer_rate_hz', NO_DEFAULT, 'Hz', "the outer loops' rate, checked to divide rate_hz "
          '(absent: rate_hz)', min=1e-3, type='float'),
    Param('max_sim_s', 0.0, 's', 'the run ends at this simulated time (0: run until stopped)',
          min=0.0),
    Param('backend', 'native', '', 'the plant: native (the 6-DOF model of aircraft.*) or jsbsim '
          '(the JSBSim aircraft of jsbsim.*)', choices=BACKENDS),
    Param('initial.on_ground', False, '', 'start at rest on the landing gear on the ground plane '
          '(ground.alt_m) at initial.north_m/east_m, heading initial.heading_deg, engines idle, '
          'brakes set (initial.alt_m and initial.airspeed_kt are not used)'),
    Param('ground.alt_m', 0.0, 'm', 'the runway/ground elevation (MSL): the flat ground plane the '
          'landing gear touches (NED down = -ground.alt_m)'),
    Param('initial.airspeed_kt', 90.0, 'kt', 'calibrated airspeed of the trimmed, straight and '
          'level start', min=0.0),
    Param('initial.alt_m', 1000.0, 'm', 'altitude (MSL) of the start'),
    Param('initial.north_m', 0.0, 'm', 'north position of the start'),
    Param('initial.east_m', 0.0, 'm', 'east position of the start'),
    Param('initial.heading_deg', 0.0, 'deg', 'heading (track without gust alignment) of the start'),
    Param('initial.mass_kg', NO_DEFAULT, 'kg', 'mass of the trim (absent: aircraft.mass_kg; '
          "jsbsim: the JSBSim file's loading, also for 0)", min=0.0, type='float'),
    Param('initial.align_course_with_gust', False, '', 'native: turn the start so that the course '
          '(not the heading) is initial.heading_deg in the gust the aircraft starts in'),
    Param('wind.speed_kt', 0.0, 'kt', 'steady wind speed', min=0.0),
    Param('wind.from_deg', 0.0, 'deg', 'direction the steady wind blows from'),
    Param('wind.turbulence', 'none', '', 'Dryden turbulence level (MIL-F-8785C)',
          choices=TURBULENCE_LEVELS),
    Param('wind.seed', 0, '', 'seed of the turbulence', min=0),
    Param('wind.ground_alt_m', 0.0, 'm', 'ground elevation (MSL): the Dryden intensities and '
          'scale lengths depend on the height above it'),
    Param('origin.lat_deg', 48.25, 'deg', 'latitude of the NED origin (the plan origin): '
          '/plant/fix', min=-90.0, max=90.0),
    Param('origin.lon_deg', 11.65, 'deg', 'longitude of the NED origin (the plan origin): '
          '/plant/fix', min=-180.0, max=180.0),
    Param('floor', _LOCKSTEP['floor'].default, '', 'make bench: steps advance the stamp without '
          'integrating (the cost of the messages alone)'),
    Param('clock', _LOCKSTEP['clock'].default, '', 'lockstep: step when the command (and the acks) '
          'of the stamp are in; realtime: step on the wall clock at rate_hz, a late command is a '
          'deadline miss (/plant/timing)', choices=_LOCKSTEP['clock'].choices),
    Param('faults', _LOCKSTEP['faults'].default, '', _LOCKSTEP['faults'].description),
    Param('wait_log_s', _LOCKSTEP['wait_log_s'].default, 's', 'not started, or waiting for one '
          "stamp's command and acks, this long (wall time) is said once, with what is missing "
          '(0: never)', min=0.0),
    Param('resend_timeout_s', 0.5, 's', 'the state is re-sent when its command has not come this '
          'long (wall time)', min=0.0),
    Param('command_timeout_s', 2.0, 's', 'once commands have come, a command missing this long '
          '(wall time) is a fault: hold the last one and step on without waiting (0: never)',
          min=0.0),
    Param('clock_rate_hz', 0.0, 'Hz', '/clock at this rate of simulated time (0: every step)',
          min=0.0),
    Param('wait_for_acks', NO_DEFAULT, '', "further stamped acknowledgements (topics of "
          "std_msgs/Header) the plant waits for before it steps, e.g. the supervisor's "
          "/autoflight/ack ('' ignored; none in real time)", type='str[]'),
    Param('min_state_subscribers', 1, '', 'the plant starts when /plant/odom has this many '
          'subscribers (and /actuator_cmd and every ack a publisher)', min=0),
] + _aircraft_params() + _jsbsim_params()])


class PlantSimStep:
    def __init__(self, p, log_error=None):
        D = SCHEMA.default
        self.log_error = log_error or _ignore
        self.rate_hz = num(p, 'rate_hz', D('rate_hz'))
        if self.rate_hz <= 0:
            raise ConfigError('parameter rate_hz must be positive')
        self.dt = 1.0 / self.rate_hz
        self.dt_ns = int(round(1e9 / self.rate_hz))
        try:                            # the outer loops' stamps must be stamps of the plant
            check_divides(self.rate_hz, float(num(p, 'outer_rate_hz', self.rate_hz)))
        except ValueError as e:
            raise ConfigError(str(e)) from None
        self.slow_every = max(1, int(round(self.rate_hz / 10.0)))
        self.max_sim_s = num(p, 'max_sim_s', D('max_sim_s'))
        self.backend = str(get(p, 'backend', D('backend')))
        if self.backend not in BACKENDS:
            raise ConfigError(f'parameter backend must be one of {BACKENDS}, got {self.backend!r}')
        on_ground = get(p, 'initial.on_ground', D('initial.on_ground'))
        if not isinstance(on_ground, bool):
            raise ConfigError(f'parameter initial.on_ground must be true or false, got {on_ground!r}')
        self.on_ground = on_ground
        ground_alt = num(p, 'ground.alt_m', D('ground.alt_m'))
        self.ground_alt = ground_alt
        cas = num(p, 'initial.airspeed_kt', D('initial.airspeed_kt')) * KT_TO_MPS
        alt = num(p, 'initial.alt_m', D('initial.alt_m'))
        self.alt = alt
        self.tas = tas = 0.0 if on_ground else isa.tas_from_cas(cas, alt)
        turb = str(get(p, 'wind.turbulence', D('wind.turbulence')))
        if self.backend == 'native':
            aircraft = get(p, 'aircraft', required=True)
            params = AircraftParams.from_dict(aircraft)
            span_m = params.span_m
            mass = num(p, 'initial.mass_kg', float(params.mass_kg))
        else:                                    # JSBSim aircraft behind the same interface
            from .jsbsim_plant import JSBSimPlant, trim_jsbsim
            js = dict(get(p, 'jsbsim', required=True))
            name = str(js.pop('aircraft', ''))
            if not name:
                raise ConfigError('missing parameter jsbsim.aircraft')
            mass = num(p, 'initial.mass_kg', 0.0) or None
            span_m = float(js.pop('wingspan_m', D('jsbsim.wingspan_m')))
        wind = WindModel(speed_mps=num(p, 'wind.speed_kt', D('wind.speed_kt')) * KT_TO_MPS,
                         from_rad=num(p, 'wind.from_deg', D('wind.from_deg')) * DEG_TO_RAD,
                         turbulence=turb, seed=int(num(p, 'wind.seed', D('wind.seed'))), dt=self.dt,
                         wingspan_m=span_m, ground_alt_m=num(p, 'wind.ground_alt_m', D('wind.ground_alt_m')))
        if self.backend == 'native':
            self.plant = Plant(params, dt=self.dt, wind=wind, ground_alt_m=ground_alt)
            try:
                if on_ground:
                    self.trim = trim_on_ground(params, ground_alt, mass_kg=mass)
                else:
                    self.trim = trim_level(params, tas, alt, mass_kg=mass)
            except ValueError as e:
                raise ConfigError(str(e)) from None
        else:
            self.plant = JSBSimPlant(name, dt=self.dt, wind=wind, params=js, ground_alt_m=ground_alt)
            if on_ground:
                from . import jsbsim_trim
                trim_g = getattr(jsbsim_trim, 'trim_jsbsim_on_ground', None)
                if trim_g is None or not hasattr(JSBSimPlant, 'struts_m'):
                    raise ConfigError('initial.on_ground with backend jsbsim needs '
                                      'plant_sim_node.jsbsim_trim.trim_jsbsim_on_ground and '
                                      'JSBSimPlant.struts_m (not in this build)')
                self.trim = trim_g(name, ground_alt, mass_kg=mass)
            else:
                self.trim = trim_jsbsim(name, tas, alt, mass_kg=mass)
        if on_ground:                    # the settled CG altitude (JSBSim's x is not the plant's)
            self.alt = alt = (float(-self.trim.x[2]) if self.backend == 'native'
                              else float(self.trim.alt_m))
        kw = {}
        align = get(p, 'initial.align_course_with_gust', D('initial.align_course_with_gust'))
        if not isinstance(align, bool):
            raise ConfigError(f'parameter initial.align_course_with_gust must be true or false, got {align!r}')
        if align and self.backend == 'native' and not on_ground:
            kw['align_course_with_gust'] = True
        self.plant.reset(self.trim, pos_ned=(num(p, 'initial.north_m', D('initial.north_m')),
                                             num(p, 'initial.east_m', D('initial.east_m')), -alt),
                         psi=num(p, 'initial.heading_deg', D('initial.heading_deg')) * DEG_TO_RAD, **kw)
        self.origin_deg = (num(p, 'origin.lat_deg', D('origin.lat_deg')),
                           num(p, 'origin.lon_deg', D('origin.lon_deg')))
        self.last_cmd = self.trim.command
        self.k = 0
        self.finished = False
        self.nan_commands = 0
        #: ``floor`` (make bench): steps advance the stamp without integrating (the messages alone)
        self.floor = bool(get(p, 'floor', D('floor')))

    @property
    def stamp_ns(self):
        return self.k * self.dt_ns

    def trim_summary(self):
        t = self.trim
        if self.on_ground:
            return (f'at rest on the gear, ground {self.ground_alt:.1f} m MSL: pitch '
                    f'{t.theta / DEG_TO_RAD:.2f} deg, CG {self.alt - self.ground_alt:.3f} m above '
                    'the ground, brakes set')
        return (f'trimmed at {self.tas:.2f} m/s TAS, {self.alt:.0f} m: '
                f'alpha {t.alpha / DEG_TO_RAD:.2f} deg, elevator {t.elevator / DEG_TO_RAD:.2f} deg, '
                f'throttle {t.throttle:.3f}')

    def outputs(self):
        """(state, air data, steady wind NED, actuator positions) at the current step k."""
        pl = self.plant
        return pl.state, pl.air_data, pl.wind_ned, pl.actuators

    def output_msgs(self):
        """The serialized outputs of the current stamp k: [(output, bytes)] of odom, imu, air
        data (with the steady wind) and actuator positions (registry.NODES['plant_sim_node'])."""
        ns = self.stamp_ns
        state, air, wind_ned, act = self.outputs()
        od, imu = codec.state_to_cdr(state, ns)
        return [('odom', od), ('imu', imu), ('air', codec.air_data_to_cdr(air, ns, wind_ned)),
                ('act', codec.actuators_to_cdr(act, ns, getattr(self.plant, 'struts_m', None)))]

    def step_msg(self, cmd):
        """Integrate one step with the serialized /actuator_cmd ``cmd`` (None or unreadable:
        hold the last command)."""
        try:
            c = codec.cdr_to_actuators(cmd) if cmd is not None else None
        except ValueError as e:
            self.log_error(f'/actuator_cmd: {e}; holding the last command')
            c = None
        self.step(c)

    def slow_due(self):
        """The viewers' topics (fix, wind) are due at this step (10 Hz)."""
        return self.k % self.slow_every == 0

    def step(self, cmd):
        """Integrate one step with ``cmd`` (ActuatorCommand; None: unreadable -> hold)."""
        if cmd is None:
            cmd = self.last_cmd
        if not cmd.is_finite():
            self.nan_commands += 1
            if self.nan_commands == 1:
                self.log_error('/actuator_cmd carries NaN/inf: holding the last valid command')
            cmd = self.last_cmd
        self.last_cmd = cmd
        if not self.floor:
            self.plant.step(cmd)
        self.k += 1
        if self.max_sim_s > 0.0 and self.k * self.dt >= self.max_sim_s - 1e-9:
            self.finished = True
