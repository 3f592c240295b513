"""rig_markers node: ground truth or attitude plus actuator state in, one MarkerArray per set out."""

import math
import re
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Quaternion
from rclpy.qos import qos_profile_sensor_data
from rclpy.serialization import deserialize_message, serialize_message
from visualization_msgs.msg import Marker, MarkerArray

from tvc_interfaces.msg import ActuatorState, Attitude, AttitudeSetpoint, GroundTruth
from tvc_model.kinematics import PlatformKinematics
from tvc_model.params import load_platform
from tvc_model.rotations import quaternion_from_matrix
from tvc_testing.fixtures import spin_until
from tvc_viz.marker_array import TEMPLATES_MAX, RigMarkerArray, to_marker
from tvc_viz.markers_node import RELIABLE, RigMarkersNode
from tvc_viz.rig_model import RigModel, RigState, axis_of
from tvc_viz.specs import MARKERS_TOPIC

PLATFORM = load_platform()


def stamp(msg, k):
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * 20_000_000, 10**9)
    return msg


def endpoints(m: Marker):
    c = np.array([m.pose.position.x, m.pose.position.y, m.pose.position.z])
    o = m.pose.orientation
    half = axis_of(np.array([o.x, o.y, o.z, o.w])) * m.scale.z / 2
    return c - half, c + half


def actuator(arr: MarkerArray, i: int) -> Marker:
    return next(m for m in arr.markers if m.ns == 'actuators' and m.id == i)


def rig(node_factory, **params):
    from rclpy.parameter import Parameter
    node = node_factory(RigMarkersNode, parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
    probe = node_factory('probe')
    got = []
    probe.create_subscription(MarkerArray, MARKERS_TOPIC, got.append, RELIABLE)
    return node, probe, got


def test_ground_truth_in_lockstep_waits_for_the_setpoint_of_its_stamp(node_factory, executor):
    node, probe, got = rig(node_factory, joint='homokinetic', await_setpoint=True, draw_delay=0.0)  # as in lock-step
    # the setpoints are read through the node's tap: they wake no executor, the ground truth does
    assert [sub.topic_name for sub in node.subscriptions] == ['/sim/ground_truth']
    pub_gt = probe.create_publisher(GroundTruth, 'sim/ground_truth', RELIABLE)
    pub_sp = probe.create_publisher(AttitudeSetpoint, 'attitude/setpoint', 10)
    diags = []
    probe.create_subscription(DiagnosticArray, '/diagnostics', diags.append, 10)
    assert spin_until(executor, lambda: pub_gt.get_subscription_count() and pub_sp.get_subscription_count()
                      and probe.count_publishers('/diagnostics') > 0)
    q = np.array([0.12, -0.05])
    g = stamp(GroundTruth(), 3)
    g.rotation_vector.x, g.rotation_vector.y = q
    g.actuator_force = [300.0, -100.0]
    g.spool_angle = [0.1, -0.05]
    pub_gt.publish(g)
    assert not spin_until(executor, lambda: got, timeout=0.3)        # no setpoint stamped 3 yet
    pub_sp.publish(stamp(AttitudeSetpoint(theta=0.1, phi=1.0), 3))
    assert spin_until(executor, lambda: got)
    arr = got[0]
    assert all(m.header.frame_id == 'base_link' and m.header.stamp == g.header.stamp for m in arr.markers)
    c3 = PlatformKinematics(PLATFORM, 'homokinetic').actuators(q).c3_f
    for i in range(2):
        a, b = endpoints(actuator(arr, i))
        np.testing.assert_allclose(a, PLATFORM.geometry.r_c2_f[i], atol=1e-9)
        np.testing.assert_allclose(b, c3[i], atol=1e-9)
    assert actuator(arr, 0).color.r > actuator(arr, 0).color.b       # pushing: red
    assert actuator(arr, 1).color.b > actuator(arr, 1).color.r       # pulling: blue
    assert any(m.ns == 'setpoint' for m in arr.markers)
    # a re-offered set is answered with the same picture
    pub_gt.publish(g)
    assert spin_until(executor, lambda: len(got) == 2)
    assert got[1] == got[0]
    # a non-finite attitude is counted, not drawn
    bad = stamp(GroundTruth(), 4)
    bad.rotation_vector.x = math.nan
    pub_gt.publish(bad)
    assert spin_until(executor, lambda: node.counts['rejected_non_finite'] == 1)
    assert len(got) == 2
    # sets 4 and 5 never drawn: counted when set 6 is
    g6 = stamp(GroundTruth(), 6)
    pub_sp.publish(stamp(AttitudeSetpoint(), 6))
    pub_gt.publish(g6)
    assert spin_until(executor, lambda: len(got) == 3)
    assert node.counts['skipped_sets'] == 2
    # every array is the rig at its own set (markers updated in place are never left stale)
    c3 = PlatformKinematics(PLATFORM, 'homokinetic').actuators(np.zeros(2)).c3_f
    for i in range(2):
        np.testing.assert_allclose(endpoints(actuator(got[2], i))[1], c3[i], atol=1e-9)
    assert [(m.ns, m.id) for m in got[2].markers] == [(m.ns, m.id) for m in got[0].markers]
    # diagnostics warn for the period that had them, then recover
    n = len(diags)
    for _ in range(2):
        node._publish_diagnostics()
    assert spin_until(executor, lambda: len(diags) >= n + 2)
    assert diags[-1].status[0].level == DiagnosticStatus.OK
    # the 1 s timer may have reported part of it already: the warnings add up to what happened
    warned = [re.findall(r'\d+', d.status[0].message) for d in diags if d.status[0].level == DiagnosticStatus.WARN]
    assert warned and [sum(int(w[k]) for w in warned) for k in (0, 2)] == [1, 2]


def test_real_time_draws_the_sets_come_draw_delay_after_the_first_in_their_order(node_factory, executor):
    node, probe, got = rig(node_factory, joint='homokinetic', draw_delay=0.5)
    arrived = []
    probe.create_subscription(MarkerArray, MARKERS_TOPIC, lambda m: arrived.append(time.monotonic()), RELIABLE)
    pub_gt = probe.create_publisher(GroundTruth, 'sim/ground_truth', RELIABLE)
    assert spin_until(executor, lambda: pub_gt.get_subscription_count())
    sent = time.monotonic()
    for k in (1, 2):
        pub_gt.publish(stamp(GroundTruth(), k))
    assert spin_until(executor, lambda: len(got) == 2, timeout=10.0)
    # the timer starts when the first set reaches the node, after it was sent: never earlier than the delay
    assert min(arrived) - sent >= 0.5
    assert [a.markers[0].header.stamp for a in got] == [stamp(GroundTruth(), k).header.stamp for k in (1, 2)]
    assert node.counts['published'] == 2 and node.counts['skipped_sets'] == 0
    # bytes that are no GroundTruth (any writer may publish them) are counted and dropped; set 3 is drawn
    pub_gt.publish(b'\x00\x01\x00\x00' + b'\xff' * 20)
    pub_gt.publish(serialize_message(stamp(GroundTruth(), 3)))
    assert spin_until(executor, lambda: len(got) == 3, timeout=10.0)
    assert node.malformed == 1
    assert got[2].markers[0].header.stamp == stamp(GroundTruth(), 3).header.stamp


def test_attitude_source_pairs_the_actuator_state_of_the_same_stamp(node_factory, executor):
    node, probe, got = rig(node_factory, joint='gimbaled', source='attitude')
    pub_att = probe.create_publisher(Attitude, 'attitude', 10)
    pub_act = probe.create_publisher(ActuatorState, 'actuators/state', qos_profile_sensor_data)
    assert spin_until(executor, lambda: pub_att.get_subscription_count() and pub_act.get_subscription_count())
    q = np.array([-0.1, 0.2])         # (alpha, beta)
    att = stamp(Attitude(), 7)
    x, y, z, w = quaternion_from_matrix(node.model.joint.rotation(q))
    att.orientation = Quaternion(x=x, y=y, z=z, w=w)
    pub_att.publish(att)
    assert not spin_until(executor, lambda: got, timeout=0.3)
    act = stamp(ActuatorState(), 7)
    act.force = [-500.0, 0.0]
    act.spool_angle = [math.nan, math.nan]
    pub_act.publish(act)
    assert spin_until(executor, lambda: got)
    c3 = PlatformKinematics(PLATFORM, 'gimbaled').actuators(q).c3_f
    for i in range(2):
        np.testing.assert_allclose(endpoints(actuator(got[0], i))[1], c3[i], atol=1e-9)
    texts = [m.text for m in got[0].markers if m.type == Marker.TEXT_VIEW_FACING]
    assert any('n/a' in t for t in texts)          # no spool encoder on the rig
    assert not any(m.ns == 'setpoint' for m in got[0].markers)


def test_array_updated_in_place_and_its_bytes_equal_the_array_built_afresh():
    """Along a run whose setpoint comes and goes and whose spool texts change length, the updated array
    and the bytes written into its templates both equal every primitive converted anew."""
    model = RigModel(PLATFORM, 'gimbaled', 'load1', 'pressure')
    markers = RigMarkerArray(model.static_primitives(), 'base_link')
    written = RigMarkerArray(model.static_primitives(), 'base_link')
    rng = np.random.default_rng(3)
    for k in range(40):
        n2 = lambda scale: rng.uniform(-scale, scale, 2)        # noqa: E731
        spool = n2(0.3) if k % 4 else np.full(2, math.nan)
        state = RigState(n2(0.2), n2(900.0), n2(1.5e6), n2(1.5e6), spool,
                         None if k % 3 == 2 else tuple(rng.uniform(0.0, 0.2, 2)))
        st = stamp(GroundTruth(), k).header
        header = st.__class__(frame_id='base_link', stamp=st.stamp)
        fresh = MarkerArray(markers=[to_marker(p, header) for p in model.primitives(state)])
        assert markers.update(model.moving_primitives(state), st.stamp) == fresh
        # against what rclpy sends for the fresh array (float32 colours rounded)
        sent = deserialize_message(serialize_message(fresh), MarkerArray)
        assert deserialize_message(written.serialized(model.moving_primitives(state), st.stamp), MarkerArray) == sent
    assert 3 <= len(written._templates) <= TEMPLATES_MAX      # texts of 3 lengths or more, setpoint on and off
