"""A recorder killed with SIGKILL at any moment loses at most the last second; a player can wait for late subscribers.

* The writer closes a chunk after ``chunk_interval`` wall seconds as well as at
  ``chunk_size`` bytes, so a file read while still open (what SIGKILL leaves)
  holds every message older than the interval, even when the default 768 KiB
  chunk is far from full.
* Recorder processes on 12 topics at 20 Hz killed 0.5 s, 3 s and 12 s after
  they started (side by side): for every topic subscribed more than LOSS before
  the kill, the recovered messages run without a gap (by their indices) from the
  first recorded one, and hold every message sent more than LOSS before the
  kill; after ``reindex`` the bag reads the same in tvc_bags, rosbags and mcap.
  A recorder still missing an expected topic names it at ``--expect-timeout``.
* A player started with ``--wait-for-subscribers`` before its subscriber
  delivers every message of a short bag to that late subscriber.
"""

from __future__ import annotations

import math
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rclpy.serialization import deserialize_message
from rosbags.highlevel import AnyReader
from std_msgs.msg import String
from tvc_testing.fixtures import ros_env, spin_until

from tvc_bags.cdr import encode
from tvc_bags.qos import profile_from_qos
from tvc_bags.reader import BagReader
from tvc_bags.reindex import reindex
from tvc_bags.writer import DEFAULT_CHUNK_INTERVAL, DEFAULT_CHUNK_SIZE, BagWriter

ROS2RUN = Path(__file__).resolve().parents[4] / 'tools' / 'ros2run'
LOSS = 1.0                     # s: the most a killed recorder may lose
TOPICS = [f'/crash/t{k:02d}' for k in range(12)]
NEVER = '/crash/never'         # expected, never published
RATE = 20.0                    # Hz per topic
KILL_AFTER = (0.5, 3.0, 12.0)  # s after the recorder started
STARTED = re.compile(r'\[INFO\] \[(\d+)\.(\d+)\] \[recorder\]: recording to ')
SUBSCRIBED = re.compile(r'\[INFO\] \[(\d+)\.(\d+)\] \[recorder\]: subscribed to (\S+) ')


def _command(pkg_exe: str, *args: str) -> list[str]:
    if ROS2RUN.exists():
        return [str(ROS2RUN), 'tvc_bags', pkg_exe, *args]
    return [sys.executable, '-m', {'record': 'tvc_bags.recorder_node', 'play': 'tvc_bags.player_node'}[pkg_exe], *args]


def test_an_open_chunk_is_closed_by_time(tmp_path):
    writer = BagWriter(tmp_path / 'open', chunk_interval=0.2)       # default chunk size: never full here
    writer.add_topic('/a', 'std_msgs/msg/String')
    sent = []
    end = time.monotonic() + 1.0
    while time.monotonic() < end:
        t = time.time_ns()
        writer.write('/a', encode('std_msgs/msg/String', String(data=str(len(sent)))), t)
        sent.append(t)
        time.sleep(0.02)
    time.sleep(0.25)
    assert writer.flush_if_due()                     # what the recorder's timer does
    # read the file as SIGKILL would leave it: not finalized, no metadata.yaml
    got = [m.log_time for m in BagReader(writer.path / 'open_0.mcap').messages()]
    assert got == sent
    assert DEFAULT_CHUNK_SIZE > 100 * len(sent) and DEFAULT_CHUNK_INTERVAL <= LOSS / 2
    writer.close()


def _publisher(domain: int, stop: threading.Event, sent: dict) -> threading.Thread:
    """12 topics at RATE, each message's data its index, each send time kept (wall ns)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    def run():
        ctx = rclpy.Context()
        rclpy.init(context=ctx, domain_id=domain)
        node = rclpy.create_node('crash_source', context=ctx)
        pubs = {t: node.create_publisher(String, t, QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
                for t in TOPICS}
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)

        def tick():
            k = len(sent[TOPICS[0]])
            for t, pub in pubs.items():
                pub.publish(String(data=str(k)))
                sent[t].append(time.time_ns())
        node.create_timer(1.0 / RATE, tick)
        while not stop.is_set():
            ex.spin_once(timeout_sec=0.05)
        ex.shutdown()
        node.destroy_node()
        ctx.try_shutdown()
    th = threading.Thread(target=run, daemon=True)
    th.start()
    return th


def _recovered(bag: Path) -> dict[str, list[int]]:
    """Topic -> the indices (the data) of its messages in the bag, in log-time order."""
    reader = BagReader(bag)
    out = {t: [] for t in TOPICS}
    for m in reader.messages():
        out[m.topic].append(int(deserialize_message(m.data, String).data))
    return out


def _three_readers_agree(bag: Path) -> int:
    ours = [(m.topic, m.log_time) for m in BagReader(bag).messages()]
    with AnyReader([bag]) as r:
        theirs = sorted((c.topic, t) for c, t, raw in r.messages())
        for c, _t, raw in r.messages():
            r.deserialize(raw, c.msgtype)
    mcap = []
    for f in sorted(bag.glob('*.mcap')):
        with open(f, 'rb') as fh:
            mcap += [(ch.topic, m.log_time) for _s, ch, m, _d in
                     make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages()]
    assert sorted(ours) == theirs == sorted(mcap)
    return len(ours)


def test_a_killed_recorder_loses_at_most_the_last_second(ros_domain, tmp_path, processes):
    stop, sent = threading.Event(), {t: [] for t in TOPICS}
    source = _publisher(ros_domain, stop, sent)
    env = ros_env(ros_domain)
    procs, outputs, kills = {}, {}, {}
    try:
        spin = time.monotonic() + 30.0
        while not all(sent.values()) and time.monotonic() < spin:
            time.sleep(0.05)
        start, launched = time.monotonic(), time.time_ns()
        for after in KILL_AFTER:
            out = tmp_path / f'kill_{after:g}'
            procs[after] = processes.popen(
                _command('record', *TOPICS, '-o', str(out), '--expect', NEVER, '--expect-timeout', '2'),
                env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            outputs[after] = []
            threading.Thread(target=lambda p=procs[after], o=outputs[after]: o.extend(p.stdout), daemon=True).start()
        for after in sorted(KILL_AFTER):
            time.sleep(max(start + after - time.monotonic(), 0.0))
            procs[after].send_signal(signal.SIGKILL)
            kills[after] = time.time_ns()
            procs[after].wait(timeout=10)
    finally:
        stop.set()
        source.join(timeout=10)
    time.sleep(0.2)
    checked = 0
    for after in KILL_AFTER:
        bag, text = tmp_path / f'kill_{after:g}', ''.join(outputs[after])
        if not bag.exists():              # killed during its start-up, before it created the bag
            print(f'killed at {after} s: still starting (no bag yet)')
            continue
        reindex(bag)
        total = _three_readers_agree(bag)
        got = _recovered(bag)
        subscribed = {m.group(3): int(m.group(1)) * 10 ** 9 + int(m.group(2)) for m in SUBSCRIBED.finditer(text)}
        for topic in TOPICS:
            if topic not in subscribed or subscribed[topic] > kills[after] - LOSS * 1e9:
                continue                 # subscribed within the last second: it may all be lost
            index = got[topic]
            lead = (kills[after] - subscribed[topic]) * 1e-9
            assert index, f'{after} s: nothing of {topic} (subscribed {lead:.1f} s before the kill)\n{text}'
            # contiguous: nothing lost between the first recorded message and the last (each message's
            # data is its index: a loaded host may delay the source, which is no loss)
            assert index == list(range(index[0], index[-1] + 1)), f'{after} s: a gap in {topic}: {index}'
            # and every message sent more than LOSS before the kill is there
            due = [k for k, t in enumerate(sent[topic]) if k >= index[0] and t < kills[after] - LOSS * 1e9]
            lost = [k for k in due if k > index[-1]]
            assert not lost, (f'{after} s: lost {len(lost)} messages of {topic} sent more than {LOSS} s '
                              f'before the kill\n{text}')
            checked += 1
        if after == max(KILL_AFTER):
            assert f'not subscribed after 2 s (no publisher discovered): {NEVER}' in text, text
            assert total > 0
        print(f'killed at {after} s: {total} messages recovered, {len(subscribed)} topics subscribed')
    if checked < len(TOPICS):
        # not one topic subscribed a second before the 12 s kill: a regression, unless the host took
        # most of that time just to start the process (measured: start to the "recording to" line)
        text = ''.join(outputs[max(KILL_AFTER)])
        up = STARTED.search(text)
        startup = (int(up.group(1)) * 10 ** 9 + int(up.group(2)) - launched) * 1e-9 if up else math.inf
        if startup < max(KILL_AFTER) / 2:
            pytest.fail(f'the 12 s recorder started in {startup:.1f} s but subscribed only {checked} topics '
                        f'a second before its kill\n{text}')
        pytest.skip(f'the host took {startup:.1f} s to start a recorder (load {os.getloadavg()[0]:.1f} on '
                    f'{os.cpu_count()} cores): too little of the 12 s was left to check')


def _short_bag(path: Path, n: int = 75) -> Path:
    # 1.5 s at 50 Hz: one sensor-data topic (best effort) and one reliable
    best = [profile_from_qos(qos_profile_sensor_data)]
    reliable = [profile_from_qos(QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))]
    with BagWriter(path) as bag:
        bag.add_topic('/late/sensor', 'std_msgs/msg/String', best)
        bag.add_topic('/late/command', 'std_msgs/msg/String', reliable)
        for k in range(n):
            for topic in ('/late/sensor', '/late/command'):
                bag.write(topic, encode('std_msgs/msg/String', String(data=str(k))), 10 ** 9 + k * 20_000_000)
    return path


def test_a_player_waits_for_late_subscribers(ros_domain, tmp_path, node_factory, executor, processes):
    bag = _short_bag(tmp_path / 'short')
    player = processes.popen(_command('play', str(bag), '--wait-for-subscribers', '60'), env=ros_env(ros_domain),
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    time.sleep(2.0)                    # the player is up (or nearly) before anyone listens
    got = {'sensor': [], 'command': []}
    node = node_factory('late_listener')
    node.create_subscription(String, '/late/sensor', lambda m: got['sensor'].append(int(m.data)),
                             qos_profile_sensor_data)
    node.create_subscription(String, '/late/command', lambda m: got['command'].append(int(m.data)),
                             QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    done = spin_until(executor, lambda: player.poll() is not None, timeout=90.0)
    spin_until(executor, lambda: all(len(v) == 75 for v in got.values()), timeout=2.0)
    out = player.communicate(timeout=10)[0]
    assert done and player.returncode == 0, out
    assert got['command'] == list(range(75)), (got, out)
    # best effort: nothing lost to discovery (the first message arrives), and what a loaded host
    # drops in transport is a few (one seen at a load of 20 on the 2 cores)
    lost = 75 - len(got['sensor'])
    print(f'best-effort topic: {lost} of 75 lost in transport')
    assert got['sensor'][:1] == [0] and got['sensor'] == sorted(got['sensor']) and lost <= 7, (got, out)
    assert 'every played topic has a subscriber' in out, out


def test_a_player_without_subscribers_says_so_and_plays(ros_domain, tmp_path, processes):
    bag = _short_bag(tmp_path / 'short', n=5)
    r = processes.run(_command('play', str(bag), '--wait-for-subscribers', '0.5'), env=ros_env(ros_domain),
                      capture_output=True, text=True, timeout=60)
    out = r.stdout + r.stderr
    assert r.returncode == 0 and 'after 0.5 s 2 topics have no subscriber: /late/command, /late/sensor' in out, out
    assert 'played 10 messages' in out, out
