"""The written files follow rosbag2's MCAP conventions; definitions match rosbag2's.

References: bags written by the real rosbag2 (../shared/data/rosbag2, from the
ros2/rosbag2 test resources), the MCAP records as the ``mcap`` library parses
them, and two independent decoders (mcap-ros2-support, rosbags).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from rosbags.highlevel import AnyReader
from sensor_msgs.msg import Imu
from std_msgs.msg import String
from tvc_interfaces.msg import ValveCommand

from tvc_bags import metadata as md
from tvc_bags.cdr import encode
from tvc_bags.msgdefs import DELIMITER, message_definition, split_definition, type_hash
from tvc_bags.qos import parse_profiles, playback_profile, profile_from_qos
from tvc_bags.reader import BagReader
from tvc_bags.writer import BagWriter

SHARED = Path(os.environ.get('TVC_ROSBAG2_DATA', Path(__file__).resolve().parents[5]
                             / 'shared' / 'data' / 'rosbag2'))
if not SHARED.is_dir():
    SHARED = Path('/work/shared/data/rosbag2')


def _schemas(path: Path) -> dict[str, str]:
    with open(path, 'rb') as f:
        return {s.name: s.data.decode() for s in make_reader(f).get_summary().schemas.values()}


def test_definition_layout_matches_rosbag2():
    # std_msgs/String has no dependencies: the text equals rosbag2's schema byte for byte.
    ours = message_definition('std_msgs/msg/String')
    assert ours.encoding == 'ros2msg'
    assert ours.text == _schemas(SHARED / 'talker' / 'talker.mcap')['std_msgs/msg/String']
    # rcl_interfaces/Log and ParameterEvent (nested, repeated dependencies): the same
    # dependency list in the same order with the same delimiters as a Jazzy-era rosbag2 bag.
    theirs = _schemas(SHARED / 'only_topics.mcap')
    for name in ('rcl_interfaces/msg/Log', 'rcl_interfaces/msg/ParameterEvent'):
        mine = message_definition(name).text
        assert list(split_definition(mine)) == list(split_definition(theirs[name]))
        assert mine.count(DELIMITER) == theirs[name].count(DELIMITER)


def test_definition_of_project_type_has_every_dependency_once():
    d = message_definition('tvc_interfaces/msg/GroundTruth')
    parts = split_definition(d.text)
    assert set(parts) == {'', 'std_msgs/Header', 'builtin_interfaces/Time', 'tvc_interfaces/Attitude',
                          'geometry_msgs/Quaternion', 'geometry_msgs/Vector3', 'geometry_msgs/Point',
                          'tvc_interfaces/Auth'}
    assert 'float64 base_moment_z' in parts['']
    assert type_hash('tvc_interfaces/msg/GroundTruth').startswith('RIHS01_')


def test_idl_only_type_falls_back_to_ros2idl(tmp_path, monkeypatch):
    share = tmp_path / 'share'
    (share / 'ament_index' / 'resource_index' / 'packages').mkdir(parents=True)
    (share / 'ament_index' / 'resource_index' / 'packages' / 'idl_only_msgs').touch()
    (share / 'idl_only_msgs' / 'msg').mkdir(parents=True)
    (share / 'idl_only_msgs' / 'msg' / 'Thing.idl').write_text(
        '#include "builtin_interfaces/msg/Time.idl"\nmodule idl_only_msgs { module msg {\n'
        'struct Thing { builtin_interfaces::msg::Time stamp; }; }; };\n')
    monkeypatch.setenv('AMENT_PREFIX_PATH', f'{tmp_path}:{os.environ["AMENT_PREFIX_PATH"]}')
    d = message_definition('idl_only_msgs/msg/Thing')
    assert d.encoding == 'ros2idl'
    assert d.text.startswith(DELIMITER + 'IDL: idl_only_msgs/msg/Thing\n')
    assert '\n' + DELIMITER + 'IDL: builtin_interfaces/msg/Time\n' in d.text


def test_qos_profiles_both_versions():
    v4 = md.load(SHARED / 'talker').topics[0].offered_qos_profiles  # integers (version 4)
    assert v4[0]['reliability'] == 1 and v4[0]['durability'] == 2 and v4[0]['history'] == 3
    p = profile_from_qos(qos_profile_sensor_data)
    text = md.dumps(md.BagMetadata(topics=[md.TopicInfo('/imu', 'sensor_msgs/msg/Imu',
                                                         offered_qos_profiles=[p])]))
    entry = yaml.safe_load(text)['rosbag2_bagfile_information']['topics_with_message_count'][0]
    q = entry['topic_metadata']['offered_qos_profiles'][0]
    assert (q['history'], q['reliability'], q['durability']) == ('keep_last', 'best_effort',
                                                                  'volatile')
    assert parse_profiles([q]) == [p]
    assert playback_profile([p]) == {'reliability': 2, 'durability': 2}
    # mixed offers fall back to the default reliable/volatile (rosbag2's rule)
    assert playback_profile([p, profile_from_qos(QoSProfile(depth=5))]) == \
        {'reliability': 1, 'durability': 2}


def _imu(k: int) -> Imu:
    m = Imu()
    m.header.stamp.sec = k
    m.header.frame_id = 'imu_lower_link'
    m.linear_acceleration.z = 9.81 + 0.001 * k
    m.orientation_covariance[0] = -1.0
    return m


@pytest.mark.parametrize('compression', ['zstd', 'lz4'])
def test_written_files_follow_rosbag2_mcap_conventions(tmp_path, compression):
    out = tmp_path / 'run'
    qos = [profile_from_qos(qos_profile_sensor_data)]
    with BagWriter(out, compression=compression, chunk_size=1500, max_bag_duration=1.0) as w:
        w.add_topic('/tvc/imu/lower/data_raw', 'sensor_msgs/msg/Imu', qos)
        w.add_topic('/tvc/valves/command', 'tvc_interfaces/msg/ValveCommand',
                    [profile_from_qos(QoSProfile(depth=10))])
        w.add_topic('/chatter', 'std_msgs/msg/String')
        for k in range(150):  # 50 Hz for 3 s -> splits at 1 s
            t = k * 20_000_000
            w.write('/tvc/imu/lower/data_raw', encode('sensor_msgs/msg/Imu', _imu(k)), t + 5000, t)
            cmd = ValveCommand()
            cmd.header.stamp.nanosec = t % 1_000_000_000
            cmd.step = k
            cmd.valves[0].durations = [0.001, 0.002]
            cmd.valves[0].accelerations = [1613.0, -1613.0]
            w.write('/tvc/valves/command', encode('tvc_interfaces/msg/ValveCommand', cmd), t + 5)
        w.write('/chatter', encode('std_msgs/msg/String', String(data='end')), 150 * 20_000_000)
    files = sorted(out.glob('*.mcap'))
    assert [f.name for f in files] == ['run_0.mcap', 'run_1.mcap', 'run_2.mcap']
    meta = yaml.safe_load((out / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['version'] == 9 and meta['storage_identifier'] == 'mcap'
    assert meta['message_count'] == 301
    assert meta['relative_file_paths'] == [f.name for f in files]
    assert sum(f['message_count'] for f in meta['files']) == 301
    assert meta['starting_time']['nanoseconds_since_epoch'] == 5
    assert meta['duration']['nanoseconds'] == 150 * 20_000_000 - 5
    for f, finfo in zip(files, meta['files']):
        assert finfo['duration']['nanoseconds'] < 1_000_000_000
        with open(f, 'rb') as fh:
            r = make_reader(fh)
            assert r.get_header().profile == 'ros2'
            s = r.get_summary()
            assert {x.name: x.encoding for x in s.schemas.values()} == {
                'sensor_msgs/msg/Imu': 'ros2msg', 'tvc_interfaces/msg/ValveCommand': 'ros2msg',
                'std_msgs/msg/String': 'ros2msg'}
            assert {c.topic for c in s.channels.values()} == {
                '/tvc/imu/lower/data_raw', '/tvc/valves/command', '/chatter'}
            for c in s.channels.values():
                assert c.message_encoding == 'cdr'
                assert set(c.metadata) == {'offered_qos_profiles', 'topic_type_hash'}
            assert s.statistics.message_count == finfo['message_count']
            assert len(s.chunk_indexes) > 1
            assert all(ci.compression == compression and ci.message_index_offsets
                       for ci in s.chunk_indexes)
            assert [m.name for m in r.iter_metadata()] == ['rosbag2', 'rosbag2']  # open, close
    # each file's last rosbag2 record holds the bag's metadata up to that file
    per_file = BagReader(out).file_metadata()
    assert [len(d['relative_file_paths']) for d in per_file] == [1, 2, 3]
    assert all(d['version'] == 9 and d['ros_distro'] == 'jazzy' for d in per_file)

    # decoded by mcap-ros2-support, field values
    dec = []
    for f in files:
        with open(f, 'rb') as fh:
            for _s, ch, msg, obj in make_reader(fh, decoder_factories=[DecoderFactory()]) \
                    .iter_decoded_messages(log_time_order=True):
                dec.append((ch.topic, msg.log_time, msg.publish_time, obj))
    imus = [x for x in dec if x[0] == '/tvc/imu/lower/data_raw']
    assert [(t, p) for _, t, p, _ in imus] == [(k * 20_000_000 + 5000, k * 20_000_000)
                                                for k in range(150)]
    assert [o.linear_acceleration.z for *_, o in imus] == [9.81 + 0.001 * k for k in range(150)]
    cmds = [o for t, *_, o in dec if t == '/tvc/valves/command']
    assert [c.step for c in cmds] == list(range(150))
    assert list(cmds[7].valves[0].accelerations) == [1613.0, -1613.0]

    # decoded by rosbags from the directory (metadata.yaml), field values and QoS
    with AnyReader([out]) as r:
        conns = {c.topic: c for c in r.connections}
        assert conns['/tvc/imu/lower/data_raw'].ext.offered_qos_profiles[0].reliability.name == \
            'BEST_EFFORT'
        rows = [(c.topic, t, r.deserialize(raw, c.msgtype)) for c, t, raw in r.messages()]
    assert len(rows) == 301
    imu_rows = [m for topic, _t, m in rows if topic == '/tvc/imu/lower/data_raw']
    assert [m.header.frame_id for m in imu_rows] == ['imu_lower_link'] * 150
    assert [m.orientation_covariance[0] for m in imu_rows] == [-1.0] * 150
    assert [m.data for topic, _t, m in rows if topic == '/chatter'] == ['end']


def test_split_by_size(tmp_path):
    out = tmp_path / 'sized'
    with BagWriter(out, compression='none', max_bag_size=8 * 1024) as w:
        w.add_topic('/chatter', 'std_msgs/msg/String')
        for k in range(400):
            w.write('/chatter', encode('std_msgs/msg/String', String(data=f'{k:0100d}')), k)
    files = sorted(out.glob('*.mcap'))
    assert len(files) >= 4
    # each file stays near the limit: under it plus one chunk's overshoot
    assert all(f.stat().st_size < 8 * 1024 * 1.6 for f in files)
    msgs = list(BagReader(out).messages())
    assert [m.log_time for m in msgs] == list(range(400))


def test_reader_reads_every_shared_rosbag2_bag():
    expect = {'talker': 20, 'cdr_test': 7, 'wbag': 6074, 'only_topics.mcap': 7}
    for name, count in expect.items():
        bag = BagReader(SHARED / name)
        msgs = list(bag.messages())
        assert len(msgs) == count == bag.message_count
        assert [m.log_time for m in msgs] == sorted(m.log_time for m in msgs)
    assert len(BagReader(SHARED / 'wbag').files) == 5
    # cdr_test types (test_msgs) are not installed: the stored schema still decodes them
    with open(SHARED / 'cdr_test' / 'cdr_test_0.mcap', 'rb') as f:
        objs = [o for _s, c, _m, o in make_reader(f, decoder_factories=[DecoderFactory()])
                .iter_decoded_messages() if c.topic == '/test_topic']
    assert [o.int32_value for o in objs][0] == 123
