"""`ros2 run tvc_estimation encoders`: gimbal/joint_states -> attitude (source ENCODERS).

Subscribes ``gimbal/joint_states`` (sensor_msgs/JointState with
``gimbal_alpha_joint`` and ``gimbal_beta_joint``, sensor-data QoS) and publishes
``attitude`` (reliable, depth 10) stamped with the input's stamp, so the
controller takes the encoders or the estimator by remapping one topic.
Angular velocity: finite difference over the stamps (:mod:`.encoder_attitude`).
The encoders' zero offsets of ``platform_file`` (``sensors.encoder.zero_offset``,
e.g. an overlay from ``tvc_bringup identify``) are taken off every sample.
An encoder marked invalid (NaN, the DAQ bridge's faulted channel) gives an
attitude with NaN angles and ``STATUS_DEGRADED``, on which the controller
demands null.
"""

from __future__ import annotations

import math
import sys

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState
from std_msgs.msg import Header
from tvc_interfaces.msg import Attitude
from tvc_model.params import load_platform
from tvc_runtime.hardware_messages import JOINT_NAMES
from tvc_runtime.message_auth import MessageSigner
from tvc_runtime.parameters import declare_spec
from tvc_runtime.qos import RELIABLE_STREAM
from tvc_runtime.runner import run
from tvc_runtime.stamps import header_seconds

from .encoder_attitude import EncoderAttitude
from .estimator_params import ENCODERS_SPEC
from .messages import EstimateMessages, degraded_attitude_message


class EncoderNode(Node):
    """Encoder attitude; ``kwargs`` go to :class:`rclpy.node.Node`."""

    def __init__(self, **kwargs):
        super().__init__('encoders', **kwargs)
        p = declare_spec(self, ENCODERS_SPEC)   # joint: gimbaled only (the homokinetic platform needs
                                                 # `tvc_estimation complementary`)
        self.fixed_frame = p['fixed_frame']
        self.core = EncoderAttitude(load_platform(p['platform_file']))   # ParameterError names the key
        self._messages = EstimateMessages(self.fixed_frame, Attitude.SOURCE_ENCODERS)
        self._signer = MessageSigner(p, Attitude)   # KeyFileError (exit 2) on an unusable key
        self.attitude_pub = self.create_publisher(Attitude, 'attitude', RELIABLE_STREAM)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_subscription(JointState, 'gimbal/joint_states', self._on_joints,
                                 qos_profile_sensor_data)
        self.create_timer(p['diagnostics_period'], self._publish_diagnostics)

    def _on_joints(self, msg: JointState) -> None:
        try:
            alpha, beta = (float(msg.position[list(msg.name).index(n)]) for n in JOINT_NAMES)
        except (ValueError, IndexError):
            self.core.counters.malformed += 1
            self.get_logger().warn(f'joint_states without positions of {JOINT_NAMES} '
                                   f'(names {list(msg.name)})', throttle_duration_sec=5.0)
            return
        est = self.core.update(header_seconds(msg.header), alpha, beta)
        if est is None and not (math.isfinite(alpha) and math.isfinite(beta)):
            self.get_logger().error(f'encoder marked invalid (alpha, beta) = ({alpha}, {beta}): '
                                    'attitude degraded', throttle_duration_sec=1.0)
            self._publish(degraded_attitude_message(msg.header.stamp, self.fixed_frame,
                                                    Attitude.SOURCE_ENCODERS))
            return
        if est is None:
            c = self.core.counters
            self.get_logger().warn(f'encoder sample rejected (non-finite {c.non_finite}, out of '
                                   f'order {c.out_of_order}, duplicate {c.duplicate} so far)',
                                   throttle_duration_sec=5.0)
            return
        self._publish(self._messages.attitude(est, msg.header.stamp))

    def _publish(self, attitude: Attitude) -> None:
        self._signer.sign(attitude)
        self.attitude_pub.publish(attitude)

    def _publish_diagnostics(self) -> None:
        c = self.core.counters
        bad = c.non_finite + c.out_of_order + c.duplicate + c.malformed
        status = DiagnosticStatus(
            name=f'{self.get_fully_qualified_name()}: encoder attitude', hardware_id='gimbal encoders',
            level=DiagnosticStatus.WARN if bad else DiagnosticStatus.OK,
            message='bad input seen' if bad else 'ok',
            values=[KeyValue(key=k, value=str(v)) for k, v in vars(c).items()])
        self.diagnostics_pub.publish(DiagnosticArray(
            header=Header(stamp=self.get_clock().now().to_msg()), status=[status]))


def main(args=None) -> None:
    sys.exit(run(EncoderNode, 'encoders', args))


if __name__ == '__main__':
    main()
