"""Subscriptions read on demand, outside the executor: many messages for one wake.

Every subscription of a spun node wakes its executor once per message, and in
rclpy a wake (the executor's bookkeeping, the take, the callback's Python
frame) costs a few hundred microseconds of CPU, several times the work a
forwarding callback does.  A :class:`TopicTap` holds its subscriptions on a
node of its own that no executor spins (hidden: its name starts with ``_``;
no service, which no one would answer, no ``/rosout``, no global arguments,
so no ``/clock`` subscription either): the middleware queues each topic's messages in the
reader's history (``qos.depth`` of them) and :meth:`TopicTap.take` drains
them when its owner decides, for example on one timer wake per period.

Topic names resolve with the owner's namespace and remapping rules, so the
tap reads exactly the topic its owner would have subscribed.
"""

from __future__ import annotations

from typing import Any

from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile

from .tap_names import tap_name

#: s (wall): how often a node takes from its tap while an input waits for a tapped message (a
#: held attitude for its setpoint); short against a period, and only while something waits
HOLD_POLL = 0.002


class TopicTap:
    """Subscriptions of ``owner``'s topics that nothing spins; read with :meth:`take`.

    Parameters
    ----------
    owner : rclpy.node.Node
        The node the tap reads for (its context, namespace and remapping).
    qos : QoSProfile
        Every subscription's QoS; its depth bounds the messages kept between two takes
        (older ones are dropped by the middleware, as for any KEEP_LAST reader).
    """

    def __init__(self, owner: Node, qos: QoSProfile):
        self._owner = owner
        self._qos = qos
        self.node = Node(tap_name(owner.get_name()), namespace=owner.get_namespace(), context=owner.context,
                         use_global_arguments=False, enable_rosout=False, start_parameter_services=False,
                         parameter_overrides=[Parameter('start_type_description_service', value=False)])
        self._subs: dict[str, Any] = {}

    @property
    def topics(self) -> list[str]:
        """Topics subscribed now (as given to :meth:`subscribe`)."""
        return sorted(self._subs)

    def subscribe(self, topic: str, msg_type: type, raw: bool = False) -> None:
        """Start queueing ``topic``'s messages (serialized bytes with ``raw``).  Idempotent."""
        if topic not in self._subs:
            self._subs[topic] = self.node.create_subscription(
                msg_type, self._owner.resolve_topic_name(topic), _never_called, self._qos, raw=raw)

    def unsubscribe(self, topic: str) -> None:
        """Stop reading ``topic`` (its queued messages are dropped).  Idempotent."""
        sub = self._subs.pop(topic, None)
        if sub is not None:
            self.node.destroy_subscription(sub)

    def take(self, topic: str) -> list[tuple[Any, dict]]:
        """Every message of ``topic`` queued since the last take, oldest first.

        Returns
        -------
        list of (message, dict)
            The message (bytes when raw) and its middleware info
            (``source_timestamp``, ``received_timestamp``, ns).
        """
        sub = self._subs[topic]
        taken = []
        with sub.handle:
            while (item := sub.handle.take_message(sub.msg_type, sub.raw)) is not None:
                taken.append(item)
        return taken

    def destroy(self) -> None:
        """Destroy the tap's node and subscriptions."""
        self._subs.clear()
        self.node.destroy_node()


def _never_called(_msg) -> None:     # the tap's node is never spun
    raise AssertionError('a TopicTap subscription was dispatched by an executor')
