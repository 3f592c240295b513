"""``main()`` of a node executable: start one node, spin it, shut down cleanly.

Invalid parameters (a node constructor raising ``ValueError``, which
:class:`tvc_model.params.ParameterError` is, or rclpy's ParameterException for a
value outside its declared range) end the process with status 2 and one line on
stderr naming the executable, as a command-line error does; SIGINT and SIGTERM
end it with status 0.
"""

from __future__ import annotations

import sys
from typing import Callable

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

INVALID_PARAMETERS = 2     # exit status, the same as the other TVC commands give for bad input


def run(make_node: Callable[[], Node], name: str, args: list[str] | None = None) -> int:
    """Run one node until SIGINT/SIGTERM or shutdown.

    Parameters
    ----------
    make_node : callable
        Builds the node; raises ``ValueError`` or an rclpy ParameterException on
        invalid parameters.
    name : str
        Executable name used in the error message.
    args : list of str, optional
        Command line (``sys.argv`` when None), ROS arguments included.

    Returns
    -------
    int
        Exit status: 0 after a clean shutdown, :data:`INVALID_PARAMETERS` on invalid parameters.
    """
    rclpy.init(args=args)
    try:
        node = make_node()
    except (ValueError, ParameterException) as exc:
        print(f'{name}: invalid parameters: {exc}', file=sys.stderr)
        rclpy.try_shutdown()
        return INVALID_PARAMETERS
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
