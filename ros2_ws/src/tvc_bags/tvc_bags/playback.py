"""The player's time base: bag time as a function of (steady) wall time.

``bag(t) = anchor_bag + rate * (t - anchor_wall)`` while playing; frozen while
paused.  Every change (pause, resume, rate, jump) re-anchors at the current
point so bag time stays continuous.  This is rosbag2's ``TimeControllerClock``
in miniature.  No rclpy.
"""

from __future__ import annotations

import math
import time
from typing import Callable


class PlaybackClock:
    """Bag time driven by a monotonic wall clock.

    Parameters
    ----------
    start : int
        Bag time at creation, ns.
    rate : float
        Bag seconds per wall second (> 0).
    paused : bool
        Start frozen.
    now_ns : callable
        Monotonic wall time, ns (``time.monotonic_ns``; tests pass a fake).
    """

    def __init__(self, start: int, rate: float = 1.0, paused: bool = False,
                 now_ns: Callable[[], int] = time.monotonic_ns):
        if not (math.isfinite(rate) and rate > 0.0):
            raise ValueError(f'rate must be a positive finite number, got {rate}')
        self._now = now_ns
        self._rate = float(rate)
        self._paused = paused
        self._anchor_bag = int(start)
        self._anchor_wall = now_ns()

    @property
    def rate(self) -> float:
        return self._rate

    @property
    def paused(self) -> bool:
        return self._paused

    def now(self) -> int:
        """Current bag time, ns."""
        if self._paused:
            return self._anchor_bag
        return self._anchor_bag + int(round((self._now() - self._anchor_wall) * self._rate))

    def _reanchor(self, bag: int) -> None:
        self._anchor_bag = int(bag)
        self._anchor_wall = self._now()

    def pause(self) -> None:
        if not self._paused:
            self._reanchor(self.now())
            self._paused = True

    def resume(self) -> None:
        if self._paused:
            self._reanchor(self._anchor_bag)
            self._paused = False

    def set_rate(self, rate: float) -> None:
        if not (math.isfinite(rate) and rate > 0.0):
            raise ValueError(f'rate must be a positive finite number, got {rate}')
        self._reanchor(self.now())
        self._rate = float(rate)

    def jump(self, bag: int) -> None:
        """Set the bag time (start, loop, stepping) without changing pause or rate."""
        self._reanchor(bag)

    def wall_until(self, bag: int) -> float:
        """Wall seconds until bag time reaches ``bag`` (0 if past, inf while paused)."""
        ahead = bag - self.now()
        if ahead <= 0:
            return 0.0
        if self._paused:
            return math.inf
        return ahead / self._rate * 1e-9
