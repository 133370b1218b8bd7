"""The plant's per-step logic, ROS-free: shared by plant_sim_node and the headless loop.

``PlantSimStep(params)`` builds the plant from the node's nested parameter dict (trim, wind,
initial position), ``outputs()`` gives what the node publishes for the current step k (state,
air data, steady wind, actuator positions) and ``step(cmd)`` integrates t_k -> t_k+1 holding
the last valid command when ``cmd`` is not finite (or None: an unreadable command).
"""
from autoflight_common import codec, isa
from autoflight_common.lockstep import check_divides
from autoflight_common.params import ConfigError, get, num
from autoflight_common.units import DEG_TO_RAD, KT_TO_MPS

from .aircraft import AircraftParams
from .dynamics import Plant
from .trim import trim_level
from .wind import WindModel


def _ignore(msg):
    pass


BACKENDS = ('native', 'jsbsim')


class PlantSimStep:
    def __init__(self, p, log_error=None):
        self.log_error = log_error or _ignore
        self.rate_hz = num(p, 'rate_hz', 100.0)
        if self.rate_hz <= 0:
            raise ConfigError('parameter rate_hz must be positive')
        self.dt = 1.0 / self.rate_hz
        self.dt_ns = int(round(1e9 / self.rate_hz))
        try:                            # the outer loops' stamps must be stamps of the plant
            check_divides(self.rate_hz, float(num(p, 'outer_rate_hz', self.rate_hz)))
        except ValueError as e:
            raise ConfigError(str(e)) from None
        self.slow_every = max(1, int(round(self.rate_hz / 10.0)))
        self.max_sim_s = num(p, 'max_sim_s', 0.0)
        self.backend = str(get(p, 'backend', 'native'))
        if self.backend not in BACKENDS:
            raise ConfigError(f'parameter backend must be one of {BACKENDS}, got {self.backend!r}')
        cas = num(p, 'initial.airspeed_kt', 90.0) * KT_TO_MPS
        alt = num(p, 'initial.alt_m', 1000.0)
        self.alt = alt
        self.tas = tas = isa.tas_from_cas(cas, alt)
        turb = str(get(p, 'wind.turbulence', 'none'))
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
            span_m = float(js.pop('wingspan_m', 11.0))
        wind = WindModel(speed_mps=num(p, 'wind.speed_kt', 0.0) * KT_TO_MPS,
                         from_rad=num(p, 'wind.from_deg', 0.0) * DEG_TO_RAD,
                         turbulence=turb, seed=int(num(p, 'wind.seed', 0.0)), dt=self.dt,
                         wingspan_m=span_m, ground_alt_m=num(p, 'wind.ground_alt_m', 0.0))
        if self.backend == 'native':
            self.plant = Plant(params, dt=self.dt, wind=wind)
            self.trim = trim_level(params, tas, alt, mass_kg=mass)
        else:
            self.plant = JSBSimPlant(name, dt=self.dt, wind=wind, params=js)
            self.trim = trim_jsbsim(name, tas, alt, mass_kg=mass)
        kw = {}
        align = get(p, 'initial.align_course_with_gust', False)
        if not isinstance(align, bool):
            raise ConfigError(f'parameter initial.align_course_with_gust must be true or false, got {align!r}')
        if align and self.backend == 'native':
            kw['align_course_with_gust'] = True
        self.plant.reset(self.trim, pos_ned=(num(p, 'initial.north_m', 0.0),
                                             num(p, 'initial.east_m', 0.0), -alt),
                         psi=num(p, 'initial.heading_deg', 0.0) * DEG_TO_RAD, **kw)
        self.origin_deg = (num(p, 'origin.lat_deg', 48.25), num(p, 'origin.lon_deg', 11.65))
        self.last_cmd = self.trim.command
        self.k = 0
        self.finished = False
        self.nan_commands = 0
        #: ``floor`` (make bench): steps advance the stamp without integrating (the messages alone)
        self.floor = bool(get(p, 'floor', False))

    @property
    def stamp_ns(self):
        return self.k * self.dt_ns

    def trim_summary(self):
        t = self.trim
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
                ('act', codec.actuators_to_cdr(act, ns))]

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
