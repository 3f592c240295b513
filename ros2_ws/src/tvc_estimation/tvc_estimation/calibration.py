"""Gyro and accelerometer bias from a window at rest (sec. 5.4.1).

The thesis lets the platform stand still, vertical (checked with a hand level),
for 2 s before every run and takes the sensor biases from those data.  At rest
and vertical the gyro reads its bias and the accelerometer reads
``[0, 0, +g]`` plus its bias (the specific force ``-S g``, eq. 5.1-5.3).

:class:`RestCalibrator` collects one window; when it spans the requested
duration it either accepts it (biases = means minus the expected values) or
refuses it because the platform moved (a per-axis standard deviation above its
threshold, or a mean too far from the expected value to be a sensor bias); a
refused window is discarded and a new one starts with the next sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CalibrationLimits:
    """Acceptance thresholds of a rest window.

    Attributes
    ----------
    duration : float
        Window length, s (2 s in the thesis).
    gyro_std_max, accel_std_max : float
        Largest per-axis standard deviation at rest, rad/s and m/s^2.
    gyro_bias_max, accel_bias_max : float
        Largest per-axis |bias| believed to be a sensor bias, rad/s and m/s^2
        (a larger mean means rotation or tilt, not bias).
    """

    duration: float = 2.0
    gyro_std_max: float = 0.01
    accel_std_max: float = 0.1
    gyro_bias_max: float = 0.2
    accel_bias_max: float = 1.5


@dataclass(frozen=True)
class CalibrationResult:
    """Outcome of a complete window.

    Attributes
    ----------
    accepted : bool
        Whether the biases are valid.
    gyro_bias, accel_bias : ndarray, shape (3,)
        rad/s, m/s^2 (zeros when refused).
    mean_specific_force : ndarray, shape (3,)
        Mean accelerometer sample of the window, m/s^2.
    reason : str
        Why it was refused ('' when accepted).
    """

    accepted: bool
    gyro_bias: np.ndarray
    accel_bias: np.ndarray
    mean_specific_force: np.ndarray
    reason: str


class RestCalibrator:
    """One rest window at a time.

    Parameters
    ----------
    limits : CalibrationLimits
        Thresholds.
    expected_specific_force : ndarray, shape (3,) or None
        Accelerometer reading at rest without bias, m/s^2 (``[0, 0, g]``
        vertical); None when the attitude at rest is unknown (free motion):
        then only the gyro bias is estimated and the accelerometer bias is zero.
    """

    def __init__(self, limits: CalibrationLimits, expected_specific_force: np.ndarray | None):
        self.limits = limits
        self.expected = None if expected_specific_force is None else np.asarray(expected_specific_force)
        self._t: list[float] = []
        self._gyro: list[np.ndarray] = []
        self._accel: list[np.ndarray] = []
        self._interrupted = ''

    def restart(self) -> None:
        """Discard the current window."""
        self._t.clear()
        self._gyro.clear()
        self._accel.clear()
        self._interrupted = ''

    def add(self, t: float, gyro: np.ndarray, accel: np.ndarray,
            valid: bool = True) -> CalibrationResult | None:
        """Add one sample; returns the result once the window is complete, else None.

        Parameters
        ----------
        t : float
            Stamp, s.
        gyro, accel : ndarray, shape (3,)
            Raw samples, rad/s and m/s^2.
        valid : bool
            False for a sample that cannot belong to a rest window (saturated
            accelerometer, a gap before it): the window will be refused.
        """
        if not valid and not self._interrupted:
            self._interrupted = 'saturated or interrupted samples'
        self._t.append(t)
        self._gyro.append(np.asarray(gyro, dtype=float))
        self._accel.append(np.asarray(accel, dtype=float))
        if len(self._t) < 3:
            return None
        period = float(np.median(np.diff(self._t)))
        if self._t[-1] - self._t[0] + period < self.limits.duration - 1e-9:
            return None
        result = self._evaluate()
        self.restart()
        return result

    def _evaluate(self) -> CalibrationResult:
        lim = self.limits
        gyro, accel = np.array(self._gyro), np.array(self._accel)
        g_mean, a_mean = gyro.mean(axis=0), accel.mean(axis=0)
        g_std, a_std = gyro.std(axis=0), accel.std(axis=0)
        accel_bias = np.zeros(3) if self.expected is None else a_mean - self.expected
        reason = self._interrupted
        if not reason and np.max(g_std) > lim.gyro_std_max:
            reason = f'gyro std {np.max(g_std):.4f} rad/s > {lim.gyro_std_max}'
        if not reason and np.max(a_std) > lim.accel_std_max:
            reason = f'accel std {np.max(a_std):.4f} m/s^2 > {lim.accel_std_max}'
        if not reason and np.max(np.abs(g_mean)) > lim.gyro_bias_max:
            reason = f'gyro mean {np.max(np.abs(g_mean)):.4f} rad/s > {lim.gyro_bias_max} (turning)'
        if not reason and np.max(np.abs(accel_bias)) > lim.accel_bias_max:
            reason = (f'accel mean off the vertical by {np.max(np.abs(accel_bias)):.3f} m/s^2 '
                      f'> {lim.accel_bias_max} (tilted or accelerating)')
        if reason:
            return CalibrationResult(False, np.zeros(3), np.zeros(3), a_mean, reason)
        return CalibrationResult(True, g_mean, accel_bias, a_mean, '')
