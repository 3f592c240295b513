"""`ros2 run tvc_estimation complementary`: IMU -> attitude (sec. 5.4).

Subscribes ``imu/<imu>/data_raw`` (sensor_msgs/Imu, sensor-data QoS); for every
accepted sample publishes ``attitude`` (tvc_interfaces/Attitude, reliable, depth
10) and ``imu/data`` (sensor_msgs/Imu with the orientation filled, sensor-data
QoS), both stamped with the input's stamp (lock-step contract); ``/diagnostics``
every ``diagnostics_period`` with the rejection counters.  The math is in
:mod:`tvc_estimation.estimator`; the IMU's constant biases of ``platform_file``
(``sensors.imu``, e.g. an overlay from ``tvc_bringup identify``) are taken off
every sample there.
"""

from __future__ import annotations

import sys
import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu
from std_msgs.msg import Header
from tvc_interfaces.msg import Attitude
from tvc_model.params import load_platform
from tvc_runtime.message_auth import MessageSigner
from tvc_runtime.parameters import declare_spec
from tvc_runtime.qos import RELIABLE_STREAM
from tvc_runtime.runner import run
from tvc_runtime.stamps import header_seconds

from .estimator import TUNABLE, AttitudeEstimator
from .estimator_params import ESTIMATOR_SPEC, estimator_config
from .messages import EstimateMessages


class EstimatorNode(Node):
    """The attitude estimator; ``kwargs`` go to :class:`rclpy.node.Node` (context, parameter_overrides)."""

    def __init__(self, **kwargs):
        super().__init__('estimator', **kwargs)
        p = declare_spec(self, ESTIMATOR_SPEC, self._on_set_parameters)
        config = estimator_config(p)
        # ValueError on bad choices or a bad platform file
        self.estimator = AttitudeEstimator(load_platform(p['platform_file']), config)
        self.fixed_frame = p['fixed_frame']
        self._signer = MessageSigner(p, Attitude)   # KeyFileError (exit 2) on an unusable key
        self.source = (Attitude.SOURCE_COMPLEMENTARY if config.filter == 'complementary'
                       else Attitude.SOURCE_ESTIMATOR)
        self.imu_topic = f'imu/{config.imu}/data_raw'
        self._messages = EstimateMessages(self.fixed_frame, self.source)
        self.attitude_pub = self.create_publisher(Attitude, 'attitude', RELIABLE_STREAM)
        self.imu_pub = self.create_publisher(Imu, 'imu/data', qos_profile_sensor_data)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_subscription(Imu, self.imu_topic, self._on_imu, qos_profile_sensor_data)
        self.create_timer(p['diagnostics_period'], self._publish_diagnostics)
        self._was_calibrated = False
        self._refusals = 0
        self.get_logger().info(
            f'{config.filter} filter on the {config.joint} joint, {self.imu_topic} '
            f'(IMU {self.estimator.height * 1e3:.0f} mm above O); calibrating for '
            f'{config.calibration.duration} s at rest')

    def _on_set_parameters(self, changes: dict) -> str | None:
        """Retune with a run-time change the spec accepted; the reason to refuse it, or None."""
        try:
            self.estimator.retune(**{k: v for k, v in changes.items() if k in TUNABLE})
        except ValueError as e:
            return str(e)
        return None

    def _on_imu(self, msg: Imu) -> None:
        w, a = msg.angular_velocity, msg.linear_acceleration
        est = self.estimator.update(header_seconds(msg.header), (w.x, w.y, w.z), (a.x, a.y, a.z))
        if est is None:
            c = self.estimator.counters
            self.get_logger().warn(
                f'IMU sample rejected (non-finite {c.non_finite}, out of order {c.out_of_order}, '
                f'duplicate {c.duplicate} so far)', throttle_duration_sec=5.0)
            return
        self._log_calibration()
        attitude = self._messages.attitude(est, msg.header.stamp)
        self._signer.sign(attitude)
        self.attitude_pub.publish(attitude)
        self.imu_pub.publish(self._messages.imu(est, msg))

    def _log_calibration(self) -> None:
        e = self.estimator
        if e.counters.calibration_refused > self._refusals:
            self._refusals = e.counters.calibration_refused
            self.get_logger().warn(f'refused to calibrate: {e.last_refusal}; keep the platform still '
                                   f'and vertical (retrying)')
        if e.calibrated and not self._was_calibrated:
            self._was_calibrated = True
            self.get_logger().info(f'calibrated: gyro bias {np.round(e.gyro_bias, 5)} rad/s, '
                                   f'accel bias {np.round(e.accel_bias, 4)} m/s^2')

    def _publish_diagnostics(self) -> None:
        e = self.estimator
        c = e.counters
        status = DiagnosticStatus(name=f'{self.get_fully_qualified_name()}: attitude estimator',
                                  hardware_id=self.imu_topic)
        if not e.calibrated:
            status.level = DiagnosticStatus.WARN
            status.message = ('refused to calibrate: ' + e.last_refusal) if e.refused else 'calibrating'
        elif c.non_finite or c.out_of_order or c.duplicate or c.gaps:
            status.level = DiagnosticStatus.WARN
            status.message = 'calibrated; bad input seen'
        else:
            status.level = DiagnosticStatus.OK
            status.message = 'calibrated'
        values = {**vars(c), 'calibrated': e.calibrated, 'period': e.period,
                  'gyro_bias': np.round(e.gyro_bias, 6).tolist(),
                  'accel_bias': np.round(e.accel_bias, 5).tolist(), 'filter': e.config.filter}
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        self.diagnostics_pub.publish(DiagnosticArray(
            header=Header(stamp=self.get_clock().now().to_msg()), status=[status]))


def main(args=None) -> None:
    sys.exit(run(EstimatorNode, 'complementary', args))


if __name__ == '__main__':
    main()
