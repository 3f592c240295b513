"""Actuator lengths from attitudes: the inverse kinematics of the control loop (fig. 5.3).

The decentralized controller compares, per actuator, the length that puts the
table at the setpoint with the length at the measured attitude (sec. 5.2).
Both come from :class:`tvc_model.kinematics.PlatformKinematics`; this module
only chooses the joint coordinates ``q`` and carries the setpoint's rates
through the length Jacobian (``l_dot = J_l q_dot``, eq. 3.15-3.17) for the
model-based feedforward.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from tvc_model.kinematics import PlatformKinematics

_RATE_STEP = 1.0e-6   # s, central-difference step of q(theta(t), phi(t)) along the setpoint's rates


class DesiredState:
    """What the setpoint asks of the actuators (the controllers' ``context``).

    Built with every value given, or from a setpoint (:meth:`of_setpoint`,
    what :meth:`ActuatorTargets.desired` does), where the rates are computed
    when first asked for: the P and PI laws use the lengths only, and every
    setpoint gets a DesiredState.

    Attributes
    ----------
    q, q_rate : ndarray, shape (2,)
        Joint coordinates of the setpoint (rad) and their rates (rad/s).
    lengths, length_rates : ndarray, shape (2,)
        Actuator lengths ``l_d`` (m) and ``l_d_dot = J_l(q) q_dot`` (m/s).
    """

    def __init__(self, q: np.ndarray, q_rate: np.ndarray, lengths: np.ndarray, length_rates: np.ndarray):
        self.q, self.q_rate, self.lengths, self.length_rates = q, q_rate, lengths, length_rates

    @classmethod
    def of_setpoint(cls, kinematics: PlatformKinematics, theta: float, phi: float, theta_rate: float,
                    phi_rate: float) -> DesiredState:
        """The state of the setpoint (theta, phi) (rad) moving at (theta_rate, phi_rate) (rad/s)."""
        d = cls.__new__(cls)
        d._kinematics, d._setpoint = kinematics, (theta, phi, theta_rate, phi_rate)
        d.q = kinematics.joint.from_theta_phi(theta, phi)
        d.lengths = kinematics.lengths(d.q)
        return d

    @cached_property
    def q_rate(self) -> np.ndarray:
        """``q_dot``: the central difference of ``q(theta + h theta_dot, phi + h phi_dot)``, exact to O(h^2)."""
        theta, phi, theta_rate, phi_rate = self._setpoint
        joint, h = self._kinematics.joint, _RATE_STEP
        return (joint.from_theta_phi(theta + h * theta_rate, phi + h * phi_rate)
                - joint.from_theta_phi(theta - h * theta_rate, phi - h * phi_rate)) / (2.0 * h)

    @cached_property
    def length_rates(self) -> np.ndarray:
        """``l_d_dot = J_l(q) q_dot`` (eq. 3.15-3.17), m/s."""
        return self._kinematics.actuators(self.q).jacobian @ self.q_rate


class ActuatorTargets:
    """Desired and actual actuator lengths on one joint.

    Parameters
    ----------
    kinematics : PlatformKinematics
    """

    def __init__(self, kinematics: PlatformKinematics):
        self.kinematics = kinematics
        self.joint = kinematics.joint

    def desired(self, theta: float, phi: float, theta_rate: float = 0.0,
                phi_rate: float = 0.0) -> DesiredState:
        """Inverse kinematics of a setpoint (rad, rad/s) with its rates carried through ``J_l``.

        ``q_dot`` is the central difference of ``q(theta + h theta_dot, phi + h phi_dot)``
        (the joint's own ``from_theta_phi``), exact to O(h^2).
        """
        return DesiredState.of_setpoint(self.kinematics, theta, phi, theta_rate, phi_rate)

    def measured_q(self, theta: float, phi: float, alpha: float, beta: float) -> np.ndarray:
        """Joint coordinates of a measured attitude (``tvc_interfaces/Attitude``).

        Gimbaled: ``(alpha, beta)`` directly (what the crosshead encoders
        measure, no conversion).  Homokinetic: the rotation vector of
        ``(theta, phi)`` (:meth:`HomokineticJoint.from_theta_phi`); alpha and
        beta of a homokinetic table are only the equivalent gimbal angles.
        """
        if self.joint.name == 'gimbaled':
            return np.array([alpha, beta], dtype=float)
        return self.joint.from_theta_phi(theta, phi)

    def actual_lengths(self, q: np.ndarray) -> np.ndarray:
        """Actuator lengths at the measured joint coordinates, m."""
        return self.kinematics.lengths(q)
