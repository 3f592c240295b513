"""Attitude of the table from one accelerometer sample, under the joint's constraint (sec. 5.4).

At rest the accelerometer measures the specific force ``S s = -S g = T^T [0, 0, g]``
(eq. 5.1-5.3 with ``S a = 0``): the "up" direction expressed in S, i.e. the third
row of ``F_T_S``.  A two-degree-of-freedom joint is fully determined by it:

* homokinetic: ``[X, Y, Z] = g [-sin(phi) sin(theta), cos(phi) sin(theta), cos(theta)]``
  (eq. 5.3) is inverted by eq. 5.4-5.6 and the matrix built by eq. 5.7;
* gimbaled: ``T = Ry(beta) Rx(alpha)`` (eq. 3.1-3.2) gives
  ``[X, Y, Z] = g [-sin(beta), cos(beta) sin(alpha), cos(beta) cos(alpha)]``.

Every matrix is built by :mod:`tvc_model.rotations`.
"""

from __future__ import annotations

import math

import numpy as np
from tvc_model.rotations import gimbal_matrix, homokinetic_matrix


def homokinetic_theta_phi(specific_force: np.ndarray) -> tuple[float, float]:
    """(theta_a, phi_a) of the homokinetic table from the accelerometer (eq. 5.4-5.6).

    Parameters
    ----------
    specific_force : ndarray, shape (3,)
        Bias-corrected accelerometer sample ``[X_a, Y_a, Z_a]`` in S, m/s^2.

    Returns
    -------
    theta : float
        Tilt from vertical in [0, pi], rad.
    phi : float
        Azimuth of the tilt (fig. 6.1) in (-pi, pi], rad; 0 when the table is vertical.
    """
    x, y, z = (float(c) for c in specific_force)
    if x == 0.0 and y == 0.0:
        return (0.0 if z >= 0.0 else math.pi), 0.0
    phi = math.atan2(-x, y)                                  # eq. 5.4
    # Eq. 5.5 divides by cos(phi), eq. 5.6 by sin(phi): eq. 5.5 is used while
    # phi_a lies within pi/4 of k pi (|cos phi| >= |sin phi|), eq. 5.6 otherwise.
    if abs(math.cos(phi)) >= abs(math.sin(phi)):
        theta = math.atan2(y / math.cos(phi), z)             # eq. 5.5
    else:
        theta = math.atan2(-x / math.sin(phi), z)            # eq. 5.6
    return theta, phi


def homokinetic_attitude(specific_force: np.ndarray) -> np.ndarray:
    """``F_T_S`` of the homokinetic table from the accelerometer (eq. 5.4-5.7)."""
    return homokinetic_matrix(*homokinetic_theta_phi(specific_force))      # eq. 5.7


def gimbal_alpha_beta(specific_force: np.ndarray) -> tuple[float, float]:
    """(alpha_a, beta_a) of the gimbaled table from the accelerometer.

    The gimbal equivalent of eq. 5.4-5.6: ``g_S = T^T g_F`` with
    ``T = Ry(beta) Rx(alpha)`` gives ``alpha = atan2(Y, Z)`` and
    ``beta = atan2(-X, sqrt(Y^2 + Z^2))``, singular only at beta = +-90 deg
    (far outside the actuators' stroke).

    Returns
    -------
    alpha, beta : float
        rad.
    """
    x, y, z = (float(c) for c in specific_force)
    return math.atan2(y, z), math.atan2(-x, math.hypot(y, z))


def gimbal_attitude(specific_force: np.ndarray) -> np.ndarray:
    """``F_T_S`` of the gimbaled table from the accelerometer (eq. 3.1-3.2)."""
    return gimbal_matrix(*gimbal_alpha_beta(specific_force))


def joint_attitude(joint: str, specific_force: np.ndarray) -> np.ndarray:
    """Accelerometer attitude on the joint called ``joint`` (``gimbaled`` or ``homokinetic``)."""
    if joint == 'homokinetic':
        return homokinetic_attitude(specific_force)
    if joint == 'gimbaled':
        return gimbal_attitude(specific_force)
    raise ValueError(f'unknown joint {joint!r}')
