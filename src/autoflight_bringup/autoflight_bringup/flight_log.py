"""The flight log of an ``autoflight fly`` run: the samples of a flight as timeseries rows.

:class:`FlightLog` takes each sample (serialized messages of the supervisor or a bag,
``fly_samples.fly_sample``; or a data-model sample of the headless loop), keeps the full-rate
columns the metrics need and the rows of ``timeseries.csv`` at the log rate, and ends the
flight at the plan's completion, at ``t_max`` or at a failure (:class:`FailureLimits`).
The samples come at the plant's rate (its ``rate_hz``: one lockstep stamp a step); the log
rate decimates them on that grid.
"""
import dataclasses
import math

from autoflight_common import frames
from autoflight_common.modes import GROUND_MODES, STOPPED, TAKEOFF_LANDING_MODES
from autoflight_common.lockstep import period_ns
from autoflight_common.units import MPS_TO_KT, RAD_TO_DEG

from . import config
from .fly_samples import OUTER_TOPICS, fly_sample

#: the columns of timeseries.csv, in order
FLY_COLUMNS = ['t_s', 'north_m', 'east_m', 'alt_m', 'ref_north_m', 'ref_east_m', 'ref_alt_m',
               'dev_lat_m', 'dev_vert_m', 'chi_deg', 'chi_ref_deg', 'gamma_deg', 'gamma_ref_deg',
               'phi_deg', 'phi_cmd_deg', 'nz', 'nz_cmd', 'airspeed_kt', 'groundspeed_kt',
               'throttle', 'segment', 'mode',
               # beyond the contract
               'segment_kind', 'dev_lat_dot_mps', 'dev_vert_dot_mps', 'chi_ref_dot_dps',
               'gamma_ref_dot_dps', 'f_y_cmd_g', 'df_z_cmd_g', 'theta_deg', 'psi_deg', 'beta_deg',
               'alpha_deg', 'p_dps', 'q_dps', 'r_dps', 'tas_kt', 'elevator_deg', 'aileron_deg',
               'rudder_deg', 'wind_n_mps', 'wind_e_mps', 'traj_active', 'cmd_source',
               'throttle_cmd', 'airspeed_cmd_kt',
               # the navigation (`--sensors nominal|degraded`; NaN with ideal sensors, where the
               # controllers fly on the truth): the deviations of the true position (dev_lat_m,
               # dev_vert_m are those the controllers saw, of the estimate), the estimate's
               # errors (estimate - truth), the wind estimate, the navigation's health
               'dev_lat_true_m', 'dev_vert_true_m', 'nav_north_err_m', 'nav_east_err_m',
               'nav_alt_err_m', 'nav_pos_err_m', 'nav_vel_err_mps', 'nav_att_err_deg',
               'wind_est_n_mps', 'wind_est_e_mps', 'wind_est_err_mps', 'airspeed_est_kt',
               'gnss_ok', 'dead_reckoning', 'airspeed_source',
               # takeoff and landing: the vertical speed, the ground channels and the strut
               # compressions of the landing gear (NaN from a plant without gear: > 0 weight on
               # that wheel), the module's phase (index in modes.TAKEOFF_LANDING_PHASES)
               'vs_mps', 'flaps', 'brake_left', 'brake_right', 'nose_wheel_deg', 'strut_nose_m',
               'strut_left_m', 'strut_right_m']

_NAN3 = (math.nan, math.nan, math.nan)
#: timeseries `cmd_source` of the command transformation's source (wire.CMD_SOURCES)
CMD_SOURCE_COLUMN = {'traj_ctrl': 'trajectory', 'autopilot': 'autopilot', 'mixed': 'mixed',
                     'hold': 'hold'}


def fly_row(stamp_ns, d, mode='waypoint_nav'):
    """One timeseries row from a data-model sample (:func:`fly_sample`, or the headless loop)."""
    s, air, td, act, w = d['state'], d['air'], d['traj'], d['act'], d['wind_ned']
    u = d.get('u')
    mc = d.get('mode')
    if mc is not None:
        mode = mc.mode
    active = d.get('traj_active')
    if active is None:
        ex = d.get('traj_extra')
        active = True if ex is None else bool(ex.get('active', True))
    sel = d.get('il_sel')
    if sel is not None:                  # what the command transformation says it transformed
        u_sel, source = sel[0], CMD_SOURCE_COLUMN.get(sel[1], 'unknown')
    else:                                # a publisher that does not say: the lateral law's
        lat = mc.laws[0] if mc is not None else 'trajectory'
        u_sel = u if (lat == 'trajectory' and u is not None and math.isfinite(u[1])) else d.get('u_ap')
        if u_sel is None:
            u_sel = u if u is not None else _NAN3
        source = 'trajectory' if u_sel is u else 'autopilot'
    phi_cmd, nz_cmd = d['il'] if d.get('il') is not None else (math.nan, math.nan)
    if td is None:
        from autoflight_common.state import TrajectoryData
        td = TrajectoryData.nan(stamp_ns * 1e-9)
    V, chi, gamma = frames.kinematic_angles(s.vel_ned)
    st = d.get('struts') or _NAN3
    nav = nav_columns(d, td, s, w) if d.get('nav') is not None else _NO_NAV(td)
    return {
        't_s': stamp_ns * 1e-9, 'north_m': s.pos_ned[0], 'east_m': s.pos_ned[1], 'alt_m': s.alt_m,
        'ref_north_m': td.ref_pos_ned[0], 'ref_east_m': td.ref_pos_ned[1],
        'ref_alt_m': -td.ref_pos_ned[2], 'dev_lat_m': td.dy, 'dev_vert_m': td.dz,
        'chi_deg': chi * RAD_TO_DEG, 'chi_ref_deg': td.chi_T * RAD_TO_DEG,
        'gamma_deg': gamma * RAD_TO_DEG, 'gamma_ref_deg': td.gamma_T * RAD_TO_DEG,
        'phi_deg': s.phi * RAD_TO_DEG, 'phi_cmd_deg': phi_cmd * RAD_TO_DEG,
        'nz': s.nz, 'nz_cmd': nz_cmd, 'airspeed_kt': air.cas_mps * MPS_TO_KT,
        'groundspeed_kt': math.hypot(s.vel_ned[0], s.vel_ned[1]) * MPS_TO_KT,
        'throttle': act.throttle_left, 'segment': td.segment, 'mode': mode,
        'segment_kind': td.segment_kind, 'complete': td.complete,
        'dev_lat_dot_mps': td.dy_dot, 'dev_vert_dot_mps': td.dz_dot,
        'chi_ref_dot_dps': td.chi_T_dot * RAD_TO_DEG, 'gamma_ref_dot_dps': td.gamma_T_dot * RAD_TO_DEG,
        'f_y_cmd_g': u_sel[1], 'df_z_cmd_g': u_sel[2], 'theta_deg': s.theta * RAD_TO_DEG,
        'psi_deg': s.psi * RAD_TO_DEG, 'beta_deg': air.beta_rad * RAD_TO_DEG,
        'alpha_deg': air.alpha_rad * RAD_TO_DEG, 'p_dps': s.omega_b[0] * RAD_TO_DEG,
        'q_dps': s.omega_b[1] * RAD_TO_DEG, 'r_dps': s.omega_b[2] * RAD_TO_DEG,
        'tas_kt': air.tas_mps * MPS_TO_KT, 'elevator_deg': act.elevator * RAD_TO_DEG,
        'aileron_deg': act.aileron * RAD_TO_DEG, 'rudder_deg': act.rudder * RAD_TO_DEG,
        'wind_n_mps': w[0], 'wind_e_mps': w[1], 'traj_active': int(bool(active)),
        'cmd_source': source,
        'vs_mps': -float(s.vel_ned[2]), 'flaps': act.flaps, 'brake_left': act.brake_left,
        'brake_right': act.brake_right, 'nose_wheel_deg': act.nose_wheel * RAD_TO_DEG,
        'strut_nose_m': st[0], 'strut_left_m': st[1], 'strut_right_m': st[2],
        'throttle_cmd': d['thr'][0] if d.get('thr') is not None else math.nan,
        'airspeed_cmd_kt': d['thr'][1] * MPS_TO_KT if d.get('thr') is not None else math.nan,
        **nav,
    }


_NAV_COLUMNS = FLY_COLUMNS[FLY_COLUMNS.index('nav_north_err_m'):FLY_COLUMNS.index('airspeed_source') + 1]


def _NO_NAV(td):
    """The navigation columns of a flight on the truth (ideal sensors): the deviations are
    the true ones, the rest is not estimated (NaN)."""
    return dict({c: math.nan for c in _NAV_COLUMNS}, dev_lat_true_m=td.dy, dev_vert_true_m=td.dz)


def nav_columns(d, td, s, wind_ned):
    """The navigation columns of a sample flown on the navigation solution ``d['nav']``: the
    true deviations are the controller's (of the estimate) plus the estimate's position error
    in the trajectory frame of the footpoint (eq. 1: d = T_TO (p - p_ref), so d_true = d_est +
    T_TO (p_true - p_est); the footpoint of the true position differs by the along-track part,
    a second-order effect on dy, dz)."""
    nv = d['nav']
    e, h = nv['state'], nv['health']
    err = [float(a) - float(b) for a, b in zip(e.pos_ned, s.pos_ned)]   # estimate - truth
    if math.isfinite(td.chi_T) and math.isfinite(td.gamma_T):
        _, ey, ez = frames.mat_vec(frames.T_TO(td.chi_T, td.gamma_T), [-c for c in err])
        dy_t, dz_t = td.dy + ey, td.dz + ez
    else:
        dy_t, dz_t = math.nan, math.nan
    dq = abs(sum(float(a) * float(b) for a, b in zip(e.quat, s.quat)))
    we = nv['wind_ned']
    return {
        'dev_lat_true_m': dy_t, 'dev_vert_true_m': dz_t,
        'nav_north_err_m': err[0], 'nav_east_err_m': err[1], 'nav_alt_err_m': -err[2],
        'nav_pos_err_m': math.sqrt(sum(c * c for c in err)),
        'nav_vel_err_mps': math.dist(e.vel_ned, s.vel_ned),
        'nav_att_err_deg': 2.0 * math.acos(min(1.0, dq)) * RAD_TO_DEG,
        'wind_est_n_mps': float(we[0]), 'wind_est_e_mps': float(we[1]),
        'wind_est_err_mps': math.hypot(float(we[0]) - float(wind_ned[0]),
                                       float(we[1]) - float(wind_ned[1])),
        'airspeed_est_kt': nv['air'].cas_mps * MPS_TO_KT,
        'gnss_ok': h.get('gnss_ok', math.nan), 'dead_reckoning': h.get('dead_reckoning', math.nan),
        'airspeed_source': h.get('airspeed_source', math.nan),
    }


#: real time: how long the flight log waits for the first mode command before it judges rows
REALTIME_MODE_WAIT_S = 2.0


def mode_wait_s(clock):
    """FlightLog's ``mode_wait_s`` of a run on ``clock`` (lockstep has the mode at stamp 0)."""
    return REALTIME_MODE_WAIT_S if clock == 'realtime' else 0.0


@dataclasses.dataclass(frozen=True)
class FailureLimits:
    """Where a flight counts as failed (and ends): a state that is not finite, or any of these
    limits crossed (the lateral one only while the trajectory is flown).  The ground: below
    ``ground_alt_m`` (the plan's ground elevation, origin.alt_m) + ``min_height_agl_m``, or
    below ``min_alt_m`` [m MSL] where that is given instead."""
    min_airspeed_kt: float = 45.0      # below: stall
    min_alt_m: float = None            # below: the ground (None: ground_alt_m + min_height_agl_m)
    max_abs_dev_lat_m: float = 2000.0  # beyond: lost the path
    ground_alt_m: float = 0.0          # the plan's ground elevation [m MSL]
    min_height_agl_m: float = 30.0     # lowest height above it

    @property
    def floor_alt_m(self):
        """The lowest altitude [m MSL] of a flight that is not on the ground."""
        return self.min_alt_m if self.min_alt_m is not None else \
            self.ground_alt_m + self.min_height_agl_m

    def failure(self, r):
        """What failed at timeseries row ``r`` (a message with its time), or None.  In the
        takeoff and landing phases the ground is the runway: no floor; on the ground (its
        ground phases) no stall either."""
        if not all(math.isfinite(r[c]) for c in ('north_m', 'east_m', 'alt_m', 'airspeed_kt')):
            return f't={r["t_s"]:.2f} s: the flown state is not finite'
        if r['mode'] in TAKEOFF_LANDING_MODES:
            if r['mode'] not in GROUND_MODES and r['airspeed_kt'] < self.min_airspeed_kt:
                return (f't={r["t_s"]:.2f} s: airspeed {r["airspeed_kt"]:.1f} kt below '
                        f'{self.min_airspeed_kt:g} kt (stall) in {r["mode"]}')
            return None
        if r['airspeed_kt'] < self.min_airspeed_kt:
            return (f't={r["t_s"]:.2f} s: airspeed {r["airspeed_kt"]:.1f} kt below '
                    f'{self.min_airspeed_kt:g} kt (stall)')
        floor = self.floor_alt_m
        if r['alt_m'] < floor:
            why = f'{self.min_alt_m:g} m MSL' if self.min_alt_m is not None else (
                f'{self.min_height_agl_m:g} m above the ground elevation {self.ground_alt_m:g} m')
            return f't={r["t_s"]:.2f} s: altitude {r["alt_m"]:.0f} m (ground: below {floor:.0f} m, {why})'
        if r['traj_active'] and abs(r['dev_lat_m']) > self.max_abs_dev_lat_m:
            return f't={r["t_s"]:.2f} s: lateral deviation {r["dev_lat_m"]:.0f} m'
        return None


class FlightLog:
    """Collects the samples of a flight: full-rate columns for the metrics, rows at the log rate.

    ``rate_hz``: the rate of the samples, the plant's ``rate_hz`` (None: its declared default,
    ``config.plant_rate_hz()``); a row is kept every ``rate_hz / log_rate_hz`` stamps of that
    grid (and at every mode change, and at the plan's completion). ``limits``: the
    :class:`FailureLimits` that end the flight."""

    FULL = ('t_s', 'dev_lat_m', 'dev_vert_m', 'segment', 'segment_kind', 'phi_deg', 'nz',
            'airspeed_kt', 'chi_ref_deg', 'traj_active', 'mode', 'dev_lat_true_m',
            'dev_vert_true_m', 'nav_pos_err_m', 'nav_alt_err_m', 'nav_vel_err_mps',
            'nav_att_err_deg', 'wind_est_err_mps', 'gnss_ok', 'dead_reckoning',
            # the takeoff and landing metrics (landing_metrics.py)
            'north_m', 'east_m', 'alt_m', 'vs_mps', 'theta_deg', 'psi_deg', 'groundspeed_kt',
            'strut_nose_m', 'strut_left_m', 'strut_right_m')

    def __init__(self, log_rate_hz=20.0, on_row=None, t_max=math.inf, outer_period_ns=0,
                 rate_hz=None, limits=FailureLimits(), mode_wait_s=0.0):
        self.on_row = on_row                   # called with every full-rate row (e.g. Monte Carlo)
        #: real time: the rows before the first mode command are not judged for up to this long
        #: (the mode comes with the newest outputs, a few stamps in: an aircraft on the runway
        #: is not a stall); lockstep has it from the first stamp (0)
        self.mode_wait_s = float(mode_wait_s)
        self._mode_seen = False
        self.outer_period_ns = int(outer_period_ns)   # the outer loops' grid (0: every stamp)
        self.full = {k: [] for k in self.FULL}
        self.rows = []
        self.t = 0.0
        self.complete = False
        self.failure = None
        self.limits = limits
        self.rate_hz = config.plant_rate_hz() if rate_hz is None else float(rate_hz)
        self.period_ns = period_ns(self.rate_hz)     # the samples' grid
        self.every = max(1, int(round(self.rate_hz / log_rate_hz)))
        self._last = None
        self.missing = {}                      # optional topic -> samples it was missing from
        self._mode = None
        self.t_max = t_max                     # the flight ends here (--max-sim-s), at the plan's
        self.ended = False                     # completion or at a failure: later samples (a
                                               # graph stops a few stamps late) are not the flight

    def on_sample(self, stamp_ns, m):
        """A complete sample of the supervisor's messages (graph, bag)."""
        if self.ended:
            return
        per = self.outer_period_ns
        d = fly_sample(m, self._last, OUTER_TOPICS if per and stamp_ns % per else ())
        self._last = d
        if d['missing']:
            for k in d['missing']:
                self.missing[k] = self.missing.get(k, 0) + 1
        self.on_data(stamp_ns, d)

    def on_data(self, stamp_ns, d):
        """A data-model sample (:func:`fly_sample`; the headless loop calls this directly)."""
        if self.ended:
            return
        r = fly_row(stamp_ns, d)
        if self.on_row is not None:
            self.on_row(r)
        for k in self.full:
            self.full[k].append(r[k])
        k = int(round(stamp_ns / self.period_ns))
        self.t = r['t_s']
        if r['complete'] or r['mode'] == STOPPED:    # the plan done, or stopped after a landing
            self.complete = True
        if k % self.every == 0 or self.complete or r['mode'] != self._mode:
            self.rows.append(r)                # (every mode change is in the timeseries)
        self._mode = r['mode']
        self._mode_seen = self._mode_seen or d.get('mode') is not None
        if self.failure is None and (self._mode_seen or r['t_s'] >= self.mode_wait_s):
            self.failure = self.limits.failure(r)
        self.ended = self.complete or self.failure is not None or self.t >= self.t_max - 1e-6
