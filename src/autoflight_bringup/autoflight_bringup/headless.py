"""Headless mode (``--nodes none``): the lockstep graph in one Python loop, without rclpy.

The nodes are the registry's declarations (``autoflight_common.registry.NODES``) and their
ROS-free steps (``<pkg>/step.py``), built from the same parameter files as the graph
(``config.aircraft_files`` + the run's overrides YAML, merged per dotted name as ROS does).
A dict of serialized messages stands in for DDS: each stamp, the plant's outputs, then every
node in the registry's lockstep order, on the stamps of its rate (an outer loop on its grid),
is given the messages of its trigger inputs stamped with this stamp (an outer loop's output
between its stamps is not: the consumer holds it, as in the graph) and publishes its outputs
into the dict (those stamped for a later stamp, e.g. the mode command, wait there for it):

    plant state k -> autopilot, traj_gen -> traj_ctrl -> cmd_transform (or step_command)
                  -> system automation (its mode command, and the autopilot's gamma
                     limits, are stamped k+1) -> inner loop -> plant step k -> k+1

A node's step reads exactly the bytes it would read from its subscriptions and does exactly
what it does in the graph (``step.on_msgs``), so the results are bit-identical to the graph's.
Each stamp's messages of the experiment's logged topics are handed to
``on_sample(stamp_ns, msgs)``, the callback the graph's supervisor feeds too.
"""
import sys
import time

from autoflight_common.cdr import decode_stamp
from autoflight_common.lockstep import outer_period_ns
from autoflight_common.params import load_params_files
from autoflight_common.schema import check_files
from autoflight_common.registry import (FLY_NODES, NODES, SENSING_NODES, STEP_NODES,
                                        TAKEOFF_LANDING_NODES, input_period_ns, lockstep_order)

from .errors import GraphError


def _logger(name, stream=None):
    def log(msg):
        print(f'[{name}] error: {msg}', file=stream or sys.stderr)
    return log


class _Node:
    """One node of the loop: its step and its wiring under its parameters."""

    def __init__(self, spec, params, log_error):
        self.name = spec.name
        self.step = spec.step_class()(params, log_error=log_error)
        self.inputs, _ = spec.triggers(params)
        self.optional = set(_)
        #: the lower-rate inputs (registry Input.rate): expected on their grid only
        self.periods = {k: p for k, p in ((k, input_period_ns(spec, i, params))
                                          for k, i in self.inputs.items()) if p}
        self.out_topic = {k: o.topic for k, o in spec.outputs_for(params).items()}
        self.outer = spec.outer
        self.dropped = set()
        self.unneeded = getattr(self.step, 'unneeded', None)


class HeadlessGraph:
    """The registry's nodes of a node set, built from parameter files, run in lockstep order.
    ``log_topics``: {key: registry topic key} of the messages handed to ``on_sample``."""

    def __init__(self, node_names, params_files, log_stream=None, log_topics=None):
        names = set(node_names)
        core = names - set(SENSING_NODES) - set(TAKEOFF_LANDING_NODES)
        if names & set(TAKEOFF_LANDING_NODES) and core != set(FLY_NODES):
            raise ValueError(f'--nodes none runs {TAKEOFF_LANDING_NODES} with the fly nodes '
                             f'{FLY_NODES}, got {sorted(names)}')
        if core == set(FLY_NODES):
            self.kind = 'fly'
        elif core == set(STEP_NODES):
            self.kind = 'step'
        else:
            raise ValueError(f'--nodes none runs the node sets {FLY_NODES} or {STEP_NODES} '
                             f'(with {SENSING_NODES} or without), got {sorted(names)}')
        if names & set(SENSING_NODES) and not names >= set(SENSING_NODES):
            raise ValueError(f'--nodes none runs the sensors with the navigation: '
                             f'{SENSING_NODES} together, got {sorted(names)}')
        files = [str(f) for f in params_files]
        order = lockstep_order(node_names)
        check_files(files, order)               # every problem of every node at once
        P = {n: load_params_files(files, n) for n in order}
        self.plant = NODES['plant_sim_node'].step_class()(
            P['plant_sim_node'], log_error=_logger('plant_sim_node', log_stream))
        self.nodes = [_Node(NODES[n], P[n], _logger(n, log_stream))
                      for n in order if n != 'plant_sim_node']
        #: the step objects by node name
        self.steps = {nd.name: nd.step for nd in self.nodes}
        self.steps['plant_sim_node'] = self.plant
        self.outer_ns = outer_period_ns(P['inner_loop_node'])
        self.log_topics = dict(log_topics or {})
        #: registry topic key -> {stamp_ns: bytes}: the messages of the stamps to come
        self.bus = {}
        #: the last value of each non-serialized output (planned path, status, diagnostics),
        #: and every mode event (/autoflight/mode) in order
        self.side = {}
        self.mode_events = []
        self._started = False
        self.samples = 0
        self.loop_wall_s = 0.0
        self.loop_cpu_s = 0.0

    def _publish(self, nd, outputs):
        bus = self.bus
        for key, value in outputs:
            t = nd.out_topic[key]
            if isinstance(value, bytes):
                slots = bus.get(t)
                if slots is None:
                    bus[t] = {decode_stamp(value): value}
                    continue
                if slots:                           # the stamps that are over
                    ns = self.plant.stamp_ns
                    for st in [s for s in slots if s < ns]:
                        del slots[st]
                slots[decode_stamp(value)] = value
            elif t == 'mode':
                self.mode_events.append(value)
            else:
                self.side[t] = value

    def sample(self):
        """Every node's step for the plant's current stamp; returns (stamp_ns, the messages
        of the logged topics stamped with it)."""
        ns = self.plant.stamp_ns
        bus = self.bus                              # (a topic's stamps that are over go when
        for key, b in self.plant.output_msgs():     # it is published again: _publish)
            bus[key] = {ns: b}
        if not self._started:                       # the first stamp's messages sent before it
            self._started = True
            for nd in self.nodes:
                first = getattr(nd.step, 'initial_msgs', None)
                if first is not None:
                    self._publish(nd, first(ns))
        on_grid = ns % self.outer_ns == 0
        for nd in self.nodes:
            if nd.outer and not on_grid:
                continue                            # not a stamp of this outer loop
            m = {}
            per = nd.periods
            for key, inp in nd.inputs.items():
                if per and key in per and ns % per[key]:
                    continue                        # a lower-rate input: not on its grid
                b = bus.get(inp.topic, {}).get(ns)
                if b is not None and key not in nd.dropped:
                    m[key] = b
                elif key not in nd.optional and key not in nd.dropped:
                    raise GraphError(f'the lockstep stalled: {nd.name} has no {key} '
                                     f'({inp.topic}) of t={ns * 1e-9:.2f} s')
            self._publish(nd, nd.step.on_msgs(ns, m))
            if nd.unneeded is not None:
                nd.dropped.update(nd.unneeded())
        logged = {}
        for key, t in self.log_topics.items():
            b = bus.get(t, {}).get(ns)
            if b is not None:
                logged[key] = b
        return ns, logged

    def run(self, on_sample, done=None):
        """Step in lockstep until the plant's max_sim_s is reached or ``done()`` (checked after
        every sample); returns the number of samples."""
        wall0, cpu0 = time.perf_counter(), time.process_time()
        try:
            while True:
                ns, m = self.sample()
                self.samples += 1
                on_sample(ns, m)
                if self.plant.finished or (done is not None and done()):
                    break
                self.plant.step_msg(self.bus.get('actuator_cmd', {}).get(ns))
        except (KeyboardInterrupt, GraphError):
            raise
        except Exception as e:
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


def run_headless(node_names, params_files, on_sample, done=None, log_stream=None, log_topics=None):
    """Build and run; returns the HeadlessGraph (samples, steps, side, us_per_step)."""
    g = HeadlessGraph(node_names, params_files, log_stream=log_stream, log_topics=log_topics)
    g.run(on_sample, done)
    return g
