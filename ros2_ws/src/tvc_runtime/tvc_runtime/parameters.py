"""Declare a :class:`tvc_model.param_spec.ParamSpec` on an rclpy node.

:func:`declare_spec` is the one way a TVC node declares its parameters: each
:class:`~tvc_model.param_spec.Param` becomes a ROS parameter with a real
``ParameterDescriptor`` (description with unit, floating-point or integer
range, ``read_only`` unless the parameter is dynamic, choices in
``additional_constraints``), so ``ros2 param describe`` shows what the spec
says.  The spec's rules hold at start-up and at run time alike:

* an integer given for a float parameter (a YAML ``kp: 100000`` or
  ``-p kp:=100000``) is converted, at start-up and in ``set_parameters``;
* ``-p name:=[]`` (a value of no type) is an empty list for a list
  parameter and refused for any other;
* every other refusal (type, range, choices, non-finite) raises
  :class:`~tvc_model.param_spec.ParamSpecError` at start-up (the runner turns
  it into exit status 2) and returns ``successful=False`` with the reason at
  run time;
* a run-time change must also stay inside the parameter's ``live`` envelope
  (:meth:`~tvc_model.param_spec.Param.check_live`), and every accepted one is
  logged at WARN with the old and the new value and counted
  (:func:`parameter_changes`, for the node's /diagnostics): anyone on the DDS
  domain can ask for one;
* ``use_sim_time`` (rclpy's own, the node's clock source) is a safety
  parameter like the spec's read-only ones: set at start-up, a run-time change
  is refused (:data:`CLOCK_SOURCE`).
"""

from __future__ import annotations

import weakref
from typing import Any, Callable

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.node import Node
from rclpy.parameter import Parameter

from tvc_model.param_spec import Param, ParamSpec, ParamSpecError
from tvc_model.params import PLATFORM_FILE, Platform, load_platform


_CHANGES: 'weakref.WeakKeyDictionary[Node, int]' = weakref.WeakKeyDictionary()
#: rclpy's clock-source parameter: switching it under a running node would stop its clock at the
#: last /clock (staleness checks and watchdogs on the node clock would no longer fire).
CLOCK_SOURCE = 'use_sim_time'


def parameter_changes(node: Node) -> int:
    """Run-time parameter changes accepted on ``node`` so far (0 for a node without a spec)."""
    return _CHANGES.get(node, 0)


def descriptor(p: Param) -> ParameterDescriptor:
    """The ROS descriptor of one parameter."""
    d = ParameterDescriptor(description=p.text(), read_only=not p.dynamic)
    if p.choices:
        d.additional_constraints = 'one of: ' + ', '.join(p.choices)
    if p.lo is not None:
        if p.kind is int:
            d.integer_range = [IntegerRange(from_value=int(p.lo), to_value=int(p.hi), step=1)]
        else:
            d.floating_point_range = [FloatingPointRange(from_value=float(p.lo),
                                                         to_value=float(p.hi), step=0.0)]
    return d


def _as_spec_type(p: Param, param: Parameter) -> Parameter:
    """``param`` with an integer (or integer array) converted for a float parameter."""
    if p.kind is not float:
        return param
    if param.type_ == Parameter.Type.INTEGER:
        return Parameter(param.name, Parameter.Type.DOUBLE, float(param.value))
    if param.type_ == Parameter.Type.INTEGER_ARRAY and p.is_list:
        return Parameter(param.name, Parameter.Type.DOUBLE_ARRAY, [float(v) for v in param.value])
    return param


def declare_spec(node: Node, spec: ParamSpec,
                 on_change: Callable[[dict[str, Any]], str | None] | None = None) -> dict[str, Any]:
    """Declare every parameter of ``spec`` on ``node``; return the start-up values.

    Parameters
    ----------
    node : rclpy.node.Node
        The node; its command-line and YAML overrides apply.
    spec : ParamSpec
        The node's parameters.
    on_change : callable, optional
        Called with ``{name: new value}`` for an accepted run-time change of the
        spec's dynamic parameters, after the spec's own checks; returns a reason
        to refuse the change, or None to accept it (the node applies it there).

    Returns
    -------
    dict
        ``{name: value}`` after overrides, every value checked by the spec.

    Raises
    ------
    ParamSpecError
        If an override is refused by the spec.
    """
    # rclpy keeps the overrides from --ros-args and --params-file here and
    # refuses an INTEGER override of a DOUBLE declaration; convert first.
    overrides = node._parameter_overrides
    values: dict[str, Any] = {}
    for p in spec:
        if p.name not in overrides:
            values[p.name] = p.default
        elif overrides[p.name].type_ == Parameter.Type.NOT_SET:
            # `-p name:=[]` (or `name: []` in YAML) carries no type: an empty list, or no value at all
            if not p.is_list:
                raise ParamSpecError(f'{p.name}: no value given')
            values[p.name] = []
        else:
            overrides[p.name] = _as_spec_type(p, overrides[p.name])
            values[p.name] = p.check(overrides[p.name].value)
    node.declare_parameters('', [(p.name, values[p.name], descriptor(p)) for p in spec])

    def pre_set(params: list[Parameter]) -> list[Parameter]:
        return [_as_spec_type(spec[q.name], q) if q.name in spec else q for q in params]

    def on_set(params: list[Parameter]) -> SetParametersResult:
        changes = {}
        for q in params:
            if q.name == CLOCK_SOURCE and q.value != node.get_parameter(CLOCK_SOURCE).value:
                reason = f'{CLOCK_SOURCE}: refused at run time, the clock source is read-only (set it at start-up)'
                node.get_logger().warning(f'refused run-time change: {reason}', throttle_duration_sec=1.0)
                return SetParametersResult(successful=False, reason=reason)
            if q.name not in spec:
                continue
            try:
                changes[q.name] = spec[q.name].check_live(q.value)
            except ParamSpecError as exc:
                node.get_logger().warning(f'refused run-time change: {exc}', throttle_duration_sec=1.0)
                return SetParametersResult(successful=False, reason=str(exc))
        reason = on_change(changes) if (on_change is not None and changes) else None
        if reason is None and changes:
            _CHANGES[node] = _CHANGES.get(node, 0) + len(changes)
            for name, new in changes.items():
                node.get_logger().warning(f'parameter {name} changed at run time: '
                                          f'{node.get_parameter(name).value!r} -> {new!r}')
        return SetParametersResult(successful=reason is None, reason=reason or '')

    node.add_pre_set_parameters_callback(pre_set)
    node.add_on_set_parameters_callback(on_set)
    _CHANGES[node] = 0
    return values


def declare_platform_spec(node: Node, spec_of: Callable[[Platform], ParamSpec],
                          on_change: Callable[[dict[str, Any]], str | None] | None = None
                          ) -> tuple[Platform, dict[str, Any]]:
    """Load the platform named by the ``platform_file`` override, then declare ``spec_of(platform)``.

    For nodes whose defaults come from the platform (the DAQ rate, the valve's
    full scale): ``spec_of`` builds the spec for the platform the node runs
    on, and must contain :data:`tvc_model.params.PLATFORM_FILE`.

    Returns
    -------
    (Platform, dict)
        The platform and the start-up values (as :func:`declare_spec`).

    Raises
    ------
    tvc_model.params.ParameterError
        On an unreadable or invalid platform file (a ValueError).
    ParamSpecError
        If an override is refused by the spec.
    """
    given = node._parameter_overrides.get(PLATFORM_FILE.name)
    path = PLATFORM_FILE.check(given.value) if given is not None else PLATFORM_FILE.default
    platform = load_platform(path)
    return platform, declare_spec(node, spec_of(platform), on_change)
