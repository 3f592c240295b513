"""The live server through a WebSocket client of our own that speaks the Foxglove protocol.

The client subscribes, receives markers and attitude as CDR, decodes them with
the advertised ros2msg schemas (mcap_ros2's decoder, an independent library), and
is refused when it tries to advertise, publish, read or set parameters, or call a
service; nothing reaches the graph.
"""

import json
import struct
import threading
import time

import numpy as np
import pytest
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory
from rclpy.parameter import Parameter
from rclpy.qos import ReliabilityPolicy
from rclpy.serialization import serialize_message
from websockets.sync.client import connect

from tvc_bags.msgdefs import message_definition
from tvc_interfaces.msg import Attitude, GroundTruth, ValveCommand
from tvc_model.kinematics import PlatformKinematics
from tvc_model.params import load_platform
from tvc_viz.live_node import LiveServerNode
from tvc_viz.markers_node import RELIABLE, RigMarkersNode
from tvc_viz.rig_model import axis_of

NS = 'tvc'
PLATFORM = load_platform()
# the SDK speaks the protocol of foxglove/ws-protocol's spec under its own subprotocol name
SUBPROTOCOLS = ['foxglove.websocket.v1', 'foxglove.sdk.v1']
WRITE_CAPABILITIES = {'clientPublish', 'parameters', 'parametersSubscribe', 'services', 'connectionGraph'}


class Client:
    """A minimal Foxglove WebSocket client: JSON ops, binary message data (opcode 1)."""

    def __init__(self, url):
        # entered as the context manager it is (websockets >= 17.1); closed by close()
        self.ws = connect(url, subprotocols=SUBPROTOCOLS, proxy=None, compression=None, open_timeout=5).__enter__()
        self.channels = {}          # id -> advertised channel
        self.status = []
        self.data = []              # (subscription id, log time ns, payload)
        self.info = None
        self.services = []

    def pump(self, until, timeout=10.0):
        deadline = time.monotonic() + timeout
        while not until():
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            try:
                raw = self.ws.recv(timeout=min(left, 0.2))
            except TimeoutError:
                continue
            if isinstance(raw, bytes):
                assert raw[0] == 1, f'unexpected binary opcode {raw[0]}'
                sub, t = struct.unpack_from('<IQ', raw, 1)
                self.data.append((sub, t, raw[13:]))
                continue
            msg = json.loads(raw)
            if msg['op'] == 'serverInfo':
                self.info = msg
            elif msg['op'] == 'advertise':
                self.channels.update({c['id']: c for c in msg['channels']})
            elif msg['op'] == 'status':
                self.status.append(msg)
            elif msg['op'] == 'advertiseServices':
                self.services += msg['services']
        return True

    def channel(self, topic):
        return next((c for c in self.channels.values() if c['topic'] == topic), None)

    def send(self, op, **fields):
        self.ws.send(json.dumps({'op': op, **fields}))


@pytest.fixture
def graph(node_factory, executor):
    ns = {'namespace': NS}
    server = node_factory(LiveServerNode, **ns, parameter_overrides=[
        Parameter('port', value=0), Parameter('discovery_period', value=0.1)])
    node_factory(RigMarkersNode, **ns, parameter_overrides=[Parameter('joint', value='homokinetic')])
    probe = node_factory('probe', **ns)
    stop = threading.Event()
    spinner = threading.Thread(target=lambda: [executor.spin_once(timeout_sec=0.02) for _ in iter(stop.is_set, True)])
    spinner.start()
    try:
        yield server, probe
    finally:
        stop.set()
        spinner.join()


def test_a_port_in_use_is_a_clear_error(node_factory):
    first = node_factory(LiveServerNode, parameter_overrides=[Parameter('port', value=0)])
    with pytest.raises(ValueError, match=f'cannot serve on 127.0.0.1:{first.server.port}'):
        node_factory(LiveServerNode, parameter_overrides=[Parameter('port', value=first.server.port)])


def test_client_subscribes_decodes_markers_and_attitude_and_cannot_write(graph):
    server, probe = graph
    assert server.server.url.startswith('ws://127.0.0.1:')
    commands = []
    probe.create_subscription(ValveCommand, 'valves/command', commands.append, RELIABLE)
    pub_gt = probe.create_publisher(GroundTruth, 'sim/ground_truth', RELIABLE)
    pub_att = probe.create_publisher(Attitude, 'attitude', 10)
    client = Client(server.server.url)
    try:
        assert client.ws.subprotocol in SUBPROTOCOLS
        assert client.pump(lambda: client.info is not None)
        assert not WRITE_CAPABILITIES & set(client.info['capabilities'])
        topics = {'markers': f'/{NS}/rig/markers', 'attitude': f'/{NS}/attitude'}
        assert client.pump(lambda: all(client.channel(t) for t in topics.values()))
        decoders = {}
        for topic in topics.values():
            ch = client.channel(topic)
            assert (ch['encoding'], ch['schemaEncoding']) == ('cdr', 'ros2msg')
            assert ch['schema'] == message_definition(ch['schemaName']).text     # as the bags hold it
            schema = Schema(id=ch['id'], name=ch['schemaName'], encoding='ros2msg', data=ch['schema'].encode())
            decoders[ch['id']] = DecoderFactory().decoder_for('cdr', schema)   # as BagReader.decoder
        assert not server.watched                # no client subscribed yet: no ROS subscription
        sub_ids = {client.channel(t)['id']: k for k, t in enumerate(topics.values())}
        client.send('subscribe', subscriptions=[{'id': k, 'channelId': c} for c, k in sub_ids.items()])
        by_sub = {k: c for c, k in sub_ids.items()}

        q = np.array([0.1, 0.15])
        att = Attitude(theta=0.25, phi=-1.5)
        got = {}

        def received():
            for sub, _, payload in client.data:
                got[sub] = decoders[by_sub[sub]](payload)
            return len(got) == 2

        k = 0
        deadline = time.monotonic() + 10.0
        while not received() and time.monotonic() < deadline:
            k += 1
            g = GroundTruth()
            g.header.stamp.nanosec = k * 20_000_000
            g.rotation_vector.x, g.rotation_vector.y = q
            pub_gt.publish(g)
            pub_att.publish(att)
            client.pump(lambda: False, timeout=0.1)
        assert received(), f'received on {set(got)} only'
        assert (got[1].theta, got[1].phi) == (0.25, -1.5)
        markers = got[0].markers
        assert all(m.header.frame_id == 'base_link' for m in markers)
        c3 = PlatformKinematics(PLATFORM, 'homokinetic').actuators(q).c3_f
        for i in range(2):
            m = next(m for m in markers if m.ns == 'actuators' and m.id == i)
            o = m.pose.orientation
            top = np.array([m.pose.position.x, m.pose.position.y, m.pose.position.z]) + \
                axis_of(np.array([o.x, o.y, o.z, o.w])) * m.scale.z / 2
            np.testing.assert_allclose(top, c3[i], atol=1e-9)

        # --- the writes a client could try: publishing and parameters refused with an error status
        client.status.clear()
        client.send('advertise', channels=[{'id': 5, 'topic': f'/{NS}/valves/command', 'encoding': 'cdr',
                                            'schemaName': 'tvc_interfaces/msg/ValveCommand'}])
        assert client.pump(lambda: len(client.status) == 1, timeout=5)
        assert 'clientPublish' in client.status[0]['message']
        client.ws.send(struct.pack('<BI', 1, 5) + serialize_message(ValveCommand()))   # client message data
        assert client.pump(lambda: len(client.status) == 2, timeout=5)
        assert 'channel' in client.status[1]['message'].lower()
        client.send('getParameters', parameterNames=[], id='get')
        client.send('setParameters', parameters=[{'name': '/tvc/planner.period', 'value': 1.0}], id='set')
        assert client.pump(lambda: len(client.status) == 4, timeout=5)
        assert all('parameters' in s['message'] for s in client.status[2:])
        assert all(s['level'] == 2 for s in client.status)           # errors
        # a service call: no service is advertised, and no response comes (pump fails on any other opcode)
        client.ws.send(struct.pack('<BIII', 2, 1, 1, 3) + b'cdr' + b'\x00' * 8)
        client.pump(lambda: False, timeout=0.5)
        assert not client.services
        assert not commands                                  # nothing reached the graph
        assert server.counts['received'] > 0
        assert server.watched == sorted(topics.values())
        # read through the tap, drained once a forward period: no subscription of the server node wakes its executor
        assert not list(server.subscriptions)
        # its readers are best effort: the loop's reliable writers keep no acknowledgement state for a viewer
        reader = server.tap.node.get_name()
        for topic in topics.values():
            mine = [i for i in probe.get_subscriptions_info_by_topic(topic) if i.node_name == reader]
            assert mine and all(i.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for i in mine)
        client.send('unsubscribe', subscriptionIds=list(by_sub))
        assert client.pump(lambda: not server.watched, timeout=5)    # unwatched: unsubscribed again
    finally:
        client.ws.close()
