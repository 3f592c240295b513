"""The estimator's output messages, refilled for every estimate, and the nominal period.

References: the estimate's own fields (angles, ``F_T_S`` through scipy's quaternion,
rates, specific force), the raw message's header and covariances (sensor_msgs/Imu), and
``numpy.median`` for the period.
"""

from __future__ import annotations

import math

import numpy as np
from rclpy.serialization import deserialize_message, serialize_message
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import Imu
from tvc_interfaces.msg import Attitude
from tvc_model.params import load_platform
from tvc_model.rotations import gimbal_matrix

from tvc_estimation.estimator import AttitudeEstimator, EstimatorConfig, make_estimate
from tvc_estimation.messages import EstimateMessages

PLATFORM = load_platform()


def _estimate(k: int):
    alpha, beta = 0.01 * k, -0.02 * k
    return make_estimate(0.02 * k, gimbal_matrix(alpha, beta), np.array([alpha, beta]),
                         np.array([0.1, -0.2, 0.3 * k]), np.array([0.5, 0.0, 9.8]), Attitude.STATUS_CALIBRATED)


def _raw(k: int) -> Imu:
    raw = Imu()
    raw.header.stamp.sec, raw.header.frame_id = k, 'imu_lower_link'
    raw.angular_velocity_covariance = [1e-6 * k] * 9
    raw.linear_acceleration_covariance = [1e-4 * k] * 9
    return raw


def test_each_call_carries_its_own_estimate():
    out = EstimateMessages('base_link', Attitude.SOURCE_COMPLEMENTARY)
    for k in (1, 2):
        est, raw = _estimate(k), _raw(k)
        att = out.attitude(est, raw.header.stamp)
        # what publish() sends, before the next refill (its fields: CDR padding bytes are uninitialised)
        wire = repr(deserialize_message(serialize_message(att), Attitude))
        imu = out.imu(est, raw)
        assert (att.theta, att.phi, att.alpha, att.beta) == (est.theta, est.phi, est.alpha, est.beta)
        assert att.header.stamp.sec == k and att.header.frame_id == 'base_link'
        assert att.source == Attitude.SOURCE_COMPLEMENTARY and att.status == est.status
        q = Rotation.from_matrix(est.rotation).as_quat()
        q = -q if q[3] < 0 else q
        o = att.orientation
        np.testing.assert_allclose([o.x, o.y, o.z, o.w], q, atol=1e-15)
        assert [imu.orientation.x, imu.orientation.y, imu.orientation.z, imu.orientation.w] == \
            [o.x, o.y, o.z, o.w]
        assert att.spin_rate == att.angular_velocity.z == est.angular_velocity[2]
        assert imu.header is raw.header
        assert [imu.linear_acceleration.x, imu.linear_acceleration.z] == [0.5, 9.8]
        assert list(imu.angular_velocity_covariance) == [1e-6 * k] * 9
        assert list(imu.linear_acceleration_covariance) == [1e-4 * k] * 9
        assert list(imu.orientation_covariance) == [0.0] * 9      # "covariance unknown"
        again = deserialize_message(serialize_message(out.attitude(est, raw.header.stamp)), Attitude)
        assert repr(again) == wire                                # refilling is idempotent


def test_nominal_period_is_the_median_of_the_recent_steps():
    e = AttitudeEstimator(PLATFORM, EstimatorConfig())
    rng = np.random.default_rng(4)
    stamps = np.cumsum(rng.uniform(0.015, 0.025, 40)).tolist()
    for n, t in enumerate(stamps):
        e.update(t, (0.0, 0.0, 0.0), (0.0, 0.0, 9.81))
        if n >= 1:
            steps = [b - a for a, b in zip(stamps[:n], stamps[1:n + 1])][-25:]
            assert e.period == float(np.median(steps))              # even and odd counts
    assert math.isfinite(e.period)
