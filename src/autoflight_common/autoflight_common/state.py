"""ROS-free data model exchanged between the cores (the node modules map it to messages)."""
from dataclasses import dataclass, field
import math

import numpy as np

from . import frames


@dataclass
class AircraftState:
    """Aircraft state and sensor signals at one instant (what plant_sim_node publishes).

    pos_ned    position of the centre of gravity in the local NED frame [m]
               (down = -altitude above mean sea level, see docs/interfaces.md)
    vel_ned    kinematic velocity in NED [m/s]
    quat       attitude quaternion (w, x, y, z), body FRD relative to NED
    omega_b    body rates p, q, r [rad/s]
    f_b        specific force at the centre of gravity in body axes [m/s^2]
               (what an accelerometer measures: about (0, 0, -g) in level flight)
    """
    t_s: float
    pos_ned: np.ndarray
    vel_ned: np.ndarray
    quat: np.ndarray
    omega_b: np.ndarray
    f_b: np.ndarray
    euler: tuple = field(default=None)  # (psi, theta, phi), derived if None

    def __post_init__(self):
        if self.euler is None:
            self.euler = frames.euler_from_quat(self.quat)

    @property
    def psi(self):
        return self.euler[0]

    @property
    def theta(self):
        return self.euler[1]

    @property
    def phi(self):
        return self.euler[2]

    @property
    def alt_m(self):
        return -float(self.pos_ned[2])

    def kinematic(self):
        """(V_K, chi_K, gamma_K)."""
        return frames.kinematic_angles(self.vel_ned)

    @property
    def nz(self):
        """Normal load factor n_z = -f_z,B / g (1 in level flight)."""
        return -float(self.f_b[2]) / 9.80665


@dataclass
class AirData:
    """Air data at one instant (what plant_sim_node publishes on /plant/air_data)."""
    t_s: float
    tas_mps: float
    cas_mps: float
    alpha_rad: float
    beta_rad: float
    dynamic_pressure_pa: float
    static_pressure_pa: float
    density_kgpm3: float
    temperature_k: float

    NAMES = ('tas_mps', 'cas_mps', 'alpha_rad', 'beta_rad', 'dynamic_pressure_pa',
             'static_pressure_pa', 'density_kgpm3', 'temperature_k')

    def values(self):
        return [float(getattr(self, n)) for n in self.NAMES]

    @classmethod
    def from_values(cls, t_s, values):
        return cls(t_s, *[float(v) for v in values])


#: names of the actuator command / position channels (sensor_msgs/JointState names)
ACTUATOR_NAMES = ('elevator', 'aileron', 'rudder', 'throttle_left', 'throttle_right')
#: the ground and high-lift channels after them (docs/interfaces.md, docs/plant.md#ground-contact):
#: the flap lever 0 (UP) .. 1 (LDG), wheel brakes 0..1, the nose-wheel steering angle [rad]
GROUND_ACTUATOR_NAMES = ('flaps', 'brake_left', 'brake_right', 'nose_wheel')
#: strut compressions [m] of the landing gear (nose, left main, right main) on /plant/actuators:
#: > 0 is weight on that wheel
GEAR_NAMES = ('strut_nose_m', 'strut_left_m', 'strut_right_m')


@dataclass
class ActuatorCommand:
    """Actuator commands to ACE/ECU: surfaces in rad, throttle levers normalised 0..1.

    Sign conventions: elevator positive trailing edge down (nose-down moment),
    aileron positive gives a right-wing-down rolling moment, rudder positive
    trailing edge left (nose-left yawing moment).

    The ground and high-lift channels (``GROUND_ACTUATOR_NAMES``): ``flaps`` the flap lever,
    0 UP .. 1 LDG (the plant maps it to its detents), ``brake_left``/``brake_right`` 0..1 of the
    full wheel-brake pressure, ``nose_wheel`` the steering angle [rad], positive turns the
    aircraft to the right when rolling forward.  ``values()`` is the five flight channels.
    """
    elevator: float = 0.0
    aileron: float = 0.0
    rudder: float = 0.0
    throttle_left: float = 0.0
    throttle_right: float = 0.0
    flaps: float = 0.0
    brake_left: float = 0.0
    brake_right: float = 0.0
    nose_wheel: float = 0.0

    def values(self):
        return [self.elevator, self.aileron, self.rudder, self.throttle_left, self.throttle_right]

    def ground_values(self):
        """The GROUND_ACTUATOR_NAMES channels: flaps, brake_left, brake_right, nose_wheel."""
        return [self.flaps, self.brake_left, self.brake_right, self.nose_wheel]

    @classmethod
    def from_values(cls, values):
        return cls(*[float(v) for v in values])

    def is_finite(self):
        return (all(math.isfinite(v) for v in self.values())
                and all(math.isfinite(v) for v in self.ground_values()))


@dataclass
class TrajectoryData:
    """The trajectory controller's interface (paper Sect. 2.1), produced by traj_gen_node.

    Deviations are of the aircraft reference point R relative to the footpoint F,
    in the trajectory frame T (eq. 1), and their time derivatives taken in T (eq. 2).
    dx = dx_dot = 0 by definition of the footpoint.  Rates chi_T_dot, gamma_T_dot are
    the actual rotation rates of T at the *moving* footpoint [rad/s].
    dy > 0: aircraft right of the path; dz > 0: aircraft below the path.
    """
    t_s: float
    dx: float
    dy: float
    dz: float
    dx_dot: float
    dy_dot: float
    dz_dot: float
    chi_T: float
    gamma_T: float
    chi_T_dot: float
    gamma_T_dot: float
    chi_T_ddot: float
    gamma_T_ddot: float
    V_K_F_dot: float        # desired kinematic acceleration at the footpoint [m/s^2]
    ref_pos_ned: np.ndarray  # footpoint position F in NED [m]
    segment: int = 0        # index of the active segment of the plan
    segment_kind: str = ''  # 'leg', 'clothoid_in', 'arc', 'clothoid_out', 'loiter', ...
    complete: bool = False  # the plan is finished

    FIELDS = ('dx', 'dy', 'dz', 'dx_dot', 'dy_dot', 'dz_dot', 'chi_T', 'gamma_T',
              'chi_T_dot', 'gamma_T_dot', 'chi_T_ddot', 'gamma_T_ddot', 'V_K_F_dot')

    @classmethod
    def nan(cls, t_s, segment=-1):
        """Unknown trajectory data (nothing received): every value NaN."""
        n = float('nan')
        return cls(t_s, *([n] * len(cls.FIELDS)), ref_pos_ned=np.array([n, n, n]),
                   segment=segment, segment_kind='other', complete=False)


#: segment kinds of the trajectory generator, encoded by index on the trajectory topic
SEGMENT_KINDS = ('other', 'leg', 'climb', 'descent', 'clothoid_in', 'arc', 'clothoid_out',
                 'loiter_entry', 'loiter', 'loiter_exit', 'intercept', 'fly_over')


def segment_kind_code(kind):
    return SEGMENT_KINDS.index(kind) if kind in SEGMENT_KINDS else 0


def segment_kind_name(code):
    code = int(code)
    return SEGMENT_KINDS[code] if 0 <= code < len(SEGMENT_KINDS) else 'other'
