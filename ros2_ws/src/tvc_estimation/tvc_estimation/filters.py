"""Attitude filters on rotation matrices.

* :class:`ComplementaryFilter`: the thesis's filter (sec. 5.4, eq. 5.2-5.10);
* :class:`MahonyFilter`: bias tracking, lever-arm compensation and
  acceleration gating, on the joint;
* :class:`InclinationFilter`: unconstrained 6-D inclination for free motion;
* ``inertial``: :class:`tvc_estimation.inertial_inclination.InertialInclinationFilter`,
  the VQF-structured free-motion filter with coning-corrected strapdown.

Each keeps ``F_T_S`` (S -> F) and is advanced sample by sample with the
bias-corrected gyro rate ``S w`` (rad/s) and the bias-corrected specific force
``S s`` (m/s^2), or ``None`` when the accelerometer must not be used this step.
The two joint filters end every step on the joint's manifold,
``T <- joint.rotation(joint.from_rotation(T))`` (the joint constraint).
"""

from __future__ import annotations

import math

import numpy as np
from tvc_model.kinematics import make_joint
from tvc_model.rotations import orthonormalize, rotation_vector_matrix, skew

from .accelerometer_attitude import joint_attitude

FILTERS = ('complementary', 'mahony', 'inclination', 'inertial')


def point_acceleration(omega: np.ndarray, omega_dot: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Acceleration of a point at ``r`` on a body turning about a fixed point.

    ``a = w_dot x r + w x (w x r)`` (tangential and centripetal), all in S; the
    non-gravitational part of an IMU's specific force (eq. 5.1) on the table.
    """
    return np.cross(omega_dot, r) + np.cross(omega, np.cross(omega, r))


class _JointProjection:
    """Projection of a rotation onto a joint's manifold (``gimbaled`` or ``homokinetic``)."""

    def __init__(self, joint: str):
        self.joint_name = joint
        self.joint = make_joint(joint)

    def project(self, r: np.ndarray) -> np.ndarray:
        """The joint's attitude with the joint coordinates of ``r`` (``from_rotation``)."""
        return self.joint.rotation(self.joint.from_rotation(r))

    def coordinates(self, r: np.ndarray) -> np.ndarray:
        """Joint coordinates q of a matrix on the manifold."""
        return self.joint.from_rotation(r)


class ComplementaryFilter(_JointProjection):
    """The thesis's complementary filter on rotation matrices (sec. 5.4, eq. 5.2-5.10).

    Parameters
    ----------
    joint : str
        ``gimbaled`` or ``homokinetic``: selects the accelerometer attitude
        (eq. 5.4-5.7 or its gimbal equivalent) and the manifold.
    weight : float
        Gyro weight w of eq. 5.10 at ``reference_period`` (0.98 in the thesis).
    reference_period : float
        Sample period at which ``weight`` applies (the thesis's 0.02 s), s.
        For another step dt the weight is ``w ** (dt / reference_period)``,
        which keeps the filter's time constant, about
        ``reference_period / (1 - w)``, independent of the sample rate.
    """

    name = 'complementary'

    def __init__(self, joint: str, weight: float = 0.98, reference_period: float = 0.02):
        super().__init__(joint)
        self.weight = weight
        self.reference_period = reference_period
        self.rotation = np.eye(3)
        self.angular_velocity = np.zeros(3)
        self.accel_used = False

    def reset(self, rotation: np.ndarray) -> None:
        """Restart from ``rotation`` (projected on the joint)."""
        self.rotation = self.project(orthonormalize(rotation))

    def initialise(self, specific_force: np.ndarray) -> None:
        """Restart from the accelerometer attitude of one sample."""
        self.reset(joint_attitude(self.joint_name, specific_force))

    def update(self, dt: float, omega: np.ndarray, specific_force: np.ndarray | None) -> np.ndarray:
        """One filter step; returns ``F_T_S``.

        Parameters
        ----------
        dt : float
            Time since the previous sample, s.
        omega : ndarray, shape (3,)
            Bias-corrected body rate ``S w``, rad/s.
        specific_force : ndarray, shape (3,) or None
            Bias-corrected accelerometer sample, m/s^2; None: gyro only.
        """
        t = self.rotation
        t_g = t + t @ skew(omega) * dt                           # eq. 5.9
        self.angular_velocity = np.asarray(omega, dtype=float)
        self.accel_used = specific_force is not None
        if self.accel_used:
            w = self.weight ** (dt / self.reference_period)
            t_a = joint_attitude(self.joint_name, specific_force)    # eq. 5.4-5.7
            t_g = w * t_g + (1.0 - w) * t_a                      # eq. 5.10
        self.rotation = self.project(orthonormalize(t_g))
        return self.rotation


class MahonyFilter(_JointProjection):
    """Nonlinear complementary filter on SO(3) with gyro-bias tracking (Mahony et al. 2008).

    Improvements over the thesis filter:

    * the IMU's own acceleration on the table, ``w_dot x r + w x (w x r)`` with
      ``r = [0, 0, height]`` and ``w_dot`` from the difference of successive
      bias-corrected gyro samples, is removed from the specific force before
      it is compared with gravity (sec. 5.4 assumed ``S a = 0``, eq. 5.3);
    * the accelerometer is rejected while the (compensated) specific force's
      magnitude is farther than ``accel_gate`` from g (vibration, impacts,
      unmodelled translation);
    * robust weighting of the innovation (the angle ``a`` between the measured and
      the predicted up direction): the gain is ``kp / (1 + (a / innovation_scale)^2)``
      (a Cauchy M-estimator weight), so an accelerometer sample that disagrees
      with the gyro prediction by much more than ``innovation_scale`` (an
      uncompensated transient: impact, valve step, the finite-difference lag of
      ``w_dot``) barely moves the estimate, while small errors get the full
      gain; a disagreement that persists (its running mean over about
      ``recovery_time``, a first-order low-pass of the error vector, exceeds
      ``innovation_scale``) is not a transient, and the full gain is restored
      until it is resolved (a wrong start, a real offset);
    * the residual gyro bias is tracked by an integral term
      ``b_dot = -k_I w e`` with ``e = v_measured x v_estimated`` (the up
      direction in S) and ``w`` the robust weight;
    * propagation by the exponential ``T exp(w_mean dt)`` of the mean of the
      previous and current rate (trapezoidal, second order; eq. 5.9 is the
      first-order step with the current rate).

    Parameters
    ----------
    joint : str
        ``gimbaled`` or ``homokinetic``.
    kp : float
        Proportional gain of the accelerometer correction, rad/s per unit
        error (``1/kp`` is the time constant of the tilt correction), 1/s.
    ki : float
        Bias-tracking gain, 1/s^2.
    gravity : float
        |g|, m/s^2.
    accel_gate : float
        Largest ``| |s| - g |`` at which the accelerometer is used, m/s^2.
    height : float
        Height of the IMU above the joint centre on the table axis, m.
    bias_limit : float
        Bound on each tracked bias component (anti-windup), rad/s.
    innovation_scale : float
        Innovation angle at which the gain is halved, rad.
    recovery_time : float
        Time constant of the running mean of the innovation that detects a
        persistent disagreement, s.
    """

    name = 'mahony'

    def __init__(self, joint: str, kp: float = 1.0, ki: float = 0.02, gravity: float = 9.81,
                 accel_gate: float = 1.0, height: float = 0.0, bias_limit: float = 0.1,
                 innovation_scale: float = math.radians(3.0), recovery_time: float = 1.0):
        super().__init__(joint)
        self.kp = kp
        self.ki = ki
        self.gravity = gravity
        self.accel_gate = accel_gate
        self.innovation_scale = innovation_scale
        self.recovery_time = recovery_time
        self._mean_error = np.zeros(3)
        self.lever_arm = np.array([0.0, 0.0, height])
        self.bias_limit = bias_limit
        self.rotation = np.eye(3)
        self.bias = np.zeros(3)
        self.angular_velocity = np.zeros(3)
        self._previous_rate: np.ndarray | None = None
        self.accel_used = False

    def reset(self, rotation: np.ndarray) -> None:
        """Restart from ``rotation`` (projected on the joint), with no tracked bias."""
        self.rotation = self.project(orthonormalize(rotation))
        self.bias = np.zeros(3)
        self._previous_rate = None
        self._mean_error = np.zeros(3)

    def initialise(self, specific_force: np.ndarray) -> None:
        """Restart from the accelerometer attitude of one sample."""
        self.reset(joint_attitude(self.joint_name, specific_force))

    def robust_weight(self, error: np.ndarray, dt: float) -> float:
        """Weight in (0, 1] of an innovation ``error = v_measured x v_estimated`` (see the class)."""
        gain = min(dt / self.recovery_time, 1.0) if self.recovery_time > 0.0 else 1.0
        self._mean_error += gain * (error - self._mean_error)
        if math.asin(min(1.0, float(np.linalg.norm(self._mean_error)))) > self.innovation_scale:
            return 1.0                                    # persistent: not a transient
        angle = math.asin(min(1.0, float(np.linalg.norm(error))))
        return 1.0 / (1.0 + (angle / self.innovation_scale) ** 2)

    def update(self, dt: float, omega: np.ndarray, specific_force: np.ndarray | None) -> np.ndarray:
        """One filter step; returns ``F_T_S`` (arguments as :meth:`ComplementaryFilter.update`)."""
        rate = np.asarray(omega, dtype=float) - self.bias
        previous = rate if self._previous_rate is None else self._previous_rate
        self._previous_rate = rate
        self.angular_velocity = rate
        # Trapezoidal rate over [t_{k-1}, t_k]: second order, where eq. 5.9 is first order.
        predicted = self.rotation @ rotation_vector_matrix(0.5 * (rate + previous) * dt)
        self.accel_used = False
        if specific_force is not None:
            omega_dot = (rate - previous) / dt
            gravity_force = specific_force - point_acceleration(rate, omega_dot, self.lever_arm)
            norm = float(np.linalg.norm(gravity_force))
            if abs(norm - self.gravity) <= self.accel_gate and norm > 0.0:
                measured_up = gravity_force / norm
                error = np.cross(measured_up, predicted[2, :])     # predicted up: T^T e_z
                weight = self.robust_weight(error, dt)
                predicted = predicted @ rotation_vector_matrix(weight * self.kp * error * dt)
                self.bias = np.clip(self.bias - weight * self.ki * error * dt,
                                    -self.bias_limit, self.bias_limit)
                self.accel_used = True
        self.rotation = self.project(orthonormalize(predicted))
        return self.rotation


class InclinationFilter:
    """Unconstrained 6-D inclination filter for free motion (no joint, no known lever arm).

    Follows the idea of VQF (Laidig and Seel, Inf. Fusion 2023): the
    accelerometer is low-passed in an almost-inertial frame I, the frame of pure
    gyro integration, where gravity is constant and a bounded-velocity
    translation averages out; a slowly varying correction ``delta`` (F <- I)
    then aligns the low-passed direction with the vertical:

    * ``T_I <- T_I exp((w - b) dt)`` (strapdown, exact exponential);
    * ``a_lp <- a_lp + (dt / tau) (T_I s - a_lp)`` (first-order low-pass, in I);
    * ``delta <- exp(kp (a_hat x e_z) dt) delta`` with ``a_hat = delta a_lp / |a_lp|``;
    * gyro bias: ``b <- b - ki (v_measured x v_estimated) dt`` in S (Mahony's
      integral term, from the same low-passed direction);
    * ``F_T_S = delta T_I``.

    Heading is left to the gyro (unobservable without a magnetometer).

    Parameters
    ----------
    kp : float
        Correction gain, 1/s.
    ki : float
        Bias-tracking gain, 1/s^2.
    tau : float
        Time constant of the accelerometer low-pass in I, s.
    bias_limit : float
        Bound on each tracked bias component, rad/s.
    """

    name = 'inclination'

    def __init__(self, kp: float = 1.0, ki: float = 0.02, tau: float = 3.0, bias_limit: float = 0.1):
        self.kp = kp
        self.ki = ki
        self.tau = tau
        self.bias_limit = bias_limit
        self.bias = np.zeros(3)
        self.angular_velocity = np.zeros(3)
        self.accel_used = False
        self._inertial = np.eye(3)
        self._delta = np.eye(3)
        self._lowpass = np.array([0.0, 0.0, 1.0])

    @property
    def rotation(self) -> np.ndarray:
        """``F_T_S`` (heading arbitrary)."""
        return self._delta @ self._inertial

    def reset(self, rotation: np.ndarray) -> None:
        """Restart from ``rotation``, with no tracked bias."""
        self._inertial = orthonormalize(rotation)
        self._delta = np.eye(3)
        self._lowpass = np.array([0.0, 0.0, 1.0])                     # up, in I (= F at reset)
        self.bias = np.zeros(3)

    def initialise(self, specific_force: np.ndarray) -> None:
        """Restart from the smallest rotation that takes the measured up direction to F's z axis."""
        up = specific_force / np.linalg.norm(specific_force)          # F's z axis in S
        axis = np.cross(up, [0.0, 0.0, 1.0])
        s, c = float(np.linalg.norm(axis)), float(up[2])
        if s > 1e-12:
            rv = axis / s * math.atan2(s, c)
        else:
            rv = np.zeros(3) if c > 0.0 else np.array([math.pi, 0.0, 0.0])
        self.reset(rotation_vector_matrix(rv))
        self._lowpass = self._inertial @ specific_force

    def update(self, dt: float, omega: np.ndarray, specific_force: np.ndarray | None) -> np.ndarray:
        """One filter step; returns ``F_T_S`` (arguments as :meth:`ComplementaryFilter.update`)."""
        rate = np.asarray(omega, dtype=float) - self.bias
        self.angular_velocity = rate
        self._inertial = orthonormalize(self._inertial @ rotation_vector_matrix(rate * dt))
        self.accel_used = specific_force is not None
        if self.accel_used:
            self._lowpass = self._lowpass + min(dt / self.tau, 1.0) * (
                self._inertial @ specific_force - self._lowpass)
            norm = float(np.linalg.norm(self._lowpass))
            if norm > 0.0:
                a_hat = self._delta @ self._lowpass / norm                 # low-passed up, in F
                error_f = np.cross(a_hat, [0.0, 0.0, 1.0])
                self._delta = orthonormalize(rotation_vector_matrix(self.kp * error_f * dt) @ self._delta)
                error_s = self.rotation.T @ error_f                       # v_measured x v_estimated
                self.bias = np.clip(self.bias - self.ki * error_s * dt, -self.bias_limit, self.bias_limit)
        return self.rotation
