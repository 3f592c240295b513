"""tvc_interfaces import, round-trip through rclpy serialization and cross DDS in isolation."""

import math

import pytest
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import String

from tvc_interfaces.msg import (ActuatorState, Attitude, AttitudeSetpoint, GroundTruth, SpoolProfile,
                                ValveCommand, ValveDemand)
from tvc_testing.fixtures import next_domain_id, spin_until


def filled_messages():
    sp = AttitudeSetpoint(theta=0.1745, phi=1.2, theta_rate=0.0, phi_rate=math.pi, clipped=True)
    sp.header.stamp.sec, sp.header.stamp.nanosec, sp.header.frame_id = 3, 20_000_000, 'base_link'
    att = Attitude(theta=0.1, phi=-0.2, alpha=0.05, beta=0.07, spin_rate=-0.01,
                   source=Attitude.SOURCE_COMPLEMENTARY,
                   status=Attitude.STATUS_CALIBRATED | Attitude.STATUS_ACCEL_REJECTED)
    att.orientation.w = 1.0
    att.angular_velocity.x = 0.3
    dem = ValveDemand(output=[200.0, -13.5], spool_angle=[0.2513, -0.017], length_desired=[0.25, 0.22],
                      length_actual=[0.248, 0.23], length_error=[0.002, -0.01], saturated=[True, False],
                      status=ValveDemand.STATUS_STALE_FEEDBACK, reason='no attitude for 5 periods')
    prof = SpoolProfile(start_angle=0.01, start_velocity=-2.0, target_angle=0.1,
                        durations=[0.001, 0.0065, 0.004], accelerations=[1613.0, 0.0, -1613.0])
    cmd = ValveCommand(step=123456789012, valves=[prof, SpoolProfile()], null=False)
    act = ActuatorState(pressure_a=[7e5, 8e5], pressure_b=[3e5, 2e5], supply_pressure=15e5,
                        force=[120.0, -40.0], spool_angle=[float('nan'), float('nan')])
    gt = GroundTruth(attitude=att, actuator_length=[0.24, 0.25], at_end_stop=[False, True],
                     base_moment_z=-1.5, kinetic_energy=0.2, potential_energy=-30.0)
    return [sp, att, dem, cmd, act, gt]


@pytest.mark.parametrize('msg', filled_messages(), ids=lambda m: type(m).__name__)
def test_round_trip_through_cdr(msg):
    data = serialize_message(msg)
    back = deserialize_message(data, type(msg))
    if isinstance(msg, ActuatorState):
        assert all(math.isnan(x) for x in back.spool_angle)
        back.spool_angle = msg.spool_angle = [0.0, 0.0]
    assert back == msg


def test_every_message_has_a_header():
    for t in (AttitudeSetpoint, Attitude, ValveDemand, ValveCommand, ActuatorState, GroundTruth):
        assert 'header' in t.get_fields_and_field_types(), t.__name__


def test_domains_are_isolated(node_factory, executor, ros_domain):
    """A publisher on another domain is not heard by the test's context."""
    import rclpy
    from rclpy.context import Context
    other = Context()
    other_domain = next_domain_id()
    assert other_domain != ros_domain
    rclpy.init(context=other, domain_id=other_domain)
    try:
        foreign = rclpy.create_node('foreign', context=other)
        pub_foreign = foreign.create_publisher(String, 'chatter', 10)
        local = node_factory('local')
        pub_local = local.create_publisher(String, 'chatter', 10)
        got = []
        local.create_subscription(String, 'chatter', lambda m: got.append(m.data), 10)

        def publish_both():
            pub_foreign.publish(String(data='foreign'))
            pub_local.publish(String(data='local'))
            return 'local' in got

        assert spin_until(executor, publish_both, timeout=10.0)
        assert 'foreign' not in got
        foreign.destroy_node()
    finally:
        other.try_shutdown()
