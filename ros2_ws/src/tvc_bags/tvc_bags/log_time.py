"""The log time of a received message, as rosbag2's recorder stamps it (no ROS import)."""

from __future__ import annotations


def log_time_ns(clock, info: dict) -> int:
    """Receive time from the middleware (``info['received_timestamp']``, ns), or ``clock`` under sim time.

    Under sim time (``clock.ros_time_is_active``), or when the middleware gave no receive time, the
    node clock's ``now()``: a bag of a lock-step run is stamped in sim time.
    """
    received = info.get('received_timestamp')
    if clock.ros_time_is_active or not received:
        return clock.now().nanoseconds
    return int(received)
