"""Inclination from an accelerometer low-passed in an almost-inertial frame, coning-corrected strapdown.

:class:`InertialInclinationFilter` is the ``inertial`` filter option: a 6-D
inclination filter for free motion (no joint, no known lever arm), built on
the structure of VQF (D. Laidig and T. Seel, "VQF: Highly accurate IMU
orientation estimation with bias estimation and magnetic disturbance
rejection", Information Fusion 91, 2023):

* strapdown integration of the gyro in the almost-inertial frame I,
  ``I_T_S <- I_T_S exp(phi_k)``, where the rotation vector of the step is the
  two-sample coning-corrected increment (J. E. Bortz 1971; P. G. Savage,
  "Strapdown inertial navigation integration algorithm design part 1:
  attitude algorithms", J. Guidance, Control, and Dynamics 21(1), 1998: the
  two-sample algorithm with the previous interval's increment):

      ``phi_k = dtheta_k + (1/12) dtheta_{k-1} x dtheta_k``,
      ``dtheta_k = (w_k - b) dt``;

  a gyro sample that is the mean rate over its interval (a decimated block
  mean, or the sensor's own low-pass output) does not commute over a fast
  rotation, and the cross term restores the coning that ``exp(w dt)`` misses
  (VQF integrates ``exp(w dt)``);
* the specific force expressed in I, ``I_T_S s``, goes through a second-order
  Butterworth low-pass with time constant ``tau`` (cut-off
  ``sqrt(2) / (2 pi tau)``, bilinear transform: :func:`butterworth_coefficients`,
  VQF's choice): in I gravity is constant and the specific force of a
  bounded-velocity translation averages out;
* the correction ``delta`` (F <- I) is the smallest rotation that takes the
  low-passed direction, expressed in F, to F's vertical, applied in full at
  every sample (as VQF does: the low-pass alone sets the time constant);
  ``F_T_S = delta I_T_S``;
* the residual gyro bias ``b`` (after the estimator's start calibration) is
  tracked at rest and in motion (VQF's two cases, here as two first-order
  estimators instead of VQF's Kalman filter):

  - rest: the gyro and the specific force are low-passed (``rest_tau``); a
    sample is at rest when both deviate from their low-passed values by less
    than ``rest_gyro`` and ``rest_accel``; after ``rest_time`` s of rest
    the bias follows the low-passed gyro with time constant ``rest_tau``;
  - motion: the correction's rotation vector, turned into the body frame and
    divided by dt, is the rate the gyro missed; the bias integrates it with
    gain ``ki`` (Mahony et al. 2008's integral term, with the correction as
    the error signal), only on samples whose specific force ``s`` is gravity
    alone, ``|s - g u| < bias_gate`` with ``u`` the estimated up direction in
    S (the test gates the bias, not the attitude: while translating, the
    correction follows the acceleration left in the low-pass, which is no
    gyro error).  The vector test sees a horizontal acceleration ``a`` at
    first order, where the magnitude test ``| |s| - g |`` sees only about
    ``a^2 / 2g``: on BROAD at 285.7 Hz the magnitude test (0.3 m/s^2) let
    the slow translation (trial 10) teach the bias, 0.308 against 0.297 deg
    with the vector test at ki 0.02, while learning less from the slow
    rotation (trial 02, 0.417 against 0.415 deg).

Heading is left to the gyro (unobservable without a magnetometer).  A
magnitude-based accelerometer weight (``| |s| - g |``) is deliberately absent:
on BROAD it biases the inertial-frame average on translations (weights that
depend on the acceleration do not average it out: with a Cauchy weight of
scale 1 m/s^2 on the low-pass input, the fast-translation trial's RMSE at
47.6 Hz rose from 0.5 to 16 deg).
"""

from __future__ import annotations

import math

import numpy as np
from tvc_model.rotations import orthonormalize, rotation_vector_matrix

_UP = np.array([0.0, 0.0, 1.0])


def butterworth_coefficients(tau: float, dt: float) -> tuple[tuple[float, float, float], tuple[float, float]]:
    """Second-order Butterworth low-pass by the bilinear transform (with pre-warping, as VQF).

    Parameters
    ----------
    tau : float
        Time constant, s: the cut-off is ``sqrt(2) / (2 pi tau)`` Hz.
    dt : float
        Sample period, s.

    Returns
    -------
    b : tuple of 3 floats
        Numerator ``b0, b1, b2``.
    a : tuple of 2 floats
        Denominator ``a1, a2`` (``a0 = 1``).
    """
    fc = math.sqrt(2.0) / (2.0 * math.pi * tau)
    c = math.tan(math.pi * fc * dt)
    d = c * c + math.sqrt(2.0) * c + 1.0
    b0 = c * c / d
    return (b0, 2.0 * b0, b0), (2.0 * (c * c - 1.0) / d, (1.0 - math.sqrt(2.0) * c + c * c) / d)


def align_to_vertical(v: np.ndarray) -> np.ndarray:
    """The smallest rotation that takes the direction of ``v`` to ``[0, 0, 1]``."""
    v = v / np.linalg.norm(v)
    axis = np.cross(v, _UP)
    s, c = float(np.linalg.norm(axis)), float(v[2])
    if s < 1e-12:
        return np.eye(3) if c > 0.0 else rotation_vector_matrix(np.array([math.pi, 0.0, 0.0]))
    return rotation_vector_matrix(axis / s * math.atan2(s, c))


class InertialInclinationFilter:
    """Unconstrained 6-D inclination filter (see the module docstring).

    Parameters
    ----------
    tau : float
        Time constant of the accelerometer low-pass in I, s (VQF's default 3 s).
    ki : float
        Motion bias-tracking gain, 1/s (0: bias tracked at rest only).
    bias_limit : float
        Bound on each tracked bias component, rad/s.
    rest_gyro : float
        Largest deviation of the gyro from its low-passed value at rest, rad/s
        (VQF's 2 deg/s).
    rest_accel : float
        Largest deviation of the specific force from its low-passed value at
        rest, m/s^2 (VQF's 0.5 m/s^2).
    rest_time : float
        Rest lasting this long is used for the bias, s (VQF's 1.5 s).
    rest_tau : float
        Time constant of the rest detector's low-passes and of the bias at
        rest, s (VQF's 0.5 s).
    gravity : float
        |g|, m/s^2.
    bias_gate : float
        The bias learns in motion only while ``|s - g u|`` (the specific
        force less gravity along the estimated up direction ``u``) is below
        this, m/s^2: the correction is then the gyro's error, not a
        translation's acceleration left in the low-pass.
    """

    name = 'inertial'

    def __init__(self, tau: float = 3.0, ki: float = 0.0, bias_limit: float = 0.1,
                 rest_gyro: float = math.radians(2.0), rest_accel: float = 0.5,
                 rest_time: float = 1.5, rest_tau: float = 0.5, gravity: float = 9.81,
                 bias_gate: float = 0.6):
        self.tau = tau
        self.ki = ki
        self.gravity = gravity
        self.bias_gate = bias_gate
        self.bias_limit = bias_limit
        self.rest_gyro = rest_gyro
        self.rest_accel = rest_accel
        self.rest_time = rest_time
        self.rest_tau = rest_tau
        self.angular_velocity = np.zeros(3)
        self.accel_used = False
        self.reset(np.eye(3))

    @property
    def rotation(self) -> np.ndarray:
        """``F_T_S`` (heading arbitrary)."""
        return self._delta @ self._inertial

    @property
    def at_rest(self) -> bool:
        """Whether the last sample completed ``rest_time`` of rest (the bias is learning)."""
        return self._rest_duration >= self.rest_time

    def reset(self, rotation: np.ndarray) -> None:
        """Restart from ``rotation`` (F_T_S), with no tracked bias and the low-passes empty."""
        self._inertial = orthonormalize(rotation)
        self._delta = np.eye(3)
        self._state = None                 # Butterworth state (2, 3), direct form II transposed
        self._increment: np.ndarray | None = None
        self._gyro_lp: np.ndarray | None = None
        self._accel_lp = np.zeros(3)
        self._rest_duration = 0.0
        self.bias = np.zeros(3)

    def initialise(self, specific_force: np.ndarray) -> None:
        """Restart level with the measured up direction (the low-pass starts at steady state on it)."""
        self.reset(align_to_vertical(np.asarray(specific_force, dtype=float)))
        self._start_lowpass(self._inertial @ specific_force)

    def gravity_alone(self, specific_force: np.ndarray) -> bool:
        """Whether ``specific_force`` (S, m/s^2) is within ``bias_gate`` of gravity along the estimated up."""
        up = self.rotation[2, :]                                    # F's z axis in S
        return float(np.linalg.norm(specific_force - self.gravity * up)) < self.bias_gate

    def _start_lowpass(self, x: np.ndarray) -> None:
        self._lowpass = np.array(x, dtype=float)
        self._state = None

    def _filter(self, dt: float, x: np.ndarray) -> np.ndarray:
        """One Butterworth step on the inertial-frame specific force ``x``; the low-passed value."""
        (b0, b1, b2), (a1, a2) = butterworth_coefficients(self.tau, dt)
        if self._state is None:            # steady state at the current value
            y0 = self._lowpass
            s2 = (b2 - a2) * y0
            self._state = np.stack([(b1 - a1) * y0 + s2, s2])
        s1, s2 = self._state
        y = b0 * x + s1
        self._state = np.stack([b1 * x - a1 * y + s2, b2 * x - a2 * y])
        self._lowpass = y
        return y

    def _track_rest(self, dt: float, omega: np.ndarray, specific_force: np.ndarray) -> None:
        """Rest detection and the bias at rest; ``omega`` is the raw-minus-calibration rate."""
        if self._gyro_lp is None:
            self._gyro_lp = omega.copy()
            self._accel_lp = specific_force.copy()
            return
        gain = min(dt / self.rest_tau, 1.0)
        self._gyro_lp += gain * (omega - self._gyro_lp)
        self._accel_lp += gain * (specific_force - self._accel_lp)
        still = (np.linalg.norm(omega - self._gyro_lp) < self.rest_gyro
                 and np.linalg.norm(specific_force - self._accel_lp) < self.rest_accel
                 and np.linalg.norm(self._gyro_lp - self.bias) < self.rest_gyro)
        self._rest_duration = self._rest_duration + dt if still else 0.0
        if self.at_rest:
            self.bias = np.clip(self.bias + gain * (self._gyro_lp - self.bias),
                                -self.bias_limit, self.bias_limit)

    def update(self, dt: float, omega: np.ndarray, specific_force: np.ndarray | None) -> np.ndarray:
        """One filter step; returns ``F_T_S`` (arguments as :meth:`.filters.ComplementaryFilter.update`)."""
        omega = np.asarray(omega, dtype=float)
        rate = omega - self.bias
        self.angular_velocity = rate
        increment = rate * dt
        step = increment if self._increment is None else \
            increment + np.cross(self._increment, increment) / 12.0     # two-sample coning, Savage 1998
        self._increment = increment
        self._inertial = orthonormalize(self._inertial @ rotation_vector_matrix(step))
        self.accel_used = specific_force is not None
        if not self.accel_used:
            return self.rotation
        specific_force = np.asarray(specific_force, dtype=float)
        self._track_rest(dt, omega, specific_force)
        low = self._filter(dt, self._inertial @ specific_force)
        if float(np.linalg.norm(low)) > 0.0:
            correction = align_to_vertical(self._delta @ low)
            self._delta = orthonormalize(correction @ self._delta)
            if self.ki > 0.0 and not self.at_rest and self.gravity_alone(specific_force):
                e = 0.5 * np.array([correction[2, 1] - correction[1, 2], correction[0, 2] - correction[2, 0],
                                    correction[1, 0] - correction[0, 1]])    # small rotation vector, F
                missed = self.rotation.T @ e / dt                           # rate the gyro missed, S
                self.bias = np.clip(self.bias - self.ki * missed * dt, -self.bias_limit, self.bias_limit)
        return self.rotation
