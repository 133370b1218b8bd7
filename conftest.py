"""Suite-wide collection order and pytest-xdist scheduling (``make test`` runs ``-n auto
--dist loadgroup``; a plain ``python -m pytest`` runs serially and the same way).

* The tests that share an expensive module-scoped fixture of this project (e.g. one flight
  checked by several tests) form one xdist group, so the fixture is built once, in one worker.
* Tests marked ``realtime`` (their assertions depend on wall-clock pacing, rates or timings)
  form one group, scheduled last, and run while no test runs in any other worker (a turnstile
  of two flock'd files in the session's base temporary directory).
* Scopes with a test marked ``slow`` go first, so that the long flights do not end up as the
  last work of one worker while the other one is idle; the rest keeps its collection order.
"""
import contextlib
import fcntl
import os

import pytest

REALTIME_GROUP = 'realtime'


def _shared_scope(item):
    """The xdist group of ``item``: the module (class) of a project fixture wider than a
    function it uses, or None."""
    info = getattr(item, '_fixtureinfo', None)
    if info is None:
        return None
    for name in item.fixturenames:
        defs = info.name2fixturedefs.get(name)
        if not defs:
            continue
        fd = defs[-1]
        if not fd.baseid or fd.scope == 'function':     # pytest's own (tmp_path_factory, ...)
            continue
        if fd.scope in ('module', 'class'):
            return item.nodeid.split('::', 1)[0]
        return f'{fd.scope}:{fd.baseid}:{name}'
    return None


@pytest.hookimpl(tryfirst=True)          # before xdist turns xdist_group marks into scopes
def pytest_collection_modifyitems(config, items):
    def realtime(item):
        return item.get_closest_marker('realtime') is not None
    shared = {i: _shared_scope(i) for i in items}
    # a fixture shared with a realtime test: all the tests that share it are realtime
    rt_scopes = {g for i, g in shared.items() if g is not None and realtime(i)}
    groups = {}
    for item in items:
        if item.get_closest_marker('xdist_group') is not None:
            continue                                   # the test's own group
        if realtime(item) or shared[item] in rt_scopes:
            groups[item] = REALTIME_GROUP
        elif shared[item] is not None:
            groups[item] = shared[item]
    for item, g in groups.items():
        item.add_marker(pytest.mark.xdist_group(g))

    def scope(item):
        return groups.get(item, item.nodeid)
    slow = {scope(i) for i in items if i.get_closest_marker('slow') is not None}
    items[:] = sorted(items, key=lambda i: (0 if scope(i) in slow else
                                            2 if scope(i) == REALTIME_GROUP else 1))


class _Turnstile:
    """Run a test alone (every other worker waits between two tests) or shared."""

    def __init__(self, directory):
        flags = os.O_RDWR | os.O_CREAT | os.O_CLOEXEC
        self.turn = os.open(os.path.join(directory, 'autoflight-realtime-turn.lock'), flags, 0o644)
        self.room = os.open(os.path.join(directory, 'autoflight-realtime-room.lock'), flags, 0o644)

    @contextlib.contextmanager
    def enter(self, alone):
        if alone:
            fcntl.flock(self.turn, fcntl.LOCK_EX)       # no test starts any more ...
            fcntl.flock(self.room, fcntl.LOCK_EX)       # ... and the running ones have ended
            try:
                yield
            finally:
                fcntl.flock(self.room, fcntl.LOCK_UN)
                fcntl.flock(self.turn, fcntl.LOCK_UN)
        else:
            fcntl.flock(self.turn, fcntl.LOCK_EX)       # wait while a realtime test waits/runs
            fcntl.flock(self.turn, fcntl.LOCK_UN)
            fcntl.flock(self.room, fcntl.LOCK_SH)
            try:
                yield
            finally:
                fcntl.flock(self.room, fcntl.LOCK_UN)


_turnstile = None


def pytest_configure(config):
    global _turnstile
    workerinput = getattr(config, 'workerinput', None)
    if workerinput is not None:              # an xdist worker: basetemp is <session's>/gwN
        session_tmp = os.path.dirname(os.path.abspath(config.option.basetemp))
        _turnstile = _Turnstile(session_tmp)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item, nextitem):
    if _turnstile is None:
        return (yield)
    with _turnstile.enter(item.get_closest_marker('realtime') is not None):
        return (yield)
