"""checked_input: bytes that are no message of the topic's type are counted, where a typed subscription sees nothing."""

from rclpy.serialization import serialize_message
from tvc_interfaces.msg import ValveCommand

from tvc_runtime.checked_input import CheckedDecoder, subscribe
from tvc_testing.fixtures import spin_until

GARBAGE = b'\x00\x01\x00\x00' + b'\xff' * 20     # a CDR header, then no ValveCommand


def test_decoder_returns_the_message_or_counts_the_bytes(node_factory):
    decoder = CheckedDecoder(node_factory('decoding'), ValveCommand, 'valves/command')
    msg = ValveCommand(step=42)
    assert decoder(serialize_message(msg)) == msg
    assert decoder(GARBAGE) is None and decoder(b'') is None
    assert decoder.malformed == 2


def test_subscription_counts_what_a_typed_one_drops_unseen(node_factory, executor):
    node = node_factory('checked')
    typed, checked = [], []
    node.create_subscription(ValveCommand, 'valves/command', typed.append, 10)
    sub, decoder = subscribe(node, ValveCommand, 'valves/command', checked.append, 10)
    assert sub.topic_name == '/valves/command'
    pub = node_factory('stranger').create_publisher(ValveCommand, 'valves/command', 10)
    assert spin_until(executor, lambda: pub.get_subscription_count() == 2)
    pub.publish(GARBAGE)
    pub.publish(ValveCommand(step=7))
    assert spin_until(executor, lambda: checked and typed)
    assert [m.step for m in checked] == [7] and decoder.malformed == 1
    assert [m.step for m in typed] == [7]       # Fast DDS dropped the bytes before rclpy: no count, no log
