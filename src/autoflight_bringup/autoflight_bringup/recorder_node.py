"""The bag recorder: records topics of a running graph into a rosbag2 MCAP bag (``bag.py``).

``autoflight record --out DIR [TOPIC ...]`` or the ``recorder_node`` executable::

    recorder_node --out DIR [--use-sim-time] [TOPIC ...] [--ros-args ...]

* All topics by default (hidden ones excepted, as ``ros2 bag record --all``); the graph is
  re-scanned every ``discovery_period_s`` and new topics are subscribed as they appear.
* Raw (CDR) subscriptions: messages are written as rclpy receives them, never deserialized.
  Each callback drains the subscription queue (``take_message`` until empty), so one executor
  wake-up writes everything that has arrived.
* QoS adapted to the offers (as rosbag2): reliable if every publisher offers reliable, transient
  local if every publisher offers it; a deep KEEP_LAST queue (``queue_depth``, 5000: Fast DDS
  caps a reader's queue at its default ``max_samples`` of 5000 anyway). Nothing is lost as long
  as the recorder never falls more than that many messages behind on a topic (0.5 s at
  10 kHz); it sustains > 20 000 msgs/s on one core.
* Log time: the receive time, i.e. the system clock (ns since the epoch) when the recorder takes
  the message from its queue, as rosbag2 records it by default. With ``--use-sim-time``
  (``use_sim_time_log=True``) the node runs on ``/clock`` and the log time is its sim-time clock
  at receipt (0 before the first ``/clock`` message), as ``ros2 bag record --use-sim-time``.
  ``publish_time`` is the publisher's source timestamp where rmw reports it (every drained
  message), else the log time. (The rmw ``received_timestamp`` is not used: these wheels'
  EventsExecutor cannot call a callback with message info, so the first message of a wake-up
  has none; one clock for all messages keeps the log times of a topic in order.)
* Ctrl-C / SIGTERM: the MCAP file is finished and ``metadata.yaml`` written in ``finally``;
  ``metadata.yaml`` is also rewritten every ``metadata_period_s`` (10 s) while recording (PyYAML
  takes ~50 ms for it: every 2 s that was ~5 % of a recorded flight's CPU).
* In the process of a lockstep supervisor (``autoflight fly``): :meth:`RecorderNode.make_gate`
  makes its ``gate`` (:class:`StampGate`, an ``ack_gate.AckGate``) that the runner adds to the
  supervisor (``Supervisor.add_gate``): a stamp is acknowledged once the bag has it.
"""
import argparse
import importlib
import signal
import sys
import threading
import time

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from autoflight_common.cdr import decode_stamp
from autoflight_common.ros.node_base import make_executor

from . import bag
from .ack_gate import AckGate

DEFAULT_NODE_NAME = 'autoflight_recorder'


def import_message(type_name):
    """The rclpy message class of 'pkg/msg/Type'."""
    package, ns, name = bag.split_type(type_name)
    try:
        return getattr(importlib.import_module(f'{package}.{ns}'), name)
    except (ImportError, AttributeError) as e:
        raise bag.BagError(f'message type {type_name} is not importable: {e}') from None


#: the header stamp [ns] of a serialized message (either byte order): the codec's own reader
header_stamp_ns = decode_stamp


def _policy_name(p):
    return p.name.lower() if hasattr(p, 'name') else str(p).lower()


def qos_from_rclpy(q):
    """bag.Qos of an rclpy QoSProfile (an offered profile from get_publishers_info_by_topic)."""
    return bag.Qos(
        history=_policy_name(q.history), depth=int(q.depth),
        reliability=_policy_name(q.reliability), durability=_policy_name(q.durability),
        deadline_ns=q.deadline.nanoseconds, lifespan_ns=q.lifespan.nanoseconds,
        liveliness=_policy_name(q.liveliness),
        liveliness_lease_duration_ns=q.liveliness_lease_duration.nanoseconds,
        avoid_ros_namespace_conventions=bool(q.avoid_ros_namespace_conventions))


def adapted_qos(offers, depth):
    """The subscription QoS for a set of offered profiles (rosbag2's adapt_request_to_offers)."""
    reliable = bool(offers) and all(q.reliability == ReliabilityPolicy.RELIABLE for q in offers)
    latched = bool(offers) and all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL
                                   for q in offers)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def _is_hidden(topic):
    return any(part.startswith('_') for part in topic.split('/') if part)


class RecorderNode(Node):
    """Records topics into a rosbag2 MCAP bag directory ``out_dir`` (must not exist or be empty).

    ``topics``: names to record (None: all); ``log_topics``: log each topic subscribed at INFO
    (else at DEBUG: ``autoflight fly`` says where it records, in one line). Call :meth:`close`
    (or ``destroy_node``) from the executor's thread or after it has stopped spinning; it drains
    the queues, finishes the MCAP file and writes the final metadata.yaml.
    """

    def __init__(self, topics=None, out_dir='rosbag2', use_sim_time_log=False, *,
                 node_name=DEFAULT_NODE_NAME, discovery_period_s=0.25, metadata_period_s=10.0,
                 queue_depth=5000, include_hidden=False, log_topics=True, **kwargs):
        if use_sim_time_log:
            overrides = list(kwargs.pop('parameter_overrides', None) or [])
            overrides = [p for p in overrides if p.name != 'use_sim_time']
            overrides.append(Parameter('use_sim_time', Parameter.Type.BOOL, True))
            kwargs['parameter_overrides'] = overrides
        writer = bag.BagWriter(out_dir)       # BagError (bad directory) before any ROS entity
        try:
            super().__init__(node_name, **kwargs)
        except BaseException:
            writer.close()
            raise
        self.writer = writer
        self.use_sim_time_log = bool(use_sim_time_log)
        self.wanted = None if not topics else {self.resolve_topic_name(t) for t in topics}
        #: under a namespace (``namespace=``) the recorder of all topics records those under it
        ns = self.get_namespace().rstrip('/')
        self._ns_prefix = ns + '/' if ns else ''
        self.include_hidden = include_hidden
        self.log_topics = bool(log_topics)   # one INFO line per topic (else DEBUG)
        self.queue_depth = int(queue_depth)
        self.out_dir = self.writer.out_dir
        self.subscriptions_by_topic = {}
        self._channels = {}
        self._skipped = set()
        self._closed = False
        #: {topic: newest header stamp [ns] recorded (None: none yet)} of the topics given to
        #: track_stamps(); empty: no stamp is read
        self.newest_stamp = {}
        #: called after each message written (e.g. a lockstep supervisor's withheld ack)
        self.on_written = None
        #: {topic: callable(data)} given each message of the topic once it is written: a
        #: lockstep supervisor in this process joins what the bag has, taking no topic twice
        self.taps = {}
        #: the lockstep supervisor's ack gate of this recorder (:meth:`make_gate`; None: none)
        self.gate = None
        wall = Clock(clock_type=ClockType.STEADY_TIME)   # timers must run without /clock too
        self._discovery_timer = self.create_timer(discovery_period_s, self.discover, clock=wall)
        self._metadata_timer = self.create_timer(metadata_period_s, self._write_metadata,
                                                 clock=wall)
        self.discover()
        self.writer.write_metadata()
        self.get_logger().info(f'recording into {self.out_dir} '
                               f"({'all topics' if self.wanted is None else sorted(self.wanted)})")

    # -- discovery -------------------------------------------------------------------------
    def discover(self):
        """Subscribe to every wanted topic that has a publisher and no subscription yet."""
        if self._closed:
            return
        for topic, types in self.get_topic_names_and_types():
            if topic in self.subscriptions_by_topic or topic in self._skipped:
                continue
            if not self.records(topic):
                continue
            offers = self.get_publishers_info_by_topic(topic)
            if not offers:
                continue              # only subscriptions so far: wait for a publisher
            type_name = offers[0].topic_type
            if len({o.topic_type for o in offers}) > 1:
                self.get_logger().warn(f'{topic} has publishers of several types '
                                       f'{sorted(types)}; recording {type_name}')
            try:
                self._subscribe(topic, type_name, offers)
            except (bag.BagError, OSError) as e:
                self._skipped.add(topic)
                self.get_logger().error(f'not recording {topic}: {e}')

    def _subscribe(self, topic, type_name, offers):
        msg_type = import_message(type_name)
        profiles = [o.qos_profile for o in offers]
        hashes = [str(o.topic_type_hash) for o in offers]
        type_hash = next((h for h in hashes if h.startswith('RIHS')), None)
        cid = self.writer.add_topic(topic, type_name, [qos_from_rclpy(q) for q in profiles],
                                    type_description_hash=type_hash)
        holder = []
        write = self._writer_for(cid, topic)
        sub = self.create_subscription(msg_type, topic,
                                       self._make_callback(cid, msg_type, holder, write),
                                       adapted_qos(profiles, self.queue_depth), raw=True)
        holder.append(sub)
        self.subscriptions_by_topic[topic] = sub
        self._channels[topic] = (cid, msg_type, write)
        log = self.get_logger()
        (log.info if self.log_topics else log.debug)(f'recording {topic} [{type_name}]')

    def _writer_for(self, cid, topic):
        """write(cid, log time, data, publish time): into the bag; the newest header stamp of
        a tracked topic (track_stamps()); then ``on_written()``."""
        writer_write = self.writer.write
        newest = self.newest_stamp
        taps = self.taps

        def write(cid, t, data, pub_t):
            writer_write(cid, t, data, pub_t)
            if topic in newest:
                st = header_stamp_ns(data)
                if newest[topic] is None or st > newest[topic]:
                    newest[topic] = st
            tap = taps.get(topic)
            if tap is not None:
                tap(data)
            if self.on_written is not None:
                self.on_written()
        return write

    def _make_callback(self, cid, msg_type, holder, write):
        now = self.get_clock().now if self.use_sim_time_log else None
        wall = time.time_ns

        # One argument only: the EventsExecutor of these wheels fails on (msg, info) callbacks.
        def on_message(data):
            if self._closed:
                return
            t = now().nanoseconds if now is not None else wall()
            write(cid, t, data, t)
            handle = holder[0].handle
            # drain: everything that has already arrived, in this one executor wake-up
            with handle:
                take = handle.take_message
                while not self._closed:
                    got = take(msg_type, True)
                    if got is None:
                        break
                    t = now().nanoseconds if now is not None else wall()
                    write(cid, t, got[0], got[1].get('source_timestamp') or t)
        return on_message

    def records(self, topic):
        """The recorder subscribes to ``topic`` (a full name) when it has a publisher."""
        if self.wanted is not None:
            return topic in self.wanted
        if self._ns_prefix and not topic.startswith(self._ns_prefix):
            return False
        return self.include_hidden or not _is_hidden(topic)

    def track_stamps(self, topics):
        """Keep the newest header stamp recorded on each of ``topics`` (types that begin with a
        std_msgs/Header) in ``newest_stamp``: a lockstep supervisor can hold its ack of a stamp
        until the bag has it on every topic (nothing it saw is missing from the bag)."""
        for t in topics:
            self.newest_stamp.setdefault(self.resolve_topic_name(t), None)

    def make_gate(self, stamped, required=()):
        """Make :attr:`gate` a :class:`StampGate` of this recorder (and return it): a lockstep
        supervisor in this process (``Supervisor.add_gate``) acknowledges a stamp only once
        the bag has it on each of the ``stamped`` topics it was received on, and, first, every
        ``stamped`` and ``required`` topic has a publisher the recorder has subscribed to."""
        self.gate = StampGate(self, stamped, required)
        return self.gate

    # -- bag -------------------------------------------------------------------------------
    @property
    def message_count(self):
        return self.writer.message_count

    def counts(self):
        """{topic: messages written so far}."""
        return self.writer.counts()

    def _drain(self, sub, cid, msg_type, write):
        """Write every message still queued on a subscription (at close, even after shutdown)."""
        try:
            with sub.handle:
                while True:
                    got = sub.handle.take_message(msg_type, True)
                    if got is None:
                        return
                    t = time.time_ns()
                    if self.use_sim_time_log:
                        t = self.get_clock().now().nanoseconds
                    write(cid, t, got[0], got[1].get('source_timestamp') or t)
        except Exception:
            return

    def _write_metadata(self):
        if not self._closed:
            self.writer.write_metadata()

    def close(self):
        """Stop recording: finish the MCAP file and write metadata.yaml (idempotent)."""
        if self._closed:
            return
        self._closed = True
        for topic, sub in self.subscriptions_by_topic.items():
            self._drain(sub, *self._channels[topic])   # what arrived but was not taken yet
            try:
                self.destroy_subscription(sub)
            except Exception:
                pass
        self.subscriptions_by_topic = {}
        self.writer.close()
        self.get_logger().info(f'bag closed: {self.writer.message_count} messages in '
                               f'{self.out_dir}')

    def destroy_node(self):
        self.close()
        return super().destroy_node()


class StampGate(AckGate):
    """The ack gate (``ack_gate.AckGate``) of a recorder in the supervisor's process
    (:meth:`RecorderNode.make_gate`): nothing the supervisor saw is missing from the bag.

    :meth:`ready` for a stamp: every topic (``stamped`` + ``required``) has a publisher the
    recorder has subscribed to (start-up: all nodes are up; once true it stays so), and the bag
    already has the stamp on each of the topics the supervisor has it on.  A publisher can reach
    the supervisor before it has matched the recorder (at start-up, and for a node restarted
    after a kill): the plant re-sends the stamp and its nodes their answers until the recorder
    has them.  :meth:`bind`: the supervisor's retry after each message the recorder writes."""

    def __init__(self, recorder, stamped, required=()):
        self.recorder = recorder
        stamped = list(stamped)
        self.must = [recorder.resolve_topic_name(t) for t in stamped + list(required)]
        recorder.track_stamps(stamped)
        self._newest = recorder.newest_stamp
        self._matched = False

    def ready(self, stamp_ns, topics):
        if not self._matched:
            subs = self.recorder.subscriptions_by_topic
            self._matched = all(t in subs and subs[t].get_publisher_count() > 0 for t in self.must)
            if not self._matched:
                return False
        newest = self._newest
        for t in topics:
            got = newest.get(t)
            if got is None or got < stamp_ns:
                return False
        return True

    def bind(self, retry):
        self.recorder.on_written = retry


def build_parser(prog='recorder_node'):
    p = argparse.ArgumentParser(prog=prog, description='Record topics into a rosbag2 MCAP bag.')
    p.add_argument('--out', '-o', required=True, help='bag directory to create (must not exist '
                   'or be empty)')
    p.add_argument('--use-sim-time', action='store_true',
                   help='log time from /clock (sim time) instead of the wall receive time')
    p.add_argument('topics', nargs='*', metavar='TOPIC', help='topics to record (default: all)')
    return p


def record_main(argv=None, prog='autoflight record'):
    """``autoflight record --out DIR [--use-sim-time] [TOPIC ...] [--ros-args ...]``.

    Records until SIGINT/SIGTERM; exit codes 0 done, 2 bad input, 1 failure.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args = []
    if '--ros-args' in argv:
        i = argv.index('--ros-args')
        argv, ros_args = argv[:i], argv[i:]
    try:
        args = build_parser(prog).parse_args(argv)
    except SystemExit as e:
        return int(e.code or 0)
    stop = []
    previous = {}
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, lambda *_: stop.append(True))
    context = rclpy.Context()
    rclpy.init(args=[prog] + ros_args, context=context,
               signal_handler_options=SignalHandlerOptions.NO)
    node = None
    code = 0
    executor = None
    try:
        executor = _executor(context)
        node = RecorderNode(args.topics or None, args.out, args.use_sim_time, context=context)
        executor.add_node(node)
        # SIGINT/SIGTERM only set a flag (a KeyboardInterrupt must not land inside a write).
        # EventsExecutor.spin() busy-waits and ignores SIGINT in these wheels: spin_once with a
        # timeout idles cheaply and lets the loop see the flag.
        while not stop and rclpy.ok(context=context):
            executor.spin_once(timeout_sec=0.2)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except bag.BagError as e:
        print(f'{prog}: error: {e}', file=sys.stderr)
        code = 2
    except Exception as e:
        print(f'{prog}: fatal: {type(e).__name__}: {e}', file=sys.stderr)
        code = 1
    finally:
        if node is not None:
            try:
                node.close()
                n = node.message_count
                print(f'{prog}: {n} messages in {node.out_dir}', file=sys.stderr)
            except Exception as e:
                print(f'{prog}: error closing the bag: {e}', file=sys.stderr)
                code = code or 1
            try:
                if executor is not None:
                    executor.remove_node(node)
                node.destroy_node()
            except Exception:
                pass
        if executor is not None:
            try:
                executor.shutdown()
            except Exception:
                pass
        rclpy.try_shutdown(context=context)
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return code


_executor = make_executor


def main(argv=None):
    return record_main(argv, prog='recorder_node')


if __name__ == '__main__':
    raise SystemExit(main())
