"""``ros2 run tvc_bringup composed [name:=value ...]``: the simulation graph in one process.

The nodes, names, parameters and remaps of ``graph sim`` (the same
:func:`tvc_bringup.graph.simulation_graph`, the same launch arguments), each
node class built with the command-line arguments its process would get, all
added to one executor: rclpy's C++ ``EventsExecutor`` by default (rclpy
rebuilds a wait set of every timer, subscription, service and QoS event of every
node on each turn of its Python executors, which is most of a lock-step step's
cost), or ``--executor single`` for the standard one (default: the one
``TVC_EXECUTOR`` names, as for the node processes of :mod:`tvc_runtime.runner`).  The nodes still talk over
DDS topics, so anything outside the process (a recorder, ``ros2 topic echo``, a
probe) sees the same graph.  What it gives up is per-node isolation: a node
cannot be killed and restarted alone.

The recorder (``record:=true``) stays a process of its own, as ``ros2 bag
record`` would, on the standard executor (the EventsExecutor fails taking a raw
message with its message info, which the recorder stamps its bag with), and so
does the live server.  In real time the rig markers do too, at the graph's lower
priority (:data:`tvc_bringup.graph.OFF_LOOP_NICE`): in the one thread of this
process each marker callback (about a millisecond) would run between the loop's
callbacks as they come, delaying the loop by as much, where as a process of its
own the kernel runs it on the other core.  In lock-step they stay here: this
thread serves them in turn with the loop, so they draw every set before the
run ends, which a process of their own, behind a loop at full speed on a loaded
machine, did not (half a set a step).  The run ends when the lock-step plant reaches its duration (exit 0) or on
SIGINT/SIGTERM; the recorder is then stopped and its bag finalised.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time
from typing import Sequence

import rclpy
from rclpy.context import Context
from rclpy.exceptions import ParameterException
from rclpy.signals import SignalHandlerOptions

from tvc_runtime import callback_stats
from tvc_runtime.runner import (EXECUTOR_ENV, EXECUTORS, INVALID_PARAMETERS, StopRequest, executor_kind,
                                hold_cpu_latency, wait_acknowledged)

from .ament import share_directory
from .graph import NodeSpec, simulation_graph
from .launcher import Graph, parse_launch_arguments

#: (package, executable) -> the node class its entry point runs
NODE_CLASSES = {
    ('tvc_sim', 'plant'): 'tvc_sim.plant_node:PlantNode',
    ('tvc_estimation', 'complementary'): 'tvc_estimation.estimator_node:EstimatorNode',
    ('tvc_estimation', 'encoders'): 'tvc_estimation.encoder_node:EncoderNode',
    ('tvc_control', 'trajectory'): 'tvc_control.trajectory_node:TrajectoryNode',
    ('tvc_control', 'controller'): 'tvc_control.controller_node:ControllerNode',
    ('tvc_control', 'planner'): 'tvc_control.planner_node:PlannerNode',
    ('tvc_viz', 'markers'): 'tvc_viz.markers_node:RigMarkersNode',
}
# run as processes of their own (see the module docstring; the live server's WebSocket threads stay
# out of the control loop's process)
SEPARATE = {('tvc_bags', 'record'), ('tvc_viz', 'live')}
SEPARATE_IN_REAL_TIME = SEPARATE | {('tvc_viz', 'markers')}
DRAIN = 0.2     # wall s spun after the plant finished, so the last set runs through the loop


def separate(mode: str) -> set[tuple[str, str]]:
    """The (package, executable) pairs that run as processes of their own in plant mode ``mode``."""
    return SEPARATE_IN_REAL_TIME if mode == 'realtime' else SEPARATE


def node_class(spec: NodeSpec) -> type:
    """The node class of ``spec``'s executable (LookupError if it has none here)."""
    try:
        module, name = NODE_CLASSES[(spec.package, spec.executable)].split(':')
    except KeyError:
        raise LookupError(f'{spec.package} {spec.executable} cannot be composed') from None
    return getattr(importlib.import_module(module), name)


def make_node(spec: NodeSpec, namespace: str, context: Context):
    """Build ``spec``'s node in ``context`` with the arguments its own process would get."""
    return node_class(spec)(context=context, cli_args=spec.ros_arguments(namespace))


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog='ros2 run tvc_bringup composed',
        description='The simulation graph (same nodes, names, parameters and remaps as graph sim) in one '
                    'process and one executor.')
    parser.add_argument('arguments', nargs='*', metavar='name:=value', help='launch arguments, as for graph sim')
    parser.add_argument('--executor', choices=sorted(EXECUTORS), default=None,
                        help='events: rclpy.experimental.EventsExecutor (default, or the one '
                             f'{EXECUTOR_ENV} names); single: SingleThreadedExecutor')
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_intermixed_args(argv[:argv.index('--ros-args')] if '--ros-args' in argv else argv)
    try:
        executor_class = EXECUTORS[executor_kind(args.executor)]
        opts = parse_launch_arguments(args.arguments, 'sim')
        specs = simulation_graph(opts, share_directory)
        apart = separate(opts.mode)
        others = Graph([s for s in specs if (s.package, s.executable) in apart], opts.namespace)
        specs = [s for s in specs if (s.package, s.executable) not in apart]
        for spec in specs:
            node_class(spec)
    except (ValueError, LookupError) as exc:
        print(f'composed: error: {exc}', file=sys.stderr)
        return INVALID_PARAMETERS

    stop = StopRequest().install()      # a second SIGINT during the shutdown changes nothing
    others.start()      # first: the plant's start handshake waits for the recorder (and the markers)
    context = Context()
    rclpy.init(args=[], context=context, signal_handler_options=SignalHandlerOptions.NO)
    nodes = []
    try:
        for spec in specs:
            nodes.append(make_node(spec, opts.namespace, context))
    except (ValueError, ParameterException) as exc:      # tvc_model's ParameterError is a ValueError
        print(f'composed: invalid parameters of {spec.name}: {exc}', file=sys.stderr)
        for node in nodes:
            node.destroy_node()
        context.try_shutdown()
        others.shutdown()
        return INVALID_PARAMETERS
    plant, plant_spec = next((n, s) for n, s in zip(nodes, specs) if s.executable == 'plant')
    # the process holds what the plant's own process would (the graph's cpu_latency)
    latency = None if plant_spec.cpu_latency_us is None else hold_cpu_latency(plant, plant_spec.cpu_latency_us)
    stats = [callback_stats.instrument(node) for node in nodes]
    executor = executor_class(context=context)
    for node in nodes:
        executor.add_node(node)
    try:
        while not stop.is_set() and not plant.finished and context.ok():
            executor.spin_once(timeout_sec=0.1)
        if plant.finished:
            plant.publish_diagnostics()
            end = time.monotonic() + DRAIN
            while time.monotonic() < end and context.ok():
                executor.spin_once(timeout_sec=0.05)
            wait_acknowledged(nodes)   # the recorder's bag then holds the run's tail
    finally:
        for node in nodes:
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown()
        context.try_shutdown()
        others.shutdown()
        stop.ignore_further()
        for s in stats:
            callback_stats.finish(s)
        if latency is not None:
            latency.release()
    return 0


if __name__ == '__main__':
    sys.exit(main())
