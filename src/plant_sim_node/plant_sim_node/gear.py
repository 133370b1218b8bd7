"""Tricycle landing gear of the DA42-class plant: strut spring-dampers and tyre forces.

docs/plant.md, section "Ground contact".  Per wheel i (0 nose, 1 left main, 2 right main) with
the contact point of the extended strut at r_i = (x_i, y_i, z_i) in body axes (from the CG)::

    pen_i   = d_i - d_ground          d_i = pd + (T_OB r_i)_down, d_ground = -ground_alt_m
    delta_i = pen_i / cos(theta) cos(phi)            compression along body z (0 if pen_i <= 0)
    F_i     = max(0, k_i delta_i + c_i min(1, delta_i / delta_r) delta_i_dot)   (no tension)

(the damping fades in over the first delta_r of compression: the normal force is continuous at
touchdown, as the tyre's own compliance makes it).

The strut force is the normal load N_i = F_i of the contact, vertical (NED up) on the runway
plane, so that a pitched aircraft at rest gets no horizontal force.  In the runway plane, along
the wheel's rolling direction f_i (body x projected on the plane, rotated by the steering
angle for the nose wheel) and across it, with the contact point's slip velocities v_long, v_lat::

    F_long = -(mu_roll + mu_brake b_i) N_i tanh(v_long / v_ref)       b_i: brake (mains only)
    F_lat  = -mu_side N_i tanh(v_lat / v_side_ref)

The tanh saturations are smooth (a viscous friction below v_ref): the fixed-step RK4 at 0.01 s
sees them as dampers of rate mu N / (m v_ref), well inside its stability region.

Stiffness and damping from the static load per wheel at mass_max_kg (geometry shares) and a
natural frequency f_n and damping ratio zeta: k_i = m_i (2 pi f_n)^2, c_i = 2 zeta sqrt(k_i m_i).
"""
import math


class LandingGear:
    """The three wheels' loads; ``loads`` is called from PlantModel.deriv near the ground."""

    def __init__(self, params, ground_alt_m=0.0):
        p = params
        self.ground_alt_m = float(ground_alt_m)
        self.d_ground = -self.ground_alt_m
        xn, xm, ym, z = p.gear_nose_x_m, p.gear_main_x_m, p.gear_main_y_m, p.gear_z_m
        if not xn > xm:
            raise ValueError('gear_nose_x_m must be ahead of gear_main_x_m')
        self.points = ((xn, 0.0, z), (xm, -ym, z), (xm, ym, z))
        # static shares of the weight (moments about the main axle line)
        share_n = -xm / (xn - xm)
        share_m = 0.5 * xn / (xn - xm)
        self.static_shares = (share_n, share_m, share_m)
        w = 2.0 * math.pi * p.gear_freq_hz
        m = p.mass_max_kg
        self.k = tuple(s * m * w * w for s in self.static_shares)
        self.c = tuple(2.0 * p.gear_damping_ratio * math.sqrt(k * s * m)
                       for k, s in zip(self.k, self.static_shares))
        self.ramp = p.gear_damping_ramp_m
        self.inv_ramp = 1.0 / self.ramp
        self.mu_roll = p.tyre_mu_roll
        self.mu_brake = p.tyre_mu_brake
        self.mu_side = p.tyre_mu_side
        self.inv_vref = 1.0 / p.tyre_v_ref_mps
        self.inv_vside = 1.0 / p.tyre_v_side_ref_mps
        #: the CG cannot be closer to the ground than this while a wheel touches: deriv's bound
        self.reach = max(math.sqrt(x * x + y * y + zz * zz) for x, y, zz in self.points)
        self.pd_contact = self.d_ground - self.reach

    def loads(self, pd, ub, vb, wb, P, Q, R, T, steer, brake_l, brake_r):
        """(Fx, Fy, Fz, L, M, N, (delta_nose, delta_left, delta_right)) in body axes [N, N m, m]
        for the CG's down position ``pd``, body velocity, rates, T_BO ``T`` (3 row tuples),
        nose-wheel angle [rad] and brakes 0..1; None when no wheel is compressed."""
        (t00, t01, t02), (t10, t11, t12), (t20, t21, t22) = T
        if t22 < 0.1:                              # inverted or on the side: no gear model
            return None
        dg = self.d_ground
        hx, hy = t00, t01                          # body x on the runway plane
        hn = math.sqrt(hx * hx + hy * hy)
        if hn < 1e-9:
            return None
        hx /= hn
        hy /= hn
        Fn = Fe = Fd = 0.0
        L = M = N = 0.0
        out = [0.0, 0.0, 0.0]
        inv22 = 1.0 / t22
        for i in range(3):
            x, y, z = self.points[i]
            pen = pd + t02 * x + t12 * y + t22 * z - dg
            if pen <= 0.0:
                continue
            # contact point velocity (body, then NED)
            vcx = ub + Q * z - R * y
            vcy = vb + R * x - P * z
            vcz = wb + P * y - Q * x
            vn = t00 * vcx + t10 * vcy + t20 * vcz
            ve = t01 * vcx + t11 * vcy + t21 * vcz
            vd = t02 * vcx + t12 * vcy + t22 * vcz
            delta = pen * inv22
            # damping faded in over the first ramp of compression: no force step at contact
            Fs = self.k[i] * delta + self.c[i] * vd * inv22 * (
                delta * self.inv_ramp if delta < self.ramp else 1.0)
            if Fs <= 0.0:
                continue
            out[i] = delta
            if i == 0:
                cs, sn = math.cos(steer), math.sin(steer)
                fx, fy = hx * cs - hy * sn, hy * cs + hx * sn
                mu_l = self.mu_roll
            else:
                fx, fy = hx, hy
                b = brake_l if i == 1 else brake_r
                mu_l = self.mu_roll + self.mu_brake * (0.0 if b < 0.0 else (1.0 if b > 1.0 else b))
            v_long = vn * fx + ve * fy
            v_lat = ve * fx - vn * fy
            F_long = -mu_l * Fs * math.tanh(v_long * self.inv_vref)
            F_lat = -self.mu_side * Fs * math.tanh(v_lat * self.inv_vside)
            fn_ = F_long * fx - F_lat * fy
            fe_ = F_long * fy + F_lat * fx
            fd_ = -Fs
            # to body axes, moment about the CG at the compressed contact point
            bx = t00 * fn_ + t01 * fe_ + t02 * fd_
            by = t10 * fn_ + t11 * fe_ + t12 * fd_
            bz = t20 * fn_ + t21 * fe_ + t22 * fd_
            zc = z - delta
            L += y * bz - zc * by
            M += zc * bx - x * bz
            N += x * by - y * bx
            Fn += fn_
            Fe += fe_
            Fd += fd_
        if out[0] == 0.0 and out[1] == 0.0 and out[2] == 0.0:
            return None
        Fx = t00 * Fn + t01 * Fe + t02 * Fd
        Fy = t10 * Fn + t11 * Fe + t12 * Fd
        Fz = t20 * Fn + t21 * Fe + t22 * Fd
        return Fx, Fy, Fz, L, M, N, (out[0], out[1], out[2])
