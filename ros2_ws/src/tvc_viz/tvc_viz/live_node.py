"""``live_server``: the graph's topics served read-only to Foxglove over WebSocket.

Every ``discovery_period`` the node looks for new topics (those of its
namespace and ``/diagnostics``, or the ``topics`` listed) and advertises each
one as a :class:`tvc_viz.live_server.LiveServer` channel.  While a client
watches a channel, the node reads its topic raw (the serialized CDR bytes, as a
bag holds them) with a best-effort, volatile QoS (it matches reliable and
best-effort publishers alike and never makes a publisher wait for it) and
forwards every message with the log time the recorder gives it in a bag
(:func:`tvc_bags.log_time.log_time_ns`: its receive time, or the node clock in
sim time).  The topics are read through a
:class:`tvc_runtime.topic_tap.TopicTap`, drained once every ``forward_period``
(wall time): one executor wake forwards every topic's messages of the period,
instead of one wake per message, the viewer seeing them at most a period
later.  When no client watches, it holds no subscription and no forwarding
timer, so an unwatched server costs the graph nothing.  A client sees a
topic's data at most ``discovery_period`` after subscribing.  The server
accepts no client publishing, parameter or service request: the node has no
path back into the graph.
"""

from __future__ import annotations

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from tvc_bags.msgdefs import DefinitionNotFoundError
from tvc_bags.log_time import log_time_ns
from tvc_bags.msgtypes import message_class
from tvc_bags.selection import is_hidden
from tvc_runtime.parameters import declare_spec
from tvc_runtime.runner import run
from tvc_runtime.topic_tap import TopicTap

from .live_server import LiveServer
from .specs import LIVE

# depth: the messages of one forward period, with room for a lock-step sim running faster than real time
SUBSCRIPTION_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50,
                              reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)
ALWAYS = ('/diagnostics',)
NEVER = ('/rosout', '/parameter_events')   # logs and parameter traffic: not part of the view


class LiveServerNode(Node):
    """Foxglove live server node; ``kwargs`` go to :class:`rclpy.node.Node`.

    Attributes
    ----------
    server : LiveServer
        The WebSocket server (``server.url`` is its address).
    counts : dict of str to int
        messages received, topics served, topics refused (several types, no definition).
    watched : list of str
        Topics subscribed now (a client watches their channels).
    tap : TopicTap
        The subscriptions of the watched topics.
    """

    def __init__(self, **kwargs):
        super().__init__(LIVE.node, **kwargs)
        v = declare_spec(self, LIVE)
        self._wanted = {self.resolve_topic_name(t) for t in v['topics'] if t}
        self.server = LiveServer(v['host'], v['port'], message_backlog=v['message_backlog'])
        self._types: dict[str, type] = {}     # topics served -> message class
        self.tap = TopicTap(self, SUBSCRIPTION_QOS)
        self._refused: set[str] = set()
        self.counts = {'received': 0, 'topics': 0, 'refused': 0}
        self._forward_timer = self.create_timer(v['forward_period'], self.forward, autostart=False,
                                                clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.create_timer(v['discovery_period'], self.discover)
        self.discover()
        self.get_logger().info(f'Foxglove live view (read-only) on {self.server.url}')

    @property
    def watched(self) -> list[str]:
        return self.tap.topics

    def _selects(self, topic: str) -> bool:
        if self._wanted:
            return topic in self._wanted
        ns = self.get_namespace().rstrip('/') + '/'
        return topic in ALWAYS or (topic.startswith(ns) and topic not in NEVER and not is_hidden(topic))

    def discover(self) -> None:
        """Serve every newly seen selected topic that has exactly one type; subscribe the watched ones."""
        for topic, types in self.get_topic_names_and_types():
            if topic in self._types or topic in self._refused or not self._selects(topic):
                continue
            try:
                if len(types) != 1:
                    raise LookupError(f'several types {types}')
                cls = message_class(types[0])
                self.server.add_topic(topic, types[0])
            except (LookupError, DefinitionNotFoundError) as exc:
                self._refused.add(topic)
                self.counts['refused'] += 1
                self.get_logger().warn(f'{topic} not served: {exc}')
                continue
            self._types[topic] = cls
            self.counts['topics'] += 1
            self.get_logger().info(f'serving {topic} [{types[0]}]')
        for topic, cls in self._types.items():
            if self.server.watched(topic):
                self.tap.subscribe(topic, cls, raw=True)
            elif topic in self.tap.topics:
                self.tap.unsubscribe(topic)
        if self.tap.topics and self._forward_timer.is_canceled():
            self._forward_timer.reset()
        elif not self.tap.topics:
            self._forward_timer.cancel()

    def forward(self) -> None:
        """Send every message of the watched topics queued since the last call to the clients."""
        clock = self.get_clock()
        for topic in self.tap.topics:
            for data, info in self.tap.take(topic):
                self.server.log(topic, data, log_time_ns(clock, info))
                self.counts['received'] += 1

    def destroy_node(self) -> None:
        self.server.close()
        self.tap.destroy()
        super().destroy_node()


def main(args=None) -> int:
    return run(LiveServerNode, 'live_server', args)
