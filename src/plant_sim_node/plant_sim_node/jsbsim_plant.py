"""JSBSim backend of the plant (ROS-free): the JSBSim c172p / c310 behind the interface of
``dynamics.Plant`` as ``step.PlantSimStep`` uses it, plus trim and linearisation.

Only this module (and the plant node that selects it) imports ``jsbsim``; no controller does.
See docs/plants.md for the choices made here. In short:

* Units: JSBSim works in ft, lbf, slug; everything here is converted to SI.
* Position: JSBSim's geodetic position is turned into the project's flat-earth NED about the plan
  origin (``autoflight_common.geodesy.LocalFrame`` at MSL for north/east, ``down = -h_MSL``
  exactly). The velocity (``velocities/v-north-fps``...) and the attitude (``attitude/phi-rad``...)
  are JSBSim's, relative to the local NED frame at the aircraft (the difference to the origin's
  frame is 0.01 deg per km).
* Surfaces: ``ActuatorCommand`` [rad] goes through the project's servo and throttle-lever model
  (``actuators.ServoBank``: 2nd order, rate limit, same numbers as the DA42 by default) and is
  then mapped to JSBSim's normalised ``fcs/*-cmd-norm`` with the deflection limits read from
  the aircraft's FCS XML (``aerosurface_scale`` ranges). Measured signs: JSBSim's
  ``elevator-pos-rad``, ``left-aileron-pos-rad`` and ``rudder-pos-rad`` have the project's
  signs (+ elevator pitches nose down, + aileron rolls right wing down, + rudder yaws nose left).
  ``fcs/pitch-trim-cmd-norm`` (and roll/yaw trim) are held at 0.
* Specific force: (``forces/fb[xyz]-aero-lbs`` + ``-prop-lbs`` + ``-gear-lbs``) / mass.
* Wind: the project's ``WindModel`` is sampled once per plant step; steady wind plus the linear
  gust velocity (rotated body -> NED) are written to ``atmosphere/wind-*-fps`` (the gust rates
  are not applied). With ``params['turbulence'] = 'jsbsim'`` JSBSim's own MIL-spec turbulence
  (``atmosphere/turb-type`` 3) is used instead, with the wind model's turbulence level.
* Derivatives for trim and linearisation: the state is written as initial conditions
  (``ic/*``), ``run_ic()``, the engines are (re)started with ``propulsion/set-running = -1``,
  the throttle set, ``propulsion.get_steady_state()`` and a zero-length ``run()`` (integration
  suspended) give ``accelerations/udot-ft_sec2`` ... ``rdot-rad_sec2`` at that state. For the
  trim and the linearisation the c310's constant-speed propellers are put in fixed-pitch mode
  (``constant-speed-mode = 0``) with the blade angle as a trim unknown that holds the governed
  rpm: JSBSim's steady-state search marches with 0.5-s steps, which makes the governor collapse
  (JSBSim issue #1440). In flight the governor is on again.
"""
import math
import os
import xml.etree.ElementTree as ET

import numpy as np
from scipy.optimize import least_squares

from autoflight_common import frames
from autoflight_common.geodesy import LocalFrame
from autoflight_common.state import ActuatorCommand, AircraftState, AirData

from .actuators import ServoBank, clamp
from .linearize import (INPUT_NAMES, OUTPUT_NAMES, STATE_NAMES, LinearModel)
from .trim import TrimPoint
from autoflight_common.params import finite_float

FT = 0.3048
LBF = 4.4482216152605
SLUG = 14.593902937206
PSF = 47.880258888889
SLUGFT3 = 515.3788183932
G = 9.80665
KT = 1852.0 / 3600.0

AIRCRAFT = {
    # n_engines, retractable gear, constant-speed propellers
    'c172p': {'engines': 1, 'retract': False, 'constant_speed': False},
    'c310': {'engines': 2, 'retract': True, 'constant_speed': True},
}
SURFACES = (('elevator', 'fcs/elevator-pos-rad', 'fcs/elevator-cmd-norm'),
            ('aileron', 'fcs/left-aileron-pos-rad', 'fcs/aileron-cmd-norm'),
            ('rudder', 'fcs/rudder-pos-rad', 'fcs/rudder-cmd-norm'))
#: project surface sign = SIGN * JSBSim position (measured, see the tests)
SIGN = {'elevator': 1.0, 'aileron': 1.0, 'rudder': 1.0}
#: MIL-spec turbulence of JSBSim (turb-type 3): (wind speed at 20 ft [ft/s], severity)
JSB_TURBULENCE = {'light': (25.0, 3), 'moderate': (50.0, 4), 'severe': (75.0, 6)}
RESIDUAL_TOL = 1e-6
#: where the gusts come from (parameter ``turbulence``): the project's WindModel fed to JSBSim
#: as wind, or JSBSim's own MIL-spec turbulence
TURBULENCE_SOURCES = ('project', 'jsbsim')

_DEFAULTS = {
    'servo_omega_radps': 28.0, 'servo_zeta': 0.7, 'surface_rate_max_dps': 60.0,
    'throttle_rate_max_ps': 0.5, 'throttle_lever_gain_ps': 20.0,
    'advance_cmd_norm': 1.0, 'mixture_cmd_norm': 1.0, 'substeps': 1,
    'origin_lat_deg': 48.25, 'origin_lon_deg': 11.65, 'turbulence': 'project',
    'mass_kg': None,
}


def check_aircraft(name):
    if not isinstance(name, str) or name not in AIRCRAFT:
        raise ValueError(f'unknown JSBSim aircraft {name!r}: expected one of {sorted(AIRCRAFT)}')
    return name


def _new_fdm():
    import jsbsim
    jsbsim.FGJSBBase().debug_lvl = 0
    f = jsbsim.FGFDMExec(None)
    f.set_debug_level(0)
    return f


def surface_limits_deg(aircraft):
    """{surface: (min_deg, max_deg)} of the aircraft's FCS (project signs), read from the
    ``aerosurface_scale`` that outputs ``fcs/<surface>-pos-rad``."""
    return {k: v[:2] for k, v in _fcs_surfaces(aircraft).items()}


def surface_limits_rad(aircraft):
    """{surface: (min_rad, max_rad)}: the degrees times the FCS's own gain (0.01745)."""
    return {k: (v[0] * v[2], v[1] * v[2]) for k, v in _fcs_surfaces(aircraft).items()}


def _fcs_surfaces(aircraft):
    import jsbsim
    check_aircraft(aircraft)
    path = os.path.join(jsbsim.get_default_root_dir(), 'aircraft', aircraft, aircraft + '.xml')
    root = ET.parse(path).getroot()
    found = {}
    for el in root.iter('aerosurface_scale'):
        out = (el.findtext('output') or '').strip()
        for name, prop, _ in SURFACES:
            if out == prop:
                gain = float(el.findtext('gain') or 1.0)
                lo = float(el.find('range').findtext('min'))
                hi = float(el.find('range').findtext('max'))
                if abs(gain - math.pi / 180.0) > 1e-4:
                    raise ValueError(f'{aircraft}: {prop} gain {gain} is not deg -> rad')
                s = SIGN[name]
                found[name] = tuple(sorted((s * lo, s * hi))) + (gain,)
    missing = [n for n, _, _ in SURFACES if n not in found]
    if missing:
        raise ValueError(f'{aircraft}: no aerosurface_scale for {missing} in {path}')
    return found


class _Servo:
    """The attributes ServoBank reads (project actuator model in front of JSBSim)."""

    def __init__(self, p, limits_rad):
        self.servo_omega_radps = float(p['servo_omega_radps'])
        self.servo_zeta = float(p['servo_zeta'])
        self.surface_rate_max_dps = float(p['surface_rate_max_dps'])
        self.throttle_rate_max_ps = float(p['throttle_rate_max_ps'])
        self.throttle_lever_gain_ps = float(p['throttle_lever_gain_ps'])
        self._lim = tuple(limits_rad[n] for n, _, _ in SURFACES)

    def surface_limits_rad(self):
        return self._lim


class JSBSimModel:
    """One JSBSim FDM of an aircraft with the project's conventions (no actuator model)."""

    def __init__(self, aircraft, dt=0.01, params=None):
        self.aircraft = check_aircraft(aircraft)
        p = dict(_DEFAULTS)
        p.update(params or {})
        unknown = set(p) - set(_DEFAULTS)
        if unknown:
            raise ValueError(f'unknown JSBSim plant parameter(s) {sorted(unknown)}')
        self.p = p
        self.info = AIRCRAFT[aircraft]
        self.n_eng = self.info['engines']
        self.limits_deg = surface_limits_deg(aircraft)
        self.limits_rad = surface_limits_rad(aircraft)
        self.substeps = int(p['substeps'])
        if self.substeps < 1:
            raise ValueError('substeps must be >= 1')
        self.dt = float(dt)
        f = self.f = _new_fdm()
        if not f.load_model(aircraft):
            raise ValueError(f'JSBSim could not load aircraft {aircraft!r}')
        f.disable_output()
        f.set_dt(self.dt / self.substeps)
        self.frame = LocalFrame(p['origin_lat_deg'], p['origin_lon_deg'], 0.0)
        for k in ('pitch', 'roll', 'yaw'):
            f[f'fcs/{k}-trim-cmd-norm'] = 0.0
        if self.info['retract']:
            f['gear/gear-cmd-norm'] = 0.0
            f['gear/gear-pos-norm'] = 0.0
        for n in range(self.n_eng):
            f[f'fcs/mixture-cmd-norm[{n}]'] = float(p['mixture_cmd_norm'])
            f[f'fcs/advance-cmd-norm[{n}]'] = float(p['advance_cmd_norm'])
        self.mass0_kg = self._mass_now()
        if p['mass_kg'] is not None:
            self.set_mass(p['mass_kg'])

    # ------------------------------------------------------------------ mass
    def _mass_now(self):
        self.f.run_ic()
        return self.f['inertia/mass-slugs'] * SLUG

    @property
    def mass_kg(self):
        return self.f['inertia/mass-slugs'] * SLUG

    def set_mass(self, mass_kg):
        """Set the mass by the weight of point mass 0 (the pilot); the inertias follow from
        JSBSim's mass balance."""
        m = float(mass_kg)
        w0 = self.f['inertia/pointmass-weight-lbs[0]']
        dw = (m - self.mass_kg) / SLUG * 32.174049
        if w0 + dw < 0.0 or not math.isfinite(m):
            raise ValueError(f'{self.aircraft}: mass_kg {mass_kg!r} below the empty mass')
        self.f['inertia/pointmass-weight-lbs[0]'] = w0 + dw
        self.f.run_ic()

    # ------------------------------------------------------------------ commands
    def surface_norm(self, name, rad):
        """Normalised JSBSim command of a surface position [rad, project sign]."""
        lo, hi = self.limits_rad[name]
        d = SIGN[name] * clamp(rad, lo, hi)
        jlo, jhi = sorted((SIGN[name] * lo, SIGN[name] * hi))
        return d / jhi if d >= 0.0 else -d / jlo

    def set_controls(self, de, da, dr, throttles):
        f = self.f
        for (name, _, cmd), v in zip(SURFACES, (de, da, dr)):
            f[cmd] = self.surface_norm(name, v)
        for n in range(self.n_eng):
            f[f'fcs/throttle-cmd-norm[{n}]'] = clamp(float(throttles[n]), 0.0, 1.0)

    def surfaces(self):
        f = self.f
        return tuple(SIGN[name] * f[prop] for name, prop, _ in SURFACES)

    def set_wind(self, wind_ned):
        f = self.f
        f['atmosphere/wind-north-fps'] = float(wind_ned[0]) / FT
        f['atmosphere/wind-east-fps'] = float(wind_ned[1]) / FT
        f['atmosphere/wind-down-fps'] = float(wind_ned[2]) / FT

    # ------------------------------------------------------------------ initial conditions
    def set_ic(self, north, east, h, v_b, euler, pqr):
        """Write the initial conditions: NED position (down = -h), kinematic body velocity
        v_b [m/s], (psi, theta, phi) [rad], body rates [rad/s]; then run_ic()."""
        f = self.f
        lat, lon, _ = self.frame.to_geodetic(north, east, 0.0)
        f['ic/lat-geod-deg'] = float(lat)
        f['ic/long-gc-deg'] = float(lon)
        f['ic/h-sl-ft'] = float(h) / FT
        psi, theta, phi = euler
        f['ic/psi-true-rad'] = float(psi) % (2.0 * math.pi)
        f['ic/theta-rad'] = float(theta)
        f['ic/phi-rad'] = float(phi)
        f['ic/u-fps'], f['ic/v-fps'], f['ic/w-fps'] = (float(v) / FT for v in v_b)
        f['ic/p-rad_sec'], f['ic/q-rad_sec'], f['ic/r-rad_sec'] = (float(v) for v in pqr)
        f.run_ic()

    def fixed_pitch(self, blade_deg):
        """Constant-speed propellers to fixed pitch at ``blade_deg`` (None: governor on)."""
        if not self.info['constant_speed']:
            return
        for n in range(self.n_eng):
            if blade_deg is None:
                self.f[f'propulsion/engine[{n}]/constant-speed-mode'] = 1.0
            else:
                self.f[f'propulsion/engine[{n}]/constant-speed-mode'] = 0.0
                self.f[f'propulsion/engine[{n}]/blade-angle'] = float(blade_deg)

    def start_engines(self, throttles):
        """Start the engines at the current state with steady-state rpm (integration paused)."""
        f = self.f
        f['propulsion/set-running'] = -1
        for n in range(self.n_eng):
            f[f'fcs/mixture-cmd-norm[{n}]'] = float(self.p['mixture_cmd_norm'])
            f[f'fcs/throttle-cmd-norm[{n}]'] = clamp(float(throttles[n]), 0.0, 1.0)
        f.suspend_integration()
        f.run()
        f.get_propulsion().get_steady_state()
        f.run()
        f.resume_integration()

    def zero_run(self):
        """Evaluate all models at the current state without integrating."""
        self.f.suspend_integration()
        self.f.run()
        self.f.resume_integration()

    def evaluate(self, north, east, h, v_b, euler, pqr, de, da, dr, throttle, blade_deg=None):
        """Set the state, controls (surfaces direct, engines at steady state) and compute."""
        self.set_ic(north, east, h, v_b, euler, pqr)
        self.fixed_pitch(blade_deg)
        self.set_controls(de, da, dr, [throttle] * self.n_eng)
        self.start_engines([throttle] * self.n_eng)
        self.converge()

    def converge(self, n_max=30, tol=1e-12):
        """Repeat zero-length runs until the accelerations are a fixed point: JSBSim computes
        alphadot (and betadot) from the accelerations of the previous frame, so one evaluation
        depends on the one before; the fixed point is the implicit (exact) solution."""
        last = None
        for _ in range(n_max):
            self.zero_run()
            a = self.accelerations()
            a = a[0] + a[1]
            if last is not None and max(abs(x - y) for x, y in zip(a, last)) < tol:
                return
            last = a

    # ------------------------------------------------------------------ outputs
    def accelerations(self):
        """(udot, vdot, wdot) [m/s^2], (pdot, qdot, rdot) [rad/s^2] of the last evaluation."""
        f = self.f
        return ((f['accelerations/udot-ft_sec2'] * FT, f['accelerations/vdot-ft_sec2'] * FT,
                 f['accelerations/wdot-ft_sec2'] * FT),
                (f['accelerations/pdot-rad_sec2'], f['accelerations/qdot-rad_sec2'],
                 f['accelerations/rdot-rad_sec2']))

    def specific_force(self):
        f = self.f
        m = f['inertia/mass-slugs']
        return np.array([sum(f[f'forces/fb{ax}-{k}-lbs'] for k in ('aero', 'prop', 'gear'))
                         * LBF / (m * SLUG) for ax in 'xyz'])

    def euler(self):
        f = self.f
        return f['attitude/psi-rad'], f['attitude/theta-rad'], f['attitude/phi-rad']

    def pos_ned(self):
        f = self.f
        n, e, _ = self.frame.to_ned(f['position/lat-geod-deg'], f['position/long-gc-deg'], 0.0)
        return np.array([float(n), float(e), -f['position/h-sl-meters']])

    def vel_ned(self):
        f = self.f
        return np.array([f['velocities/v-north-fps'], f['velocities/v-east-fps'],
                         f['velocities/v-down-fps']]) * FT

    def v_body(self):
        f = self.f
        return np.array([f['velocities/u-fps'], f['velocities/v-fps'], f['velocities/w-fps']]) * FT

    def pqr(self):
        f = self.f
        return np.array([f['velocities/p-rad_sec'], f['velocities/q-rad_sec'],
                         f['velocities/r-rad_sec']])

    def rpm(self):
        return [self.f[f'propulsion/engine[{n}]/engine-rpm'] for n in range(self.n_eng)]

    def thrust_n(self):
        return [self.f[f'propulsion/engine[{n}]/thrust-lbs'] * LBF for n in range(self.n_eng)]

    def blade_deg(self):
        if not self.info['constant_speed']:
            return None
        return self.f['propulsion/engine[0]/blade-angle']


# ====================================================================== plant
class JSBSimPlant:
    """JSBSim aircraft with the interface of ``dynamics.Plant`` (as ``PlantSimStep`` uses it).

    ``params``: optional overrides of ``_DEFAULTS`` (servo and lever model, propeller
    ``advance_cmd_norm``, ``mixture_cmd_norm``, ``substeps`` per plant step, the NED origin
    ``origin_lat_deg``/``origin_lon_deg``, ``turbulence``: 'project' | 'jsbsim', ``mass_kg``).
    """

    def __init__(self, aircraft='c172p', dt=0.01, wind=None, params=None):
        dt = float(dt)
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f'dt must be a positive finite number, got {dt!r}')
        self.m = JSBSimModel(aircraft, dt, params)
        self.aircraft = aircraft
        self.dt = dt
        self.wind = wind
        p = self.m.p
        if p['turbulence'] not in TURBULENCE_SOURCES:
            raise ValueError(f"turbulence must be 'project' or 'jsbsim', got {p['turbulence']!r}")
        self.servo = ServoBank(_Servo(p, self.m.limits_rad))
        self._k = 0
        self._srv = [0.0] * 6          # elevator, rate, aileron, rate, rudder, rate
        self._lever = [0.0, 0.0]
        self._cmd = (0.0,) * 5
        self._ws = (np.zeros(3), np.zeros(3), np.zeros(3))
        self.trim = None

    # ---------------------------------------------------------------- set-up
    @property
    def mass_kg(self):
        return self.m.mass_kg

    def set_mass(self, mass_kg):
        self.m.set_mass(mass_kg)

    def _sample_wind(self, tas_mps):
        if self.wind is None:
            self._ws = (np.zeros(3), np.zeros(3), np.zeros(3))
            return
        w, g, gr = self.wind.sample(self.t_s, -self.m.pos_ned()[2] if self._k else self._alt0,
                                    tas_mps)
        self._ws = (np.array(w, dtype=float), np.array(g, dtype=float), np.array(gr, dtype=float))

    def _jsb_turbulence(self):
        f = self.m.f
        level = getattr(self.wind, 'turbulence', 'none') if self.wind is not None else 'none'
        if self.m.p['turbulence'] == 'jsbsim' and level in JSB_TURBULENCE:
            spd, sev = JSB_TURBULENCE[level]
            f['atmosphere/turb-type'] = 3
            f['atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps'] = spd
            f['atmosphere/turbulence/milspec/severity'] = sev
        else:
            f['atmosphere/turb-type'] = 0

    def _wind_total_ned(self, quat):
        w, g, _ = self._ws
        if self.m.p['turbulence'] == 'jsbsim':
            return w
        return w + frames.T_BO_from_quat(quat).T @ g

    def reset(self, trim_point, pos_ned=(0.0, 0.0, -1000.0), psi=0.0):
        """Start from a trim point (``trim_jsbsim``) at ``pos_ned`` with the track ``psi``; the
        trim's air-relative velocity is kept (ground velocity = air velocity + wind)."""
        tp = trim_point
        ex = tp.extra
        if ex.get('aircraft') != self.aircraft:
            raise ValueError(f'trim point is for {ex.get("aircraft")!r}, plant is {self.aircraft!r}')
        if abs(tp.mass_kg - self.mass_kg) > 1e-6:
            self.m.set_mass(tp.mass_kg)
        self._k = 0
        self._alt0 = -float(pos_ned[2])
        if self.wind is not None and hasattr(self.wind, 'reset'):
            self.wind.reset()
        self._jsb_turbulence()
        self._sample_wind(tp.tas_mps)
        euler = (float(psi) + ex['psi'], tp.theta, ex['phi'])
        quat = frames.quat_from_euler(*euler)
        T = frames.T_BO(*euler)
        V, a, b = tp.tas_mps, tp.alpha, ex['beta']
        v_air = np.array([V * math.cos(a) * math.cos(b), V * math.sin(b),
                          V * math.sin(a) * math.cos(b)])
        wind = self._wind_total_ned(quat)
        v_b = v_air + T @ wind
        self.m.set_wind(wind)
        self.m.set_ic(float(pos_ned[0]), float(pos_ned[1]), -float(pos_ned[2]), v_b, euler,
                      (0.0, 0.0, 0.0))
        th = [tp.throttle] * self.m.n_eng
        self.m.fixed_pitch(ex.get('blade_deg'))
        self.m.set_controls(tp.elevator, tp.aileron, tp.rudder, th)
        self.m.start_engines(th)
        self.m.fixed_pitch(None)          # governor on in flight
        self.m.zero_run()
        self._srv = [tp.elevator, 0.0, tp.aileron, 0.0, tp.rudder, 0.0]
        self._lever = [tp.throttle, tp.throttle]
        self._cmd = tuple(float(v) for v in tp.command.values())
        self.trim = tp

    # ---------------------------------------------------------------- stepping
    def _servo_deriv(self, x, lv, u):
        s = self.servo
        xd = [x[1], s.surface_accel(0, x[0], x[1], u[0]),
              x[3], s.surface_accel(1, x[2], x[3], u[1]),
              x[5], s.surface_accel(2, x[4], x[5], u[2])]
        return xd, [s.lever_rate(lv[0], u[3]), s.lever_rate(lv[1], u[4])]

    def _advance_servos(self, u):
        h = self.dt
        x0, l0 = self._srv, self._lever
        k1, m1 = self._servo_deriv(x0, l0, u)
        x = [a + 0.5 * h * b for a, b in zip(x0, k1)]
        l = [a + 0.5 * h * b for a, b in zip(l0, m1)]
        k2, m2 = self._servo_deriv(x, l, u)
        x = [a + 0.5 * h * b for a, b in zip(x0, k2)]
        l = [a + 0.5 * h * b for a, b in zip(l0, m2)]
        k3, m3 = self._servo_deriv(x, l, u)
        x = [a + h * b for a, b in zip(x0, k3)]
        l = [a + h * b for a, b in zip(l0, m3)]
        k4, m4 = self._servo_deriv(x, l, u)
        self._srv = [a + h / 6.0 * (b + 2 * (c + d) + e) for a, b, c, d, e in zip(x0, k1, k2, k3, k4)]
        self._lever = [a + h / 6.0 * (b + 2 * (c + d) + e) for a, b, c, d, e in zip(l0, m1, m2, m3, m4)]

    def _apply(self):
        a = self.actuators
        th = ([0.5 * (a.throttle_left + a.throttle_right)] if self.m.n_eng == 1
              else [a.throttle_left, a.throttle_right])
        self.m.set_controls(a.elevator, a.aileron, a.rudder, th)
        self.m.set_wind(self._wind_total_ned(self._quat()))

    def _quat(self):
        return frames.quat_from_euler(*self.m.euler())

    def step(self, cmd):
        """Advance one step dt holding ``cmd`` (ActuatorCommand) and the current wind sample."""
        u = (float(cmd.elevator), float(cmd.aileron), float(cmd.rudder),
             float(cmd.throttle_left), float(cmd.throttle_right))
        if not all(math.isfinite(v) for v in u):
            raise ValueError(f'actuator command must be finite, got {u}')
        if self.trim is None:
            raise RuntimeError('JSBSimPlant.step before reset')
        self._apply()                                   # surfaces and wind at t_k
        for _ in range(self.m.substeps):
            self.m.f.run()
        self._advance_servos(u)
        self._cmd = u
        self._k += 1
        self._sample_wind(self.m.f['velocities/vt-fps'] * FT)
        self._apply()                                   # outputs at t_k+1 consistent
        self.m.zero_run()

    def run(self, cmd, duration_s):
        for _ in range(int(round(duration_s / self.dt))):
            self.step(cmd)

    # ---------------------------------------------------------------- outputs
    @property
    def t_s(self):
        return self._k * self.dt

    @property
    def state(self):
        m = self.m
        psi, theta, phi = m.euler()
        q = frames.quat_from_euler(psi, theta, phi)
        return AircraftState(t_s=self.t_s, pos_ned=m.pos_ned(), vel_ned=m.vel_ned(), quat=q,
                             omega_b=m.pqr(), f_b=m.specific_force())

    @property
    def air_data(self):
        f = self.m.f
        return AirData(t_s=self.t_s, tas_mps=f['velocities/vt-fps'] * FT,
                       cas_mps=f['velocities/vc-fps'] * FT, alpha_rad=f['aero/alpha-rad'],
                       beta_rad=f['aero/beta-rad'], dynamic_pressure_pa=f['aero/qbar-psf'] * PSF,
                       static_pressure_pa=f['atmosphere/P-psf'] * PSF,
                       density_kgpm3=f['atmosphere/rho-slugs_ft3'] * SLUGFT3,
                       temperature_k=f['atmosphere/T-R'] * 5.0 / 9.0)

    @property
    def actuators(self):
        s, x = self.servo, self._srv
        return ActuatorCommand(elevator=s.surface_position(0, x[0]),
                               aileron=s.surface_position(1, x[2]),
                               rudder=s.surface_position(2, x[4]),
                               throttle_left=clamp(self._lever[0], 0.0, 1.0),
                               throttle_right=clamp(self._lever[1], 0.0, 1.0))

    @property
    def jsbsim_surfaces(self):
        """Surface positions [rad, project signs] as JSBSim's FCS has them."""
        return self.m.surfaces()

    @property
    def thrust_n(self):
        return tuple(self.m.thrust_n())

    @property
    def wind_ned(self):
        return np.array(self._ws[0])

    @property
    def gust(self):
        return np.array(self._ws[1]), np.array(self._ws[2])

    @property
    def fdm(self):
        """The underlying jsbsim.FGFDMExec (for inspection)."""
        return self.m.f


# ====================================================================== trim
_MODELS = {}


def _model(aircraft, mass_kg=None):
    """A cached JSBSimModel for trim and linearisation (one per aircraft)."""
    check_aircraft(aircraft)
    if aircraft not in _MODELS:
        _MODELS[aircraft] = JSBSimModel(aircraft)
    m = _MODELS[aircraft]
    target = m.mass0_kg if mass_kg is None else float(mass_kg)
    if abs(m.mass_kg - target) > 1e-6:
        m.set_mass(target)
    return m


def _num(name, v):
    return finite_float(v, f'trim_jsbsim: {name}', ValueError)


def _rpm_target(m):
    lo, hi = 700.0, 2700.0          # propC10v minrpm / maxrpm (c310)
    return lo + (hi - lo) * float(m.p['advance_cmd_norm'])


def trim_jsbsim(aircraft, tas_mps, alt_m, mass_kg=None, gamma_rad=0.0):
    """Straight, wings-level steady trim of a JSBSim aircraft at true airspeed ``tas_mps``,
    altitude ``alt_m`` MSL, flight-path angle ``gamma_rad``, track north.

    Unknowns: theta, heading relative to the track (sideslip), elevator, aileron, rudder,
    throttle (and for constant-speed propellers the blade angle that holds the governed rpm);
    residuals: u, v, w, p, q, r accelerations of JSBSim (and rpm). Returns a ``TrimPoint``;
    ``extra`` holds beta, phi, psi (heading - track), blade angle, rpm and the aircraft name.
    Raises ValueError if no trim exists."""
    m = _model(aircraft, mass_kg)
    V = _num('tas_mps', tas_mps)
    h = _num('alt_m', alt_m)
    gam = _num('gamma_rad', gamma_rad)
    if V <= 10.0:
        raise ValueError(f'trim_jsbsim: tas_mps must be > 10 m/s, got {V}')
    cs = m.info['constant_speed']
    v_ned = np.array([V * math.cos(gam), 0.0, -V * math.sin(gam)])
    rpm_t = _rpm_target(m) if cs else None

    def evaluate(z):
        th, psi, de, da, dr, thr = z[:6]
        blade = z[6] if cs else None
        euler = (psi, th, 0.0)
        v_b = frames.T_BO(*euler) @ v_ned
        m.evaluate(0.0, 0.0, h, v_b, euler, (0.0, 0.0, 0.0), de, da, dr, thr, blade)

    def resid(z):
        evaluate(z)
        (ud, vd, wd), (pd, qd, rd) = m.accelerations()
        r = [ud, vd, wd, pd, qd, rd]
        if cs:
            r.append((m.rpm()[0] - rpm_t) / 1000.0)
        return r

    (elo, ehi), (alo, ahi), (rlo, rhi) = (m.limits_rad[k] for k in ('elevator', 'aileron', 'rudder'))
    lo = [math.radians(-10), math.radians(-15), elo, alo, rlo, 0.0]
    hi = [math.radians(25), math.radians(15), ehi, ahi, rhi, 1.0]
    z0 = [math.radians(3.0) + gam, 0.0, 0.5 * elo * 0.2, 0.0, 0.0, 0.6]
    if cs:
        lo.append(11.0)
        hi.append(27.0)
        z0.append(19.0)
    z0 = [min(max(v, l + 1e-6), u - 1e-6) for v, l, u in zip(z0, lo, hi)]
    sol = least_squares(resid, z0, bounds=(lo, hi), x_scale='jac', xtol=1e-14, ftol=1e-14,
                        gtol=1e-14, max_nfev=400, diff_step=1e-6)
    z = [float(v) for v in sol.x]
    r = resid(z)
    res = max(abs(v) for v in r[:6])
    th, psi, de, da, dr, thr = z[:6]
    blade = z[6] if cs else None
    alpha = float(m.f['aero/alpha-rad'])
    beta = float(m.f['aero/beta-rad'])
    msg = (f'trim_jsbsim: no trim of {aircraft} at {V:.2f} m/s TAS, {h:.0f} m, '
           f'gamma {math.degrees(gam):.2f} deg (residual {res:.2e}; theta {math.degrees(th):.2f} '
           f'deg, elevator {math.degrees(de):.2f} deg, throttle {thr:.3f})')
    if res > RESIDUAL_TOL or (cs and abs(r[6]) > 1e-3):
        raise ValueError(msg)
    for v, l, u, name in ((de, elo, ehi, 'elevator'), (da, alo, ahi, 'aileron'),
                          (dr, rlo, rhi, 'rudder'), (thr, 0.0, 1.0, 'throttle')):
        if v <= l + 1e-6 or v >= u - 1e-6:
            raise ValueError(msg + f': {name} at its limit')
    cmd = ActuatorCommand(elevator=de, aileron=da, rudder=dr, throttle_left=thr, throttle_right=thr)
    f = m.f
    qS = f['aero/qbar-psf'] * f['metrics/Sw-sqft'] * LBF
    ca, sa = math.cos(alpha), math.sin(alpha)
    lift = (-f['forces/fbz-aero-lbs'] * ca + f['forces/fbx-aero-lbs'] * sa) * LBF
    CL = lift / qS if qS > 0 else 0.0
    x = np.array([V, alpha, beta, 0.0, 0.0, 0.0, 0.0, th, psi, de, da, dr, thr])
    return TrimPoint(tas_mps=V, alt_m=h, mass_kg=m.mass_kg, gamma_rad=gam, alpha=alpha, theta=th,
                     elevator=de, aileron=da, rudder=dr, throttle=thr, command=cmd, x=x,
                     residual=res, CL=CL, thrust_n=m.thrust_n()[0],
                     cas_mps=f['velocities/vc-fps'] * FT,
                     extra={'aircraft': aircraft, 'beta': beta, 'phi': 0.0, 'psi': psi,
                            'blade_deg': blade, 'rpm': m.rpm(), 'nfev': sol.nfev,
                            'x_names': ('V', 'alpha', 'beta', 'p', 'q', 'r', 'phi', 'theta',
                                        'psi', 'elevator', 'aileron', 'rudder', 'throttle')})


# ====================================================================== linearisation
# central-difference steps: JSBSim's tables are piecewise linear, so the steps are larger
# than for the analytic plant (they straddle table breakpoints less often than they average them)
_DX = (0.05, 1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 1.0, 1.0, 1.0)
_DU = (1e-3, 1e-3, 1e-3, 1e-3)


def _f(m, z, u, blade):
    V, a, b, p, q, r, phi, th, psi, n, e, h = z
    cb = math.cos(b)
    v_b = (V * math.cos(a) * cb, V * math.sin(b), V * math.sin(a) * cb)
    m.evaluate(n, e, h, v_b, (psi, th, phi), (p, q, r), u[0], u[1], u[2], u[3], blade)
    (ud, vd, wd), (pd, qd, rd) = m.accelerations()
    ub, vb, wb = v_b
    Vxz2 = ub * ub + wb * wb
    Vdot = (ub * ud + vb * vd + wb * wd) / V
    adot = (ub * wd - wb * ud) / Vxz2
    bdot = (vd * V - vb * Vdot) / (V * math.sqrt(Vxz2))
    psid, thd, phid = frames.euler_rates(p, q, r, th, phi)
    vn = frames.T_BO(psi, th, phi).T @ np.array(v_b)
    zd = [Vdot, adot, bdot, pd, qd, rd, phid, thd, psid, vn[0], vn[1], -vn[2]]
    fx, fy, fz = m.specific_force()
    y = list(z[0:9]) + [h, fx / G, fy / G, -fz / G]
    return np.array(zd), np.array(y)


def linearize_jsbsim(aircraft, trim_point):
    """Central finite differences of JSBSim's rigid-body dynamics at ``trim_point``
    (``trim_jsbsim``); surfaces and throttle act directly (no servo, engines at steady state:
    quasi-static rpm, for the c310 at the trim's fixed blade angle). Returns a LinearModel
    with the states, inputs and outputs of ``plant_sim_node.linearize``."""
    tp = trim_point
    if tp.extra.get('aircraft') != aircraft:
        raise ValueError(f'trim point is for {tp.extra.get("aircraft")!r}, not {aircraft!r}')
    m = _model(aircraft, tp.mass_kg)
    ex = tp.extra
    z0 = np.array([tp.tas_mps, tp.alpha, ex['beta'], 0.0, 0.0, 0.0, ex['phi'], tp.theta,
                   ex['psi'], 0.0, 0.0, tp.alt_m])
    u0 = np.array([tp.elevator, tp.aileron, tp.rudder, tp.throttle])
    blade = ex.get('blade_deg')
    _, y0 = _f(m, z0, u0, blade)
    nx, nu, ny = len(z0), len(u0), len(y0)
    A, C = np.zeros((nx, nx)), np.zeros((ny, nx))
    B, D = np.zeros((nx, nu)), np.zeros((ny, nu))
    for j in range(nx):
        dz = np.zeros(nx)
        dz[j] = _DX[j]
        fp, yp = _f(m, z0 + dz, u0, blade)
        fm, ym = _f(m, z0 - dz, u0, blade)
        A[:, j] = (fp - fm) / (2.0 * _DX[j])
        C[:, j] = (yp - ym) / (2.0 * _DX[j])
    for j in range(nu):
        du = np.zeros(nu)
        du[j] = _DU[j]
        fp, yp = _f(m, z0, u0 + du, blade)
        fm, ym = _f(m, z0, u0 - du, blade)
        B[:, j] = (fp - fm) / (2.0 * _DU[j])
        D[:, j] = (yp - ym) / (2.0 * _DU[j])
    return LinearModel(A, B, C, D, STATE_NAMES, INPUT_NAMES, OUTPUT_NAMES, z0, u0, y0, tp)


def _tables(aircraft, cas_kts, alt_m=1000.0):
    """Markdown trim and mode rows (``python -m plant_sim_node.jsbsim_plant c172p 90 100``)."""
    from autoflight_common import isa
    from .linearize import mode_table_parts
    d = 180.0 / math.pi
    rows, mrows = [], []
    for kt in cas_kts:
        tp = trim_jsbsim(aircraft, isa.tas_from_cas(kt * KT, alt_m), alt_m)
        rows.append(f'| {aircraft} | {kt:.0f} | {tp.tas_mps / KT:.1f} | {tp.alpha * d:.2f} | '
                    f'{tp.theta * d:.2f} | {tp.extra["beta"] * d:.2f} | {tp.elevator * d:.2f} | '
                    f'{tp.aileron * d:.2f} | {tp.rudder * d:.2f} | {tp.throttle:.3f} | '
                    f'{tp.extra["rpm"][0]:.0f} | {tp.residual:.1e} |')
        md = linearize_jsbsim(aircraft, tp).modes()
        sp, ph, rs, dr, sl, t2 = mode_table_parts(md)
        mrows.append(
            f'| {aircraft} | {kt:.0f} | {sp["wn"]:.2f} | {sp["zeta"]:.2f} | '
            f'{ph["period_s"] or float("nan"):.1f} | {ph["zeta"]:.3f} | {rs["tau_s"]:.3f} | '
            f'{dr["wn"]:.2f} | {dr["zeta"]:.3f} | {sl["eigenvalue"].real:.4f} ({t2}) |')
    return rows, mrows


if __name__ == '__main__':
    import sys
    ac = sys.argv[1] if len(sys.argv) > 1 else 'c172p'
    speeds = [float(v) for v in sys.argv[2:]] or [90.0]
    r, mr = _tables(ac, speeds)
    print('\n'.join(r))
    print('\n'.join(mr))
