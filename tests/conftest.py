"""Graph-level test fixtures: every test process gets its own ROS domain, and nothing leaks.

A test process (the pytest session, or each pytest-xdist worker of it) takes a domain of
TEST_DOMAINS and holds it for its lifetime by an flock of its own
(``autoflight-test-domain-N.lock`` beside domain.py's run locks), so two test processes on one
machine (two workers, two sessions) never share one: the graph runs of the process then use it
as their ROS_DOMAIN_ID (domain.py locks it for each run), its in-process nodes directly.  A
ROS_DOMAIN_ID the user set is taken as it is; under xdist worker gwN takes it + N.
"""
import fcntl
import os
import random

import pytest

from autoflight_bringup import domain
from autoflight_common import dds

#: the tests' domains (below domain.DOMAINS, where runs without ROS_DOMAIN_ID go)
TEST_DOMAINS = range(40, 100)
#: set when ROS_DOMAIN_ID is this file's choice (inherited by xdist workers), not the user's
CHOSEN_ENV = 'AUTOFLIGHT_TEST_DOMAIN_CHOSEN'
_held = []                      # the descriptor of this process's domain lock, kept open


def _choose():
    """A domain of TEST_DOMAINS no other test process holds and no run uses now."""
    n = len(TEST_DOMAINS)
    start = random.Random(os.getpid()).randrange(n)
    for k in range(n):
        d = TEST_DOMAINS[(start + k) % n]
        path = os.path.join(domain.lock_dir(), f'autoflight-test-domain-{d}.lock')
        try:
            fd = domain._open(path)
        except OSError:
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            continue
        try:
            run = domain.try_lock(d)          # a run that set ROS_DOMAIN_ID itself
        except OSError:
            run = None
        if run is None:
            os.close(fd)
            continue
        run.release()
        _held.append(fd)
        return d
    return TEST_DOMAINS[start]                # all taken: as before, a pseudo-random one


def _session_domain():
    worker = os.environ.get('PYTEST_XDIST_WORKER', '')
    user = os.environ.get(domain.ENV, '').strip() if not os.environ.get(CHOSEN_ENV) else ''
    if user:
        d = domain.parse_domain(user)
        if worker.startswith('gw') and worker[2:].isdigit():
            d = domain.parse_domain(d + int(worker[2:]))
        return d
    os.environ[CHOSEN_ENV] = '1'
    return _choose()


# Isolate this process from any other ROS 2 graph on the machine (before rclpy is imported).
os.environ[domain.ENV] = str(_session_domain())
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
dds.configure()                 # autoflight's Fast DDS profile, as its processes have it


@pytest.fixture
def rclpy_context():
    """A fresh rclpy context, shut down after the test."""
    import rclpy
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)
