"""JSBSim adapter (ROS-free): one ``jsbsim.FGFDMExec`` of an aircraft with the project's
conventions (``JSBSimModel``), the aircraft's FCS limits and the property mapping. No actuator
model, no wind model: the plant (``jsbsim_plant``), the trim (``jsbsim_trim``) and the
linearisation (``jsbsim_linearize``) build on it.

Only the JSBSim modules of this package (and the plant node that selects them) import
``jsbsim``; no controller does. See docs/plants.md for the choices made here. In short:

* Units: JSBSim works in ft, lbf, slug; everything here is converted to SI.
* Position: JSBSim's geodetic position is turned into the project's flat-earth NED about the plan
  origin (``autoflight_common.geodesy.LocalFrame`` at MSL for north/east, ``down = -h_MSL``
  exactly). The velocity (``velocities/v-north-fps``...) and the attitude (``attitude/phi-rad``...)
  are JSBSim's, relative to the local NED frame at the aircraft (the difference to the origin's
  frame is 0.01 deg per km).
* Surfaces: a position [rad, project sign] is mapped to JSBSim's normalised ``fcs/*-cmd-norm``
  with the deflection limits read from the aircraft's FCS XML (``aerosurface_scale`` ranges).
  Measured signs: JSBSim's ``elevator-pos-rad``, ``left-aileron-pos-rad`` and
  ``rudder-pos-rad`` have the project's signs (+ elevator pitches nose down, + aileron rolls
  right wing down, + rudder yaws nose left). ``fcs/pitch-trim-cmd-norm`` (and roll/yaw trim)
  are held at 0.
* Specific force: (``forces/fb[xyz]-aero-lbs`` + ``-prop-lbs`` + ``-gear-lbs``) / mass.
* Wind: written to ``atmosphere/wind-*-fps`` (``set_wind``).
* Derivatives (``evaluate``, for trim and linearisation): the state is written as initial
  conditions (``ic/*``), ``run_ic()``, the engines are (re)started with
  ``propulsion/set-running = -1``, the throttle set, ``propulsion.get_steady_state()`` and a
  zero-length ``run()`` (integration suspended) give ``accelerations/udot-ft_sec2`` ...
  ``rdot-rad_sec2`` at that state; ``fixed_pitch`` puts the c310's constant-speed propellers in
  fixed-pitch mode for that (see ``jsbsim_trim``).
"""
import math
import os
import xml.etree.ElementTree as ET

import numpy as np

from autoflight_common.geodesy import LocalFrame

from .actuators import clamp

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

#: where the gusts come from (parameter ``turbulence``): the project's WindModel fed to JSBSim
#: as wind, or JSBSim's own MIL-spec turbulence
TURBULENCE_SOURCES = ('project', 'jsbsim')
#: the parameters of the JSBSim backend and their defaults (``JSBSimModel`` rejects any other
#: name; the servo and lever ones are the plant's, ``jsbsim_plant``)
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


#: the ground channels of ``ActuatorCommand`` -> JSBSim (``JSBSimModel.set_ground_controls``)
GROUND_PROPS = {'flaps': 'fcs/flap-cmd-norm', 'brake_left': 'fcs/left-brake-cmd-norm',
                'brake_right': 'fcs/right-brake-cmd-norm', 'nose_wheel': 'fcs/steer-cmd-norm'}
#: project nose-wheel sign (+ turns right rolling forward) = STEER_SIGN * JSBSim steer angle
#: (measured, see test_jsbsim_ground)
STEER_SIGN = 1.0


def gear_info(aircraft):
    """The landing gear of the aircraft's XML (``ground_reactions``): ``{'nose', 'left',
    'right'}`` -> JSBSim gear unit index (the contacts' order in the file, STRUCTURE contacts
    included), ``'max_steer_rad'`` of the nose unit, ``'retractable'``; or None if the model
    has no nose gear and two mains (BOGEY contacts). The nose unit is the most forward BOGEY
    (smallest structural x), the left main the one of the other two with the smaller y
    (structural frame: x aft, y right)."""
    import jsbsim
    check_aircraft(aircraft)
    path = os.path.join(jsbsim.get_default_root_dir(), 'aircraft', aircraft, aircraft + '.xml')
    gr = ET.parse(path).getroot().find('ground_reactions')
    if gr is None:
        return None
    bogeys = []
    for i, c in enumerate(gr.findall('contact')):
        if (c.get('type') or '').upper() != 'BOGEY':
            continue
        loc = c.find('location')
        if loc is None:
            continue
        k = {'IN': 1.0, 'FT': 12.0, 'M': 1.0 / 0.0254}.get((loc.get('unit') or 'IN').upper(), 1.0)
        xyz = tuple(float(loc.findtext(a)) * k for a in 'xyz')
        ms = c.find('max_steer')
        steer = 0.0
        if ms is not None:
            steer = float(ms.text)
            if (ms.get('unit') or 'DEG').upper() == 'DEG':
                steer = math.radians(steer)
        retract = (c.findtext('retractable') or '0').strip() not in ('0', '')
        bogeys.append((i, c.get('name'), xyz, steer, retract))
    if len(bogeys) != 3:
        return None
    nose = min(bogeys, key=lambda b: b[2][0])
    left, right = sorted((b for b in bogeys if b is not nose), key=lambda b: b[2][1])
    return {'nose': nose[0], 'left': left[0], 'right': right[0], 'max_steer_rad': abs(nose[3]),
            'retractable': any(b[4] for b in bogeys),
            'names': (nose[1], left[1], right[1]),
            'location_in': (nose[2], left[2], right[2])}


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
        self.gear = gear_info(aircraft)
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

    def set_ground_controls(self, flaps, brake_left, brake_right, nose_wheel_rad):
        """The ground channels: flap lever 0..1, brakes 0..1, nose-wheel angle [rad, + right],
        normalised by the nose gear's max steer angle (clamped to +-1)."""
        f = self.f
        f[GROUND_PROPS['flaps']] = clamp(float(flaps), 0.0, 1.0)
        f[GROUND_PROPS['brake_left']] = clamp(float(brake_left), 0.0, 1.0)
        f[GROUND_PROPS['brake_right']] = clamp(float(brake_right), 0.0, 1.0)
        ms = self.gear['max_steer_rad'] if self.gear else 0.0
        f[GROUND_PROPS['nose_wheel']] = (clamp(STEER_SIGN * float(nose_wheel_rad) / ms, -1.0, 1.0)
                                        if ms > 0.0 else 0.0)

    def ground_controls(self):
        """(flap position 0..1, left brake, right brake, nose-wheel angle [rad, + right])."""
        f = self.f
        steer = 0.0
        if self.gear and self.gear['max_steer_rad'] > 0.0:
            steer = STEER_SIGN * math.radians(f[f'fcs/steer-pos-deg[{self.gear["nose"]}]'])
        return (f['fcs/flap-pos-norm'], f[GROUND_PROPS['brake_left']],
                f[GROUND_PROPS['brake_right']], steer)

    def gear_down(self):
        """The landing gear is down (always for fixed gear). JSBSim does not evaluate a
        retracted unit: its WOW and compression keep the values of its last contact."""
        return not self.info['retract'] or self.f['gear/gear-pos-norm'] >= 1.0

    def wow(self):
        """Weight on the wheels (any gear unit in contact, ``gear/wow``; gear down)."""
        return self.gear_down() and bool(self.f['gear/wow'])

    def struts_m(self):
        """(nose, left main, right main) strut compressions [m] (0 off the ground or with the
        gear up); None without such gear."""
        if self.gear is None:
            return None
        f = self.f
        down = self.gear_down()
        return tuple(f[f'gear/unit[{self.gear[k]}]/compression-ft'] * FT
                     if down and f[f'gear/unit[{self.gear[k]}]/WOW'] else 0.0
                     for k in ('nose', 'left', 'right'))

    def set_terrain(self, elevation_m):
        """Terrain elevation [m MSL] (JSBSim's flat terrain, default 0)."""
        self.f['position/terrain-elevation-asl-ft'] = float(elevation_m) / FT

    def set_gear_down(self, down):
        """Retractable gear down (True) or up; no-op for fixed gear."""
        if self.info['retract']:
            v = 1.0 if down else 0.0
            self.f['gear/gear-cmd-norm'] = v
            self.f['gear/gear-pos-norm'] = v

    def touch_height_m(self):
        """Height of the CG above flat ground at which the lowest wheel just touches, wings
        level at theta 0 (from the gear locations and the CG, structural frame z up)."""
        cgz = self.f['inertia/cg-z-in']
        return max(cgz - loc[2] for loc in self.gear['location_in']) * 0.0254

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


# ====================================================================== trim / linearisation
_MODELS = {}


def shared_model(aircraft, mass_kg=None):
    """A cached JSBSimModel for trim and linearisation (one per aircraft), at ``mass_kg``
    (None: the file's loading)."""
    check_aircraft(aircraft)
    if aircraft not in _MODELS:
        _MODELS[aircraft] = JSBSimModel(aircraft)
    m = _MODELS[aircraft]
    target = m.mass0_kg if mass_kg is None else float(mass_kg)
    if abs(m.mass_kg - target) > 1e-6:
        m.set_mass(target)
    return m
