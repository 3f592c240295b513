"""Rigid-body dynamics of the moving table and its load about the fixed joint centre O.

Newton-Euler about O (eq. 3.25-3.27), in the table frame S:

    I_O w_dot + w x (I_O w) = M_g + M_a + M_J

with ``I_O = diag(c1, c1, I3)``, ``c1 = I1P + mP lP^2 + I1L + mL lL^2`` (eq. 3.19,
3.25 and 3.32: the parallel-axis shift of both axisymmetric bodies onto O),
``I3 = I3P + I3L``; ``M_g = (mP lP + mL lL) e3 x (S_T_F g)`` the moment of
gravity on both centres of mass; ``M_a = sum_i F_i r_C3i x (S_T_F u_i)`` the
moment of each actuator force ``F_i`` acting at the ball joint C3i along the
actuator's own axis ``u_i`` (C2i -> C3i; eq. 3.36 prints O -> C3i, which is
wrong for an actuator); ``M_J`` the moment the joint exerts.  With
``w = J_w(q) q_dot`` (tvc_model.kinematics), an ideal joint does no work on
any admissible motion, ``J_w^T M_J = 0``, so projecting on the two free
directions gives

    M(q) q_ddot = J_w^T (M_g - I_O J_w_dot q_dot - w x I_O w) + J_l^T F,

``M = J_w^T I_O J_w``.  ``J_w^T M_a = J_l^T F`` exactly, with ``J_l = dl/dq``
the length Jacobian (eq. 3.15-3.17), because ``l_dot_i = w . (r_C3i x S_T_F u_i)``.
The coordinates are the gimbal angles (alpha, beta) or the homokinetic
rotation vector theta p (singularity-free at theta = 0).

Base reaction moment (fig. 6.28): the moment the base exerts on the table
through the joint is ``M_J = I_O w_dot + w x I_O w - M_g - M_a`` (S); its
z-component in F is reported as ``base_moment_z``.  The actuators also load the
base, through C2i, with ``-F_i u_i``; since ``r_C3i x u_i = r_C2i x u_i``
(C2i, C3i and ``u_i`` are collinear) the actuators are internal to the
table + actuators system, whose total base moment about O is
``dH_O/dt - M_g`` and whose z-component in F is ``z . F_T_S (I_O w_dot + w x I_O w)``
(gravity, vertical, has no z-moment about O).  That total is reported as
``base_moment_z_total``: it is what a rocket frame would have to react.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tvc_model.kinematics import ActuatorKinematics, PlatformKinematics
from tvc_model.params import Platform


def _cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross products of two (n, 3) arrays (np.cross without its overhead)."""
    return np.stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
                     a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                     a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]], axis=1)


@dataclass(frozen=True)
class DynamicsTerms:
    """Everything the equations of motion need at one state.

    Attributes
    ----------
    mass : ndarray, shape (2, 2)
        Generalized mass ``M = J_w^T I_O J_w``, kg m^2.
    bias : ndarray, shape (2,)
        ``J_w^T (M_g - I_O J_w_dot q_dot - w x I_O w)``, N m.
    actuators : ActuatorKinematics
        Lengths, axes and length Jacobian ``J_l``.
    rotation : ndarray, shape (3, 3)
        ``F_T_S``.
    jw : ndarray, shape (3, 2)
        ``J_w``.
    omega : ndarray, shape (3,)
        Body angular velocity ``S w``, rad/s.
    jwd_qd : ndarray, shape (3,)
        ``J_w_dot q_dot``, rad/s^2.
    """

    mass: np.ndarray
    bias: np.ndarray
    actuators: ActuatorKinematics
    rotation: np.ndarray
    jw: np.ndarray
    omega: np.ndarray
    jwd_qd: np.ndarray


class RigidBodyDynamics:
    """Equations of motion of table + load on one joint.

    Parameters
    ----------
    platform : Platform
        Validated parameters.
    joint : str
        ``gimbaled`` or ``homokinetic``.
    load : str
        ``none``, ``load1`` or ``load2``.
    """

    def __init__(self, platform: Platform, joint: str, load: str):
        self.kinematics = PlatformKinematics(platform, joint)
        self.joint = self.kinematics.joint
        body_p, body_l = platform.platform, platform.load(load)
        # eq. 3.32 / 3.46: transverse inertia about O of both bodies
        self.c1 = (body_p.inertia_transverse + body_p.mass * body_p.com_height ** 2
                   + body_l.inertia_transverse + body_l.mass * body_l.com_height ** 2)
        self.i3 = body_p.inertia_axial + body_l.inertia_axial
        self.inertia = np.diag([self.c1, self.c1, self.i3])
        self.mass_moment = body_p.mass * body_p.com_height + body_l.mass * body_l.com_height
        self.gravity = np.asarray(platform.geometry.gravity, dtype=float)

    def gravity_moment(self, rotation: np.ndarray) -> np.ndarray:
        """Moment of gravity on both centres of mass about O, in S, N m (eq. 3.27).

        ``(mP lP + mL lL) e3 x (S_T_F g)``.
        """
        gs = rotation.T @ self.gravity
        return self.mass_moment * np.array([-gs[1], gs[0], 0.0])

    def terms(self, q: np.ndarray, qd: np.ndarray) -> DynamicsTerms:
        """Mass matrix, bias force and actuator kinematics at ``(q, q_dot)``."""
        rot = self.joint.rotation(q)
        jw = self.joint.angular_velocity_jacobian(q)
        jwd_qd = self.joint.angular_velocity_jacobian_rate(q, qd) @ qd
        w = jw @ qd
        moment = self.gravity_moment(rot) - self.inertia @ jwd_qd - self._gyroscopic(w)
        mass = jw.T @ self.inertia @ jw
        return DynamicsTerms(mass, jw.T @ moment, self.kinematics.actuators(q), rot, jw, w, jwd_qd)

    def _gyroscopic(self, w: np.ndarray) -> np.ndarray:
        """``w x I_O w`` for ``I_O = diag(c1, c1, I3)``: ``(I3 - c1) w_z [w_y, -w_x, 0]``."""
        k = (self.i3 - self.c1) * w[2]
        return np.array([k * w[1], -k * w[0], 0.0])

    def acceleration(self, q: np.ndarray, qd: np.ndarray, forces: np.ndarray) -> np.ndarray:
        """Generalized acceleration ``q_ddot`` under actuator forces ``forces`` (N, along C2i -> C3i)."""
        t = self.terms(q, qd)
        return np.linalg.solve(t.mass, t.bias + t.actuators.jacobian.T @ forces)

    def gravity_generalized_force(self, q: np.ndarray) -> np.ndarray:
        """``J_w^T M_g``, the generalized force of gravity, N m."""
        return self.joint.angular_velocity_jacobian(q).T @ self.gravity_moment(self.joint.rotation(q))

    def holding_forces(self, q: np.ndarray) -> np.ndarray:
        """Actuator forces that hold the table at rest at ``q``: ``J_l^T F = -J_w^T M_g``, N."""
        return np.linalg.solve(self.kinematics.actuators(q).jacobian.T,
                               -self.gravity_generalized_force(q))

    def kinetic_energy(self, q: np.ndarray, qd: np.ndarray) -> float:
        """``w . I_O w / 2``, J."""
        w = self.joint.angular_velocity_jacobian(q) @ qd
        return 0.5 * float(w @ self.inertia @ w)

    def potential_energy(self, q: np.ndarray) -> float:
        """Gravity potential ``-(mP lP + mL lL) g . z''``, zero at O, J."""
        return self.potential_energy_of(self.joint.rotation(q))

    def potential_energy_of(self, rotation: np.ndarray) -> float:
        """Gravity potential at the attitude ``F_T_S``, J."""
        return -self.mass_moment * float(self.gravity @ rotation[:, 2])

    def base_moments(self, terms: DynamicsTerms, omega_dot: np.ndarray,
                     forces: np.ndarray) -> tuple[float, float]:
        """z-moments (in F) the base exerts: through the joint, and in total.

        Parameters
        ----------
        terms : DynamicsTerms
            At the state of interest.
        omega_dot : ndarray, shape (3,)
            Body angular acceleration, rad/s^2.
        forces : ndarray, shape (2,)
            Actuator forces along C2i -> C3i, N.

        Returns
        -------
        joint : float
            z-component in F of ``M_J = I_O w_dot + w x I_O w - M_g - M_a``, N m.
        total : float
            z-component in F of ``I_O w_dot + w x I_O w`` (joint + actuator mounts), N m.
        """
        rot = terms.rotation
        w = terms.omega
        dh = self.inertia @ omega_dot + self._gyroscopic(w)
        c3, u = terms.actuators.c3_f, terms.actuators.axis
        m_act = rot.T @ (forces @ _cross_rows(c3, u))
        m_joint = dh - self.gravity_moment(rot) - m_act
        return float(rot[2] @ m_joint), float(rot[2] @ dh)
