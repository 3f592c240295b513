"""Spool-motion profiles in SI (rad, s) <-> the valve frame's integer units.

One stepper *step* is ``valve.step_angle`` (0.072 deg: 1.8 deg motor at
1/25 micro-stepping, sec. 5.2).  Positions travel in steps from the valve
null, the start velocity in steps/s, segment durations in microseconds and
accelerations in ``ACCEL_LSB`` = 64 steps/s^2 (so the drive's 1613 rad/s^2 =
1.28e6 steps/s^2 is 20056 units, inside int16).

Durations are rounded on the cumulative time axis (segment ends at whole
microseconds), so the total profile time is exact to 0.5 us however many
segments there are; segments that round to zero length are dropped and
segments longer than 65.535 ms are split (constant acceleration: exact).
"""

from __future__ import annotations

import math

import numpy as np
from tvc_model.params import Valve

from .protocol import ACCEL_LSB, MAX_SEGMENTS, SEGMENT_MAX_US, ValveProfile



class ProfileError(ValueError):
    """A spool profile that cannot be put on the wire (non-finite, beyond the drive's limits)."""


def wire_limits(valve: Valve) -> tuple[int, int, int]:
    """Largest |position| (steps), |velocity| (steps/s) and |acceleration| (ACCEL_LSB units) accepted."""
    s = valve.step_angle
    return (round(valve.stroke / s), math.ceil(valve.max_velocity / s),
            math.ceil(valve.max_acceleration / s / ACCEL_LSB))


def to_wire(start_angle: float, start_velocity: float, target_angle: float,
            durations, accelerations, valve: Valve) -> ValveProfile:
    """Quantise one valve's SpoolMotion/SpoolProfile (rad, rad/s, s, rad/s^2) to wire units.

    Raises
    ------
    ProfileError
        Non-finite or negative values, mismatched lengths, more than
        ``MAX_SEGMENTS`` segments, or positions, velocity or accelerations
        beyond the drive's limits (:func:`wire_limits`).
    """
    d = np.asarray(durations, dtype=float).ravel()
    a = np.asarray(accelerations, dtype=float).ravel()
    head = np.array([start_angle, start_velocity, target_angle], dtype=float)
    if d.shape != a.shape:
        raise ProfileError(f'{d.size} durations but {a.size} accelerations')
    if not (np.all(np.isfinite(head)) and np.all(np.isfinite(d)) and np.all(np.isfinite(a))):
        raise ProfileError('non-finite value in the spool profile')
    if np.any(d < 0):
        raise ProfileError('negative segment duration')
    s = valve.step_angle
    p_max, v_max, a_max = wire_limits(valve)
    target, start = round(target_angle / s), round(start_angle / s)
    v0 = round(start_velocity / s)
    if abs(target) > p_max or abs(start) > p_max:
        raise ProfileError(f'spool position beyond the stroke (+-{p_max} steps)')
    if abs(v0) > v_max:
        raise ProfileError(f'start velocity {v0} steps/s beyond +-{v_max}')
    ends = np.rint(np.cumsum(d) * 1e6).astype(np.int64)
    d_us = np.diff(ends, prepend=0)
    acc = np.rint(a / s / ACCEL_LSB).astype(np.int64)
    if np.any(np.abs(acc) > a_max):
        raise ProfileError(f'acceleration beyond +-{a_max * ACCEL_LSB:.0f} steps/s^2')
    segments = []
    for dur, ai in zip(d_us.tolist(), acc.tolist()):
        while dur > 0:
            piece = min(dur, SEGMENT_MAX_US)
            segments.append((piece, ai))
            dur -= piece
    if len(segments) > MAX_SEGMENTS:
        raise ProfileError(f'{len(segments)} segments, the frame carries at most {MAX_SEGMENTS}')
    return ValveProfile(target, start, v0, tuple(segments))


def from_wire(profile: ValveProfile, valve: Valve) -> tuple[float, float, float, np.ndarray, np.ndarray]:
    """SI view of a wire profile: ``(start_angle, start_velocity, target_angle, durations, accelerations)``.

    Units rad, rad/s, rad, s, rad/s^2 -- the fields of ``tvc_model.stepper.SpoolMotion``.
    """
    s = valve.step_angle
    seg = np.array(profile.segments, dtype=float).reshape(-1, 2)
    return (profile.start * s, profile.start_velocity * s, profile.target * s,
            seg[:, 0] * 1e-6, seg[:, 1] * ACCEL_LSB * s)
