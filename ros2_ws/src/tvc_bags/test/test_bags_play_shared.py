"""The player plays the bags the real rosbag2 wrote (../shared/data/rosbag2).

Reference: the messages in the files (read by tvc_bags.reader, cross-checked in
test_bags_format against the statistics rosbag2 wrote) must arrive at a plain
raw subscriber, byte for byte and in order per topic.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger
from tvc_testing.fixtures import spin_for, spin_until

from tvc_bags.msgtypes import message_class
from tvc_bags.player_node import BagPlayer
from tvc_bags.reader import BagReader

SHARED = Path(os.environ.get('TVC_ROSBAG2_DATA', '/work/shared/data/rosbag2'))
# the test's own nodes publish on these: play the bag's under other names
REMAP = ['/rosout:=/bag/rosout', '/parameter_events:=/bag/parameter_events']


def _sink(node_factory, reader: BagReader, remaps: dict[str, str]):
    node = node_factory('bag_sink')
    got: dict[str, list[bytes]] = {}
    for name, info in reader.topics.items():
        fq = name if name.startswith('/') else '/' + name
        try:
            cls = message_class(info.type)
        except LookupError:
            continue  # not installed: the player skips it too
        got[name] = []
        node.create_subscription(cls, remaps.get(fq, fq),
                                 lambda d, n=name: got[n].append(d), QoSProfile(depth=10000),
                                 raw=True)
    return got


def _play(node_factory, executor, bag: Path, **params):
    reader = BagReader(bag)
    remaps = dict(r.split(':=') for r in REMAP)
    got = _sink(node_factory, reader, remaps)
    player = node_factory(BagPlayer, parameter_overrides=[
        Parameter('bag', value=str(bag)), Parameter('remap', value=REMAP),
        Parameter('start_paused', value=True),
        *[Parameter(k, value=v) for k, v in params.items()]])
    assert spin_until(executor, lambda: all(p.get_subscription_count() > 0
                                            for p in player.publishers_by_topic.values()), 10.0)
    return reader, player, got


def _expected(reader: BagReader) -> dict[str, list[bytes]]:
    exp: dict[str, list[bytes]] = {t: [] for t in reader.topics}
    for m in reader.messages():
        exp[m.topic].append(m.data)
    return exp


def test_play_talker_with_clock_and_pause_services(node_factory, executor):
    reader, player, got = _play(node_factory, executor, SHARED / 'talker', rate=10.0,
                                clock_rate=100.0)
    client_node = node_factory('player_client')
    clocks: list[int] = []
    client_node.create_subscription(
        Clock, '/clock', lambda m: clocks.append(m.clock.sec * 10 ** 9 + m.clock.nanosec), 100)
    resume = client_node.create_client(Trigger, '/player/resume')
    pause = client_node.create_client(Trigger, '/player/pause')
    assert resume.wait_for_service(timeout_sec=5.0) and pause.wait_for_service(timeout_sec=5.0)
    spin_for(executor, 0.3)
    assert player.published == 0                       # start_paused holds
    assert clocks and set(clocks) == {player.play_start}    # bag time frozen at the start
    future = resume.call_async(Trigger.Request())
    assert spin_until(executor, future.done, 5.0) and future.result().message == 'playing'
    assert spin_until(executor, lambda: player.published >= 6, 10.0)
    future = pause.call_async(Trigger.Request())
    assert spin_until(executor, future.done, 5.0) and future.result().success
    frozen = player.published
    spin_for(executor, 0.3)
    assert player.published == frozen < 20              # paused: nothing more goes out
    player.resume()
    assert spin_until(executor, player.finished.is_set, 10.0)
    exp = _expected(reader)
    assert spin_until(executor, lambda: all(len(got[t]) == len(exp[t]) for t in exp), 5.0)
    assert got == exp
    assert len(got['/topic']) == 10 and len(got['/rosout']) == 10
    first, last = reader.time_range()
    assert all(first <= c <= last + 10 ** 9 for c in clocks)
    assert clocks == sorted(clocks)


def test_play_split_bag_and_lone_file(node_factory, executor):
    # wbag: five files, 6074 messages on eight topics, most sharing log times
    reader, player, got = _play(node_factory, executor, SHARED / 'wbag')
    player.resume()
    assert spin_until(executor, player.finished.is_set, 15.0)
    exp = _expected(reader)
    assert spin_until(executor, lambda: sum(map(len, got.values())) >= 6074, 10.0)
    assert {t: len(v) for t, v in got.items()} == {t: len(v) for t, v in exp.items()}
    assert got == exp


def test_play_lone_mcap_with_start_offset_and_topic_selection(node_factory, executor):
    bag = SHARED / 'only_topics.mcap'
    reader = BagReader(bag)
    times = [m.log_time for m in reader.messages()]
    offset = (times[3] - times[0]) * 1e-9           # skip the first three messages
    reader, player, got = _play(node_factory, executor, bag, start_offset=offset,
                                topics=['/parameter_events'])
    assert set(player.publishers_by_topic) == {'/parameter_events'}
    for _ in range(4):
        assert player.play_next()
    assert not player.play_next()                   # at the end
    assert spin_until(executor, lambda: len(got['/parameter_events']) == 4, 5.0)
    assert got['/parameter_events'] == _expected(reader)['/parameter_events'][3:]


def test_types_not_installed_are_skipped(node_factory):
    # cdr_test holds test_msgs types, which this installation does not have
    with pytest.raises(ValueError, match='nothing to play'):
        node_factory(BagPlayer, parameter_overrides=[
            Parameter('bag', value=str(SHARED / 'cdr_test'))])


def test_loop_plays_again(node_factory, executor):
    bag = SHARED / 'only_topics.mcap'
    reader, player, got = _play(node_factory, executor, bag, loop=True, rate=1000.0)
    player.resume()
    n = len(_expected(reader)['/parameter_events'])
    assert spin_until(executor, lambda: len(got['/parameter_events']) >= 3 * n, 10.0)
    player.stop()
    assert got['/parameter_events'][:3 * n] == _expected(reader)['/parameter_events'] * 3
