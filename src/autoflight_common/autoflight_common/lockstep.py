"""ROS-free bookkeeping for lockstep simulation.

In lockstep every node computes step ``k`` only when all of its *trigger*
inputs stamped ``t_k`` have arrived, and publishes its outputs with the same
stamp.  The plant advances only when the actuator command stamped with its
current state has arrived.  Stamps are integer nanoseconds.

:class:`StampSync` collects inputs per stamp and says which stamps are complete.
A stamp that was already processed (a re-sent message after a time-out) is
reported through :meth:`StampSync.put` as ``'repeat'`` so the node can re-publish
its cached output instead of integrating twice.
"""


class CheckGap:
    """Tells a periodic check that comes late: :meth:`late` returns the time since the previous
    call when it is more than ``max_gap_s`` (the caller's process was not running: starved of
    CPU or suspended, so what it waits for may be in its queue), else 0.0.  A wall-clock
    time-out restarts its wait then, instead of declaring a fault."""

    #: ``cpu_s`` given: a late call after which the process had used at least this share of the
    #: gap in CPU time was busy (e.g. flooded with messages), not kept from running: not late
    BUSY_SHARE = 0.5

    def __init__(self, max_gap_s):
        self.max_gap_s = max_gap_s
        self.last = None
        self.last_cpu = None
        self.count = 0                   # late calls so far
        self.busy = 0                    # late calls of a busy process (cpu_s), not counted

    def late(self, now, max_gap_s=None, cpu_s=None):
        """``cpu_s``: the process's CPU time now (time.process_time), to tell a process that
        was busy through the gap (its wait is real) from one that did not run."""
        gap = 0.0 if self.last is None else now - self.last
        used = None if cpu_s is None or self.last_cpu is None else cpu_s - self.last_cpu
        self.last, self.last_cpu = now, cpu_s
        if gap > (self.max_gap_s if max_gap_s is None else max_gap_s):
            if used is not None and used >= self.BUSY_SHARE * gap:
                self.busy += 1
                return 0.0
            self.count += 1
            return gap
        return 0.0


class StampSync:
    """Join named inputs on equal stamps.

    ``put(name, stamp_ns, value)`` returns ``None`` while the stamp is incomplete,
    ``'repeat'`` for a stamp at or before the last completed one, or the dict
    ``{name: value}`` of the newly completed stamp.  An input stamped *before* the last
    completed stamp (no re-send is that old) is ignored and counted in :attr:`stale`
    (:attr:`first_stale` says which, :attr:`unreported_stale` too until the caller sets it to
    None, having reported it): it belongs to another run, e.g. a second graph on the same ROS
    domain.

    Optional inputs (``optional``) are waited for like the others, until one of them is
    declared *absent* by :meth:`expire` (the node's wall-clock time-out: its publisher died or
    went silent).  An absent input is not waited for, and its key is missing from the
    completed dicts, until a message of it arrives again.  An optional input that has never
    arrived is not expired (start-up is not a fault), so in a healthy graph the joins, and so
    the results, never depend on wall time.  The caller keeps the wall clock: :meth:`note_wait`
    after each input, :meth:`expire_due` from a timer.  A caller that was not running (its
    checks come further apart than ``max_gap_s``: the process was starved of CPU, so the input
    may be waiting in its queue) restarts the wait instead of expiring: on a loaded machine a
    healthy graph stays deterministic.
    """

    def __init__(self, names, max_pending=64, optional=(), periods=None):
        self.names = tuple(names)
        #: name -> period [ns] of an input published at a lower rate (multi-rate: an outer
        #: loop's output); it is expected only on stamps that are whole multiples of it (the
        #: stamp grid), and held in between by the consumer
        self.periods = {n: int(p) for n, p in (periods or {}).items() if p}
        unknown_p = set(self.periods) - set(self.names)
        if unknown_p:
            raise KeyError(f'periods of unknown input(s) {sorted(unknown_p)}')
        if not self.names:
            raise ValueError('StampSync needs at least one input name')
        self.optional = frozenset(optional)
        unknown = self.optional - set(self.names)
        if unknown:
            raise KeyError(f'optional input(s) {sorted(unknown)} are not inputs')
        self.absent = set()
        self.seen = set()
        self._pending = {}
        self.last_done_ns = None
        self.first_done_ns = None         # the first stamp this join completed
        self.max_pending = int(max_pending)
        self.wait_since = None           # wall time since the oldest stamp waits on optionals
        self._checks = CheckGap(None)    # the expire_due calls
        self.lapsed = set()              # optional inputs declared absent at least once
        self.stale = 0                   # inputs stamped before the last completed stamp
        self.first_stale = None          # (name, stamp_ns, last_done_ns) of the first of them
        self._exp_stamp = None           # expected(): the last stamp asked for, its inputs
        self._exp = self.names
        self.unreported_stale = None     # first_stale until the caller has said so (once)

    def _needed(self):
        return len(self.names) - len(self.absent)

    def expected(self, stamp_ns):
        """The inputs expected at ``stamp_ns`` (all of them, but a lower-rate input only on
        its grid)."""
        if not self.periods:
            return self.names
        if stamp_ns == self._exp_stamp:          # (asked for each input of a stamp)
            return self._exp
        per = self.periods
        self._exp = tuple(n for n in self.names if n not in per or stamp_ns % per[n] == 0)
        self._exp_stamp = stamp_ns
        return self._exp

    def _complete(self, slot, stamp_ns):
        return all(n in slot for n in self.expected(stamp_ns) if n not in self.absent)

    def put(self, name, stamp_ns, value):
        if name not in self.names:
            raise KeyError(f'unknown lockstep input {name!r}')
        stamp_ns = int(stamp_ns)
        self.seen.add(name)
        if name in self.absent:
            self.absent.discard(name)            # it is back: wait for it from the next stamp
            back = True
        else:
            back = False
        if self.last_done_ns is not None and stamp_ns <= self.last_done_ns:
            if (stamp_ns < self.last_done_ns and name not in self.lapsed
                    and stamp_ns != self.first_done_ns):
                # older than a re-send can be (in one run each publisher's re-sends of the
                # last stamp come before its next stamp): not this run's, e.g. another graph
                # (an optional input once declared absent may just be late; the run's first
                # stamp is re-sent with the first step's outputs, system automation's first
                # mode command, and may come after a consumer's next stamp: not stale)
                self.stale += 1
                if self.first_stale is None:
                    self.first_stale = self.unreported_stale = (name, stamp_ns, self.last_done_ns)
            return 'repeat' if stamp_ns == self.last_done_ns and not back else None
        slot = self._pending.setdefault(stamp_ns, {})
        slot[name] = value
        if not self._complete(slot, stamp_ns):
            if len(self._pending) > self.max_pending:
                # a stamp that never completes must not grow memory without bound
                del self._pending[min(self._pending)]
            return None
        return self._finish(stamp_ns)

    def _finish(self, stamp_ns):
        slot = self._pending.pop(stamp_ns)
        for old in [s for s in self._pending if s < stamp_ns]:
            del self._pending[old]
        self.last_done_ns = stamp_ns
        if self.first_done_ns is None:
            self.first_done_ns = stamp_ns
        self.wait_since = None
        return slot

    def flush_before(self, stamp_ns, required):
        """Complete every pending stamp before ``stamp_ns`` that has the ``required`` inputs,
        with what it has (oldest first; those without them are dropped): a real-time join, where
        a newer stamp means the older ones get no more inputs.  Returns [(stamp, dict)]."""
        out = []
        for st in sorted(s for s in self._pending if s < stamp_ns):
            slot = self._pending.pop(st)
            if all(n in slot for n in required):
                self.last_done_ns = st
                out.append((st, slot))
        if out:
            self.wait_since = None
        return out

    def waiting_on(self):
        """(stamp, names missing) of the oldest pending stamp whose required inputs are all
        there but an optional one is not, or None."""
        for st in sorted(self._pending):
            slot = self._pending[st]
            exp = self.expected(st)
            if all(n in slot for n in exp if n not in self.optional):
                missing = [n for n in exp if n not in slot and n not in self.absent]
                return st, missing
        return None

    def expire(self):
        """Declare the optional inputs the oldest waiting stamp lacks absent (those that have
        arrived before) and complete it; returns the completed dict or None."""
        w = self.waiting_on()
        if w is None:
            return None
        st, missing = w
        expirable = [n for n in missing if n in self.optional and n in self.seen]
        if not expirable or len(expirable) < len(missing):
            return None
        self.absent.update(expirable)
        self.lapsed.update(expirable)
        return self._finish(st)

    def note_wait(self, now):
        """Start the wait clock (wall time ``now``) when the oldest pending stamp has its
        required inputs and waits on optional ones only."""
        if self.optional and self.wait_since is None and self._pending and self.waiting_on():
            self.wait_since = now

    def expire_due(self, now, timeout_s, max_gap_s=None):
        """When the wait has lasted ``timeout_s``: :meth:`expire`; returns (completed dict,
        the inputs declared absent) or None.  Checks more than ``max_gap_s`` (default
        ``timeout_s / 2``) apart restart the wait (the caller was not running)."""
        late = self._checks.late(now, timeout_s / 2 if max_gap_s is None else max_gap_s)
        if self.wait_since is None:
            return None
        if late:
            self.wait_since = now
            return None
        if now - self.wait_since < timeout_s:
            return None
        missing = (self.waiting_on() or (None, []))[1]
        done = self.expire()
        self.wait_since = None
        self.note_wait(now)              # the next stamp may be waiting already
        return None if done is None else (done, missing)

    def oldest_pending(self):
        """(stamp, the names that have arrived for it) of the oldest incomplete stamp, or None
        (e.g. for a node that says what it waits for)."""
        if not self._pending:
            return None
        st = min(self._pending)
        return st, [n for n in self.names if n in self._pending[st]]

    def lacking(self, stamp_ns, have):
        """The inputs a wait on ``stamp_ns`` (None: the first stamp, any input) still lacks,
        given the names ``have`` that arrived for it (absent inputs are not waited for)."""
        names = self.names if stamp_ns is None else self.expected(stamp_ns)
        return [n for n in names if n not in have and n not in self.absent]

    @property
    def starved(self):
        """Checks that came too late (each restarted a wait, if one was running)."""
        return self._checks.count

    def reset(self):
        self._pending.clear()
        self.last_done_ns = None
        self.first_done_ns = None         # the first stamp this join completed
        self.absent.clear()
        self.wait_since = None


def period_ns(rate_hz, name='rate_hz'):
    """The period [ns] of a rate (ValueError naming ``name`` when it is not a positive number)."""
    try:
        r = float(rate_hz)
    except (TypeError, ValueError):
        raise ValueError(f'parameter {name} must be a number, got {rate_hz!r}') from None
    if not (r > 0.0 and r < 1e6):
        raise ValueError(f'parameter {name} must be positive, got {rate_hz!r}')
    return int(round(1e9 / r))


def outer_rate_hz(params):
    """The rate [Hz] an outer-loop step computes at: ``outer_rate_hz`` (the graph's outer-loop
    rate, default 100 Hz); a node's own ``rate_hz``, where given, must be the same."""
    r = params.get('outer_rate_hz', params.get('rate_hz', 100.0))
    period_ns(r, 'outer_rate_hz')
    own = params.get('rate_hz')
    if own is not None and 'outer_rate_hz' in params and abs(float(own) - float(r)) > 1e-9:
        raise ValueError(f'parameter rate_hz ({own}) differs from outer_rate_hz ({r}): an outer '
                         'loop computes at outer_rate_hz (set that one)')
    return float(r)


def outer_period_ns(params):
    """The outer loops' period [ns] from a node's parameter ``outer_rate_hz`` (default 100 Hz)."""
    return period_ns(params.get('outer_rate_hz', 100.0), 'outer_rate_hz')


def check_divides(base_rate_hz, rate_hz, name='outer_rate_hz'):
    """A lower rate must put its stamps on the base rate's grid: base / rate a whole number."""
    n = base_rate_hz / rate_hz
    if rate_hz > base_rate_hz + 1e-9 or abs(n - round(n)) > 1e-9:
        raise ValueError(f'parameter {name} ({rate_hz:g} Hz) must divide the plant rate '
                         f'({base_rate_hz:g} Hz) by a whole number (e.g. {base_rate_hz:g}, '
                         f'{base_rate_hz / 2:g}, {base_rate_hz / 4:g} Hz)')
    return int(round(n))


class Decimator:
    """Run a computation at ``rate_hz`` on a faster lockstep base rate.

    ``due(stamp_ns)`` is true on the first stamp and whenever at least one
    period has elapsed since the last run (computed on integer nanoseconds, so
    it is exact and deterministic).
    """

    def __init__(self, rate_hz):
        if not rate_hz > 0.0:
            raise ValueError(f'rate_hz must be positive, got {rate_hz}')
        self.period_ns = int(round(1e9 / rate_hz))
        self._next_ns = None

    def due(self, stamp_ns):
        if self._next_ns is None or stamp_ns >= self._next_ns - 1000:
            self._next_ns = int(stamp_ns) + self.period_ns
            return True
        return False
