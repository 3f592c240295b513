"""The lock-step plant's start handshake: when the loop counts as connected (no ROS graph needed)."""

from types import SimpleNamespace

from tvc_runtime.tap_names import tap_name
from tvc_sim.start_handshake import loop_connected, node_subscription_pairs, subscribes


class FakeGraph:
    """Subscriptions as (node, namespace, topic); publishers as topic names."""

    def __init__(self, subscriptions, publishers=(), namespace='/tvc'):
        self.subs, self.pubs, self.ns = list(subscriptions), list(publishers), namespace

    def get_namespace(self):
        return self.ns

    def resolve_topic_name(self, topic):
        return topic if topic.startswith('/') else f'{self.ns}/{topic}'

    def count_subscribers(self, topic):
        return sum(t == self.resolve_topic_name(topic) for _, _, t in self.subs)

    def count_publishers(self, topic):
        return sum(t == self.resolve_topic_name(topic) for t in self.pubs)

    def get_subscriptions_info_by_topic(self, topic):
        return [SimpleNamespace(node_name=n, node_namespace=ns) for n, ns, t in self.subs if t == topic]


def test_a_node_subscribes_through_its_tap_and_no_one_else_counts():
    g = FakeGraph([(tap_name('rig_markers'), '/tvc', '/tvc/attitude/setpoint'),
                   ('rig_markers', '/tvc', '/tvc/sim/ground_truth'),
                   ('rig_markers', '/other', '/tvc/imu/lower/data_raw'),
                   ('_stranger_tap', '/tvc', '/tvc/valves/demand')])
    assert subscribes(g, 'rig_markers', 'attitude/setpoint')          # its tap's subscription
    assert subscribes(g, 'rig_markers', 'sim/ground_truth')           # its own
    assert not subscribes(g, 'rig_markers', 'imu/lower/data_raw')     # a namesake in another namespace
    assert not subscribes(g, 'rig_markers', 'valves/demand')          # another node's tap


def test_the_loop_is_connected_once_every_condition_holds():
    pairs = node_subscription_pairs(['rig_markers attitude/setpoint'])
    subs = [('controller', '/tvc', '/tvc/attitude'), ('c', '/tvc', '/clock'), ('d', '/tvc', '/clock')]
    g = FakeGraph(subs, publishers=['/tvc/valves/command'])
    assert not loop_connected(g, ['attitude'], ['valves/command'], 2, pairs)    # the markers not yet
    g.subs.append((tap_name('rig_markers'), '/tvc', '/tvc/attitude/setpoint'))
    assert loop_connected(g, ['attitude'], ['valves/command'], 2, pairs)
    assert not loop_connected(g, ['attitude'], ['valves/command'], 3, pairs)    # a /clock subscriber short
