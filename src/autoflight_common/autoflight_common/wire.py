"""The arithmetic of the message conversions, ROS-free (``codec.py`` turns it into bytes).

Messages carry float64, so the only differences between what a core computes and what the
next core receives through a topic are the conversions done here (e.g. the kinematic velocity
travels in body axes, ``v_B = T_BO v_NED``, and comes back as ``T_BO^T v_B``).  The node graph
(through ``autoflight_common.codec``) and the headless loop
(``autoflight_bringup.headless``) both apply these functions, so both see identical floats.

Wire forms (plain Python values, what the message fields hold):

* aircraft state: ``(pos_ned, quat_wxyz, v_body, omega_b, f_b)``, tuples of floats
  (``nav_msgs/Odometry`` + ``sensor_msgs/Imu``);
* named vector (``sensor_msgs/JointState``): ``(names, values)`` to send, the dict
  ``{name: value}`` (:func:`named_dict`) on receipt;
* 3-vector (``geometry_msgs/Vector3Stamped``): a tuple of 3 floats.
"""
import math
from operator import attrgetter, itemgetter

import numpy as np

from . import frames
from .state import (ACTUATOR_NAMES, GEAR_NAMES, GROUND_ACTUATOR_NAMES, ActuatorCommand, AircraftState, AirData, TrajectoryData,
                    segment_kind_code, segment_kind_name)

NAN = float('nan')
NAN3 = (NAN, NAN, NAN)

# --------------------------------------------------------------------------- named vectors


def named_vector(names, values):
    """(names, values) of a named vector, the values as floats (what JointState holds)."""
    return tuple(names), [float(v) for v in values]


def named_dict(names, values):
    """dict name -> value of a named vector; raises ValueError on a malformed one."""
    if len(names) != len(values):
        raise ValueError(f'named vector has {len(names)} names but {len(values)} values')
    return dict(zip(names, values))


# --------------------------------------------------------------------------- aircraft state


def _floats(v):
    """A vector as a tuple of Python floats (ndarray.tolist() is the fast exact path)."""
    return tuple(v.tolist()) if isinstance(v, np.ndarray) else tuple(float(c) for c in v)


def state_to_wire(state: AircraftState):
    """(pos_ned, quat (w, x, y, z), v_body, omega_b, f_b) as the Odometry/Imu fields carry them."""
    quat = _floats(state.quat)
    v_b = frames.ned_to_body_f(quat, _floats(state.vel_ned))
    return (_floats(state.pos_ned), quat, v_b, _floats(state.omega_b), _floats(state.f_b))


def wire_to_state(t_s, pos, quat, v_b, omega_b, f_b) -> AircraftState:
    """AircraftState from the wire form (velocity back to NED: T_BO^T v_body)."""
    q = tuple(quat[:4])
    v_ned = frames.body_to_ned_f(q, v_b[:3])
    return AircraftState(t_s, np.array(pos[:3]), np.array(v_ned), np.array(q),
                         np.array(omega_b[:3]), np.array(f_b[:3]), euler=frames.euler_from_quat(q))


def stamp_s(stamp_ns):
    """Seconds of an integer-nanosecond stamp, as every consumer computes them."""
    return stamp_ns * 1e-9


# --------------------------------------------------------------------------- air data, wind

WIND_NAMES = ('wind_north_mps', 'wind_east_mps', 'wind_down_mps')


def air_data_to_wire(air: AirData, wind_ned=None):
    """Air data, with the wind estimate (NED, m/s) appended when given."""
    if wind_ned is None:
        return named_vector(AirData.NAMES, air.values())
    return named_vector(AirData.NAMES + WIND_NAMES, air.values() + [float(w) for w in wind_ned])


_AIR_SET = frozenset(AirData.NAMES)
_air_values = itemgetter(*AirData.NAMES)


def wire_to_air_data(t_s, d) -> AirData:
    if not d.keys() >= _AIR_SET:
        missing = [n for n in AirData.NAMES if n not in d]
        raise ValueError(f'air data message lacks {missing}')
    return AirData(t_s, *_air_values(d))


def wire_wind_ned(d):
    """The wind estimate carried by air data (zeros when it carries none)."""
    return np.array([d.get(n, 0.0) for n in WIND_NAMES])


# --------------------------------------------------------------------------- actuators


_ACT_SET = frozenset(ACTUATOR_NAMES)
_act_values = itemgetter(*ACTUATOR_NAMES)


def actuators_to_wire(cmd: ActuatorCommand, struts_m=None):
    """The five flight channels, the ground channels (GROUND_ACTUATOR_NAMES) and, from a plant
    with landing gear, the strut compressions ``struts_m`` (nose, left, right) [m]."""
    if struts_m is None:
        return named_vector(ACTUATOR_NAMES + GROUND_ACTUATOR_NAMES,
                            cmd.values() + cmd.ground_values())
    return named_vector(ACTUATOR_NAMES + GROUND_ACTUATOR_NAMES + GEAR_NAMES,
                        cmd.values() + cmd.ground_values() + list(struts_m))


def wire_to_actuators(d) -> ActuatorCommand:
    """The five flight channels are required; a ground channel a message lacks is 0 (flaps
    up, brakes off, nose wheel straight)."""
    if not d.keys() >= _ACT_SET:
        missing = [n for n in ACTUATOR_NAMES if n not in d]
        raise ValueError(f'actuator message lacks {missing}')
    g = d.get
    return ActuatorCommand(*_act_values(d), g('flaps', 0.0), g('brake_left', 0.0),
                           g('brake_right', 0.0), g('nose_wheel', 0.0))


def wire_to_struts(d):
    """(nose, left, right) strut compressions [m] of /plant/actuators, or None from a plant
    without landing gear (weight on a wheel: its compression > 0)."""
    if 'strut_nose_m' not in d:
        return None
    return d['strut_nose_m'], d['strut_left_m'], d['strut_right_m']


# --------------------------------------------------------------------------- commands

INNER_LOOP_CMD_NAMES = ('phi_cmd_rad', 'nz_cmd')
#: what the command transformation transformed, after /inner_loop/cmd's two commands: the
#: outer-loop command u_ol_nrm_K the mode's laws selected, and its source (an index into
#: CMD_SOURCES: the trajectory controller, the autopilot, both per axis, the failsafe hold)
INNER_LOOP_SEL_NAMES = ('u_ol_nrm_K_x', 'u_ol_nrm_K_y', 'u_ol_nrm_K_z', 'cmd_source')
CMD_SOURCES = ('traj_ctrl', 'autopilot', 'mixed', 'hold')
AUTOTHRUST_CMD_NAMES = ('throttle', 'cas_cmd_mps')


def inner_loop_cmd_to_wire(phi_cmd, nz_cmd, u=None, source=None):
    """/inner_loop/cmd; with ``u`` (the selected u_ol_nrm_K) and ``source`` (one of
    CMD_SOURCES) also what was transformed."""
    if u is None:
        return named_vector(INNER_LOOP_CMD_NAMES, (phi_cmd, nz_cmd))
    if source not in CMD_SOURCES:
        raise ValueError(f'command source must be one of {CMD_SOURCES}, got {source!r}')
    return named_vector(INNER_LOOP_CMD_NAMES + INNER_LOOP_SEL_NAMES,
                        (phi_cmd, nz_cmd, *u, CMD_SOURCES.index(source)))


def wire_to_inner_loop_cmd(d):
    """(phi_cmd_rad, nz_cmd); NaN (not controlled) for a missing component."""
    return d.get('phi_cmd_rad', NAN), d.get('nz_cmd', NAN)


def wire_to_inner_loop_selection(d):
    """(u_ol_nrm_K, source) that was transformed, or None when the message does not say (the
    step-response commander, an older bag); source None for an unknown index."""
    if not all(n in d for n in INNER_LOOP_SEL_NAMES):
        return None
    i = d['cmd_source']
    src = CMD_SOURCES[int(i)] if (i == i and 0 <= i < len(CMD_SOURCES) and i == int(i)) else None
    return tuple(d[n] for n in INNER_LOOP_SEL_NAMES[:3]), src


def autothrust_cmd_to_wire(throttle, cas_cmd_mps):
    return named_vector(AUTOTHRUST_CMD_NAMES, (throttle, cas_cmd_mps))


def wire_to_autothrust_cmd(d):
    """(throttle, cas_cmd_mps); NaN for a missing component."""
    return d.get('throttle', NAN), d.get('cas_cmd_mps', NAN)


def vector3_to_wire(v):
    return (float(v[0]), float(v[1]), float(v[2]))


def wire_to_vector3(t):
    return np.array([t[0], t[1], t[2]])


# --------------------------------------------------------------------------- trajectory data

TRAJ_EXTRA = ('ref_north_m', 'ref_east_m', 'ref_down_m', 'segment', 'segment_kind',
              'complete', 'footpoint_speed_mps', 'kappa_h', 'active')
TRAJ_NAMES = TrajectoryData.FIELDS + TRAJ_EXTRA
#: optional names (a message without them is read with NaN): the plan's commanded airspeed
TRAJ_OPTIONAL = ('airspeed_cmd_mps',)
_TRAJ_OUT = TRAJ_NAMES + TRAJ_OPTIONAL
_TRAJ_SET = frozenset(TRAJ_NAMES)
_traj_fields = attrgetter(*TrajectoryData.FIELDS)
_traj_values = itemgetter(*TrajectoryData.FIELDS)


def trajectory_to_wire(td: TrajectoryData, footpoint_speed=NAN, active=True,
                       airspeed_cmd_mps=NAN, phase=None):
    """TrajectoryData as the named vector of /traj_gen/trajectory (``active`` 0: the
    trajectory is suspended by the auto-flight mode, the values are the last ones flown;
    ``airspeed_cmd_mps`` the plan's commanded airspeed on the active leg, NaN: none).
    ``phase``: the takeoff and landing module's phase code (index in
    ``modes.TAKEOFF_LANDING_PHASES``), appended as ``phase`` (takeoff_landing/trajectory)."""
    kappa = td.chi_T_dot / footpoint_speed if footpoint_speed and math.isfinite(footpoint_speed) \
        and abs(footpoint_speed) > 1e-3 else NAN
    vals = list(_traj_fields(td)) + [
        td.ref_pos_ned[0], td.ref_pos_ned[1], td.ref_pos_ned[2], td.segment,
        segment_kind_code(td.segment_kind), 1.0 if td.complete else 0.0, footpoint_speed, kappa,
        1.0 if active else 0.0, airspeed_cmd_mps]
    if phase is not None:
        return named_vector(_TRAJ_OUT + ('phase',), vals + [phase])
    return named_vector(_TRAJ_OUT, vals)


def wire_to_trajectory(t_s, d):
    """(TrajectoryData, extras dict) from the named vector of /traj_gen/trajectory."""
    if not d.keys() >= _TRAJ_SET:
        missing = [n for n in TRAJ_NAMES if n not in d]
        raise ValueError(f'trajectory message lacks {missing}')
    td = TrajectoryData(
        t_s, *_traj_values(d),
        ref_pos_ned=np.array([d['ref_north_m'], d['ref_east_m'], d['ref_down_m']]),
        segment=int(d['segment']), segment_kind=segment_kind_name(d['segment_kind']),
        complete=d['complete'] > 0.5)
    return td, {'footpoint_speed_mps': d['footpoint_speed_mps'], 'kappa_h': d['kappa_h'],
                'active': d['active'] > 0.5 if math.isfinite(d['active']) else True,
                'airspeed_cmd_mps': d.get('airspeed_cmd_mps', NAN),
                'phase': d.get('phase', NAN)}
