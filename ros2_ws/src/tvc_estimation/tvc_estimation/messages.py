"""Conversions between the estimator's core values and ROS messages (no rclpy).

:class:`EstimateMessages` refills one message per output topic for every
estimate: a publisher serialises on ``publish``, so a message can be refilled
as soon as it is published, and building an ``Imu`` or an ``Attitude`` anew
costs more than the filter step.
"""

from __future__ import annotations

from geometry_msgs.msg import Quaternion, Vector3
from sensor_msgs.msg import Imu
from std_msgs.msg import Header
from tvc_interfaces.msg import Attitude
from tvc_model.rotations import quaternion_xyzw

from .estimator import Estimate


class EstimateMessages:
    """The ``attitude`` and ``imu/data`` messages of one node, refilled for every estimate.

    The messages are shared between calls: each thread that publishes needs
    its own instance, and a message is to be published before the next call.

    Parameters
    ----------
    frame_id : str
        The attitude's frame (the fixed frame F).
    source : int
        ``Attitude.SOURCE_*`` of the node.
    """

    def __init__(self, frame_id: str, source: int):
        self._attitude = Attitude(header=Header(frame_id=frame_id), source=source)
        self._imu = Imu()   # orientation_covariance all zeros: "covariance unknown" (sensor_msgs/Imu)

    def attitude(self, est: Estimate, stamp) -> Attitude:
        """``tvc_interfaces/Attitude`` of an estimate; ``stamp`` is the input's (builtin_interfaces/Time)."""
        msg = self._attitude
        msg.header.stamp = stamp
        msg.theta, msg.phi, msg.alpha, msg.beta = est.theta, est.phi, est.alpha, est.beta
        q = msg.orientation                                # x, y, z, w of F_T_S (ROS order)
        q.x, q.y, q.z, q.w = quaternion_xyzw(est.rotation)
        w = msg.angular_velocity
        w.x, w.y, w.z = est.angular_velocity.tolist()
        msg.spin_rate = w.z                                # component along z'' (sec. 6.3.1)
        msg.status = est.status
        return msg

    def imu(self, est: Estimate, raw: Imu) -> Imu:
        """``imu/data``: the raw message with the biases removed and the orientation filled.

        The orientation is that of the attitude message of the same estimate
        (:meth:`attitude`, called first).
        """
        msg = self._imu
        msg.header = raw.header
        q, o = msg.orientation, self._attitude.orientation
        q.x, q.y, q.z, q.w = o.x, o.y, o.z, o.w
        w, a = msg.angular_velocity, msg.linear_acceleration
        w.x, w.y, w.z = est.angular_velocity.tolist()
        a.x, a.y, a.z = est.specific_force.tolist()
        msg.angular_velocity_covariance = raw.angular_velocity_covariance
        msg.linear_acceleration_covariance = raw.linear_acceleration_covariance
        return msg


def degraded_attitude_message(stamp, frame_id: str, source: int) -> Attitude:
    """An ``Attitude`` that says the source has no valid attitude: NaN angles, ``STATUS_DEGRADED``.

    Published instead of nothing when the input is marked invalid (the DAQ
    bridge's NaN for a faulted sensor), so the controller nulls at once rather
    than after its staleness limit.
    """
    nan = float('nan')
    msg = Attitude()
    msg.header = Header(stamp=stamp, frame_id=frame_id)
    msg.theta = msg.phi = msg.alpha = msg.beta = msg.spin_rate = nan
    msg.orientation = Quaternion(x=nan, y=nan, z=nan, w=nan)
    msg.angular_velocity = Vector3(x=nan, y=nan, z=nan)
    msg.source = source
    msg.status = Attitude.STATUS_DEGRADED
    return msg
