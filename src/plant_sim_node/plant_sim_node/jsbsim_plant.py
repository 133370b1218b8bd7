"""JSBSim backend of the plant (ROS-free): the JSBSim c172p / c310 behind the interface of
``dynamics.Plant`` as ``step.PlantSimStep`` uses it (``JSBSimPlant``).

The backend is split by job (docs/plants.md for the choices made):

* ``jsbsim_adapter``: the FGFDMExec of an aircraft with the project's units, frames, signs and
  FCS limits (``JSBSimModel``), the parameter defaults;
* ``jsbsim_plant`` (this module): the plant that steps: servo and lever model, wind, outputs;
* ``jsbsim_trim``: ``trim_jsbsim`` (air start), ``trim_jsbsim_on_ground`` (at rest on the gear);
* ``jsbsim_linearize``: ``linearize_jsbsim`` (the finite differences of ``linearize``).

Here:

* Surfaces: ``ActuatorCommand`` [rad] goes through the project's servo and throttle-lever model
  (``actuators.ServoBank``: 2nd order, rate limit, same numbers as the DA42 by default) and is
  then mapped to JSBSim's normalised ``fcs/*-cmd-norm`` (``JSBSimModel.set_controls``).
* Wind: the project's ``WindModel`` is sampled once per plant step; steady wind plus the linear
  gust velocity (rotated body -> NED) are written to ``atmosphere/wind-*-fps`` (the gust rates
  are not applied). With ``params['turbulence'] = 'jsbsim'`` JSBSim's own MIL-spec turbulence
  (``atmosphere/turb-type`` 3) is used instead, with the wind model's turbulence level.
* The c310's propellers are governed in flight (fixed pitch only for the trim, ``jsbsim_trim``).
"""
import math

import numpy as np

from autoflight_common import frames
from autoflight_common.state import ActuatorCommand, AircraftState, AirData

from .actuators import ServoBank, clamp
# The names of the split-off modules stay importable from here (``from
# plant_sim_node.jsbsim_plant import trim_jsbsim`` ...), as before the split; see __all__.
from .jsbsim_adapter import (AIRCRAFT, FT, G, KT, LBF, PSF, SIGN, SLUG, SLUGFT3, SURFACES,
                             TURBULENCE_SOURCES, _DEFAULTS, JSBSimModel, check_aircraft,
                             surface_limits_deg, surface_limits_rad)
from .jsbsim_linearize import linearize_jsbsim
from .jsbsim_trim import RESIDUAL_TOL, trim_jsbsim, trim_jsbsim_on_ground

__all__ = ['AIRCRAFT', 'FT', 'G', 'KT', 'LBF', 'PSF', 'SIGN', 'SLUG', 'SLUGFT3', 'SURFACES',
           'TURBULENCE_SOURCES', '_DEFAULTS', 'JSBSimModel', 'check_aircraft', 'surface_limits_deg',
           'surface_limits_rad', 'linearize_jsbsim', 'RESIDUAL_TOL', 'trim_jsbsim',
           'trim_jsbsim_on_ground',
           'JSB_TURBULENCE', 'JSBSimPlant']

#: MIL-spec turbulence of JSBSim (turb-type 3): (wind speed at 20 ft [ft/s], severity)
JSB_TURBULENCE = {'light': (25.0, 3), 'moderate': (50.0, 4), 'severe': (75.0, 6)}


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


class JSBSimPlant:
    """JSBSim aircraft with the interface of ``dynamics.Plant`` (as ``PlantSimStep`` uses it).

    ``params``: optional overrides of ``_DEFAULTS`` (servo and lever model, propeller
    ``advance_cmd_norm``, ``mixture_cmd_norm``, ``substeps`` per plant step, the NED origin
    ``origin_lat_deg``/``origin_lon_deg``, ``turbulence``: 'project' | 'jsbsim', ``mass_kg``).
    """

    def __init__(self, aircraft='c172p', dt=0.01, wind=None, params=None, ground_alt_m=None):
        dt = float(dt)
        #: the terrain of an air start [m MSL] (None: JSBSim's default 0 m); a ground start
        #: takes its trim point's
        self.ground_alt_m = None if ground_alt_m is None else float(ground_alt_m)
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
        self._gcmd = (0.0,) * 4         # flaps, brake_left, brake_right, nose_wheel (direct)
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
        """Start from a trim point at ``pos_ned`` with the track ``psi``.

        Air start (``trim_jsbsim``): the trim's air-relative velocity is kept (ground velocity =
        air velocity + wind); terrain at ``ground_alt_m`` (None: JSBSim's default 0 m), a
        retractable gear up.
        Ground start (``trim_jsbsim_on_ground``, ``extra['ground']``): at rest on the gear on
        terrain at ``extra['ground_alt_m']`` with the settled attitude, heading ``psi``; the
        down position must be the settled one, ``-trim_point.alt_m`` (ValueError if it is more
        than 0.5 m off)."""
        tp = trim_point
        ex = tp.extra
        if ex.get('aircraft') != self.aircraft:
            raise ValueError(f'trim point is for {ex.get("aircraft")!r}, plant is {self.aircraft!r}')
        if abs(tp.mass_kg - self.mass_kg) > 1e-6:
            self.m.set_mass(tp.mass_kg)
        ground = bool(ex.get('ground'))
        if ground and abs(-float(pos_ned[2]) - tp.alt_m) > 0.5:
            raise ValueError(f'ground start: pos_ned down {float(pos_ned[2]):.2f} m is not the '
                             f'settled -alt_m {-tp.alt_m:.2f} m of the trim point')
        self.m.set_terrain(ex.get('ground_alt_m', self.ground_alt_m or 0.0))
        self.m.set_gear_down(ground)
        g = tp.command
        self._gcmd = (float(g.flaps), float(g.brake_left), float(g.brake_right),
                      float(g.nose_wheel))
        self.m.set_ground_controls(*self._gcmd)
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
        v_b = np.zeros(3) if ground else v_air + T @ wind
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
        gc = tuple(float(v) for v in cmd.ground_values())
        if not all(math.isfinite(v) for v in u + gc):
            raise ValueError(f'actuator command must be finite, got {u + gc}')
        if self.trim is None:
            raise RuntimeError('JSBSimPlant.step before reset')
        self._gcmd = gc
        self.m.set_ground_controls(*gc)                 # flaps, brakes, steering: JSBSim's own
        self._apply()                                   # surfaces and wind at t_k
        for _ in range(self.m.substeps):
            self.m.f.run()
        self._advance_servos(u)
        self._cmd = u
        self._k += 1
        self._sample_wind(self.m.f['velocities/vt-fps'] * FT)
        self._apply()                                   # outputs at t_k+1 consistent
        if not self.m.wow():
            # Not with weight on wheels: a zero-length run between two steps breaks JSBSim's
            # gear friction (its Lagrange multipliers): the brakes would not decelerate. On the
            # ground the outputs' forces are those of the last run (one step old).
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
        """Surface and lever positions (project servo model) and the ground channels as
        JSBSim has them: flap position 0..1 (``fcs/flap-pos-norm``), brake commands, nose-wheel
        angle [rad, + right] (``fcs/steer-pos-deg`` of the nose unit)."""
        s, x = self.servo, self._srv
        fl, bl, br, nw = self.m.ground_controls()
        return ActuatorCommand(elevator=s.surface_position(0, x[0]),
                               aileron=s.surface_position(1, x[2]),
                               rudder=s.surface_position(2, x[4]),
                               throttle_left=clamp(self._lever[0], 0.0, 1.0),
                               throttle_right=clamp(self._lever[1], 0.0, 1.0),
                               flaps=fl, brake_left=bl, brake_right=br, nose_wheel=nw)

    @property
    def struts_m(self):
        """(nose, left main, right main) strut compressions [m] (codec.GEAR_NAMES), 0 when
        the wheel is off the ground; None if the model has no such gear."""
        return self.m.struts_m()

    @property
    def weight_on_wheels(self):
        """Any gear unit in contact (JSBSim's ``gear/wow``, gear down)."""
        return self.m.wow()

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



if __name__ == '__main__':        # the tables of docs/plants.md, as before the split
    from .jsbsim_linearize import main
    main()
