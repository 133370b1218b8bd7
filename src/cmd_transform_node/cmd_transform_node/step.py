"""The command transformation's per-step logic, ROS-free: shared by cmd_transform_node and the
headless loop.  ``step(state, u_ol_nrm_K) -> (phi_cmd_rad, nz_cmd)``: chi_K, gamma_K from the
kinematic velocity, Euler angles from the attitude, eqs. (4)-(10); wings level at 1 g when the
input is rejected.

With the auto-flight modes, ``select(mode_cmd, u_traj, u_ap)`` first picks the outer-loop
command per axis from the active mode's laws (``autoflight_common.modes.LAWS``): the
trajectory controller's ``u_traj`` where the mode flies the trajectory, the autopilot's
``u_ap`` elsewhere, and the autopilot's when the trajectory controller's is missing or not
finite (a dead or failed node: the autopilot's backup is wings level, level flight).  In
``failsafe_plant`` the last valid command is held with wings-level limits
(``system automation``'s ``hold_command``: |bank| limited to 0, |df_z/g| <= 0.05).
``on_msgs(stamp_ns, msgs)`` is the lockstep step on the serialized inputs (registry.NODES); the
last mode command is kept while system automation is silent or unreadable.
"""
import math

from autoflight_common import codec, frames
from autoflight_common.modes import ModeCommand
from autoflight_common.params import ConfigError
from autoflight_common.schema import LOCKSTEP, STATE, Schema, from_dataclass, modes_param

from .transform import CommandTransform, CommandTransformConfig


def _ignore(msg):
    pass


#: the declared parameters of cmd_transform_node (configure() re-applies the limits at run time)
SCHEMA = Schema('cmd_transform_node', LOCKSTEP + STATE + [
    # read by the registry's wiring (NodeSpec.triggers: autoflight_common.modes.uses_modes) when
    # the node is built
    modes_param("fly the auto-flight modes: per the mode command's laws the "
          "trajectory controller's or the autopilot's command (false: the trajectory "
          "controller's only)"),
] + from_dataclass(
    'limits', CommandTransformConfig,
    units={'bank_max_rad': 'rad'},
    descriptions={
        'bank_max_rad': 'limit of the roll-angle command |phi_cmd| (below pi/2)',
        'nz_min': 'lower limit of the load-factor command (below nz_max)',
        'nz_max': 'upper limit of the load-factor command',
        'cos_phi_min': 'lower guard of cos(measured roll angle) the load-factor command '
                       'divides by (eq. 10), in (0, 1]'},
    bank_max_rad={'min': 0.0, 'max': 0.5 * math.pi}, cos_phi_min={'min': 0.0, 'max': 1.0}))


class CmdTransformStep:
    def __init__(self, params, log_error=None, log_info=None):
        self.log_error = log_error or _ignore
        self.mode_cmd = ModeCommand()
        self.last = None
        self.rejected = 0
        self.last_valid_u = None
        self.source = None
        self.configure(params)

    def select(self, mc, u_traj, u_ap):
        """u_ol_nrm_K to transform, per the laws of the ModeCommand ``mc``."""
        lat, vert, _ = mc.laws

        def ok(u, i):
            return u is not None and math.isfinite(u[i])
        if lat == 'hold_wings_level':
            from autoflight_common.modes import hold_command
            self.source = 'hold'
            return hold_command(self.last_valid_u)
        use_t_lat = lat == 'trajectory' and ok(u_traj, 1)
        use_t_vert = vert == 'trajectory' and ok(u_traj, 2)
        fy = u_traj[1] if use_t_lat else (u_ap[1] if ok(u_ap, 1) else 0.0)
        dfz = u_traj[2] if use_t_vert else (u_ap[2] if ok(u_ap, 2) else 0.0)
        fx = u_traj[0] if (use_t_lat and use_t_vert) else (u_ap[0] if u_ap is not None else math.nan)
        self.source = 'traj_ctrl' if use_t_lat and use_t_vert else (
            'autopilot' if not (use_t_lat or use_t_vert) else 'mixed')
        u = (fx, fy, dfz)
        self.last_valid_u = u
        return u

    def configure(self, params):
        try:
            self.core = CommandTransform(CommandTransformConfig.from_mapping(params.get('limits', {})))
        except (TypeError, ValueError) as e:
            raise ConfigError(str(e)) from None

    def step(self, state, u):
        psi, theta, phi = state.euler
        _, chi_K, gamma_K = frames.kinematic_angles(state.vel_ned)
        try:
            phi_cmd, nz_cmd = self.core.step(u, gamma_K, chi_K, psi, theta, phi)
            self.last = (phi_cmd, nz_cmd)
        except ValueError as e:
            self.rejected += 1
            if self.rejected == 1 or self.rejected % 100 == 0:
                self.log_error(f'{e}; holding wings level ({self.rejected} steps rejected)')
            phi_cmd, nz_cmd = 0.0, 1.0
        return phi_cmd, nz_cmd

    def on_msgs(self, stamp_ns, m):
        """One stamp from the serialized inputs: [('il_cmd', /inner_loop/cmd bytes)]."""
        u = codec.cdr_to_vector3(m['u']) if 'u' in m else None
        source = 'traj_ctrl'
        if 'u_ap' in m:                     # with the modes: the command the mode's laws pick
            self.mode_cmd = codec.held_mode_cmd(m, self.mode_cmd, self.log_error)
            u = self.select(self.mode_cmd, u, codec.cdr_to_vector3(m['u_ap']))
            source = self.source
        phi_cmd, nz_cmd = self.step(codec.cdr_to_odom_state(m['odom']), u)
        return [('il_cmd', codec.inner_loop_cmd_to_cdr(phi_cmd, nz_cmd, stamp_ns, u, source))]
