"""Start, supervise and stop the autoflight node graph.

``--nodes processes`` runs one OS process per node (``python -m <module>`` of the installed
packages, with ``--ros-args --params-file ...``); ``--nodes single`` instantiates every node in
this process and spins them with one EventsExecutor.  (``--nodes none`` starts no graph: the
experiments run ``headless.py`` instead.)  Either way the calling process hosts a
:class:`Supervisor` node that joins the topics an experiment logs by stamp, and every child is
stopped on exit, error or Ctrl-C (SIGINT, then SIGTERM, then SIGKILL), leaving nothing behind.
A child also dies with this process however it ends, SIGKILL too (``AUTOFLIGHT_PARENT_PID``:
the node arms a parent-death signal, autoflight_common.ros.node_base.die_with_parent).

Each run of :func:`run_graph` has a ROS domain of its own (``domain.py``: a free one locked for
the run, or ``ROS_DOMAIN_ID`` when the user set it, refused when another run holds it), so two
runs on one machine never exchange a message.
"""
import importlib
import os
import signal
import subprocess
import sys
import time
from functools import partial

import rclpy
from rclpy.node import Node
from std_msgs.msg import Header

from autoflight_common.cdr import decode_stamp, encode_header
from autoflight_common.schema import check_files
from autoflight_common.params import load_yaml_file
from autoflight_common.registry import NODES as REGISTRY_NODES, TOPICS as REGISTRY_TOPICS, namespace_of
from autoflight_common.lockstep import CheckGap, StampSync
from autoflight_common.ros.node_base import PARENT_PID_ENV, Spinner, make_executor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

#: node name -> (module, class), from the registry
NODES = {n: (spec.module, spec.cls) for n, spec in REGISTRY_NODES.items()}

#: ``none``: no graph at all, the nodes' step logic chained in one loop (headless.py)
MODES = ('processes', 'single', 'none')
#: the modes that start ROS nodes
GRAPH_MODES = ('processes', 'single')

#: the supervisor acknowledges every complete sample here; the plant waits for it (lockstep)
ACK_TOPIC = REGISTRY_TOPICS['ack'].name

#: the supervisor must never lose a sample: deep reliable queues
LOG_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=2000,
                     reliability=ReliabilityPolicy.RELIABLE)


LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)


from .errors import GraphError  # noqa: E402 - re-exported (ROS-free, for headless.py)
from .ack_gate import AckGate  # noqa: E402 - re-exported: the supervisor's gates
from . import domain as domains  # noqa: E402


class Supervisor(Node):
    """Joins the logged topics by stamp and hands each complete sample to ``on_sample``.
    ``tap``: a recorder in this process (recorder_node.RecorderNode) that feeds the supervisor
    each message of the logged topics once it has written it: the supervisor then has no
    subscription of its own to them (no topic is taken twice in one process), and every stamp
    it joins is in the bag.  :meth:`add_gate`: an ack gate (``ack_gate.AckGate``) that may hold
    the ack of a stamp back."""

    def __init__(self, topics, on_sample, name='autoflight_supervisor', latched=None,
                 optional=(), collect=None, input_timeout_s=1.0, periods=None, tap=None,
                 realtime=False, **kwargs):
        super().__init__(name, **kwargs)
        # periods: the outer loops' topics are on their grid only (StampSync.periods)
        self.sync = StampSync(list(topics), max_pending=4000, optional=optional,
                              periods=periods)
        self.input_timeout_s = input_timeout_s
        #: real time: a stamp is complete when a newer one arrives (with what it has, given the
        #: required topics: nothing waits for a node that skipped a stamp)
        self._required = [k for k in topics if k not in set(optional)] if realtime else None
        self._newest = {k: -1 for k in self._required or ()}
        #: the number of distinct stamps received per topic key (metrics' stamps_received)
        self.received = {}
        #: the stamps of the samples to come per topic key (those of completed samples are
        #: dropped: memory does not grow with the flight)
        self._pending_stamps = {}
        self._topic_of = {key: self.resolve_topic_name(topic) for key, (_, topic) in topics.items()}
        self.stopped = False
        self.on_sample = on_sample
        self.last_sample_wall = time.monotonic()
        self.samples = 0
        self.pub_ack = self.create_publisher(Header, ACK_TOPIC, LOG_QOS)
        #: the ack gates (add_gate), asked in this order
        self.gates = []
        self._pending_ack = None
        # serialized: a sample is decoded once it is complete (autoflight_common.codec)
        if tap is not None:
            for key, (_, topic) in topics.items():
                tap.taps[self.resolve_topic_name(topic)] = partial(self._on_msg, key)
            self._subs = []
        else:
            self._subs = [self.create_subscription(t, topic, partial(self._on_msg, key), LOG_QOS,
                                                   raw=True)
                          for key, (t, topic) in topics.items()]
        #: latest message of each latched topic (planned path, status), not joined by stamp
        self.latest = {}
        for key, (t, topic) in (latched or {}).items():
            self.create_subscription(t, topic, partial(self.latest.__setitem__, key), LATCHED_QOS)
        #: every message of these topics, in order (e.g. the mode transitions)
        self.collected = {}
        for key, (t, topic, qos_) in (collect or {}).items():
            self.collected[key] = []
            self.create_subscription(t, topic, self.collected[key].append, qos_)

    def waiting_for(self):
        """What the oldest incomplete sample lacks, for an error ('' when nothing is pending):
        e.g. ``; t=0.00 s lacks odom (/plant/odom), imu (/plant/imu)``."""
        pend = self.sync.oldest_pending()
        if pend is None:
            return '; no message of any logged topic arrived' if self.sync.last_done_ns is None else ''
        st, have = pend
        lack = [f'{k} ({self._topic_of.get(k, k)})' for k in self.sync.lacking(st, have)]
        return f'; t={st * 1e-9:.2f} s lacks {", ".join(lack)}' if lack else ''

    def _on_msg(self, key, msg):
        st = decode_stamp(msg)
        last = self.sync.last_done_ns
        if last is None or st > last:
            # a stamp of a sample to come; one that arrives after its sample was completed
            # without it (an optional topic expired: a restarted node's first answer) is in no
            # sample, and may reach no other subscriber that has not matched its writer yet
            got = self._pending_stamps.get(key)
            if got is None:
                got = self._pending_stamps[key] = set()
            if st not in got:
                got.add(st)
                self.received[key] = self.received.get(key, 0) + 1
        done = self.sync.put(key, st, msg)
        if done is None:
            if self._required is not None and key in self._newest:
                # real time: a stamp is over when every required topic has gone past it (the
                # recorder hands over each topic's queue at once: not one stamp at a time)
                if st > self._newest[key]:
                    self._newest[key] = st
                    for old_st, slot in self.sync.flush_before(min(self._newest.values()),
                                                               self._required):
                        self._done(slot, old_st)
            self.sync.note_wait(time.monotonic())
            return
        self._done(done, st)

    def _done(self, done, st):
        if isinstance(done, dict):
            self.samples += 1
            self.last_sample_wall = time.monotonic()
            self.on_sample(st, done)
            self.sync.note_wait(time.monotonic())
        # acknowledge the complete sample (again, for a re-sent stamp): the plant steps on.
        # While the gate (the recorder) does not have the stamp yet, the ack waits for it
        # (retry_ack); a stamp that never reaches it is re-sent by the plant.
        topics = [self._topic_of[k] for k, got in self._pending_stamps.items() if st in got]
        for got in self._pending_stamps.values():   # the stamps up to this one are over
            if got and min(got) <= st:
                got.difference_update([s for s in got if s <= st])
        if self.stopped:
            return                              # the run is over: the plant steps no more
        if not self.gates:
            self.pub_ack.publish(encode_header(st, 'supervisor'))
            return
        self._pending_ack = (st, topics)
        self.retry_ack()

    def add_gate(self, gate):
        """Acknowledge a stamp only once ``gate`` (an ``ack_gate.AckGate``) is ready for it, as
        every gate added before it; ``gate.bind(self.retry_ack)``."""
        if not isinstance(gate, AckGate):
            raise TypeError(f'an ack gate has ready(stamp_ns, topics) and bind(retry), got {gate!r}')
        self.gates.append(gate)
        gate.bind(self.retry_ack)

    def ack_ready(self, stamp_ns, topics):
        """Do the gates let the ack of ``stamp_ns`` (received on ``topics``) through?"""
        return all(g.ready(stamp_ns, topics) for g in self.gates)

    def retry_ack(self):
        """Publish the withheld ack once the gates let it through (called again by a gate,
        e.g. after the recorder has written a message, and by the runner's loop)."""
        pending = self._pending_ack
        if pending is None or self.stopped:
            return
        st, topics = pending
        if self.ack_ready(st, topics):
            self._pending_ack = None
            self.pub_ack.publish(encode_header(st, 'supervisor'))

    def check_timeouts(self):
        """Complete a sample without the optional topics that stayed away (a dead node)."""
        now = time.monotonic()
        if self._required is not None and now - self.last_sample_wall > 0.5:
            # real time: nothing newer comes (the plant's last stamp, or a pause): what is
            # pending is complete
            for old_st, slot in self.sync.flush_before(float('inf'), self._required):
                self._done(slot, old_st)
            return
        res = self.sync.expire_due(now, self.input_timeout_s)
        if res is not None:
            self._done(res[0], self.sync.last_done_ns)

    def matched(self):
        return all(s.get_publisher_count() > 0 for s in self._subs)


def child_env(extra=None):
    env = dict(os.environ)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env['PYTHONUNBUFFERED'] = '1'
    if extra:
        env.update(extra)
    return env


class Graph:
    """The nodes of one run.  ``domain``: the ROS domain of the node processes (None: this
    process's environment's); ``keep_fds``: descriptors they inherit (the domain's lock, so it
    stays taken while any of them lives)."""

    def __init__(self, node_names, params_files, mode='processes', log_dir=None, domain=None,
                 keep_fds=(), namespace='', nice=None, rt_priority=None):
        if mode not in GRAPH_MODES:
            raise ValueError(f'--nodes must be one of {GRAPH_MODES} to start a graph, got {mode!r}')
        unknown = [n for n in node_names if n not in NODES]
        if unknown:
            raise ValueError(f'unknown node(s) {unknown}')
        self.node_names = list(node_names)
        self.params_files = [str(p) for p in params_files]
        check_files(self.params_files, self.node_names)      # every problem, before any node
        self.mode = mode
        self.log_dir = log_dir
        self.domain = domain
        self.keep_fds = tuple(keep_fds)
        self.namespace = namespace_of(namespace)
        #: node -> nice value of its process (real time: the outer loops yield the cores to the
        #: plant and the inner loop, whose round trip is the deadline; rate-monotonic)
        self.nice = dict(nice or {})
        #: node -> SCHED_FIFO priority of its process (real time: the deadline's path, the plant
        #: and the inner loop, preempts everything else on the cores, as ros2_control's loop);
        #: where the OS refuses it (no CAP_SYS_NICE, ``ulimit -r`` 0) the node keeps its nice
        #: value and :attr:`rt_refused` says why
        self.rt_priority = dict(rt_priority or {})
        self.rt_refused = None
        self.rt_granted = []
        self._ns_dir = None
        if self.namespace:
            self.params_files = self._namespaced_files(self.params_files)
        self.procs = {}
        self.nodes = {}
        self._logs = []

    def _namespaced_files(self, files):
        """Copies of the parameter files whose node sections name the nodes in the namespace
        (a ROS parameter file's ``plant_sim_node:`` is the node of the root namespace)."""
        import tempfile
        import yaml
        self._ns_dir = tempfile.TemporaryDirectory(prefix='autoflight-ns-')
        out = []
        for i, f in enumerate(files):
            data = load_yaml_file(f) or {}
            data = {(k if str(k).startswith('/') else f'{self.namespace}/{k}'): v
                    for k, v in data.items()}
            path = os.path.join(self._ns_dir.name, f'{i}_{os.path.basename(f)}')
            with open(path, 'w') as fh:
                yaml.safe_dump(data, fh, sort_keys=False)
            out.append(path)
        return out

    def ros_args(self, name):
        args = ['--ros-args', '-r', f'__node:={name}']
        if self.namespace:          # the graph's topics, and its simulated clock, under it
            args += ['-r', f'__ns:={self.namespace}', '-r', f'/clock:={self.namespace}/clock']
        for f in self.params_files:
            args += ['--params-file', f]
        return args

    def start(self, executor=None, context=None):
        self._executor, self._context = executor, context
        for name in self.node_names:
            self.start_node(name)

    def start_node(self, name):
        """Start one node (again, after a kill)."""
        if self.mode == 'processes':
            module = NODES[name][0]
            out = subprocess.DEVNULL
            if self.log_dir is not None:
                os.makedirs(self.log_dir, exist_ok=True)
                out = open(os.path.join(self.log_dir, f'{name}.log'), 'a')
                self._logs.append(out)
            # its own session (Ctrl-C reaches this process only, which stops the nodes in
            # order), but it dies with this process: PARENT_PID_ENV (node_base.die_with_parent)
            extra = {PARENT_PID_ENV: str(os.getpid())}
            if self.domain is not None:
                extra['ROS_DOMAIN_ID'] = str(self.domain)
            self.procs[name] = subprocess.Popen(
                [sys.executable, '-m', module] + self.ros_args(name),
                stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                env=child_env(extra), start_new_session=True, pass_fds=self.keep_fds)
            # set before the child has started any thread (its interpreter is still
            # starting): the middleware's threads it creates later inherit the policy
            if self.rt_priority.get(name) and self.rt_refused is None:
                try:
                    os.sched_setscheduler(self.procs[name].pid, os.SCHED_FIFO,
                                          os.sched_param(int(self.rt_priority[name])))
                    if name not in self.rt_granted:
                        self.rt_granted.append(name)
                    return
                except OSError as e:
                    self.rt_refused = f'{e.strerror or e}'
            if self.nice.get(name):
                try:
                    os.setpriority(os.PRIO_PROCESS, self.procs[name].pid, int(self.nice[name]))
                except OSError:
                    pass                        # not permitted here: the default priority
        else:
            module, cls = NODES[name]
            node_cls = getattr(importlib.import_module(module), cls)
            node = node_cls(cli_args=self.ros_args(name), context=self._context)
            self.nodes[name] = node
            self._executor.add_node(node)

    def kill_node(self, name):
        """Stop one node now (fault injection): SIGTERM to its process, or destroy it in this
        process; a clean stop, so nothing is left in /dev/shm."""
        if self.mode == 'processes':
            p = self.procs.pop(name, None)
            if p is None:
                return
            try:
                os.killpg(p.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
            try:
                p.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(timeout=3.0)
        else:
            node = self.nodes.pop(name, None)
            if node is not None:
                self._executor.remove_node(node)
                node.destroy_node()

    def dead(self):
        """Names of child processes that have exited (processes mode)."""
        return [n for n, p in self.procs.items() if p.poll() is not None]

    def log_tail(self, name, lines=8):
        if self.log_dir is None:
            return ''
        try:
            with open(os.path.join(self.log_dir, f'{name}.log')) as f:
                return ''.join(f.readlines()[-lines:])
        except OSError:
            return ''

    def stop(self, executor=None, timeout_s=8.0):
        for p in self.procs.values():
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGINT)
                except ProcessLookupError:
                    pass
        deadline = time.monotonic() + timeout_s
        for sig in (signal.SIGTERM, signal.SIGKILL):
            for p in self.procs.values():
                try:
                    p.wait(timeout=max(0.0, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    try:
                        os.killpg(p.pid, sig)
                    except ProcessLookupError:
                        pass
            deadline = time.monotonic() + 3.0
        for p in self.procs.values():
            try:
                p.wait(timeout=3.0)
            except subprocess.TimeoutExpired:
                pass
        for name, node in self.nodes.items():
            if executor is not None:
                executor.remove_node(node)
            node.destroy_node()
        self.nodes = {}
        for f in self._logs:
            f.close()
        self._logs = []
        if self._ns_dir is not None:
            self._ns_dir.cleanup()
            self._ns_dir = None


class EventGate(AckGate):
    """The ack gate of fault injection: a kill or restart happens at its stamp exactly, so the
    sample of that stamp is not acknowledged (the lockstep plant waits) until the runner's loop
    has done it (and retries the ack).  ``kills`` [(node, t_s, t_restart_s)] and ``restarts``
    [(t_s, node)]: the runner's lists of the events to come, which it empties."""

    def __init__(self, kills, restarts, spinner):
        self.kills, self.restarts, self.spinner = kills, restarts, spinner

    def next_event_ns(self):
        ts = [k[1] for k in self.kills] + [r[0] for r in self.restarts]
        return int(round(min(ts) * 1e9)) if ts else None

    def ready(self, stamp_ns, topics):
        ne = self.next_event_ns()
        if ne is not None and stamp_ns >= ne - 1000:
            self.spinner.wake()                 # the loop does the event now
            return False
        return True


#: the key of ``nice`` (run_graph) for the runner's own process: its recorder and supervisor
RUNNER = 'autoflight'


def _renice_threads(value):
    """Set the nice value of every thread of this process (Linux: nice is per thread, a DDS
    thread keeps the value it was created with); returns the previous one (None: unchanged)."""
    if value is None:
        return None
    try:
        old = os.getpriority(os.PRIO_PROCESS, 0)
        for tid in os.listdir('/proc/self/task'):
            try:
                os.setpriority(os.PRIO_PROCESS, int(tid), int(value))
            except OSError:
                pass                        # not permitted (lower than now) or gone
        return old
    except OSError:
        return None


def run_graph(node_names, params_files, topics, on_sample, done, mode='processes',
              log_dir=None, stall_timeout_s=60.0, start_timeout_s=60.0, args=None,
              latched=None, on_finish=None, extra_nodes=(), optional=(), collect=None,
              kills=(), on_event=None, periods=None, namespace='', nice=None, realtime=False,
              rt_priority=None):
    """Run a graph until ``done()`` is true; returns (samples, wall_time_s).

    ``topics``/``on_sample`` feed the supervisor (``optional`` topics may stay away: a sample
    is completed without them after a wall-clock time-out); ``collect`` topics are kept in
    full (``sup.collected``).  ``extra_nodes``: factories ``f(context)`` of nodes spun in this
    process (the recorder); the ``gate`` of one (an ``ack_gate.AckGate``, e.g.
    ``RecorderNode.gate``) is added to the supervisor (``Supervisor.add_gate``).  ``kills``:
    [(node, t_s, t_restart_s or None)] stop a node at sim time t_s and start it again at
    t_restart_s (fault injection, :class:`EventGate`); ``on_event(dict)`` is told of each.
    Raises GraphError when a node dies unexpectedly or the lockstep stalls,
    KeyboardInterrupt propagates after everything is stopped.  The run has a ROS domain of its
    own (printed on stderr): ``ROS_DOMAIN_ID`` when set, else a free one of domain.DOMAINS;
    domain.DomainError (a ValueError: exit 2) when it is another autoflight run's.
    """
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')  # as for the children
    ns = namespace_of(namespace)
    lock = domains.acquire_for_run(namespace=ns)
    try:
        print(f'autoflight: ROS domain {lock.domain} (ROS_DOMAIN_ID={lock.domain} to look at this '
              'graph)' + (f', namespace {ns}' if ns else ''), file=sys.stderr, flush=True)
        return _run_graph(lock.domain, lock.fds, node_names, params_files, topics, on_sample,
                          done, mode, log_dir, stall_timeout_s, start_timeout_s, args, latched,
                          on_finish, extra_nodes, optional, collect, kills, on_event, periods, ns,
                          nice, realtime, rt_priority)
    finally:
        lock.release()


def _run_graph(domain_id, lock_fds, node_names, params_files, topics, on_sample, done, mode,
               log_dir, stall_timeout_s, start_timeout_s, args, latched, on_finish, extra_nodes,
               optional, collect, kills, on_event, periods=None, ns='', nice=None,
               realtime=False, rt_priority=None):
    context = rclpy.Context()
    rclpy.init(args=args or [], context=context, domain_id=domain_id)
    executor = make_executor_for(context)
    graph = Graph(node_names, params_files, mode, log_dir, domain=domain_id, keep_fds=lock_fds,
                  namespace=ns, nice=nice, rt_priority=rt_priority if mode == 'processes' else None)
    sup = None
    reniced = None
    extras = []
    t0 = time.monotonic()
    try:
        for factory in extra_nodes or ():          # e.g. the recorder, in this process
            node = factory(context)
            extras.append(node)
            executor.add_node(node)
        # a recorder of every logged topic feeds the supervisor (its subscriptions, once)
        tap = next((n for n in extras if hasattr(n, 'taps') and getattr(n, 'records', None)
                    and all(n.records(n.resolve_topic_name(t)) for _, t in topics.values())), None)
        sup = Supervisor(topics, on_sample, latched=latched, optional=optional, collect=collect,
                         periods=periods, tap=tap, context=context, namespace=ns or None,
                         realtime=realtime)
        executor.add_node(sup)
        spinner = Spinner(executor, sup, 0.02)
        pending_kills = sorted(kills, key=lambda k: k[1])
        restarts = []
        if pending_kills:
            # asked first: a stamp held for its event is not asked of the recorder
            sup.add_gate(EventGate(pending_kills, restarts, spinner))
        for node in extras:                 # e.g. the recorder's (recorder_node.StampGate)
            if getattr(node, 'gate', None) is not None:
                sup.add_gate(node.gate)
        graph.start(executor=executor, context=context)
        if graph.rt_priority:
            prio = sorted(set(graph.rt_priority.values()))
            print('autoflight: real-time scheduling: ' + (
                f'{", ".join(graph.rt_granted)} at SCHED_FIFO {"/".join(map(str, prio))}'
                if graph.rt_refused is None else
                f'SCHED_FIFO refused ({graph.rt_refused}: needs root, CAP_SYS_NICE or an '
                '"ulimit -r" above 0), the nice values instead'), file=sys.stderr, flush=True)
        # the runner's own threads (recorder, supervisor, DDS) after the nodes it started,
        # e.g. yielding to the plant and the inner loop in real time (key RUNNER of ``nice``)
        reniced = _renice_threads(graph.nice.get(RUNNER)) if mode == 'processes' else None
        started = False
        next_check = 0.0
        loop_gap = CheckGap(1.0)
        loop_gap.late(time.monotonic(), cpu_s=time.process_time())
        while True:
            spinner.spin()                    # ~20 ms of callbacks (in C++), then the checks
            now = time.monotonic()
            # (a loop late because this process was busy, e.g. flooded with messages, is no
            # excuse: the time-outs below go on)
            gap = loop_gap.late(now, cpu_s=time.process_time())
            if gap:     # this process was not running (suspended, starved of CPU): not a stall
                sup.last_sample_wall += gap
                t0 += gap
            sup.check_timeouts()
            t_sim = (sup.sync.last_done_ns or 0) * 1e-9
            while pending_kills and t_sim >= pending_kills[0][1] - 1e-9:
                name, t_k, t_r = pending_kills.pop(0)
                graph.kill_node(name)
                if on_event:
                    on_event({'t_s': t_sim, 'event': 'killed', 'node': name})
                if t_r is not None:
                    restarts.append((t_r, name))
                    restarts.sort()
            while restarts and t_sim >= restarts[0][0] - 1e-9:
                _, name = restarts.pop(0)
                graph.start_node(name)
                if on_event:
                    on_event({'t_s': t_sim, 'event': 'restarted', 'node': name})
            if kills:
                sup.retry_ack()                 # the held stamp goes on (after its events)
            if now < next_check:
                continue
            next_check = now + 0.05
            if done():
                # no more acks (the lockstep plant stops), then let every subscriber in this
                # process (the recorder) take what is still on its way
                sup.stopped = True
                t_drain = time.monotonic() + 0.5
                while time.monotonic() < t_drain:
                    executor.spin_once(timeout_sec=0.05)
                break
            dead = graph.dead()
            if dead:
                name = dead[0]
                raise GraphError(f'{name} exited with code {graph.procs[name].returncode}: '
                                 + graph.log_tail(name).strip().replace('\n', ' | '))
            if sup.samples == 0:
                if now - t0 > start_timeout_s:
                    raise GraphError(f'the graph did not start within {start_timeout_s:.0f} s '
                                     '(no complete sample reached the supervisor'
                                     f'{sup.waiting_for()})')
            else:
                started = True
            if started and now - sup.last_sample_wall > stall_timeout_s:
                raise GraphError(f'the lockstep stalled: no sample for {stall_timeout_s:.0f} s'
                                 + sup.waiting_for())
        return sup.samples, time.monotonic() - t0
    finally:
        if reniced is not None:
            _renice_threads(reniced)                  # back, where permitted
        if sup is not None:
            sup.stopped = True                        # no ack from the recorder's last drain
        if on_finish is not None and sup is not None:
            on_finish(sup)
        graph.stop(executor)
        for node in extras:
            if hasattr(node, 'taps'):
                node.taps.clear()                     # the run is over for the supervisor
            executor.remove_node(node)
            node.destroy_node()                       # the recorder drains and closes its bag
        if sup is not None:
            executor.remove_node(sup)
            sup.destroy_node()
        try:
            executor.shutdown()
        except Exception:
            pass
        rclpy.try_shutdown(context=context)


#: the EventsExecutor of a context (node_base.make_executor)
make_executor_for = make_executor
