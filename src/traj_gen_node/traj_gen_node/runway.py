"""The runway, its frame and the plan's ``takeoff:`` / ``landing:`` blocks (the plan format of
traj_gen_node.plan; flown by takeoff_landing_node, docs/takeoff_landing.md).

Runway frame (docs/takeoff_landing.md#runway-frame): origin at the threshold on the centre line
at the runway elevation; ``x`` along the runway heading from the threshold, ``y`` cross-track
positive to the right (looking along the heading), ``h`` height above the runway (up).  With
psi_R the true heading and (N_thr, E_thr) the threshold in the project's NED frame (origin at
the plan origin's lat/lon at mean sea level, ``down = -altitude MSL``)::

    x =  (N - N_thr) cos psi_R + (E - E_thr) sin psi_R
    y = -(N - N_thr) sin psi_R + (E - E_thr) cos psi_R
    h = -D - elevation

A threshold given as lat/lon is put into NED as the plan's waypoints are (traj_gen_node.plan:
``LocalFrame(origin lat, lon, 0).to_ned(lat, lon, 0)`` horizontally).

``parse_blocks(plan_mapping, origin)`` returns ``(TakeoffConfig | None, LandingConfig | None)``
or raises :class:`BlockError` (a ValueError) carrying *every* problem as one-line messages
``"<field>: <problem>"``.  Performance estimates (takeoff ground roll, landing distance, climb
gradient) are simple energy estimates with the DA42 numbers of the project's plant
(docs/plant.md); they are estimates, not AFM figures.
"""
import dataclasses
import math

from autoflight_common import isa
from autoflight_common.frames import wrap_pi
from autoflight_common.geodesy import LocalFrame
from autoflight_common.units import DEG_TO_RAD, FT_TO_M, FPM_TO_MPS, KT_TO_MPS

G = 9.80665

#: flap lever settings (ActuatorCommand.flaps: 0 UP .. 1 LDG; the DA42 has UP, APP, LDG)
FLAP_SETTINGS = {'UP': 0.0, 'APP': 0.5, 'LDG': 1.0}


class BlockError(ValueError):
    """Every problem of the takeoff/landing blocks at once: ``problems`` the one-line messages."""

    def __init__(self, problems):
        self.problems = list(problems)
        super().__init__('\n'.join(self.problems))

    def lines(self):
        return list(self.problems)


@dataclasses.dataclass(frozen=True)
class Runway:
    """A runway: threshold (north_m, east_m) in NED [m], elevation_m MSL, heading_deg true,
    length_m, width_m; lat_deg/lon_deg when it was given so (else None)."""
    north_m: float
    east_m: float
    elevation_m: float
    heading_deg: float
    length_m: float
    width_m: float
    lat_deg: float = None
    lon_deg: float = None

    @property
    def heading_rad(self):
        return wrap_pi(self.heading_deg * DEG_TO_RAD)

    def to_runway(self, north_m, east_m, down_m):
        """(x along from the threshold, y cross-track + right, h above the runway) [m]."""
        c, s = math.cos(self.heading_rad), math.sin(self.heading_rad)
        dn, de = north_m - self.north_m, east_m - self.east_m
        return dn * c + de * s, -dn * s + de * c, -down_m - self.elevation_m

    def to_ned(self, x, y, h):
        """(north, east, down) [m] of a runway-frame point."""
        c, s = math.cos(self.heading_rad), math.sin(self.heading_rad)
        return (self.north_m + x * c - y * s, self.east_m + x * s + y * c,
                -(h + self.elevation_m))

    def velocity_to_runway(self, vn, ve, vd):
        """(x_dot, y_dot, h_dot) [m/s] of a NED velocity."""
        c, s = math.cos(self.heading_rad), math.sin(self.heading_rad)
        return vn * c + ve * s, -vn * s + ve * c, -vd

    def to_geodetic(self, x, y, h, frame):
        """(lat_deg, lon_deg, alt_m MSL) of a runway-frame point; ``frame`` the plan's NED frame
        (a LocalFrame at the origin's lat/lon and altitude 0), the inverse of the plan's
        lat/lon convention (horizontal position at altitude 0, altitude = -down)."""
        n, e, d = self.to_ned(x, y, h)
        lat, lon = frame.horizontal_to_geodetic(n, e, 0.0)
        return lat, lon, -d

    def from_geodetic(self, lat_deg, lon_deg, alt_m, frame):
        """Runway-frame (x, y, h) of a geodetic point (the plan's lat/lon convention)."""
        n, e, _ = frame.to_ned(lat_deg, lon_deg, 0.0)
        return self.to_runway(float(n), float(e), -float(alt_m))

    @property
    def end_along_m(self):
        return self.length_m


# --------------------------------------------------------------------------- aircraft data

@dataclasses.dataclass(frozen=True)
class Aircraft:
    """The aircraft numbers of the performance estimates: the project's DA42 plant
    (docs/plant.md: MTOW 1785 kg, S 16.29 m^2, AR 11.06, CL_max 1.656 clean, eta 0.8 and
    3.29 kN static thrust per engine, i.e. P = 123 kW per engine); cd0, oswald, mu_roll,
    cl_ground, cl_max_ldg are estimates."""
    mass_kg: float = 1785.0
    wing_area_m2: float = 16.29
    aspect_ratio: float = 11.06
    power_w: float = 2 * 123.4e3           # two AE300 (3.29 kN * 30 m/s / 0.8 per engine)
    prop_eta: float = 0.80
    static_thrust_n: float = 2 * 3.29e3
    cd0: float = 0.035                     # estimate, gear down
    oswald: float = 0.8                    # estimate
    mu_roll: float = 0.04                  # rolling friction on a paved runway (estimate)
    cl_ground: float = 0.4                 # lift coefficient in the ground roll (estimate)
    cl_max: float = 1.656                  # clean (docs/plant.md)
    cl_max_ldg: float = 2.0                # flaps LDG (estimate: clean 1.656 + flaps)
    #: the blocks' speed defaults (a block's own value replaces them)
    rotation_airspeed_kt: float = 70.0     # DEFAULT_ROTATION_KT
    climb_airspeed_kt: float = 82.0        # DEFAULT_CLIMB_KT
    approach_airspeed_kt: float = 82.0     # DEFAULT_APPROACH_KT

    def thrust_n(self, tas, sigma):
        """Both engines' thrust at a TAS: eta P / V capped at the static thrust, scaled with
        the density ratio (conservative for the turbocharged AE300: estimate)."""
        return sigma * min(self.static_thrust_n, self.prop_eta * self.power_w / max(tas, 1.0))


def stall_cas_mps(ac, cl_max):
    """1-g stall CAS [m/s] at the mass: sqrt(2 W / (rho0 S CL_max))."""
    return math.sqrt(2.0 * ac.mass_kg * G / (isa.density(0.0) * ac.wing_area_m2 * cl_max))


#: V_R >= VR_STALL_FACTOR V_S1 (clean), V_app >= VAPP_STALL_FACTOR V_S0 (flaps LDG)
VR_STALL_FACTOR = 1.05
VAPP_STALL_FACTOR = 1.3


def density_ratio(elevation_m):
    return isa.density(elevation_m) / isa.density(0.0)


def takeoff_ground_roll_m(ac, vr_cas_mps, elevation_m):
    """Ground roll [m] to Vr by the energy estimate s = V_R^2 / (2 a), the mean acceleration a
    at V_R / sqrt 2 (TAS at the density altitude of the runway elevation, ISA, no wind, no
    slope): a = (T - D - mu (W - L)) / m."""
    sigma = density_ratio(elevation_m)
    v_r = vr_cas_mps / math.sqrt(sigma)
    v = v_r / math.sqrt(2.0)
    qS = 0.5 * isa.density(elevation_m) * v * v * ac.wing_area_m2
    cl = ac.cl_ground
    drag = qS * (ac.cd0 + cl * cl / (math.pi * ac.oswald * ac.aspect_ratio))
    W = ac.mass_kg * G
    a = (ac.thrust_n(v, sigma) - drag - ac.mu_roll * (W - qS * cl)) / ac.mass_kg
    if a <= 0.0:
        return math.inf
    return v_r * v_r / (2.0 * a)


def climb_gradient_rad(ac, vy_cas_mps, elevation_m):
    """Steady climb angle at Vy, both engines at takeoff power: sin gamma = (T - D) / W with the
    parabolic polar (estimate)."""
    sigma = density_ratio(elevation_m)
    v = vy_cas_mps / math.sqrt(sigma)
    qS = 0.5 * isa.density(elevation_m) * v * v * ac.wing_area_m2
    W = ac.mass_kg * G
    cl = W / qS
    drag = qS * (ac.cd0 + cl * cl / (math.pi * ac.oswald * ac.aspect_ratio))
    x = (ac.thrust_n(v, sigma) - drag) / W
    return math.asin(max(-1.0, min(1.0, x)))


# --------------------------------------------------------------------------- blocks

#: defaults of the blocks (docs/takeoff_landing.md#parameters has the sources)
DEFAULT_GLIDE_PATH_DEG = 3.0
GLIDE_PATH_RANGE_DEG = (2.0, 6.0)
DEFAULT_TCH_M = 50.0 * FT_TO_M                 # 15.24 m (50 ft)
DEFAULT_FLARE_HEIGHT_M = 6.0                   # wheel height of the flare entry (estimate)
DEFAULT_TOUCHDOWN_SINK_MPS = 60.0 * FPM_TO_MPS  # 0.30 m/s (60 ft/min)
DEFAULT_RETARD_HEIGHT_M = 5.0                  # throttle to idle below this wheel height
#: DA42 approach speed, flaps LDG, max mass: 82 KIAS (estimate: 1.3 V_S0 class figure, not
#: checked against the AFM text)
DEFAULT_APPROACH_KT = 82.0
DEFAULT_DECISION_HEIGHT_M = 60.0
DEFAULT_FAF_M = 6000.0
DEFAULT_ROTATION_KT = 70.0                     # DA42 AFM Vr ~ 70 KIAS (brief; verify in AFM 4A)
DEFAULT_CLIMB_KT = 82.0                        # Vy (estimate for the DA42, flaps UP)
DEFAULT_HANDOVER_M = 120.0
DEFAULT_BRAKE_DECEL_MPS2 = 2.5
DEFAULT_TAKEOFF_MARGIN = 1.5                   # runway >= margin * estimated ground roll
DEFAULT_CG_HEIGHT_M = 1.0                      # reference point above the runway on the wheels
DEFAULT_GAMMA_DOT_DPS = 3.0                    # peak gamma rate of the rotation / go-around blend
DEFAULT_CLIMB_FACTOR = 0.7                     # flown climb angle = factor * estimated (reserve)


@dataclasses.dataclass(frozen=True)
class TakeoffConfig:
    runway: Runway
    rotation_airspeed_kt: float = DEFAULT_ROTATION_KT
    climb_airspeed_kt: float = DEFAULT_CLIMB_KT
    handover_height_m: float = DEFAULT_HANDOVER_M
    flaps: float = FLAP_SETTINGS['UP']
    start_along_m: float = 0.0                  # where the roll starts, past the threshold
    climb_gamma_deg: float = None               # None: climb_factor * the estimate at Vy
    gamma_dot_dps: float = DEFAULT_GAMMA_DOT_DPS
    ground_roll_m: float = None                 # the estimate (computed)


@dataclasses.dataclass(frozen=True)
class LandingConfig:
    runway: Runway
    glide_path_deg: float = DEFAULT_GLIDE_PATH_DEG
    threshold_crossing_height_m: float = DEFAULT_TCH_M
    aim_point_m: float = None                   # default TCH / tan(glide path)
    flare_height_m: float = DEFAULT_FLARE_HEIGHT_M
    flare_tau_s: float = None                   # alternatively the time constant (then the height)
    touchdown_sink_mps: float = DEFAULT_TOUCHDOWN_SINK_MPS
    retard_height_m: float = DEFAULT_RETARD_HEIGHT_M
    approach_airspeed_kt: float = DEFAULT_APPROACH_KT
    decision_height_m: float = DEFAULT_DECISION_HEIGHT_M
    final_approach_fix_m: float = DEFAULT_FAF_M
    flaps: float = FLAP_SETTINGS['LDG']
    go_around_flaps: float = FLAP_SETTINGS['APP']
    brake_decel_mps2: float = DEFAULT_BRAKE_DECEL_MPS2
    climb_airspeed_kt: float = DEFAULT_CLIMB_KT
    handover_height_m: float = DEFAULT_HANDOVER_M
    landing_distance_m: float = None            # the estimate (computed)
    touchdown_m: float = None                   # touchdown point past the threshold (computed)

    @property
    def approach_tas_mps(self):
        return self.approach_airspeed_kt * KT_TO_MPS / math.sqrt(density_ratio(
            self.runway.elevation_m))


def flare_geometry(glide_path_deg, aim_point_m, flare_height_m, touchdown_sink_mps, v_mps):
    """(tau, x_flare, x_touchdown, lambda) of the exponential flare: wheel height z, dz/dt =
    -(z - z_c)/tau with z_c = -tau v_td, flown at the ground speed v: z(x) = (z_f - z_c)
    exp(-(x - x_f)/lambda) + z_c, lambda = v tau; slope-continuous at the flare entry when
    z_f = tau (v tan gp - v_td)."""
    tg = math.tan(glide_path_deg * DEG_TO_RAD)
    sink = v_mps * tg - touchdown_sink_mps
    tau = flare_height_m / sink
    lam = v_mps * tau
    x_f = aim_point_m - flare_height_m / tg
    zc = -touchdown_sink_mps * tau
    x_td = x_f + lam * math.log((flare_height_m - zc) / (-zc))
    return tau, x_f, x_td, lam


def landing_distance_m(cfg_like, v_mps):
    """Threshold to stop [m]: the air distance from the threshold to touchdown on the glide
    path and flare, then the ground roll at the braking deceleration from the touchdown speed
    (the approach TAS: estimate, no wind)."""
    return cfg_like['touchdown_m'] + v_mps * v_mps / (2.0 * cfg_like['brake_decel_mps2'])


class _Parser:
    def __init__(self, origin):
        self.origin = origin
        self.problems = []
        #: False: the aircraft-dependent (performance) problems are not reported
        self.check_aircraft = True

    def report(self, field, text):
        self.problems.append(f'{field}: {text}')

    def report_aircraft(self, field, text):
        if self.check_aircraft:
            self.report(field, text)

    def number(self, obj, key, prefix, lo=None, hi=None, default=None, required=False,
               unit='', lo_open=False):
        f = prefix + key
        if key not in obj or obj[key] is None:
            if required:
                self.report(f, 'missing')
            return default
        v = obj[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.report(f, f'must be a number, got {v!r}')
            return default
        v = float(v)
        if not math.isfinite(v):
            self.report(f, f'must be finite, got {v!r}')
            return default
        if (lo is not None and (v < lo or (lo_open and v == lo))) or (hi is not None and v > hi):
            rng = (f'{lo:g}-{hi:g}' if lo is not None and hi is not None else
                   f'> {lo:g}' if lo_open else f'>= {lo:g}' if lo is not None else f'<= {hi:g}')
            self.report(f, f'{v:g}{unit} is outside {rng}')
            return default
        return v

    def keys(self, obj, allowed, prefix):
        for k in obj:
            if k not in allowed:
                self.report(prefix + str(k), f'unknown key (known: {", ".join(allowed)})')

    def flaps(self, obj, prefix, default):
        f = prefix + 'flaps'
        v = obj.get('flaps')
        if v is None:
            return default
        if isinstance(v, str):
            if v.upper() in FLAP_SETTINGS:
                return FLAP_SETTINGS[v.upper()]
            self.report(f, f'{v!r} is not one of UP, APP, LDG or a lever position 0..1')
            return default
        return self.number(obj, 'flaps', prefix, 0.0, 1.0, default)

    def runway(self, obj, prefix):
        p = prefix + 'runway'
        if not isinstance(obj, dict):
            self.report(p, 'missing (a mapping: north_m/east_m or lat_deg/lon_deg, elevation_m, '
                           'heading_deg, length_m, width_m)' if obj is None else
                        f'must be a mapping, got {obj!r}')
            return None
        pre = p + '.'
        self.keys(obj, ('north_m', 'east_m', 'lat_deg', 'lon_deg', 'elevation_m', 'heading_deg',
                        'length_m', 'width_m'), pre)
        n0 = len(self.problems)
        lat = lon = None
        if 'lat_deg' in obj or 'lon_deg' in obj:
            if 'north_m' in obj or 'east_m' in obj:
                self.report(pre + 'lat_deg', 'give the threshold as north_m/east_m or as '
                                             'lat_deg/lon_deg, not both')
            lat = self.number(obj, 'lat_deg', pre, -90.0, 90.0, required=True, unit=' deg')
            lon = self.number(obj, 'lon_deg', pre, -180.0, 180.0, required=True, unit=' deg')
            n = e = None
            if lat is not None and lon is not None:
                if self.origin is None:
                    self.report(pre + 'lat_deg', 'lat_deg/lon_deg need a plan origin (add '
                                                 'origin: {lat_deg: .., lon_deg: ..})')
                else:
                    fr = LocalFrame(self.origin.lat_deg, self.origin.lon_deg, 0.0)
                    n, e, _ = (float(c) for c in fr.to_ned(lat, lon, 0.0))
        else:
            n = self.number(obj, 'north_m', pre, -1e6, 1e6, required=True, unit=' m')
            e = self.number(obj, 'east_m', pre, -1e6, 1e6, required=True, unit=' m')
        elev = self.number(obj, 'elevation_m', pre, -500.0, 5000.0, required=True, unit=' m')
        hdg = self.number(obj, 'heading_deg', pre, 0.0, 360.0, required=True, unit=' deg')
        length = self.number(obj, 'length_m', pre, 0.0, 10000.0, required=True, unit=' m',
                             lo_open=True)
        width = self.number(obj, 'width_m', pre, 0.0, 200.0, default=30.0, unit=' m',
                            lo_open=True)
        if len(self.problems) > n0 or None in (n, e, elev, hdg, length):
            return None
        return Runway(n, e, elev, hdg, length, width, lat, lon)

    def takeoff(self, obj, ac):
        pre = 'takeoff.'
        if not isinstance(obj, dict):
            self.report('takeoff', f'must be a mapping, got {obj!r}')
            return None
        self.keys(obj, ('runway', 'rotation_airspeed_kt', 'climb_airspeed_kt',
                        'handover_height_m', 'flaps', 'start_along_m', 'climb_gamma_deg',
                        'gamma_dot_dps'), pre)
        rwy = self.runway(obj.get('runway'), pre)
        vr = self.number(obj, 'rotation_airspeed_kt', pre, 40.0, 150.0,
                         ac.rotation_airspeed_kt, unit=' kt')
        vy = self.number(obj, 'climb_airspeed_kt', pre, 40.0, 180.0, ac.climb_airspeed_kt,
                         unit=' kt')
        ho = self.number(obj, 'handover_height_m', pre, 15.0, 3000.0, DEFAULT_HANDOVER_M,
                         unit=' m')
        flaps = self.flaps(obj, pre, FLAP_SETTINGS['UP'])
        start = self.number(obj, 'start_along_m', pre, 0.0, 10000.0, 0.0, unit=' m')
        cg = self.number(obj, 'climb_gamma_deg', pre, 0.5, 15.0, None, unit=' deg')
        gd = self.number(obj, 'gamma_dot_dps', pre, 0.1, 20.0, DEFAULT_GAMMA_DOT_DPS,
                         unit=' deg/s')
        if vy is not None and vr is not None and vy < vr:
            self.report(pre + 'climb_airspeed_kt', f'{vy:g} kt is below the rotation airspeed '
                                                   f'{vr:g} kt')
        vs1 = stall_cas_mps(ac, ac.cl_max) / KT_TO_MPS
        if vr is not None and vr < VR_STALL_FACTOR * vs1:
            self.report_aircraft(pre + 'rotation_airspeed_kt',
                                 f'{vr:g} kt is below {VR_STALL_FACTOR:g} x '
                                 f'the estimated stall speed {vs1:.1f} kt')
        if rwy is None:
            return None
        roll = takeoff_ground_roll_m(ac, vr * KT_TO_MPS, rwy.elevation_m)
        need = start + DEFAULT_TAKEOFF_MARGIN * roll
        if not need <= rwy.length_m:
            self.report_aircraft(pre + 'runway.length_m',
                                 f'{rwy.length_m:g} m is shorter than the computed takeoff ground '
                                 f'roll {roll:.0f} m x {DEFAULT_TAKEOFF_MARGIN:g}'
                                 + (f' from start_along_m {start:g} m' if start else '')
                                 + f' = {need:.0f} m')
        if cg is None:
            est = climb_gradient_rad(ac, vy * KT_TO_MPS, rwy.elevation_m) / DEG_TO_RAD
            cg = DEFAULT_CLIMB_FACTOR * est
            if cg < 0.5:
                self.report_aircraft(pre + 'climb_airspeed_kt',
                                     f'the estimated climb angle at {vy:g} kt '
                                     f'is {est:.2f} deg (< 0.5 deg / 0.7)')
        return TakeoffConfig(rwy, vr, vy, ho, flaps, start, cg, gd, roll)

    def landing(self, obj, ac):
        pre = 'landing.'
        if not isinstance(obj, dict):
            self.report('landing', f'must be a mapping, got {obj!r}')
            return None
        self.keys(obj, ('runway', 'glide_path_deg', 'threshold_crossing_height_m', 'aim_point_m',
                        'flare', 'approach_airspeed_kt', 'decision_height_m',
                        'final_approach_fix_m', 'flaps', 'go_around_flaps', 'brake_decel_mps2',
                        'climb_airspeed_kt', 'handover_height_m'), pre)
        rwy = self.runway(obj.get('runway'), pre)
        gp = self.number(obj, 'glide_path_deg', pre, *GLIDE_PATH_RANGE_DEG,
                         default=DEFAULT_GLIDE_PATH_DEG)
        tch = self.number(obj, 'threshold_crossing_height_m', pre, 5.0, 50.0, DEFAULT_TCH_M,
                          unit=' m')
        aim = self.number(obj, 'aim_point_m', pre, 0.0, 3000.0, None, unit=' m')
        fl = obj.get('flare') or {}
        fh, ftau, sink, retard = DEFAULT_FLARE_HEIGHT_M, None, DEFAULT_TOUCHDOWN_SINK_MPS, \
            DEFAULT_RETARD_HEIGHT_M
        if not isinstance(fl, dict):
            self.report(pre + 'flare', f'must be a mapping (height_m or tau_s, '
                                       f'touchdown_sink_mps, retard_height_m), got {fl!r}')
        else:
            fp = pre + 'flare.'
            self.keys(fl, ('height_m', 'tau_s', 'touchdown_sink_mps', 'retard_height_m'), fp)
            if 'height_m' in fl and 'tau_s' in fl:
                self.report(fp + 'tau_s', 'give height_m or tau_s, not both')
            fh = self.number(fl, 'height_m', fp, 1.0, 30.0, DEFAULT_FLARE_HEIGHT_M, unit=' m')
            ftau = self.number(fl, 'tau_s', fp, 0.5, 15.0, None, unit=' s')
            sink = self.number(fl, 'touchdown_sink_mps', fp, 0.0, 2.0, DEFAULT_TOUCHDOWN_SINK_MPS,
                               unit=' m/s', lo_open=True)
            retard = self.number(fl, 'retard_height_m', fp, 0.0, 30.0, DEFAULT_RETARD_HEIGHT_M,
                                 unit=' m')
        vapp = self.number(obj, 'approach_airspeed_kt', pre, 50.0, 150.0,
                           ac.approach_airspeed_kt, unit=' kt')
        dh = self.number(obj, 'decision_height_m', pre, 10.0, 500.0, DEFAULT_DECISION_HEIGHT_M,
                         unit=' m')
        faf = self.number(obj, 'final_approach_fix_m', pre, 1000.0, 30000.0, DEFAULT_FAF_M,
                          unit=' m')
        flaps = self.flaps(obj, pre, FLAP_SETTINGS['LDG'])
        ga = obj.get('go_around_flaps')
        ga_flaps = self.flaps({'flaps': ga}, pre + 'go_around_', FLAP_SETTINGS['APP'])
        decel = self.number(obj, 'brake_decel_mps2', pre, 0.5, 5.0, DEFAULT_BRAKE_DECEL_MPS2,
                            unit=' m/s^2')
        vy = self.number(obj, 'climb_airspeed_kt', pre, 40.0, 180.0, ac.climb_airspeed_kt,
                         unit=' kt')
        ho = self.number(obj, 'handover_height_m', pre, 15.0, 3000.0, DEFAULT_HANDOVER_M,
                         unit=' m')
        vs0 = stall_cas_mps(ac, ac.cl_max_ldg) / KT_TO_MPS
        if vapp is not None and vapp < VAPP_STALL_FACTOR * vs0:
            self.report_aircraft(pre + 'approach_airspeed_kt',
                                 f'{vapp:g} kt is below {VAPP_STALL_FACTOR:g}'
                                 f' x the estimated stall speed {vs0:.1f} kt (flaps LDG)')
        tg = math.tan(gp * DEG_TO_RAD)
        if aim is None:
            aim = tch / tg
        if dh is not None and fh is not None and dh <= fh:
            self.report(pre + 'decision_height_m', f'{dh:g} m is not above the flare height '
                                                   f'{fh:g} m')
        if retard is not None and fh is not None and retard > fh:
            self.report(pre + 'flare.retard_height_m', f'{retard:g} m is above the flare height '
                                                       f'{fh:g} m')
        if rwy is None:
            return None
        v = vapp * KT_TO_MPS / math.sqrt(density_ratio(rwy.elevation_m))
        if v * tg <= sink:
            self.report(pre + 'flare.touchdown_sink_mps', f'{sink:g} m/s is not below the glide '
                                                          f'path\'s sink rate {v * tg:.2f} m/s')
            return None
        if ftau is not None:
            fh = ftau * (v * tg - sink)
        if fh / tg > aim:
            self.report(pre + 'aim_point_m', f'{aim:.0f} m: the flare (height {fh:.1f} m) would '
                                             'begin before the threshold')
        _, _, x_td, _ = flare_geometry(gp, aim, fh, sink, v)
        dist = landing_distance_m({'touchdown_m': x_td, 'brake_decel_mps2': decel}, v)
        if not dist <= rwy.length_m:
            self.report_aircraft(pre + 'runway.length_m',
                                 f'{rwy.length_m:g} m is shorter than the '
                                 f'computed landing distance {dist:.0f} m')
        return LandingConfig(rwy, gp, tch, aim, fh, ftau, sink, retard, vapp, dh, faf, flaps,
                             ga_flaps, decel, vy, ho, dist, x_td)


def _origin(origin):
    """A LocalFrame-like origin (lat_deg, lon_deg) from a LocalFrame, a mapping or None."""
    if origin is None or hasattr(origin, 'lat_deg'):
        return origin
    if isinstance(origin, dict) and 'lat_deg' in origin and 'lon_deg' in origin:
        return LocalFrame(float(origin['lat_deg']), float(origin['lon_deg']),
                          float(origin.get('alt_m', 0.0) or 0.0))
    raise BlockError([f'origin: must be a mapping with lat_deg, lon_deg, got {origin!r}'])


def parse_blocks(plan_mapping, origin=None, aircraft=None):
    """(TakeoffConfig or None, LandingConfig or None) of a plan mapping's ``takeoff:`` and
    ``landing:`` blocks; ``origin`` the plan origin (LocalFrame, a mapping {lat_deg, lon_deg}
    or None; default the plan's own ``origin:``); ``aircraft`` the :class:`Aircraft` of the
    performance checks and the speed defaults (None: the DA42's), ``False``: the geometry only
    (the aircraft-dependent checks skipped, the DA42's speed defaults: traj_gen_node, which
    does not know the aircraft; takeoff_landing_node and ``autoflight fly`` check with it).
    Raises BlockError with every problem."""
    if not isinstance(plan_mapping, dict):
        raise BlockError([f'plan: must be a mapping, got {type(plan_mapping).__name__}'])
    if origin is None:
        origin = plan_mapping.get('origin')
    p = _Parser(_origin(origin))
    if aircraft is False:
        p.check_aircraft = False
    ac = aircraft or Aircraft()
    to = p.takeoff(plan_mapping['takeoff'], ac) if plan_mapping.get('takeoff') is not None \
        else None
    ld = p.landing(plan_mapping['landing'], ac) if plan_mapping.get('landing') is not None \
        else None
    if p.problems:
        raise BlockError(p.problems)
    return to, ld


def approach_route_points(landing, cg_height_m=DEFAULT_CG_HEIGHT_M, final_m=1000.0):
    """[(north, east, altitude MSL)] the route appends to a plan with a landing (plan.py,
    docs/flight_plans.md#takeoff-and-landing): the final-approach fix, and a point on the glide
    path ``final_m`` before the threshold (at most half the FAF's distance), both of the
    reference point (``cg_height_m`` above the wheels) on the straight glide path through the
    aim point (takeoff_landing_node.profile.LandingProfile's, before its flare), so the route's
    own continuous-curvature turn joins the final and flies it down the glide path until the
    module captures the approach."""
    r = landing.runway
    tg = math.tan(landing.glide_path_deg * DEG_TO_RAD)
    out = []
    for x in (-landing.final_approach_fix_m, -min(float(final_m), 0.5 * landing.final_approach_fix_m)):
        h = cg_height_m + (landing.aim_point_m - x) * tg
        n, e, d = r.to_ned(x, 0.0, h)
        out.append((n, e, -d))
    return out
