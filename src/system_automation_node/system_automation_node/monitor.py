"""Input monitoring of the signals the controllers use (paper Fig. 1, "input monitoring"). ROS-free.

Each signal (a stamped vector, e.g. the odometry, the air data, the trajectory data) has a
:class:`SignalMonitor` that checks, in simulation time:

* **non-finite**: a NaN or +-inf component in the last sample                     -> ERROR
* **range**: a component outside ``[lo, hi]`` (scalars or one bound per component) -> ERROR
* **staleness**: no sample yet, or the last one older than ``stale_after_s``        -> ERROR;
  older than ``warn_late_periods`` expected periods (but not yet stale)            -> WARN
* **frozen**: every component unchanged (within ``frozen_tol``) for longer than
  ``frozen_after_s`` while the signal should vary (``frozen_after_s`` None: not checked) -> ERROR
* **time going backwards** (a sample stamped before the previous one)              -> ERROR
  until the next good sample; the sample itself is not taken.

A repeated stamp (a lockstep re-send) is taken as the same sample: it neither refreshes the
frozen timer nor counts as a change.

:class:`Monitor` aggregates named monitors, each in a ``group`` (e.g. ``plant``,
``trajectory``) so that system automation asks :meth:`Monitor.group_valid` for the failsafe
decisions.  ``check(t_s)`` returns ``[(name, level, reason)]`` for every signal, sorted by name.

Configuration from the node's nested parameters (``Monitor.from_params``)::

    signals:
      odom:       {group: plant, period_s: 0.01, stale_after_s: 0.1, frozen_after_s: 2.0,
                   lo: [-1e6, -1e6, -2e4, -150, -150, -150], hi: [...]}
      air_data:   {group: plant, period_s: 0.01, lo: [20, 20], hi: [120, 120]}
      trajectory: {group: trajectory, period_s: 0.01, stale_after_s: 0.2}

Keys per signal: ``period_s`` (required, > 0), ``group`` (default ``plant``), ``lo``/``hi``
(number or list; default unbounded), ``stale_after_s`` (default 5 periods),
``frozen_after_s`` (default None), ``frozen_tol`` (default 0), ``warn_late_periods``
(default 2).  A missing or bad value raises :class:`ValueError` naming the dotted key.
"""
import math

OK, WARN, ERROR = 'OK', 'WARN', 'ERROR'
LEVELS = (OK, WARN, ERROR)
_RANK = {OK: 0, WARN: 1, ERROR: 2}


def worst(levels):
    """The most severe of an iterable of levels (OK for none)."""
    out = OK
    for lv in levels:
        if _RANK[lv] > _RANK[out]:
            out = lv
    return out


def _as_list(values):
    if isinstance(values, (int, float)):
        return [float(values)]
    try:
        return [float(v) for v in values]
    except (TypeError, ValueError):
        pass
    out = []
    for v in values:
        try:
            out.append(float(v))
        except (TypeError, ValueError):
            out.append(math.nan)       # an unreadable component counts as non-finite
    return out


def _bounds(b, default, key):
    if b is None:
        return default
    if isinstance(b, (int, float)):
        v = float(b)
        if math.isnan(v):
            raise ValueError(f'{key} must be a number, got {b!r}')
        return v
    try:
        out = [float(x) for x in b]
    except (TypeError, ValueError):
        raise ValueError(f'{key} must be a number or a list of numbers, got {b!r}') from None
    if not out or any(math.isnan(x) for x in out):
        raise ValueError(f'{key} must be a number or a non-empty list of numbers, got {b!r}')
    return out


class SignalMonitor:
    """Validity of one stamped signal (see the module docstring)."""

    def __init__(self, name, expected_period_s, lo=None, hi=None, stale_after_s=None,
                 frozen_after_s=None, frozen_tol=0.0, warn_late_periods=2.0, group='plant',
                 _key=None):
        key = _key or f'signal {name}'
        self.name = str(name)
        self.group = str(group)
        try:
            p = float(expected_period_s)
        except (TypeError, ValueError):
            raise ValueError(f'{key}.period_s must be a number, got {expected_period_s!r}') \
                from None
        if not (math.isfinite(p) and p > 0.0):
            raise ValueError(f'{key}.period_s must be finite and > 0, got {expected_period_s}')
        self.period_s = p
        self.lo = _bounds(lo, -math.inf, f'{key}.lo')
        self.hi = _bounds(hi, math.inf, f'{key}.hi')
        for nm, v, dflt in (('stale_after_s', stale_after_s, 5.0 * p),
                            ('frozen_after_s', frozen_after_s, None),
                            ('frozen_tol', frozen_tol, 0.0),
                            ('warn_late_periods', warn_late_periods, 2.0)):
            if v is None:
                setattr(self, nm, dflt)
                continue
            try:
                v = float(v)
            except (TypeError, ValueError):
                raise ValueError(f'{key}.{nm} must be a number, got {v!r}') from None
            if not (math.isfinite(v) and v >= 0.0) or (nm != 'frozen_tol' and v == 0.0):
                raise ValueError(f'{key}.{nm} must be finite and > 0'
                                 f'{" (or >= 0)" if nm == "frozen_tol" else ""}, got {v}')
            setattr(self, nm, v)
        if self.stale_after_s < p:
            raise ValueError(f'{key}.stale_after_s ({self.stale_after_s}) must be >= '
                             f'period_s ({p})')
        lo_l = self.lo if isinstance(self.lo, list) else None
        hi_l = self.hi if isinstance(self.hi, list) else None
        if lo_l is not None and hi_l is not None and len(lo_l) != len(hi_l):
            raise ValueError(f'{key}.lo and {key}.hi must have the same length')
        n = len(lo_l or hi_l or [])
        for i in range(max(n, 1)):
            a = lo_l[i] if lo_l is not None else self.lo
            b = hi_l[i] if hi_l is not None else self.hi
            if not a < b:
                raise ValueError(f'{key}: need lo < hi, got lo={a}, hi={b} (component {i})')
        # for check(): the number of components the bounds fix (None: any), and the bounds as
        # lists of that length (built per length of the values when both bounds are scalars)
        self._n_fixed = len(lo_l or hi_l) if (lo_l or hi_l) else None
        self._bounds_by_n = {}
        self.reset()

    def _bound_lists(self, n):
        """(lo list, hi list) for n components (scalar bounds repeated)."""
        b = self._bounds_by_n.get(n)
        if b is None:
            lo = self.lo if isinstance(self.lo, list) else [self.lo] * n
            hi = self.hi if isinstance(self.hi, list) else [self.hi] * n
            b = self._bounds_by_n[n] = (lo, hi)
        return b

    def reset(self):
        self.t_last = None           # stamp of the last sample taken
        self.values = None
        self.t_changed = None        # stamp at which the values last changed
        self.backwards = False       # the last sample offered went back in time

    def update(self, t_s, values):
        """Take a sample stamped ``t_s`` [s sim time]; ``values`` a number or a sequence.

        Never raises for bad *values* (they are what is monitored); a non-finite stamp
        raises ValueError (that is a programming error of the caller)."""
        t = float(t_s)
        if not math.isfinite(t):
            raise ValueError(f'monitor {self.name}: non-finite stamp {t_s}')
        vals = _as_list(values)
        if self.t_last is not None and t < self.t_last:
            self.backwards = True
            return
        self.backwards = False
        if self.t_last is not None and t == self.t_last:
            self.values = vals        # a re-send of the same stamp
            return
        if self.values is None or not self._same(vals, self.values):
            self.t_changed = t
        self.values = vals
        self.t_last = t

    def _same(self, a, b):
        if len(a) != len(b):
            return False
        tol = self.frozen_tol
        isf = math.isfinite
        for x, y in zip(a, b):
            if not (isf(x) and isf(y)):
                if not (x == y or (x != x and y != y)):       # inf == inf, NaN and NaN
                    return False
            elif abs(x - y) > tol:
                return False
        return True

    def _bound(self, b, i):
        if isinstance(b, list):
            return b[i] if i < len(b) else None
        return b

    def check(self, t_s):
        """(level, reason) at sim time ``t_s``; the reason names the first failed condition."""
        t = float(t_s)
        if self.t_last is None:
            return ERROR, 'no data received'
        if self.backwards:
            return ERROR, 'stamp went backwards'
        values = self.values
        isf = math.isfinite
        for v in values:
            if not isf(v):
                i = next(i for i, v in enumerate(values) if not isf(v))
                return ERROR, f'non-finite value {values[i]} (component {i})'
        n = len(values)
        if self._n_fixed is not None and n != self._n_fixed:
            return ERROR, f'expected {self._n_fixed} components, got {n}'
        lo_l, hi_l = self._bound_lists(n)
        for v, lo, hi in zip(values, lo_l, hi_l):
            if v < lo or v > hi:
                i = next(i for i, (v, lo, hi) in enumerate(zip(values, lo_l, hi_l))
                         if v < lo or v > hi)
                v, lo, hi = values[i], lo_l[i], hi_l[i]
                return ERROR, f'value {v:.6g} out of range [{lo:.6g}, {hi:.6g}] (component {i})'
        age = t - self.t_last
        if age > self.stale_after_s:
            return ERROR, f'stale: last sample {age:.3f} s old (limit {self.stale_after_s:.3f} s)'
        if self.frozen_after_s is not None and t - self.t_changed > self.frozen_after_s:
            return ERROR, (f'frozen: unchanged for {t - self.t_changed:.3f} s '
                           f'(limit {self.frozen_after_s:.3f} s)')
        if age > self.warn_late_periods * self.period_s:
            return WARN, (f'late: last sample {age:.3f} s old (expected every '
                          f'{self.period_s:.3f} s)')
        return OK, ''


_SIGNAL_KEYS = ('group', 'period_s', 'lo', 'hi', 'stale_after_s', 'frozen_after_s',
                'frozen_tol', 'warn_late_periods')


class Monitor:
    """A set of named :class:`SignalMonitor` objects."""

    def __init__(self, monitors=()):
        self.monitors = {}
        self._sorted = None
        for m in monitors:
            self.add(m)

    def add(self, m):
        if m.name in self.monitors:
            raise ValueError(f'signal {m.name!r} is monitored twice')
        self.monitors[m.name] = m
        self._sorted = None
        return m

    def _names(self):
        """The signal names sorted (cached while the set of names is the same)."""
        key = tuple(self.monitors)
        if self._sorted is None or self._sorted[0] != key:
            self._sorted = (key, sorted(key))
        return self._sorted[1]

    @classmethod
    def from_params(cls, params, prefix='signals'):
        """Build from the nested parameter dict ``{signals: {name: {...}}}`` (see the module
        docstring); errors are ValueError naming the dotted key."""
        if not isinstance(params, dict):
            raise ValueError(f'monitor parameters must be a mapping, got {type(params).__name__}')
        sigs = params.get(prefix)
        if sigs is None:
            raise ValueError(f'missing parameter {prefix}')
        if not isinstance(sigs, dict) or not sigs:
            raise ValueError(f'parameter {prefix} must be a non-empty mapping of signals')
        mon = cls()
        for name in sorted(sigs):
            cfg = sigs[name]
            key = f'{prefix}.{name}'
            if not isinstance(cfg, dict):
                raise ValueError(f'parameter {key} must be a mapping, got {cfg!r}')
            bad = sorted(set(cfg) - set(_SIGNAL_KEYS))
            if bad:
                raise ValueError(f'unknown parameter {key}.{bad[0]} (known: {", ".join(_SIGNAL_KEYS)})')
            if 'period_s' not in cfg:
                raise ValueError(f'missing parameter {key}.period_s')
            mon.add(SignalMonitor(name, cfg['period_s'], lo=cfg.get('lo'), hi=cfg.get('hi'),
                                  stale_after_s=cfg.get('stale_after_s'),
                                  frozen_after_s=cfg.get('frozen_after_s'),
                                  frozen_tol=cfg.get('frozen_tol', 0.0),
                                  warn_late_periods=cfg.get('warn_late_periods', 2.0),
                                  group=cfg.get('group', 'plant'), _key=key))
        return mon

    def update(self, name, t_s, values):
        if name not in self.monitors:
            raise KeyError(f'unknown monitored signal {name!r}')
        self.monitors[name].update(t_s, values)

    def check(self, t_s):
        """[(name, level, reason)] of every signal, sorted by name."""
        mons = self.monitors
        return [(n, *mons[n].check(t_s)) for n in self._names()]

    def group_check(self, t_s, group):
        """(worst level, '; '-joined reasons of the failing signals) of one group."""
        res = [(n, lv, r) for n, lv, r in self.check(t_s) if self.monitors[n].group == group]
        if not res:
            raise KeyError(f'no monitored signal in group {group!r}')
        lv = worst(r[1] for r in res)
        reason = '; '.join(f'{n}: {r}' for n, l_, r in res if l_ == lv and l_ != OK)
        return lv, reason

    def group_valid(self, t_s, group):
        """True unless a signal of ``group`` is at ERROR (WARN is still valid)."""
        return self.group_check(t_s, group)[0] != ERROR

    @property
    def groups(self):
        return sorted({m.group for m in self.monitors.values()})


#: a starting configuration for the project's topics (docs/interfaces.md), 100 Hz lockstep.
#: The vectors are what the node feeds in: odom = [north, east, down, vn, ve, vd, p, q, r],
#: air_data = [tas, cas, alpha, beta], trajectory = [dy, dz, dy_dot, dz_dot, chi_T, gamma_T,
#: chi_T_dot, gamma_T_dot].  The frozen check on odom catches a plant that stopped integrating
#: (the position of a flying aircraft always changes).
DEFAULT_SIGNALS = {
    'signals': {
        'odom': {'group': 'plant', 'period_s': 0.01, 'stale_after_s': 0.1, 'frozen_after_s': 0.5,
                 'lo': [-1e6, -1e6, -1.5e4, -150.0, -150.0, -60.0, -3.0, -3.0, -3.0],
                 'hi': [1e6, 1e6, 100.0, 150.0, 150.0, 60.0, 3.0, 3.0, 3.0]},
        'air_data': {'group': 'plant', 'period_s': 0.01, 'stale_after_s': 0.1,
                     'lo': [15.0, 15.0, -0.5, -0.5], 'hi': [130.0, 130.0, 0.5, 0.5]},
        'trajectory': {'group': 'trajectory', 'period_s': 0.01, 'stale_after_s': 0.2,
                       'lo': [-5000.0, -5000.0, -150.0, -150.0, -7.0, -1.0, -1.0, -1.0],
                       'hi': [5000.0, 5000.0, 150.0, 150.0, 7.0, 1.0, 1.0, 1.0]},
    }
}
