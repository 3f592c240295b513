"""Whole-graph figures: lock-step real-time factor, real-time latency and jitter, CPU and memory per node.

Runs the simulation graph (homokinetic, load 1, circle, P controller,
complementary filter) as separate processes, as `tvc_bringup graph` does, and
composed in one process (`tvc_bringup composed`, rclpy's EventsExecutor),
observed by an in-process LatencyProbe on a private DDS domain.
"""
import os
import threading
import time

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from tvc_bringup import process_stats
from tvc_bringup.ament import share_directory
from tvc_bringup.graph import NodeSpec, simulation_graph
from tvc_bringup.latency_probe_node import LatencyProbe
from tvc_bringup.launcher import Graph, parse_launch_arguments

DOMAIN = 77


def run(args, wall_limit, sample_after=None, composed=False):
    env = dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    opts = parse_launch_arguments(args)
    specs = ([NodeSpec('tvc_bringup', 'composed', 'composed', arguments=list(args), required=True)] if composed
             else simulation_graph(opts, share_directory))
    graph = Graph(specs, opts.namespace, env=env, echo=lambda line: None)
    ctx = Context()
    rclpy.init(context=ctx, domain_id=DOMAIN)
    probe = LatencyProbe(namespace=opts.namespace, context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(probe)
    stop = threading.Event()
    spinner = threading.Thread(target=lambda: [ex.spin_once(timeout_sec=0.05) for _ in iter(stop.is_set, True)])
    spinner.start()
    graph.start()
    t0 = time.monotonic()
    cpu0 = None
    stats = {}
    try:
        while time.monotonic() - t0 < wall_limit:
            if graph.wait(timeout=0.1) is not None:
                break
            if sample_after is not None and cpu0 is None and time.monotonic() - t0 > sample_after:
                cpu0 = ({n: process_stats.cpu_seconds(p.pid) for n, p in graph.procs.items()}, time.monotonic())
        if cpu0 is not None:
            dt = time.monotonic() - cpu0[1]
            for n, p in graph.procs.items():
                stats[n] = ((process_stats.cpu_seconds(p.pid) - cpu0[0][n]) / dt, process_stats.rss_bytes(p.pid))
    finally:
        graph.shutdown()
        stop.set()
        spinner.join()
        ex.shutdown()
        probe.destroy_node()
        ctx.try_shutdown()
    return probe, stats


def report(prefix, composed):
    # the RTF is taken between the first and the last /clock the probe sees: a run of a few wall
    # seconds, so that the probe's discovery of the plant is a small part of it
    duration = 30.0 if composed else 10.0
    probe, _ = run(['mode:=lockstep', f'duration:={duration}'], wall_limit=120.0, composed=composed)
    print(f'{prefix}_lockstep_rtf: {probe.real_time_factor():.1f} x')

    probe, stats = run(['mode:=realtime', 'duration:=0'], wall_limit=14.0, sample_after=4.0, composed=composed)
    lat = probe.latencies()
    if lat.size:
        print(f'{prefix}_realtime_latency_p50: {np.percentile(lat, 50) * 1e3:.3f} ms')
        print(f'{prefix}_realtime_latency_p99: {np.percentile(lat, 99) * 1e3:.3f} ms')
    iv = probe.sensor_intervals()
    if iv.size:
        print(f'{prefix}_realtime_period_jitter_std: {np.std(iv) * 1e3:.3f} ms')
        print(f'{prefix}_realtime_period_jitter_max: {np.max(np.abs(iv - 0.02)) * 1e3:.3f} ms')
    for name, (cpu, rss) in stats.items():
        print(f'{prefix}_node_{name}_cpu: {cpu * 100:.1f} %')
        print(f'{prefix}_node_{name}_rss: {rss / 2**20:.1f} MiB')


def main():
    report('graph', composed=False)
    report('graph_composed', composed=True)


if __name__ == '__main__':
    main()
