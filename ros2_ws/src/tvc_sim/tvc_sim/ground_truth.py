"""The simulator's ground truth as a ``tvc_interfaces/GroundTruth`` message (no rclpy)."""

from __future__ import annotations

import numpy as np
from tvc_interfaces.msg import GroundTruth


class GroundTruthMessages:
    """Builds ``sim/ground_truth`` from plant states, filling one message object again each time.

    The message is serialised when published, so refilling it is safe and
    spares the construction of its nine sub-messages per step; the
    fixed-size ``float64[2]`` fields take float64 arrays as they are.

    Parameters
    ----------
    frame_id : str
        The fixed base frame F (``tvc_runtime.hardware_messages.BASE_FRAME``).
    """

    def __init__(self, frame_id: str):
        g = self._msg = GroundTruth()
        g.header.frame_id = frame_id
        g.attitude.header.frame_id = frame_id
        g.attitude.source = g.attitude.SOURCE_GROUND_TRUTH

    def __call__(self, s, stamp) -> GroundTruth:
        """The message of the plant state ``s`` (:class:`tvc_sim.plant_model.PlantState`) stamped ``stamp``."""
        g = self._msg
        g.header.stamp = stamp
        att = g.attitude
        att.header.stamp = stamp
        att.theta, att.phi = float(s.theta), float(s.phi)
        att.alpha, att.beta = float(s.alpha), float(s.beta)
        qx, qy, qz, qw = np.asarray(s.orientation, float).tolist()
        o = att.orientation
        o.x, o.y, o.z, o.w = qx, qy, qz, qw
        w = att.angular_velocity
        w.x, w.y, w.z = np.asarray(s.omega, float).tolist()
        att.spin_rate = float(s.spin_rate)
        q0, q1 = np.asarray(s.q, float).tolist()
        r = g.rotation_vector
        r.x, r.y, r.z = q0, q1, 0.0
        c = g.table_centre
        c.x, c.y, c.z = np.asarray(s.table_centre, float).tolist()
        g.actuator_length = _pair(s.lengths)
        g.actuator_velocity = _pair(s.velocities)
        g.actuator_force = _pair(s.forces)
        g.friction_force = _pair(s.friction)
        g.spool_angle = _pair(s.spool)
        g.pressure_a = _pair(s.pressure_a)
        g.pressure_b = _pair(s.pressure_b)
        g.at_end_stop = [bool(x) for x in s.at_end_stop]
        g.base_moment_z = float(s.base_moment_z)
        g.kinetic_energy = float(s.kinetic_energy)
        g.potential_energy = float(s.potential_energy)
        return g


def _pair(values) -> np.ndarray:
    """A ``float64[2]`` field's value: a contiguous float64 array of shape (2,) (the setter's fast path)."""
    return np.ascontiguousarray(values, dtype=np.float64).reshape(2)

