"""Thin node scaffolding shared by every autoflight node: parameters, lockstep joins, main().

A node module subclasses :class:`LockstepNode`, names its trigger inputs, and
implements ``configure(params)`` (validate a nested parameter dict through its
ROS-free core) and ``on_step(stamp_ns, msgs)`` (convert, call the core, emit).
"""
import gc
import os
import signal
import sys
import time
import traceback
from functools import partial

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType, SetParametersResult)

from ..faults import FaultSchedule
from ..cdr import decode_stamp, restamp
from ..lockstep import StampSync, outer_period_ns
from .faults import FaultFilter
from ..params import ConfigError, merge_nested, nest, read_params_file
from ..registry import NODES, STATE_CHAIN, TOPICS, input_period_ns
from . import messages, qos


def nested_params(node, skip=('use_sim_time',)):
    """All parameters of a node as a nested dict ('a.b.c' -> {'a': {'b': {'c': v}}})."""
    names = node.list_parameters([], 0).names
    return nest({name: node.get_parameter(name).value for name in names
                 if name not in skip and not name.startswith('qos_overrides.')}, skip)


_ROS_TYPES = {
    'float': ParameterType.PARAMETER_DOUBLE, 'int': ParameterType.PARAMETER_INTEGER,
    'bool': ParameterType.PARAMETER_BOOL, 'str': ParameterType.PARAMETER_STRING,
    'float[]': ParameterType.PARAMETER_DOUBLE_ARRAY, 'int[]': ParameterType.PARAMETER_INTEGER_ARRAY,
    'bool[]': ParameterType.PARAMETER_BOOL_ARRAY, 'str[]': ParameterType.PARAMETER_STRING_ARRAY,
}


def descriptor(p, name=None):
    """The ParameterDescriptor of a schema parameter (``autoflight_common.schema.Param``):
    its type, description with the unit, range (both bounds: ROS's ranges; one bound or
    choices: in additional_constraints), read-only."""
    d = ParameterDescriptor(name=name or p.name, type=_ROS_TYPES[p.type], read_only=p.read_only,
                            description=p.description + (f' [{p.unit}]' if p.unit else ''))
    lo, hi = p.min, p.max
    if lo is not None and hi is not None and p.type in ('float', 'float[]'):
        d.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]
    elif lo is not None and hi is not None and p.type in ('int', 'int[]'):
        d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=0)]
    elif lo is not None or hi is not None:
        d.additional_constraints = ' and '.join(
            x for x in (f'>= {lo:g}' if lo is not None else '', f'<= {hi:g}' if hi is not None else '') if x)
    if p.choices:
        d.additional_constraints = 'one of ' + ', '.join(map(str, p.choices))
    return d


def declare_schema(node, schema):
    """Declare a node's parameters from its schema and return the given ones (nested, as the
    core takes them: a parameter file's, the command line's, a runner's overrides).  An
    undeclared or invalid given parameter is a ConfigError naming the node and every problem
    (the closest declared name for a misspelt one); each declared parameter has its
    descriptor (``ros2 param describe``), with its default where it is not given."""
    given = {n: p.value for n, p in node._parameter_overrides.items()}
    values = schema.validate(given, what=f'node {node.get_name()}')
    node.declare_parameters('', [(name, value, descriptor(schema.find(name), name))
                                 for name, value in schema.declared(values).items()],
                            ignore_override=True)     # one parameter event for them all
    node._schema = schema
    node.add_pre_set_parameters_callback(partial(_say_undeclared, node))
    return nest(values)


def _say_undeclared(node, params):
    """A set of an undeclared parameter at run time fails (rclpy); say which, with the
    closest declared name, in the node's log."""
    for p in params:
        if not node.has_parameter(p.name):
            s = node._schema.suggest(p.name)
            node.get_logger().error(f'unknown parameter {p.name} of node {node.get_name()}'
                                    + (f' (did you mean {s}?)' if s else '') + ': not set')
    return params


def warn_stale(node, sync, sub):
    """Log, once, the first input of ``sync`` stamped before its last completed stamp (taken
    on subscription ``sub``): it is not this run's, e.g. another graph on the ROS domain."""
    key, st, last = sync.unreported_stale
    sync.unreported_stale = None
    n = sub.get_publisher_count()
    node.get_logger().warning(
        f'input {key} on {sub.topic_name} has stamp t={st * 1e-9:.2f} s older than this run\'s '
        f't={last * 1e-9:.2f} s: another graph on this ROS domain? (ignored; {n} publisher'
        f'{"" if n == 1 else "s"} of {sub.topic_name})')


#: marks a trigger input published by an outer loop (expected on the outer grid only)
OUTER_RATE = 'outer'


#: an optional trigger input that has not arrived this long (wall time) after the others of
#: its stamp is declared absent (its publisher died or went silent); docs/modes.md#faults
INPUT_TIMEOUT_S = 0.5
#: a node that has waited this long (wall time) for the inputs of one stamp says, once, which
#: inputs it waits for and whether they have a publisher at all (parameter ``wait_log_s``, 0: never)
WAIT_LOG_S = 5.0
#: a node answers re-sent inputs of its last stamp (the plant re-sends a state that was not
#: acknowledged) at most once in this long (wall time): one re-sent state reaches a node as
#: several repeated inputs, and every node re-sending its outputs for each of them multiplied
#: along the chain into a storm of thousands of messages per re-send that, once the graph
#: waited at its first stamp, flooded the runner for good (measured: 6 900 msgs/s for 10 min)
REPEAT_HOLDOFF_S = 0.1


class LockstepNode(Node):
    """A node that computes one step whenever all trigger inputs of one stamp have arrived.

    ``optional`` names trigger inputs the node can do without (it holds or falls back): when
    one has not arrived ``input_timeout_s`` of wall time after the required ones, the step is
    computed without it (its key is missing from ``msgs``) and it is not waited for until it
    arrives again.  ``faults`` (a JSON list of ``KIND:TARGET@T[+DUR]``, see
    ``autoflight_common.faults``) injects nan/freeze/drop faults into what :meth:`emit`
    publishes."""

    #: True: the node is an outer loop, computing at ``outer_rate_hz`` (every node's parameter,
    #: the same in each node's section of the aircraft file) on the stamps that are whole multiples of its
    #: period; stamps in between are not its own (it holds, its consumers hold its outputs)
    OUTER = False

    def __init__(self, name, triggers, optional=(), schema=None, **kwargs):
        # ``schema`` (autoflight_common.schema.Schema): the declared parameters; None: every
        # given one is declared as it comes (a node without a schema)
        super().__init__(name, automatically_declare_parameters_from_overrides=schema is None,
                         **kwargs)
        self.params = nested_params(self) if schema is None else declare_schema(self, schema)
        self.outer_period_ns = outer_period_ns(self.params)
        self._grid_ns = self.outer_period_ns if self.OUTER else 0
        self.input_timeout_s = float(self.params.pop('input_timeout_s', INPUT_TIMEOUT_S))
        self.wait_log_s = float(self.params.pop('wait_log_s', WAIT_LOG_S))
        #: ``floor`` (make bench): after the first step, every step publishes the first step's
        #: outputs with the new stamp instead of computing (the cost of the messages alone)
        self.floor = bool(self.params.pop('floor', False))
        #: ``clock: realtime``: the node runs on the plant's stamps as they come; an input of
        #: another node (realtime_latest) is not joined by stamp: each step takes the newest
        #: one (the inner loop never waits for the outer loops, nor a node for its upstream)
        clock = str(self.params.pop('clock', 'lockstep'))
        if clock not in ('lockstep', 'realtime'):
            raise ConfigError(f"parameter clock must be lockstep or realtime, got {clock!r}")
        self.realtime = clock == 'realtime'
        self._latest = {}
        self._floor_outputs = None
        self.faults = FaultFilter(FaultSchedule.from_param(self.params.pop('faults', ''),
                                                           self.get_name()))
        self.configure(self.params)          # raises ConfigError/ValueError on bad parameters
        if callable(triggers):               # inputs that depend on the parameters
            triggers, optional = triggers(self.params)
        # an input marked OUTER (third element) comes from an outer loop: on its grid only; a
        # third element that is a number is the period [ns] of a lower-rate input (the GNSS)
        periods = {k: self.outer_period_ns if t[2] == OUTER_RATE else int(t[2])
                   for k, t in triggers.items() if len(t) > 2 and t[2]}
        self._latest_keys = frozenset(self.realtime_latest(triggers)) if self.realtime else frozenset()
        #: the inputs a real-time step waits for once before it computes: all it takes as the
        #: newest, as a lockstep node waits for an optional input that has never arrived (start-up
        #: is not a fault), but an outer loop's command, which the step holds by design
        outer = {k for k, t in triggers.items() if len(t) > 2 and t[2] == OUTER_RATE}
        self._latest_needed = self._latest_keys - outer
        if self._latest_keys:
            periods = {k: p for k, p in periods.items() if k not in self._latest_keys}
            optional = tuple(k for k in optional if k not in self._latest_keys)
        self._sync = StampSync([k for k in triggers if k not in self._latest_keys],
                               optional=optional, periods=periods)
        if optional:
            period = min(0.1, self.input_timeout_s / 2)
            self._max_check_gap_s = max(self.input_timeout_s / 2, 3 * period)
            self._timeout_timer = self.create_timer(
                period, self._on_timeout_check, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._cache = []
        self._repeated_at = -1e9                # wall time of the last answer to a repeat
        self._subs = []
        self._trigger_keys = []
        for key, (msg_type, topic, *_) in triggers.items():
            self._trigger_keys.append(key)
            # serialized: the node decodes what its step needs (autoflight_common.codec)
            self._subs.append(self.create_subscription(
                msg_type, topic, partial(self._on_msg, key), qos.STREAM, raw=True))
        self._wait = (None, time.monotonic(), False)   # (stamp waited for, since, logged)
        if self.wait_log_s > 0:
            self._wait_timer = self.create_timer(
                min(1.0, self.wait_log_s / 2), self._on_wait_check,
                clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.add_on_set_parameters_callback(self._on_set_parameters)

    def realtime_latest(self, triggers):
        """The inputs taken as the newest message in real time (not joined by stamp): those of
        an outer loop (OUTER_RATE)."""
        return [k for k, t in triggers.items() if len(t) > 2 and t[2] == OUTER_RATE]

    # -- to be implemented by the node module -------------------------------------------
    def configure(self, params):
        """Validate and apply a nested parameter dict (raise ValueError naming the problem)."""

    def on_step(self, stamp_ns, msgs):
        raise NotImplementedError

    # -- machinery ---------------------------------------------------------------------
    def drop_trigger(self, key):
        """Stop waiting for (and subscribing to) one trigger input, e.g. after initialisation."""
        names = [n for n in self._sync.names if n != key]
        if len(names) == len(self._sync.names) or not names:
            return
        last = self._sync.last_done_ns
        self._sync = StampSync(names, optional=self._sync.optional & set(names),
                               periods={k: p for k, p in self._sync.periods.items() if k in names})
        self._sync.last_done_ns = last
        if self.realtime:
            # its messages are ignored (_take), the subscription stays: a reader destroyed in
            # flight stalls its writer's next publish while the middleware unmatches it (the
            # plant's state: 30 ms, a deadline miss, measured at the inner loop's bumpless start)
            return
        for i, k in enumerate(self._trigger_keys):
            if k == key:
                self.destroy_subscription(self._subs[i])
                del self._subs[i]
                del self._trigger_keys[i]
                break

    def emit(self, publisher, msg):
        """Publish a lockstep output (serialized: ``autoflight_common.codec``; through the
        injected faults) and cache it for repeats."""
        msg = self.faults.publish(publisher, msg, decode_stamp(msg) * 1e-9)
        if msg is not None:
            self._cache.append((publisher, msg))
            if self.floor and self._floor_outputs is None:
                self._floor_emitted.append((publisher, msg))

    def repeat_with_step(self, publisher, msg):
        """Publish ``msg`` again with this step's outputs when its inputs are re-sent (a
        message of this step published by other means than emit)."""
        self._cache.append((publisher, msg))

    def _on_msg(self, key, msg):
        try:
            self._take(key, msg)
        except Exception as e:
            if not stopping(self, e):
                raise

    def _take(self, key, msg):
        if key in self._latest_keys:
            self._latest[key] = msg     # real time: the newest one goes into the next step
            return
        if key not in self._sync.names:
            return          # a dropped trigger's message, taken before its subscription went
        st = decode_stamp(msg)
        if self._grid_ns and st % self._grid_ns:
            return          # not a stamp of this outer loop's grid
        done = self._sync.put(key, st, msg)
        if done is None:
            if self._sync.unreported_stale is not None:     # once: an input of another run
                warn_stale(self, self._sync, self._subs[self._trigger_keys.index(key)])
            self._sync.note_wait(time.monotonic())
            return
        if done == 'repeat':                 # a re-sent input: answer with the same outputs,
            now = time.monotonic()           # once for the inputs re-sent together
            if now - self._repeated_at >= REPEAT_HOLDOFF_S:
                self._repeated_at = now
                for pub, m in self._cache:
                    pub.publish(m)
            return
        self._run_step(done)

    def _run_step(self, done):
        self._cache = []
        self._repeated_at = -1e9
        st = self._sync.last_done_ns
        if self._floor_outputs is not None:
            for pub, msg, offset in self._floor_outputs:
                m = restamp(msg, st + offset)
                pub.publish(m)
                self._cache.append((pub, m))
        else:
            self._floor_emitted = []
            if self._latest_keys:
                if not self._latest_needed <= set(self._latest):
                    return                  # real time: an upstream has not published yet
                done.update(self._latest)
            self.on_step(st, done)
            if self.floor:
                self._floor_outputs = [(pub, msg, decode_stamp(msg) - st)
                                       for pub, msg in self._floor_emitted]
        self._sync.note_wait(time.monotonic())
        if self.realtime:
            collect_in_slack()              # the outputs are out: the node waits for the next

    def _on_timeout_check(self):
        res = self._sync.expire_due(time.monotonic(), self.input_timeout_s, self._max_check_gap_s)
        if res is None:
            return
        done, missing = res
        self.get_logger().warning(f'input(s) {missing} absent for {self.input_timeout_s:g} s: '
                                  'going on without them until they return')
        self._run_step(done)

    def _on_wait_check(self, now=None):
        """Log once per wait (the stamp waited for, or the first input) when it has lasted
        ``wait_log_s``: the inputs there and those missing, with their publisher counts."""
        msg = self.wait_message(time.monotonic() if now is None else now)
        if msg:
            self.get_logger().warning(msg)

    def wait_message(self, now):
        """The wait report due at wall time ``now`` (then marked as said), or None."""
        pend = self._sync.oldest_pending()
        if pend is None and self._sync.last_done_ns is not None:
            self._wait = (None, now, False)      # idle between stamps: nothing is waited for
            return None
        stamp, have = pend if pend is not None else (None, [])
        if stamp != self._wait[0]:
            self._wait = (stamp, now, False)     # a new wait
        _, since, logged = self._wait
        if logged or now - since < self.wait_log_s:
            return None
        self._wait = (stamp, since, True)
        topics = {k: sub for k, sub in zip(self._trigger_keys, self._subs)}
        missing = []
        for k in self._sync.lacking(stamp, have):
            sub = topics.get(k)
            if sub is None:
                missing.append(k)
                continue
            n = sub.get_publisher_count()
            missing.append(f'{k} ({sub.topic_name}: '
                           + ('no publisher)' if n == 0 else f'{n} publisher{"s" if n > 1 else ""})'))
        what = 'the first input' if stamp is None else f'stamp t={stamp * 1e-9:.2f} s'
        return (f'waiting {now - since:.0f} s for {what}: '
                + (f'have {", ".join(have)}; ' if have else 'nothing yet; ')
                + f'missing {", ".join(missing)}')

    def _on_set_parameters(self, params):
        updates = {p.name: p.value for p in params if p.name != 'use_sim_time'}
        if not updates:
            return SetParametersResult(successful=True)
        schema = getattr(self, '_schema', None)
        if schema is not None:
            updates, problems = schema.check(updates)
            if problems:
                return SetParametersResult(successful=False, reason='; '.join(problems))
        candidate = merge_nested(self.params, updates)
        try:
            self.configure(candidate)
        except (ValueError, TypeError, KeyError) as e:
            return SetParametersResult(successful=False, reason=str(e))
        self.params = candidate
        return SetParametersResult(successful=True)


class StepNode(LockstepNode):
    """The generic lockstep node of a registry declaration (``SPEC``: registry.NodeSpec): its
    trigger inputs and outputs with their types and QoS, its rate (an outer loop or not), its
    step class built from the node's parameters; each complete stamp is the step's
    ``on_msgs(stamp_ns, msgs)`` (serialized in, ``[(output, value)]`` out: bytes are published
    as they are, other values as the typed message of ``messages.TYPED_OUTPUTS``).  Inputs the
    step no longer needs (``step.unneeded()``, e.g. after a bumpless start) are dropped."""

    SPEC = None

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if cls.SPEC is not None:
            cls.OUTER = cls.SPEC.outer          # an outer loop: at outer_rate_hz

    def __init__(self, **kwargs):
        spec = self.SPEC
        self.core = None
        super().__init__(spec.name, self._spec_triggers, schema=spec.schema(), **kwargs)
        self._out_topic = {k: o.topic for k, o in spec.outputs_for(self.params).items()}
        self.pubs = {k: messages.create_publisher(self, t) for k, t in self._out_topic.items()}
        self._unneeded = getattr(self.core, 'unneeded', None)
        # the request topics (registry.Request): the step queues each for its next stamp
        for rq in spec.requests:
            t = TOPICS[rq.topic]
            self.create_subscription(messages.topic_type(rq.topic), t.name,
                                     partial(self._on_request_topic, rq.method),
                                     qos.PROFILES[t.qos])

    def _on_request_topic(self, method, msg):
        for key, value in getattr(self.core, method)(msg.data) or ():
            self.pubs[key].publish(value if not isinstance(value, (dict, list)) else
                                   messages.TYPED_OUTPUTS[self._out_topic[key]](0, value))

    def realtime_latest(self, triggers):
        """In real time only the aircraft state is joined by stamp (the plant's stamps trigger
        the step): the plant's outputs, and the sensors' and the navigation's (the state chain
        of ``--sensors``); every other node's output is taken as the newest one."""
        plant = {TOPICS[o.topic].name for n in STATE_CHAIN for o in NODES[n].outputs}
        return [k for k, t in triggers.items() if t[1] not in plant]

    def _spec_triggers(self, params):
        ins, optional = self.SPEC.triggers(params)
        return ({k: (messages.topic_type(i.topic), TOPICS[i.topic].name,
                     OUTER_RATE if i.outer else input_period_ns(self.SPEC, i, params))
                 for k, i in ins.items()}, optional)

    def configure(self, params):
        if self.core is None:
            log = self.get_logger()
            self.core = self.SPEC.step_class()(params, log_error=log.error, log_info=log.info)
        else:
            self.core.configure(params)

    def on_step(self, stamp_ns, m):
        for key, value in self.core.on_msgs(stamp_ns, m):
            if isinstance(value, bytes):
                self.emit(self.pubs[key], value)
            else:
                self.pubs[key].publish(messages.TYPED_OUTPUTS[self._out_topic[key]](stamp_ns, value))
        if self._unneeded is not None:
            for k in self._unneeded():
                if k in self._sync.names:
                    self.drop_trigger(k)


#: message types an observer takes serialized (autoflight_common.codec decodes them)
SERIALIZED_TYPES = ('nav_msgs/msg/Odometry', 'sensor_msgs/msg/JointState', 'sensor_msgs/msg/Imu',
                    'geometry_msgs/msg/Vector3Stamped')


class ObserverNode(Node):
    """The generic node of a registry declaration outside the lockstep (``SPEC.lockstep``
    False, e.g. the ground-station link): it joins nothing and is waited for by nobody.  Each
    message of its ``inputs`` goes to the step's ``on_input(key, value)`` as it comes (the
    bytes of the codec's types, the plain value of the others: ``messages.plain_value``); a
    steady-clock timer of the step's ``poll_period_s`` calls ``on_timer()``; what either returns
    (``[(output, value)]``) is published as the typed message of ``messages.TYPED_OUTPUTS``.
    Its parameters are declared from the step module's SCHEMA, as for every node."""

    SPEC = None

    def __init__(self, **kwargs):
        spec = self.SPEC
        super().__init__(spec.name, **kwargs)
        self.params = declare_schema(self, spec.schema())
        log = self.get_logger()
        self.core = spec.step_class()(self.params, log_error=log.error, log_info=log.info)
        self._out_topic = {o.key: o.topic for o in spec.outputs}
        self.pubs = {k: messages.create_publisher(self, t) for k, t in self._out_topic.items()}
        for i in spec.inputs:
            t = TOPICS[i.topic]
            if t.type in SERIALIZED_TYPES:
                self.create_subscription(messages.topic_type(i.topic), t.name,
                                         partial(self._on_input, i.key), qos.PROFILES[t.qos],
                                         raw=True)
            else:
                self.create_subscription(messages.topic_type(i.topic), t.name,
                                         partial(self._on_typed, i.key), qos.PROFILES[t.qos])
        period = getattr(self.core, 'poll_period_s', None)
        if period:
            self.create_timer(float(period), self._on_timer,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _publish(self, outs):
        for key, value in outs or ():
            self.pubs[key].publish(messages.TYPED_OUTPUTS[self._out_topic[key]](0, value))

    def _on_input(self, key, msg):
        self._publish(self.core.on_input(key, msg))

    def _on_typed(self, key, msg):
        self._publish(self.core.on_input(key, messages.plain_value(msg)))

    def _on_timer(self):
        self._publish(self.core.on_timer())

    def destroy_node(self):
        close = getattr(self.core, 'close', None)
        if close is not None:
            close()
        return super().destroy_node()


def collect_in_slack():
    """Real time: the cyclic garbage collector of a node process whose automatic collection is
    off (:func:`run_node`) runs here, where the node has just published its outputs and waits
    for the next stamp, by the collector's own thresholds (a generation when as many
    allocations, or collections of the one below, have gathered), never in the middle of a
    step."""
    if gc.isenabled():
        return
    c0, c1, c2 = gc.get_count()
    t0, t1, t2 = gc.get_threshold()
    if c0 < t0:
        return
    gc.collect(2 if c1 >= t1 and c2 >= t2 else 1 if c1 >= t1 else 0)


def stopping(node, exc):
    """Whether ``exc``, raised by a publish or take, is the shutdown of ``node``'s context by a
    Ctrl-C / SIGTERM while the callback ran (rcl: "context is invalid" before the Python
    context says so), not an error."""
    return not node.context.ok() or 'context is invalid' in str(exc)


def main_of(node_cls):
    """The ``main()`` of a node module."""
    def main(args=None):
        return run_node(node_cls, args=args, name=node_cls.SPEC.name)
    return main


def make_executor(context=None):
    try:
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=context)
    except ImportError:  # pragma: no cover - older rclpy
        from rclpy.executors import SingleThreadedExecutor
        return SingleThreadedExecutor(context=context)


class Spinner:
    """Runs an executor's callbacks for about ``period_s`` of wall time per :meth:`spin`.

    EventsExecutor.spin_once() runs one callback and returns, so a loop around it costs a
    Python round trip (and the caller's checks) per message; spin_until_future_complete runs
    every callback due in C++ but, while callbacks keep coming, does not return on its time-out.
    A steady-clock timer on ``node`` completes the future of the current :meth:`spin` after
    ``period_s``, so it returns then, busy or idle (and on shutdown)."""

    def __init__(self, executor, node, period_s):
        self.executor = executor
        self.period_s = float(period_s)
        self._future = None
        self._native = hasattr(executor, 'spin_once_until_future_complete')
        if self._native:
            self._timer = node.create_timer(self.period_s, self._tick,
                                            clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _tick(self):
        self.wake()

    def wake(self):
        """End the current :meth:`spin` after the callback that is running (e.g. a sample the
        caller must act on now)."""
        f = self._future
        if f is not None and not f.done():
            f.set()

    def spin(self):
        if not self._native:                     # pragma: no cover - other executors
            self.executor.spin_once(timeout_sec=self.period_s)
            return
        self._future = _Flag()
        self.executor.spin_until_future_complete(self._future, 2.5 * self.period_s)


class _Flag:
    """The least a future needs for spin_until_future_complete (done() is asked after every
    callback: rclpy's Future takes a lock for it, ~15 % of a busy graph's spin)."""
    __slots__ = ('_done', '_callbacks')

    def __init__(self):
        self._done = False
        self._callbacks = []

    def done(self):
        return self._done

    def add_done_callback(self, cb):
        self._callbacks.append(cb)

    def remove_done_callback(self, cb):
        if cb in self._callbacks:
            self._callbacks.remove(cb)

    def set(self):
        self._done = True
        for cb in self._callbacks:
            cb(self)


#: set by the runner that starts a node process (autoflight_bringup.graph) to its own pid: the
#: node then dies with it (SIGTERM, a clean shutdown), however the runner ends
PARENT_PID_ENV = 'AUTOFLIGHT_PARENT_PID'
PR_SET_PDEATHSIG = 1


def die_with_parent(env=None):
    """When ``$AUTOFLIGHT_PARENT_PID`` names this process's parent: ask Linux for SIGTERM when
    the parent dies (prctl PR_SET_PDEATHSIG), then check the parent is still the one that
    started us (it may have died before the prctl).  Returns False when it has died already
    (the node must not start), else True (also where the signal is not available)."""
    want = (os.environ if env is None else env).get(PARENT_PID_ENV, '')
    if not want.strip().isdigit():
        return True
    if sys.platform.startswith('linux'):
        try:
            import ctypes
            libc = ctypes.CDLL(None, use_errno=True)
            if libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0) != 0:
                print(f'warning: prctl(PR_SET_PDEATHSIG): {os.strerror(ctypes.get_errno())}',
                      file=sys.stderr)
        except (OSError, AttributeError) as e:
            print(f'warning: no parent-death signal: {e}', file=sys.stderr)
    return os.getppid() == int(want)


def params_files_of(args):
    """The ``--params-file`` arguments of a ROS command line (after ``--ros-args``)."""
    out, ros = [], False
    for i, a in enumerate(args):
        if a == '--ros-args':
            ros = True
        elif a == '--':
            ros = False
        elif ros and a == '--params-file' and i + 1 < len(args):
            out.append(args[i + 1])
    return out


def check_params_files(args):
    """One line naming each ``--params-file`` that is missing or not valid YAML (None: all
    good): rcl would fail on it with a traceback."""
    problems = []
    for f in params_files_of(args):
        try:
            read_params_file(f)
        except ConfigError as e:
            problems.append(str(e))
    return '; '.join(problems) or None


#: after a shutdown (SIGINT/SIGTERM: rclpy's handlers shut the context down at once) a node
#: process ends within this, even when the middleware hangs in its teardown
STOP_GRACE_S = 6.0


class _StopRequest:
    """SIGINT / SIGTERM as a request the spin loop acts on between two spins (within the
    Spinner's period): the Python handlers replace rclpy's, which also raise KeyboardInterrupt
    in whatever callback runs, where the executor only logs it (a traceback at every Ctrl-C)
    and the node goes on (a node that did not stop was seen once)."""

    def __init__(self):
        self.requested = False

    def install(self):
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._on_signal)

    def _on_signal(self, signum, frame):
        self.requested = True


def _stop_watchdog(context, name, grace_s=STOP_GRACE_S, stop=None):
    """A daemon thread: once ``context`` is shut down (or ``stop`` requested), the process has
    ``grace_s`` to end by itself (destroy the node, shut rclpy down); then it exits (os._exit,
    status 1) with a line on stderr. A node that hangs in the middleware's teardown (seen rarely
    with Fast DDS under load) would otherwise outlive its run and keep its ROS domain busy."""
    import threading

    def watch():
        while context.ok() and not (stop is not None and stop.requested):
            time.sleep(0.1)
        time.sleep(grace_s)
        print(f'{name}: still stopping {grace_s:g} s after the shutdown: exiting',
              file=sys.stderr, flush=True)
        os._exit(1)
    threading.Thread(target=watch, name='stop-watchdog', daemon=True).start()


def run_node(node_factory, args=None, name='node'):
    """main() of a node executable: clear one-line errors, clean shutdown on SIGINT/SIGTERM
    (and on the death of the runner that started it, see :func:`die_with_parent`)."""
    if not die_with_parent():
        print(f'{name}: the process that started it has exited: not starting', file=sys.stderr)
        return 1
    args = args if args is not None else sys.argv
    bad = check_params_files(args)
    if bad:
        print(f'{name}: error: {bad}', file=sys.stderr)
        return 2
    try:
        rclpy.init(args=args)
    except Exception as e:          # rcl's own argument or parameter-file parsing
        first = next((x.strip() for x in str(e).splitlines() if x.strip()), type(e).__name__)
        print(f'{name}: error: cannot start: {first}', file=sys.stderr)
        return 2
    node = None
    code = 0
    stop = _StopRequest()
    stop.install()
    try:
        node = node_factory()
        # what start-up made (modules, the parameters, the middleware's objects) lives as long
        # as the node: out of the cyclic garbage collector's way.  Its first full collection
        # otherwise came ~3 s into a flight and took 20-280 ms in each node process (measured
        # with gc.callbacks), a burst of deadline misses in real time
        gc.collect()
        gc.freeze()
        if getattr(node, 'realtime', False):
            # and in real time at the node's own time only (collect_in_slack after its outputs)
            gc.disable()
        _stop_watchdog(node.context, name, stop=stop)
        executor = make_executor()
        executor.add_node(node)
        # EventsExecutor.spin() busy-waits and ignores SIGINT in these wheels: a Spinner runs
        # the callbacks in C++, idles cheaply and returns at least every 0.2 s (then the
        # loop sees a context shut down by a signal)
        spinner = Spinner(executor, node, 0.2)
        while rclpy.ok(context=node.context) and not stop.requested:
            spinner.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ConfigError, ValueError) as e:
        print(f'{name}: error: {e}', file=sys.stderr)
        code = 2
    except Exception as e:
        print(f'{name}: fatal: {type(e).__name__}: {e}', file=sys.stderr)
        traceback.print_exc(limit=3)
        code = 1
    finally:
        # the teardown below runs in the middleware, which can hang holding the GIL (then the
        # stop watchdog's thread cannot run): faulthandler's own thread, which needs no GIL,
        # ends the process STOP_GRACE_S from now whatever it hangs in (its threads' stacks on
        # stderr, for the report)
        import faulthandler
        faulthandler.dump_traceback_later(STOP_GRACE_S, exit=True)
        if node is not None:
            try:
                node.destroy_node()
            except Exception:
                pass
        rclpy.try_shutdown()
        faulthandler.cancel_dump_traceback_later()
    return code
