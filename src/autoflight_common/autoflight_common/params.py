"""ROS-free parameter handling shared by the nodes and the headless loop.

A node's parameters are a nested dict (``'a.b.c' -> {'a': {'b': {'c': v}}}``), built by the
node from its ROS parameters (``ros.node_base.nested_params``) or by the headless loop from the
same parameter files (:func:`load_params_files`: merged in order per dotted name, as ROS does).
"""
import copy
import math


class ConfigError(ValueError):
    """A missing or invalid parameter: the node reports it in one line and exits with code 2."""


SKIP = ('use_sim_time',)


def nest(dotted, skip=SKIP):
    """{'a.b.c': v} -> {'a': {'b': {'c': v}}} (``skip`` names and qos_overrides dropped)."""
    out = {}
    for name, value in dotted.items():
        if name in skip or name.startswith('qos_overrides.'):
            continue
        d = out
        parts = name.split('.')
        for k in parts[:-1]:
            d = d.setdefault(k, {})
        d[parts[-1]] = value
    return out


def flatten(nested, prefix=''):
    """{'a': {'b': {'c': v}}} -> {'a.b.c': v} (lists are values, as ROS parameters)."""
    out = {}
    for k, v in nested.items():
        name = f'{prefix}{k}'
        if isinstance(v, dict):
            out.update(flatten(v, name + '.'))
        else:
            out[name] = v
    return out


def merge_nested(base, dotted_updates):
    """Apply {dotted.name: value} updates to a copy of a nested dict."""
    out = copy.deepcopy(base)
    for name, value in dotted_updates.items():
        d = out
        parts = name.split('.')
        for k in parts[:-1]:
            d = d.setdefault(k, {})
        d[parts[-1]] = value
    return out


#: path -> ((st_mtime_ns, st_size), parsed document) of the files read by load_yaml_file
_YAML_CACHE = {}


def load_yaml_file(path):
    """The parsed YAML document of a file, parsed once per process while the file is unchanged
    (its mtime and size): every node of a headless graph, each flight of a campaign worker and
    each plant reads the same aircraft files.  Parsed with libyaml's safe loader (CSafeLoader,
    ~10x faster than PyYAML's: the same documents) where PyYAML has it.  A deep copy each time
    (callers may change it); OSError and yaml.YAMLError as ``yaml.safe_load``."""
    import os
    import yaml
    key = os.path.abspath(path)
    st = os.stat(key)
    sig = (st.st_mtime_ns, st.st_size)
    hit = _YAML_CACHE.get(key)
    if hit is None or hit[0] != sig:
        with open(key) as fh:
            hit = (sig, yaml.load(fh, Loader=getattr(yaml, 'CSafeLoader', yaml.SafeLoader)))
        _YAML_CACHE[key] = hit
    return copy.deepcopy(hit[1])


def read_params_file(path):
    """The mapping of one ROS 2 parameter file ({} when empty), or a ConfigError of one line
    naming the file: missing, not valid YAML, not a mapping of node names."""
    import yaml
    try:
        data = load_yaml_file(path)
    except OSError as e:
        raise ConfigError(f'parameter file {path}: {e.strerror or e}') from None
    except yaml.YAMLError as e:
        mark = getattr(e, 'problem_mark', None)
        where = f' (line {mark.line + 1})' if mark is not None else ''
        raise ConfigError(f'parameter file {path} is not valid YAML{where}: '
                          f'{getattr(e, "problem", None) or e}') from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f'parameter file {path}: expected a mapping of node names, '
                          f'got {type(data).__name__}')
    return data


def node_params(datas, node):
    """The nested parameters of ``node`` from parsed parameter files (read_params_file), merged
    in order per dotted parameter name (what ``--params-file a --params-file b`` gives it)."""
    dotted = {}
    for data in datas:
        for key in ('/**', node, '/' + node):
            sec = (data.get(key) or {}).get('ros__parameters') or {}
            dotted.update(flatten(sec))
    return nest(dotted)


def load_params_files(files, node):
    """The nested parameters of ``node`` from ROS 2 parameter files (node_params)."""
    return node_params([read_params_file(f) for f in files], node)


def get(d, path, default=None, required=False):
    """Value at a dotted ``path`` of a nested dict (ConfigError when required and missing)."""
    cur = d
    for k in path.split('.'):
        if not isinstance(cur, dict) or k not in cur:
            if required:
                raise ConfigError(f'missing parameter {path}')
            return default
        cur = cur[k]
    return cur


def num(d, path, default=None):
    """A finite number at ``path`` (required when ``default`` is None)."""
    return finite_float(get(d, path, default, required=default is None), f'parameter {path}')


def closest(name, names):
    """The closest of ``names`` to a misspelt ``name`` (None when none is close)."""
    import difflib
    c = difflib.get_close_matches(str(name), [str(n) for n in names], n=1, cutoff=0.6)
    return c[0] if c else None


def unknown_names(given, known, section=''):
    """The problems of the keys of ``given`` not in ``known``: 'unknown parameter s.k (did you
    mean s.x?)' each."""
    pre = f'{section}.' if section else ''
    out = []
    for k in given:
        if k not in known:
            c = closest(k, known)
            out.append(f'unknown parameter {pre}{k}' + (f' (did you mean {pre}{c}?)' if c else ''))
    return out


def dataclass_from(cls, mapping, section=''):
    """A config dataclass from a mapping of (some of) its fields, the rest at their defaults:
    every unknown key at once is a ConfigError naming ``section.key`` and the closest field; a
    number is given as a float (strings, booleans, None and lists as they are); a missing
    required field or the dataclass's own checks raise ConfigError."""
    import dataclasses
    d = dict(mapping or {})
    if not isinstance(mapping or {}, dict):
        raise ConfigError(f'parameter {section} must be a mapping, got {type(mapping).__name__}')
    names = [f.name for f in dataclasses.fields(cls)]
    bad = unknown_names(d, names, section)
    if bad:
        raise ConfigError('; '.join(bad))
    conv = {k: float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v
            for k, v in d.items()}
    try:
        return cls(**conv)
    except TypeError as e:
        raise ConfigError(f'{section}: {e}' if section else str(e)) from None
    except ValueError as e:
        if isinstance(e, ConfigError):
            raise
        raise ConfigError(f'{section}: {e}' if section else str(e)) from None


def finite_float(value, name, error=ConfigError):
    """``value`` as a finite float, or ``error`` ('<name> must be a number' / 'must be finite'):
    the one finite-number check of parameters and requests (booleans are not numbers)."""
    if isinstance(value, bool):
        raise error(f'{name} must be a number, got {value!r}')
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise error(f'{name} must be a number, got {value!r}') from None
    if not math.isfinite(v):
        raise error(f'{name} must be finite, got {value!r}')
    return v
