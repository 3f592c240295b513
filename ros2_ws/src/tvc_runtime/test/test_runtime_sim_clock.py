"""ClockTicks: a sim-time node's one /clock subscription sets its clock, then calls the node's callback."""

from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from tvc_runtime.sim_clock import ClockTicks
from tvc_testing.fixtures import spin_until


def test_one_subscription_sets_the_node_clock_before_the_callback(node_factory, executor):
    node = node_factory('ticked', parameter_overrides=[Parameter('use_sim_time', value=True)])
    seen = []                                       # (node clock, ticks.ns) inside the callback
    ticks = ClockTicks(node, lambda msg: seen.append((node.get_clock().now().nanoseconds, ticks.ns)), 10)
    assert [s.topic_name for s in node.subscriptions].count('/clock') == 1
    assert ticks.ns == 0 and node.get_clock().now().nanoseconds == 0
    probe = node_factory('probe')
    pub = probe.create_publisher(Clock, '/clock', 10)
    assert spin_until(executor, lambda: pub.get_subscription_count() > 0)
    sent = [(3, 250_000_000), (3, 270_000_000), (3, 270_000_000), (1, 0)]   # a repeat, then back in time
    for k, (sec, nanosec) in enumerate(sent):
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = sec, nanosec
        pub.publish(msg)
        assert spin_until(executor, lambda: len(seen) > k, timeout=3.0)
    expected = [sec * 1_000_000_000 + nanosec for sec, nanosec in sent]
    assert seen == [(ns, ns) for ns in expected]
    assert node.get_clock().now().nanoseconds == ticks.ns == 1_000_000_000
