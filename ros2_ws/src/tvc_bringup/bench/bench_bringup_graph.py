"""Whole-graph figures against their floor: lock-step step time, wakes and compute per node, real-time latency.

Runs the simulation graph (homokinetic, load 1, circle, P controller,
complementary filter) as separate processes, as `tvc_bringup graph` does, and
composed in one process (`tvc_bringup composed`), observed by an in-process
LatencyProbe on a private DDS domain.  The executor is the nodes' own
(:mod:`tvc_runtime.runner`; ``TVC_EXECUTOR=single`` measures the standard one).

The floor, in the same run: first the hop (:mod:`hop_floor`: between
processes on shared memory and UDPv4, and within one process), then a lock-step
run with every node's callbacks timed (:mod:`tvc_runtime.callback_stats`,
thread CPU time).  A lock-step step's critical path is four hops, plant ->
estimator -> controller -> planner -> plant (the trajectory publishes each
setpoint a period ahead, the rig markers are off the loop).  As processes, the
compute on it is the callback of each of those nodes that answers its input
(``*_lockstep_critical_compute``, the sum of their CPU p50; the plant's callback
deserialises its command itself, :mod:`tvc_runtime.checked_input`, where the
executor does it for the other three, about 0.03 ms); composed, one
thread runs every callback of every node in it, so it is all of them
(``*_lockstep_all_compute``, CPU per step).  The floor is ``4 x hop p50`` plus
that compute, and ``*_lockstep_floor_ratio`` the measured step time over it.
``*_<node>_wakes_per_step`` counts every callback of the node (its /clock
time source, timers) per step; ``*_executor_cpu_per_step`` is the CPU time of
the spinning thread outside the callbacks, ``*_middleware_cpu_per_step`` that
of the process's other (DDS) threads, each per step over the whole run (the
start handshake's wait and the shutdown included); ``*_lockstep_cpu_per_step``
the CPU of every node process per step, and ``*_lockstep_cores_floor`` that
spread over the machine's cores (no step can be shorter, whatever the
hops); ``*_lockstep_waits_per_step`` and ``*_lockstep_preemptions_per_step``
the node processes' voluntary and involuntary context switches per step;
``*_gc_pause_max`` the longest pass of the cyclic garbage collector in any node
process during it.  The graph's plant holds its CPU wake-up latency request
(``cpu_latency``, :mod:`tvc_runtime.cpu_latency`) in every run, and the hop
is measured under the same request (``graph_cpu_latency_request_held``: 0
when this user may not open the device, for the hop and the graph alike).

Real time: the latency and jitter figures are the graph's steady state, the
arrivals after :data:`REALTIME_WARM_UP` s; the first seconds are printed apart
(``*_realtime_startup_period_jitter_max``): while the nodes' participants
discover each other, a plant's publish can block in Fast DDS for a hundred
milliseconds or more (seen in its stack, ``rclpy.publisher.publish``, no
garbage collection in the process then), which says nothing of the loop.
Every run takes a DDS domain reserved against other processes
(:func:`tvc_testing.fixtures.next_domain_id`), so that two benches or a test
run side by side never join each other's graph.
"""
import os
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import rclpy
from rclpy.context import Context

from tvc_bringup import process_stats
from tvc_bringup.ament import share_directory
from tvc_bringup.graph import CPU_LATENCY_US, SOURCE_INPUT, NodeSpec, simulation_graph
from tvc_bringup.latency_probe_node import LatencyProbe
from tvc_bringup.launcher import Graph, parse_launch_arguments
from tvc_runtime import callback_stats
from tvc_runtime.cpu_latency import CpuLatencyRequest
from tvc_runtime.runner import make_executor
from tvc_testing.fixtures import next_domain_id

sys.path.insert(0, str(Path(__file__).resolve().parent))
import hop_floor  # noqa: E402

DOMAIN = None                   # None: a domain reserved for each run (next_domain_id)
REALTIME_WARM_UP = 6.0          # wall s of a real-time run before its arrivals count (start-up, discovery)
REALTIME_SECONDS = 10.0         # wall s measured after it
# the node of each hop of a lock-step step and the input its answering callback takes
CRITICAL_PATH = (('plant', 'valves/command'), ('estimator', SOURCE_INPUT['estimator']),
                 ('controller', 'attitude'), ('planner', 'valves/demand'))


def awaiting_probe(args: list[str]) -> list[str]:
    """``args`` with a lock-step plant that also waits for the probe's ``/clock`` subscription.

    The start handshake waits for the graph's own subscribers only; a run of a few wall
    seconds could end before the probe's participant had discovered the plant's, and the
    probe would have no step time to give.
    """
    plant = next(n for n in simulation_graph(parse_launch_arguments(args), share_directory) if n.name == 'plant')
    if 'start_clock_subscribers' not in plant.parameters:       # real time: no start handshake
        return list(args)
    return [*args, f'plant.start_clock_subscribers:={plant.parameters["start_clock_subscribers"] + 1}']


def run(args, wall_limit, sample_after=None, composed=False, stats_dir=None, latency_after=None):
    """Run a graph for at most ``wall_limit`` s with a latency probe; returns (probe, per-node stats).

    ``sample_after``: wall s after which each process's CPU and memory are sampled;
    ``latency_after``: wall s after which the probe's arrivals start afresh (discovery and
    calibration left out of its latencies; the sensor intervals before it are kept as
    ``probe.warm_up_intervals``).
    """
    domain = next_domain_id() if DOMAIN is None else DOMAIN
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    if stats_dir is not None:
        env[callback_stats.ENV] = str(stats_dir)
    args = awaiting_probe(args)
    opts = parse_launch_arguments(args)
    specs = ([NodeSpec('tvc_bringup', 'composed', 'composed', arguments=list(args), required=True)] if composed
             else simulation_graph(opts, share_directory))
    graph = Graph(specs, opts.namespace, env=env, echo=lambda line: None)
    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain)
    probe = LatencyProbe(namespace=opts.namespace, context=ctx)
    probe.warm_up_intervals = np.empty(0)
    ex = make_executor(context=ctx)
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
            if latency_after is not None and time.monotonic() - t0 > latency_after:
                probe.warm_up_intervals = probe.sensor_intervals()
                probe.sensor_arrival.clear()
                probe.command_arrival.clear()
                latency_after = None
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


def node_calls(stats_dir) -> tuple[dict[str, dict[str, np.ndarray]], dict[str, tuple[float, float]],
                                   dict[str, int], dict[int, dict]]:
    """``{node base name: {callback label: CPU s per call}}``, ``{node: (spinning thread, process) CPU s}``,
    ``{node: process id}`` and ``{process id: {"cpu": s, "gc": [pause s, ...], "switches": [voluntary,
    involuntary]}}`` (one entry a process, several nodes of the composed one sharing it)."""
    stats = {node.rsplit('/', 1)[-1]: s for node, s in callback_stats.load(stats_dir).items()}
    processes = {s['pid']: {'cpu': s['process_cpu'], 'gc': [t for p in s['gc'].values() for t in p],
                            'switches': s['switches']} for s in stats.values()}
    return ({node: {label: np.asarray(t) for label, t in s['calls'].items()} for node, s in stats.items()},
            {node: (s['thread_cpu'], s['process_cpu']) for node, s in stats.items()},
            {node: s['pid'] for node, s in stats.items()}, processes)


def handler(calls: dict[str, np.ndarray], topic: str) -> np.ndarray:
    """The CPU times of the subscription callback on ``topic`` (empty if the node has none)."""
    found = [t for label, t in calls.items() if label.startswith('sub ') and label.endswith('/' + topic)]
    return found[0] if found else np.empty(0)


def report(prefix, composed, hop_p50):
    # a run of a few wall seconds, so that the probe's discovery of the plant is a small part of it
    duration = 30.0 if composed else 10.0
    with tempfile.TemporaryDirectory() as stats_dir:
        probe, _ = run(['mode:=lockstep', f'duration:={duration}'], wall_limit=120.0, composed=composed,
                       stats_dir=stats_dir)
        calls, cpu_totals, pids, processes = node_calls(stats_dir)
    step = probe.step_time()
    print(f'{prefix}_lockstep_rtf: {probe.real_time_factor():.1f} x')
    print(f'{prefix}_lockstep_step_time: {step * 1e3:.3f} ms')
    steps = handler(calls.get('plant', {}), 'valves/command').size
    compute = [handler(calls.get(node, {}), topic) for node, topic in CRITICAL_PATH]
    if not steps or not all(t.size for t in compute):
        raise SystemExit(f'{prefix}: no callback stats of the critical path: {sorted(calls)}')
    total = 0.0        # every callback's CPU (composed: of the plant's process)
    for node in sorted(calls):
        n = sum(t.size for t in calls[node].values())
        cpu = sum(t.sum() for t in calls[node].values()) / steps
        shared = composed and pids[node] == pids['plant']
        total += cpu if shared or not composed else 0.0
        print(f'{prefix}_{node}_wakes_per_step: {n / steps:.2f} 1')
        print(f'{prefix}_{node}_callback_cpu_per_step: {cpu * 1e3:.3f} ms')
        if not shared:     # one node a process: what its executor and DDS threads add to the callbacks
            thread, process = cpu_totals[node]
            print(f'{prefix}_{node}_executor_cpu_per_step: {(thread / steps - cpu) * 1e3:.3f} ms')
            print(f'{prefix}_{node}_middleware_cpu_per_step: {(process - thread) / steps * 1e3:.3f} ms')
    if composed:
        thread, process = cpu_totals['plant']
        print(f'{prefix}_executor_cpu_per_step: {(thread / steps - total) * 1e3:.3f} ms')
        print(f'{prefix}_middleware_cpu_per_step: {(process - thread) / steps * 1e3:.3f} ms')
    for (node, _), t in zip(CRITICAL_PATH, compute):
        print(f'{prefix}_{node}_step_compute_p50: {np.percentile(t, 50) * 1e3:.3f} ms')
    critical = sum(float(np.percentile(t, 50)) for t in compute)
    print(f'{prefix}_lockstep_critical_compute: {critical * 1e3:.3f} ms')
    print(f'{prefix}_lockstep_all_compute: {total * 1e3:.3f} ms')
    floor = len(CRITICAL_PATH) * hop_p50 + (total if composed else critical)
    print(f'{prefix}_lockstep_floor: {floor * 1e3:.3f} ms')
    print(f'{prefix}_lockstep_floor_ratio: {step / floor:.2f} x')
    # what the cores allow: every node process's CPU per step spread over all of them
    cpu = sum(p['cpu'] for p in processes.values()) / steps
    print(f'{prefix}_lockstep_cpu_per_step: {cpu * 1e3:.3f} ms')
    print(f'{prefix}_lockstep_cores_floor: {cpu / os.cpu_count() * 1e3:.3f} ms')
    print(f'{prefix}_lockstep_waits_per_step: {sum(p["switches"][0] for p in processes.values()) / steps:.1f} 1')
    print(f'{prefix}_lockstep_preemptions_per_step: {sum(p["switches"][1] for p in processes.values()) / steps:.2f} 1')
    gc_pauses = np.asarray([t for p in processes.values() for t in p['gc']])
    print(f'{prefix}_gc_collections: {gc_pauses.size} 1')
    print(f'{prefix}_gc_pause_max: {gc_pauses.max(initial=0.0) * 1e3:.3f} ms')

    probe, stats = run(['mode:=realtime', 'duration:=0'], wall_limit=REALTIME_WARM_UP + REALTIME_SECONDS,
                       sample_after=REALTIME_WARM_UP, composed=composed, latency_after=REALTIME_WARM_UP)
    lat = probe.latencies()
    if lat.size:
        print(f'{prefix}_realtime_latency_p50: {np.percentile(lat, 50) * 1e3:.3f} ms')
        print(f'{prefix}_realtime_latency_p99: {np.percentile(lat, 99) * 1e3:.3f} ms')
    iv = probe.sensor_intervals()
    if iv.size:
        print(f'{prefix}_realtime_period_jitter_std: {np.std(iv) * 1e3:.3f} ms')
        print(f'{prefix}_realtime_period_jitter_max: {np.max(np.abs(iv - 0.02)) * 1e3:.3f} ms')
    if probe.warm_up_intervals.size:
        print(f'{prefix}_realtime_startup_period_jitter_max: '
              f'{np.max(np.abs(probe.warm_up_intervals - 0.02)) * 1e3:.3f} ms')
    for name, (cpu, rss) in stats.items():
        print(f'{prefix}_node_{name}_cpu: {cpu * 100:.1f} %')
        print(f'{prefix}_node_{name}_rss: {rss / 2**20:.1f} MiB')


def main():
    # the hop floor in the graph's conditions: its plant holds this request through every run below
    with CpuLatencyRequest(CPU_LATENCY_US) as request:
        print(f'graph_cpu_latency_request_held: {int(request.held)} bool', flush=True)
        hop = hop_floor.report()
    report('graph', composed=False, hop_p50=hop['rclpy_hop'])
    report('graph_composed', composed=True, hop_p50=hop['rclpy_hop_inprocess'])


if __name__ == '__main__':
    main()
