"""CdrTemplate (tvc_runtime.cdr_template) against rclpy's own serialisation of the same messages."""

import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState
from visualization_msgs.msg import Marker, MarkerArray

from tvc_runtime.cdr_template import CdrTemplate


def test_a_longer_string_moves_the_fields_after_it():
    """The layout follows the template's own strings and sequence lengths."""
    m = JointState(name=['a' * 13, 'b'], position=[0.0, 0.0, 0.0], velocity=[0.0])
    m.header.frame_id = 'x' * 7
    t = CdrTemplate(m, ('header.stamp.nanosec', 'position[2]', 'velocity[0]'))
    back = deserialize_message(t(9, 2.5, -4.0), JointState)
    assert (back.header.stamp.nanosec, list(back.position), list(back.velocity)) == (9, [0.0, 0.0, 2.5], [-4.0])
    assert back.name == ['a' * 13, 'b'] and back.header.frame_id == 'x' * 7


@pytest.mark.parametrize('dynamic', [('header',), ('position[5]',), ('nosuch',),
                                     ('position[1]', 'header.stamp.sec')])
def test_fields_that_are_not_primitive_or_string_or_out_of_order_are_refused(dynamic):
    with pytest.raises(ValueError):
        CdrTemplate(JointState(position=[0.0, 0.0]), dynamic)


def _array(texts):
    """A MarkerArray of text markers after a line list, as the rig markers draw them."""
    line = Marker(ns='table', id=2, type=Marker.LINE_LIST)
    line.header.frame_id = 'base_link'
    line.points = [line.pose.position.__class__(x=float(i)) for i in range(4)]
    out = [line]
    for i, text in enumerate(texts):
        m = Marker(ns='spools', id=i, type=Marker.TEXT_VIEW_FACING, text=text)
        m.header.frame_id = 'base_link'
        out.append(m)
    return MarkerArray(markers=out)


def test_strings_of_the_template_length_are_rewritten_field_for_field():
    """Dynamic strings inside a sequence of nested messages (UTF-8 lengths), between numbers; the bytes
    deserialise to the message filled the ordinary way, and are as long as rclpy's (the padding's content is
    not specified by CDR, so it is not compared)."""
    template = CdrTemplate(_array(['HA1 spool +1.0 deg', 'n/a \u00b0']),
                           ('markers[0].header.stamp.sec', 'markers[0].points[3].z', 'markers[1].pose.position.x',
                            'markers[1].text', 'markers[2].color.a', 'markers[2].text'))
    want = _array(['HA1 spool -7.5 deg', 'n/b \u00b0'])
    want.markers[0].header.stamp.sec = 12
    want.markers[0].points[3].z = -0.25
    want.markers[1].pose.position.x = 3.5
    want.markers[2].color.a = 0.5
    data = template(12, -0.25, 3.5, 'HA1 spool -7.5 deg', 0.5, 'n/b \u00b0')
    assert deserialize_message(data, MarkerArray) == want and len(data) <= len(serialize_message(want))


@pytest.mark.parametrize('text', ['HA1 spool +10.0 deg', 'HA1 spool 1 deg', 'HA1 spool +1.0 de\u00b0'])
def test_a_string_of_another_length_is_refused_not_truncated(text):
    template = CdrTemplate(_array(['HA1 spool +1.0 deg']), ('markers[1].text',))
    with pytest.raises(ValueError, match='is not 18 bytes long'):
        template(text)
