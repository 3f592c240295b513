"""Core pieces without ROS: playback time base, topic selection, command lines."""

from __future__ import annotations

import math

import pytest

from tvc_bags.cli import (parse_play_args, parse_record_args, parse_remaps, record_command,
                          split_remap_args)
from tvc_bags.playback import PlaybackClock
from tvc_bags.selection import TopicSelection, fully_qualified, is_hidden


class FakeWall:
    def __init__(self):
        self.t = 1_000

    def __call__(self) -> int:
        return self.t


def test_playback_clock_rate_pause_and_jump():
    wall = FakeWall()
    c = PlaybackClock(5_000_000_000, rate=2.0, now_ns=wall)
    wall.t += 1_000_000_000                     # 1 s wall at rate 2 -> 2 s of bag
    assert c.now() == 7_000_000_000
    assert c.wall_until(8_000_000_000) == pytest.approx(0.5)
    c.pause()
    wall.t += 3_000_000_000
    assert c.now() == 7_000_000_000 and c.wall_until(8_000_000_000) == math.inf
    c.resume()
    wall.t += 500_000_000
    assert c.now() == 8_000_000_000             # continuous across the pause
    c.set_rate(0.5)
    wall.t += 2_000_000_000
    assert c.now() == 9_000_000_000
    c.jump(1)
    assert c.now() == 1 and c.wall_until(0) == 0.0
    with pytest.raises(ValueError):
        PlaybackClock(0, rate=0.0)
    with pytest.raises(ValueError):
        c.set_rate(float('nan'))


def test_topic_selection_follows_rosbag2_rules():
    s = TopicSelection(regex='^/tvc/', exclude_regex='imu', topics=('/tvc/imu/lower/data_raw',))
    assert s.selects('/tvc/attitude')
    assert not s.selects('/tvc/imu/upper/data_raw')          # excluded
    assert s.selects('/tvc/imu/lower/data_raw')              # named explicitly wins
    assert not s.selects('/other')
    assert not s.selects('/tvc/_hidden')
    a = TopicSelection(all_topics=True)
    assert a.selects('/rosout') and not a.selects('/_action/x')
    assert TopicSelection(all_topics=True, include_hidden=True).selects('/_action/x')
    assert is_hidden('/a/_b') and not is_hidden('/a/b_')
    assert fully_qualified('attitude', '/tvc') == '/tvc/attitude'
    assert fully_qualified('attitude', '/') == '/attitude'
    with pytest.raises(ValueError):
        TopicSelection()
    with pytest.raises(ValueError, match='bad topic regex'):
        TopicSelection(regex='(')


def test_command_lines():
    p = parse_record_args(['-a', '-o', 'b', '-b', '10M', '-d', '30', '--compression', 'lz4'])
    assert p['all_topics'] and p['max_bag_size'] == 10 * 1024 ** 2
    assert p['max_bag_duration'] == 30.0 and p['compression'] == 'lz4' and p['topics'] == ['']
    p = parse_record_args(['attitude', 'valves/demand', '--use-sim-time'])
    assert p['topics'] == ['attitude', 'valves/demand'] and p['use_sim_time']
    assert p['output'].startswith('rosbag2_')
    with pytest.raises(SystemExit):
        parse_record_args(['-o', 'x'])
    q = parse_play_args(['bag', '-r', '2', '--clock', '--remap', 'a:=b', '--topics', '/x', '-l'])
    assert (q['rate'], q['clock_rate'], q['loop'], q['remap'], q['topics']) == \
        (2.0, 40.0, True, ['a:=b'], ['/x'])
    assert parse_play_args(['bag', '--clock', '100'])['clock_rate'] == 100.0
    argv, rules = split_remap_args(['play', 'bag', '-m', '/a:=/b', 'c:=d', '-r', '2',
                                    '--ros-args', '-r', 'x:=y'])
    assert argv == ['play', 'bag', '-r', '2', '--ros-args', '-r', 'x:=y']
    assert rules == ['/a:=/b', 'c:=d']
    assert parse_play_args(argv[1:4], rules)['remap'] == rules
    assert parse_remaps(['/a:=/b']) == {'/a': '/b'}
    with pytest.raises(ValueError):
        parse_remaps(['/a=/b'])
    cmd = record_command('out', ['attitude'], compression='lz4', max_bag_duration=5,
                         use_sim_time=True, namespace='tvc', executable=['tools/ros2run'])
    assert cmd == ['tools/ros2run', 'tvc_bags', 'record', '-o', 'out', 'attitude',
                   '--compression', 'lz4', '--max-bag-duration', '5.0', '--use-sim-time',
                   '--ros-args', '-r', '__ns:=tvc']
    assert parse_record_args(cmd[3:cmd.index('--ros-args')])['topics'] == ['attitude']


def test_info_command_prints_the_bag(capsys):
    from tvc_bags.info import main
    assert main(['/work/shared/data/rosbag2/wbag']) == 0
    out = capsys.readouterr().out
    assert 'Messages:       6074' in out
    assert 'wbag_0.mcap, wbag_1.mcap, wbag_2.mcap, wbag_3.mcap, wbag_4.mcap' in out
    assert '  AAA' in out and '804' in out
    assert main(['/nonexistent']) == 2
