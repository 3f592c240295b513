"""Node parameter specifications: one declaration per parameter, ROS-free.

A :class:`ParamSpec` lists a node's parameters as :class:`Param` entries (name,
default, unit, description, range or choices, whether it may change at run
time).  It is the only place a node's defaults are written: the node declares
the spec on itself (:func:`tvc_runtime.parameters.declare_spec` builds the ROS
descriptors from it and enforces the same rules on run-time changes), and the
offline tools (replay, evaluate, the launcher) read defaults, choice lists and
descriptions from the same object.

Value rules (:meth:`Param.check`), the same at start-up and at run time:

* the type is the default's type; an integer is accepted for a float parameter
  (YAML ``kp: 100000``) and converted; a bool is never a number;
* floats must be finite; numbers must lie in ``[lo, hi]`` when a range is given;
* strings must be one of ``choices`` when choices are given;
* lists keep the element type of the default (an empty default list is a list
  of strings).

Safety parameters (:attr:`Param.is_safety`: limits, timeouts, staleness and
watchdog periods, the serial port, the clock source, the period the chain is
timed by, a guard) are read-only at run time on every node: anyone on the DDS
domain can ask for a change, and none of these may move under a running rig.
A parameter is one by its name (:data:`SAFETY_WORDS`) or by ``safety=True``
where its name does not say so; ``test_bringup_safety_parameters.py`` walks
every node spec of the graphs and refuses a dynamic one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Iterable, Iterator, Mapping

_SCALARS = (bool, int, float, str)
#: Words of a parameter name (split at ``.`` and ``_``) that make it a safety parameter.
SAFETY_WORDS = frozenset({'limit', 'timeout', 'stale', 'watchdog', 'age', 'guard', 'port', 'baud', 'clock',
                          'sim', 'margin', 'platform'})


class ParamSpecError(ValueError):
    """A value that a parameter specification refuses (type, range, choices)."""


def _kind(value: Any) -> type:
    """The parameter kind of a default: bool, int, float, str, or a list's element kind."""
    if isinstance(value, bool):
        return bool
    for k in (int, float, str):
        if isinstance(value, k):
            return k
    raise TypeError(f'unsupported parameter default {value!r} ({type(value).__name__})')


@dataclass(frozen=True)
class Param:
    """One parameter of a node.

    Parameters
    ----------
    name : str
        Parameter name (dots for groups, e.g. ``p.kp``).
    default : bool, int, float, str or list of one of them
        Default value; its type is the parameter's type.
    description : str
        What the parameter sets, and why a user would change it.
    unit : str
        SI unit of the value (``''`` for dimensionless, counts, names, flags).
    lo, hi : float, optional
        Closed range of a numeric parameter (both or neither).
    choices : tuple of str
        Allowed values of a string parameter.
    dynamic : bool
        Whether the value may change at run time (otherwise read-only once the
        node has started).
    live : (float, float), optional
        The envelope of a run-time change of a dynamic numeric parameter: a
        start-up override may use the whole range, a change while the node
        runs (anyone on the DDS domain can ask for one) must stay inside
        ``live`` (closed).
    safety : bool
        A safety parameter whose name does not say so (:attr:`is_safety`).
    """

    name: str
    default: Any
    description: str
    unit: str = ''
    lo: float | None = None
    hi: float | None = None
    choices: tuple[str, ...] = ()
    dynamic: bool = False
    live: tuple[float, float] | None = None
    safety: bool = False

    def __post_init__(self) -> None:
        if (self.lo is None) != (self.hi is None):
            raise TypeError(f'{self.name}: give both lo and hi, or neither')
        if self.lo is not None:
            if self.kind not in (int, float) or self.is_list:
                raise TypeError(f'{self.name}: only a numeric parameter has a range')
            if not self.lo <= self.hi:
                raise TypeError(f'{self.name}: empty range [{self.lo}, {self.hi}]')
        if self.live is not None:
            if not self.dynamic or self.lo is None:
                raise TypeError(f'{self.name}: only a dynamic parameter with a range has a live envelope')
            if not self.lo <= self.live[0] <= self.live[1] <= self.hi:
                raise TypeError(f'{self.name}: live envelope {self.live} outside [{self.lo}, {self.hi}]')
            object.__setattr__(self, 'live', (self.live[0], self.live[1]))
        if self.choices and (self.kind is not str):
            raise TypeError(f'{self.name}: only a string parameter has choices')
        if not self.description:
            raise TypeError(f'{self.name}: a parameter needs a description')
        object.__setattr__(self, 'choices', tuple(self.choices))
        # The default itself must pass the rules.
        object.__setattr__(self, 'default', self.check(self.default))

    @property
    def is_safety(self) -> bool:
        """Whether this is a safety parameter (``safety``, or a word of :data:`SAFETY_WORDS` in its name)."""
        return self.safety or not SAFETY_WORDS.isdisjoint(self.name.replace('.', '_').split('_'))

    @property
    def is_list(self) -> bool:
        """Whether the parameter is an array."""
        return isinstance(self.default, (list, tuple))

    @property
    def kind(self) -> type:
        """bool, int, float or str: the (element) type of the parameter."""
        if self.is_list:
            return _kind(self.default[0]) if self.default else str
        return _kind(self.default)

    def text(self) -> str:
        """Description with unit, range and choices, as shown by ``ros2 param describe``."""
        s = self.description + (f' [{self.unit}]' if self.unit else '')
        if self.lo is not None:
            s += f'; range {self.lo:g} .. {self.hi:g}'
        if self.live is not None:
            s += f'; at run time {self.live[0]:g} .. {self.live[1]:g}'
        if self.choices:
            s += '; one of: ' + ', '.join(self.choices)
        return s

    def check_live(self, value: Any) -> Any:
        """:meth:`check` plus the run-time envelope ``live`` (a change while the node runs)."""
        value = self.check(value)
        if self.live is not None and not self.live[0] <= value <= self.live[1]:
            raise ParamSpecError(f'{self.name}: {value!r} is outside the run-time envelope '
                                 f'[{self.live[0]:g}, {self.live[1]:g}]' + (f' {self.unit}' if self.unit else '')
                                 + ' (a wider value only at start-up)')
        return value

    def _scalar(self, value: Any, kind: type) -> Any:
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if kind is bool:
            ok = isinstance(value, bool)
        elif kind in (int, float):
            ok = isinstance(value, kind) and not isinstance(value, bool)
        else:
            ok = isinstance(value, str)
        if not ok:
            raise ParamSpecError(f'{self.name}: expected {kind.__name__}, got {value!r}')
        if kind is float and not math.isfinite(value):
            raise ParamSpecError(f'{self.name}: {value!r} is not finite')
        if self.lo is not None and not self.lo <= value <= self.hi:
            raise ParamSpecError(f'{self.name}: {value!r} is outside [{self.lo:g}, {self.hi:g}]'
                                 + (f' {self.unit}' if self.unit else ''))
        if self.choices and value not in self.choices:
            raise ParamSpecError(f'{self.name}: {value!r} is not one of {", ".join(self.choices)}')
        return value

    def check(self, value: Any) -> Any:
        """The value as the node will hold it, or :class:`ParamSpecError` with the reason."""
        if self.is_list:
            if not isinstance(value, (list, tuple)):
                raise ParamSpecError(f'{self.name}: expected a list, got {value!r}')
            kind = self.kind
            if not self.default and value:
                kind = _kind(value[0]) if isinstance(value[0], _SCALARS) else str
                if kind is not str:
                    raise ParamSpecError(f'{self.name}: expected a list of str, got {value!r}')
            return [self._scalar(v, kind) for v in value]
        return self._scalar(value, self.kind)


@dataclass(frozen=True)
class ParamSpec:
    """The parameters of one node, in declaration order.

    Parameters
    ----------
    node : str
        The node's default name (used in messages and in YAML ``/**/node`` keys).
    params : sequence of Param
        Its parameters; names must be unique.
    """

    node: str
    params: tuple[Param, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        object.__setattr__(self, 'params', tuple(self.params))
        names = [p.name for p in self.params]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise TypeError(f'{self.node}: parameters declared twice: {sorted(dup)}')

    def __iter__(self) -> Iterator[Param]:
        return iter(self.params)

    def __contains__(self, name: str) -> bool:
        return any(p.name == name for p in self.params)

    def __getitem__(self, name: str) -> Param:
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(f'{self.node} has no parameter {name!r}')

    def names(self) -> list[str]:
        """Parameter names in declaration order."""
        return [p.name for p in self.params]

    def defaults(self) -> dict[str, Any]:
        """Every parameter's default value."""
        return {p.name: p.default for p in self.params}

    def resolve(self, overrides: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """Defaults with ``overrides`` applied, each checked; unknown names are refused.

        Raises
        ------
        ParamSpecError
            On an unknown name or a value a parameter refuses.
        """
        values = self.defaults()
        for name, value in (overrides or {}).items():
            if name not in self:
                raise ParamSpecError(f'{self.node} has no parameter {name!r}')
            values[name] = self[name].check(value)
        return values

    def extended(self, params: Iterable[Param]) -> 'ParamSpec':
        """This spec with more parameters appended (a node built on a shared base)."""
        return ParamSpec(self.node, self.params + tuple(params))

    def renamed(self, node: str) -> 'ParamSpec':
        """The same parameters under another node name."""
        return ParamSpec(node, self.params)


    def override_problems(self, overrides: Mapping[str, Any]) -> list[str]:
        """What is wrong with a set of overrides: unknown names, refused values, repeated defaults.

        An override file (``config/<node>.yaml``) holds deliberate changes
        only: a value equal to the default would be a second place the default
        is written, and drifts from it when the spec changes.
        """
        out = []
        for name, value in overrides.items():
            if name not in self:
                out.append(f'{self.node}: unknown parameter {name!r}')
                continue
            try:
                checked = self[name].check(value)
            except ParamSpecError as exc:
                out.append(f'{self.node}: {exc}')
                continue
            if checked == self[name].default:
                out.append(f'{self.node}: {name} = {value!r} repeats the default')
        return out


def yaml_parameters(data: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """``{node name: {dotted parameter name: value}}`` of a parsed ROS 2 parameter file.

    Node keys may carry a namespace or wildcard (``/**/controller``,
    ``/tvc/controller``); nested mappings under ``ros__parameters`` are
    parameter groups (``p: {kp: 1}`` is ``p.kp``).
    """
    def flat(tree: Mapping[str, Any], prefix: str = '') -> dict[str, Any]:
        out: dict[str, Any] = {}
        for k, v in tree.items():
            if isinstance(v, Mapping):
                out.update(flat(v, f'{prefix}{k}.'))
            else:
                out[f'{prefix}{k}'] = v
        return out

    nodes = {}
    for key, section in (data or {}).items():
        if not isinstance(section, Mapping) or 'ros__parameters' not in section:
            raise ParamSpecError(f'{key}: expected a ros__parameters section')
        nodes[str(key).rsplit('/', 1)[-1]] = flat(section['ros__parameters'] or {})
    return nodes
