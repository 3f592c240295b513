"""Compute per lock-step step of the estimator, encoder, controller and planner nodes (issue 15, item 2).

Each node is built in-process as the lock-step graph builds it (``use_sim_time``, the graph's
parameters, :func:`tvc_bringup.graph.control_nodes`) and its real subscription callbacks are
called directly with the messages of the reference bag ``bags/estimator_validation_gimbaled``
(a lock-step run of the whole graph: IMU samples, encoder angles, attitudes, setpoints and
valve demands), deserialised into the installed message types beforehand.  The bag is fed
``REPEATS`` times, each pass with its stamps shifted past the previous one, to the same nodes;
the first pass (calibration, first calls) is the warm-up and is not counted.

The figure of a step is the CPU time of the calling thread (``time.thread_time_ns``, not
disturbed by other processes on a loaded machine) spent in the node's callbacks for that
step's inputs: message conversion, the core and ``publish``; not the executor's wait or its
deserialisation.  The controller's step is its setpoint and its attitude callbacks of the same
stamp (which one releases the demand depends on their order, as in the graph).

Each node has a namespace of its own, so no node here reads what another publishes: Fast DDS
delivers to a reader in the publishing process inside ``publish``, in the publisher's thread,
and the graph's nodes are processes of their own.  ``publish`` then serialises the message into
the writer's history and sends it nowhere: the transport to the next node is the hop, which
the floor of ``bench_bringup_graph`` counts on its own.  ``--reader process`` adds one reader
per published topic in another process, as the graph of processes has: the figure is then
what a node's thread spends per step there, the hop's send included.

Prints ``<node>_step_p50`` and ``<node>_step_p99`` in ms for ``estimator`` (the default
complementary filter), ``estimator_mahony``, ``encoders``, ``controller`` (the default P law)
and ``planner`` (``<node>_step_with_reader_process_p50`` with ``--reader process``).
``--profile NODE`` prints a cProfile of that node's callbacks instead
(``--sort tottime`` for the functions' own time).
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Imu, JointState
from tvc_bags.reader import BagReader
from tvc_control.controller_node import ControllerNode
from tvc_control.planner_node import PlannerNode
from tvc_estimation.encoder_node import EncoderNode
from tvc_estimation.estimator_node import EstimatorNode
from tvc_interfaces.msg import Attitude, AttitudeSetpoint, ValveDemand
from tvc_runtime.stamps import NS_PER_S, from_ns, header_ns
from tvc_testing.fixtures import next_domain_id

BAG = Path(__file__).resolve().parents[4] / 'bags' / 'estimator_validation_gimbaled'
REPEATS = 9            # passes over the bag's 5 s (250 steps each); the first is the warm-up
PERIOD_NS = 20_000_000  # the DAQ and control period, 0.02 s

TYPES = {'imu/lower/data_raw': Imu, 'gimbal/joint_states': JointState, 'attitude': Attitude,
         'attitude/setpoint': AttitudeSetpoint, 'valves/demand': ValveDemand}
SIM_TIME = Parameter('use_sim_time', value=True)


def load_inputs(bag: Path) -> tuple[list[tuple[str, bytes]], int]:
    """The serialised messages of :data:`TYPES` in the bag's order and the span of their stamps, ns."""
    reader = BagReader(bag)
    topics = {reader.find_topic(name): name for name in TYPES}
    out, first, last = [], None, None
    for m in reader.messages(topics=list(topics)):
        name = topics[m.topic]
        out.append((name, m.data))
        ns = header_ns(deserialize_message(m.data, TYPES[name]).header)
        first = ns if first is None else min(first, ns)
        last = ns if last is None else max(last, ns)
    return out, last - first + PERIOD_NS


def passes(inputs: list[tuple[str, bytes]], span_ns: int, repeats: int):
    """Each pass's (pass index, name, message), deserialised, stamps shifted by whole passes."""
    for k in range(repeats):
        for name, data in inputs:
            msg = deserialize_message(data, TYPES[name])
            stamp = from_ns(header_ns(msg.header) + k * span_ns)
            msg.header.stamp.sec, msg.header.stamp.nanosec = stamp.sec, stamp.nanosec
            yield k, name, msg


def build_nodes(ctx: Context) -> dict:
    """The nodes under test, with the lock-step graph's parameters, keyed by figure name.

    Each in the namespace of its figure name (see the module docstring).
    """
    def params(**values):
        return [SIM_TIME] + [Parameter(k, value=v) for k, v in values.items()]
    return {
        'estimator': EstimatorNode(context=ctx, namespace='estimator',
                                   parameter_overrides=params(joint='gimbaled', filter='complementary')),
        'estimator_mahony': EstimatorNode(context=ctx, namespace='estimator_mahony',
                                          parameter_overrides=params(joint='gimbaled', filter='mahony')),
        'encoders': EncoderNode(context=ctx, namespace='encoders', parameter_overrides=params(joint='gimbaled')),
        'controller': ControllerNode(context=ctx, namespace='controller', parameter_overrides=params(
            controller='p', joint='gimbaled', load='load1', await_setpoint=True)),
        'planner': PlannerNode(context=ctx, namespace='planner', parameter_overrides=params()),
    }


def outputs(nodes: dict) -> list[tuple[str, type, QoSProfile]]:
    """(topic, type, QoS) of what the nodes under test publish, each in its own namespace.

    ``/diagnostics``, ``/rosout`` and ``/parameter_events`` are left out: the graph's nodes
    publish them too, not on each step.
    """
    return [(pub.topic_name, pub.msg_type, pub.qos_profile) for ns, node in nodes.items()
            for pub in node.publishers if pub.topic_name.startswith(f'/{ns}/')]


READER = '''
import importlib, sys, rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import QoSProfile, ReliabilityPolicy
rclpy.init(domain_id=int(sys.argv[1]))
node = rclpy.create_node('bench_reader')
for topic, kind, reliability in zip(*[iter(sys.argv[2:])] * 3):
    module, name = kind.split(':')
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy[reliability])
    node.create_subscription(getattr(importlib.import_module(module), name), topic, lambda msg: None, qos, raw=True)
print('ready', flush=True)
try:
    rclpy.spin(node)
except (KeyboardInterrupt, ExternalShutdownException):
    pass
'''


def start_reader(domain_id: int, nodes: dict) -> subprocess.Popen:
    """A process reading every topic of :func:`outputs` as its publisher sends it, once all have matched."""
    topics = outputs(nodes)
    args = [a for topic, mtype, qos in topics
            for a in (topic, f'{mtype.__module__}:{mtype.__name__}', qos.reliability.name)]
    reader = subprocess.Popen([sys.executable, '-c', READER, str(domain_id), *args], stdout=subprocess.PIPE, text=True)
    if reader.stdout.readline().strip() != 'ready':
        raise SystemExit('the reader process did not start')
    publishers = {p.topic_name: p for node in nodes.values() for p in node.publishers}
    deadline = time.monotonic() + 30.0
    while any(publishers[t].get_subscription_count() < 1 for t, _, _ in topics):
        if time.monotonic() > deadline:
            reader.terminate()
            raise SystemExit('the reader process did not match every published topic within 30 s')
        time.sleep(0.05)
    return reader


def callbacks(nodes: dict) -> dict[str, list[tuple[str, callable]]]:
    """Input name -> the (figure, node callback) pairs it is fed to."""
    return {
        'imu/lower/data_raw': [('estimator', nodes['estimator']._on_imu),
                               ('estimator_mahony', nodes['estimator_mahony']._on_imu)],
        'gimbal/joint_states': [('encoders', nodes['encoders']._on_joints)],
        'attitude/setpoint': [('controller', nodes['controller']._on_setpoint)],
        'attitude': [('controller', nodes['controller']._on_attitude)],
        'valves/demand': [('planner', nodes['planner']._on_demand)],
    }


def measure(nodes: dict, inputs, span_ns: int, repeats: int = REPEATS,
            profile: str | None = None, sort: str = 'cumulative') -> dict[str, np.ndarray]:
    """CPU seconds per step of each node (passes after the first), keyed by figure name."""
    routes = callbacks(nodes)
    steps: dict[str, dict[int, int]] = {name: {} for name in nodes}
    profiler = cProfile.Profile() if profile else None
    clock = time.thread_time_ns
    for k, name, msg in passes(inputs, span_ns, repeats):
        step = header_ns(msg.header) // PERIOD_NS
        for figure, cb in routes[name]:
            if profiler is not None and figure == profile and k > 0:
                profiler.enable()
                cb(msg)
                profiler.disable()
                continue
            t0 = clock()
            cb(msg)
            t1 = clock()
            if k > 0:
                per_step = steps[figure]
                per_step[step] = per_step.get(step, 0) + (t1 - t0)
    if profiler is not None:
        pstats.Stats(profiler).sort_stats(sort).print_stats(40)
    return {figure: np.fromiter(s.values(), float) / NS_PER_S for figure, s in steps.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--profile', choices=['estimator', 'estimator_mahony', 'encoders', 'controller',
                                              'planner'], help="print a cProfile of this node's callbacks")
    parser.add_argument('--sort', default='cumulative', help='cProfile order (cumulative, tottime)')
    parser.add_argument('--repeats', type=int, default=REPEATS, help='passes over the bag (first: warm-up)')
    parser.add_argument('--reader', choices=['none', 'process'], default='none',
                        help='process: each published topic read by another process, as in the graph')
    args = parser.parse_args()
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    inputs, span_ns = load_inputs(BAG)
    ctx = Context()
    domain_id = next_domain_id()      # a domain of its own, like the tests
    rclpy.init(context=ctx, domain_id=domain_id)
    reader = None
    try:
        nodes = build_nodes(ctx)
        if args.reader == 'process':
            reader = start_reader(domain_id, nodes)
        times = measure(nodes, inputs, span_ns, args.repeats, args.profile, args.sort)
        published = nodes['planner'].counts['commands']
        for node in nodes.values():
            node.destroy_node()
    finally:
        ctx.try_shutdown()
        if reader is not None:
            reader.terminate()
            reader.wait()
    if args.profile:
        return
    if not published:
        raise SystemExit('the planner published no command: the inputs did not reach it')
    suffix = '_with_reader_process' if reader is not None else ''
    for figure, t in times.items():
        print(f'{figure}_step{suffix}_p50: {np.percentile(t, 50) * 1e3:.4f} ms')
        print(f'{figure}_step{suffix}_p99: {np.percentile(t, 99) * 1e3:.4f} ms')
    print(f'node_compute_steps: {min(len(t) for t in times.values())} steps')


if __name__ == '__main__':
    main()
