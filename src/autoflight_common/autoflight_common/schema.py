"""Declared parameters (ROS-free): one schema per node, read by the node (ROS declarations
with a ParameterDescriptor each), by the headless loop and by ``autoflight params NODE``.

A :class:`Param` is one dotted parameter name with its type, default, unit, range and
description; a ``*`` segment stands for any one name (e.g. ``signals.*.max_abs``).  A
:class:`Schema` checks given values (a parameter file's, the command line's, a set at run
time) and reports every problem at once: an undeclared name (with the closest declared one),
a wrong type, a value out of range or not one of its choices.  The cores keep their own
checks of what only they can judge (a plan, a gain schedule's consistency).
"""
import dataclasses
import math
from dataclasses import dataclass

from .params import ConfigError, closest, flatten

#: a parameter without a default: declared only when given (the core says if it is needed)
NO_DEFAULT = None

#: parameter types: the value's Python type(s); a list type takes a list of the element type
_TYPES = {
    'float': (float, int), 'int': (int,), 'bool': (bool,), 'str': (str,),
    'float[]': (float, int), 'int[]': (int,), 'bool[]': (bool,), 'str[]': (str,),
}

#: names every ROS node has (rclpy's own), never in a schema
ROS_OWN = ('use_sim_time', 'start_type_description_service')


def finite(x):
    """True for a real number (int or float, not bool) that is finite."""
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def type_of(value):
    """The schema type of a default value."""
    if isinstance(value, bool):
        return 'bool'
    if isinstance(value, int):
        return 'int'
    if isinstance(value, float):
        return 'float'
    if isinstance(value, str):
        return 'str'
    if isinstance(value, (list, tuple)) and value:
        return type_of(value[0]) + '[]'
    raise TypeError(f'no parameter type for default {value!r}: give type=')


@dataclass(frozen=True)
class Param:
    """One declared parameter. ``type`` follows the default unless given ('float', 'int',
    'bool', 'str' or a list of one of them: 'float[]' ...)."""
    name: str
    default: object = NO_DEFAULT
    unit: str = ''
    description: str = ''
    min: float = None
    max: float = None
    choices: tuple = ()
    read_only: bool = False
    type: str = None
    #: for a list: its length (None: any)
    length: int = None
    #: a float parameter may be +-inf (e.g. 'never'); NaN never
    allow_inf: bool = False

    def __post_init__(self):
        if self.type is None:
            object.__setattr__(self, 'type', type_of(self.default))
        if self.type not in _TYPES:
            raise ValueError(f'parameter {self.name}: unknown type {self.type!r}')
        if isinstance(self.default, tuple):
            object.__setattr__(self, 'default', list(self.default))

    @property
    def is_list(self):
        return self.type.endswith('[]')

    def coerce(self, value):
        """``value`` as this parameter's type (an int where a float is declared is a float),
        or raise ValueError naming the problem."""
        ok = _TYPES[self.type]

        def one(v):
            if isinstance(v, bool) and bool not in ok:
                raise ValueError
            if not isinstance(v, ok):
                raise ValueError
            return float(v) if self.type.startswith('float') else v
        try:
            if self.is_list:
                if not isinstance(value, (list, tuple)):
                    raise ValueError
                out = [one(v) for v in value]
            else:
                out = one(value)
        except ValueError:
            raise ValueError(f'{self.name} must be {_describe(self.type)}, got {value!r}') from None
        vals = out if self.is_list else [out]
        if self.is_list and self.length is not None and len(out) != self.length:
            raise ValueError(f'{self.name} must have {self.length} values, got {len(out)}')
        for v in vals:
            if self.type.startswith('float') and not (
                    math.isfinite(v) or (self.allow_inf and not math.isnan(v))):
                raise ValueError(f'{self.name} must be finite, got {v}')
            if self.min is not None and v < self.min:
                raise ValueError(f'{self.name} must be >= {self.min:g}, got {v!r}')
            if self.max is not None and v > self.max:
                raise ValueError(f'{self.name} must be <= {self.max:g}, got {v!r}')
            if self.choices and v not in self.choices:
                raise ValueError(f'{self.name} must be one of {", ".join(map(str, self.choices))}, '
                                 f'got {v!r}')
        return out

    def matches(self, name):
        if '*' not in self.name:
            return name == self.name
        a, b = self.name.split('.'), name.split('.')
        return len(a) == len(b) and all(x in ('*', y) for x, y in zip(a, b))

    def describe(self):
        """One line of ``autoflight params``."""
        rng = ''
        if self.min is not None or self.max is not None:
            lo = '' if self.min is None else f'{self.min:g}'
            hi = '' if self.max is None else f'{self.max:g}'
            rng = f'[{lo}, {hi}]'
        if self.choices:
            rng = '{' + ', '.join(map(str, self.choices)) + '}'
        default = '(none)' if self.default is NO_DEFAULT else repr(self.default)
        ro = ' read-only' if self.read_only else ''
        return self.name, self.type + ro, self.unit or '-', default, rng or '-', self.description


def _describe(t):
    base = {'float': 'a number', 'int': 'an integer', 'bool': 'true or false', 'str': 'a string'}
    return f'a list of {base[t[:-2]].split(" ", 1)[1]}s' if t.endswith('[]') else base[t]


def from_dataclass(prefix, cls, units=None, descriptions=None, **per_field):
    """The parameters ``prefix.<field>`` of a config dataclass, with its defaults (a field
    without a default has none). ``units``/``descriptions``: {field: text}; ``per_field``:
    {field: dict of further Param arguments (min, max, choices, type)}."""
    out = []
    for f in dataclasses.fields(cls):
        if f.default is not dataclasses.MISSING:
            default = f.default
        elif f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        else:
            default = NO_DEFAULT
        kw = dict(per_field.get(f.name, {}))
        if default is not NO_DEFAULT and 'type' not in kw:
            try:
                kw['type'] = type_of(default)
            except TypeError:
                default = NO_DEFAULT
        if default is NO_DEFAULT and 'type' not in kw:
            kw['type'] = 'float'
        out.append(Param(f'{prefix}.{f.name}' if prefix else f.name, default,
                         unit=(units or {}).get(f.name, ''),
                         description=(descriptions or {}).get(f.name, ''), **kw))
    return out


class Schema:
    """The declared parameters of one node."""

    def __init__(self, node, params):
        self.node = node
        self.params = []
        seen = set()
        for p in params:
            if p.name in seen:
                raise ValueError(f'{node}: parameter {p.name} declared twice')
            seen.add(p.name)
            self.params.append(p)
        self._exact = {p.name: p for p in self.params if '*' not in p.name}
        self._wild = [p for p in self.params if '*' in p.name]

    def __add__(self, more):
        return Schema(self.node, self.params + list(more))

    def find(self, name):
        p = self._exact.get(name)
        if p is None:
            p = next((w for w in self._wild if w.matches(name)), None)
        return p

    def suggest(self, name):
        names = list(self._exact) + [w.name for w in self._wild]
        c = closest(name, names)
        if c is not None:
            return c
        head, _, last = name.rpartition('.')    # a misspelt last part under a known section
        c = closest(last, [n.rpartition('.')[2] for n in names if n.rpartition('.')[0] == head])
        return None if c is None else (f'{head}.{c}' if head else c)

    def check(self, dotted, skip_ros=True):
        """(coerced {name: value}, [problems]) of given dotted values, every problem at once."""
        out, problems = {}, []
        for name, value in dotted.items():
            if skip_ros and (name in ROS_OWN or name.startswith('qos_overrides.')):
                continue
            p = self.find(name)
            if p is None:
                s = self.suggest(name)
                problems.append(f'unknown parameter {name}' + (f' (did you mean {s}?)' if s else ''))
                continue
            try:
                out[name] = p.coerce(value)
            except ValueError as e:
                problems.append(str(e))
        return out, problems

    def validate(self, dotted, what=None):
        """The coerced values, or ConfigError naming the node and every problem."""
        out, problems = self.check(dotted)
        if problems:
            raise ConfigError(f'{what or self.node}: ' + '; '.join(problems))
        return out

    def validate_nested(self, nested, what=None):
        return self.validate(flatten(nested), what)

    def declared(self, given):
        """{name: value} of what a node declares: every parameter with a default (the given
        value where there is one) and every given one (a wildcard's, one without default)."""
        out = {p.name: p.default for p in self.params
               if '*' not in p.name and p.default is not NO_DEFAULT}
        out.update(given)
        return out

    def default(self, name):
        """The declared default of ``name`` (KeyError when not declared)."""
        return self._exact[name].default

    def rows(self):
        return [p.describe() for p in self.params]

    def table(self):
        """The schema as text: name, type, unit, default, range, description."""
        rows = [('name', 'type', 'unit', 'default', 'range', 'description')] + self.rows()
        w = [max(len(str(r[i])) for r in rows) for i in range(5)]
        lines = []
        for r in rows:
            lines.append('  '.join(str(c).ljust(w[i]) for i, c in enumerate(r[:5])) + '  ' + r[5])
        return '\n'.join(x.rstrip() for x in lines)


def modes_param(description):
    """The parameter ``modes`` of a node whose wiring follows the auto-flight modes (read by
    ``registry.NodeSpec`` to choose its inputs: fixed once the node runs)."""
    from .modes import MODES_DEFAULT
    return Param('modes', MODES_DEFAULT, '', description, read_only=True)


#: the parameters of every lockstep node (``ros.node_base.LockstepNode``, the headless loop)
LOCKSTEP = [
    Param('outer_rate_hz', 100.0, 'Hz', 'rate of the outer loops (trajectory generation and '
          'control, command transformation, autopilot, system automation); divides the plant rate',
          min=1e-3, read_only=True),
    Param('input_timeout_s', 0.5, 's', 'an optional trigger input absent this long (wall time) '
          'after the others of its stamp is declared absent', min=0.0, read_only=True),
    Param('wait_log_s', 5.0, 's', 'waiting this long (wall time) for the inputs of one stamp is '
          'said once, with the missing inputs and their publishers (0: never)', min=0.0,
          read_only=True),
    Param('floor', False, '', 'make bench: after the first step, re-publish its outputs with '
          'the new stamp instead of computing (the cost of the messages alone)', read_only=True),
    Param('clock', 'lockstep', '', 'lockstep: joined by stamp; realtime: on the plant stamps as '
          'they come, other nodes\' outputs taken as the newest', choices=('lockstep', 'realtime'),
          read_only=True),
    Param('faults', '', '', 'injected faults: a JSON list of KIND:TARGET@T[+DUR] '
          '(autoflight_common.faults)', read_only=True),
]


#: the parameter of every node that reads the aircraft state (registry ``Input.state``: the
#: plant's truth, or the navigation solution; ``autoflight fly --sensors``)
STATE = [
    Param('state_source', 'plant', '', "the aircraft state the node reads: plant (the plant's "
          "truth: plant/odom, plant/imu, plant/air_data) or navigation (the navigation solution "
          "on the same forms: nav/odom, nav/imu, nav/air_data)", choices=('plant', 'navigation'),
          read_only=True),
    Param('takeoff_landing', False, '', 'takeoff_landing_node runs (a plan with a takeoff: or '
          'landing: block): the node takes its inputs of the module too (registry '
          'Input.takeoff_landing)', read_only=True),
]


def section_node(key):
    """The node name of a parameter file's section (``/uav1/plant_sim_node`` -> plant_sim_node;
    ``/**`` -> ``**``)."""
    return str(key).strip('/').rpartition('/')[2]


def check_files(files, node_names):
    """Every problem of ROS parameter files for the registry's nodes ``node_names`` at once, as
    one ConfigError: a file missing or not valid YAML, a section of no known node (with the
    closest node name), an undeclared or invalid parameter of a node (with the closest name)."""
    from .params import node_params, read_params_file
    from .registry import NODES
    problems, datas = [], []
    for f in files:
        try:
            data = read_params_file(f)
        except ConfigError as e:
            problems.append(str(e))
            continue
        datas.append(data)
        for key in data:
            n = section_node(key)
            if n != '**' and n not in NODES:
                c = closest(n, NODES)
                problems.append(f'parameter file {f}: no node {key}'
                                + (f' (did you mean {c}?)' if c else ''))
    if problems:
        raise ConfigError('; '.join(problems))
    for n in node_names:
        _, pr = NODES[n].schema().check(flatten(node_params(datas, n)))
        problems += [f'{n}: {x}' for x in pr]
    if problems:
        raise ConfigError('parameters: ' + '; '.join(problems))
