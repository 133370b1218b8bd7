"""``autoflight step``: an inner-loop step through the node graph, with its results."""
import math
import os
import time

import numpy as np

from autoflight_common import codec, registry
from autoflight_common.lockstep import period_ns
from autoflight_common.units import MPS_TO_KT, RAD_TO_DEG

from . import config, graph, metrics, outputs

STEP_COLUMNS = ['t_s', 'phi_deg', 'phi_cmd_deg', 'theta_deg', 'psi_deg', 'nz', 'nz_cmd', 'p_dps',
                'q_dps', 'r_dps', 'alpha_deg', 'beta_deg', 'airspeed_kt', 'tas_kt', 'alt_m',
                'throttle', 'throttle_cmd', 'elevator_deg', 'aileron_deg', 'rudder_deg']

NODES = list(registry.STEP_NODES)
#: the logged topics: sample key -> registry topic key
LOG_KEYS = {'odom': 'odom', 'imu': 'imu', 'air': 'air', 'act': 'act', 'il_cmd': 'il_cmd',
            'cmd': 'actuator_cmd'}


def log_topics():
    """{key: (message type, topic)} of the logged topics (the graph's supervisor)."""
    from autoflight_common.ros.messages import topic_type
    return {k: (topic_type(t), registry.topic(t)) for k, t in LOG_KEYS.items()}


def step_sample(m, last=None):
    """The data-model sample of one stamp from the supervisor's serialized messages
    (LOG_TOPICS); the step command (an outer loop's) is the last one between its stamps."""
    return {
        'state': codec.cdr_to_state(m['odom'], m['imu']),
        'air': codec.cdr_to_air_data(m['air'])[0],
        'act': codec.cdr_to_actuators(m['act']),
        'il': codec.cdr_to_inner_loop_cmd(m['il_cmd'])[0] if 'il_cmd' in m else last['il'],
        'cmd': codec.cdr_to_actuators(m['cmd']),
    }


def sample_row(stamp_ns, d):
    """One timeseries row from a data-model sample (:func:`step_sample`, or the headless loop)."""
    s, air, act, cmd = d['state'], d['air'], d['act'], d['cmd']
    phi_cmd, nz_cmd = d['il']
    return {
        't_s': stamp_ns * 1e-9,
        'phi_deg': s.phi * RAD_TO_DEG, 'theta_deg': s.theta * RAD_TO_DEG, 'psi_deg': s.psi * RAD_TO_DEG,
        'phi_cmd_deg': phi_cmd * RAD_TO_DEG, 'nz': s.nz,
        'nz_cmd': nz_cmd,
        'p_dps': s.omega_b[0] * RAD_TO_DEG, 'q_dps': s.omega_b[1] * RAD_TO_DEG,
        'r_dps': s.omega_b[2] * RAD_TO_DEG,
        'alpha_deg': air.alpha_rad * RAD_TO_DEG, 'beta_deg': air.beta_rad * RAD_TO_DEG,
        'airspeed_kt': air.cas_mps * MPS_TO_KT, 'tas_kt': air.tas_mps * MPS_TO_KT, 'alt_m': s.alt_m,
        'throttle': act.throttle_left, 'throttle_cmd': cmd.throttle_left,
        'elevator_deg': act.elevator * RAD_TO_DEG, 'aileron_deg': act.aileron * RAD_TO_DEG,
        'rudder_deg': act.rudder * RAD_TO_DEG,
    }


def run_step(axis, amplitude, airspeed_kt, alt_m=1000.0, duration_s=None, nodes='processes',
             out_dir='out/step', aircraft='da42', t_step_s=2.0, settle_after_s=None, log=print,
             on_row=None, progress=None):
    """An inner-loop step; ``nodes='none'`` runs the headless loop (no ROS graph).
    ``on_row`` is called with every row; ``progress`` a :class:`progress.Progress`, told the
    run's duration and fed every sample."""
    if axis not in ('roll', 'nz'):
        raise ValueError(f'--axis must be roll or nz, got {axis!r}')
    for name, v in (('--amplitude', amplitude), ('--airspeed-kt', airspeed_kt), ('--alt-m', alt_m)):
        if not math.isfinite(v):
            raise ValueError(f'{name} must be finite')
    if not 50.0 <= airspeed_kt <= 200.0:
        raise ValueError(f'--airspeed-kt {airspeed_kt} outside 50..200 kt')
    if duration_s is None:
        duration_s = 25.0 if axis == 'roll' else 10.0
    if not duration_s > 0:
        raise ValueError('--duration must be positive')
    if nodes not in graph.MODES:
        raise ValueError(f'--nodes must be one of {", ".join(graph.MODES)}, got {nodes!r}')
    settle_after_s = (10.0 if axis == 'roll' else 5.0) if settle_after_s is None else settle_after_s
    t_back = t_step_s + duration_s
    t_end = t_back + settle_after_s
    files = config.aircraft_files(aircraft)
    os.makedirs(out_dir, exist_ok=True)
    overrides = {
        'plant_sim_node': {'initial': {'airspeed_kt': float(airspeed_kt), 'alt_m': float(alt_m)},
                           'max_sim_s': float(t_end), 'wait_for_acks': [graph.ACK_TOPIC],
                           'clock_rate_hz': config.SIM_CLOCK_RATE_HZ},
        'autopilot_node': {'cas_cmd_kt': float(airspeed_kt), 'modes': False},  # no mode logic
        'step_command_node': {'step': {'axis': axis, 'amplitude': float(amplitude),
                                       't_step_s': float(t_step_s), 't_back_s': float(t_back)}},
    }
    params = config.write_overrides(os.path.join(out_dir, 'params.yaml'), overrides,
                                    [n for n in NODES if n != 'plant_sim_node'])
    rows = []
    t_last = [0.0]
    if progress is not None:
        progress.start(t_end)
    phase = f'{axis} step {amplitude:g}'

    def on_data(stamp_ns, d):
        r = sample_row(stamp_ns, d)
        rows.append(r)
        if on_row is not None:
            on_row(r)
        t = t_last[0] = stamp_ns * 1e-9
        if progress is not None:
            progress.update(t, None, phase if t_step_s <= t < t_back else
                            ('trim' if t < t_step_s else 'stepped back'))

    done = lambda: t_last[0] >= t_end - 1e-6  # noqa: E731
    wall0 = time.monotonic()
    hl = None
    last = {}

    def on_sample(stamp_ns, m):         # the supervisor's, or the headless loop's, messages
        last.update(step_sample(m, last))
        on_data(stamp_ns, dict(last))
    if nodes == 'none':
        from .headless import run_headless
        hl = run_headless(NODES, [str(f) for f in files] + [params], on_sample, done=done,
                          log_topics=LOG_KEYS)
        samples = hl.samples
    else:
        from .run_inputs import outer_rate
        outer_ns = period_ns(outer_rate(files))
        samples, _ = graph.run_graph(NODES, [str(f) for f in files] + [params], log_topics(),
                                     on_sample, done=done, mode=nodes,
                                     log_dir=os.path.join(out_dir, 'logs'),
                                     periods={'il_cmd': outer_ns})
    wall = time.monotonic() - wall0
    if progress is not None:
        progress.close()
    res = summarize_step(rows, axis, amplitude, t_step_s, t_back, airspeed_kt)
    res.update({'aircraft': aircraft, 'nodes': nodes, 'alt_m': alt_m, 'sim_time_s': t_last[0],
                'wall_time_s': wall, 'realtime_factor': t_last[0] / wall if wall > 0 else math.nan,
                'samples': samples})
    if hl is not None:
        res['headless_us_per_step'] = hl.us_per_step
        res['headless_cpu_us_per_step'] = hl.cpu_us_per_step
    outputs.write_csv(os.path.join(out_dir, 'timeseries.csv'), rows, STEP_COLUMNS)
    outputs.write_json(os.path.join(out_dir, 'metrics.json'), res)
    plot_step(rows, os.path.join(out_dir, 'plots', 'step.png'), axis, amplitude)
    return res


def summarize_step(rows, axis, amplitude, t_step, t_back, airspeed_kt):
    t = np.array([r['t_s'] for r in rows])
    key, cmd_key = ('phi_deg', 'phi_cmd_deg') if axis == 'roll' else ('nz', 'nz_cmd')
    y = np.array([r[key] for r in rows])
    pre = (t >= t_step - 1.0) & (t < t_step)
    y0 = float(np.mean(y[pre])) if pre.any() else float(y[0])
    y1 = y0 + amplitude if axis == 'nz' else amplitude
    hold = (t >= t_step) & (t < t_back)
    after = t >= t_back
    step = metrics.step_metrics(t[hold], y[hold], t_step, y0, y1)
    back = metrics.step_metrics(t[after], y[after], t_back, y1, y0) if after.sum() > 10 else {}
    win = (t >= t_step) & (t < t_back)
    alt = np.array([r['alt_m'] for r in rows])
    cas = np.array([r['airspeed_kt'] for r in rows])
    beta = np.array([r['beta_deg'] for r in rows])
    alt0 = float(np.mean(alt[pre])) if pre.any() else float(alt[0])
    return {
        'axis': axis, 'amplitude': amplitude, 'airspeed_kt': airspeed_kt,
        'step': step, 'step_back': back,
        'hold': {'t_start_s': t_step, 't_end_s': t_back,
                 'max_abs_beta_deg': float(np.max(np.abs(beta[win]))),
                 'max_alt_dev_m': float(np.max(np.abs(alt[win] - alt0))),
                 'max_airspeed_dev_kt': float(np.max(np.abs(cas[win] - airspeed_kt)))},
        'command_key': cmd_key,
    }


def plot_step(rows, path, axis, amplitude):
    plt = outputs.pyplot()
    t = [r['t_s'] for r in rows]
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    ax[0].plot(t, [r['phi_deg'] for r in rows], label='Φ')
    ax[0].plot(t, [r['phi_cmd_deg'] for r in rows], '--', label='Φ_cmd')
    ax[0].set_ylabel('roll [deg]')
    ax[1].plot(t, [r['nz'] for r in rows], label='n_z')
    ax[1].plot(t, [r['nz_cmd'] for r in rows], '--', label='n_z,cmd')
    ax[1].set_ylabel('n_z [-]')
    ax[2].plot(t, [r['p_dps'] for r in rows], label='p')
    ax[2].plot(t, [r['q_dps'] for r in rows], label='q')
    ax[2].plot(t, [r['r_dps'] for r in rows], label='r')
    ax[2].plot(t, [r['beta_deg'] for r in rows], label='β [deg]')
    ax[2].set_ylabel('rates [deg/s]')
    ax[3].plot(t, [r['airspeed_kt'] for r in rows], label='CAS [kt]')
    a2 = ax[3].twinx()
    a2.plot(t, [r['alt_m'] for r in rows], 'C1', label='altitude [m]')
    a2.set_ylabel('altitude [m]')
    ax[3].set_ylabel('CAS [kt]')
    ax[3].set_xlabel('t [s]')
    for a in ax:
        a.grid(True)
        a.legend(loc='best', fontsize=8)
    fig.suptitle(f'{axis} step {amplitude:g}' + (' deg' if axis == 'roll' else ' g'))
    fig.tight_layout()
    import os as _os
    _os.makedirs(_os.path.dirname(path), exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
