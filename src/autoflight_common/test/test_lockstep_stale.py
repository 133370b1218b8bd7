"""StampSync: inputs stamped before the last completed stamp (another run's) are counted."""
from autoflight_common.lockstep import StampSync

MS = 1_000_000


def test_a_resend_is_a_repeat_and_an_older_stamp_is_stale():
    s = StampSync(['a', 'b'])
    assert s.put('a', 10 * MS, 1) is None
    assert s.put('b', 10 * MS, 2) == {'a': 1, 'b': 2}
    assert s.put('a', 10 * MS, 1) == 'repeat' and s.stale == 0     # a re-send
    assert s.put('b', 5 * MS, 3) is None                          # older: not this run's
    assert s.stale == 1 and s.first_stale == ('b', 5 * MS, 10 * MS)
    assert s.unreported_stale == s.first_stale
    s.unreported_stale = None                                      # the caller said so
    assert s.put('a', 2 * MS, 4) is None
    assert s.stale == 2 and s.first_stale == ('b', 5 * MS, 10 * MS) and s.unreported_stale is None
    assert s.put('a', 20 * MS, 5) is None and s.put('b', 20 * MS, 6) == {'a': 5, 'b': 6}


def test_a_late_optional_input_once_absent_is_not_stale():
    s = StampSync(['a', 'opt'], optional=['opt'])
    s.put('a', 0, 1)
    s.put('opt', 0, 2)
    s.put('a', 10 * MS, 3)
    s.note_wait(0.0)
    done, missing = s.expire_due(1.0, 0.5, max_gap_s=10.0)
    assert missing == ['opt'] and s.last_done_ns == 10 * MS
    assert s.put('opt', 5 * MS, 4) is None                         # just late (it was absent)
    assert s.stale == 0


def test_the_first_stamp_re_sent_after_the_next_is_not_stale():
    """System automation re-sends the run's first mode command (stamp 0) with its first step's
    outputs; in one process it can reach a consumer that has completed the next stamp: a late
    re-send of this run, not another graph's message (no warning). Any other older stamp is."""
    s = StampSync(['odom', 'mode'])
    s.put('mode', 0, 'm0')
    assert s.put('odom', 0, 'o0') == {'mode': 'm0', 'odom': 'o0'}
    s.put('mode', 10 * MS, 'm1')
    assert s.put('odom', 10 * MS, 'o1') == {'mode': 'm1', 'odom': 'o1'}
    assert s.put('mode', 0, 'm0') is None and s.stale == 0         # the late re-send
    s.put('mode', 20 * MS, 'm2')
    assert s.put('odom', 20 * MS, 'o2') == {'mode': 'm2', 'odom': 'o2'}
    assert s.put('mode', 10 * MS, 'x') is None and s.stale == 1    # older than a re-send
