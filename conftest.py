"""Suite-wide collection order and pytest-xdist scheduling.  ``make test`` runs the suite with
``-n auto --dist loadgroup``; a plain ``python -m pytest`` runs it in one process, in the same
order.

* Tests that share an expensive fixture of this project wider than a function (a module
  fixture: e.g. one flight checked by several tests) are one work unit, so the fixture is built
  once, in one worker.  (xdist 3.8's own loadgroup does not group on pytest 9, which no longer
  takes the node id xdist rewrites: pytest-xdist issue 1386.  The workers write the groups to
  a file; the scheduler below reads them.)
* Tests marked ``serial`` (their results depend on wall-clock time: pacing, rates, timings, or a
  graph of node processes whose lockstep must not meet a wall-clock input time-out) are one
  work unit, scheduled last, and each runs while no test runs in any other worker (a turnstile
  of two flock'd files).
* Work units with a test marked ``slow`` go first (but the serial one), so that no long flight
  is the last work of one worker while the other one is idle; the rest keeps its collection
  order.
"""
import contextlib
import fcntl
import glob
import json
import os
import shutil
import tempfile

import pytest

SERIAL_GROUP = 'serial'
DIR_KEY = 'autoflight_xdist_dir'        # workerinput: the directory the controller shares


def _shared_scope(item):
    """The work unit of ``item`` by its fixtures: its module (for a project fixture of module
    or class scope), the fixture (wider scopes), or None."""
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


def _groups(items):
    """{item: work unit name} of the items that are not a unit of their own."""
    def serial(item):
        return item.get_closest_marker('serial') is not None
    shared = {i: _shared_scope(i) for i in items}
    # a fixture shared with a serial test: all the tests that share it are serial
    rt_scopes = {g for i, g in shared.items() if g is not None and serial(i)}
    groups = {}
    for item in items:
        mark = item.get_closest_marker('xdist_group')
        if mark is not None:                     # the test's own group, as xdist names it
            groups[item] = str(mark.args[0] if mark.args else mark.kwargs.get('name', 'default'))
        elif serial(item) or shared[item] in rt_scopes:
            groups[item] = SERIAL_GROUP
        elif shared[item] is not None:
            groups[item] = shared[item]
    return groups


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    groups = _groups(items)

    def unit(item):
        return groups.get(item, item.nodeid)
    slow = {unit(i) for i in items if i.get_closest_marker('slow') is not None}
    items[:] = sorted(items, key=lambda i: (2 if unit(i) == SERIAL_GROUP else
                                            0 if unit(i) in slow else 1))
    workerinput = getattr(config, 'workerinput', None)
    if workerinput is not None and workerinput.get(DIR_KEY):
        path = os.path.join(workerinput[DIR_KEY], f'groups-{workerinput["workerid"]}.json')
        with open(path + '.tmp', 'w') as f:
            json.dump({i.nodeid: g for i, g in groups.items()}, f)
        os.replace(path + '.tmp', path)


# -- pytest-xdist: the controller's side --------------------------------------------------

_controller_dir = []


@pytest.hookimpl(optionalhook=True)
def pytest_configure_node(node):
    if not _controller_dir:
        _controller_dir.append(tempfile.mkdtemp(prefix='autoflight-xdist-'))
    node.workerinput[DIR_KEY] = _controller_dir[0]


def pytest_unconfigure(config):
    if _controller_dir and getattr(config, 'workerinput', None) is None:
        shutil.rmtree(_controller_dir.pop(), ignore_errors=True)


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_make_scheduler(config, log):
    if config.getvalue('dist') != 'loadgroup' or not _controller_dir:
        return None
    from xdist.scheduler import LoadGroupScheduling

    class GroupScheduling(LoadGroupScheduling):
        """loadgroup with the work units the workers computed (_groups), in collection order."""
        units = {}

        def schedule(self):
            if self.collection is None and self.collection_is_completed:
                found = []
                for path in sorted(glob.glob(os.path.join(_controller_dir[0], 'groups-*.json'))):
                    with open(path) as f:
                        found.append(json.load(f))
                if found and any(g != found[0] for g in found):
                    raise pytest.UsageError('the xdist workers computed different test groups')
                self.units = found[0] if found else {}
                self.config.option.loadscopereorder = False     # conftest.py orders them
            super().schedule()

        def _split_scope(self, nodeid):
            unit = self.units.get(nodeid)
            return unit if unit is not None else super()._split_scope(nodeid)

    return GroupScheduling(config, log)


# -- pytest-xdist: the workers' side -------------------------------------------------------

class _Turnstile:
    """A test that runs alone (every other worker waits before its next test), or shared."""

    def __init__(self, directory):
        flags = os.O_RDWR | os.O_CREAT | os.O_CLOEXEC
        self.turn = os.open(os.path.join(directory, 'serial-turn.lock'), flags, 0o644)
        self.room = os.open(os.path.join(directory, 'serial-room.lock'), flags, 0o644)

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
            fcntl.flock(self.turn, fcntl.LOCK_EX)       # waits while a serial test waits or runs
            fcntl.flock(self.turn, fcntl.LOCK_UN)
            fcntl.flock(self.room, fcntl.LOCK_SH)
            try:
                yield
            finally:
                fcntl.flock(self.room, fcntl.LOCK_UN)


_turnstile = []


def pytest_configure(config):
    workerinput = getattr(config, 'workerinput', None)
    if workerinput is not None and workerinput.get(DIR_KEY):
        _turnstile.append(_Turnstile(workerinput[DIR_KEY]))


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item, nextitem):
    if not _turnstile:
        return (yield)
    with _turnstile[0].enter(item.get_closest_marker('serial') is not None):
        return (yield)
