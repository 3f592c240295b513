"""Time-optimal spool motion of a PDHV under its stepper-drive limits (sec. 4.2).

Each PDHV spool is turned by an open-loop stepper motor.  Steps are not lost as
long as the spool stays within the drive limits found in the thesis's trials
(sec. 4.2, fig. 4.10), all taken from ``platform.valve``:

* stroke ``+-valve.stroke`` (14.4 deg) about the valve null;
* speed ``|v| <= min(valve.max_velocity, valve.max_step_rate * valve.step_angle)``
  (21.0 rad/s; 25 kHz of 0.072 deg steps would allow 31.4 rad/s);
* acceleration ``|a| <= valve.max_acceleration`` (1613 rad/s^2);
* at least ``valve.reversal_dwell`` (6.5 ms, the "inversion time") at rest
  before the direction of motion changes;
* the spool rests only on whole steps of ``valve.step_angle`` (0.072 deg,
  counted from the null: controller output units, sec. 5.2);
* the step rate never falls below ``valve.min_step_rate`` (100 Hz) except at
  rest.  A profile of piecewise-constant acceleration has a continuous speed,
  so it must pass through the speeds below ``v_min = min_step_rate *
  step_angle`` (0.126 rad/s) when it starts or stops.  The rule enforced here:
  those speeds are only crossed at the full acceleration, never cruised at.
  Each crossing then lasts ``v_min / a_max`` = 78 us, during which the profile
  moves ``v_min**2 / (2 a_max)`` = 4.9e-6 rad (0.004 step); the valve
  controller treats those instants as standing still, so no step interval
  longer than 1/min_step_rate arises within a motion.

A motion is a :class:`SpoolMotion`: piecewise-constant acceleration from the
command's stamp, ending at rest on its target.  :class:`StepperPlanner` plans
one valve's motions, time-optimally: bang-bang acceleration with the speed cap
(a triangle or a trapezoid of speed), preceded, when the spool moves away from
the target or too fast to stop before it, by full braking and the reversal
dwell.  Consecutive plans are continuous: each starts from the state of the
previous one at its start time, and the planner carries the last direction and
the time the spool came to rest across plans, so the dwell holds across them.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field
from typing import Iterator, Sequence

import numpy as np

from .params import Valve

# Velocity below which the planner regards the spool as at rest, rad/s (the
# profiles it builds stop to ~1e-15 rad/s; this is 1e-8 of the 0.126 rad/s at
# the minimum step rate).
_REST_VELOCITY = 1e-9
# Distance below which a target counts as reached, rad (1e-9 step).
_REACHED = 1e-12


def velocity_cap(valve: Valve) -> float:
    """Largest admissible spool speed: drive limit or maximum step rate, rad/s."""
    return min(valve.max_velocity, valve.max_step_rate * valve.step_angle)


def min_step_velocity(valve: Valve) -> float:
    """Spool speed at the minimum step rate, rad/s (0.126 rad/s for 100 Hz)."""
    return valve.min_step_rate * valve.step_angle


def max_steps(valve: Valve) -> int:
    """Whole steps from the null to the stroke end (200 for 14.4 deg / 0.072 deg)."""
    return int(math.floor(valve.stroke / valve.step_angle + 1e-9))


def quantize_target(valve: Valve, angle: float) -> float:
    """The rest position the valve can reach for a demanded spool angle.

    The demand is clipped to the stroke and rounded to the nearest whole step
    from the null (half-way values round to even, ``numpy.rint``), so the
    result is ``k * step_angle`` with ``|k| <= max_steps(valve)``.

    Parameters
    ----------
    valve : Valve
        Drive limits.
    angle : float
        Demanded theta_V, rad; must be finite.

    Returns
    -------
    float
        Quantized target, rad.
    """
    if not math.isfinite(angle):
        raise ValueError(f'spool target must be finite, got {angle!r}')
    n = max_steps(valve)
    x = angle / valve.step_angle
    k = math.copysign(float(round(x)), x)      # numpy.rint: half to even, the sign of x kept (-0.0)
    return min(max(k, -n), n) * valve.step_angle


@dataclass(frozen=True, eq=False)
class SpoolMotion:
    """Spool motion of piecewise-constant acceleration from ``t = 0`` (the command's stamp).

    Attributes
    ----------
    start_angle : float
        theta_V at t = 0, rad.
    start_velocity : float
        Spool speed at t = 0, rad/s.
    target_angle : float
        Where the spool rests after the last segment, rad.
    durations : numpy.ndarray
        Segment durations, s, shape (n,).
    accelerations : numpy.ndarray
        Constant acceleration over each segment, rad/s^2, shape (n,).
    """

    start_angle: float
    start_velocity: float
    target_angle: float
    durations: np.ndarray
    accelerations: np.ndarray
    # Knots: start time, angle and speed of each segment, plus the end (n + 1).
    _times: np.ndarray = field(init=False, repr=False)
    _angles: np.ndarray = field(init=False, repr=False)
    _velocities: np.ndarray = field(init=False, repr=False)
    # The same knots and the accelerations as lists of float, for the scalar paths (state at
    # one time, moving_intervals: a planner calls them on every command).
    _knots: tuple = field(init=False, repr=False)

    def __post_init__(self) -> None:
        d = np.array(self.durations, dtype=float).reshape(-1)
        a = np.array(self.accelerations, dtype=float).reshape(-1)
        if d.shape != a.shape:
            raise ValueError(f'durations {d.shape} and accelerations {a.shape} differ in length')
        d.setflags(write=False)
        a.setflags(write=False)
        # In float arithmetic, term for term as the array forms: times are the running sum of the
        # durations (numpy.cumsum adds in order), then the exact kinematics of each segment.
        dl, al = d.tolist(), a.tolist()
        times, vel, ang = [0.0], [float(self.start_velocity)], [float(self.start_angle)]
        for k in range(len(dl)):
            times.append(dl[k] if k == 0 else times[k] + dl[k])
            vel.append(vel[k] + al[k] * dl[k])
            ang.append(ang[k] + vel[k] * dl[k] + 0.5 * al[k] * dl[k] ** 2)
        for name, value in (('durations', d), ('accelerations', a), ('_times', np.array(times)),
                            ('_angles', np.array(ang)), ('_velocities', np.array(vel)),
                            ('_knots', (times, ang, vel, al))):
            object.__setattr__(self, name, value)
        for name in ('start_angle', 'start_velocity', 'target_angle'):
            object.__setattr__(self, name, float(getattr(self, name)))

    @staticmethod
    def at_rest(angle: float) -> SpoolMotion:
        """A spool standing still at ``angle`` (rad)."""
        return SpoolMotion(angle, 0.0, angle, np.zeros(0), np.zeros(0))

    def duration(self) -> float:
        """Time from the start until the spool rests at the target, s."""
        return self._knots[0][-1]

    def state(self, t: float | np.ndarray) -> tuple[float | np.ndarray, float | np.ndarray]:
        """Spool angle (rad) and speed (rad/s) at ``t`` s after the start.

        Before the start (t < 0) the start state is returned; after the last
        segment, ``(target_angle, 0)``.  ``t`` may be a scalar or an array.
        """
        if isinstance(t, (float, int)):
            return self._state_at(float(t))
        tt = np.asarray(t, dtype=float)
        n = self.durations.size
        if n == 0:
            pos = np.full(tt.shape, self.target_angle)
            vel = np.zeros(tt.shape)
        else:
            k = np.clip(np.searchsorted(self._times, tt, side='right') - 1, 0, n - 1)
            dt = np.maximum(tt - self._times[k], 0.0)
            acc = self.accelerations[k]
            pos = self._angles[k] + self._velocities[k] * dt + 0.5 * acc * dt * dt
            vel = self._velocities[k] + acc * dt
            done = tt >= self._times[-1]
            pos = np.where(done, self.target_angle, pos)
            vel = np.where(done, 0.0, vel)
        if tt.ndim == 0:
            return float(pos), float(vel)
        return pos, vel

    def _state_at(self, t: float) -> tuple[float, float]:
        """:meth:`state` at one time, in float arithmetic (the array form, term for term)."""
        times, angles, velocities, accelerations = self._knots
        n = len(accelerations)
        if n == 0 or t >= times[-1]:
            return self.target_angle, 0.0
        k = min(max(bisect.bisect_right(times, t) - 1, 0), n - 1)
        dt = max(t - times[k], 0.0)
        acc = accelerations[k]
        return angles[k] + velocities[k] * dt + 0.5 * acc * dt * dt, velocities[k] + acc * dt

    def angles(self, times: list[float]) -> list[float]:
        """Spool angles (rad) at ``times`` (s after the start), in float arithmetic.

        Each is :meth:`state`'s angle at that time, term for term; one walk along the knots
        serves ascending times (the plant evaluates a period's sub-step ends with it).
        """
        knots, angles, velocities, accelerations = self._knots
        n, end, target = len(accelerations), knots[-1], self.target_angle
        out, k, last = [], 0, -math.inf
        for t in times:
            if n == 0 or t >= end:
                out.append(target)
                continue
            if t < last:                    # not ascending: walk again from the start
                k = 0
            last = t
            while k + 1 < n and knots[k + 1] <= t:
                k += 1
            dt = max(t - knots[k], 0.0)
            acc = accelerations[k]
            out.append(angles[k] + velocities[k] * dt + 0.5 * acc * dt * dt)
        return out

    def truncated(self, duration: float) -> SpoolMotion:
        """The first ``duration`` s of this motion, as executed before a new plan replaces it.

        The result ends at this motion's angle at ``duration``; it is the piece
        a valve performs when the next command arrives ``duration`` s after
        this one.  Its durations add up to ``duration``: a rest segment covers
        any time after this motion's end.
        """
        end_angle, _ = self.state(duration)
        cut = np.clip(duration - self._times[:-1], 0.0, self.durations)
        keep = cut > 0.0
        durations, accelerations = cut[keep], self.accelerations[keep]
        if duration > self.duration():
            durations = np.append(durations, duration - self.duration())
            accelerations = np.append(accelerations, 0.0)
        return SpoolMotion(self.start_angle, self.start_velocity, end_angle, durations, accelerations)

    def moving_intervals(self, rest_velocity: float = _REST_VELOCITY) -> Iterator[tuple[float, float, int]]:
        """Intervals of motion in one direction: ``(t_start, t_end, sign)``, s.

        Speeds within ``rest_velocity`` (rad/s) of zero count as rest; a speed
        changing sign inside a segment splits the interval at the zero crossing.
        """
        current: list | None = None
        times, _, velocities, accelerations = self._knots
        for k in range(len(accelerations)):
            t0, t1 = times[k], times[k + 1]
            if t1 <= t0:
                continue
            v0, v1 = velocities[k], velocities[k + 1]
            s0 = _sign(v0, rest_velocity)
            s1 = _sign(v1, rest_velocity)
            if s0 and s1 and s0 != s1:
                tc = t0 + abs(v0 / accelerations[k])
                pieces = [(t0, tc, s0), (tc, t1, s1)]
            elif s0 or s1:
                pieces = [(t0, t1, s0 or s1)]
            else:
                pieces = []
            if not pieces and current is not None:
                yield tuple(current)
                current = None
            for ts, te, s in pieces:
                if current is not None and current[2] == s and current[1] == ts:
                    current[1] = te
                else:
                    if current is not None:
                        yield tuple(current)
                    current = [ts, te, s]
        if current is not None:
            yield tuple(current)

    def violations(self, valve: Valve, tol: float = 1e-9) -> list[str]:
        """Every way this motion breaks the drive limits of sec. 4.2; empty when it is feasible.

        Checks finite values, non-negative durations, the acceleration and
        speed limits, the stroke (extreme angles included), the end at rest on
        the target, the target on a whole step, the reversal dwell between
        motions in opposite directions within this profile, and the minimum
        step rate rule of the module docstring.  A dwell owed to a motion of
        an earlier command is checked by :func:`trajectory_violations`.

        Parameters
        ----------
        valve : Valve
            Drive limits.
        tol : float
            Relative slack on each limit: a quantity ``q`` passes the limit
            ``L`` when ``|q| <= L + tol * max(1, L)``; equalities (end state,
            whole steps) hold to ``tol`` in rad, rad/s or steps.

        Returns
        -------
        list of str
            One human-readable message per violated limit.
        """
        def slack(limit: float) -> float:
            return limit + tol * max(1.0, abs(limit))

        # Plain floats over the knot lists (a few segments: numpy's per-call cost would
        # dominate; the plant validates every command with this).
        times, knot_angles, velocities, accelerations = self._knots
        durations = self.durations.tolist()
        out: list[str] = []
        values = [self.start_angle, self.start_velocity, self.target_angle, *durations, *accelerations]
        if not all(map(math.isfinite, values)):
            return ['non-finite value in the profile']
        if durations and min(durations) < 0.0:
            out.append(f'negative segment duration {min(durations):.3g} s')
        a_max = valve.max_acceleration
        if accelerations and max(map(abs, accelerations)) > slack(a_max):      # finite: max is exact
            out.append(f'acceleration {max(map(abs, accelerations)):.6g} rad/s^2 > {a_max} rad/s^2')
        v_cap, v_peak = velocity_cap(valve), max(map(abs, velocities))
        if v_peak > slack(v_cap) or v_peak != v_peak:                         # NaN: an overflowed knot
            out.append(f'speed {v_peak:.6g} rad/s > {v_cap:.6g} rad/s')
        # Extreme angles: at the knots or where the speed crosses zero in a segment.
        angles = list(knot_angles)
        for k, (d, a) in enumerate(zip(durations, accelerations)):
            if a != 0.0 and d > 0.0:
                tv = -velocities[k] / a
                if 0.0 < tv < d:
                    angles.append(knot_angles[k] + 0.5 * velocities[k] * tv)
        angles.append(self.target_angle)
        if max(map(abs, angles)) > slack(valve.stroke):
            out.append(f'angle {max(map(abs, angles)):.6g} rad '
                       f'beyond the stroke {valve.stroke:.6g} rad')
        if abs(velocities[-1]) > tol or abs(knot_angles[-1] - self.target_angle) > tol:
            out.append(f'does not end at rest on the target: ends at {knot_angles[-1]:.9g} rad, '
                       f'{velocities[-1]:.3g} rad/s, target {self.target_angle:.9g} rad')
        steps = self.target_angle / valve.step_angle
        if abs(steps - round(steps)) > tol:
            out.append(f'target {self.target_angle:.9g} rad is not a whole number of steps ({steps:.6f})')
        # Reversal dwell (inversion time): at rest for reversal_dwell between directions.
        rest_v = tol * max(1.0, v_cap)
        last = None
        for ts, te, s in self.moving_intervals(rest_v):
            if last is not None and s != last[2] and ts - last[1] < valve.reversal_dwell - tol:
                out.append(f'reversal at t = {ts:.6g} s after {1e3 * (ts - last[1]):.3g} ms at rest '
                           f'< {1e3 * valve.reversal_dwell:.3g} ms')
            last = (ts, te, s)
        # Minimum step rate: speeds in (0, v_min) only crossed at full acceleration.
        v_min = min_step_velocity(valve)
        for k, (d, a) in enumerate(zip(durations, accelerations)):
            if d <= 0.0 or abs(a) >= a_max - tol * max(1.0, a_max):
                continue
            v0, v1 = velocities[k], velocities[k + 1]
            low = 0.0 if v0 * v1 < 0.0 else min(abs(v0), abs(v1))
            if max(abs(v0), abs(v1)) > rest_v and low < v_min:
                out.append(f'segment {k} moves at {low:.3g} rad/s, below the minimum step rate '
                           f'({v_min:.3g} rad/s) at {a:.6g} rad/s^2 < full acceleration')
        return out


def _sign(x: float, zero: float) -> int:
    return 0 if abs(x) <= zero else (1 if x > 0.0 else -1)


def trajectory_violations(plans: Sequence[tuple[float, SpoolMotion]], valve: Valve,
                          tol: float = 1e-9) -> list[str]:
    """Drive-limit violations of a sequence of commands as the valve executes them.

    Command ``k`` starts at absolute time ``plans[k][0]`` and runs until command
    ``k + 1`` starts; the last runs to its end.  Checks that each command
    starts where the previous one was at that time (angle and speed, to
    ``tol``), then the limits of :meth:`SpoolMotion.violations` over the
    spliced motion, so the reversal dwell is checked across commands too.
    The intermediate ends of truncated commands are not required to lie on
    whole steps.

    Parameters
    ----------
    plans : sequence of (float, SpoolMotion)
        Start time (s) and motion of each command, in time order.
    valve : Valve
        Drive limits.
    tol : float
        As in :meth:`SpoolMotion.violations`.

    Returns
    -------
    list of str
        One message per discontinuity or violated limit; empty when feasible.
    """
    out: list[str] = []
    durations, accelerations = [], []
    for k, (t, motion) in enumerate(plans):
        if k + 1 < len(plans):
            t_next, following = plans[k + 1]
            if t_next < t:
                out.append(f'command {k + 1} starts before command {k}')
                continue
            piece = motion.truncated(t_next - t)
            angle, velocity = motion.state(t_next - t)
            if (abs(angle - following.start_angle) > tol
                    or abs(velocity - following.start_velocity) > tol * max(1.0, velocity_cap(valve))):
                out.append(f'command {k + 1} at t = {t_next:.6g} s starts at ({following.start_angle:.9g} rad, '
                           f'{following.start_velocity:.6g} rad/s), the spool is at ({angle:.9g} rad, '
                           f'{velocity:.6g} rad/s)')
        else:
            piece = motion
        durations.append(piece.durations)
        accelerations.append(piece.accelerations)
    if not plans:
        return out
    first, last = plans[0][1], plans[-1][1]
    spliced = SpoolMotion(first.start_angle, first.start_velocity, last.target_angle,
                          np.concatenate(durations), np.concatenate(accelerations))
    return out + spliced.violations(valve, tol)


class StepperPlanner:
    """Time-optimal planner of one valve's spool motion.

    Remembers the motion it planned last (and so the spool's angle and speed
    at any later time), the direction the spool last moved in and when it
    came to rest, so that every plan continues the previous one and waits out
    the reversal dwell even when the previous motion ended in another plan.

    Parameters
    ----------
    valve : Valve
        Drive limits (``platform.valve``).
    """

    def __init__(self, valve: Valve) -> None:
        self.valve = valve
        self._v_cap = velocity_cap(valve)
        self._a = valve.max_acceleration
        if self._a <= 0.0 or self._v_cap <= 0.0:
            raise ValueError('valve.max_acceleration and the velocity cap must be positive')
        self.reset()

    def reset(self, angle: float = 0.0) -> None:
        """Forget the history: the spool rests at ``angle`` (rad, quantized to a whole step) at t = 0.

        No direction is remembered, so the first motion may start at once.
        """
        self._t0 = 0.0
        self._motion = SpoolMotion.at_rest(quantize_target(self.valve, angle))
        self._direction = 0          # last direction of motion before the current motion
        self._rest_since = -math.inf  # absolute time the spool came to rest then, s

    @property
    def motion(self) -> tuple[float, SpoolMotion]:
        """The current motion and its absolute start time, s."""
        return self._t0, self._motion

    def history(self, t: float) -> tuple[int, float | None]:
        """Direction of the last motion before ``t`` and when it ended.

        Returns
        -------
        (int, float or None)
            Sign of the last motion (0 if none) and the absolute time (s) the
            spool came to rest after it, or None while it still moves at ``t``.
        """
        tau = t - self._t0
        direction, rest_since = self._direction, self._rest_since
        for ts, te, s in self._motion.moving_intervals():
            if ts >= tau:
                break
            direction = s
            rest_since = self._t0 + te if te <= tau else None
        return direction, rest_since

    def plan(self, t: float, target: float) -> SpoolMotion:
        """Plan the fastest feasible motion from the spool's state at ``t`` to ``target``.

        Parameters
        ----------
        t : float
            Absolute time the motion starts (the command's stamp), s; not
            earlier than the previous plan's start.
        target : float
            Demanded theta_V, rad; clipped to the stroke and quantized to a
            whole step (:func:`quantize_target`).

        Returns
        -------
        SpoolMotion
            Starts at the previous plan's state at ``t``; ends at rest on the
            quantized target.

        Raises
        ------
        ValueError
            If ``t`` or ``target`` is not finite or ``t`` precedes the previous plan.
        """
        if not math.isfinite(t):
            raise ValueError(f'plan time must be finite, got {t!r}')
        if t < self._t0:
            raise ValueError(f'plan time {t} s precedes the previous plan ({self._t0} s)')
        goal = quantize_target(self.valve, target)
        p0, v0 = self._motion.state(t - self._t0)
        direction, rest_since = self.history(t)
        if abs(v0) <= _REST_VELOCITY:
            v0 = 0.0
            if rest_since is None:   # coming to rest at t itself
                rest_since = t
        segments = self._segments(t, p0, v0, goal, direction, rest_since)
        motion = SpoolMotion(p0, v0, goal, np.array([d for d, _ in segments]),
                             np.array([a for _, a in segments]))
        self._direction, self._rest_since = direction, -math.inf if rest_since is None else rest_since
        self._t0, self._motion = t, motion
        return motion

    def _segments(self, t: float, p0: float, v0: float, goal: float, direction: int,
                  rest_since: float | None) -> list[tuple[float, float]]:
        """(duration, acceleration) pairs of the time-optimal motion."""
        a = self._a
        d = goal - p0
        towards = 1 if d > 0.0 else -1
        if v0 == 0.0:
            if abs(d) <= _REACHED:
                return []
            wait = 0.0
            if direction == -towards and rest_since is not None:
                wait = max(0.0, rest_since + self.valve.reversal_dwell - t)
            rest = [(wait, 0.0)] if wait > 0.0 else []
            return rest + self._approach(0.0, abs(d), towards)
        moving = 1 if v0 > 0.0 else -1
        stopping = v0 * v0 / (2.0 * a)
        if moving == towards and stopping <= abs(d) + _REACHED:
            return self._approach(abs(v0), abs(d), towards)
        # Moving away, or too fast to stop before the target: brake at full
        # deceleration, rest for the inversion time, then go (sec. 4.2).
        brake = [(abs(v0) / a, -moving * a)]
        rest = p0 + moving * stopping
        if abs(goal - rest) <= _REACHED:
            return brake
        back = 1 if goal > rest else -1
        return brake + [(self.valve.reversal_dwell, 0.0)] + self._approach(0.0, abs(goal - rest), back)

    def _approach(self, u0: float, distance: float, sign: int) -> list[tuple[float, float]]:
        """Bang-bang move of ``distance`` (rad) from speed ``u0`` >= 0 towards ``sign``, ending at rest.

        Triangle of speed when the peak ``sqrt(a D + u0^2 / 2)`` stays under
        the cap, else trapezoid with a cruise at the cap.
        """
        a, v_cap = self._a, self._v_cap
        peak = math.sqrt(a * distance + 0.5 * u0 * u0)
        if peak <= v_cap:
            peak = max(peak, u0)     # stopping distance equals the distance to within _REACHED
            segments = [((peak - u0) / a, sign * a), (peak / a, -sign * a)]
        else:
            ramp = (v_cap * v_cap - u0 * u0) / (2.0 * a)        # signed: u0 may exceed the cap
            cruise = (distance - ramp - v_cap * v_cap / (2.0 * a)) / v_cap
            segments = [(abs(v_cap - u0) / a, sign * a * (1 if v_cap >= u0 else -1)),
                        (cruise, 0.0), (v_cap / a, -sign * a)]
        return [(dur, acc) for dur, acc in segments if dur > 0.0]


def periodic_swing(valve: Valve, frequency: float) -> tuple[int, SpoolMotion]:
    """Largest back-and-forth swing the planner realizes at ``frequency`` (fig. 4.10).

    The demand alternates every half period ``1 / (2 f)`` between two whole-step
    targets ``m`` steps apart (centred on the null, within the stroke).  A
    swing is realized when, in the periodic steady state, the spool reaches
    each target at rest before the next demand, the reversal dwell included:
    the planner's half-period motions then all take the same time (were the
    dwell not met, each reversal would wait longer than the one before).

    Parameters
    ----------
    valve : Valve
        Drive limits.
    frequency : float
        Swing frequency, Hz (> 0).

    Returns
    -------
    (int, SpoolMotion)
        Peak-to-peak swing ``m`` in steps (0: the spool cannot move at this
        frequency) and the motion of one half period (steady state).
    """
    if not frequency > 0.0:
        raise ValueError(f'frequency must be positive, got {frequency!r}')
    half = 0.5 / frequency
    lo, hi = 0, 2 * max_steps(valve)
    best = _swing(valve, 0, half)
    while lo < hi:               # largest m that is realized (realized for m = 0)
        m = (lo + hi + 1) // 2
        motion = _swing(valve, m, half)
        if motion is None:
            hi = m - 1
        else:
            lo, best = m, motion
    return lo, best


def _swing(valve: Valve, m: int, half: float) -> SpoolMotion | None:
    """Steady half-period motion of an ``m``-step swing with half period ``half``, or None."""
    low = -(m // 2)
    planner = StepperPlanner(valve)
    planner.reset(low * valve.step_angle)
    motions = [planner.plan(k * half, (low + m * (1 - k % 2)) * valve.step_angle) for k in range(4)]
    durations = [motion.duration() for motion in motions[1:]]
    if max(durations) > half or max(durations) - min(durations) > 1e-12:
        return None
    return motions[-1]


def envelope_corners(valve: Valve) -> dict[str, float]:
    """Corner frequencies of the planner's swing envelope (fig. 4.10), Hz.

    Found by bisection on the frequency of :func:`periodic_swing`:

    ``stroke``
        highest frequency at which the full stroke (both ends) is swept;
    ``velocity``
        highest frequency at which the largest swing reaches the speed cap
        (above it, the swing is limited by the acceleration and the dwell);
    ``motion``
        highest frequency at which the spool still swings by one step.

    With the platform's valve: 11.506 Hz, 15.354 Hz and 60.49 Hz.  The thesis
    (sec. 4.2) gives 11.5, 15.4 and 76.9 Hz.  The first two agree; they are
    ``1 / (2 (dwell + D/v + v/a))`` with D the full 28.8 deg swing, and
    ``1 / (2 (dwell + 2 v/a))`` = 15.366 Hz for a continuous swing (15.354 Hz
    with whole steps: the swing must exceed v^2/a = 217.6 steps to cruise).
    76.9 Hz is ``1 / (2 dwell)``, where a vanishing swing would need no time
    to move; the smallest real swing is one 0.072 deg step, which takes
    ``2 sqrt(step / a)`` = 1.77 ms on top of the dwell, hence 60.49 Hz.
    """
    def cruises(f: float) -> bool:
        _, motion = periodic_swing(valve, f)
        return bool(np.any((motion.accelerations == 0.0)
                           & (np.abs(motion.state(np.cumsum(motion.durations))[1]) > 0.0)))

    tests = {'stroke': lambda f: periodic_swing(valve, f)[0] == 2 * max_steps(valve),
             'velocity': cruises,
             'motion': lambda f: periodic_swing(valve, f)[0] >= 1}
    f_top = 0.5 / valve.reversal_dwell          # no time left to move (half period = dwell)
    corners = {}
    for name, holds in tests.items():
        lo, hi = 1e-3 * f_top, f_top
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if holds(mid) else (lo, mid)
        corners[name] = lo
    return corners
