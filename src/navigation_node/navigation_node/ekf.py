"""The navigation's error-state extended Kalman filter, ROS-free (numpy; plain floats in the
quaternion and frame arithmetic).  Equations, tuning and failure handling: docs/navigation.md.

Nominal state: position p (NED, m), velocity v (NED, m/s), attitude q (body FRD in NED,
Hamilton w x y z), gyro bias b_g (rad/s), accelerometer bias b_a (m/s^2), horizontal wind
w = (w_N, w_E) (m/s; wind down taken 0), the barometric altitude offset b_h (m:
h_baro = h + b_h, the pressure altitude's difference from the altitude MSL) and the
magnetometer's hard-iron offset b_m (body axes, micro-tesla).
Error state (21): dp, dv, dtheta (attitude error in NED axes: R = (I + [dtheta]x) R_hat),
db_g, db_a, dw (2), db_h, db_m (3).

Prediction from the IMU at the plant rate (strapdown on a flat, non-rotating earth,
g = 9.80665 m/s^2 down as plant_sim_node.dynamics); updates: GNSS position and velocity
against the state of their time of validity (a ring buffer of the past nominal states; the
error state carried back by the first-order transition), barometric altitude (ISA), true
airspeed |v - w|, a sideslip pseudo-measurement (body-y air-relative velocity 0), the
3-axis magnetometer with the known earth field and, in a GNSS outage, a horizontal velocity
pseudo-measurement from the true airspeed along the body axes plus the frozen wind.
"""
import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from autoflight_common import isa

G = 9.80665                 # gravity [m/s^2] (plant_sim_node.dynamics.G)
N_ERR = 21
IP, IV, IA, IBG, IBA, IW, IBH, IBM = 0, 3, 6, 9, 12, 15, 17, 18
KINDS = ('gnss_pos', 'gnss_vel', 'baro', 'tas', 'beta', 'mag', 'dr_vel')


@dataclass
class EkfConfig:
    """Tuning of the filter (the node's parameters ``ekf.*``; docs/navigation.md#tuning)."""
    gyro_noise: float = 3.0e-4          # gyro white noise density [rad/s/sqrt(Hz)]
    accel_noise: float = 5.0e-3         # accelerometer white noise density [m/s^2/sqrt(Hz)]
    gyro_bias_rw: float = 3.0e-5        # gyro bias random walk [rad/s/sqrt(s)]
    accel_bias_rw: float = 1.0e-3       # accelerometer bias random walk [m/s^2/sqrt(s)]
    wind_rw: float = 0.01               # horizontal wind random walk [m/s/sqrt(s)]
    baro_bias_rw: float = 0.05          # baro altitude offset random walk [m/sqrt(s)]
    mag_bias_rw: float = 1.0e-3         # hard-iron offset random walk [uT/sqrt(s)]
    init_pos_std: float = 5.0           # initial standard deviations [m, m/s, rad, ...]
    init_vel_std: float = 1.0
    init_att_std: float = 0.05          # roll/pitch (leveling) [rad]
    init_yaw_std: float = 0.1           # heading from the magnetometer (hard iron ~3 deg)
    init_gyro_bias_std: float = 0.01
    init_accel_bias_std: float = 0.2
    init_wind_std: float = 7.0          # per axis [m/s] (the wind starts at zero)
    init_baro_bias_std: float = 20.0
    init_mag_bias_std: float = 1.0      # hard-iron offset per axis [uT]
    tas_std: float = 1.0                # TAS measurement [m/s] (pitot noise, alpha/beta effects)
    beta_std_rad: float = 0.03          # the sideslip pseudo-measurement's beta = 0 +- this
    baro_std: float = 1.0               # barometric altitude [m] (floor on the message's variance)
    mag_std: float = 0.5e-6             # magnetometer [T] (floor: field model, soft iron)
    dr_vel_std: float = 3.5             # dead-reckoning velocity pseudo-measurement [m/s]
    gnss_pos_std_min: float = 0.5       # floors on the GNSS messages' variances [m, m/s]
    gnss_vel_std_min: float = 0.05
    gate_probability: float = 0.9999    # chi-square gate: reject NIS above this quantile
    gnss_latency_s: float = 0.15        # the receiver's latency L [s]
    buffer_s: float = 1.0               # length of the past-state ring buffer [s]
    cov_every: int = 2                  # covariance propagation every this many IMU samples


def _chi2_gates(prob):
    from scipy.stats import chi2        # (here: 0.6 s of import a runner, which reads the schema only, needs not)
    return {m: float(chi2.ppf(prob, m)) for m in (1, 2, 3)}


def quat_mult(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


def quat_exp(rx, ry, rz):
    """The unit quaternion of the rotation vector (rx, ry, rz) [rad]."""
    a = math.sqrt(rx * rx + ry * ry + rz * rz)
    if a < 1e-9:
        return (1.0, 0.5 * rx, 0.5 * ry, 0.5 * rz)
    s = math.sin(0.5 * a) / a
    return (math.cos(0.5 * a), rx * s, ry * s, rz * s)


def quat_normalized(q):
    w, x, y, z = q
    n = 1.0 / math.sqrt(w * w + x * x + y * y + z * z)
    return (w * n, x * n, y * n, z * n)


def dcm_nb(q):
    """Body -> NED rotation matrix R (numpy 3x3) of q (w, x, y, z)."""
    w, x, y, z = q
    return np.array((
        (w * w + x * x - y * y - z * z, 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)),
        (2.0 * (x * y + w * z), w * w - x * x + y * y - z * z, 2.0 * (y * z - w * x)),
        (2.0 * (x * z - w * y), 2.0 * (y * z + w * x), w * w - x * x - y * y + z * z)))


def quat_from_euler(psi, theta, phi):
    cps, sps = math.cos(0.5 * psi), math.sin(0.5 * psi)
    cth, sth = math.cos(0.5 * theta), math.sin(0.5 * theta)
    cph, sph = math.cos(0.5 * phi), math.sin(0.5 * phi)
    return (cph * cth * cps + sph * sth * sps, sph * cth * cps - cph * sth * sps,
            cph * sth * cps + sph * cth * sps, cph * cth * sps - sph * sth * cps)


def euler_from_quat(q):
    """(psi, theta, phi) [rad]."""
    w, x, y, z = q
    phi = math.atan2(2.0 * (y * z + w * x), w * w - x * x - y * y + z * z)
    theta = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - x * z))))
    psi = math.atan2(2.0 * (x * y + w * z), w * w + x * x - y * y - z * z)
    return psi, theta, phi


def skew(v):
    return np.array(((0.0, -v[2], v[1]), (v[2], 0.0, -v[0]), (-v[1], v[0], 0.0)))


def level_attitude(f_b):
    """(theta, phi) [rad] from a specific force of unaccelerated flight (f = R^T (0, 0, -g))."""
    fx, fy, fz = f_b
    return math.atan2(fx, math.hypot(fy, fz)), math.atan2(-fy, -fz)


def mag_heading(m_b, theta, phi, field_ned):
    """Heading psi [rad] from a body magnetic field, the attitude's theta, phi and the earth
    field: R0 = R(0, theta, phi) levels m_b; R0 m_b = Rz(-psi) m_n."""
    R0 = dcm_nb(quat_from_euler(0.0, theta, phi))
    mh = R0 @ np.asarray(m_b, float)
    return _wrap(math.atan2(field_ned[1], field_ned[0]) - math.atan2(mh[1], mh[0]))


def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def baro_altitude(ps_pa):
    """ISA pressure altitude [m] of a static pressure (troposphere and lower stratosphere;
    the inverse of autoflight_common.isa.atmosphere)."""
    if ps_pa >= isa.P_TROPO:
        return (isa.T0 / isa.LAPSE) * ((ps_pa / isa.P0) ** (-isa.LAPSE * isa.R_AIR / isa.G0) - 1.0)
    return isa.H_TROPO - isa.R_AIR * isa.T_TROPO / isa.G0 * math.log(ps_pa / isa.P_TROPO)


def tas_from_pitot(qc_pa, ps_pa, oat_k):
    """(TAS, CAS) [m/s] from the impact pressure qc, the static pressure and the static air
    temperature (subsonic St. Venant: M = sqrt(5 ((qc/ps + 1)^(2/7) - 1)), TAS = M a(OAT);
    CAS = a0 sqrt(5 ((qc/p0 + 1)^(2/7) - 1)))."""
    qc = max(qc_pa, 0.0)
    return (isa.mach_from_impact_pressure(qc, ps_pa) * math.sqrt(isa.KAPPA * isa.R_AIR * oat_k),
            isa.cas_from_impact_pressure(qc))


class ErrorStateEKF:
    """The filter.  ``initialise(...)`` once, then ``predict(t, gyro, accel)`` every IMU sample
    and the ``update_*`` methods as measurements come (each returns True when accepted)."""

    def __init__(self, cfg=None):
        self.cfg = cfg or EkfConfig()
        self.gates = _chi2_gates(self.cfg.gate_probability)
        self.initialised = False
        self.t = None
        self.p = np.zeros(3)
        self.v = np.zeros(3)
        self.q = (1.0, 0.0, 0.0, 0.0)
        self.bg = np.zeros(3)
        self.ba = np.zeros(3)
        self.w = np.zeros(2)
        self.bh = 0.0
        self.bm = np.zeros(3)
        self.P = np.eye(N_ERR)
        self.R = np.eye(3)
        self._last_imu = None
        self._f_n = np.array((0.0, 0.0, -G))   # last specific force in NED (for the Jacobians)
        self.freeze_wind = False
        self.nis = {k: math.nan for k in KINDS}
        self.accepted = {k: 0 for k in KINDS}
        self.rejected = {k: 0 for k in KINDS}
        self.consecutive_rejects = {k: 0 for k in KINDS}
        self.reject_times = deque()
        n = max(4, int(math.ceil(self.cfg.buffer_s * 200.0)))
        self._buf = deque(maxlen=n)     # (t, p, v) of the past states
        self._F = np.eye(N_ERR)
        self._F_dt = None
        #: the covariance is propagated every cov_every IMU samples (nominal state: every one)
        self.cov_every = int(self.cfg.cov_every)
        self._acc_dt, self._acc_n, self._acc_fdt = 0.0, 0, np.zeros(3)
        self._Qd = np.zeros(N_ERR)
        self._I = np.eye(N_ERR)

    # ---------------------------------------------------------------- initialisation
    def initialise(self, t, p, v, q, wind=(0.0, 0.0), baro_bias=0.0, heading_error_rad=0.0,
                   gyro_bias=(0.0, 0.0, 0.0), accel_bias=(0.0, 0.0, 0.0)):
        """Start at time t with the given nominal state; ``heading_error_rad`` turns the
        attitude about the NED down axis by that angle (tests: a wrong initial heading)."""
        c = self.cfg
        self.t = float(t)
        self.p = np.array(p, float)
        self.v = np.array(v, float)
        q = tuple(float(x) for x in q)
        if heading_error_rad:
            q = quat_mult(quat_exp(0.0, 0.0, heading_error_rad), q)
        self.q = quat_normalized(q)
        self.R = dcm_nb(self.q)
        self.bg = np.array(gyro_bias, float)
        self.ba = np.array(accel_bias, float)
        self.w = np.array(wind, float)[:2].copy()
        self.bh = float(baro_bias)
        self.bm = np.zeros(3)
        d = np.concatenate(([c.init_pos_std] * 3, [c.init_vel_std] * 3,
                            [c.init_att_std, c.init_att_std, c.init_yaw_std],
                            [c.init_gyro_bias_std] * 3, [c.init_accel_bias_std] * 3,
                            [c.init_wind_std] * 2, [c.init_baro_bias_std],
                            [c.init_mag_bias_std] * 3))
        self.P = np.diag(d * d)
        self._acc_dt, self._acc_n, self._acc_fdt = 0.0, 0, np.zeros(3)
        self._Qd = np.concatenate((
            [0.0] * 3, [c.accel_noise ** 2] * 3, [c.gyro_noise ** 2] * 3,
            [c.gyro_bias_rw ** 2] * 3, [c.accel_bias_rw ** 2] * 3, [c.wind_rw ** 2] * 2,
            [c.baro_bias_rw ** 2], [c.mag_bias_rw ** 2] * 3))    # continuous spectral densities (x dt in predict)
        self._buf.clear()
        self._buf.append((self.t, self.p.copy(), self.v.copy()))
        self.initialised = True

    # ---------------------------------------------------------------- prediction
    def predict(self, t, gyro, accel):
        """Strapdown from the previous IMU sample to time t (the trapezoid of the two samples'
        rates and specific forces), and P <- F P F^T + G Q G^T dt."""
        g3 = (float(gyro[0]), float(gyro[1]), float(gyro[2]))
        a3 = (float(accel[0]), float(accel[1]), float(accel[2]))
        last = self._last_imu
        self._last_imu = (g3, a3)
        if not self.initialised:
            return
        dt = t - self.t
        self.t = t
        if last is None or not (0.0 < dt < 0.5):
            self._buf.append((t, self.p.copy(), self.v.copy()))
            return
        bg, ba = self.bg, self.ba
        wx = 0.5 * (g3[0] + last[0][0]) - bg[0]
        wy = 0.5 * (g3[1] + last[0][1]) - bg[1]
        wz = 0.5 * (g3[2] + last[0][2]) - bg[2]
        fbx = 0.5 * (a3[0] + last[1][0]) - ba[0]
        fby = 0.5 * (a3[1] + last[1][1]) - ba[1]
        fbz = 0.5 * (a3[2] + last[1][2]) - ba[2]
        R0 = self.R
        # attitude: q <- q (x) exp(omega dt) (body rates: right multiplication)
        self.q = quat_normalized(quat_mult(self.q, quat_exp(wx * dt, wy * dt, wz * dt)))
        self.R = R = dcm_nb(self.q)
        Rm = 0.5 * (R0 + R)
        f_n = Rm @ (fbx, fby, fbz)
        self._f_n = f_n
        a_n = f_n + (0.0, 0.0, G)
        self.p += self.v * dt + (0.5 * dt * dt) * a_n
        self.v += a_n * dt
        # the covariance every cov_every samples (and before each update), over their time
        self._acc_dt += dt
        self._acc_fdt += f_n * dt
        self._acc_n += 1
        if self._acc_n >= self.cov_every:
            self._propagate_cov()
        self._buf.append((t, self.p.copy(), self.v.copy()))

    def _propagate_cov(self):
        """P <- F P F^T + Q over the samples since the last propagation (dt their time, f_n
        their mean specific force in NED, R the present attitude): F = I + A dt with
        dp' = dv, dv' = -[f_n]x dtheta - R db_a, dtheta' = -R db_g; Q = diag(Qc) dt."""
        dt = self._acc_dt
        if self._acc_n == 0 or dt <= 0.0:
            return
        f_n = self._acc_fdt      # (the mean specific force x dt)
        self._acc_dt, self._acc_n = 0.0, 0
        self._acc_fdt = np.zeros(3)
        F = self._F
        if dt != self._F_dt:
            self._F_dt = dt
            F[0, 3] = F[1, 4] = F[2, 5] = dt
        fx, fy, fz = f_n
        F[3, 7], F[3, 8], F[4, 6], F[4, 8], F[5, 6], F[5, 7] = fz, -fy, -fz, fx, fy, -fx
        Rdt = self.R * -dt
        F[3:6, 12:15] = Rdt
        F[6:9, 9:12] = Rdt
        P = F @ self.P @ F.T
        qd = self._Qd * dt
        if self.freeze_wind:
            qd[IW:IW + 2] = 0.0
        P.flat[::N_ERR + 1] += qd
        self.P = P

    # ---------------------------------------------------------------- updates
    def _update(self, kind, y, H, r_diag, gate=True, apply=True):
        """The correction by innovation y (m), Jacobian H (m x 18) and measurement variances
        r_diag (m): chi-square gate on NIS = y^T S^-1 y, K = P H^T S^-1, error injection.
        ``apply=False``: the gate's verdict only (the NIS kept, nothing changed)."""
        if self._acc_n:
            self._propagate_cov()
        P = self.P
        PHt = P @ H.T
        S = H @ PHt
        if len(y) == 1:
            Si = np.array(((1.0 / (S[0, 0] + r_diag[0]),),))
        else:
            S.flat[::len(y) + 1] += r_diag
            Si = np.linalg.inv(S)
        nis = float(y @ Si @ y)
        if not apply:
            return nis <= self.gates[len(y)]
        self.nis[kind] = nis
        if gate and not nis <= self.gates[len(y)]:
            self.rejected[kind] += 1
            self.consecutive_rejects[kind] += 1
            self.reject_times.append(self.t)
            return False
        self.accepted[kind] += 1
        self.consecutive_rejects[kind] = 0
        K = PHt @ Si
        if self.freeze_wind:
            K[IW:IW + 2] = 0.0
        dx = K @ y
        # Joseph form (I - K H) P (I - K H)^T + K R K^T: stays positive definite after the
        # large corrections (the first fix after an outage), where P - K H P did not
        A = self._I - K @ H
        P = A @ P @ A.T + (K * r_diag) @ K.T
        self.P = 0.5 * (P + P.T)
        self._inject(dx)
        return True

    def inflate_heading(self, std_rad):
        """Forget the heading (a re-alignment): its variance std_rad^2, its correlations 0."""
        P = self.P
        P[IA + 2, :] = 0.0
        P[:, IA + 2] = 0.0
        P[IA + 2, IA + 2] = std_rad * std_rad

    def _inject(self, dx):
        self.p += dx[IP:IP + 3]
        self.v += dx[IV:IV + 3]
        self.q = quat_normalized(quat_mult(quat_exp(dx[IA], dx[IA + 1], dx[IA + 2]), self.q))
        self.R = dcm_nb(self.q)
        self.bg += dx[IBG:IBG + 3]
        self.ba += dx[IBA:IBA + 3]
        self.w += dx[IW:IW + 2]
        self.bh += dx[IBH]
        self.bm += dx[IBM:IBM + 3]

    def _delayed(self, t_meas):
        """(p, v) of the nominal state at t_meas (linear between the buffered states), and the
        age tau = t - t_meas."""
        buf = self._buf
        tau = self.t - t_meas
        if tau <= 0.0 or len(buf) < 2:
            return self.p, self.v, 0.0
        t1, p1, v1 = buf[-1]
        for i in range(len(buf) - 2, -1, -1):
            t0, p0, v0 = buf[i]
            if t0 <= t_meas:
                s = (t_meas - t0) / (t1 - t0) if t1 > t0 else 0.0
                return p0 + s * (p1 - p0), v0 + s * (v1 - v0), tau
            t1, p1, v1 = t0, p0, v0
        return buf[0][1], buf[0][2], self.t - buf[0][0]

    def update_gnss(self, t_meas, pos_ned=None, pos_var=None, vel_ned=None, vel_var=None):
        """GNSS position and/or velocity valid at t_meas (the delayed state; the error state
        carried back: dp(t-tau) = dp - tau dv, dv(t-tau) = dv + tau [f_n]x dtheta + tau R db_a).
        Returns (pos accepted or None, vel accepted or None)."""
        c = self.cfg
        p_d, v_d, tau = self._delayed(t_meas)
        out = [None, None]
        if pos_ned is not None:
            H = np.zeros((3, N_ERR))
            H[:, IP:IP + 3] = np.eye(3)
            H[:, IV:IV + 3] = -tau * np.eye(3)
            r = np.maximum(np.asarray(pos_var, float), c.gnss_pos_std_min ** 2)
            out[0] = self._update('gnss_pos', np.asarray(pos_ned, float) - p_d, H, r)
        if vel_ned is not None:
            H = np.zeros((3, N_ERR))
            H[:, IV:IV + 3] = np.eye(3)
            H[:, IA:IA + 3] = tau * skew(self._f_n)
            H[:, IBA:IBA + 3] = tau * self.R
            r = np.maximum(np.asarray(vel_var, float), c.gnss_vel_std_min ** 2)
            out[1] = self._update('gnss_vel', np.asarray(vel_ned, float) - v_d, H, r)
        return tuple(out)

    def update_baro(self, alt_baro_m, var_m2=0.0):
        """h_baro = -p_D + b_h; H = [0 0 -1 | ... | 1]."""
        H = np.zeros((1, N_ERR))
        H[0, IP + 2] = -1.0
        H[0, IBH] = 1.0
        y = np.array((alt_baro_m - (-self.p[2] + self.bh),))
        return self._update('baro', y, H, np.array((max(var_m2, self.cfg.baro_std ** 2),)))

    def air_velocity(self):
        """The air-relative velocity v - w in NED (wind down 0)."""
        return self.v - (self.w[0], self.w[1], 0.0)

    def update_tas(self, tas_mps, var=None, apply=True):
        """TAS = |v - w|; H = [0 | va^T/|va| | 0 ... | -va_h^T/|va| | 0]."""
        va = self.air_velocity()
        V = float(np.sqrt(va @ va))
        if V < 1.0:
            return False
        u = va / V
        H = np.zeros((1, N_ERR))
        H[0, IV:IV + 3] = u
        H[0, IW:IW + 2] = -u[:2]
        r = self.cfg.tas_std ** 2 if var is None else max(var, self.cfg.tas_std ** 2)
        return self._update('tas', np.array((tas_mps - V,)), H, np.array((r,)), apply=apply)

    def update_sideslip(self, tas_mps=None):
        """Pseudo-measurement v_a,y(body) = 0 (beta = 0): h = e2^T R^T (v - w);
        dh/ddtheta = e2^T R^T [va]x, dh/dv = e2^T R^T, dh/dw = -(e2^T R^T)_{N,E}."""
        va = self.air_velocity()
        r2 = self.R[:, 1]                   # e2^T R^T = (R e2)^T
        V = tas_mps if tas_mps is not None else float(np.sqrt(va @ va))
        if V < 5.0:
            return False
        H = np.zeros((1, N_ERR))
        H[0, IV:IV + 3] = r2
        H[0, IA:IA + 3] = r2 @ skew(va)
        H[0, IW:IW + 2] = -r2[:2]
        var = (V * self.cfg.beta_std_rad) ** 2
        return self._update('beta', np.array((-float(r2 @ va),)), H, np.array((var,)))

    def update_mag(self, m_b, field_ned, var=None):
        """In micro-tesla (the conditioning of S): m_b = R^T m_n + b_m;
        dh/ddtheta = R^T [m_n]x, dh/db_m = I."""
        mn = np.asarray(field_ned, float) * 1e6
        RT = self.R.T
        H = np.zeros((3, N_ERR))
        H[:, IA:IA + 3] = RT @ skew(mn)
        H[:, IBM:IBM + 3] = np.eye(3)
        floor = self.cfg.mag_std ** 2
        r = np.maximum(np.broadcast_to(np.asarray(var if var is not None else 0.0, float),
                                       (3,)), floor) * 1e12
        y = np.asarray(m_b, float) * 1e6 - RT @ mn - self.bm
        return self._update('mag', y, H, r)

    def mag_heading_innovation(self, m_b, field_ned, var=None):
        """(wrapped heading innovation [rad], its variance) of the levelled, hard-iron
        corrected field against the estimate (update_mag_heading's, without the update)."""
        psi, theta, phi = euler_from_quat(self.q)
        psi_m = mag_heading(np.asarray(m_b, float) - self.bm * 1e-6, theta, phi, field_ned)
        bh = math.hypot(field_ned[0], field_ned[1])
        c = self.cfg
        v = var if var is not None else 0.0
        r = (max(c.mag_std ** 2, float(v)) + (c.init_mag_bias_std * 1e-6) ** 2) / (bh * bh)
        return _wrap(psi_m - psi), r + self.P[IA + 2, IA + 2]

    def update_mag_heading(self, m_b, field_ned, var=None):
        """The coarse alignment (a large heading uncertainty, where the 3-axis update is far
        from linear): the heading of the levelled, hard-iron corrected field against the
        estimate's, the innovation wrapped (linear in the heading error of any size).
        psi(R) under dtheta: dpsi = (cos psi tan theta, sin psi tan theta, 1) . dtheta;
        its variance (mag_std^2 + var + init_mag_bias_std^2) / B_h^2."""
        psi, theta, phi = euler_from_quat(self.q)
        mb = np.asarray(m_b, float) - self.bm * 1e-6
        psi_m = mag_heading(mb, theta, phi, field_ned)
        bh = math.hypot(field_ned[0], field_ned[1])
        c = self.cfg
        v = var if var is not None else 0.0
        r = (max(c.mag_std ** 2, float(v)) + (c.init_mag_bias_std * 1e-6) ** 2) / (bh * bh)
        H = np.zeros((1, N_ERR))
        tt = math.tan(theta)
        H[0, IA:IA + 3] = (math.cos(psi) * tt, math.sin(psi) * tt, 1.0)
        return self._update('mag', np.array((_wrap(psi_m - psi),)), H, np.array((r,)),
                            gate=False)

    def update_dead_reckoning(self, tas_mps, alpha_rad, beta_rad=0.0):
        """GNSS outage: horizontal velocity pseudo-measurement v_NE = (R va_b)_NE + w_frozen,
        va_b = TAS (cos a cos b, sin b, sin a cos b); as h = v_NE - (R va_b)_NE = w:
        H: dv -> I, dtheta -> +[R va_b]x rows (wind frozen: not corrected)."""
        ca, sa, cb, sb = math.cos(alpha_rad), math.sin(alpha_rad), math.cos(beta_rad), math.sin(beta_rad)
        van = self.R @ np.array((tas_mps * ca * cb, tas_mps * sb, tas_mps * sa * cb))
        z = van[:2] + self.w
        H = np.zeros((2, N_ERR))
        H[0, IV] = 1.0
        H[1, IV + 1] = 1.0
        H[:, IA:IA + 3] = skew(van)[:2]
        r = np.array((self.cfg.dr_vel_std ** 2,) * 2)
        return self._update('dr_vel', z - self.v[:2], H, r)

    def reset_position_velocity(self, t_meas, pos_ned, vel_ned, pos_var, vel_var):
        """After persistent GNSS rejections (a filter that drifted out of its gates): take the
        GNSS position and velocity (brought forward from t_meas) and their variances."""
        tau = max(0.0, self.t - t_meas)
        v = np.asarray(vel_ned, float)
        self.p = np.asarray(pos_ned, float) + v * tau
        self.v = v.copy()
        P = self.P
        P[IP:IV + 3, :] = 0.0
        P[:, IP:IV + 3] = 0.0
        P[np.arange(3), np.arange(3)] = np.maximum(pos_var, self.cfg.gnss_pos_std_min ** 2) * 4.0
        P[np.arange(3, 6), np.arange(3, 6)] = np.maximum(vel_var, self.cfg.gnss_vel_std_min ** 2) * 4.0
        for k in ('gnss_pos', 'gnss_vel'):
            self.consecutive_rejects[k] = 0
        self._buf.clear()
        self._buf.append((self.t, self.p.copy(), self.v.copy()))

    # ---------------------------------------------------------------- outputs
    def rejected_since(self, t0):
        rt = self.reject_times
        while rt and rt[0] < t0:
            rt.popleft()
        return len(rt)

    def air_data_body(self):
        """(V, alpha, beta) of the estimated air-relative velocity in body axes."""
        va_b = self.R.T @ self.air_velocity()
        V = float(np.sqrt(va_b @ va_b))
        if V < 1e-6:
            return 0.0, 0.0, 0.0
        return V, math.atan2(va_b[2], va_b[0]), math.asin(max(-1.0, min(1.0, va_b[1] / V)))

    def stds(self):
        """(pos, vel, att, wind) root of the traces of the blocks of P."""
        d = np.maximum(np.diag(self.P), 0.0)
        return (math.sqrt(d[0] + d[1] + d[2]), math.sqrt(d[3] + d[4] + d[5]),
                math.sqrt(d[6] + d[7] + d[8]), math.sqrt(d[15] + d[16]))
