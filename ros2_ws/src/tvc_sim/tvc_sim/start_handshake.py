"""When the lock-step plant may publish set 0: the loop it feeds is connected (no ROS import).

Set 0 must not be published into the void: each of ``start_publishers``
(default ``valves/command``) has a publisher, each of ``start_subscribers``
(default: any sensor topic) a subscriber, ``/clock`` at least
``start_clock_subscribers`` subscribers, and each ``start_node_subscriptions``
node ("node topic" pairs) subscribes its topic.  The plant starts anyway when
``start_timeout`` passes.
"""

from __future__ import annotations

from typing import Protocol

from tvc_runtime.tap_names import node_names
from tvc_sim.sensors import IMU_NAMES

#: The topics of a sensor set (``gimbal/joint_states`` on the gimbaled joint only).
SENSOR_TOPICS = (*(f'imu/{n}/data_raw' for n in IMU_NAMES), 'gimbal/joint_states',
                 'actuators/state', 'sim/ground_truth')


class Graph(Protocol):
    """What the handshake asks of the ROS graph (an ``rclpy.node.Node`` answers it)."""

    def count_subscribers(self, topic: str) -> int: ...
    def count_publishers(self, topic: str) -> int: ...
    def get_namespace(self) -> str: ...
    def resolve_topic_name(self, topic: str) -> str: ...
    def get_subscriptions_info_by_topic(self, topic: str) -> list: ...


def node_subscription_pairs(entries: list[str]) -> list[tuple[str, str]]:
    """``start_node_subscriptions`` entries as (node, topic); ValueError naming a malformed one."""
    pairs = []
    for entry in entries:
        parts = entry.split()
        if len(parts) != 2:
            raise ValueError(f'start_node_subscriptions: {entry!r} is not "node topic"')
        pairs.append((parts[0], parts[1]))
    return pairs


def subscribes(graph: Graph, node: str, topic: str) -> bool:
    """Whether ``node`` of the graph's namespace subscribes ``topic`` (relative names resolved there).

    A subscription of the node's :class:`~tvc_runtime.topic_tap.TopicTap` counts as the node's.
    """
    names = node_names(node)
    return any(i.node_name in names and i.node_namespace == graph.get_namespace()
               for i in graph.get_subscriptions_info_by_topic(graph.resolve_topic_name(topic)))


def loop_connected(graph: Graph, subscribers: list[str], publishers: list[str], clock_subscribers: int,
                   node_subscriptions: list[tuple[str, str]]) -> bool:
    """Whether the loop is connected (module docstring)."""
    listening = (all(graph.count_subscribers(t) > 0 for t in subscribers) if subscribers
                 else any(graph.count_subscribers(t) > 0 for t in SENSOR_TOPICS))
    talking = all(graph.count_publishers(t) > 0 for t in publishers)
    clocked = graph.count_subscribers('/clock') >= clock_subscribers
    return talking and listening and clocked and all(subscribes(graph, n, t) for n, t in node_subscriptions)
