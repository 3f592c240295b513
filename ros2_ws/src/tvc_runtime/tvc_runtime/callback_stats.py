"""How often a node's callbacks run and how much CPU each call takes (the graph bench's wakes and compute).

Off unless the environment variable :data:`ENV` names a directory: then
:func:`instrument` wraps every subscription and timer callback a node holds
(its ``/clock`` subscription included) so that each call's thread CPU time
(``time.thread_time``, s) is kept per callback, and :func:`write` leaves them
in ``<dir>/<node>-<pid>.json`` when the node ends.  A lock-step step's wakes of a
node are its calls divided by the steps; its compute is their CPU time.
Subscriptions created after :func:`instrument` (the recorder's, the live
server's) are not counted.  The file also holds the CPU time, from
:func:`instrument` to :func:`write`, of the thread that spins the node
(callbacks plus the executor) and of the whole process (DDS threads too), so
that what the executor and the middleware cost beside the callbacks shows, and
the wall duration of every pass of CPython's cyclic garbage collector in the
process (``gc.callbacks``), by generation: a pause of the node's thread that no
callback's CPU time shows apart; and the process's context switches
(``getrusage``): the voluntary ones are its waits for input, the involuntary
ones the kernel taking the CPU from it for another process.
"""

from __future__ import annotations

import functools
import gc
import json
import os
import resource
import time
from pathlib import Path

ENV = 'TVC_CALLBACK_STATS'


class GcPauses:
    """Wall duration of each cyclic garbage collection of this process from now on, s, by generation."""

    def __init__(self):
        self.pauses: dict[int, list[float]] = {0: [], 1: [], 2: []}
        self._start: float | None = None
        gc.callbacks.append(self._on_gc)

    def _on_gc(self, phase: str, info: dict) -> None:
        if phase == 'start':
            self._start = time.perf_counter()
        elif self._start is not None:
            self.pauses[info['generation']].append(time.perf_counter() - self._start)
            self._start = None


_gc_pauses: GcPauses | None = None     # one a process (the collector is), made by the first instrument()


def gc_pauses() -> GcPauses:
    """The process's :class:`GcPauses`, started on the first call."""
    global _gc_pauses
    if _gc_pauses is None:
        _gc_pauses = GcPauses()
    return _gc_pauses


class CallbackStats:
    """Per-callback CPU times of one node, s; ``calls[label]`` is one entry a call."""

    def __init__(self, node):
        self.node = node.get_fully_qualified_name()
        self.calls: dict[str, list[float]] = {}
        self._start = (time.thread_time(), time.process_time())   # the thread that will spin the node
        self._switches = _switches()
        self.gc = gc_pauses()
        for sub in node.subscriptions:
            sub.callback = self._timed(f'sub {sub.topic_name}', sub.callback)
        for k, timer in enumerate(node.timers):
            timer.callback = self._timed(f'timer {k} {timer.timer_period_ns * 1e-9:g} s', timer.callback)

    def _timed(self, label: str, callback):
        times = self.calls.setdefault(label, [])
        clock = time.thread_time

        @functools.wraps(callback)      # the signature rclpy inspects (message info or not) stays
        def timed(*args):
            t0 = clock()
            try:
                return callback(*args)
            finally:
                times.append(clock() - t0)
        return timed

    def write(self, directory: str | os.PathLike) -> Path:
        """Write ``{"node", "pid", "calls": {label: [s, ...]}, "thread_cpu", "process_cpu",
        "gc": {generation: [s, ...]}, "switches": [voluntary, involuntary]}`` (s; ``gc`` and ``switches``:
        the whole process's); returns the file.

        Called from the thread that spun the node.
        """
        path = Path(directory) / f'{self.node.strip("/").replace("/", ".")}-{os.getpid()}.json'
        path.write_text(json.dumps({'node': self.node, 'pid': os.getpid(), 'calls': self.calls,
                                    'thread_cpu': time.thread_time() - self._start[0],
                                    'process_cpu': time.process_time() - self._start[1],
                                    'gc': self.gc.pauses,
                                    'switches': [b - a for a, b in zip(self._switches, _switches())]}))
        return path


def _switches() -> tuple[int, int]:
    """The process's (voluntary, involuntary) context switches so far."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_nvcsw, usage.ru_nivcsw


def instrument(node) -> CallbackStats | None:
    """Time ``node``'s callbacks when :data:`ENV` is set (None otherwise)."""
    return CallbackStats(node) if os.environ.get(ENV) else None


def finish(stats: CallbackStats | None) -> None:
    """Write ``stats`` to the :data:`ENV` directory (nothing when off)."""
    if stats is not None:
        stats.write(os.environ[ENV])


def load(directory: str | os.PathLike) -> dict[str, dict]:
    """Every node's file in ``directory``: ``{node: {"pid", "calls": {label: [s, ...]}, "thread_cpu",
    "process_cpu", "gc": {generation: [s, ...]}, "switches"}}`` (generations as the strings JSON keeps)."""
    out: dict[str, dict] = {}
    for path in sorted(Path(directory).glob('*.json')):
        data = json.loads(path.read_text())
        out[data.pop('node')] = data
    return out
