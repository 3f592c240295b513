"""A throttle checked before a logger is called, for messages a node may have on every step.

rclpy's own filter (``throttle_duration_sec``) finds its call site from the stack
on every call, logged or not (``inspect`` reads the caller's source file): about
0.2 ms of CPU, up to a millisecond cold, per suppressed call.  A message a node
can have on every control step (the controller's null demand while the attitude
source calibrates, the trajectory's clipped setpoints) would pay that every
step.  :class:`LogThrottle` lets one message a period through to the logger and
drops the others for the price of a clock reading.  No ROS import.
"""

from __future__ import annotations

import math
import time
from typing import Callable


class LogThrottle:
    """Pass at most one message a ``period`` (monotonic s) to ``log``.

    Parameters
    ----------
    log : callable
        Takes the message, e.g. ``node.get_logger().warning``.
    period : float
        Shortest interval between two messages passed on, s.
    clock : callable
        Monotonic time, s.

    Attributes
    ----------
    dropped : int
        Messages not passed on.
    """

    def __init__(self, log: Callable[[str], object], period: float = 1.0,
                 clock: Callable[[], float] = time.monotonic):
        self._log, self._period, self._clock = log, period, clock
        self._last = -math.inf
        self.dropped = 0

    def __call__(self, message: str) -> bool:
        """Log ``message`` unless one went out within the period.

        Returns
        -------
        bool
            Whether it was passed on.
        """
        now = self._clock()
        if now - self._last < self._period:
            self.dropped += 1
            return False
        self._last = now
        self._log(message)
        return True
