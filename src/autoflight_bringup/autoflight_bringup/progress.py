"""Progress of a flight on stderr (``autoflight fly`` / ``step``), ROS-free.

On a terminal one line is rewritten in place (``\\r``) a few times a second and cleared at the
end; otherwise (a log file, CI) one plain line every ``interval_s`` of wall time (10 s; the
environment variable ``AUTOFLIGHT_PROGRESS_INTERVAL_S`` overrides it).  Each line says the
simulated time of the run's expected duration, the real-time factor so far, the segment and the
mode::

    fly: t 123.4 / 915 s (13 %), 3.2x real time, segment 2 (arc), waypoint_nav

:meth:`Progress.update` is called with every sample: it only counts, and reads the wall clock
every ``check_every`` calls.
"""
import math
import os
import sys
import time

#: environment variable: the wall-clock interval [s] of the plain lines (not on a terminal)
INTERVAL_ENV = 'AUTOFLIGHT_PROGRESS_INTERVAL_S'
DEFAULT_INTERVAL_S = 10.0
#: the refresh interval [s] of the line on a terminal
TTY_INTERVAL_S = 0.25


def _isatty(stream):
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


def default_interval_s():
    """The plain-line interval: ``$AUTOFLIGHT_PROGRESS_INTERVAL_S`` if it is a positive number,
    else 10 s."""
    try:
        v = float(os.environ.get(INTERVAL_ENV, ''))
    except ValueError:
        return DEFAULT_INTERVAL_S
    return v if math.isfinite(v) and v > 0 else DEFAULT_INTERVAL_S


class Progress:
    """The progress display of one run.

    ``total_s``: the run's expected simulated duration (None: not known yet, see :meth:`start`);
    ``stream``: where to write (default ``sys.stderr``); ``quiet``: write nothing;
    ``interval_s``: the plain lines' interval (default :func:`default_interval_s`);
    ``tty``: override the terminal detection; ``clock``: the wall clock (``time.monotonic``).
    """

    def __init__(self, total_s=None, stream=None, quiet=False, interval_s=None, label='',
                 tty=None, check_every=16, clock=time.monotonic):
        self.stream = sys.stderr if stream is None else stream
        self.quiet = bool(quiet)
        self.tty = _isatty(self.stream) if tty is None else bool(tty)
        self.interval_s = float(interval_s) if interval_s is not None else (
            TTY_INTERVAL_S if self.tty else default_interval_s())
        self.label = label
        self.check_every = max(1, int(check_every))
        self.clock = clock
        self.total_s = None if total_s is None else float(total_s)
        self.wall0 = clock()
        self._next = self.wall0 + self.interval_s
        self._count = 0
        self._shown = False             # a terminal line is on screen
        self.lines = 0                  # lines (or terminal refreshes) written
        self.closed = False

    def start(self, total_s):
        """Set the expected duration [s] once it is known (e.g. after the plan is read)."""
        self.total_s = None if total_s is None else float(total_s)

    def update(self, t_s, segment=None, mode=None):
        """One sample at simulated time ``t_s`` [s]; cheap: the clock is read every
        ``check_every`` calls."""
        if self.quiet or self.closed:
            return
        self._count += 1
        if self._count < self.check_every:
            return
        self._count = 0
        now = self.clock()
        if now < self._next:
            return
        self._next = now + self.interval_s
        self._write(self.line(t_s, segment, mode, now))

    def on_row(self, row):
        """:meth:`update` from a timeseries row (``t_s``, and ``segment``, ``segment_kind``,
        ``mode`` if present)."""
        if self.quiet or self.closed:
            return
        self._count += 1
        if self._count < self.check_every:
            return
        self._count -= 1                # update() counts this call again
        seg = row.get('segment')
        if _segment_text(seg) and row.get('segment_kind'):
            seg = f"{int(seg)} ({row['segment_kind']})"
        self.update(row['t_s'], seg, row.get('mode'))

    def line(self, t_s, segment=None, mode=None, now=None):
        wall = (self.clock() if now is None else now) - self.wall0
        parts = []
        if self.total_s:
            pct = 100.0 * t_s / self.total_s
            parts.append(f't {t_s:.1f} / {self.total_s:.0f} s ({pct:.0f} %)')
        else:
            parts.append(f't {t_s:.1f} s')
        if wall > 0:
            parts.append(f'{t_s / wall:.1f}x real time')
        seg = _segment_text(segment)
        if seg:
            parts.append(seg)
        if mode:
            parts.append(str(mode))
        return (f'{self.label}: ' if self.label else '') + ', '.join(parts)

    def _write(self, text):
        try:
            if self.tty:
                self.stream.write('\r' + text + '\x1b[K')
                self._shown = True
            else:
                self.stream.write(text + '\n')
            self.stream.flush()
        except (OSError, ValueError):
            self.quiet = True           # a closed or broken stream: progress is not worth a failure
            return
        self.lines += 1

    def close(self):
        """Clear the terminal line (nothing to do otherwise); later updates write nothing."""
        if self.closed:
            return
        self.closed = True
        if self._shown and not self.quiet:
            clear_line(self.stream)
        self._shown = False

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def _segment_text(segment):
    if segment is None:
        return ''
    if isinstance(segment, float):
        if not math.isfinite(segment):
            return ''
        segment = int(segment)
    if isinstance(segment, int) and segment < 0:
        return ''
    return f'segment {segment}'


def clear_line(stream):
    """Clear a terminal line written in place (a closed or broken stream: nothing)."""
    try:
        stream.write('\r\x1b[K')
        stream.flush()
    except (OSError, ValueError):
        pass
