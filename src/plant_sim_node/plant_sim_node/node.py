"""plant_sim_node: the thin ROS 2 wrapper of the 6-DOF plant (core in dynamics.py, per-step
logic in step.py, shared with the headless loop).

Lockstep: publishes the state stamped t_k (and /clock), waits for /actuator_cmd stamped t_k,
integrates one step, publishes t_k+1. Re-sends the state if the command does not come within
``resend_timeout_s`` (wall time), so a lost message or a late joiner never deadlocks the graph.
"""
import math
import time
from array import array

from functools import partial

import json

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from std_msgs.msg import Header
from rosgraph_msgs.msg import Clock
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu, JointState, NavSatFix

from autoflight_common.geodesy import LocalFrame
from autoflight_common.lockstep import CheckGap, Decimator
from autoflight_common.params import ConfigError, get, num
from autoflight_common.registry import TOPICS
from autoflight_common.ros import qos
from autoflight_common import codec
from autoflight_common.codec import NED_FRAME
from autoflight_common.ros.node_base import collect_in_slack, declare_schema, run_node, stopping
from autoflight_common.ros.time import ns_to_stamp, stamp_to_ns

from autoflight_common.faults import FaultSchedule
from autoflight_common.ros.faults import FaultFilter

from .step import SCHEMA, PlantSimStep

#: registry key -> (relative) topic name
T = {k: t.name for k, t in TOPICS.items()}


#: the lockstep watchdog's period, and the gap between two of its calls that means the process
#: was not running (then the command time-out and the re-send start again)
TIMER_PERIOD_S = 0.02
TIMER_STARVED_S = 0.25
#: real time: answers in a row within the period before the wall clock starts (_on_cmd)
RT_WARMUP_STEPS = 10
#: real time: the longest wait for min_state_subscribers before the plant starts anyway
RT_START_WAIT_S = 20.0


class PlantSimNode(Node):
    def __init__(self, **kwargs):
        super().__init__('plant_sim_node', **kwargs)
        p = declare_schema(self, SCHEMA)
        D = SCHEMA.default
        self.core = PlantSimStep(p, log_error=lambda m: self.get_logger().error(m))
        self.plant = self.core.plant
        self.trim = self.core.trim
        self.resend_timeout_s = num(p, 'resend_timeout_s', D('resend_timeout_s'))
        # lockstep: once commands have come, a command missing this long after its state was
        # first published (wall time: the inner loop died) is a fault: the actuators hold the
        # last command and the plant steps on without waiting for one until commands come back
        self.command_timeout_s = num(p, 'command_timeout_s', D('command_timeout_s'))
        self._cmd_absent = False
        self._stamp_pub = (None, 0.0)         # (stamp, wall time it was first published)
        self.faults = FaultFilter(FaultSchedule.from_param(get(p, 'faults', D('faults')) or '', 'plant_sim_node'))
        self._got_cmd = False
        self._last_cmd_ns = None              # stamp of the last command taken
        self._foreign_cmd = False             # a command of another run was seen (said once)
        self._dropped = False
        self.command_timeouts = 0
        self.min_state_subscribers = int(num(p, 'min_state_subscribers', D('min_state_subscribers')))
        # not started, or waiting for one stamp's command/acks, this long (wall time): say
        # once what is missing (0: never)
        self.wait_log_s = num(p, 'wait_log_s', D('wait_log_s'))
        self._t_created = time.monotonic()
        self._start_logged = False
        self._wait_logged_ns = None
        self.origin = LocalFrame(*self.core.origin_deg, 0.0)
        self.started = False
        self.last_pub_wall = 0.0

        self.pub_clock = self.create_publisher(Clock, T['clock'], qos.CLOCK)
        # /clock at this rate of simulated time (0: every step).  The lockstep runs on the
        # messages' stamps, not on /clock; every use_sim_time node takes each /clock message in
        # a Python callback, which costs ~20 % of a single-process graph's step at 100 Hz
        clock_rate_hz = num(p, 'clock_rate_hz', D('clock_rate_hz'))
        if not (math.isfinite(clock_rate_hz) and clock_rate_hz >= 0.0):
            raise ConfigError(f'parameter clock_rate_hz must be >= 0 (0: every step), got {clock_rate_hz}')
        self._clock_due = Decimator(clock_rate_hz).due if clock_rate_hz > 0.0 else (lambda ns: True)
        self.pub_odom = self.create_publisher(Odometry, T['odom'], qos.STREAM)
        self.pub_imu = self.create_publisher(Imu, T['imu'], qos.STREAM)
        self.pub_air = self.create_publisher(JointState, T['air'], qos.STREAM)
        self.pub_act = self.create_publisher(JointState, T['act'], qos.STREAM)
        self.pub_fix = self.create_publisher(NavSatFix, T['fix'], qos.STREAM)
        self.pub_wind = self.create_publisher(Vector3Stamped, T['wind'], qos.STREAM)
        self.sub_cmd = self.create_subscription(JointState, T['actuator_cmd'], self._on_cmd, qos.STREAM,
                                                raw=True)
        # further stamped acknowledgements the plant waits for before it steps (e.g. the
        # autoflight supervisor's /autoflight/ack, so that no sample of a run is lost)
        wait = get(p, 'wait_for_acks', []) or []
        if isinstance(wait, str) or not all(isinstance(w, str) for w in wait):
            raise ConfigError('parameter wait_for_acks must be a list of topic names')
        self.ack_topics = [w for w in wait if w]
        self.acks = {}
        self.pending_cmd = None
        self._ack_subs = [self.create_subscription(Header, w, partial(self._on_ack, w), qos.STREAM,
                                                   raw=True)
                          for w in self.ack_topics]
        self.clock_mode = str(get(p, 'clock', D('clock')))
        if self.clock_mode not in ('lockstep', 'realtime'):
            raise ConfigError(f"parameter clock must be lockstep or realtime, got {self.clock_mode!r}")
        self.realtime = self.clock_mode == 'realtime'     # (also run_node's: the GC in the slack)
        if self.realtime:
            # the plant steps on the wall clock at its rate and never waits: the latest command
            # answering the last published state is applied, otherwise it is a deadline miss
            self.ack_topics = []
            self.timing = RealtimeStats()
            self.pub_timing = self.create_publisher(DiagnosticArray, T['timing'], qos.LATCHED)
            self._rt_timer = None
            self._rt_cmd = None
            self._rt_warm = 0
            self._rt_slow = self._rt_report = False
            self._rt_epoch = self._rt_missed = None
        self._timer_gap = CheckGap(TIMER_STARVED_S)
        self.timer = self.create_timer(TIMER_PERIOD_S, self._on_timer)
        self.get_logger().info(self.core.trim_summary() + f' ({self.clock_mode} clock)')

    @property
    def k(self):
        return self.core.k

    @property
    def finished(self):
        return self.core.finished

    @property
    def stamp_ns(self):
        return self.core.stamp_ns

    def _pub(self, pub, msg, t_s):
        """Publish through the injected faults; False when the message was dropped."""
        return self.faults.publish(pub, msg, t_s) is not None

    def _publish_state(self):
        """:meth:`_publish_state_now`; a publisher whose context a Ctrl-C / SIGTERM has just
        shut down (the callback ran on) raises: stopping, not an error (no traceback)."""
        try:
            self._publish_state_now()
        except Exception as e:
            if not stopping(self, e):
                raise

    def _publish_state_now(self):
        """Publish the state of the current stamp; while injected faults drop every state
        output nothing can answer it, so the plant steps on (holding the last command)."""
        while True:
            t_pub = time.monotonic()
            ns = self.stamp_ns
            st = ns_to_stamp(ns)
            t = ns * 1e-9
            if self._clock_due(ns):
                self.pub_clock.publish(Clock(clock=st))  # the simulation's clock never stops
            pubs = {'odom': self.pub_odom, 'imu': self.pub_imu, 'air': self.pub_air,
                    'act': self.pub_act}
            sent = [self._pub(pubs[k], msg, t) for k, msg in self.core.output_msgs()]
            if self.core.slow_due():                   # viewers' topics at 10 Hz
                if self.realtime and self._rt_timer is not None:
                    self._rt_slow = True               # in the slack after the answer
                else:
                    self._publish_slow()
            self.last_pub_wall = t_pub
            if self._stamp_pub[0] != ns:
                self._stamp_pub = (ns, t_pub)
            self._dropped = not any(sent)
            if not self._dropped or self.finished or self.realtime:
                return
            self.core.step(None)

    def _publish_slow(self):
        """The viewers' topics (wind, fix) of the current state."""
        ns = self.stamp_ns
        state, _, wind_ned, _ = self.core.outputs()
        self._pub(self.pub_wind, codec.vector3_to_cdr(ns, NED_FRAME, wind_ned), ns * 1e-9)
        self._publish_fix(ns_to_stamp(ns), state)

    def _publish_fix(self, st, state):
        fix = NavSatFix()
        fix.header.stamp = st
        fix.header.frame_id = 'base_link_frd'
        lat, lon, _ = self.origin.to_geodetic(float(state.pos_ned[0]), float(state.pos_ned[1]), 0.0)
        fix.latitude, fix.longitude, fix.altitude = float(lat), float(lon), state.alt_m
        fix.position_covariance_type = NavSatFix.COVARIANCE_TYPE_UNKNOWN
        self._pub(self.pub_fix, fix, stamp_to_ns(st) * 1e-9)

    def _on_timer(self):
        if self.finished:
            return
        if not self.started:
            n_subs = self.pub_odom.get_subscription_count()
            if ((n_subs >= self.min_state_subscribers or self._rt_start_anyway(n_subs))
                    and self.count_publishers(T['actuator_cmd']) >= 1
                    and all(self.count_publishers(w) >= 1 for w in self.ack_topics)):
                self.started = True
                self._publish_state()
                # real time: the wall clock starts when the loop is closed and warm (_on_cmd):
                # until then the state is re-sent as in lockstep
            elif not self._start_logged and self.wait_log_s > 0 \
                    and time.monotonic() - self._t_created >= self.wait_log_s:
                self._start_logged = True
                self.get_logger().warning(
                    f'not started after {time.monotonic() - self._t_created:.0f} s: waiting for '
                    + '; '.join(self.start_missing()))
            return
        if self.realtime and self._rt_timer is not None:
            return
        now = time.monotonic()
        if self._timer_gap.late(now):
            # the process was not running: the command may be waiting in its queue, not a dead
            # inner loop; the wait starts again
            self.last_pub_wall = now
            self._stamp_pub = (self._stamp_pub[0], now)
            return
        waited = now - self.last_pub_wall
        waited_cmd = now - self._stamp_pub[1]     # re-sends do not restart the command's wait
        if self._got_cmd and not self._cmd_absent and self.command_timeout_s > 0 \
                and waited_cmd > self.command_timeout_s and self.pending_cmd is None:
            self.command_timeouts += 1
            self._cmd_absent = True
            self.get_logger().warning(
                f'no /actuator_cmd for {waited_cmd:.1f} s at t={self.stamp_ns * 1e-9:.2f} s: '
                'holding the last command and stepping on until commands come back')
            self._try_step()
        elif waited > self.resend_timeout_s:
            self._publish_state()          # the command for this stamp did not come: re-send
        if 0 < self.wait_log_s <= now - self._stamp_pub[1] \
                and self._wait_logged_ns != self.stamp_ns:
            missing = self.step_missing()          # once per stamp
            if missing:
                self._wait_logged_ns = self.stamp_ns
                self.get_logger().warning(
                    f'waiting {now - self._stamp_pub[1]:.0f} s at t={self.stamp_ns * 1e-9:.2f} s '
                    f'(the state is re-sent every {self.resend_timeout_s:g} s) for '
                    + '; '.join(missing))

    def _rt_start_anyway(self, n_subs):
        """Real time: the plant waits for every subscriber of its state it was told of
        (``min_state_subscribers``: a reader matched in flight stalls the state's publication
        ~0.33 s, measured); after RT_START_WAIT_S with fewer it starts, saying so."""
        if not self.realtime or n_subs < 1 \
                or time.monotonic() - self._t_created < RT_START_WAIT_S:
            return False
        self.get_logger().warning(
            f'starting with {n_subs} of min_state_subscribers {self.min_state_subscribers} '
            f'subscribers of /plant/odom after {RT_START_WAIT_S:g} s: a node that joins later '
            'stalls the real-time loop when it is matched')
        return True

    def _publisher_text(self, topic):
        n = self.count_publishers(topic)
        return f'{self.resolve_topic_name(topic)}: ' + (
            'no publisher' if n == 0 else f'{n} publisher{"s" if n > 1 else ""}')

    def start_missing(self):
        """What the start condition lacks: state subscribers, the /actuator_cmd publisher,
        the ack publishers."""
        out = []
        n = self.pub_odom.get_subscription_count()
        if n < self.min_state_subscribers:
            out.append(f'a subscriber of /plant/odom ({n} of min_state_subscribers '
                       f'{self.min_state_subscribers})')
        if self.count_publishers(T['actuator_cmd']) < 1:
            out.append('a publisher of /actuator_cmd (the inner loop: no publisher)')
        for w in self.ack_topics:
            if self.count_publishers(w) < 1:
                out.append(f'a publisher of the ack {w} (wait_for_acks: no publisher)')
        return out

    def step_missing(self):
        """What the current stamp's step waits for: the command, the acks."""
        out = []
        if self.pending_cmd is None and not self._cmd_absent:
            out.append(f'the command ({self._publisher_text(T["actuator_cmd"])})')
        for w in self.ack_topics:
            if not self.acks.get(w):
                out.append(f'the ack ({self._publisher_text(w)})')
        return out

    def _on_cmd(self, msg):
        if self.realtime:
            st = codec.decode_stamp(msg)
            if self._rt_timer is not None and self._rt_missed is not None \
                    and st == self._rt_missed[0]:
                # the answer to a missed state, late: how late (the miss's diagnosis)
                self.timing.late(self._rt_missed[1], time.monotonic() - self._rt_missed[2])
                self._rt_missed = None
                return
            if self.started and st == self.stamp_ns and self._rt_cmd is None:
                latency = time.monotonic() - self.last_pub_wall
                if self._rt_timer is not None:
                    self._rt_cmd = msg
                    self.timing.answered(latency)
                    self._rt_slack()
                    return
                # the warm-up: stepped on each answer until RT_WARMUP_STEPS answers in a row came
                # within the period (the graph is discovered, every input flows), then the wall
                # clock starts; what a graph still being discovered does is not a deadline miss
                self._rt_warm = self._rt_warm + 1 if latency < self.core.dt else 0
                if self._rt_warm >= RT_WARMUP_STEPS:
                    self._rt_cmd = msg
                    self._rt_timer = self.create_timer(self.core.dt, self._on_realtime_tick)
                else:
                    self.core.step_msg(msg)
                    self._publish_state()
            return
        st = codec.decode_stamp(msg)
        if not self.started or self.finished or st != self.stamp_ns:
            if self.started and not self.finished and not self._foreign_cmd and (
                    st > self.stamp_ns or (self._last_cmd_ns is not None and st < self._last_cmd_ns)):
                # a command for a state not yet published, or older than the last one taken (its
                # re-sends are not): not this run's.  Said once, ignored like any other
                self._foreign_cmd = True
                n = self.count_publishers(T['actuator_cmd'])
                self.get_logger().warning(
                    f'/actuator_cmd has stamp t={st * 1e-9:.2f} s, not of this run at '
                    f't={self.stamp_ns * 1e-9:.2f} s: another graph on this ROS domain? (ignored; '
                    f'{n} publisher{"" if n == 1 else "s"} of /actuator_cmd)')
            return                           # stale or duplicate command
        self._last_cmd_ns = st
        self.pending_cmd = msg
        self._got_cmd = True
        if self._cmd_absent:
            self._cmd_absent = False
            self.get_logger().info(f'/actuator_cmd back at t={self.stamp_ns * 1e-9:.2f} s')
        self._try_step()

    def _on_ack(self, topic, msg):
        if self.started and not self.finished and codec.decode_stamp(msg) == self.stamp_ns:
            self.acks[topic] = True
            self._try_step()

    def _try_step(self):
        """Step on when the command (while commands are absent: none) and every ack of the
        current stamp are in."""
        if (self.pending_cmd is None and not self._cmd_absent) \
                or not all(self.acks.get(w) for w in self.ack_topics):
            return
        msg, self.pending_cmd, self.acks = self.pending_cmd, None, {}
        self.core.step_msg(msg)                # None: the actuators hold the last command
        self._publish_state()


    def _on_realtime_tick(self):
        if self.finished:
            self._publish_timing()
            self._rt_timer.cancel()
            return
        now = time.monotonic()
        if self._rt_epoch is None:
            self._rt_epoch = (now, self.core.k)
        # how late this tick is on the wall clock's schedule (the plant's own jitter)
        tick_late = now - self._rt_epoch[0] - (self.core.k - self._rt_epoch[1]) * self.core.dt
        msg, self._rt_cmd = self._rt_cmd, None
        if msg is None:
            # the answer to that state came too late
            i = self.timing.missed(self.stamp_ns * 1e-9, tick_late)
            self._rt_missed = (self.stamp_ns, i, self.last_pub_wall)
            self._rt_slack()                           # what the slack did not do
        self.timing.tick(tick_late)
        self.core.step_msg(msg)
        self._publish_state()
        if self.core.k % int(round(self.core.rate_hz)) == 0 or self.finished:
            self._rt_report = True

    def _rt_slack(self):
        """Real time: what is not on the deadline's path (the viewers' topics, the timing
        report) runs in the slack after the answer, not between the state and its answer."""
        if self._rt_slow:
            self._rt_slow = False
            self._publish_slow()
        if self._rt_report:
            self._rt_report = False
            self._publish_timing()
        collect_in_slack()

    def _publish_timing(self):
        st = DiagnosticStatus(name='plant_sim_node timing', hardware_id='realtime clock')
        t = self.timing.summary()
        st.level = DiagnosticStatus.OK if t['deadline_misses'] == 0 else DiagnosticStatus.WARN
        st.message = f"{t['deadline_misses']} deadline misses in {t['steps']} steps"
        st.values = [KeyValue(key=k, value=json.dumps(v)) for k, v in t.items()]
        arr = DiagnosticArray(status=[st])
        arr.header.stamp = ns_to_stamp(self.stamp_ns)
        self.pub_timing.publish(arr)


class RealtimeStats:
    """Latency from the state's publication to the arrival of the command that answers it;
    a miss: no answer to the state published one step before (``deadline_miss_t_s``: the
    stamps of the first MAX_MISS_STAMPS misses, to tell a burst from scattered ones; with how
    late the tick that found it was on the schedule and how long after its state the answer did
    come, to tell the plant's own jitter from a late inner loop).  The
    summary is published every second of a long run: the latencies are kept in an array and
    their percentiles taken by partition (O(n), ~1 ms at 60 000), not by sorting a list."""

    MAX_MISS_STAMPS = 20

    def __init__(self):
        self.latencies_s = array('d')
        self.misses = 0
        self.miss_t_s = []
        self.miss_tick_late_ms = []
        self.miss_answer_ms = []
        self.tick_late_max_s = 0.0

    def answered(self, latency_s):
        self.latencies_s.append(latency_s)

    def missed(self, t_s=None, tick_late_s=None):
        """A miss at stamp ``t_s``, ``tick_late_s`` [s] after the tick's time on the schedule;
        returns its index in the recorded misses (-1: not recorded)."""
        self.misses += 1
        if t_s is None or len(self.miss_t_s) >= self.MAX_MISS_STAMPS:
            return -1
        self.miss_t_s.append(round(t_s, 3))
        self.miss_tick_late_ms.append(None if tick_late_s is None else round(1e3 * tick_late_s, 2))
        self.miss_answer_ms.append(None)
        return len(self.miss_t_s) - 1

    def late(self, i, latency_s):
        """The answer to the ``i``-th recorded miss's state came ``latency_s`` after it."""
        if 0 <= i < len(self.miss_answer_ms):
            self.miss_answer_ms[i] = round(1e3 * latency_s, 2)

    def tick(self, late_s):
        self.tick_late_max_s = max(self.tick_late_max_s, late_s)

    def summary(self):
        n = len(self.latencies_s)
        pct = {'p50': float('nan'), 'p99': float('nan'), 'max': float('nan')}
        if n:
            idx = {q: min(n - 1, int(q * n)) for q in (0.5, 0.99)}
            lat = np.partition(np.frombuffer(self.latencies_s, dtype=np.float64),
                               sorted(set(idx.values()) | {n - 1}))
            pct = {'p50': 1e3 * float(lat[idx[0.5]]), 'p99': 1e3 * float(lat[idx[0.99]]),
                   'max': 1e3 * float(lat[n - 1])}
        return {'latency_ms': pct, 'deadline_misses': self.misses, 'steps': n + self.misses,
                'deadline_miss_t_s': list(self.miss_t_s),
                # each recorded miss: how late its tick was, when its answer came (None: never)
                'deadline_miss_tick_late_ms': list(self.miss_tick_late_ms),
                'deadline_miss_answer_ms': list(self.miss_answer_ms),
                'tick_late_max_ms': round(1e3 * self.tick_late_max_s, 3)}


def main(args=None):
    return run_node(PlantSimNode, args=args, name='plant_sim_node')


if __name__ == '__main__':
    raise SystemExit(main())
