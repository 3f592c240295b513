"""A platform overlay's sensor calibrations, applied by the simulator and taken off by the consumers.

The rig of these tests carries encoder zero offsets and IMU biases (an overlay as
``tvc_bringup identify`` writes it).  Whole multiples of the converters' steps, so that the
simulator's quantization of ``truth + bias`` commutes with the bias: the calibrated readings
are then the nominal rig's to rounding, and so is every attitude computed from them.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
import yaml
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu, JointState
from tvc_interfaces.msg import Attitude
from tvc_model.params import load_platform
from tvc_model.sensor_scaling import SensorScaling
from tvc_sim.sensors import SensorModel
from tvc_testing.fixtures import spin_until

from tvc_estimation.encoder_attitude import EncoderAttitude
from tvc_estimation.encoder_node import EncoderNode
from tvc_estimation.estimator import AttitudeEstimator, EstimatorConfig
from tvc_estimation.estimator_node import EstimatorNode

NOMINAL = load_platform()
SC = SensorScaling(NOMINAL)
RES, ALSB, GLSB = SC.encoder.lsb, SC.accel.lsb, SC.gyro.lsb
OFFSET_COUNTS = [7, -4]
# the lower accelerometer's x bias (1.8 m/s^2, a 10 deg mounting tilt) is beyond what the rest
# window believes a bias (calibration_accel_bias_max = 1.5 m/s^2): only the overlay makes it usable
ACCEL_LSBS = [3000, -400, 250, -120, 300, 80]
GYRO_LSBS = [40, -25, 12, -30, 18, 5]
PERIOD = NOMINAL.daq.period


@pytest.fixture
def overlay_file(tmp_path):
    path = tmp_path / 'platform_overlay.yaml'
    path.write_text(yaml.safe_dump({'base': '', 'sensors': {
        'encoder': {'zero_offset': [k * RES for k in OFFSET_COUNTS]},
        'imu': {'accel_bias': [k * ALSB for k in ACCEL_LSBS], 'gyro_bias': [k * GLSB for k in GYRO_LSBS]}}}))
    return path


def states(n: int, rest: int):
    """Gimbal states: ``rest`` frames at the vertical, then alpha, beta sinusoids (10 and 6 deg)."""
    for k in range(n):
        t = max(0, k - rest) * PERIOD
        w = 2.0 * math.pi * 0.5
        amp = np.radians([10.0, 6.0])
        q = amp * np.array([math.sin(w * t), 1.0 - math.cos(w * t)])
        qd = amp * w * np.array([math.cos(w * t), math.sin(w * t)])
        qdd = amp * w * w * np.array([-math.sin(w * t), math.cos(w * t)])
        if k < rest:
            qd = qdd = np.zeros(2)
        yield SimpleNamespace(q=q, qd=qd, qdd=qdd, alpha=q[0], beta=q[1], pressure_a=np.array([2e5, 3e5]),
                              pressure_b=np.array([4e5, 5e5]), supply_pressure=15e5, forces=np.zeros(2))


def run(platform, rig, seed=7, n=250, rest=120, filter='complementary'):
    """Sensor readings of ``rig`` (the simulator) through the consumers built on ``platform``."""
    sensors = SensorModel(rig, seed, 'gimbaled')
    enc = EncoderAttitude(platform)
    est = AttitudeEstimator(platform, EstimatorConfig(filter=filter, joint='gimbaled', imu='lower'))
    out = []
    for k, s in enumerate(states(n, rest)):
        r = sensors.read(s)
        e = enc.update(k * PERIOD, *r.encoder_angles)
        i = est.update(k * PERIOD, r.imu['lower'].gyro, r.imu['lower'].accel)
        out.append((s, e, i))
    return out, est


def test_simulator_then_calibrated_consumers_reproduce_the_nominal_attitude(overlay_file):
    rig = load_platform(overlay_file)
    nominal, est_nominal = run(NOMINAL, NOMINAL)
    corrected, est_corrected = run(rig, rig)
    assert est_nominal.calibrated and est_corrected.calibrated
    for (s, e0, i0), (_, e1, i1) in zip(nominal, corrected):
        # encoders: the same attitude as the nominal rig's, within a count of the truth
        assert np.allclose([e1.alpha, e1.beta], [e0.alpha, e0.beta], rtol=0.0, atol=1e-12)
        assert np.allclose(e1.rotation, e0.rotation, rtol=0.0, atol=1e-12)
        assert np.allclose(e1.angular_velocity, e0.angular_velocity, rtol=0.0, atol=1e-9)
        assert abs(e1.alpha - s.alpha) <= RES / 2 + 1e-12 and abs(e1.beta - s.beta) <= RES / 2 + 1e-12
        # IMU filter: the same estimates and status from the calibrated samples
        assert i1.status == i0.status
        assert np.allclose([i1.alpha, i1.beta, i1.theta], [i0.alpha, i0.beta, i0.theta], rtol=0.0, atol=1e-12)
        assert np.allclose(i1.specific_force, i0.specific_force, rtol=0.0, atol=1e-12)
        assert np.allclose(i1.angular_velocity, i0.angular_velocity, rtol=0.0, atol=1e-12)
    # the rest window found the same per-run residual biases (the rig's are taken off before it)
    assert np.allclose(est_corrected.accel_bias, est_nominal.accel_bias, rtol=0.0, atol=1e-12)
    assert np.allclose(est_corrected.gyro_bias, est_nominal.gyro_bias, rtol=0.0, atol=1e-12)


def test_consumers_without_the_overlay_see_the_offsets(overlay_file):
    rig = load_platform(overlay_file)
    uncorrected, est = run(NOMINAL, rig)
    s, e, _ = uncorrected[-1]
    assert e.alpha - s.alpha == pytest.approx(OFFSET_COUNTS[0] * RES, abs=RES / 2 + 1e-12)
    assert e.beta - s.beta == pytest.approx(OFFSET_COUNTS[1] * RES, abs=RES / 2 + 1e-12)
    # the tilted lower IMU: the rest windows refused as "tilted", the filter never calibrates
    assert not est.calibrated and est.counters.calibration_refused > 0
    _, at_rest = run(NOMINAL, rig, n=120, rest=120)
    assert at_rest.counters.calibration_refused > 0 and 'tilted' in at_rest.last_refusal


def test_encoder_offsets_off_the_count_grid_cost_at_most_a_count(tmp_path):
    path = tmp_path / 'overlay.yaml'
    path.write_text(yaml.safe_dump({'base': '', 'sensors': {'encoder': {'zero_offset': [0.3 * RES, -2.6 * RES]}}}))
    rig = load_platform(path)
    for (s, e, _) in run(rig, rig, n=60, rest=5)[0]:
        assert abs(e.alpha - s.alpha) <= RES + 1e-12 and abs(e.beta - s.beta) <= RES + 1e-12


def _joint_state(t, alpha, beta):
    msg = JointState(name=['gimbal_alpha_joint', 'gimbal_beta_joint'], position=[float(alpha), float(beta)])
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(t), int(round((t - int(t)) * 1e9))
    return msg


def test_encoders_node_started_with_the_overlay_publishes_the_corrected_attitude(node_factory, executor,
                                                                                 overlay_file):
    node = node_factory(EncoderNode, parameter_overrides=[Parameter('platform_file', value=str(overlay_file))])
    rig = node_factory('calibrated_encoder_rig')
    pub = rig.create_publisher(JointState, 'gimbal/joint_states', qos_profile_sensor_data)
    got: list[Attitude] = []
    rig.create_subscription(Attitude, 'attitude', got.append, 10)
    assert spin_until(executor, lambda: pub.get_subscription_count() > 0
                      and rig.count_publishers('attitude') > 0, timeout=10.0)
    offset = np.array(OFFSET_COUNTS) * RES
    truth = [(12 * RES, -5 * RES), (13 * RES, -5 * RES)]
    for k, q in enumerate(truth):      # the encoders read the truth plus their zero offsets
        n = len(got)
        pub.publish(_joint_state(1.0 + k * PERIOD, *(np.array(q) + offset)))
        assert spin_until(executor, lambda: len(got) > n, timeout=5.0)
        a = got[-1]
        assert a.source == Attitude.SOURCE_ENCODERS and a.status == Attitude.STATUS_CALIBRATED
        assert a.alpha == pytest.approx(q[0], abs=1e-12) and a.beta == pytest.approx(q[1], abs=1e-12)
        assert a.theta == pytest.approx(math.acos(math.cos(q[0]) * math.cos(q[1])), abs=1e-12)   # eq. 3.1-3.2
    assert a.angular_velocity.x == pytest.approx(RES / PERIOD, rel=1e-9)      # alpha_dot, eq. 3.5
    assert node.get_parameter('platform_file').value == str(overlay_file)


def test_estimator_node_started_with_the_overlay_takes_the_biases_off(node_factory, executor, overlay_file):
    node_factory(EstimatorNode, parameter_overrides=[Parameter('platform_file', value=str(overlay_file))])
    rig = node_factory('calibrated_imu_rig')
    pub = rig.create_publisher(Imu, 'imu/lower/data_raw', qos_profile_sensor_data)
    got: list[Imu] = []
    rig.create_subscription(Imu, 'imu/data', got.append, qos_profile_sensor_data)
    assert spin_until(executor, lambda: pub.get_subscription_count() > 0
                      and rig.count_publishers('imu/data') > 0, timeout=10.0)
    f, w = np.array([0.0, 0.0, 9.81]), np.array([0.01, -0.02, 0.03])
    msg = Imu()
    msg.header.stamp.sec = 1
    a, g = msg.linear_acceleration, msg.angular_velocity
    a.x, a.y, a.z = (f + np.array(ACCEL_LSBS[:3]) * ALSB).tolist()
    g.x, g.y, g.z = (w + np.array(GYRO_LSBS[:3]) * GLSB).tolist()
    # before its rest window the filter has no biases of its own: imu/data is the reading less the overlay's
    assert spin_until(executor, lambda: (pub.publish(msg), len(got) > 0)[1], timeout=5.0)
    out = got[0]
    a, g = out.linear_acceleration, out.angular_velocity
    assert np.allclose([a.x, a.y, a.z], f, rtol=0.0, atol=1e-12)
    assert np.allclose([g.x, g.y, g.z], w, rtol=0.0, atol=1e-12)


@pytest.mark.parametrize('node_class', [EncoderNode, EstimatorNode], ids=['encoders', 'estimator'])
def test_a_bad_platform_file_is_refused_at_start(node_factory, tmp_path, node_class):
    with pytest.raises(ValueError, match='cannot read platform file'):
        node_factory(node_class, parameter_overrides=[Parameter('platform_file', value=str(tmp_path / 'none.yaml'))])
    bad = tmp_path / 'bad.yaml'
    bad.write_text(yaml.safe_dump({'base': '', 'sensors': {'imu': {'gyro_bias': [0.0] * 5}}}))
    with pytest.raises(ValueError, match='sensors.imu.gyro_bias'):
        node_factory(node_class, parameter_overrides=[Parameter('platform_file', value=str(bad))])
