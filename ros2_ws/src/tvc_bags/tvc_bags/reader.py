"""Read rosbag2 MCAP bags: a lone ``.mcap`` file or a bag directory (one or more files).

A directory's ``metadata.yaml`` gives the file list and the topics (with their
QoS); without it (a recorder killed before it closed the bag) every ``*.mcap``
in the directory is read, in split order.  Finalized files are read through
their indexes; a file without a valid summary (not finalized) is scanned
linearly and read up to its last complete record, so a bag cut short by
SIGKILL yields every message of its finished chunks.  Messages from all files
come out merged in log-time order.  No rclpy.
"""

from __future__ import annotations

import heapq
import logging
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Iterator

import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from . import metadata as md
from .qos import parse_profiles

_log = logging.getLogger(__name__)
_SPLIT_INDEX = re.compile(r'_(\d+)\.mcap$')


@dataclass(frozen=True)
class BagMessage:
    """One recorded message.

    Attributes
    ----------
    topic : str
    type : str
        ``pkg/msg/Type``.
    data : bytes
        Serialized (CDR) message.
    log_time : int
        Receive time, ns.
    publish_time : int
        Send time, ns.
    """

    topic: str
    type: str
    data: bytes
    log_time: int
    publish_time: int


@dataclass
class McapFileContent:
    """What one MCAP file holds (schemas and channels keyed by id)."""

    path: Path
    schemas: dict[int, Schema]
    channels: dict[int, Channel]
    metadata: list[Metadata]
    finalized: bool
    message_counts: dict[int, int]


def _natural_key(path: Path) -> tuple:
    m = _SPLIT_INDEX.search(path.name)
    return (int(m.group(1)) if m else -1, path.name)


def _tolerant_records(path: Path) -> Iterator:
    """Every complete record of an MCAP file, stopping quietly at a truncated tail."""
    with path.open('rb') as f:
        try:
            for record in StreamReader(f, skip_magic=False).records:
                yield record
        except (McapError, EOFError, ValueError, OSError, IndexError, KeyError) as exc:
            _log.warning('%s: stopped at a damaged or truncated record (%s: %s); '
                         'the file was not finalized', path, type(exc).__name__, exc)
        except Exception as exc:  # noqa: BLE001 - any decode failure of a torn tail
            _log.warning('%s: stopped reading (%s: %s)', path, type(exc).__name__, exc)


def scan_file(path: str | Path) -> McapFileContent:
    """Schemas, channels and metadata of one file; from its summary when finalized."""
    path = Path(path)
    with path.open('rb') as f:
        reader = make_reader(f)
        try:
            summary = reader.get_summary()
        except Exception:  # noqa: BLE001 - no footer/summary: not finalized
            summary = None
        if summary is not None and summary.statistics is not None:
            metas = list(reader.iter_metadata())
            return McapFileContent(path, dict(summary.schemas), dict(summary.channels), metas,
                                   True, dict(summary.statistics.channel_message_counts))
    schemas, channels, metas, counts = {}, {}, [], {}
    for rec in _tolerant_records(path):
        if isinstance(rec, Schema):
            schemas[rec.id] = rec
        elif isinstance(rec, Channel):
            channels[rec.id] = rec
        elif isinstance(rec, Metadata):
            metas.append(rec)
        elif isinstance(rec, Message):
            counts[rec.channel_id] = counts.get(rec.channel_id, 0) + 1
    return McapFileContent(path, schemas, channels, metas, False, counts)


def _file_messages(content: McapFileContent, topics: set[str] | None,
                   start: int | None, end: int | None) -> Iterator[BagMessage]:
    """Messages of one file in log-time order (ties in file order)."""
    def keep(channel: Channel, msg: Message) -> bool:
        return ((topics is None or channel.topic in topics)
                and (start is None or msg.log_time >= start)
                and (end is None or msg.log_time < end))

    def type_of(channel: Channel, schemas) -> str:
        s = schemas.get(channel.schema_id)
        return s.name if s is not None else ''

    if content.finalized:
        with content.path.open('rb') as f:
            reader = make_reader(f)
            for schema, channel, msg in reader.iter_messages(
                    topics=list(topics) if topics is not None else None, log_time_order=True):
                if keep(channel, msg):
                    yield BagMessage(channel.topic, schema.name if schema else '', msg.data,
                                     msg.log_time, msg.publish_time)
        return
    schemas, channels, out = {}, {}, []
    for rec in _tolerant_records(content.path):
        if isinstance(rec, Schema):
            schemas[rec.id] = rec
        elif isinstance(rec, Channel):
            channels[rec.id] = rec
        elif isinstance(rec, Message):
            ch = channels.get(rec.channel_id)
            if ch is not None and keep(ch, rec):
                out.append(BagMessage(ch.topic, type_of(ch, schemas), rec.data, rec.log_time,
                                      rec.publish_time))
    out.sort(key=lambda m: m.log_time)
    yield from out


class BagReader:
    """A rosbag2 bag: an ``.mcap`` file, or a directory with or without ``metadata.yaml``.

    Parameters
    ----------
    path : str or Path
        The bag.

    Attributes
    ----------
    files : list of Path
        Storage files in split order.
    metadata : BagMetadata or None
        The parsed ``metadata.yaml`` when the bag has one.
    finalized : bool
        Whether every file has its summary (closed cleanly).
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.metadata: md.BagMetadata | None = None
        if self.path.is_dir():
            meta_file = self.path / md.METADATA_FILE
            if meta_file.exists():
                self.metadata = md.load(meta_file)
                self.files = [self.path / p for p in self.metadata.relative_file_paths]
                missing = [str(p) for p in self.files if not p.exists()]
                if missing:
                    raise FileNotFoundError(f'bag {self.path}: missing storage files {missing}')
            else:
                self.files = sorted(self.path.glob('*.mcap'), key=_natural_key)
            if not self.files:
                raise FileNotFoundError(f'bag {self.path}: no .mcap files')
        elif self.path.is_file():
            self.files = [self.path]
        else:
            raise FileNotFoundError(f'no bag at {self.path}')
        self._contents = [scan_file(p) for p in self.files]
        self.finalized = all(c.finalized for c in self._contents)
        self._topics = self._collect_topics()

    def _collect_topics(self) -> dict[str, md.TopicInfo]:
        topics: dict[str, md.TopicInfo] = {}
        for c in self._contents:
            for cid, ch in c.channels.items():
                schema = c.schemas.get(ch.schema_id)
                info = topics.get(ch.topic)
                if info is None:
                    try:
                        qos = parse_profiles(ch.metadata.get('offered_qos_profiles', ''))
                    except (ValueError, KeyError, TypeError, yaml.YAMLError):
                        qos = []
                    info = topics[ch.topic] = md.TopicInfo(
                        ch.topic, schema.name if schema else '', ch.message_encoding, qos,
                        ch.metadata.get('topic_type_hash', ''), 0)
                info.message_count += c.message_counts.get(cid, 0)
        if self.metadata is not None:
            # metadata.yaml is authoritative for QoS (it has them for version-4 bags whose
            # channels do not) and lists topics that got no messages.
            for t in self.metadata.topics:
                info = topics.setdefault(t.name, md.TopicInfo(t.name, t.type, t.serialization_format))
                if t.offered_qos_profiles:
                    info.offered_qos_profiles = t.offered_qos_profiles
                if not info.type:
                    info.type = t.type
        return topics

    @property
    def topics(self) -> dict[str, md.TopicInfo]:
        """Topics by name, with types, QoS and message counts."""
        return self._topics

    def definitions(self) -> dict[str, tuple[str, str]]:
        """``{type: (schema encoding, schema text)}`` of every stored schema."""
        out = {}
        for c in self._contents:
            for s in c.schemas.values():
                out.setdefault(s.name, (s.encoding, s.data.decode()))
        return out

    def file_metadata(self) -> list[dict]:
        """The last ``rosbag2`` ``serialized_metadata`` of each file, parsed (``{}`` if absent)."""
        out = []
        for c in self._contents:
            recs = [m for m in c.metadata if m.name == 'rosbag2'
                    and 'serialized_metadata' in m.metadata]
            out.append(yaml.safe_load(recs[-1].metadata['serialized_metadata']) if recs else {})
        return out

    @property
    def message_count(self) -> int:
        return sum(t.message_count for t in self._topics.values())

    def messages(self, topics: Iterable[str] | None = None, start_time: int | None = None,
                 end_time: int | None = None) -> Iterator[BagMessage]:
        """Messages in log-time order.

        Parameters
        ----------
        topics : iterable of str, optional
            Only these topics.
        start_time, end_time : int, optional
            Half-open log-time window [start, end), ns.
        """
        sel = set(topics) if topics is not None else None
        streams = [_file_messages(c, sel, start_time, end_time) for c in self._contents]
        # Split files are consecutive in time, but merge anyway: a message's log time
        # can precede the split (e.g. sim time restarting).
        yield from heapq.merge(*streams, key=lambda m: m.log_time)

    def time_range(self) -> tuple[int, int]:
        """(first, last) log time, ns; from the indexes when finalized, else a scan."""
        first, last = None, None
        for m in self.messages():
            first = m.log_time if first is None else first
            last = m.log_time
        if first is None:
            raise ValueError(f'bag {self.path} holds no messages')
        return first, last
