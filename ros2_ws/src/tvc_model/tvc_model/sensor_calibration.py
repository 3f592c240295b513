"""The rig's constant sensor calibrations: what a reading adds to the truth, and how to take it off.

``platform.sensors`` carries, zero for the nominal model and fitted by
``tvc_bringup identify`` into a platform overlay:

* ``encoder.zero_offset`` (alpha, beta), rad: the encoders' reading minus the
  true gimbal angles (the index alignment of a real encoder);
* ``imu.accel_bias`` and ``imu.gyro_bias`` (lower x y z, upper x y z in S),
  m/s^2 and rad/s: each IMU's reading minus the true specific force and
  angular rate (an accelerometer's mounting tilt is part of its bias).

One convention for both sides, written once here::

    reading = truth + bias         (the simulator: :meth:`SensorCalibration.encoder_reading`,
                                    :meth:`SensorCalibration.imu_reading`)
    truth   = reading - bias       (every consumer: :meth:`SensorCalibration.encoder_angles`,
                                    :meth:`SensorCalibration.imu_calibrated`)

The simulator adds the bias before the converter's quantization, as the real
sensor does; a consumer takes it off the converted (SI) reading.  With the
nominal zeros both directions return their input bit for bit.  No rclpy here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .params import Platform

#: IMU names, in the order of the rows of ``sensors.imu.accel_bias`` / ``gyro_bias``.
IMU_NAMES = ('lower', 'upper')


def _frozen(values, shape) -> np.ndarray:
    a = np.reshape(np.array(values, dtype=float), shape)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class SensorCalibration:
    """The constant sensor biases of one platform (build it with :meth:`of`).

    Attributes
    ----------
    encoder_offset : ndarray, shape (2,)
        Encoder reading minus the true (alpha, beta), rad.
    accel_bias, gyro_bias : ndarray, shape (2, 3)
        IMU reading minus the truth, one row per :data:`IMU_NAMES` entry, in S,
        m/s^2 and rad/s.
    """

    encoder_offset: np.ndarray
    accel_bias: np.ndarray
    gyro_bias: np.ndarray

    @classmethod
    def of(cls, platform: Platform) -> 'SensorCalibration':
        """The calibration ``platform.sensors`` carries."""
        s = platform.sensors
        return cls(_frozen(s.encoder.zero_offset, (2,)), _frozen(s.imu.accel_bias, (2, 3)),
                   _frozen(s.imu.gyro_bias, (2, 3)))

    def encoder_reading(self, angles) -> np.ndarray:
        """What the encoders read (before quantization) at the true (alpha, beta) ``angles``, rad."""
        return np.asarray(angles, dtype=float) + self.encoder_offset

    def encoder_angles(self, reading) -> np.ndarray:
        """The true (alpha, beta) of an encoder ``reading`` (shape (..., 2)), rad."""
        return np.asarray(reading, dtype=float) - self.encoder_offset

    def imu_reading(self, imu: str, specific_force, angular_rate) -> tuple[np.ndarray, np.ndarray]:
        """What IMU ``imu`` reads (before quantization) for the true specific force and rate.

        Parameters
        ----------
        imu : str
            ``'lower'`` or ``'upper'``.
        specific_force, angular_rate : array_like, shape (3,)
            In S, m/s^2 and rad/s.

        Returns
        -------
        accel, gyro : ndarray, shape (3,)
        """
        i = self.index(imu)
        return (np.asarray(specific_force, dtype=float) + self.accel_bias[i],
                np.asarray(angular_rate, dtype=float) + self.gyro_bias[i])

    def imu_calibrated(self, imu: str, accel, gyro) -> tuple[np.ndarray, np.ndarray]:
        """The true specific force and angular rate of IMU ``imu``'s reading (in S, SI).

        Returns
        -------
        specific_force, angular_rate : ndarray, shape (3,)
        """
        i = self.index(imu)
        return (np.asarray(accel, dtype=float) - self.accel_bias[i],
                np.asarray(gyro, dtype=float) - self.gyro_bias[i])

    @staticmethod
    def index(imu: str) -> int:
        """Row of IMU ``imu`` in the bias arrays (ValueError naming the choices otherwise)."""
        try:
            return IMU_NAMES.index(imu)
        except ValueError:
            raise ValueError(f'unknown IMU {imu!r}: expected one of {IMU_NAMES}') from None
