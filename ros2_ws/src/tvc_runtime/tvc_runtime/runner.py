"""``main()`` of a node executable: start one node, spin it, shut down cleanly.

Every TVC executable that runs a node ends through :func:`run`, so there is one
shutdown path:

* SIGINT and SIGTERM only *request* the stop (a flag the spin loop polls every
  :data:`POLL` s); rclpy's own handler is not installed, so no signal shuts the
  context down under a callback or raises ``KeyboardInterrupt`` in the middle of
  ``destroy_node``.  A second (third, ...) signal during the shutdown -- what a
  terminal's Ctrl-C under ``ros2 launch`` gives: the terminal signals the whole
  process group, then launch signals each node again -- changes nothing.
* Then the node's ``finish`` hook runs (null the valves, finalize a bag, let the
  last reliable messages go out), the node is destroyed and the context shut
  down.  The exit status is 0.
* Invalid parameters (the node constructor raising ``ValueError``, which
  :class:`tvc_model.params.ParameterError` is, or rclpy's ParameterException for
  a value outside its declared range) end the process with status 2 and one line
  on stderr naming the executable, as a command-line error does.
* The executor is rclpy's C++ ``EventsExecutor`` (:data:`DEFAULT_EXECUTOR`):
  the standard ``SingleThreadedExecutor`` rebuilds, in Python, a wait set of every
  timer, subscription, service and QoS event of the node on each wake: 0.6-0.9 ms of
  CPU a lock-step step per node outside its callbacks, against 0.2-0.3 ms here
  (``*_executor_cpu_per_step`` of the graph bench), about as much as the callbacks.  The
  ``executor`` argument of :func:`run` picks another one for a node that needs it,
  and the environment variable :data:`EXECUTOR_ENV` overrides the default of the
  others (``single`` to measure against the standard executor).  The loop is
  ``spin_once`` with a :data:`POLL` timeout, not ``rclpy.spin``: the EventsExecutor's
  ``spin`` busy-loops and stalls a lock-step graph.
* A node can end its own run (a lock-step plant that reached its duration, a
  player at the end of its bag, a lifecycle node taken through ``shutdown``):
  ``done(node)`` returning true stops the loop as a signal does.
* The environment variable :data:`tvc_runtime.priority.NICE_ENV` (an integer 0
  to 19, or ``idle``) lowers the process's CPU priority by that much (or to
  the idle class) before rclpy starts, so that the DDS threads inherit it too
  (:mod:`tvc_runtime.priority`: the graph gives it to the nodes off the
  control loop).  An invalid value ends
  the process with status 2, as invalid parameters do.
* The environment variable :data:`tvc_runtime.cpu_latency.CPU_LATENCY_ENV`
  (an integer, us) makes the process hold a CPU wake-up latency request
  (:mod:`tvc_runtime.cpu_latency`) from the node's start to its end: the graph
  gives it to the node that paces the loop.  The node logs whether it holds
  it; an invalid value ends the process with status 2.
"""

from __future__ import annotations

import os
import signal
import sys
import time
from typing import Callable, Iterable, Sequence

import rclpy
from rclpy.duration import Duration
from rclpy.exceptions import ParameterException
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from . import callback_stats, cpu_latency, priority

INVALID_PARAMETERS = 2     # exit status, the same as the other TVC commands give for bad input
POLL = 0.05                # s between two looks at the stop flag (and at ``done``)
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
EXECUTORS = {'events': EventsExecutor, 'single': SingleThreadedExecutor}
DEFAULT_EXECUTOR = 'events'
EXECUTOR_ENV = 'TVC_EXECUTOR'   # overrides DEFAULT_EXECUTOR (not a node's own choice)


def executor_kind(kind: str | None = None) -> str:
    """``kind`` checked (a key of :data:`EXECUTORS`); None: :data:`EXECUTOR_ENV` or the default.

    Raises
    ------
    ValueError
        On an unknown kind.
    """
    kind = kind or os.environ.get(EXECUTOR_ENV) or DEFAULT_EXECUTOR
    if kind not in EXECUTORS:
        raise ValueError(f'unknown executor {kind!r} (one of {", ".join(sorted(EXECUTORS))})')
    return kind


def make_executor(kind: str | None = None, context=None) -> Executor:
    """An executor of :func:`executor_kind` ``(kind)`` in ``context`` (ValueError on an unknown kind)."""
    return EXECUTORS[executor_kind(kind)](context=context)


class StopRequest:
    """The stop flag that SIGINT and SIGTERM set (installed by :meth:`install`).

    The handler only assigns and appends: it takes no lock, since a second
    signal can run it again while the first call is still inside it (a
    ``threading.Event.set`` there can deadlock on the Event's own lock).

    Attributes
    ----------
    signals : list of int
        Every stop signal received, in order (a second one during shutdown is only counted).
    """

    def __init__(self):
        self._requested = False
        self.signals: list[int] = []

    def install(self) -> 'StopRequest':
        """Make SIGINT and SIGTERM set the flag (main thread only)."""
        for sig in STOP_SIGNALS:
            signal.signal(sig, self._on_signal)
        return self

    def _on_signal(self, signum, frame) -> None:
        self.signals.append(signum)
        self._requested = True

    def ignore_further(self) -> None:
        """Ignore stop signals from now on: the interpreter's finalization restores the default
        action of the signals Python handles, and a late second SIGINT would then kill the
        process (status -2) after a clean shutdown."""
        for sig in STOP_SIGNALS:
            signal.signal(sig, signal.SIG_IGN)

    def set(self) -> None:
        self._requested = True

    def is_set(self) -> bool:
        return self._requested


#: wall s a finishing node waits at most for its readers to acknowledge its last reliable samples
ACK_TIMEOUT = 3.0


def wait_acknowledged(nodes: Iterable[Node], timeout: float = ACK_TIMEOUT) -> bool:
    """Wait until every reader has acknowledged what the reliable publishers of ``nodes`` sent.

    A reliable writer resends a lost sample only while it exists: a node that ends
    right after its last publish (the lock-step plant at its duration) would take
    the tail of the run with it from a reader that is behind (a recorder on a
    loaded machine lost its last sets after a fixed 0.2 s drain).  The middleware's
    own threads resend meanwhile; best-effort publishers return at once.

    Parameters
    ----------
    nodes : iterable of rclpy.node.Node
    timeout : float
        Wall s for all of them together (a reader that vanished is waited for that long).

    Returns
    -------
    bool
        Whether everything was acknowledged in time (if not, each node whose readers did
        not acknowledge logs a warning).
    """
    end = time.monotonic() + timeout
    acked = True
    for node in nodes:
        node_acked = True
        for publisher in node.publishers:
            left = max(end - time.monotonic(), 0.0)
            node_acked = publisher.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9))) and node_acked
        if not node_acked:
            node.get_logger().warning('not every reader acknowledged the last samples')
        acked = acked and node_acked
    return acked


def spin_for(executor, seconds: float, context=None) -> None:
    """Spin ``executor`` for ``seconds`` of wall time (drain outgoing reliable messages)."""
    end = time.monotonic() + seconds
    while time.monotonic() < end and (context is None or context.ok()):
        executor.spin_once(timeout_sec=min(POLL, max(end - time.monotonic(), 0.0)))


def run(make_node: Callable[[], Node], name: str, args: Sequence[str] | None = None, *,
        done: Callable[[Node], bool] | None = None,
        finish: Callable[[Node, Callable[[float], None]], None] | None = None,
        errors: tuple[type[BaseException], ...] = (), error_label: str = 'invalid parameters',
        executor: str | None = None) -> int:
    """Run one node until SIGINT/SIGTERM, ``done(node)`` or an external shutdown.

    Parameters
    ----------
    make_node : callable
        Builds the node; raises ``ValueError`` or an rclpy ParameterException on
        invalid parameters.
    name : str
        Executable name used in the error message.
    args : sequence of str, optional
        Command line (``sys.argv`` when None), ROS arguments included.
    done : callable, optional
        ``done(node)`` true ends the run (polled every :data:`POLL` s).
    finish : callable, optional
        ``finish(node, drain)`` runs once before the node is destroyed, whatever ended
        the run; ``drain(seconds)`` spins the node that long (wall s).
    errors : tuple of exception types
        Further constructor errors reported as invalid parameters (e.g. ``OSError``).
    error_label : str
        What the error line calls a constructor error (``name: error_label: reason``).
    executor : str, optional
        ``'events'`` or ``'single'`` (see :func:`make_executor`); None: the default.

    Returns
    -------
    int
        Exit status: 0 after a clean shutdown, :data:`INVALID_PARAMETERS` on invalid parameters.
    """
    try:
        kind = executor_kind(executor)
        nice = priority.niceness()
        latency_us = cpu_latency.requested_us()
    except ValueError as exc:
        print(f'{name}: {exc}', file=sys.stderr, flush=True)
        return INVALID_PARAMETERS
    if nice:
        priority.lower(nice)      # before rclpy.init: the middleware's threads are created with it
    stop = StopRequest().install()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = make_node()
    except (ValueError, ParameterException, *errors) as exc:
        print(f'{name}: {error_label}: {exc}', file=sys.stderr, flush=True)
        rclpy.try_shutdown()
        stop.ignore_further()
        return INVALID_PARAMETERS
    latency = None if latency_us is None else hold_cpu_latency(node, latency_us)
    stats = callback_stats.instrument(node)
    executor = make_executor(kind)
    executor.add_node(node)
    try:
        while not stop.is_set() and rclpy.ok() and not (done is not None and done(node)):
            executor.spin_once(timeout_sec=POLL)
    except ExternalShutdownException:
        pass
    finally:
        try:
            if finish is not None:
                finish(node, lambda seconds: spin_for(executor, seconds, node.context))
        finally:
            executor.remove_node(node)
            node.destroy_node()
            executor.shutdown(timeout_sec=0)
            rclpy.try_shutdown()
            stop.ignore_further()
            callback_stats.finish(stats)
            if latency is not None:
                latency.release()
    return 0


def hold_cpu_latency(node: Node, us: int) -> cpu_latency.CpuLatencyRequest:
    """Hold the CPU latency request of ``us`` us for ``node``'s process; log whether it is held."""
    request = cpu_latency.CpuLatencyRequest(us)
    if request.held:
        node.get_logger().info(f'holding a CPU wake-up latency request of {us} us ({request.device})')
    else:
        node.get_logger().warning(f'no CPU wake-up latency request ({request.reason}): the loop runs with '
                                  'slower wake-ups (README: real-time set-up)')
    return request
