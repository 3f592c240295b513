"""tvc_model.sensor_calibration: one convention (reading = truth + bias) and its exact inverse."""

import numpy as np
import pytest
import yaml

from tvc_model.params import load_platform
from tvc_model.sensor_calibration import IMU_NAMES, SensorCalibration

OFFSET = [0.0123, -0.0456]                                  # rad
ACCEL = [0.31, -0.12, 0.05, -0.22, 0.18, -0.07]             # m/s^2, lower x y z, upper x y z
GYRO = [0.011, -0.004, 0.002, -0.013, 0.006, 0.001]         # rad/s


def overlay(tmp_path):
    """A platform overlay as ``tvc_bringup identify`` writes it: ``base:`` plus the sensor keys."""
    path = tmp_path / 'platform_overlay.yaml'
    path.write_text(yaml.safe_dump({'base': '', 'sensors': {
        'encoder': {'zero_offset': OFFSET}, 'imu': {'accel_bias': ACCEL, 'gyro_bias': GYRO}}}))
    return load_platform(path)


def test_the_strict_loader_takes_the_overlay_and_the_calibration_reads_it(tmp_path):
    cal = SensorCalibration.of(overlay(tmp_path))
    assert np.array_equal(cal.encoder_offset, OFFSET)
    assert np.array_equal(cal.accel_bias, np.reshape(ACCEL, (2, 3)))     # rows in IMU_NAMES order
    assert np.array_equal(cal.gyro_bias, np.reshape(GYRO, (2, 3)))
    assert IMU_NAMES == ('lower', 'upper')
    with pytest.raises(ValueError):                  # frozen: no consumer changes the platform's values
        cal.accel_bias[0, 0] = 1.0


def test_the_consumer_side_inverts_the_simulator_side(tmp_path):
    cal = SensorCalibration.of(overlay(tmp_path))
    rng = np.random.default_rng(4)
    q = rng.uniform(-0.3, 0.3, (50, 2))
    reading = cal.encoder_reading(q)
    assert np.allclose(reading - q, OFFSET, rtol=0.0, atol=1e-15)        # reading = truth + offset
    assert np.allclose(cal.encoder_angles(reading), q, rtol=0.0, atol=1e-12)
    for i, name in enumerate(IMU_NAMES):
        f, w = rng.normal(0.0, 9.81, 3), rng.normal(0.0, 2.0, 3)
        accel, gyro = cal.imu_reading(name, f, w)
        assert np.allclose(accel - f, ACCEL[3 * i:3 * i + 3], rtol=0.0, atol=1e-14)
        assert np.allclose(gyro - w, GYRO[3 * i:3 * i + 3], rtol=0.0, atol=1e-15)
        f2, w2 = cal.imu_calibrated(name, accel, gyro)
        assert np.allclose(f2, f, rtol=0.0, atol=1e-12) and np.allclose(w2, w, rtol=0.0, atol=1e-12)


def test_the_nominal_zeros_change_no_bit():
    cal = SensorCalibration.of(load_platform())
    rng = np.random.default_rng(5)
    q, f, w = rng.normal(size=2), rng.normal(size=3), rng.normal(size=3)
    assert np.array_equal(cal.encoder_reading(q), q) and np.array_equal(cal.encoder_angles(q), q)
    for name in IMU_NAMES:
        for out in (cal.imu_reading(name, f, w), cal.imu_calibrated(name, f, w)):
            assert np.array_equal(out[0], f) and np.array_equal(out[1], w)


def test_an_unknown_imu_is_named():
    with pytest.raises(ValueError, match="'middle'.*lower"):
        SensorCalibration.of(load_platform()).imu_calibrated('middle', np.zeros(3), np.zeros(3))
