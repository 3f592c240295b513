"""The simulator's ground truth as a serialised ``tvc_interfaces/GroundTruth`` message."""

from __future__ import annotations

import numpy as np
from tvc_interfaces.msg import GroundTruth

from tvc_runtime.cdr_template import CdrTemplate

_PAIRS = ('actuator_length', 'actuator_velocity', 'actuator_force', 'friction_force', 'spool_angle',
          'pressure_a', 'pressure_b', 'at_end_stop')
#: The fields that change from one state to the next, in the message's order.
DYNAMIC = ('header.stamp.sec', 'header.stamp.nanosec', 'attitude.header.stamp.sec', 'attitude.header.stamp.nanosec',
           'attitude.theta', 'attitude.phi', 'attitude.alpha', 'attitude.beta',
           *(f'attitude.orientation.{c}' for c in 'xyzw'), *(f'attitude.angular_velocity.{c}' for c in 'xyz'),
           'attitude.spin_rate', *(f'rotation_vector.{c}' for c in 'xyz'), *(f'table_centre.{c}' for c in 'xyz'),
           *(f'{name}[{i}]' for name in _PAIRS for i in (0, 1)),
           'base_moment_z', 'kinetic_energy', 'potential_energy')


class GroundTruthMessages:
    """Serialises ``sim/ground_truth`` from plant states into one message template.

    The constant fields (frame ids, the source) are set once; each state's
    numbers are written into the serialised form (:class:`tvc_runtime.cdr_template.CdrTemplate`),
    which a publisher sends as it is.

    Parameters
    ----------
    frame_id : str
        The fixed base frame F (``tvc_runtime.hardware_messages.BASE_FRAME``).
    """

    def __init__(self, frame_id: str):
        g = GroundTruth()
        g.header.frame_id = frame_id
        g.attitude.header.frame_id = frame_id
        g.attitude.source = g.attitude.SOURCE_GROUND_TRUTH
        self._template = CdrTemplate(g, DYNAMIC)

    def __call__(self, s, sec: int, nanosec: int) -> bytes:
        """The serialised message of the plant state ``s`` (:class:`tvc_sim.plant_model.PlantState`),
        stamped ``sec``, ``nanosec``; the rotation vector is ``(q0, q1, 0)``."""
        return self._template(
            sec, nanosec, sec, nanosec, float(s.theta), float(s.phi), float(s.alpha), float(s.beta),
            *_floats(s.orientation), *_floats(s.omega), float(s.spin_rate), *_floats(s.q), 0.0,
            *_floats(s.table_centre), *_floats(s.lengths), *_floats(s.velocities), *_floats(s.forces),
            *_floats(s.friction), *_floats(s.spool), *_floats(s.pressure_a), *_floats(s.pressure_b),
            *(bool(x) for x in s.at_end_stop), float(s.base_moment_z), float(s.kinetic_energy),
            float(s.potential_energy))


def _floats(values) -> list[float]:
    """An array-like's entries as Python floats."""
    return np.asarray(values, dtype=float).ravel().tolist()
