"""The plant's messages from CdrTemplates (tvc_sim.set_messages, ground_truth) against rclpy's own serialisation."""

import math

import numpy as np
from builtin_interfaces.msg import Time
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from tvc_interfaces.msg import ActuatorState, GroundTruth

from tvc_bags.cdr import encode
from tvc_model.params import load_platform
from tvc_runtime import hardware_messages as hw
from tvc_sim.ground_truth import GroundTruthMessages
from tvc_sim.plant_model import PlantModel
from tvc_sim.set_messages import SetMessages


def _fields(msg):
    """Every field of a message as nested plain values (NaN as a string: it equals itself here)."""
    if hasattr(msg, 'get_fields_and_field_types'):
        return {f: _fields(getattr(msg, f)) for f in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple)) or (hasattr(msg, '__len__') and not isinstance(msg, str)):
        return [_fields(v) for v in list(msg)]
    if hasattr(msg, 'item'):
        msg = msg.item()
    return 'nan' if isinstance(msg, float) and math.isnan(msg) else msg


def test_refilled_bytes_deserialise_to_the_message_filled_the_ordinary_way():
    """Sample after sample, the template's bytes are the message HardwareMessages fills (frames,
    names, covariances, NaN spool angles included), field for field."""
    rng = np.random.default_rng(3)
    reference, fast = hw.HardwareMessages(1.5e-3, 2.5e-6), SetMessages(1.5e-3, 2.5e-6)
    for _ in range(20):
        sec, ns = int(rng.integers(0, 2**31 - 1)), int(rng.integers(0, 10**9))
        stamp = Time(sec=sec, nanosec=ns)
        g, a, p = rng.normal(size=3), rng.normal(size=3) * 10, rng.normal(size=(5, 2)) * 1e6
        for name in hw.IMU_FRAMES:
            assert _fields(deserialize_message(fast.imu(name, sec, ns, g.tolist(), a.tolist()), Imu)) == \
                _fields(reference.imu(name, stamp, g, a))
        assert _fields(deserialize_message(fast.joints(sec, ns, p[0].tolist()), JointState)) == \
            _fields(reference.joints(stamp, p[0]))
        assert _fields(deserialize_message(fast.actuators(sec, ns, p[1].tolist(), p[2].tolist(), p[3, 0],
                                                          p[4].tolist()), ActuatorState)) == \
            _fields(reference.actuators(stamp, p[1], p[2], p[3, 0], p[4]))


def test_ground_truth_bytes_carry_every_state_field():
    plant = PlantModel(load_platform(), 'gimbaled', 'load1')
    build = GroundTruthMessages('base_link')
    s = plant.advance(0.02, lambda t: np.full((2, np.size(t)), 0.05))
    g = deserialize_message(build(s, 7, 123), GroundTruth)
    assert (g.attitude.header.stamp.sec, g.attitude.header.stamp.nanosec) == (7, 123)
    assert g.attitude.source == g.attitude.SOURCE_GROUND_TRUTH and g.attitude.auth.sender == ''
    assert list(g.at_end_stop) == s.at_end_stop.tolist() and list(g.actuator_force) == s.forces.tolist()
    assert list(g.friction_force) == s.friction.tolist() and list(g.actuator_velocity) == s.velocities.tolist()
    assert [g.attitude.angular_velocity.x, g.attitude.angular_velocity.y, g.attitude.angular_velocity.z] == \
        s.omega.tolist()
    assert (g.base_moment_z, g.potential_energy, g.attitude.spin_rate) == (
        s.base_moment_z, s.potential_energy, s.spin_rate)
    assert g.rotation_vector.z == 0.0


def test_the_plant_publishes_exactly_the_cdr_payload():
    """Each serialised message of the plant is as long as its CDR payload (tvc_bags.cdr's encoder:
    what a publisher of the message sends and a bag holds), not rclpy's longer buffer (8 bytes
    past the payload for the joint states)."""
    fast = SetMessages(1.5e-3, 2.5e-6)
    state = PlantModel(load_platform(), 'gimbaled', 'load1').advance(0.02, lambda t: np.full((2, np.size(t)), 0.05))
    samples = [(fast.clock(3, 7), Clock), (fast.joints(3, 7, [0.1, -0.2]), JointState),
               (fast.actuators(3, 7, [1e5, 2e5], [3e5, 4e5], 1.5e6, [10.0, -20.0]), ActuatorState),
               (GroundTruthMessages('base_link')(state, 3, 7), GroundTruth),
               *((fast.imu(name, 3, 7, [0.1, 0.2, 0.3], [1.0, 2.0, 9.8]), Imu) for name in hw.IMU_FRAMES)]
    for data, cls in samples:
        exact = encode(f'{cls.__module__.split(".")[0]}/msg/{cls.__name__}', deserialize_message(data, cls))
        assert len(data) == len(exact), cls.__name__
