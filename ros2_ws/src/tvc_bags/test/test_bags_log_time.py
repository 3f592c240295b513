"""The log time of a recorded (or forwarded) message: receive time, or the node clock under sim time."""

from types import SimpleNamespace

from tvc_bags.log_time import log_time_ns


def clock(sim: bool, now_ns: int):
    return SimpleNamespace(ros_time_is_active=sim, now=lambda: SimpleNamespace(nanoseconds=now_ns))


def test_receive_time_in_real_time_node_clock_under_sim_time_or_without_one():
    info = {'received_timestamp': 1_700_000_000_123, 'source_timestamp': 1_700_000_000_100}
    assert log_time_ns(clock(False, 5), info) == 1_700_000_000_123
    assert log_time_ns(clock(True, 5), info) == 5
    assert log_time_ns(clock(False, 7), {}) == 7
    assert log_time_ns(clock(False, 7), {'received_timestamp': 0}) == 7
