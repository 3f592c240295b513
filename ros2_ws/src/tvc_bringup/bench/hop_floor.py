"""The floor under the graph figures: one rclpy hop, between two processes and within one.

A probe publishes ``sensor_msgs/Imu`` (what the plant and the DAQ bridge stream)
on ``ping``; an echo republishes each message on ``pong`` from its subscription
callback, exactly as each node of the graph forwards the message it answers.
Half the round trip is one hop: DDS transport plus an executor wake-up,
deserialization, the callback and serialization.  Both ends spin as the nodes
do (:func:`tvc_runtime.runner.make_executor`: the EventsExecutor unless
``TVC_EXECUTOR`` says otherwise, in a ``spin_once`` loop).

* Between processes (the echo is this file run with ``--echo``): on Fast DDS's
  default transports (shared memory between local processes) and on UDPv4 only,
  the transport the README recommends when nodes may be killed and restarted.
* Within one process (``tvc_bringup composed``): echo and probe are two nodes of
  one context on one executor; the probe publishes the next ping from its pong
  callback, so each round trip is two hops the executor serves back to back.

Reliable QoS, depth 10, localhost discovery, each measurement on a DDS domain of its own reserved
against other processes (:func:`tvc_testing.fixtures.next_domain_id`).
"""
import os
import subprocess
import sys
import time
from typing import Callable

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.node import Node
from sensor_msgs.msg import Imu

from tvc_runtime.runner import make_executor
from tvc_testing.fixtures import next_domain_id

ROUND_TRIPS = 2000
WARM_UP = 100
LOST = 2.0        # s without the pong: the round trip is left out (a loaded machine's stall, not a hop)


def echo() -> None:
    """The echo process: ``pong`` <- every ``ping``, until SIGTERM."""
    rclpy.init()
    node = Node('hop_echo')
    pub = node.create_publisher(Imu, 'pong', 10)
    node.create_subscription(Imu, 'ping', pub.publish, 10)
    ex = make_executor()
    ex.add_node(node)
    try:
        while rclpy.ok():
            ex.spin_once(timeout_sec=0.05)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass


def between_processes(domain: int, transports: str | None) -> np.ndarray:
    """One-hop latencies between two processes, s (``transports``: FASTDDS_BUILTIN_TRANSPORTS, None the default)."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    saved = os.environ.pop('FASTDDS_BUILTIN_TRANSPORTS', None)
    if transports is not None:
        env['FASTDDS_BUILTIN_TRANSPORTS'] = os.environ['FASTDDS_BUILTIN_TRANSPORTS'] = transports
    else:
        env.pop('FASTDDS_BUILTIN_TRANSPORTS', None)
    proc = subprocess.Popen([sys.executable, __file__, '--echo'], env=env)
    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain)     # the participant reads the transports now
    node = Node('hop_probe', context=ctx)
    ex = make_executor(context=ctx)
    ex.add_node(node)
    got = {}          # ping number -> pong arrival, s
    node.create_subscription(Imu, 'pong', lambda m: got.setdefault(m.header.stamp.nanosec, time.perf_counter()),
                             10)
    pub = node.create_publisher(Imu, 'ping', 10)
    try:
        deadline = time.monotonic() + 30.0
        while (pub.get_subscription_count() == 0 or node.count_publishers('pong') == 0) \
                and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
        rtt = []
        msg = Imu()
        for k in range(WARM_UP + ROUND_TRIPS):
            msg.header.stamp.nanosec = k
            sent = time.perf_counter()
            pub.publish(msg)
            while k not in got and time.perf_counter() - sent < LOST:
                ex.spin_once(timeout_sec=0.1)
            if k >= WARM_UP and k in got:
                rtt.append(got[k] - sent)
        return np.asarray(rtt) / 2.0
    finally:
        proc.terminate()
        proc.wait(timeout=10)
        ex.shutdown()
        node.destroy_node()
        ctx.try_shutdown()
        if saved is None:
            os.environ.pop('FASTDDS_BUILTIN_TRANSPORTS', None)
        else:
            os.environ['FASTDDS_BUILTIN_TRANSPORTS'] = saved


def within_process(domain: int) -> np.ndarray:
    """One-hop latencies between two nodes of one context on one executor, s."""
    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain)
    a, b = Node('hop_probe', context=ctx), Node('hop_echo', context=ctx)
    pong = b.create_publisher(Imu, 'pong', 10)
    b.create_subscription(Imu, 'ping', pong.publish, 10)
    ping = a.create_publisher(Imu, 'ping', 10)
    rtt, msg, sent = [], Imu(), [0.0]

    def on_pong(_):
        now = time.perf_counter()
        rtt.append(now - sent[0])
        if len(rtt) < WARM_UP + ROUND_TRIPS:
            msg.header.stamp.nanosec = len(rtt)
            sent[0] = time.perf_counter()
            ping.publish(msg)
    a.create_subscription(Imu, 'pong', on_pong, 10)
    ex = make_executor(context=ctx)
    ex.add_node(a)
    ex.add_node(b)
    try:
        deadline = time.monotonic() + 30.0
        while (ping.get_subscription_count() == 0 or pong.get_subscription_count() == 0) \
                and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
        sent[0] = time.perf_counter()
        ping.publish(msg)
        deadline = time.monotonic() + 120.0
        while len(rtt) < WARM_UP + ROUND_TRIPS and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=1.0)
        return np.asarray(rtt[WARM_UP:]) / 2.0
    finally:
        ex.shutdown()
        a.destroy_node()
        b.destroy_node()
        ctx.try_shutdown()


def report(domain: Callable[[], int] = next_domain_id) -> dict[str, float]:
    """Print ``rclpy_hop{,_udp,_inprocess}_latency_p50/p99`` (ms); returns each prefix's p50, s.

    ``domain()`` gives the DDS domain of each measurement.
    """
    p50 = {}
    for prefix, hops in (('rclpy_hop', lambda: between_processes(domain(),
                                                                 os.environ.get('FASTDDS_BUILTIN_TRANSPORTS'))),
                         ('rclpy_hop_udp', lambda: between_processes(domain(), 'UDPv4')),
                         ('rclpy_hop_inprocess', lambda: within_process(domain()))):
        hop = hops()
        p50[prefix] = float(np.percentile(hop, 50))
        print(f'{prefix}_latency_p50: {p50[prefix] * 1e3:.3f} ms')
        print(f'{prefix}_latency_p99: {np.percentile(hop, 99) * 1e3:.3f} ms')
    return p50


if __name__ == '__main__':
    if '--echo' in sys.argv:
        echo()
    else:
        report()
