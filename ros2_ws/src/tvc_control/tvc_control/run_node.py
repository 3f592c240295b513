"""``main()`` of the tvc_control executables: start, spin, shut down cleanly."""

from __future__ import annotations

import sys
from typing import Callable

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from tvc_model.params import ParameterError


def run(make_node: Callable[[], Node], name: str, args: list[str] | None = None) -> int:
    """Run one node until SIGINT/SIGTERM or shutdown.

    Parameters
    ----------
    make_node : callable
        Builds the node; raises ``ValueError`` (or an rclpy ParameterException)
        on invalid parameters.
    name : str
        Executable name used in the error message.
    args : list of str, optional
        Command line (``sys.argv`` when None), ROS arguments included.

    Returns
    -------
    int
        Exit status: 0 after a clean shutdown, 1 on invalid parameters.
    """
    rclpy.init(args=args)
    try:
        node = make_node()
    except (ValueError, ParameterError, ParameterException) as exc:
        print(f'{name}: invalid parameters: {exc}', file=sys.stderr)
        rclpy.try_shutdown()
        return 1
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
