"""The floor under the graph figures: one rclpy hop between two processes on this machine.

A probe publishes ``sensor_msgs/Imu`` (what the plant and the DAQ bridge stream)
on ``ping``; an echo process, started from this file with ``--echo``, republishes
each message on ``pong`` from its subscription callback, exactly as each node of
the graph forwards the message it answers.  Half the round trip is one hop:
DDS transport plus an rclpy executor wake-up, deserialization, the callback and
serialization.  The real-time chain sensor -> estimator -> controller -> planner
-> command is three such hops, and a lock-step step is five (plant -> attitude
source -> controller -> planner -> plant, with the trajectory alongside), so the
graph's latency and real-time factor cannot beat 3x and 5x this figure.
Reliable QoS, depth 10, a private DDS domain, localhost discovery.  Measured on
Fast DDS's default transports (shared memory between local processes) and on
UDPv4 only (``rclpy_hop_udp_*``), the transport the README recommends when
nodes may be killed and restarted.
"""
import os
import subprocess
import sys
import time

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import Imu

DOMAIN = 78
ROUND_TRIPS = 2000
WARM_UP = 100


def echo() -> None:
    rclpy.init()
    node = Node('hop_echo')
    pub = node.create_publisher(Imu, 'pong', 10)
    node.create_subscription(Imu, 'ping', pub.publish, 10)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass


def main() -> None:
    default = os.environ.get('FASTDDS_BUILTIN_TRANSPORTS')
    for prefix, transports, domain in (('rclpy_hop', default, DOMAIN), ('rclpy_hop_udp', 'UDPv4', DOMAIN + 1)):
        if transports is None:
            os.environ.pop('FASTDDS_BUILTIN_TRANSPORTS', None)
        else:
            os.environ['FASTDDS_BUILTIN_TRANSPORTS'] = transports   # read when the participant is made
        measure(prefix, domain)


def measure(prefix: str, domain: int) -> None:
    """Print the one-hop latency percentiles as ``{prefix}_latency_p50/p99``."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    proc = subprocess.Popen([sys.executable, __file__, '--echo'], env=env)
    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = Node('hop_probe', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    got = []
    node.create_subscription(Imu, 'pong', lambda m: got.append(time.perf_counter()), 10)
    pub = node.create_publisher(Imu, 'ping', 10)
    try:
        deadline = time.monotonic() + 30.0
        while (pub.get_subscription_count() == 0 or node.count_publishers('pong') == 0) \
                and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
        rtt = []
        msg = Imu()
        for k in range(WARM_UP + ROUND_TRIPS):
            n = len(got)
            msg.header.stamp.nanosec = k
            sent = time.perf_counter()
            pub.publish(msg)
            while len(got) == n:
                ex.spin_once(timeout_sec=1.0)
            if k >= WARM_UP:
                rtt.append(got[-1] - sent)
        hop = np.asarray(rtt) / 2.0
        print(f'{prefix}_latency_p50: {np.percentile(hop, 50) * 1e3:.3f} ms')
        print(f'{prefix}_latency_p99: {np.percentile(hop, 99) * 1e3:.3f} ms')
    finally:
        proc.terminate()
        proc.wait(timeout=10)
        ex.shutdown()
        node.destroy_node()
        ctx.try_shutdown()


if __name__ == '__main__':
    echo() if '--echo' in sys.argv else main()
