"""The progress display of `autoflight fly` / `step` (autoflight_bringup.progress), without ROS."""
import io

from autoflight_bringup import progress as progmod
from autoflight_bringup.progress import Progress


class _Clock:
    def __init__(self):
        self.t = 100.0
        self.reads = 0

    def __call__(self):
        self.reads += 1
        return self.t


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_not_a_terminal_one_plain_line_per_interval():
    clock, out = _Clock(), io.StringIO()
    p = Progress(300.0, stream=out, interval_s=10.0, label='fly', check_every=1, clock=clock)
    assert not p.tty
    for i in range(100):                    # 9.9 s of wall time: nothing yet
        clock.t = 100.0 + i * 0.1
        p.update(i * 0.5, 2, 'waypoint_nav')
    assert out.getvalue() == ''
    clock.t = 110.0
    p.update(60.0, 2, 'waypoint_nav')
    assert out.getvalue() == 'fly: t 60.0 / 300 s (20 %), 6.0x real time, segment 2, waypoint_nav\n'
    clock.t = 115.0
    p.update(80.0, 3, 'altitude_hold')      # within the next 10 s: nothing
    clock.t = 120.5
    p.update(100.0, 3, 'altitude_hold')
    lines = out.getvalue().splitlines()
    assert len(lines) == 2 and lines[1].startswith('fly: t 100.0 / 300 s (33 %), 4.9x real time')
    p.close()                               # a plain stream is not cleared
    assert out.getvalue().count('\n') == 2 and '\r' not in out.getvalue()


def test_terminal_one_line_rewritten_in_place_and_cleared():
    clock, out = _Clock(), _Tty()
    p = Progress(stream=out, label='step', check_every=1, clock=clock)
    assert p.tty and p.interval_s == progmod.TTY_INTERVAL_S
    p.start(37.0)
    for i in range(1, 11):
        clock.t = 100.0 + i * 0.3
        p.update(i * 1.0, None, 'roll step 30')
    text = out.getvalue()
    assert '\n' not in text
    assert text.count('\r') == 10 == p.lines
    assert text.endswith('\rstep: t 10.0 / 37 s (27 %), 3.3x real time, roll step 30\x1b[K')
    p.close()
    assert out.getvalue().endswith('\x1b[K\r\x1b[K')   # the line is gone
    p.update(20.0)                                    # nothing after close
    assert out.getvalue().count('\r') == 11


def test_rate_limited_reads_the_clock_every_n_calls():
    clock, out = _Clock(), io.StringIO()
    p = Progress(100.0, stream=out, interval_s=10.0, check_every=50, clock=clock)
    reads0 = clock.reads
    for i in range(1000):
        p.update(i * 0.01)
    assert clock.reads - reads0 == 20
    clock.t += 11.0
    for i in range(49):
        p.update(10.0)
    assert out.getvalue() == ''             # the 50th call reads the clock
    p.update(10.0)
    assert out.getvalue().startswith('t 10.0 / 100 s (10 %)')


def test_quiet_writes_nothing():
    clock, out = _Clock(), _Tty()
    p = Progress(10.0, stream=out, quiet=True, check_every=1, clock=clock)
    for i in range(100):
        clock.t += 1.0
        p.update(float(i), 1, 'waypoint_nav')
    p.close()
    assert out.getvalue() == '' and clock.reads == 1


def test_rows_segment_kind_and_no_segment():
    clock, out = _Clock(), io.StringIO()
    p = Progress(None, stream=out, interval_s=1.0, check_every=1, clock=clock)
    clock.t += 2.0
    p.on_row({'t_s': 4.0, 'segment': 1, 'segment_kind': 'clothoid_in', 'mode': 'waypoint_nav'})
    clock.t += 2.0
    p.on_row({'t_s': 8.0, 'segment': -1, 'segment_kind': 'other', 'mode': 'heading_hold'})
    assert out.getvalue().splitlines() == [
        't 4.0 s, 2.0x real time, segment 1 (clothoid_in), waypoint_nav',
        't 8.0 s, 2.0x real time, heading_hold']


def test_interval_from_the_environment(monkeypatch):
    monkeypatch.setenv(progmod.INTERVAL_ENV, '0.5')
    assert Progress(stream=io.StringIO()).interval_s == 0.5
    for bad in ('x', '-1', 'nan', ''):
        monkeypatch.setenv(progmod.INTERVAL_ENV, bad)
        assert Progress(stream=io.StringIO()).interval_s == 10.0
    assert Progress(stream=_Tty()).interval_s == progmod.TTY_INTERVAL_S


def test_a_broken_stream_silences_it():
    class _Broken(io.StringIO):
        def write(self, s):
            raise BrokenPipeError

    clock = _Clock()
    p = Progress(10.0, stream=_Broken(), interval_s=1.0, check_every=1, clock=clock)
    clock.t += 2.0
    p.update(1.0)                           # no exception
    assert p.quiet
