"""A recorder process stopped by SIGTERM finalizes its bag; one killed by SIGKILL
leaves a bag whose finished chunks can still be read and repaired.

What the readers do with a SIGKILLed bag (no summary, no metadata.yaml; the tail
of the file is the last chunk the recorder finished, or a partly written one):

* ``tvc_bags.reader.BagReader`` reads every message of the complete chunks;
* mcap's non-seeking reader yields the same messages, then raises at the torn
  tail (EndOfFile) -- a caller must catch it; the seeking reader finds no footer;
* rosbags cannot open the directory (it needs metadata.yaml);
* after ``ros2 run tvc_bags reindex BAG`` (:func:`tvc_bags.reindex.reindex`) the
  bag is finalized and every reader, rosbags included, reads those messages.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader, make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.qos import QoSProfile
from rosbags.highlevel import AnyReader, AnyReaderError
from std_msgs.msg import String
from tvc_testing.fixtures import ros_env, spin_for, spin_until

from tvc_bags.reader import BagReader
from tvc_bags.reindex import reindex

ROS2RUN = Path(__file__).resolve().parents[4] / 'tools' / 'ros2run'
N = 300


MODULES = {'record': 'tvc_bags.recorder_node', 'play': 'tvc_bags.player_node'}


def _command(exe: str, *args: str) -> list[str]:
    """``ros2 run tvc_bags EXE ARGS`` (tools/ros2run), or the module when run elsewhere."""
    if ROS2RUN.exists():
        return [str(ROS2RUN), 'tvc_bags', exe, *args]
    return [sys.executable, '-m', MODULES[exe], *args]


def _start_recorder(processes, out: Path, domain: int) -> subprocess.Popen:
    cmd = _command('record', '--regex', '^/kill/', '-o', str(out), '--chunk-size', '2048',
                   '--polling-interval', '0.05')
    return processes.popen(cmd, env=ros_env(domain), stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, text=True)


def _publish(node_factory, executor, proc) -> None:
    pub = node_factory('kill_source').create_publisher(String, '/kill/chatter',
                                                       QoSProfile(depth=N))
    ok = spin_until(executor, lambda: pub.get_subscription_count() > 0 or proc.poll() is not None,
                    timeout=15.0)
    assert ok and proc.poll() is None, 'recorder did not subscribe'
    for i in range(N):
        pub.publish(String(data=f'm{i:04d}'))
        if i % 50 == 49:
            spin_for(executor, 0.05)
    spin_for(executor, 1.0)  # let the recorder take them all


def _payloads(messages) -> list[str]:
    """std_msgs/String data of CDR payloads: 4-byte header, uint32 length (with NUL), text."""
    out = []
    for m in messages:
        b = bytes(m.data)
        n = int.from_bytes(b[4:8], 'little')
        out.append(b[8:8 + n - 1].decode())
    return out


def test_sigterm_finalizes_the_bag(node_factory, executor, ros_domain, tmp_path, processes):
    out = tmp_path / 'term'
    proc = _start_recorder(processes, out, ros_domain)
    _publish(node_factory, executor, proc)
    proc.send_signal(signal.SIGTERM)
    stdout, _ = proc.communicate(timeout=15)
    assert proc.returncode == 0, stdout
    assert f'Messages:       {N}' in stdout and '/kill/chatter' in stdout
    bag = BagReader(out)
    assert bag.finalized and (out / 'metadata.yaml').exists()
    assert _payloads(bag.messages()) == [f'm{i:04d}' for i in range(N)]
    with AnyReader([out]) as r:
        assert [r.deserialize(raw, c.msgtype).data for c, _t, raw in r.messages()] == \
            [f'm{i:04d}' for i in range(N)]


def test_sigkill_leaves_readable_chunks(node_factory, executor, ros_domain, tmp_path, processes):
    out = tmp_path / 'kill'
    proc = _start_recorder(processes, out, ros_domain)
    _publish(node_factory, executor, proc)
    os.kill(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=15)
    assert proc.returncode == -signal.SIGKILL
    assert not (out / 'metadata.yaml').exists()
    (mcap_file,) = out.glob('*.mcap')

    bag = BagReader(out)
    assert not bag.finalized
    got = _payloads(bag.messages())
    # a prefix of what was sent, missing at most the open chunk (2 KiB ~ 60 messages; usually none:
    # the chunk also closes after chunk_interval, and the publisher spun 1 s before the kill)
    assert got == [f'm{i:04d}' for i in range(len(got))]
    assert N - 80 <= len(got) <= N

    with open(mcap_file, 'rb') as f:
        with pytest.raises((McapError, EOFError, ValueError)):
            make_reader(f).get_summary()
    with open(mcap_file, 'rb') as f:
        linear = []
        with pytest.raises((McapError, EOFError, ValueError)):
            for _s, _c, m in NonSeekingReader(f).iter_messages(log_time_order=False):
                linear.append(m)
    assert _payloads(linear) == got

    with pytest.raises((AnyReaderError, FileNotFoundError)):      # no metadata.yaml yet
        with AnyReader([out]):
            pass

    meta = reindex(out)
    assert meta.message_count == len(got)
    assert BagReader(out).finalized
    with AnyReader([out]) as r:
        assert [r.deserialize(raw, c.msgtype).data for c, _t, raw in r.messages()] == got
    with open(mcap_file, 'rb') as f:
        decoded = [o.data for *_, o in make_reader(f, decoder_factories=[DecoderFactory()])
                   .iter_decoded_messages()]
    assert decoded == got


def test_commands_reject_bad_options(ros_domain, tmp_path, processes):
    def run(*args):
        return processes.run(_command(*args), env=ros_env(ros_domain), capture_output=True,
                             text=True, timeout=30)
    r = run('record', '-e', '(', '-o', str(tmp_path / 'never'))
    assert r.returncode == 2 and 'bad topic regex' in r.stderr
    assert not (tmp_path / 'never').exists()
    r = run('play', str(tmp_path / 'missing'))
    assert r.returncode == 2 and 'no bag at' in r.stderr
    r = run('play', '/work/shared/data/rosbag2/talker', '-r', '-1')
    assert r.returncode == 2 and 'rate' in r.stderr
