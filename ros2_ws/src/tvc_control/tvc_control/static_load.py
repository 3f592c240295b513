"""Actuator forces that hold the table against gravity (static load of the model-based controller).

The table and its load are axisymmetric bodies on the table axis (eq. 3.19),
so gravity's moment about the fixed point O is ``M = (sum m_i l_i) z'' x g``
(frame F).  Its generalized force on the joint coordinates is
``Q_g = J_w^T (S_T_F M)`` (power ``S w . S M = q_dot^T J_w^T S M``, eq. 3.5/3.41),
and the actuator forces ``F`` along C2i -> C3i do virtual work
``F . dl = F^T J_l dq``.  Static equilibrium ``J_l^T F + Q_g = 0`` gives
``F = -J_l^-T Q_g``: positive F pushes (extends the actuator).
"""

from __future__ import annotations

import numpy as np

from tvc_model.kinematics import PlatformKinematics
from tvc_model.params import Body


class StaticLoad:
    """Gravity-balancing actuator forces for a platform carrying ``load``.

    Parameters
    ----------
    kinematics : PlatformKinematics
    load : Body
        The payload (``platform.load(name)``); the table itself
        (``platform.platform``) is always included.
    """

    def __init__(self, kinematics: PlatformKinematics, load: Body):
        self.kinematics = kinematics
        table = kinematics.platform.platform
        self.mass_moment = table.mass * table.com_height + load.mass * load.com_height   # kg m
        self.gravity = kinematics.platform.geometry.gravity

    def generalized_gravity(self, q: np.ndarray) -> np.ndarray:
        """``Q_g(q)``: gravity's generalized force on the joint coordinates, N m."""
        joint = self.kinematics.joint
        t = joint.rotation(q)
        moment_f = np.cross(self.mass_moment * t[:, 2], self.gravity)
        return joint.angular_velocity_jacobian(q).T @ (t.T @ moment_f)

    def actuator_forces(self, q: np.ndarray) -> np.ndarray:
        """``F`` solving ``J_l^T F = -Q_g`` at ``q``, N (positive pushes)."""
        jac = self.kinematics.actuators(q).jacobian
        return np.linalg.solve(jac.T, -self.generalized_gravity(q))
