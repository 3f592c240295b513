"""A bound on the rate of change of the setpoint the controller acts on (no ROS import).

A setpoint may jump (the circle of sec. 6.1.3 starts with a jump from the
vertical to 10 deg; a faulty or hostile trajectory can jump anywhere within the
workspace every period).  The controller does not pass a jump on to the valves
as it comes: it moves the desired actuator lengths towards the setpoint's at
most as fast as an actuator can move, :func:`tvc_model.motion_limits.max_rod_speed`
(the full port open at the supply pressure with the load cell's design load
pushing along).  A setpoint the rig can follow is never changed (the thesis's
circle needs about 66 mm/s of rod speed, sec. 6.1.3); a faster one is followed
at the rig's own top speed, from where the table is.

The bound is on the actuator lengths, not on theta and phi: it is where the
hydraulics limit the motion, every joint coordinate near the vertical
(where phi is undefined) is handled alike, and the limited lengths stay inside
the stroke because the segment between two lengths inside the stroke box is.
"""

from __future__ import annotations

import numpy as np

from .actuator_targets import DesiredState


class SetpointRateLimit:
    """Desired actuator lengths that move at most ``speed`` from one demand to the next.

    Parameters
    ----------
    speed : float
        Largest rate of change of each desired length, m/s.

    Attributes
    ----------
    limited : int
        Demands whose desired lengths were limited.
    reason : str
        Why the last limited demand was limited ('' before any).
    """

    def __init__(self, speed: float):
        if not speed > 0.0:
            raise ValueError(f'setpoint rate limit {speed!r} m/s: must be > 0')
        self.speed = float(speed)
        self.last: np.ndarray | None = None
        self.limited = 0
        self.reason = ''

    def restart(self) -> None:
        """Start again from the table's lengths at the next demand (after a null demand)."""
        self.last = None

    def apply(self, desired: DesiredState, actual: np.ndarray, dt: float) -> DesiredState:
        """``desired`` with its lengths at most ``speed * dt`` from the last demand's.

        Parameters
        ----------
        desired : DesiredState
            What the setpoint asks for.
        actual : ndarray, shape (2,)
            Actuator lengths at the measured attitude, m: where a first demand
            (or the first after a null) starts from.
        dt : float
            Time since the last demand, s (> 0).

        Returns
        -------
        DesiredState
            ``desired`` itself when within the bound; otherwise the lengths
            moved ``speed * dt`` towards it and the length rates clipped to
            ``speed``.
        """
        start = np.asarray(actual, dtype=float) if self.last is None else self.last
        bound = self.speed * dt
        # the test on the two lengths in floats (the same differences as the arrays', without
        # numpy's overhead on every control step); arrays only for a limited demand
        l1, l2 = desired.lengths.tolist()
        s1, s2 = start.tolist()
        if abs(l1 - s1) <= bound and abs(l2 - s2) <= bound:
            self.last = desired.lengths.copy()
            return desired
        step = desired.lengths - start
        self.limited += 1
        rate = float(np.abs(step).max()) / dt
        self.reason = (f'setpoint rate limited: the desired actuator lengths would move at {rate:.3f} m/s, '
                       f'faster than an actuator can ({self.speed:.3f} m/s)')
        lengths = start + np.clip(step, -bound, bound)
        self.last = lengths
        return DesiredState(desired.q, desired.q_rate, lengths,
                            np.clip(desired.length_rates, -self.speed, self.speed))
