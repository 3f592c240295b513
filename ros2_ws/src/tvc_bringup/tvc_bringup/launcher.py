"""Start the TVC graph without ros2cli or launch: one process per node.

``ros2 run tvc_bringup graph sim joint:=gimbaled controller:=pi`` starts the
same processes, with the same node names, parameters and remaps, as
``ros2 launch tvc_bringup sim.launch.py joint:=gimbaled controller:=pi``:
both are built from :mod:`tvc_bringup.graph`.  Output lines are prefixed with
the node name, as launch does.  Ctrl-C (SIGINT) or SIGTERM stops every node:
SIGTERM, then SIGKILL after a grace period.  Every node stops on SIGTERM as on
SIGINT (:mod:`tvc_runtime.runner`), but a node still importing its modules
when the stop comes ends quietly on SIGTERM, where SIGINT would print a
``KeyboardInterrupt`` traceback (Python raises it wherever the import is).  When a required
node (the lock-step plant with a duration, the serial bridge) exits, the
graph is shut down and its exit code returned.
"""

from __future__ import annotations

import argparse
import os
import shlex
import signal
import subprocess
import sys
import threading
import time
from typing import Callable, Sequence

from .ament import find_executable, share_directory
from .graph import (ARGUMENTS, GRAPHS, GraphOptions, NodeSpec, arguments, discovery_message, hardware_graph,
                    simulation_graph)

GRACE_STOP = 5.0      # s a node is given after SIGTERM, before SIGKILL


def parse_launch_arguments(pairs: Sequence[str], graph: str | None = None) -> GraphOptions:
    """``name:=value`` pairs (launch syntax) into :class:`GraphOptions`.

    ``node.param:=value`` overrides one node's parameter (checked against the
    node's spec when the graph is built).  With ``graph`` (``sim`` or
    ``hardware``) only that graph's arguments are accepted (:func:`tvc_bringup.graph.arguments`).
    """
    opts = GraphOptions()
    fields = {a.name for a in (arguments(graph) if graph else ARGUMENTS.values())}
    for pair in pairs:
        if ':=' not in pair:
            raise ValueError(f'{pair!r}: expected name:=value')
        key, text = pair.split(':=', 1)
        if '.' in key:
            node, param = key.split('.', 1)
            opts.extra.setdefault(node, {})[param] = _parse_scalar(text)
            continue
        if key not in fields:
            raise ValueError(f'unknown launch argument {key!r}{f" of the {graph} graph" if graph else ""} '
                             f'(known: {", ".join(sorted(fields))})')
        default = getattr(opts, key)
        try:
            value = _coerce(text, type(default))
        except ValueError:
            raise ValueError(f'{key}:={text}: expected {type(default).__name__}') from None
        setattr(opts, key, value)
    opts.validate()
    return opts


def _coerce(text: str, kind: type):
    if kind is bool:
        if text.lower() in ('true', '1', 'yes'):
            return True
        if text.lower() in ('false', '0', 'no'):
            return False
        raise ValueError(text)
    return kind(text)


def _parse_scalar(text: str):
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    if text.lower() in ('true', 'false'):
        return text.lower() == 'true'
    return text


class Graph:
    """Running processes of a graph.

    Parameters
    ----------
    nodes : list of NodeSpec
        What to start, in order.
    namespace : str
        Namespace applied to every node (``__ns``).
    env : dict, optional
        Environment of the children (default: this process's).
    echo : callable, optional
        Receives each output line, already prefixed with ``[name]``.
    """

    def __init__(self, nodes: list[NodeSpec], namespace: str, env: dict | None = None,
                 echo: Callable[[str], None] | None = None):
        self.nodes = nodes
        self.namespace = namespace
        self.env = dict(os.environ if env is None else env)
        self.env.setdefault('PYTHONUNBUFFERED', '1')
        self.echo = echo or (lambda line: print(line, flush=True))
        self.procs: dict[str, subprocess.Popen] = {}
        self._threads: list[threading.Thread] = []

    def command(self, spec: NodeSpec) -> list[str]:
        """The command line of one node."""
        return [str(find_executable(spec.package, spec.executable)), *spec.ros_arguments(self.namespace)]

    def start(self, only: Sequence[str] | None = None) -> None:
        """Start every node (or the ``only`` named ones)."""
        for spec in self.nodes:
            if only is not None and spec.name not in only:
                continue
            env = {**self.env, **spec.process_environment()}
            proc = subprocess.Popen(self.command(spec), env={k: v for k, v in env.items() if v is not None},
                                    stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1,
                                    start_new_session=True)
            self.procs[spec.name] = proc
            t = threading.Thread(target=self._pump, args=(spec.name, proc), daemon=True)
            t.start()
            self._threads.append(t)

    def _pump(self, name: str, proc: subprocess.Popen) -> None:
        for line in proc.stdout:
            self.echo(f'[{name}] {line.rstrip()}')

    def kill(self, name: str, sig: int = signal.SIGKILL) -> None:
        """Send ``sig`` to one node (fault-injection tests)."""
        proc = self.procs[name]
        if proc.poll() is None:
            os.killpg(proc.pid, sig)
        proc.wait()

    def restart(self, name: str) -> None:
        """Start a node again after it exited or was killed."""
        if self.procs[name].poll() is None:
            raise RuntimeError(f'{name} is still running')
        self.start(only=[name])

    def wait(self, timeout: float | None = None) -> int | None:
        """Block until a required node exits; returns its exit code (None on timeout)."""
        required = [n.name for n in self.nodes if n.required]
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            for name in required:
                code = self.procs[name].poll()
                if code is not None:
                    return code
            if not required and all(p.poll() is not None for p in self.procs.values()):
                return 0
            if deadline is not None and time.monotonic() > deadline:
                return None
            time.sleep(0.05)

    def shutdown(self) -> None:
        """SIGTERM every node, then SIGKILL after :data:`GRACE_STOP`."""
        for sig, grace in ((signal.SIGTERM, GRACE_STOP), (signal.SIGKILL, 1.0)):
            alive = [p for p in self.procs.values() if p.poll() is None]
            if not alive:
                break
            for p in alive:
                try:
                    os.killpg(p.pid, sig)
                except ProcessLookupError:
                    pass
            deadline = time.monotonic() + grace
            while time.monotonic() < deadline and any(p.poll() is None for p in alive):
                time.sleep(0.05)
        for t in self._threads:
            t.join(timeout=1.0)


def build(kind: str, opts: GraphOptions) -> list[NodeSpec]:
    """The node list of graph ``kind`` (``sim`` or ``hardware``)."""
    if kind == 'sim':
        return simulation_graph(opts, share_directory)
    if kind == 'hardware':
        return hardware_graph(opts, share_directory)
    raise ValueError(f'unknown graph {kind!r}: expected sim or hardware')


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog='ros2 run tvc_bringup graph',
        description='Start the TVC node graph (same nodes as the launch files), one process per node.')
    parser.add_argument('kind', choices=GRAPHS)
    parser.add_argument('arguments', nargs='*', metavar='name:=value',
                        help='launch arguments (sim: ' + ', '.join(a.name for a in arguments('sim')) +
                             '; hardware: ' + ', '.join(a.name for a in arguments('hardware')) +
                             '); node.param:=value overrides one parameter')
    parser.add_argument('--print', action='store_true', help='print the command lines and exit')
    args = parser.parse_intermixed_args(argv)
    try:
        opts = parse_launch_arguments(args.arguments, args.kind)
        nodes = build(args.kind, opts)
        graph = Graph(nodes, opts.namespace)
        if args.print:
            for spec in nodes:
                environment = spec.process_environment()
                unset = [f'-u {k}' for k, v in environment.items() if v is None]   # env(1): options first
                assign = [f'{k}={shlex.quote(v)}' for k, v in environment.items() if v is not None]
                print(' '.join((['env', *unset, *assign] if environment else []) + graph.command(spec)))
            return 0
    except (ValueError, LookupError) as exc:
        print(f'graph: error: {exc}', file=sys.stderr)
        return 2

    stop = threading.Event()

    def on_signal(signum, _frame):
        stop.set()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    if args.kind == 'hardware':
        graph.echo(f'[graph] {discovery_message(opts)}')
    graph.start()
    code = None
    while not stop.is_set() and code is None:
        code = graph.wait(timeout=0.2)
    graph.shutdown()
    return 0 if code is None else code


if __name__ == '__main__':
    sys.exit(main())
