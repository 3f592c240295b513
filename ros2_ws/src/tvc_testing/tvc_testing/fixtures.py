"""pytest fixtures for node-level tests.

Each test gets its own rclpy :class:`~rclpy.context.Context` on a DDS domain
chosen for it alone (reserved across processes with a lock file, discovery
restricted to localhost), so tests never see each other's traffic, nor that of
other test runs on the same machine.  Use them from a package's ``test/conftest.py``::

    from tvc_testing.fixtures import *  # noqa: F401,F403

Fixtures
--------
ros_context
    An initialised Context, shut down after the test.
ros_domain
    The domain id of that context; pass :func:`ros_env` to subprocesses.
node_factory
    ``node_factory(NodeClass_or_name, **kwargs)`` creates nodes in the test's
    context and destroys them afterwards.
executor
    A SingleThreadedExecutor in the test's context.
processes
    ``processes.popen(args, **kwargs)`` starts a process leading its own
    process group; the finalizer ends every such group (SIGTERM, then SIGKILL),
    however the test ended (:mod:`tvc_testing.processes`).
"""

from __future__ import annotations

import collections
import fcntl
import itertools
import os
import tempfile
import time
from typing import Callable, Iterator

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from tvc_testing.processes import Processes

# Domain ids 0-101 map to unprivileged UDP ports on Linux (ROS 2 docs, "The
# ROS_DOMAIN_ID"); 0 is the default everyone uses, so tests take 1-101.
_DOMAIN_LO, _DOMAIN_HI = 1, 101
_counter = itertools.count()
# Lock files that reserve a domain for this process; concurrent test runs
# (two checkouts, a loaded CI machine) skip each other's domains.
_LOCK_DIR = os.path.join(tempfile.gettempdir(), 'tvc-test-domains')
# A test holds at most a few domains at once; older reservations are released.
_HELD_MAX = 8
_held: collections.OrderedDict[int, int] = collections.OrderedDict()


def next_domain_id() -> int:
    """A domain id for one test, reserved against other processes.

    Candidates are spread by process id and stepped per call; a candidate is
    taken when this process can hold an exclusive ``flock`` on its lock file.
    The reservation lasts until ``_HELD_MAX`` newer ones were made or the
    process exits.  If every domain is held elsewhere, the spread candidate is
    returned unreserved (the pre-reservation behaviour).
    """
    span = _DOMAIN_HI - _DOMAIN_LO + 1
    os.makedirs(_LOCK_DIR, exist_ok=True)
    start = os.getpid() * 7 + next(_counter)
    for k in range(span):
        domain = _DOMAIN_LO + (start + k) % span
        if domain in _held:
            continue
        fd = os.open(os.path.join(_LOCK_DIR, f'{domain}.lock'), os.O_CREAT | os.O_RDWR, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            continue
        _held[domain] = fd
        while len(_held) > _HELD_MAX:
            os.close(_held.popitem(last=False)[1])   # closing the fd releases the lock
        return domain
    return _DOMAIN_LO + start % span


def ros_env(domain_id: int, base: dict | None = None) -> dict:
    """Environment for a subprocess that must join the test's domain only."""
    env = dict(os.environ if base is None else base)
    env['ROS_DOMAIN_ID'] = str(domain_id)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.pop('ROS_LOCALHOST_ONLY', None)
    env['PYTHONUNBUFFERED'] = '1'
    return env


@pytest.fixture
def ros_domain() -> int:
    return next_domain_id()


@pytest.fixture
def processes() -> Iterator[Processes]:
    started = Processes()
    try:
        yield started
    finally:
        started.end_all()


@pytest.fixture
def ros_context(ros_domain: int, monkeypatch: pytest.MonkeyPatch) -> Iterator[Context]:
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    ctx = Context()
    rclpy.init(context=ctx, domain_id=ros_domain)
    try:
        yield ctx
    finally:
        ctx.try_shutdown()


@pytest.fixture
def executor(ros_context: Context) -> Iterator[SingleThreadedExecutor]:
    ex = SingleThreadedExecutor(context=ros_context)
    try:
        yield ex
    finally:
        ex.shutdown()


@pytest.fixture
def node_factory(ros_context: Context, executor: SingleThreadedExecutor) -> Iterator[Callable[..., Node]]:
    created: list[Node] = []

    def make(node: type[Node] | str, **kwargs) -> Node:
        kwargs.setdefault('context', ros_context)
        n = Node(node, **kwargs) if isinstance(node, str) else node(**kwargs)
        executor.add_node(n)
        created.append(n)
        return n

    try:
        yield make
    finally:
        for n in reversed(created):
            executor.remove_node(n)
            n.destroy_node()


def spin_until(executor: SingleThreadedExecutor, predicate: Callable[[], bool],
               timeout: float = 5.0, step: float = 0.01) -> bool:
    """Spin ``executor`` until ``predicate()`` holds or ``timeout`` (wall s) passes.

    Returns whether the predicate held.
    """
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        executor.spin_once(timeout_sec=step)
    return predicate()


def spin_for(executor: SingleThreadedExecutor, duration: float, step: float = 0.01) -> None:
    """Spin ``executor`` for ``duration`` wall seconds."""
    deadline = time.monotonic() + duration
    while time.monotonic() < deadline:
        executor.spin_once(timeout_sec=step)
