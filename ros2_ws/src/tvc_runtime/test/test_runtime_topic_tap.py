"""TopicTap: subscriptions that no executor dispatches, drained in one call."""

from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from std_msgs.msg import Int32

from tvc_runtime.topic_tap import TopicTap
from tvc_testing.fixtures import spin_for, spin_until

RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


def test_take_returns_every_queued_message_in_order_and_the_executor_never_runs_them(node_factory, executor):
    owner = node_factory('owner', namespace='ns', cli_args=['--ros-args', '-r', 'counts:=renamed'])
    tap = TopicTap(owner, RELIABLE)
    tap.subscribe('counts', Int32)
    tap.subscribe('counts', Int32)                       # idempotent
    assert tap.topics == ['counts']
    # a hidden node (ros2 node list leaves it out) of the owner's namespace, reading the remapped topic
    assert tap.node.get_name() == '_owner_tap' and tap.node.get_namespace() == '/ns'
    assert [s.topic_name for s in tap.node.subscriptions] == ['/ns/renamed']
    assert not tap.node.get_service_names_and_types_by_node('_owner_tap', '/ns')   # no parameter services
    probe = node_factory('probe', namespace='ns')
    pub = probe.create_publisher(Int32, 'renamed', RELIABLE)
    assert spin_until(executor, lambda: pub.get_subscription_count() == 1)
    for k in range(30):
        pub.publish(Int32(data=k))
    spin_for(executor, 0.5)         # the owner is spun: the tap's subscription would raise if dispatched
    got = []
    assert spin_until(executor, lambda: got.extend(m.data for m, _ in tap.take('counts')) or len(got) >= 30)
    assert got == list(range(30))
    assert tap.take('counts') == []
    tap.unsubscribe('counts')
    tap.unsubscribe('counts')
    assert tap.topics == [] and not list(tap.node.subscriptions)
    tap.destroy()


def test_raw_take_gives_the_serialized_bytes_and_their_timestamps(node_factory, executor):
    owner = node_factory('owner')
    tap = TopicTap(owner, RELIABLE)
    tap.subscribe('/raw_counts', Int32, raw=True)
    probe = node_factory('probe')
    pub = probe.create_publisher(Int32, '/raw_counts', RELIABLE)
    assert spin_until(executor, lambda: pub.get_subscription_count() == 1)
    pub.publish(Int32(data=7))
    taken = []
    assert spin_until(executor, lambda: taken.extend(tap.take('/raw_counts')) or taken)
    (data, info), = taken
    assert isinstance(data, bytes) and deserialize_message(data, Int32).data == 7
    assert info['received_timestamp'] >= info['source_timestamp'] > 0
    tap.destroy()
