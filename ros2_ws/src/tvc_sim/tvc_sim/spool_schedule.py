"""What one PDHV spool does over time: the commanded profiles and the fail-safe return to null.

The valve controller executes each ``valves/command`` profile from the
command's stamp (CONTRACTS.md); a profile ends at rest on its target and the
spool stays there until the next command.  When commands stop (timeout,
watchdog, rejected command) the valve must go to null without breaking the
drive limits (sec. 4.2): the spool cannot jump, so :meth:`SpoolSchedule.retarget`
lets the motion in progress finish, waits out the reversal dwell if the new
motion reverses the last direction, and appends a
:class:`tvc_model.stepper.StepperPlanner` motion from rest to the new target.

The same mechanism re-synchronises a command whose profile does not start
where the spool is (e.g. the first command after a fail-safe null, planned by
a planner that did not see the null): its target is reached from the spool's
real state instead of jumping.
"""

from __future__ import annotations

import math

import numpy as np

from tvc_model.params import Valve
from tvc_model.stepper import SpoolMotion, StepperPlanner

#: A profile starts "where the spool is" within these tolerances (rad, rad/s):
#: 1e-5 rad is 1/125 of a micro-step, 1e-3 rad/s is 0.6 us of full acceleration.
#: They cover planners that time profiles with float seconds of wall-clock
#: stamps (resolution 0.24 us near 1.8e9 s: 5e-6 rad at 21 rad/s).
START_ANGLE_TOLERANCE = 1e-5
START_VELOCITY_TOLERANCE = 1e-3


class SpoolSchedule:
    """Spool angle of one valve as a function of absolute (sim) time.

    Parameters
    ----------
    valve : Valve
        Drive limits (``platform.valve``).
    angle : float
        Rest angle theta_V at the start, rad (0 = null).
    t0 : float
        Absolute time the schedule starts, s.
    """

    def __init__(self, valve: Valve, angle: float = 0.0, t0: float = 0.0):
        self.valve = valve
        self._planner = StepperPlanner(valve)
        self._entries: list[tuple[float, SpoolMotion]] = [(t0, SpoolMotion.at_rest(angle))]
        self._direction = 0            # sign of the last motion before the entries

    def state(self, t: float) -> tuple[float, float]:
        """Spool angle (rad) and speed (rad/s) at absolute time ``t`` (s)."""
        start, motion = self._active(t)
        return motion.state(t - start)

    def angle(self, t):
        """Spool angle at absolute time(s) ``t`` (scalar or ndarray), rad."""
        tt = np.asarray(t, dtype=float)
        if tt.ndim == 0:
            return self.state(float(tt))[0]
        if len(self._entries) == 1:
            return np.array(self.angles(tt.ravel().tolist())).reshape(tt.shape)
        starts = np.array([start for start, _ in self._entries])
        active = np.maximum(np.searchsorted(starts, tt, side='right') - 1, 0)
        out = np.empty(tt.shape)
        for k in np.unique(active):
            sel = active == k
            start, motion = self._entries[k]
            out[sel] = motion.state(tt[sel] - start)[0]
        return out

    def angles(self, times: list[float]) -> list[float]:
        """:meth:`angle` at a list of absolute times (s), as a list, rad.

        With one motion in force (the usual case) a float walk over a period's dozen
        sub-step times (:meth:`tvc_model.stepper.SpoolMotion.angles`), cheaper than
        numpy's per-call cost; the same arithmetic.
        """
        if len(self._entries) == 1:
            start, motion = self._entries[0]
            return motion.angles([t - start for t in times])
        return self.angle(np.array(times, dtype=float)).tolist()

    @property
    def plans(self) -> list[tuple[float, SpoolMotion]]:
        """The motions in force and their absolute start times (s), in time order."""
        return list(self._entries)

    @property
    def target(self) -> float:
        """Where the spool comes to rest when nothing new is commanded, rad."""
        return self._entries[-1][1].target_angle

    def is_continuous(self, t: float, motion: SpoolMotion) -> bool:
        """Whether ``motion`` starting at ``t`` starts at the spool's state there."""
        p, v = self.state(t)
        return (abs(motion.start_angle - p) <= START_ANGLE_TOLERANCE
                and abs(motion.start_velocity - v) <= START_VELOCITY_TOLERANCE)

    def command(self, t: float, motion: SpoolMotion) -> None:
        """Execute ``motion`` from absolute time ``t`` on, replacing whatever was planned after ``t``.

        The caller checks :meth:`is_continuous` and the drive limits first.
        """
        self._direction = self._last_direction(t)
        self._entries = [(t, motion)]

    def retarget(self, t: float, target: float) -> None:
        """Move to ``target`` (rad) as soon as the drive limits allow, from time ``t`` (s).

        The motion in progress finishes (it ends at rest on its target); if the
        new motion reverses the last direction of motion, it starts
        ``valve.reversal_dwell`` after that rest.  Nothing changes when the
        spool already rests at, or is heading to, ``target``.
        """
        start, motion = self._entries[-1]
        settle_angle = motion.target_angle
        if abs(target - settle_angle) <= START_ANGLE_TOLERANCE:
            return
        settle_time = start + motion.duration()
        direction = 1 if target > settle_angle else -1
        begin = max(t, settle_time)
        if self._last_direction(math.inf) == -direction:
            begin = max(begin, settle_time + self.valve.reversal_dwell)
        self._planner.reset(settle_angle)
        self._entries.append((begin, self._planner.plan(0.0, target)))

    def _active(self, t: float) -> tuple[float, SpoolMotion]:
        active = self._entries[0]
        for entry in self._entries[1:]:
            if entry[0] <= t:
                active = entry
        return active

    def _last_direction(self, t: float) -> int:
        """Sign of the last motion before absolute time ``t`` (0 if the spool never moved)."""
        direction = self._direction
        for k, (start, motion) in enumerate(self._entries):
            end = self._entries[k + 1][0] if k + 1 < len(self._entries) else math.inf
            for ts, _te, s in motion.moving_intervals():
                if start + ts < min(t, end):
                    direction = s
        return direction
