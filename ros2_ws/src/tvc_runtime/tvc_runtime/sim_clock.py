"""One ``/clock`` subscription for a sim-time node that also acts on each tick.

Under ``use_sim_time`` rclpy's time source subscribes ``/clock`` for the node
clock.  A node that itself acts on every tick (the trajectory's setpoint, the
controller's watchdog) would, with a subscription of its own, take every
``/clock`` twice: two deliveries and two executor wakes a lock-step step.
:class:`ClockTicks` gives the node one subscription instead: its callback
sets the node clock as the time source does (``TimeSource.clock_callback``),
then calls the node's own.  The time source is detached from the node (its
subscription destroyed); the node clock stays on ROS time, set by that one
subscription.  ``use_sim_time`` cannot change at run time
(:func:`tvc_runtime.parameters.declare_spec` refuses it), so the time source
never subscribes again.
"""

from __future__ import annotations

from typing import Callable

from rclpy.node import Node
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock

from .stamps import to_ns

CLOCK_TOPIC = '/clock'


class ClockTicks:
    """Make ``node``'s only ``/clock`` subscription set its clock, then call ``callback(msg)``.

    Parameters
    ----------
    node : rclpy.node.Node
        A node with ``use_sim_time`` true.
    callback : callable
        Called with each ``/clock`` message, after the node clock has taken it.
    qos : QoSProfile or int
        Of the subscription.

    Attributes
    ----------
    ns : int
        The last ``/clock`` taken, integer ns (0 before any): what the node clock reads, since
        that subscription is the only one that sets it; reading it here skips rclpy's
        ``Clock.now()`` (a lock and a ``Time`` object) on a node's hot path.
    subscription : rclpy.subscription.Subscription
    """

    def __init__(self, node: Node, callback: Callable[[Clock], None], qos: QoSProfile | int):
        self.ns = 0
        source = node._time_source       # the node's own time source (rclpy.node.Node sets it up)
        source.detach_node()             # destroys its /clock subscription; the clock stays on ROS time

        def on_clock(msg: Clock) -> None:
            source.clock_callback(msg)
            self.ns = to_ns(msg.clock)
            callback(msg)
        self.subscription = node.create_subscription(Clock, CLOCK_TOPIC, on_clock, qos)

