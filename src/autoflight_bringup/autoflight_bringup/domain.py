"""One ROS domain per graph run (ROS-free): two autoflight runs on one machine never share one.

A run holds an exclusive, non-blocking ``fcntl.flock`` on ``autoflight-ros-domain-N.lock`` (in
``/tmp``, shared by every user, or ``$AUTOFLIGHT_LOCK_DIR``) for as long as it uses domain N.
The kernel releases the lock when the last process holding the file descriptor dies, however
it dies (SIGKILL too), so a lock never outlives its run and there is nothing to clean up.  The
node processes of a run inherit the descriptor: a domain stays taken until they are gone too.

:func:`acquire` takes the first free domain of :data:`DOMAINS` or, when ``ROS_DOMAIN_ID`` is
set in the environment, that domain, refusing it (:class:`DomainError`, a ValueError: exit 2)
when another autoflight run holds it.
"""
import errno
import fcntl
import os
import tempfile

#: the domains runs take when ROS_DOMAIN_ID is not set (above the tests' 40..99; every run,
#: a campaign's graph flights too, takes one here; Fast DDS aborts on a domain above MAX_DOMAIN)
DOMAINS = range(100, 200)
MAX_DOMAIN = 232
ENV = 'ROS_DOMAIN_ID'
LOCK_DIR_ENV = 'AUTOFLIGHT_LOCK_DIR'


class DomainError(ValueError):
    """A ROS domain cannot be used for this run (taken by another run, invalid, none free)."""


def lock_dir():
    d = os.environ.get(LOCK_DIR_ENV)
    if d:
        return d
    return '/tmp' if os.path.isdir('/tmp') else tempfile.gettempdir()


def _ns_tag(namespace):
    return (namespace or '').strip().strip('/').replace('/', '.')


def lock_path(domain, directory=None, namespace=''):
    """The lock file of a domain, or of one namespace on it."""
    tag = _ns_tag(namespace)
    return os.path.join(directory or lock_dir(),
                        f'autoflight-ros-domain-{int(domain)}' + (f'-ns-{tag}' if tag else '') + '.lock')


class DomainLock:
    """Domain ``domain`` held through the open descriptor ``fd`` until :meth:`release`."""

    def __init__(self, domain, fd, path, explicit, extra_fds=()):
        self.domain, self.fd, self.path, self.explicit = domain, fd, path, explicit
        self.extra_fds = list(extra_fds)      # e.g. the shared lock of the domain under a namespace

    @property
    def fds(self):
        """Every descriptor of the lock (the node processes inherit them)."""
        return tuple(f for f in [self.fd] + self.extra_fds if f is not None)

    def release(self):
        if self.fd is not None:
            os.close(self.fd)                 # closing the last descriptor drops the lock
            self.fd = None
        for f in self.extra_fds:
            os.close(f)
        self.extra_fds = []

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()

    def __repr__(self):
        return f'DomainLock({self.domain}, {self.path!r}{", held" if self.fd is not None else ""})'


def _open(path):
    # read-only, and without O_CREAT on an existing file: in the sticky /tmp a file of another
    # user cannot be opened with O_CREAT (fs.protected_regular), but flock needs no write access
    try:
        return os.open(path, os.O_RDONLY | os.O_CLOEXEC)
    except FileNotFoundError:
        fd = os.open(path, os.O_RDONLY | os.O_CREAT | os.O_CLOEXEC, 0o666)
        try:
            os.fchmod(fd, 0o666)              # other users' runs lock it too (umask aside)
        except OSError:
            pass
        return fd


def try_lock(domain, directory=None, explicit=False, namespace='', shared=False):
    """The lock of ``domain`` (of ``namespace`` on it; ``shared``: a shared lock), a
    :class:`DomainLock`, or None when another holder has it.  Raises OSError when the lock file
    cannot be opened at all."""
    path = lock_path(domain, directory, namespace)
    fd = _open(path)
    try:
        fcntl.flock(fd, (fcntl.LOCK_SH if shared else fcntl.LOCK_EX) | fcntl.LOCK_NB)
    except OSError as e:
        os.close(fd)
        if e.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            return None
        raise
    return DomainLock(int(domain), fd, path, explicit)


def parse_domain(text):
    """ROS_DOMAIN_ID's value as an int in 0..MAX_DOMAIN (DomainError naming it otherwise)."""
    try:
        d = int(str(text).strip())
    except ValueError:
        d = -1
    if not 0 <= d <= MAX_DOMAIN:
        raise DomainError(f'{ENV}={text!r} is not a ROS domain (an integer 0..{MAX_DOMAIN})')
    return d


def requested(env=None):
    """The domain the user set in the environment (ROS_DOMAIN_ID, non-empty), or None."""
    value = (os.environ if env is None else env).get(ENV, '')
    return parse_domain(value) if value.strip() else None


def acquire(domain=None, domains=DOMAINS, directory=None, namespace=''):
    """Lock ``domain`` (the user's: refused with DomainError when another autoflight run holds
    it) or, when None, the first free domain of ``domains``.  With a ``namespace`` on the user's
    domain, the runs share the domain (a shared lock of it: a run without a namespace, which
    would take the namespaced runs' topics for its own, is refused while they hold it, and
    they while it does) and each namespace is one run's (its own exclusive lock)."""
    if domain is not None and _ns_tag(namespace):
        domain = parse_domain(domain)
        try:
            dom = try_lock(domain, directory, explicit=True, shared=True)
            if dom is None:
                raise DomainError(f'ROS domain {domain} ({ENV}={domain}) is in use by an autoflight '
                                  f'run without a namespace ({lock_path(domain, directory)} is locked)')
            own = try_lock(domain, directory, explicit=True, namespace=namespace)
        except OSError as e:
            raise DomainError(f'ROS domain {domain}: cannot lock: {e.strerror or e}') from None
        if own is None:
            dom.release()
            raise DomainError(f'namespace /{_ns_tag(namespace).replace(".", "/")} on ROS domain '
                              f'{domain} is in use by another autoflight run '
                              f'({lock_path(domain, directory, namespace)} is locked)')
        own.extra_fds.append(dom.fd)
        dom.fd = None
        return own
    if domain is not None:
        domain = parse_domain(domain)
        try:
            lock = try_lock(domain, directory, explicit=True)
        except OSError as e:
            raise DomainError(f'ROS domain {domain}: cannot lock {lock_path(domain, directory)}: '
                              f'{e.strerror or e}') from None
        if lock is None:
            raise DomainError(f'ROS domain {domain} ({ENV}={domain}) is in use by another '
                              f'autoflight run, or by runs under a --namespace '
                              f'({lock_path(domain, directory)} is locked): unset {ENV} to get a '
                              'free domain, choose another, or give this run a --namespace')
        return lock
    for d in domains:
        try:
            lock = try_lock(d, directory)
        except OSError:
            continue                          # e.g. a lock file nobody may open: not ours
        if lock is not None:
            return lock
    raise DomainError(f'no free ROS domain in {domains.start}..{domains.stop - 1}: every one is '
                      f'in use by another autoflight run (locks in {directory or lock_dir()})')


def acquire_for_run(env=None, directory=None, namespace=''):
    """The domain of one graph run: ROS_DOMAIN_ID when set (checked; shared with runs under
    other namespaces), else a free one."""
    return acquire(requested(env), directory=directory, namespace=namespace)
