"""Declaring ROS parameters with descriptors (description, range, read-only).

Takes the node as an argument and builds only ``rcl_interfaces`` messages, so
it stays free of rclpy imports; the ``*_node.py`` modules call it.
"""

from __future__ import annotations

from typing import Any, Sequence

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor


def declare(node: Any, name: str, default: Any, description: str, *,
            lo: float | None = None, hi: float | None = None,
            choices: Sequence[str] = (), read_only: bool = False) -> Any:
    """Declare ``name`` on ``node`` and return its (possibly overridden) value.

    Parameters
    ----------
    node : rclpy.node.Node
        The node declaring the parameter.
    name, default, description : str, any, str
        Parameter name, default value (its type is the parameter's type) and
        description (state the unit).
    lo, hi : float, optional
        Closed range; a FloatingPointRange for float defaults, an IntegerRange
        for int defaults.
    choices : sequence of str
        Allowed string values, stated in ``additional_constraints`` (the node
        validates them itself: ROS descriptors have no enumerations).
    read_only : bool
        Whether the parameter can only be set at start-up.
    """
    d = ParameterDescriptor(description=description, read_only=read_only)
    if choices:
        d.additional_constraints = 'one of: ' + ', '.join(choices)
    if lo is not None and hi is not None:
        if isinstance(default, bool):
            raise TypeError(f'{name}: a bool parameter has no range')
        if isinstance(default, int):
            d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
        else:
            d.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]
    return node.declare_parameter(name, default, d).value
