"""Aircraft parameters of the DA42-class plant: mass, geometry, aerodynamics, engines, actuators.

The numbers live in ``autoflight_bringup/config/da42.yaml`` under
``plant_sim_node.ros__parameters.aircraft``; their sources are tabulated in ``docs/plant.md``.
Every field is a plain float (SI, angles of limits in degrees where the name says ``_deg``).
"""
from dataclasses import dataclass, fields
import math

from autoflight_common.params import load_yaml_file

#: field name -> (description, constraint) with constraint one of
#: 'pos' (> 0), 'nonneg' (>= 0), 'neg' (< 0), 'any', 'unit' (0 < x <= 1)
_SPEC = {
    # mass and geometry (DA42 NG AFM section 1.4 / 2.x, inertias from Roskam radii of gyration)
    'mass_kg': ('nominal mass', 'pos'),
    'mass_max_kg': ('maximum take-off mass', 'pos'),
    'wing_area_m2': ('reference wing area S', 'pos'),
    'span_m': ('wing span b', 'pos'),
    'mac_m': ('mean aerodynamic chord c', 'pos'),
    'length_m': ('overall length', 'pos'),
    'Ixx_kgm2': ('roll moment of inertia at mass_kg', 'pos'),
    'Iyy_kgm2': ('pitch moment of inertia at mass_kg', 'pos'),
    'Izz_kgm2': ('yaw moment of inertia at mass_kg', 'pos'),
    'Ixz_kgm2': ('product of inertia (Stevens & Lewis sign) at mass_kg', 'any'),
    # lift
    'CL0': ('lift coefficient at alpha = 0 (body axis)', 'any'),
    'CL_alpha': ('lift-curve slope [1/rad]', 'pos'),
    'CL_q': ('lift due to q c/(2V) [1/rad]', 'any'),
    'CL_alphadot': ('lift due to alphadot c/(2V) [1/rad]', 'any'),
    'CL_de': ('lift due to elevator [1/rad]', 'any'),
    'alpha_stall_deg': ('centre of the stall blending sigmoid', 'pos'),
    'stall_sharpness': ('sigmoid steepness M [1/rad]', 'pos'),
    'CL_poststall': ('post-stall lift amplitude, CL = CL_poststall sin(2 alpha)', 'pos'),
    # drag
    'CD0': ('zero-lift drag coefficient', 'pos'),
    'oswald_e': ('Oswald efficiency factor', 'unit'),
    'CD_beta2': ('drag due to beta^2 [1/rad^2]', 'nonneg'),
    'CD_de2': ('drag due to elevator^2 [1/rad^2]', 'nonneg'),
    'CD_poststall': ('separated-flow drag amplitude, dCD = sigma CD_poststall sin^2(alpha)', 'nonneg'),
    # side force
    'CY_beta': ('side force due to beta [1/rad]', 'neg'),
    'CY_p': ('side force due to p b/(2V) [1/rad]', 'any'),
    'CY_r': ('side force due to r b/(2V) [1/rad]', 'any'),
    'CY_dr': ('side force due to rudder [1/rad]', 'any'),
    # rolling moment
    'Cl_beta': ('dihedral effect [1/rad]', 'neg'),
    'Cl_p': ('roll damping [1/rad]', 'neg'),
    'Cl_r': ('roll due to yaw rate, CL-independent part [1/rad]', 'any'),
    'Cl_r_CL': ('roll due to yaw rate per unit CL [1/rad]', 'any'),
    'Cl_da': ('aileron roll power [1/rad]', 'pos'),
    'Cl_dr': ('roll due to rudder [1/rad]', 'any'),
    # pitching moment
    'Cm0': ('pitching moment at alpha = 0, de = 0', 'any'),
    'Cm_alpha': ('static stability [1/rad]', 'neg'),
    'Cm_q': ('pitch damping [1/rad]', 'neg'),
    'Cm_alphadot': ('pitch due to alphadot [1/rad]', 'any'),
    'Cm_de': ('elevator power [1/rad]', 'neg'),
    # yawing moment
    'Cn_beta': ('weathercock stability [1/rad]', 'pos'),
    'Cn_p': ('yaw due to roll rate, CL-independent part [1/rad]', 'any'),
    'Cn_p_CL': ('yaw due to roll rate per unit CL [1/rad]', 'any'),
    'Cn_r': ('yaw damping [1/rad]', 'neg'),
    'Cn_da': ('adverse yaw due to aileron [1/rad]', 'any'),
    'Cn_dr': ('rudder power [1/rad]', 'neg'),
    # propulsion (per engine)
    'engine_power_max_w': ('rated shaft power per engine', 'pos'),
    'prop_efficiency': ('propeller efficiency eta in T = eta P / sqrt(V^2 + V_s^2)', 'unit'),
    'prop_v_static_mps': ('V_s: static thrust T0 = eta P / V_s', 'pos'),
    'engine_tau_s': ('first-order spool-up time constant', 'pos'),
    'engine_arm_y_m': ('lateral arm of each thrust line from the plane of symmetry', 'nonneg'),
    'engine_critical_alt_m': ('altitude up to which rated power is available', 'any'),
    'power_lapse_exponent': ('n in P = P_max (rho/rho_crit)^n above the critical altitude', 'nonneg'),
    # actuators (ACE / ECU)
    'servo_omega_radps': ('surface servo natural frequency', 'pos'),
    'servo_zeta': ('surface servo damping ratio', 'pos'),
    'surface_rate_max_dps': ('surface rate limit [deg/s]', 'pos'),
    'elevator_min_deg': ('elevator limit, trailing edge up (negative)', 'neg'),
    'elevator_max_deg': ('elevator limit, trailing edge down (positive)', 'pos'),
    'aileron_max_deg': ('aileron limit (symmetric)', 'pos'),
    'rudder_max_deg': ('rudder limit (symmetric)', 'pos'),
    'throttle_rate_max_ps': ('throttle lever rate limit [1/s]', 'pos'),
    'throttle_lever_gain_ps': ('throttle lever tracking gain [1/s]', 'pos'),
    # flaps (DA42 AFM: UP 0, APP 20, LDG 42 deg; increments at LDG, linear in the deflection)
    'flap_app_deg': ('flap deflection of the APP detent', 'pos'),
    'flap_ldg_deg': ('flap deflection of the LDG detent', 'pos'),
    'flap_travel_s': ('flap travel time UP -> LDG (rate limit)', 'pos'),
    'flap_gain_ps': ('flap position tracking gain [1/s]', 'pos'),
    'dCL_flap': ('lift increment at LDG flaps (alpha unchanged)', 'any'),
    'dCD_flap': ('drag increment at LDG flaps', 'nonneg'),
    'dCm_flap': ('pitching-moment increment at LDG flaps', 'any'),
    'dalpha_stall_flap_deg': ('shift of the stall sigmoid centre at LDG flaps', 'any'),
    # landing gear (DA42 NG AFM 1.4: track 2.95 m, wheelbase 1.735 m; the rest estimated)
    'gear_nose_x_m': ('nose-wheel contact point ahead of the CG (body x)', 'pos'),
    'gear_main_x_m': ('main-wheel contact points, body x from the CG (negative: aft)', 'any'),
    'gear_main_y_m': ('main-wheel contact points, |body y| (half the track)', 'pos'),
    'gear_z_m': ('contact points of the extended struts below the CG (body z)', 'pos'),
    'gear_freq_hz': ('strut natural frequency on its static load at mass_max_kg [Hz]', 'pos'),
    'gear_damping_ratio': ('strut damping ratio', 'pos'),
    'gear_damping_ramp_m': ('compression over which the strut damping fades in', 'pos'),
    'tyre_mu_roll': ('rolling-resistance coefficient', 'nonneg'),
    'tyre_mu_brake': ('braking friction coefficient at full brake (mains)', 'nonneg'),
    'tyre_mu_side': ('lateral friction coefficient (saturated)', 'nonneg'),
    'tyre_v_ref_mps': ('longitudinal slip velocity of the tanh saturation', 'pos'),
    'tyre_v_side_ref_mps': ('lateral slip velocity of the tanh saturation', 'pos'),
    'nose_wheel_max_deg': ('nose-wheel steering limit (symmetric)', 'pos'),
    'nose_wheel_rate_dps': ('nose-wheel steering rate limit [deg/s]', 'pos'),
    'nose_wheel_gain_ps': ('nose-wheel tracking gain [1/s]', 'pos'),
}


@dataclass
class AircraftParams:
    """All plant parameters (see ``_SPEC`` for the meaning of each field)."""
    mass_kg: float
    mass_max_kg: float
    wing_area_m2: float
    span_m: float
    mac_m: float
    length_m: float
    Ixx_kgm2: float
    Iyy_kgm2: float
    Izz_kgm2: float
    Ixz_kgm2: float
    CL0: float
    CL_alpha: float
    CL_q: float
    CL_alphadot: float
    CL_de: float
    alpha_stall_deg: float
    stall_sharpness: float
    CL_poststall: float
    CD0: float
    oswald_e: float
    CD_beta2: float
    CD_de2: float
    CD_poststall: float
    CY_beta: float
    CY_p: float
    CY_r: float
    CY_dr: float
    Cl_beta: float
    Cl_p: float
    Cl_r: float
    Cl_r_CL: float
    Cl_da: float
    Cl_dr: float
    Cm0: float
    Cm_alpha: float
    Cm_q: float
    Cm_alphadot: float
    Cm_de: float
    Cn_beta: float
    Cn_p: float
    Cn_p_CL: float
    Cn_r: float
    Cn_da: float
    Cn_dr: float
    engine_power_max_w: float
    prop_efficiency: float
    prop_v_static_mps: float
    engine_tau_s: float
    engine_arm_y_m: float
    engine_critical_alt_m: float
    power_lapse_exponent: float
    servo_omega_radps: float
    servo_zeta: float
    surface_rate_max_dps: float
    elevator_min_deg: float
    elevator_max_deg: float
    aileron_max_deg: float
    rudder_max_deg: float
    throttle_rate_max_ps: float
    throttle_lever_gain_ps: float
    flap_app_deg: float
    flap_ldg_deg: float
    flap_travel_s: float
    flap_gain_ps: float
    dCL_flap: float
    dCD_flap: float
    dCm_flap: float
    dalpha_stall_flap_deg: float
    gear_nose_x_m: float
    gear_main_x_m: float
    gear_main_y_m: float
    gear_z_m: float
    gear_freq_hz: float
    gear_damping_ratio: float
    gear_damping_ramp_m: float
    tyre_mu_roll: float
    tyre_mu_brake: float
    tyre_mu_side: float
    tyre_v_ref_mps: float
    tyre_v_side_ref_mps: float
    nose_wheel_max_deg: float
    nose_wheel_rate_dps: float
    nose_wheel_gain_ps: float

    # ---- derived quantities ----
    @property
    def aspect_ratio(self):
        return self.span_m ** 2 / self.wing_area_m2

    @property
    def k_induced(self):
        """Induced-drag factor k = 1 / (pi e AR)."""
        return 1.0 / (math.pi * self.oswald_e * self.aspect_ratio)

    def surface_limits_rad(self):
        """((lo, hi) elevator, (lo, hi) aileron, (lo, hi) rudder) in rad."""
        d = math.pi / 180.0
        return ((self.elevator_min_deg * d, self.elevator_max_deg * d),
                (-self.aileron_max_deg * d, self.aileron_max_deg * d),
                (-self.rudder_max_deg * d, self.rudder_max_deg * d))

    def to_dict(self):
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_dict(cls, d):
        """Validate and build. Missing, unknown, non-numeric, NaN/inf or out-of-range
        entries raise ``ValueError`` naming the key."""
        if not isinstance(d, dict):
            raise ValueError(f'aircraft parameters must be a mapping, got {type(d).__name__}')
        names = [f.name for f in fields(cls)]
        unknown = sorted(set(d) - set(names))
        if unknown:
            raise ValueError(f'unknown aircraft parameter(s): {", ".join(map(str, unknown))}')
        vals = {}
        for name in names:
            if name not in d:
                raise ValueError(f'missing aircraft parameter: {name} ({_SPEC[name][0]})')
            v = d[name]
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ValueError(f'aircraft parameter {name} must be a number, got {v!r}')
            v = float(v)
            if not math.isfinite(v):
                raise ValueError(f'aircraft parameter {name} must be finite, got {v}')
            c = _SPEC[name][1]
            bad = ((c == 'pos' and not v > 0.0) or (c == 'nonneg' and v < 0.0)
                   or (c == 'neg' and not v < 0.0) or (c == 'unit' and not 0.0 < v <= 1.0))
            if bad:
                need = {'pos': '> 0', 'nonneg': '>= 0', 'neg': '< 0', 'unit': 'in (0, 1]'}[c]
                raise ValueError(f'aircraft parameter {name} must be {need}, got {v}')
            vals[name] = v
        if vals['mass_kg'] > vals['mass_max_kg']:
            raise ValueError(f'aircraft parameter mass_kg ({vals["mass_kg"]}) exceeds '
                             f'mass_max_kg ({vals["mass_max_kg"]})')
        if not vals['flap_app_deg'] < vals['flap_ldg_deg']:
            raise ValueError(f'aircraft parameter flap_app_deg ({vals["flap_app_deg"]}) must be '
                             f'below flap_ldg_deg ({vals["flap_ldg_deg"]})')
        if not vals['gear_main_x_m'] < vals['gear_nose_x_m']:
            raise ValueError(f'aircraft parameter gear_main_x_m ({vals["gear_main_x_m"]}) must be '
                             f'behind gear_nose_x_m ({vals["gear_nose_x_m"]})')
        if vals['Ixx_kgm2'] * vals['Izz_kgm2'] <= vals['Ixz_kgm2'] ** 2:
            raise ValueError('aircraft parameter Ixz_kgm2 too large: Ixx*Izz - Ixz^2 must be > 0')
        return cls(**vals)


def load_aircraft(path):
    """Read ``plant_sim_node.ros__parameters.aircraft`` from a YAML file and validate it."""
    doc = load_yaml_file(path)
    try:
        d = doc['plant_sim_node']['ros__parameters']['aircraft']
    except (KeyError, TypeError):
        raise ValueError(f'{path}: no plant_sim_node.ros__parameters.aircraft section') from None
    return AircraftParams.from_dict(d)
