"""Attitude parameterizations of the moving table and the conversions between them.

Frames: F fixed to the base (z up, REP-103), S fixed to the table (z'' along
the table axis).  Every matrix here is the attitude matrix ``F_T_S`` that maps
S coordinates to F coordinates (eq. 2.3).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation


def skew(v: np.ndarray) -> np.ndarray:
    """Tilde (cross-product) matrix of a 3-vector (eq. 3.12)."""
    x, y, z = v.tolist() if isinstance(v, np.ndarray) else v     # floats: numpy builds from them fastest
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def gimbal_matrix(alpha: float, beta: float) -> np.ndarray:
    """Attitude of the gimbaled table, ``F_T_S = F_T_R R_T_S`` (eq. 3.1-3.2).

    Parameters
    ----------
    alpha : float
        Rotation about the crosshead axis x', rad.
    beta : float
        Rotation about the base axis y, rad.
    """
    ca, sa = math.cos(alpha), math.sin(alpha)
    cb, sb = math.cos(beta), math.sin(beta)
    # Ry(beta) @ Rx(alpha), multiplied out.
    return np.array([[cb, sb * sa, sb * ca],
                     [0.0, ca, -sa],
                     [-sb, cb * sa, cb * ca]])


def homokinetic_matrix(theta: float, phi: float) -> np.ndarray:
    """Attitude of the homokinetic table, rotation theta about p = [cos phi, sin phi, 0] (eq. 3.39)."""
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(phi), math.sin(phi)
    v = 1.0 - ct
    return np.array([[1.0 - v * sp * sp, v * sp * cp, st * sp],
                     [v * sp * cp, 1.0 - v * cp * cp, -st * cp],
                     [-st * sp, st * cp, ct]])


def rotation_vector_matrix(rv: np.ndarray) -> np.ndarray:
    """Rodrigues' formula ``E + sin(t) p~ + (1 - cos t) p~^2`` for rv = t p (eq. 2.18).

    Singularity-free: uses the series of sin(t)/t and (1 - cos t)/t^2 near t = 0.
    """
    k = skew(rv)
    t2 = float(np.dot(rv, rv))
    a, b = _sinc_coefficients(t2)
    return np.eye(3) + a * k + b * (k @ k)


def _sinc_coefficients(t2: float) -> tuple[float, float]:
    """sin(t)/t and (1 - cos t)/t^2 as functions of t^2, series below t = 0.05."""
    if t2 < 2.5e-3:
        return (1.0 - t2 / 6.0 + t2 * t2 / 120.0 - t2 ** 3 / 5040.0,
                0.5 - t2 / 24.0 + t2 * t2 / 720.0 - t2 ** 3 / 40320.0)
    t = math.sqrt(t2)
    return math.sin(t) / t, (1.0 - math.cos(t)) / t2


def table_axis(theta: float, phi: float) -> np.ndarray:
    """Table axis z'' in F for the (theta, phi) of fig. 6.1: phi from -y towards +x."""
    st = math.sin(theta)
    return np.array([st * math.sin(phi), -st * math.cos(phi), math.cos(theta)])


def theta_phi_from_axis(z: np.ndarray) -> tuple[float, float]:
    """Inverse of :func:`table_axis`; phi is 0 at theta = 0 by convention.

    Returns
    -------
    theta : float
        Tilt from vertical in [0, pi], rad.
    phi : float
        Azimuth in (-pi, pi], rad.
    """
    h = math.hypot(z[0], z[1])
    theta = math.atan2(h, z[2])
    phi = math.atan2(z[0], -z[1]) if h > 1e-15 else 0.0
    return theta, phi


def theta_phi_from_matrix(r: np.ndarray) -> tuple[float, float]:
    """Tilt and azimuth (fig. 6.1) of the table axis, the third column of ``F_T_S``."""
    return theta_phi_from_axis(r[:, 2])


def gimbal_angles_from_axis(z: np.ndarray) -> tuple[float, float]:
    """(alpha, beta) of the gimbal that points the table axis along ``z``.

    From the third column of eq. 3.1-3.2: ``z = [sin b cos a, -sin a, cos b cos a]``.
    """
    alpha = math.atan2(-z[1], math.hypot(z[0], z[2]))
    beta = math.atan2(z[0], z[2])
    return alpha, beta


def gimbal_angles_from_matrix(r: np.ndarray) -> tuple[float, float]:
    """(alpha, beta) of a matrix on the gimbal's manifold (inverse of :func:`gimbal_matrix`)."""
    return math.atan2(-r[1, 2], r[1, 1]), math.atan2(-r[2, 0], r[0, 0])


def rotation_vector_from_theta_phi(theta: float, phi: float) -> np.ndarray:
    """Euler vector theta p of the homokinetic joint, p = [cos phi, sin phi, 0] (eq. 3.38)."""
    return np.array([theta * math.cos(phi), theta * math.sin(phi), 0.0])


def quaternion_from_matrix(r: np.ndarray) -> np.ndarray:
    """Unit quaternion (x, y, z, w) of ``F_T_S``, w >= 0 (ROS order), as an array (:func:`quaternion_xyzw`)."""
    return np.array(quaternion_xyzw(r))


def quaternion_xyzw(r: np.ndarray) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, w) of the rotation matrix ``r``, w >= 0, as four floats.

    ``r`` must be a rotation matrix (every caller builds one from joint angles
    or projects onto SO(3) with :func:`orthonormalize`): it is not
    re-orthogonalised.  Shepperd's method, as scipy's
    ``Rotation.from_matrix(r, assume_valid=True)`` computes it (the largest of
    the diagonal and the trace picks the component computed first, then the
    normalisation), operation for operation in float arithmetic, so the result
    is scipy's to the bit, without its per-call array overhead.
    """
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = r.tolist() if isinstance(r, np.ndarray) else r
    trace = m00 + m11 + m22
    decision = (m00, m11, m22, trace)
    choice = decision.index(max(decision))        # the first of equal largest, as argmax
    if choice == 0:
        q = (1.0 - trace + 2.0 * m00, m10 + m01, m20 + m02, m21 - m12)
    elif choice == 1:
        q = (m01 + m10, 1.0 - trace + 2.0 * m11, m21 + m12, m02 - m20)
    elif choice == 2:
        q = (m02 + m20, m12 + m21, 1.0 - trace + 2.0 * m22, m10 - m01)
    else:
        q = (m21 - m12, m02 - m20, m10 - m01, 1.0 + trace)
    x, y, z, w = q
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return (-x, -y, -z, -w) if w < 0.0 else (x, y, z, w)


def matrix_from_quaternion(q: np.ndarray) -> np.ndarray:
    """``F_T_S`` of a quaternion (x, y, z, w); the quaternion need not be normalized."""
    return Rotation.from_quat(q).as_matrix()


def orthonormalize(m: np.ndarray) -> np.ndarray:
    """Nearest rotation matrix (polar decomposition through the SVD).

    A weighted sum of rotations (eq. 5.10) is not a rotation; this projects it
    back onto SO(3) in the Frobenius norm: ``U diag(1, 1, d) V^T`` with
    ``d = sign(det(U V^T))``.  For ``d = 1`` (the usual case) that is ``U V^T``
    itself (multiplying by the identity is exact), so the sign is read from
    the 3x3 determinant of ``U V^T`` in float arithmetic and the diagonal is
    only applied when it is not the identity.
    """
    u, _, vt = np.linalg.svd(m)
    r = u @ vt
    (a, b, c), (d, e, f), (g, h, i) = r.tolist()
    if a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g) > 0.0:
        return r
    return u @ np.diag([1.0, 1.0, np.sign(np.linalg.det(r))]) @ vt
