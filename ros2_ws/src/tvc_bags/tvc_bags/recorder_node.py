"""Recorder node: ``ros2 run tvc_bags record [-a | TOPIC ... | --regex RE] -o BAG``.

Polls the graph every ``polling_interval`` for topics the selection takes and,
once a topic has a publisher, subscribes to it raw (the serialized CDR bytes,
the type taken from the graph) with the QoS rosbag2 requests
(``adapt_request_to_offers``: reliable / transient-local only when every
publisher offers it).  Each message is written with log_time = receive time
(the middleware's receive timestamp; the node clock when it runs on sim time,
as rosbag2 Jazzy does) and publish_time = the middleware's source timestamp.
SIGINT and SIGTERM finalize the bag (MCAP
summary, ``metadata.yaml``) and print what was recorded, after taking the
messages already delivered (up to STOP_DRAIN s).

Killed (SIGKILL, a power cut of the process), it loses at most the open chunk:
chunks close at ``chunk_size`` bytes or after ``chunk_interval`` wall seconds
(a steady-clock timer closes a chunk that no message closes), so the bag holds
every message but the last ``chunk_interval`` s; ``reindex`` finalizes it.

The *expected* topics (the explicit ``topics`` and ``expected_topics``) are
watched: once all are subscribed the recorder says so, and if some are still
missing ``expected_timeout`` wall seconds after the start it names them (a
warning; it keeps discovering, and subscribes them when they appear).
"""

from __future__ import annotations

import sys
import threading
import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.utilities import remove_ros_args
from tvc_runtime.parameters import declare_spec
from tvc_runtime.runner import run

from .bag_params import RECORDER_SPEC
from .cli import parse_record_args
from .log_time import log_time_ns
from .msgtypes import message_class
from .qos import profile_from_qos
from .selection import TopicSelection, fully_qualified
from .summary import format_summary
from .writer import BagWriter

# History depth of the recorder's subscriptions: history does not affect QoS
# matching, and a deep queue keeps bursts (a lock-step sim runs faster than real
# time) from being dropped before the callback writes them.
SUBSCRIPTION_DEPTH = 1000


class BagRecorder(Node):
    """Record selected topics into a rosbag2 MCAP bag.

    Parameters (ROS, all read-only)
    -------------------------------
    output : str
        Bag directory to create.
    all_topics, topics, regex, exclude_regex, include_hidden_topics
        Topic selection (:class:`tvc_bags.selection.TopicSelection`); relative names in
        ``topics`` resolve in the node's namespace.
    max_bag_size : int
        Split size, B (0: no split).
    max_bag_duration : float
        Split duration, s (0: no split).
    compression : str
        ``zstd``, ``lz4`` or ``none``.
    chunk_size : int
        Uncompressed MCAP chunk size, B.
    chunk_interval : float
        Close a chunk after this many wall seconds, s (0: by size only).
    polling_interval : float
        Topic discovery period, s.
    expected_topics : str[]
        Topics the bag must hold besides the explicit ``topics`` (with ``all_topics`` or
        ``regex``); relative names resolve in the node's namespace.
    expected_timeout : float
        Wall s after the start at which still-missing expected topics are named.
    """

    def __init__(self, **kwargs):
        super().__init__('recorder', **kwargs)
        v = declare_spec(self, RECORDER_SPEC)
        output = v['output']
        if not output:
            raise ValueError('parameter output: give the bag directory to create')
        compression = v['compression']
        topics = tuple(fully_qualified(t, self.get_namespace())
                       for t in v['topics'] if t)
        self.selection = TopicSelection(
            all_topics=v['all_topics'], topics=topics, regex=v['regex'],
            exclude_regex=v['exclude_regex'],
            include_hidden=v['include_hidden_topics'])
        self._lock = threading.Lock()
        self.expected = frozenset(topics) | frozenset(
            fully_qualified(t, self.get_namespace()) for t in v['expected_topics'] if t)
        self._expected_timeout = v['expected_timeout']
        self._started = time.monotonic()
        self._expectation_reported = not self.expected
        self.writer = BagWriter(output, compression=compression, chunk_size=v['chunk_size'],
                                max_bag_size=v['max_bag_size'],
                                max_bag_duration=v['max_bag_duration'],
                                chunk_interval=v['chunk_interval'])
        self._recorded: dict[str, object] = {}
        self._warned: set[str] = set()
        # discovery polls on the steady clock: under sim time the node clock only moves once the
        # plant publishes /clock, and a lock-step plant waits for the recorder before it does
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = self.create_timer(v['polling_interval'], self.discover, clock=steady)
        if v['chunk_interval'] > 0:      # closes a chunk that no further message closes
            self._flush_timer = self.create_timer(min(v['chunk_interval'] / 2, 0.25),
                                                  self._flush_if_due, clock=steady)
        self.get_logger().info(f'recording to {self.writer.path}')

    @property
    def recorded_topics(self) -> list[str]:
        """Topics subscribed so far."""
        return sorted(self._recorded)

    @property
    def missing_topics(self) -> list[str]:
        """Expected topics not subscribed yet."""
        return sorted(self.expected - set(self._recorded))

    def _flush_if_due(self) -> None:
        with self._lock:
            self.writer.flush_if_due()

    def _report_expected(self) -> None:
        """Say once that every expected topic is subscribed, or which are missing at the timeout."""
        if self._expectation_reported:
            return
        waited = time.monotonic() - self._started
        missing = self.missing_topics
        if not missing:
            self._expectation_reported = True
            self.get_logger().info(f'all {len(self.expected)} expected topics subscribed after {waited:.1f} s')
        elif waited >= self._expected_timeout:
            self._expectation_reported = True
            self.get_logger().warning(
                f'{len(missing)} of {len(self.expected)} expected topics not subscribed after '
                f'{self._expected_timeout:g} s (no publisher discovered): {", ".join(missing)}; '
                f'still waiting for them')

    def _warn_once(self, key: str, text: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.get_logger().warning(text)

    def discover(self) -> None:
        """Subscribe to every newly discovered selected topic that has a publisher."""
        if self.writer.closed:
            return
        for name, types in self.get_topic_names_and_types():
            if name in self._recorded or not self.selection.selects(name):
                continue
            if len(types) != 1:
                self._warn_once(name, f'{name}: several types {types}; not recorded')
                continue
            pubs = self.get_publishers_info_by_topic(name)
            if not pubs:
                continue  # rosbag2 waits for a publisher to know what QoS to request
            try:
                cls = message_class(types[0])
            except LookupError as exc:
                self._warn_once(name, f'{name}: {exc}; not recorded')
                continue
            self._subscribe(name, types[0], cls, pubs)
        self._report_expected()

    def _subscribe(self, name: str, type_name: str, cls: type, pubs: list) -> None:
        offered = [profile_from_qos(p.qos_profile) for p in pubs]
        reliable = all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in pubs)
        latched = all(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in pubs)
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=SUBSCRIPTION_DEPTH,
            reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
        type_hash = str(getattr(pubs[0], 'topic_type_hash', '') or '')
        with self._lock:
            self.writer.add_topic(name, type_name, offered, type_hash)

        def on_message(data: bytes, info: dict, topic: str = name) -> None:
            self._record(topic, data, info)

        self._recorded[name] = self.create_subscription(cls, name, on_message, qos, raw=True)
        self.get_logger().info(f'subscribed to {name} [{type_name}]')

    def _record(self, topic: str, data: bytes, info: dict) -> None:
        log_time = log_time_ns(self.get_clock(), info)     # send time from the middleware
        publish_time = int(info.get('source_timestamp') or log_time)
        with self._lock:
            if not self.writer.closed:
                self.writer.write(topic, data, log_time, publish_time)

    def close(self) -> str:
        """Finalize the bag; returns the summary text.  Idempotent."""
        with self._lock:
            meta = self.writer.close()
        return format_summary(meta, self.writer.path)

    def destroy_node(self) -> None:
        self.close()
        super().destroy_node()


def start_recording(output: str, topics=(), *, regex: str = '', all_topics: bool = False,
                    use_sim_time: bool = False, compression: str = 'zstd',
                    **node_kwargs) -> BagRecorder:
    """Create a recorder node in-process (the caller spins it and calls ``close()``).

    Parameters
    ----------
    output : str
        Bag directory to create.
    topics : iterable of str
        Topics (relative names resolve in the node's namespace).
    regex, all_topics, use_sim_time, compression
        As the ``record`` options.
    **node_kwargs
        Passed to ``Node`` (``context=``, ``namespace=``, ...).

    Examples
    --------
    >>> rec = start_recording('run1', ['attitude', 'valves/demand'], namespace='tvc',
    ...                       context=ctx, use_sim_time=True)       # doctest: +SKIP
    >>> executor.add_node(rec); ...; print(rec.close())            # doctest: +SKIP
    """
    params = [Parameter('output', value=str(output)),
              Parameter('topics', value=list(topics) or ['']),
              Parameter('regex', value=regex), Parameter('all_topics', value=all_topics),
              Parameter('compression', value=compression)]
    if use_sim_time:
        params.append(Parameter('use_sim_time', value=True))
    node_kwargs['parameter_overrides'] = params + list(node_kwargs.get('parameter_overrides', []))
    return BagRecorder(**node_kwargs)


#: wall s a stopping recorder keeps taking the messages already delivered to it, at most
STOP_DRAIN = 1.0


def _finish(node: BagRecorder, drain) -> None:
    """Write what the middleware already delivered (until a spin adds nothing), then finalize."""
    deadline = time.monotonic() + STOP_DRAIN
    count = -1
    while node.writer.meta.message_count != count and time.monotonic() < deadline:
        count = node.writer.meta.message_count
        drain(0.05)
    print(node.close(), flush=True)


def main(args: list[str] | None = None) -> int:
    """``record`` entry point; SIGINT/SIGTERM stop and finalize the bag (status 0)."""
    argv = sys.argv if args is None else args
    params = parse_record_args(remove_ros_args(argv)[1:])
    overrides = [Parameter(k, value=v) for k, v in params.items()]
    return run(lambda: BagRecorder(parameter_overrides=overrides), 'record', argv,
               finish=_finish, errors=(OSError,), error_label='error',
               executor='single')   # the EventsExecutor fails (SystemError) taking a raw message with its info


if __name__ == '__main__':
    sys.exit(main())
