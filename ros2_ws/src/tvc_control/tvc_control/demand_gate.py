"""From attitudes and setpoints to valve demands: the controller node's logic, without ROS.

:class:`DemandGate` pairs each attitude with its setpoint, refuses what must not
be acted on (a null demand with a status and a reason) and runs the controller
core otherwise.  ``ControllerNode`` wraps it; the offline replay
(``tvc_bringup replay``) runs the very same object over a bag.

Pairing: the setpoint used for an attitude is the latest valid one stamped at
or before the attitude's stamp.  The trajectory node publishes each setpoint a
period ahead, so it is normally there first.  Not always: the trajectory is
another process, and on a loaded machine it can lag the attitude by a period,
which would pair the attitude with the previous setpoint and make a lock-step
run depend on scheduling.  With ``await_setpoint`` (lock-step) an attitude
newer than every setpoint kept is held (:meth:`DemandGate.hold`) until a
setpoint stamped at or after it arrives, or until the node's wall-clock wait
expires (:meth:`DemandGate.release`; a dead trajectory then nulls through the
setpoint staleness, and later attitudes are not held until a setpoint arrives
again).  The first attitude waits too, so that even the first steps of a run
do not depend on which node started first.  A repeat of the held attitude (the
plant re-offering set 0: the setpoint for it was lost while the trajectory and
the controller were still discovering each other) does not end the wait, the
node starts it again (:meth:`DemandGate.holds`): the re-offer makes the
trajectory publish that setpoint again.

Null demand (output 0: the valves at their null, the actuators hold) when
an input is non-finite, the setpoint is outside the reachable workspace (its
actuator lengths beyond a stroke end, :class:`~.trajectories.Reachability`
in ``reject`` mode: the trajectory node clips or rejects too, but the
controller does not trust its input), no setpoint applies yet, the attitude is older than
``stale_periods`` periods (its stamp against the node clock) or the setpoint
used more than ``setpoint_stale_periods`` older than the attitude (stamp
against stamp: in real time the attitude's transport delay, already bounded by
``stale_periods``, must not age the setpoint too), or the attitude
source is still initialising or degraded (acting on an uncalibrated estimate
would move the table and spoil the at-rest calibration, sec. 5.4.1).

Rate limit: the desired actuator lengths of a demand move at most as fast as
an actuator can (:class:`~.setpoint_rate_limit.SetpointRateLimit`, from the
table's lengths after a null demand); each limited demand is counted, with its
reason (:attr:`DemandGate.rate_limit`).

A repeat of the last attitude (same stamp, angles and status: the lock-step plant's
re-offer of set 0 coming down the loop) is answered with the same demand
again, not a second controller update, so a planner that missed the first
one gets it.
"""

from __future__ import annotations

import copy
import math
from collections import deque
from dataclasses import dataclass
from operator import itemgetter

import numpy as np

from tvc_interfaces.msg import Attitude, ValveDemand
from tvc_model.motion_limits import max_rod_speed
from tvc_runtime.repeats import LastAnswer
from tvc_runtime.stamps import header_seconds

from .actuator_targets import ActuatorTargets
from .setpoint_rate_limit import SetpointRateLimit
from .trajectories import Reachability, Setpoint

NOT_USABLE = Attitude.STATUS_INITIALISING | Attitude.STATUS_DEGRADED
STAMP_TOLERANCE = 1.0e-6   # s: an input exactly at the stale limit is still fresh (float rounding)
SETPOINT_BUFFER = 16       # setpoints kept: the trajectory runs at most a few periods ahead
_STAMP = itemgetter(0)     # the stamp of a kept (stamp, message, DesiredState)


def _key(msg) -> tuple:
    """What makes an attitude a repeat of another: (stamp s, (theta, phi, alpha, beta), status)."""
    return header_seconds(msg.header), (msg.theta, msg.phi, msg.alpha, msg.beta), msg.status


@dataclass
class Demand:
    """What the controller publishes for one attitude.

    Attributes
    ----------
    status : int
        ``ValveDemand.STATUS_*``.
    reason : str
        Why the demand is null ('' when OK).
    output : ndarray, shape (2,)
        Controller units (0 when null).
    desired, actual : ndarray, shape (2,)
        Actuator lengths, m; a null demand holds where the table is (desired = actual).
    """

    status: int
    reason: str
    output: np.ndarray
    desired: np.ndarray
    actual: np.ndarray


class DemandGate:
    """Per-attitude logic around a controller core.

    Parameters
    ----------
    controller
        From :func:`tvc_control.controllers.make_controller`.
    targets : ActuatorTargets
        Inverse kinematics of the platform.
    period : float
        Control period, s.
    stale_periods, setpoint_stale_periods : int
        Staleness limits of the attitude and of the setpoint used, in periods.
    await_setpoint : bool
        Lock-step: hold an attitude until its setpoint arrives (see the module).

    Attributes
    ----------
    rate_limit : SetpointRateLimit
        The bound on the desired lengths' rate (the platform's largest rod speed).
    """

    def __init__(self, controller, targets: ActuatorTargets, period: float, stale_periods: int,
                 setpoint_stale_periods: int, await_setpoint: bool = False):
        self.controller, self.targets, self.period = controller, targets, period
        self.stale_periods, self.setpoint_stale_periods = stale_periods, setpoint_stale_periods
        self.await_setpoint = await_setpoint
        self.reach = Reachability(targets.kinematics, 'reject')
        self.rate_limit = SetpointRateLimit(max_rod_speed(targets.kinematics.platform))
        # (stamp s, message, DesiredState) of the setpoints kept: the stamp and the inverse
        # kinematics once per setpoint, not once per attitude that searches or uses them
        self._setpoints: deque = deque(maxlen=SETPOINT_BUFFER)
        self.setpoint_invalid = ''
        self.held = None                  # the attitude awaiting its setpoint
        self.repeats = 0                  # repeated attitudes answered with the last demand
        self._answers = LastAnswer()      # (stamp, angles, status) of the last attitude, its demand
        self.wait_expired = False         # the last wait timed out and no setpoint came since
        self.last_attitude: float | None = None    # stamp of the last finite attitude, s
        self.last_actual = targets.kinematics.neutral_length.copy()
        self.reset_pending = False

    @property
    def limit(self) -> float:
        """Attitude staleness limit, s."""
        return self.stale_periods * self.period

    @property
    def setpoint_limit(self) -> float:
        """Setpoint staleness limit, s."""
        return self.setpoint_stale_periods * self.period

    @property
    def setpoints(self) -> tuple:
        """The setpoint messages kept, oldest first."""
        return tuple(msg for _, msg, _ in self._setpoints)

    def keep_setpoint(self, msg) -> None:
        """Keep a valid setpoint message (finite, within reach) for the attitudes to come."""
        self._setpoints.append(self._stamped(msg))

    def clear_setpoints(self) -> None:
        """Forget every setpoint kept."""
        self._setpoints.clear()

    def _stamped(self, msg) -> tuple:
        return (header_seconds(msg.header), msg,
                self.targets.desired(msg.theta, msg.phi, msg.theta_rate, msg.phi_rate))

    def on_setpoint(self, msg) -> str:
        """Keep a setpoint; returns '' or why it was rejected (non-finite, out of reach)."""
        values = (msg.theta, msg.phi, msg.theta_rate, msg.phi_rate)
        if not all(map(math.isfinite, values)):
            entry, why = None, f'setpoint rejected: non-finite (theta, phi, rates) = {values}'
        else:
            entry, why = self._stamped(msg), ''
            # the reach test of Reachability.apply on the lengths just computed; apply() says why
            if not self.reach.kinematics.within_stroke(entry[2].lengths, self.reach.margin):
                _, why = self.reach.apply(Setpoint(msg.theta, msg.phi))
                entry = None
        if entry is None:
            self.setpoint_invalid = why
        else:
            self._setpoints.append(entry)
            self.setpoint_invalid = ''
        self.wait_expired = False
        return self.setpoint_invalid

    def hold(self, msg) -> bool:
        """Hold attitude ``msg`` if its setpoint is still to come; True if held.

        Only with ``await_setpoint`` and no expired wait since the last setpoint
        (a graph without a trajectory costs one wait, not one per attitude).  The
        caller releases a previously held attitude first.
        """
        if not self.await_setpoint or self.wait_expired or self.held is not None:
            return False
        if self._newest_setpoint() >= header_seconds(msg.header) - STAMP_TOLERANCE:
            return False
        self.held = msg
        return True

    def holds(self, msg) -> bool:
        """Whether ``msg`` repeats the held attitude (the lock-step plant's re-offer of set 0)."""
        return self.held is not None and _key(msg) == _key(self.held)

    def held_ready(self) -> bool:
        """Whether the held attitude's setpoint has arrived (or a setpoint was rejected)."""
        if self.held is None:
            return False
        return bool(self.setpoint_invalid) or \
            self._newest_setpoint() >= header_seconds(self.held.header) - STAMP_TOLERANCE

    def _newest_setpoint(self) -> float:
        """Stamp of the newest setpoint kept, s (-inf before any)."""
        return max(map(_STAMP, self._setpoints), default=-math.inf)

    def release(self, now: float | None, timed_out: bool = False):
        """The held attitude and its demand (:meth:`on_attitude`); ``timed_out``: the wait expired."""
        msg, self.held = self.held, None
        self.wait_expired = timed_out
        return msg, self.on_attitude(msg, now)

    def setpoint_for(self, stamp: float):
        """The latest setpoint stamped at or before ``stamp`` (s), or None."""
        entry = self._entry_for(stamp)
        return None if entry is None else entry[1]

    def _entry_for(self, stamp: float) -> tuple | None:
        """(stamp, message, DesiredState) of :meth:`setpoint_for`, or None."""
        best, best_t = None, -math.inf
        for entry in self._setpoints:
            t = entry[0]
            if best_t <= t <= stamp + STAMP_TOLERANCE:
                best, best_t = entry, t
        return best

    def on_attitude(self, msg, now: float | None) -> Demand:
        """The demand for one attitude; ``now`` is the node clock, s (None before any clock)."""
        key = _key(msg)
        previous = self._answers.repeat(key)
        if previous is not None:
            self.repeats += 1
            return previous
        stamp, values, _ = key
        return self._answers.keep(key, self._demand(msg, stamp, values, now))

    def _demand(self, msg, stamp: float, values: tuple, now: float | None) -> Demand:
        if not all(map(math.isfinite, values)):
            return self._null(ValveDemand.STATUS_INVALID_INPUT,
                              f'attitude rejected: non-finite (theta, phi, alpha, beta) = {values}')
        q = self.targets.measured_q(msg.theta, msg.phi, msg.alpha, msg.beta)
        actual = self.last_actual = self.targets.actual_lengths(q)
        entry = self._entry_for(stamp)
        sp_stamp, sp, desired = entry if entry is not None else (None, None, None)
        if self.setpoint_invalid:
            desired = None
        dt = stamp - self.last_attitude if self.last_attitude is not None else self.period
        self.last_attitude = stamp
        status, why = ValveDemand.STATUS_OK, ''
        if self.setpoint_invalid:
            status, why = ValveDemand.STATUS_INVALID_INPUT, self.setpoint_invalid
        elif sp is None:
            status, why = ValveDemand.STATUS_NOT_READY, 'no setpoint received yet'
        elif now is not None and now - stamp > self.limit + STAMP_TOLERANCE:
            status, why = ValveDemand.STATUS_STALE_FEEDBACK, \
                f'attitude is {now - stamp:.3f} s old (limit {self.limit:.3f} s)'
        elif stamp - sp_stamp > self.setpoint_limit + STAMP_TOLERANCE:
            lag = stamp - sp_stamp
            status, why = ValveDemand.STATUS_STALE_SETPOINT, \
                f'setpoint is {lag:.3f} s older than the attitude (limit {self.setpoint_limit:.3f} s)'
        elif msg.status & NOT_USABLE:
            status, why = ValveDemand.STATUS_NOT_READY, \
                f'attitude source not ready (status flags 0x{msg.status:x})'
        if status != ValveDemand.STATUS_OK:
            return self._null(status, why, desired, actual)
        if self.reset_pending:
            self.controller.reset()
            self.reset_pending = False
        if not 0.0 < dt <= self.limit + STAMP_TOLERANCE:    # first message, a repeated stamp, or after a gap
            dt = self.period
        desired = self.rate_limit.apply(desired, actual, dt)
        output = self.controller.update(desired.lengths - actual, dt, desired)
        return Demand(ValveDemand.STATUS_OK, '', np.asarray(output, dtype=float), desired.lengths, actual)

    def null(self, status: int, why: str) -> Demand:
        """A null demand not tied to an attitude (the node's watchdog)."""
        return self._null(status, why)

    def _null(self, status: int, why: str, desired=None, actual=None) -> Demand:
        self.reset_pending = True
        self.rate_limit.restart()
        actual = self.last_actual if actual is None else actual
        return Demand(status, why, np.zeros(2), actual if desired is None else desired.lengths, actual)

    def snapshot(self) -> tuple:
        """State to :meth:`restore` (the replay tries alternatives)."""
        integral = getattr(self.controller, 'integral', None)
        return (tuple(self._setpoints), self.setpoint_invalid, self.last_attitude, self.last_actual.copy(),
                self.reset_pending, None if integral is None else integral.copy(), copy.copy(self._answers),
                self.rate_limit.last)

    def restore(self, s: tuple) -> None:
        self._setpoints = deque(s[0], maxlen=SETPOINT_BUFFER)
        self.setpoint_invalid, self.last_attitude, self.last_actual, self.reset_pending = s[1:5]
        if s[5] is not None:
            self.controller.integral = s[5].copy()
        self._answers = copy.copy(s[6])
        self.rate_limit.last = s[7]
