"""Files no one here wrote: every bad input to info, play, report, reindex and the reader API.

Each gives one line on stderr that names the file and the problem, and exit
status 2 (the reader API raises :class:`tvc_bags.errors.BagError`): an empty
``.mcap``, random bytes, a text file, a rosbag2 sqlite3 bag (with how to
convert it), every kind of broken ``metadata.yaml``, a serialization format
other than CDR.  A damaged (unfinalized) file is read with one warning, and
``info`` prints times exactly, from integer nanoseconds.
"""

from __future__ import annotations

import logging
import os
import shutil
import sqlite3
import sys
from pathlib import Path

import pytest
from std_msgs.msg import String

from tvc_bags import info, reindex, report
from tvc_bags.cdr import encode
from tvc_bags.errors import BagError
from tvc_bags.reader import BagReader
from tvc_bags.summary import seconds
from tvc_bags.writer import BagWriter
from tvc_testing.fixtures import ros_env

ROS2RUN = Path(__file__).resolve().parents[4] / 'tools' / 'ros2run'
T0 = 1_700_000_000_123_456_789           # ns: a float loses the last digits of this
SQLITE_HINT = 'sqlite3 bag; tvc_bags reads MCAP only: convert it with `ros2 bag convert'


def _good_bag(path: Path, n: int = 5) -> Path:
    with BagWriter(path) as bag:
        bag.add_topic('/chatter', 'std_msgs/msg/String')
        for k in range(n):
            bag.write('/chatter', encode('std_msgs/msg/String', String(data=f'm{k}')), T0 + k)
    return path


def _with_metadata(tmp_path: Path, name: str, text: str | bytes) -> Path:
    bag = _good_bag(tmp_path / name)
    meta = bag / 'metadata.yaml'
    meta.write_bytes(text if isinstance(text, bytes) else text.encode())
    return bag


def _edit_metadata(tmp_path: Path, name: str, old: str, new: str) -> Path:
    bag = _good_bag(tmp_path / name)
    meta = bag / 'metadata.yaml'
    text = meta.read_text()
    assert old in text
    meta.write_text(text.replace(old, new, 1))
    return bag


def _sqlite(path: Path) -> Path:
    db = sqlite3.connect(path)
    db.execute('CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT)')
    db.commit()
    db.close()
    return path


def _sqlite_bag(tmp_path: Path) -> Path:
    bag = tmp_path / 'sqlite_bag'
    bag.mkdir()
    _sqlite(bag / 'sqlite_bag_0.db3')
    (bag / 'metadata.yaml').write_text(
        'rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: sqlite3\n'
        '  relative_file_paths: [sqlite_bag_0.db3]\n  duration: {nanoseconds: 0}\n'
        '  starting_time: {nanoseconds_since_epoch: 0}\n  message_count: 0\n'
        '  topics_with_message_count: []\n')
    return bag


#: name -> (make the input in tmp_path, the problem its error line states)
BAD = {
    'missing': (lambda t: t / 'nowhere', 'no bag at'),
    'empty_mcap': (lambda t: (t / 'empty.mcap').write_bytes(b'') and None or t / 'empty.mcap',
                   'an empty file (0 bytes), not an MCAP file'),
    'random_mcap': (lambda t: (t / 'random.mcap').write_bytes(os.urandom(4096)) and None or t / 'random.mcap',
                    'not an MCAP file'),
    'etc_passwd': (lambda t: Path('/etc/passwd'), "not an MCAP file (it starts with b'root:"),
    'sqlite_file': (lambda t: _sqlite(t / 'bag_0.db3'), SQLITE_HINT),
    'sqlite_bag': (_sqlite_bag, SQLITE_HINT),
    'empty_dir': (lambda t: (t / 'nothing').mkdir() or t / 'nothing', 'no .mcap files and no metadata.yaml'),
    'dir_of_empty_mcap': (lambda t: (t / 'd').mkdir() or (t / 'd' / 'd_0.mcap').write_bytes(b'') and None or t / 'd',
                          'd_0.mcap: an empty file'),
    'yaml_syntax_error': (lambda t: _with_metadata(t, 'syntax', 'rosbag2_bagfile_information: [version: 9\n  x: :\n'),
                          'metadata.yaml: not valid YAML ('),
    'empty_metadata': (lambda t: _with_metadata(t, 'empty', ''), 'metadata.yaml: not rosbag2 metadata (expected '
                       "the mapping 'rosbag2_bagfile_information', found nothing)"),
    'plain_text_metadata': (lambda t: _with_metadata(t, 'text', 'just some words\n'),
                            'metadata.yaml: not rosbag2 metadata (expected the mapping '
                            "'rosbag2_bagfile_information', found a str)"),
    'list_metadata': (lambda t: _with_metadata(t, 'list', '- 1\n- 2\n'), 'found a list)'),
    'no_starting_time': (lambda t: _edit_metadata(t, 'nostart', '  starting_time:\n', '  begin:\n'),
                         "metadata.yaml: not rosbag2 metadata (no 'starting_time' entry)"),
    'binary_metadata': (lambda t: _with_metadata(t, 'binary', bytes(range(256)) * 2),
                        'metadata.yaml: not rosbag2 metadata (a binary file, not UTF-8 text)'),
    'wrong_serialization_format': (
        lambda t: _edit_metadata(t, 'format', 'serialization_format: cdr', 'serialization_format: wrong_format'),
        "topic /chatter is serialized as 'wrong_format'; only 'cdr'"),
}
#: what reindex legitimately repairs: it rebuilds metadata.yaml from the storage files
REPAIRED_BY_REINDEX = {'yaml_syntax_error', 'empty_metadata', 'plain_text_metadata', 'list_metadata',
                       'no_starting_time', 'binary_metadata', 'wrong_serialization_format'}


def _one_error_line(capsys, code: int, command: str, path: Path, problem: str) -> None:
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1 and err.startswith(f'{command}: error: '), err
    assert str(path) in err and problem in err, err
    assert 'Traceback' not in err


@pytest.mark.parametrize('case', sorted(BAD))
def test_the_reader_api_raises_one_exception_type_naming_the_file(tmp_path, case):
    make, problem = BAD[case]
    path = make(tmp_path)
    with pytest.raises(BagError) as exc:
        BagReader(path)
    assert str(path) in str(exc.value) and problem in str(exc.value)
    assert '\n' not in str(exc.value)


@pytest.mark.parametrize('case', sorted(BAD))
def test_info_report_and_reindex_give_one_line_and_status_2(tmp_path, capsys, case):
    make, problem = BAD[case]
    path = make(tmp_path)
    _one_error_line(capsys, info.main([str(path)]), 'info', path, problem)
    _one_error_line(capsys, report.main([str(path), '-o', str(tmp_path / 'report')]), 'report', path, problem)
    if case in REPAIRED_BY_REINDEX:
        assert reindex.main([str(path)]) == 0
        assert BagReader(path).message_count == 5       # the bag is whole again
    else:
        _one_error_line(capsys, reindex.main([str(path)]), 'reindex', path, problem)


@pytest.mark.parametrize('case', ['random_mcap', 'sqlite_bag', 'wrong_serialization_format'])
def test_play_gives_one_line_and_status_2(ros_domain, tmp_path, case, processes):
    make, problem = BAD[case]
    path = make(tmp_path)
    cmd = [str(ROS2RUN), 'tvc_bags', 'play', str(path)] if ROS2RUN.exists() else \
        [sys.executable, '-m', 'tvc_bags.player_node', str(path)]
    r = processes.run(cmd, env=ros_env(ros_domain), capture_output=True, text=True, timeout=60)
    err = r.stderr.strip()
    assert r.returncode == 2 and err.splitlines() == [err] and err.startswith('play: error: '), err
    assert str(path) in err and problem in err, err


def test_a_damaged_file_is_read_with_one_warning(tmp_path, caplog, capsys):
    bag = _good_bag(tmp_path / 'torn', n=2000)
    (bag / 'metadata.yaml').unlink()
    (mcap,) = bag.glob('*.mcap')
    data = mcap.read_bytes()
    mcap.write_bytes(data[:int(len(data) * 0.9)])     # the footer and summary gone
    with caplog.at_level(logging.WARNING, logger='tvc_bags.reader'):
        assert info.main([str(bag)]) == 0
    warnings = [r for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1 and str(mcap) in warnings[0].getMessage(), [r.getMessage() for r in warnings]
    assert 'not finalized' in capsys.readouterr().out


def test_times_are_printed_exactly(tmp_path, capsys):
    assert seconds(T0) == '1700000000.123456789'
    assert seconds(4) == '0.000000004' and seconds(-1_500_000_000) == '-1.500000000'
    bag = _good_bag(tmp_path / 'exact')
    assert info.main([str(bag)]) == 0
    out = capsys.readouterr().out
    assert 'Start:          1700000000.123456789 s' in out
    assert 'End:            1700000000.123456793 s' in out
    assert 'Duration:       0.000000004 s' in out


def test_a_copied_bag_is_still_read(tmp_path):
    # the checks do not refuse what is fine: a bag directory copied under another name
    bag = _good_bag(tmp_path / 'orig')
    copy = tmp_path / 'copy'
    shutil.copytree(bag, copy)
    assert [m.log_time for m in BagReader(copy).messages()] == [T0 + k for k in range(5)]
