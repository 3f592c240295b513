"""Inputs that count what is not a message of their type, which a typed subscription never sees.

Any writer on the domain may publish any bytes on a topic (rclpy's
``Publisher.publish`` sends serialised bytes as they are).  Fast DDS drops a
sample its type support cannot deserialise inside ``rmw_take``, which then
reports nothing taken: a node on a typed subscription never learns that
something came, and nothing counts it.  :class:`CheckedDecoder` deserialises
the bytes itself (``rclpy.serialization.deserialize_message``, what the
executor would call otherwise): a message is returned, anything else counted
and logged (throttled).  :func:`subscribe` is a ``raw=True`` subscription
through one, for a node's callback that takes messages as before.
"""

from __future__ import annotations

from typing import Any, Callable

from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
from rclpy.subscription import Subscription


class CheckedDecoder:
    """Deserialise the CDR bytes of one topic; count and log what is no ``msg_type``.

    Parameters
    ----------
    node : rclpy.node.Node
        For the (throttled) log.
    msg_type : type
        The topic's message type.
    topic : str
        As named in the log.

    Attributes
    ----------
    malformed : int
        Inputs that were no message of the type.
    """

    def __init__(self, node: Node, msg_type: type, topic: str):
        self._node, self.msg_type, self.topic = node, msg_type, topic
        self.malformed = 0

    def __call__(self, data: bytes) -> Any | None:
        """The message in ``data``, or None (counted, logged) if it is none."""
        try:
            return deserialize_message(data, self.msg_type)
        except RuntimeError as exc:       # rclpy's RMWError: Fast CDR could not read it as the type
            self.malformed += 1
            self._node.get_logger().warning(
                f'dropped {len(data)} bytes on {self.topic} that are no {self.msg_type.__name__} '
                f'({self.malformed} so far): {exc}', throttle_duration_sec=1.0)
            return None


def subscribe(node: Node, msg_type: type, topic: str, callback: Callable[[Any], None],
              qos: QoSProfile | int) -> tuple[Subscription, CheckedDecoder]:
    """A subscription on ``topic`` that calls ``callback(msg)`` with each message, counting the rest.

    Returns the subscription and its decoder (``decoder.malformed``).
    """
    decoder = CheckedDecoder(node, msg_type, topic)

    def on_bytes(data: bytes) -> None:
        msg = decoder(data)
        if msg is not None:
            callback(msg)
    return node.create_subscription(msg_type, topic, on_bytes, qos, raw=True), decoder
