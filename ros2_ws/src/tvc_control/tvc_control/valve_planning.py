"""PDHV stepper planning of ``valves/demand`` into ``valves/command``, without ROS.

For each demand, each valve's :class:`tvc_model.stepper.StepperPlanner` plans
the time-optimal spool motion under the drive limits of sec. 4.2 from where
the previous command left the spool at the demand's stamp, to the demanded
spool angle (clipped to the stroke, quantized to whole steps).  The command
carries the demand's stamp (lock-step rule of CONTRACTS.md) and
``step = round(stamp / period)``.

Bad input never reaches the planners: a demand with a NaN or infinite spool
angle is counted, logged and answered with a null command (both valves planned
to the null); a demand whose stamp does not follow the last one is counted,
logged and dropped (the planners' time only moves forward), except a repeat of
the last demand (the lock-step plant's re-offer of set 0 coming down the
loop), answered with the last command again (:mod:`tvc_runtime.repeats`).  A
demand whose status is not OK is answered with a null command (``null =
true``, both valves planned to the null).

The planner node (:mod:`tvc_control.planner_node`) and the offline replay
(:mod:`tvc_bringup.replay.planner`) drive :class:`ValvePlanning` alike.
"""

from __future__ import annotations

import math

from tvc_interfaces.msg import SpoolProfile, ValveCommand, ValveDemand
from tvc_model.params import Valve
from tvc_model.stepper import SpoolMotion, StepperPlanner
from tvc_runtime.repeats import LastAnswer
from tvc_runtime.stamps import header_ns

EPOCH_NS = 1000 * 10 ** 9     # ns: the planner's time origin is a whole multiple of 1000 s


class ValvePlanning:
    """Demands in, commands out, for both valves.

    Parameters
    ----------
    valve : Valve
        Drive limits (``platform.valve``).
    period : float
        Control period, s (``command.step = round(stamp / period)``); may be changed later.
    log
        Where rejections are reported (:mod:`tvc_runtime.core_log`: a node's logger).

    Attributes
    ----------
    counts : dict of str to int
        demands received, commands given, null commands, demands rejected
        (non-finite, out of order), valve targets clipped to the stroke, repeats.
    """

    def __init__(self, valve: Valve, period: float, log):
        self.valve, self.period, self.log = valve, period, log
        self._planners = [StepperPlanner(valve) for _ in range(2)]
        self._epoch_ns: int | None = None       # planner time 0 (see on_demand)
        self._last_ns: int | None = None
        self._answers = LastAnswer()
        self.counts = {'demands': 0, 'commands': 0, 'null_commands': 0, 'rejected_non_finite': 0,
                       'rejected_out_of_order': 0, 'clipped': 0, 'repeated': 0}

    def on_demand(self, msg: ValveDemand) -> ValveCommand | None:
        """The command answering a ``valves/demand`` message; None when it is dropped (out of order)."""
        self.counts['demands'] += 1
        previous = self._answers.repeat(msg)
        if previous is not None:
            self.counts['repeated'] += 1
            return previous
        stamp_ns = header_ns(msg.header)
        if self._last_ns is not None and stamp_ns <= self._last_ns:
            self.counts['rejected_out_of_order'] += 1
            self.log.warn(f'dropped valves/demand stamped {stamp_ns * 1e-9:.6f} s: not after '
                          f'the last one ({self._last_ns * 1e-9:.6f} s)', throttle_duration_sec=1.0)
            return None
        self._last_ns = stamp_ns
        if self._epoch_ns is None:
            # the first stamp rounded down to a whole EPOCH: planner times stay small (wall-clock
            # stamps are ~1.7e9 s, where a double resolves only 0.2 us), and two runs with the same
            # stamps plan bit for bit the same whichever demand the planner happened to hear first
            self._epoch_ns = stamp_ns - stamp_ns % EPOCH_NS
        targets = [float(x) for x in msg.spool_angle]
        null = msg.status != ValveDemand.STATUS_OK
        if not all(math.isfinite(x) for x in targets):
            self.counts['rejected_non_finite'] += 1
            self.log.error(f'valves/demand stamped {stamp_ns * 1e-9:.6f} s has a non-finite '
                           f'spool angle {targets}: valves to null', throttle_duration_sec=1.0)
            null = True
        if null:
            targets = [0.0, 0.0]
        clipped = sum(abs(x) > self.valve.stroke for x in targets)
        if clipped:
            self.counts['clipped'] += clipped
            self.log.warn(f'spool angle {targets} rad clipped to the stroke '
                          f'+-{self.valve.stroke:.4f} rad', throttle_duration_sec=1.0)
        t = (stamp_ns - self._epoch_ns) * 1e-9
        cmd = ValveCommand()
        cmd.header.stamp = msg.header.stamp
        cmd.header.frame_id = msg.header.frame_id
        cmd.step = int(round(stamp_ns * 1e-9 / self.period))
        for valve, planner, x in zip(cmd.valves, self._planners, targets):   # the message's own two
            fill_profile(valve, planner.plan(t, x))
        cmd.null = null
        self.counts['commands'] += 1
        self.counts['null_commands'] += null
        return self._answers.keep(msg, cmd)


def fill_profile(msg: SpoolProfile, motion: SpoolMotion) -> None:
    """Write a planned motion into a SpoolProfile message."""
    msg.start_angle, msg.start_velocity, msg.target_angle = \
        motion.start_angle, motion.start_velocity, motion.target_angle
    msg.durations = motion.durations.tolist()
    msg.accelerations = motion.accelerations.tolist()
