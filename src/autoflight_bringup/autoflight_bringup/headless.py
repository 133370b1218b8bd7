"""Headless mode (``--nodes none``): the graph's computation in one Python loop, without rclpy.

The same parameter files as the graph (``config.aircraft_files`` + the run's overrides YAML)
are read per node and merged in order per dotted parameter name, as ROS does; each node's
per-step logic is the ROS-free step object its node module also calls (``<pkg>/step.py``),
chained in the lockstep order of one stamp:

    plant state k -> autopilot, traj_gen -> traj_ctrl -> cmd_transform (or step_command)
                  -> inner loop -> plant step k -> k+1
                     (system automation after traj_ctrl: its mode command, and the
                      autopilot's gamma limits, apply at k+1, as in the graph)

Every value passed between two steps makes the round trip the topic would give it: it is
encoded into the bytes the node would publish and decoded as its consumers decode them
(``autoflight_common.codec``, the same functions the nodes call), so the results are
bit-identical to the lockstep graph's.  Each stamp's data-model sample is handed to
``on_data(stamp_ns, sample)`` (keys ``state, air, wind_ned, act, thr, traj, traj_extra, u, il,
cmd``), the callback the experiments' supervisor path also ends in.
"""
import json
import sys
import time

import numpy as np

from autoflight_common import codec
from autoflight_common.params import load_params_files

from .errors import GraphError

#: the node sets the headless loop can chain
FLY_NODES = ('plant_sim_node', 'autopilot_node', 'traj_gen_node', 'traj_ctrl_node',
             'cmd_transform_node', 'inner_loop_node', 'system_automation_node')
STEP_NODES = ('plant_sim_node', 'autopilot_node', 'inner_loop_node', 'step_command_node')


def _logger(name, stream=None):
    def log(msg):
        print(f'[{name}] error: {msg}', file=stream or sys.stderr)
    return log


class HeadlessGraph:
    """The step objects of a node set, built from parameter files, run in lockstep order."""

    def __init__(self, node_names, params_files, log_stream=None):
        names = set(node_names)
        if names == set(FLY_NODES):
            self.kind = 'fly'
        elif names == set(STEP_NODES):
            self.kind = 'step'
        else:
            raise ValueError(f'--nodes none runs the node sets {FLY_NODES} or {STEP_NODES}, '
                             f'got {sorted(names)}')
        files = [str(f) for f in params_files]
        P = {n: load_params_files(files, n) for n in node_names}
        log = {n: _logger(n, log_stream) for n in node_names}
        from autopilot_node.step import AutopilotStep
        from inner_loop_node.step import InnerLoopStep
        from plant_sim_node.step import PlantSimStep
        self.plant = PlantSimStep(P['plant_sim_node'], log_error=log['plant_sim_node'])
        self.autopilot = AutopilotStep(P['autopilot_node'], log_error=log['autopilot_node'])
        self.inner_loop = InnerLoopStep(P['inner_loop_node'], log_error=log['inner_loop_node'])
        if self.kind == 'fly':
            from cmd_transform_node.step import CmdTransformStep
            from traj_ctrl_node.step import TrajCtrlStep
            from traj_gen_node.step import TrajGenStep
            self.traj_gen = TrajGenStep(P['traj_gen_node'])
            self.traj_ctrl = TrajCtrlStep(P['traj_ctrl_node'], log_error=log['traj_ctrl_node'])
            self.cmd_transform = CmdTransformStep(P['cmd_transform_node'],
                                                  log_error=log['cmd_transform_node'])
            from system_automation_node.step import SystemAutomationStep
            self.sysauto = SystemAutomationStep(P['system_automation_node'],
                                                log_error=log['system_automation_node'])
            self.modes = self.autopilot.modes
            self.mode_cmd = self.sysauto.initial_command()
            self.gamma_limits = self.autopilot.gamma_limits
        else:
            from .step_command import StepCommandStep
            self.step_command = StepCommandStep(P['step_command_node'])
        # what the latched topics of traj_gen_node would hold last
        self.latest = {'planned': {}, 'path_pts': np.zeros((0, 3))}
        #: the outer loops compute on the stamps of their grid (outer_rate_hz); the inner loop
        #: holds their last outputs in between, as in the graph
        from autoflight_common.lockstep import outer_period_ns
        self.outer_ns = outer_period_ns(P['inner_loop_node'])
        self._held = None
        # the nodes subscribe to /plant/actuators only until their bumpless start
        self._ap_act = True
        self._il_act = True
        self.samples = 0
        self.loop_wall_s = 0.0
        self.loop_cpu_s = 0.0

    def sample(self):
        """Compute every node's outputs for the plant's current stamp; returns (stamp_ns, sample).
        Every value a node reads is what the topic's bytes give (``codec``: encoded, decoded)."""
        pl = self.plant
        ns = pl.stamp_ns
        K = codec.KINEMATIC_FRAME
        state, air, wind_ned, act = pl.outputs()
        # the plant's topics, as every consumer reads them
        s = codec.cdr_to_state(*codec.state_to_cdr(state, ns))
        a, w = codec.cdr_to_air_data(codec.air_data_to_cdr(air, ns, wind_ned))
        act_r = codec.cdr_to_actuators(codec.actuators_to_cdr(act, ns))

        if ns % self.outer_ns:                    # between the outer loops' stamps
            return ns, self._inner(ns, s, a, w, act_r, dict(self._held))
        ap = self.autopilot
        ap_act = None
        if ap.needs_reset and self._ap_act:
            ap_act, self._ap_act = act_r, False
        modes = self.kind == 'fly' and self.modes
        mc = None
        u_ap = None
        if modes:
            mc = self.mode_cmd
            th, cas, u_ap, gl_next = ap.step_modes(s, a, ap_act, mc)
            thr = codec.cdr_to_autothrust_cmd(codec.autothrust_cmd_to_cdr(th, cas, ns))
            u_ap = codec.cdr_to_vector3(codec.vector3_to_cdr(ns, K, u_ap))
        else:
            thr = codec.cdr_to_autothrust_cmd(codec.autothrust_cmd_to_cdr(*ap.step(s, a, ap_act), ns))

        td_r = extra = u_r = None
        sel = None
        if self.kind == 'fly':
            tg = self.traj_gen
            td, fs = tg.step(ns, s, a, w, mc)
            if tg.path_changed:
                self.latest['path_pts'] = np.array(
                    [[float(c) for c in p] for p in tg.path_points(ds_m=25.0)]).reshape(-1, 3)
            if tg.status_changed:
                self.latest['planned'] = json.loads(tg.planned_json())
            td_r, extra = codec.cdr_to_trajectory(codec.trajectory_to_cdr(td, ns, fs, tg.active))
            gl = None
            if modes:
                gl = tuple(codec.cdr_to_vector3(codec.vector3_to_cdr(
                    ns, K, (*self.gamma_limits, float('nan'))))[:2])
            u = self.traj_ctrl.step(ns, s, a, w, td_r, extra, gl)
            u_r = codec.cdr_to_vector3(codec.vector3_to_cdr(ns, K, u))
            u_sel = self.cmd_transform.select(mc, u_r, u_ap) if modes else u_r
            il_cmd = self.cmd_transform.step(s, u_sel)
            il_r, sel = codec.cdr_to_inner_loop_cmd(codec.inner_loop_cmd_to_cdr(
                *il_cmd, ns, u_sel, self.cmd_transform.source if modes else 'traj_ctrl'))
            if modes:
                # system automation on this stamp's data: the mode command of the next stamp
                nxt = self.sysauto.step(ns * 1e-9, s, a, td_r, u_r, extra['active'])
                self.mode_cmd = codec.cdr_to_mode_cmd(codec.mode_cmd_to_cdr(nxt, ns + self.outer_ns))
                self.gamma_limits = gl_next
        else:
            il_cmd = self.step_command.step(ns, s)
            il_r, sel = codec.cdr_to_inner_loop_cmd(codec.inner_loop_cmd_to_cdr(*il_cmd, ns))

        self._held = {'thr': thr, 'traj': td_r, 'traj_extra': extra, 'u': u_r, 'il': il_r,
                      'mode': mc, 'il_sel': sel, 'u_ap': u_ap}
        return ns, self._inner(ns, s, a, w, act_r, dict(self._held))

    def _inner(self, ns, s, a, w, act_r, d):
        """The inner loop's step on the outer loops' (last) commands ``d``; the sample."""
        il = self.inner_loop
        out = il.step(s, a, act_r if self._il_act else None, d['il'][0], d['il'][1], d['thr'][0])
        if not il.needs_reset:
            self._il_act = False
        d.update(state=s, air=a, wind_ned=w, act=act_r,
                 cmd=codec.cdr_to_actuators(codec.actuators_to_cdr(out, ns)))
        return d

    def run(self, on_data, done=None):
        """Step in lockstep until the plant's max_sim_s is reached or ``done()`` (checked after
        every sample); returns the number of samples."""
        wall0, cpu0 = time.perf_counter(), time.process_time()
        try:
            while True:
                ns, d = self.sample()
                self.samples += 1
                on_data(ns, d)
                if self.plant.finished or (done is not None and done()):
                    break
                self.plant.step(d['cmd'])
        except (KeyboardInterrupt, GraphError):
            raise
        except Exception as e:  # noqa: BLE001 - like a node that dies: failure in flight
            raise GraphError(f'headless step at t={self.plant.stamp_ns * 1e-9:.2f} s failed: '
                             f'{type(e).__name__}: {e}') from e
        finally:
            self.loop_wall_s = time.perf_counter() - wall0
            self.loop_cpu_s = time.process_time() - cpu0
        return self.samples

    @property
    def us_per_step(self):
        """Wall time per lockstep step of the loop (all nodes, the plant and the callback)."""
        return self.loop_wall_s / self.samples * 1e6 if self.samples else float('nan')

    @property
    def cpu_us_per_step(self):
        """CPU time of this process per step (less sensitive to other load on the machine)."""
        return self.loop_cpu_s / self.samples * 1e6 if self.samples else float('nan')


def run_headless(node_names, params_files, on_data, done=None, log_stream=None):
    """Build and run; returns the HeadlessGraph (samples, latest, us_per_step)."""
    g = HeadlessGraph(node_names, params_files, log_stream=log_stream)
    g.run(on_data, done)
    return g
