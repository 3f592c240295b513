"""The hardware-side sensor topics, built one way for the plant simulator and the serial bridge.

``tvc_sim plant`` and ``tvc_daq_bridge serial`` publish the same topics
(CONTRACTS.md), so that one replaces the other: the names, types, QoS, frames
and covariances come from here, and each sample set is filled into the same
messages by :class:`HardwareMessages`.  Values are SI in the table frame S
(accelerations m/s^2, rates rad/s, angles rad, pressures Pa gauge, forces N).
It creates no publisher: a node creates its own (plain or lifecycle) from
:data:`TOPICS` with :data:`QOS`.
"""

from __future__ import annotations

import array
import math

import numpy as np
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu, JointState
from tvc_interfaces.msg import ActuatorState

#: key -> (message type, relative topic name); ``joints`` only where there are encoders (gimbaled).
TOPICS = {
    'lower': (Imu, 'imu/lower/data_raw'),
    'upper': (Imu, 'imu/upper/data_raw'),
    'joints': (JointState, 'gimbal/joint_states'),
    'actuators': (ActuatorState, 'actuators/state'),
}
#: Sensor data: best effort, a late sample is worth nothing.
QOS = qos_profile_sensor_data
IMU_FRAMES = {'lower': 'imu_lower_link', 'upper': 'imu_upper_link'}
#: Frame of actuators/state and of the ground truth.
BASE_FRAME = 'base_link'
#: The gimbal's crosshead encoders: alpha (about x'), beta (about y), sec. 5.2.
JOINT_NAMES = ['gimbal_alpha_joint', 'gimbal_beta_joint']


def _diagonal(variance: float) -> list[float]:
    return [variance, 0.0, 0.0, 0.0, variance, 0.0, 0.0, 0.0, variance]


class HardwareMessages:
    """One message per hardware-side topic, refilled for every sample set.

    A publisher serialises on ``publish``, so a message can be refilled as soon
    as it is published; each thread that publishes needs its own instance.

    Parameters
    ----------
    accel_variance, gyro_variance : float
        Per-axis variance of one IMU sample, (m/s^2)^2 and (rad/s)^2
        (:meth:`tvc_model.sensor_scaling.SensorScaling.imu_variances`).
    imu_frames : dict
        frame_id of each IMU's messages.
    """

    def __init__(self, accel_variance: float, gyro_variance: float, imu_frames: dict = IMU_FRAMES):
        self._imu = {}
        for key in ('lower', 'upper'):
            m = Imu()
            m.header.frame_id = imu_frames[key]
            m.orientation_covariance[0] = -1.0          # no orientation (REP-145)
            m.angular_velocity_covariance = _diagonal(gyro_variance)
            m.linear_acceleration_covariance = _diagonal(accel_variance)
            self._imu[key] = m
        self._joints = JointState(name=JOINT_NAMES)
        self._actuators = ActuatorState()
        self._actuators.header.frame_id = BASE_FRAME

    def imu(self, key: str, stamp, gyro, accel) -> Imu:
        """``imu/<key>/data_raw``: rates (3,) rad/s and specific force (3,) m/s^2 in S."""
        m = self._imu[key]
        m.header.stamp = stamp
        w, a = m.angular_velocity, m.linear_acceleration
        w.x, w.y, w.z = float(gyro[0]), float(gyro[1]), float(gyro[2])
        a.x, a.y, a.z = float(accel[0]), float(accel[1]), float(accel[2])
        return m

    def joints(self, stamp, angles) -> JointState:
        """``gimbal/joint_states``: the encoder angles (alpha, beta), rad."""
        m = self._joints
        m.header.stamp = stamp
        m.position = array.array('d', (float(angles[0]), float(angles[1])))   # the setter's fast path
        return m

    def actuators(self, stamp, pressure_a, pressure_b, supply_pressure, force,
                  spool_angle=(math.nan, math.nan)) -> ActuatorState:
        """``actuators/state``: chamber and supply pressures (Pa gauge), load-cell forces (N), spools (rad).

        The spool angle is NaN where no spool encoder is fitted (the platform has none, sec. 5.3).
        """
        m = self._actuators
        m.header.stamp = stamp
        # float64[2] fields take a float64 array of 2 as it is (a list is checked element by element)
        m.pressure_a = _pair(pressure_a)
        m.pressure_b = _pair(pressure_b)
        m.supply_pressure = float(supply_pressure)
        m.force = _pair(force)
        m.spool_angle = _pair(spool_angle)
        return m


def _pair(values) -> np.ndarray:
    """A ``float64[2]`` field's value: a new float64 array of shape (2,); ValueError otherwise."""
    return np.array(values, dtype=np.float64).reshape(2)
