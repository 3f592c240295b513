"""The valve controllers of both PDHVs: what the DAQ firmware does with valve commands.

One model of the firmware's rules (``tvc_daq_bridge/docs/PROTOCOL.md`` 4.1,
4.2), used by the plant simulator (:mod:`tvc_sim.plant_node`) and by the DAQ
emulator's firmware model (:class:`tvc_sim.daq_emulator.DaqEmulator`):

* **continuity** -- a profile is executed only when it continues the spool's
  own motion: its start lies within the link's tolerance of the spool's state
  and, run from that state, it ends at rest on its target within the same
  tolerance.  It then runs from the spool's own state (the spool cannot
  jump).  Otherwise its target is reached from the real state within the drive
  limits (:meth:`tvc_sim.spool_schedule.SpoolSchedule.retarget`: finish the
  motion in progress, wait the reversal dwell, move), counted as
  re-synchronised.  The tolerance is the link's resolution: exact floats on
  ``valves/command`` (:data:`EXACT_TOLERANCE`), whole steps on the serial wire;
* **null** -- a null command and every fail-safe bring both spools to the
  null (theta_V = 0) within the drive limits;
* **watchdog** -- armed by the first command (the valves rest at the null
  before it): after each period without a valid command the count of such
  periods rises; when it reaches ``watchdog_periods`` the valves go to null
  and stay in watchdog state until the next valid command.  The firmware's
  threshold is ``tvc_daq_bridge.protocol.WATCHDOG_PERIODS`` (3: 60 ms, two
  late or lost frames in a row tolerated, for the serial link's latency
  jitter); the real-time plant's is its ``watchdog_periods`` parameter.

No ROS import.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tvc_model.params import Valve
from tvc_model.stepper import SpoolMotion
from tvc_sim.spool_schedule import START_ANGLE_TOLERANCE, START_VELOCITY_TOLERANCE, SpoolSchedule

@dataclass(frozen=True)
class Tolerance:
    """How far a profile's start (and end) may be from the spool's state (rad, rad/s)."""

    angle: float
    velocity: float


#: Profiles as exact floats (``valves/command``): see :mod:`tvc_sim.spool_schedule`.
EXACT_TOLERANCE = Tolerance(START_ANGLE_TOLERANCE, START_VELOCITY_TOLERANCE)


class ValveController:
    """The two valve controllers: spool schedules, continuity check, null and watchdog.

    Parameters
    ----------
    valve : Valve
        Drive limits (``platform.valve``).
    tolerance : Tolerance
        Continuity tolerance of the link the profiles come over.
    watchdog_periods : int
        Periods without a valid command after which the valves go to null (>= 1).
    valves : int
        Number of valves (2: HA1, HA2).

    Attributes
    ----------
    spools : list of SpoolSchedule
        Each spool's angle over absolute time.
    null_time : float or None
        Time of the last null (command, fail-safe or watchdog), s.
    holding_null : bool
        The valves are going to / holding the null (a null or no command yet).
    watchdog_active : bool
        The watchdog nulled the valves and no valid command came since.
    resynchronised, watchdog_nulls : int
        Profiles that did not continue the spool's motion; watchdog nulls.
    """

    def __init__(self, valve: Valve, tolerance: Tolerance, watchdog_periods: int, valves: int = 2):
        if int(watchdog_periods) < 1:
            raise ValueError(f'watchdog_periods must be >= 1, got {watchdog_periods}')
        self.valve = valve
        self.tolerance = tolerance
        self.watchdog_periods = int(watchdog_periods)
        self.spools = [SpoolSchedule(valve) for _ in range(valves)]
        self.null_time: float | None = None
        self.holding_null = True
        self.watchdog_active = False
        self.armed = False
        self.periods_without_command = 0
        self.resynchronised = 0
        self.watchdog_nulls = 0

    # --- commands ------------------------------------------------------------
    def continues(self, spool: SpoolSchedule, t: float, motion: SpoolMotion) -> bool:
        """Whether ``motion`` from time ``t`` (s) continues ``spool``'s motion (module docstring)."""
        return self._continuation(spool, t, motion) is not None

    def _continuation(self, spool: SpoolSchedule, t: float, motion: SpoolMotion) -> SpoolMotion | None:
        """``motion`` run from ``spool``'s state at ``t`` (s) when it continues that motion, else None."""
        tol = self.tolerance
        p, v = spool.state(t)
        if abs(motion.start_angle - p) > tol.angle or abs(motion.start_velocity - v) > tol.velocity:
            return None
        run = self._from_state(motion, p, v)
        end = run.duration()
        end_p, end_v = run.state(math.nextafter(end, 0.0)) if end > 0.0 else (p, v)
        if abs(end_p - run.target_angle) <= tol.angle and abs(end_v) <= tol.velocity:
            return run
        return None

    def execute(self, t: float, motions: list[SpoolMotion]) -> int:
        """Execute one valid command's profiles from time ``t`` (s); returns how many were re-synchronised.

        The caller has checked the drive limits.
        """
        resynchronised = 0
        for spool, motion in zip(self.spools, motions):
            run = self._continuation(spool, t, motion)
            if run is not None:
                spool.command(t, run)
            else:
                resynchronised += 1
                spool.retarget(t, motion.target_angle)
        self.resynchronised += resynchronised
        self._accepted(null=False)
        return resynchronised

    def execute_null(self, t: float) -> None:
        """A valid null command at time ``t`` (s): both valves to null, the watchdog re-armed."""
        self.null(t)
        self._accepted(null=True)

    def null(self, t: float) -> None:
        """Fail-safe: both valves back to null from time ``t`` (s), within the drive limits."""
        self.null_time = t
        self.holding_null = True
        for spool in self.spools:
            spool.retarget(t, 0.0)

    def missed(self, t: float) -> bool:
        """A period ended at time ``t`` (s) without a valid command; True when the watchdog nulls now."""
        if not self.armed:
            return False
        self.periods_without_command += 1
        if self.periods_without_command == self.watchdog_periods:
            self.null(t)
            self.watchdog_active = True
            self.watchdog_nulls += 1
            return True
        return False

    # --- the spools over time -------------------------------------------------
    def angles(self, t0: float):
        """``tau -> spool angles (2,) or (2, n)`` at ``t0 + tau`` (s), for the plant model's ``advance``."""
        return spool_angles(self.spools, t0)

    def _accepted(self, null: bool) -> None:
        self.armed = True
        self.periods_without_command = 0
        self.holding_null, self.watchdog_active = null, False

    @staticmethod
    def _from_state(motion: SpoolMotion, p: float, v: float) -> SpoolMotion:
        """``motion``'s segments run from the spool's state (p, v); ``motion`` itself when it starts there."""
        if motion.start_angle == p and motion.start_velocity == v:
            return motion
        return SpoolMotion(p, v, motion.target_angle, motion.durations, motion.accelerations)


def spool_angles(spools, t0: float):
    """``tau -> angles (len(spools),) or (len(spools), n)`` of spools with ``angle(t)``, at ``t0 + tau`` (s).

    The spool-position function the plant model's ``advance`` takes, for any
    valve controllers (this module's or the C firmware's).
    """
    lists = all(isinstance(s, SpoolSchedule) for s in spools)

    def spool(tau):
        tt = t0 + np.asarray(tau, dtype=float)
        if tt.ndim == 1 and lists:         # a period's sub-step times: the schedules' list path
            times = tt.tolist()
            return np.array([s.angles(times) for s in spools])
        return np.array([s.angle(tt) for s in spools])

    return spool
