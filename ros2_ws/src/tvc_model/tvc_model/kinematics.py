"""Kinematics of the two joints and of the actuators.

Each joint has two generalized coordinates ``q`` and maps them to the attitude
matrix ``F_T_S`` and to the body angular velocity ``S w = J_w(q) q_dot``:

* :class:`GimbalJoint`, ``q = (alpha, beta)`` (eq. 3.1-3.5);
* :class:`HomokineticJoint`, ``q = (u, v)``, the Euler vector theta p = (u, v, 0)
  of eq. 2.18/3.38, which is singularity-free at theta = 0 where the thesis's
  (theta, phi) form (eq. 3.43-3.44) divides by sin(theta).

:class:`PlatformKinematics` adds the actuators (eq. 3.13-3.17), the table
centre and the IMU kinematics on top of a joint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .params import Platform
from .rotations import (gimbal_angles_from_axis, gimbal_angles_from_matrix, gimbal_matrix,
                        rotation_vector_from_theta_phi, rotation_vector_matrix, skew, table_axis,
                        theta_phi_from_axis)

JOINTS = ('gimbaled', 'homokinetic')
#: The joint every node and the graph default to: the thesis's first platform, the one of five of
#: the six experiments of ch. 6 and the only one with encoders (a ground truth on the rig, sec. 5.4.1).
DEFAULT_JOINT = 'gimbaled'


class GimbalJoint:
    """Universal joint: beta about y, then alpha about x' (eq. 3.1-3.2); ``q = (alpha, beta)``."""

    name = 'gimbaled'

    def rotation(self, q: np.ndarray) -> np.ndarray:
        """Attitude matrix ``F_T_S``."""
        return gimbal_matrix(q[0], q[1])

    def angular_velocity_jacobian(self, q: np.ndarray) -> np.ndarray:
        """``J_w`` with ``S w = J_w q_dot`` (eq. 3.5): ``[a_dot, 0, 0] + S_T_R [0, b_dot, 0]``."""
        ca, sa = math.cos(q[0]), math.sin(q[0])
        return np.array([[1.0, 0.0], [0.0, ca], [0.0, -sa]])

    def angular_velocity_jacobian_rate(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Time derivative of ``J_w`` along ``q_dot``."""
        ca, sa = math.cos(q[0]), math.sin(q[0])
        return np.array([[0.0, 0.0], [0.0, -sa * qd[0]], [0.0, -ca * qd[0]]])

    def from_theta_phi(self, theta: float, phi: float) -> np.ndarray:
        """Coordinates that point the table axis at (theta, phi) of fig. 6.1."""
        return np.array(gimbal_angles_from_axis(table_axis(theta, phi)))

    def from_rotation(self, r: np.ndarray) -> np.ndarray:
        """Coordinates of a matrix on the gimbal's manifold."""
        return np.array(gimbal_angles_from_matrix(r))

    def gimbal_angles(self, q: np.ndarray) -> tuple[float, float]:
        """(alpha, beta), rad."""
        return float(q[0]), float(q[1])


class HomokineticJoint:
    """Constant-velocity joint: rotation by theta about p in the base xy-plane; ``q = theta (cos phi, sin phi)``."""

    name = 'homokinetic'

    def rotation(self, q: np.ndarray) -> np.ndarray:
        """Attitude matrix ``F_T_S`` (eq. 2.18 = eq. 3.39)."""
        return rotation_vector_matrix(np.array([q[0], q[1], 0.0]))

    def angular_velocity_jacobian(self, q: np.ndarray) -> np.ndarray:
        """First two columns of the right Jacobian of the exponential map.

        ``S w = J_r(rv) rv_dot`` with ``J_r = E - a K + b K^2``, ``K = rv~``,
        ``a = (1 - cos t)/t^2``, ``b = (t - sin t)/t^3``; in (theta, phi) this is eq. 3.41.
        """
        k = skew(np.array([q[0], q[1], 0.0]))
        a, b = _right_jacobian_coefficients(q[0] * q[0] + q[1] * q[1])
        return (np.eye(3) - a * k + b * (k @ k))[:, :2]

    def angular_velocity_jacobian_rate(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Time derivative of ``J_w`` along ``q_dot`` (analytic, singularity-free)."""
        rv = np.array([q[0], q[1], 0.0])
        rvd = np.array([qd[0], qd[1], 0.0])
        k, kd = skew(rv), skew(rvd)
        t2 = float(rv @ rv)
        a, b = _right_jacobian_coefficients(t2)
        da, db = _right_jacobian_coefficient_slopes(t2)
        t2d = 2.0 * float(rv @ rvd)
        jd = -(da * t2d) * k - a * kd + (db * t2d) * (k @ k) + b * (kd @ k + k @ kd)
        return jd[:, :2]

    def from_theta_phi(self, theta: float, phi: float) -> np.ndarray:
        """Euler vector components for (theta, phi); eq. 3.38's phi equals fig. 6.1's."""
        return rotation_vector_from_theta_phi(theta, phi)[:2]

    def from_rotation(self, r: np.ndarray) -> np.ndarray:
        """Coordinates of the homokinetic attitude with the same table axis as ``r``."""
        return self.from_theta_phi(*theta_phi_from_axis(r[:, 2]))

    def gimbal_angles(self, q: np.ndarray) -> tuple[float, float]:
        """(alpha, beta) of a gimbal pointing the table axis the same way, rad."""
        return gimbal_angles_from_axis(self.rotation(q)[:, 2])


def _right_jacobian_coefficients(t2: float) -> tuple[float, float]:
    """a = (1 - cos t)/t^2 and b = (t - sin t)/t^3 as functions of s = t^2."""
    if t2 < 2.5e-3:
        return (0.5 - t2 / 24.0 + t2 * t2 / 720.0 - t2 ** 3 / 40320.0,
                1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0 - t2 ** 3 / 362880.0)
    t = math.sqrt(t2)
    return (1.0 - math.cos(t)) / t2, (t - math.sin(t)) / (t2 * t)


def _right_jacobian_coefficient_slopes(t2: float) -> tuple[float, float]:
    """da/ds and db/ds with s = t^2 (series below t = 0.05)."""
    if t2 < 2.5e-3:
        return (-1.0 / 24.0 + t2 / 360.0 - t2 * t2 / 13440.0,
                -1.0 / 120.0 + t2 / 2520.0 - t2 * t2 / 120960.0)
    t = math.sqrt(t2)
    s, c = math.sin(t), math.cos(t)
    return ((t * s - 2.0 * (1.0 - c)) / (2.0 * t2 * t2),
            (t * (1.0 - c) - 3.0 * (t - s)) / (2.0 * t2 * t2 * t))


def make_joint(name: str) -> GimbalJoint | HomokineticJoint:
    """The joint called ``name`` (``gimbaled`` or ``homokinetic``)."""
    if name == 'gimbaled':
        return GimbalJoint()
    if name == 'homokinetic':
        return HomokineticJoint()
    raise ValueError(f'unknown joint {name!r}; expected one of {JOINTS}')


@dataclass(frozen=True)
class ActuatorKinematics:
    """Actuator geometry at one attitude (eq. 3.13-3.17).

    Attributes
    ----------
    length : ndarray, shape (2,)
        ``l_ai = |F r_C3i - F r_C2i|``, m.
    axis : ndarray, shape (2, 3)
        Unit vectors C2i -> C3i in F (the direction each actuator pushes).
    c3_f : ndarray, shape (2, 3)
        Ball-joint centres in F, m.
    jacobian : ndarray, shape (2, 2)
        ``dl/dq``: ``l_dot = jacobian @ q_dot``.
    """

    length: np.ndarray
    axis: np.ndarray
    c3_f: np.ndarray
    jacobian: np.ndarray


class PlatformKinematics:
    """Kinematics of the whole platform on one joint.

    Parameters
    ----------
    platform : Platform
        Validated parameters.
    joint : str
        ``gimbaled`` or ``homokinetic``.
    """

    def __init__(self, platform: Platform, joint: str):
        self.platform = platform
        self.joint = make_joint(joint)
        g = platform.geometry
        self._r_c3_s = g.r_c3_s
        self._r_c2_f = g.r_c2_f
        self._skew_c3 = [skew(r) for r in self._r_c3_s]
        self._gravity = tuple(float(x) for x in g.gravity)
        self.neutral_length = np.linalg.norm(self._r_c3_s - self._r_c2_f, axis=1)
        a = platform.actuator
        self.min_length = self.neutral_length - a.stroke * a.neutral_stroke_fraction
        self.max_length = self.min_length + a.stroke
        self._stroke_ends = (self.min_length.tolist(), self.max_length.tolist())

    def actuators(self, q: np.ndarray) -> ActuatorKinematics:
        """Lengths, axes and length Jacobian at ``q``.

        ``l_dot_i = u_i . F v_C3i`` (eq. 3.15) with ``F v_C3i = T (w x S r_C3i)``
        gives the row ``-u_i^T T S r~_C3i J_w``.
        """
        t = self.joint.rotation(q)
        jw = self.joint.angular_velocity_jacobian(q)
        c3 = self.ball_joints(t)
        d = c3 - self._r_c2_f
        length = np.linalg.norm(d, axis=1)
        u = d / length[:, None]
        jac = np.vstack([-(u[i] @ t) @ self._skew_c3[i] @ jw for i in range(2)])
        return ActuatorKinematics(length, u, c3, jac)

    def ball_joints(self, t: np.ndarray) -> np.ndarray:
        """The ball joints C31, C32 in F, ``F r_C3i = T S r_C3i`` (eq. 3.13-3.14), rows i, m.

        ``t`` is the table attitude (F <- S, ``joint.rotation(q)``): the actuators' table ends
        without the length Jacobian, for a caller that already has the attitude.
        """
        return self._r_c3_s @ t.T

    def lengths(self, q: np.ndarray) -> np.ndarray:
        """Actuator lengths ``l_a1, l_a2`` (eq. 3.13-3.14), m.

        The norms in float arithmetic (``numpy.linalg.norm`` along an axis of three adds the
        squares in order: the same to the bit, without its overhead on every control step).
        """
        d = (self.ball_joints(self.joint.rotation(q)) - self._r_c2_f).tolist()
        return np.array([math.sqrt(x * x + y * y + z * z) for x, y, z in d])

    def lengths_for(self, theta: float, phi: float) -> np.ndarray:
        """Inverse kinematics: actuator lengths that put the table axis at (theta, phi), m."""
        return self.lengths(self.joint.from_theta_phi(theta, phi))

    def within_stroke(self, lengths: np.ndarray, margin: float = 0.0) -> bool:
        """Whether both lengths are inside the stroke shrunk by ``margin`` (m) at each end."""
        lo, hi = self._stroke_ends
        # compared as floats: numpy scalars compare alike, many times slower
        return all(lo_i + margin <= x <= hi_i - margin
                   for x, lo_i, hi_i in zip(np.asarray(lengths, dtype=float).tolist(), lo, hi))

    def clip_to_stroke(self, theta: float, phi: float, margin: float = 0.0) -> float:
        """Largest tilt <= ``theta`` along azimuth ``phi`` inside the stroke (bisection), rad."""
        if self.within_stroke(self.lengths_for(theta, phi), margin):
            return theta
        lo, hi = 0.0, theta
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if self.within_stroke(self.lengths_for(mid, phi), margin):
                lo = mid
            else:
                hi = mid
        return lo

    def table_centre(self, q: np.ndarray) -> np.ndarray:
        """Table centre C in F, ``T [0, 0, |O C|]``, m."""
        return self.joint.rotation(q)[:, 2] * self.platform.geometry.table_centre_height

    def angular_velocity(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Body angular velocity ``S w``, rad/s."""
        return self.joint.angular_velocity_jacobian(q) @ qd

    def angular_acceleration(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Body angular acceleration ``S w_dot = J_w q_ddot + J_w_dot q_dot``, rad/s^2."""
        return (self.joint.angular_velocity_jacobian(q) @ qdd
                + self.joint.angular_velocity_jacobian_rate(q, qd) @ qd)

    def imu(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
            height) -> tuple[np.ndarray, np.ndarray]:
        """Ideal IMU(s) on the table axis at ``height`` above O.

        Specific force ``S s = S a - S g`` (eq. 5.1) with the point's
        acceleration ``w_dot x r + w x (w x r)`` (tangential and centripetal,
        O fixed), all in S.  For ``r = h z`` both terms are linear in h, so
        several IMUs cost one evaluation of the joint's kinematics.

        Parameters
        ----------
        height : float or array_like, shape (n,)
            Height(s) of the IMU(s) above O along the table axis, m.

        Returns
        -------
        specific_force : ndarray, shape (3,) or (n, 3)
            m/s^2, in S (one row per height).
        angular_rate : ndarray, shape (3,)
            rad/s, in S (the same at every point of the table).
        """
        return self.imu_at(self.joint.rotation(q), self.angular_velocity(q, qd),
                           self.angular_acceleration(q, qd, qdd), height)

    def imu_at(self, t: np.ndarray, w: np.ndarray, wd: np.ndarray,
               height) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`imu` from the table's motion: ``F_T_S`` ``t`` (3, 3), angular velocity ``w`` and
        acceleration ``wd`` in S (3,), rad/s and rad/s^2 (a simulator that has them already).

        Returns
        -------
        specific_force : ndarray, shape (3,) or (n, 3)
            m/s^2, in S (one row per height).
        angular_rate : ndarray, shape (3,)
            ``w``, rad/s.
        """
        # (w_dot~ + w~ w~) z with z = (0, 0, 1), the acceleration per metre of h (eq. 3.12:
        # w~ r = w x r), and S g = F_T_S^T g, in plain floats (3-vectors: numpy's per-call
        # cost would dominate)
        w0, w1, w2 = (float(x) for x in w)
        a0, a1, _ = (float(x) for x in wd)
        per_metre = (a1 + w2 * w0, -a0 + w2 * w1, -(w1 * w1) - w0 * w0)
        (t00, t01, t02), (t10, t11, t12), (t20, t21, t22) = np.asarray(t, dtype=float).tolist()
        g0, g1, g2 = self._gravity
        g_s = (t00 * g0 + t10 * g1 + t20 * g2, t01 * g0 + t11 * g1 + t21 * g2,
               t02 * g0 + t12 * g1 + t22 * g2)
        accel = np.multiply.outer(np.asarray(height, dtype=float), per_metre)
        return accel - g_s, w
