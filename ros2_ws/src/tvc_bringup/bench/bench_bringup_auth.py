"""The cost of the authenticated chain (issue 12, item 4).

Figures (``NAME: VALUE UNIT``):

* ``auth_sign_<msg>`` / ``auth_verify_<msg>``: CPU time (``time.thread_time_ns``,
  median of 3000) of signing one message (canonical encoding, counter,
  HMAC-SHA256) and of verifying it (encoding, tag, freshness), for the three
  authenticated types; ``auth_chain_cpu``: the sum over the chain (attitude,
  demand and command each signed once and verified once).
* ``auth_off_realtime_latency_p50/p99`` and ``auth_on_realtime_latency_p50/p99``:
  sensor-to-command latency of the real-time simulation graph (plant, estimator,
  trajectory, controller, planner as processes; :class:`LatencyProbe`, through
  ``bench_bringup_graph.run``), with
  authentication off and on (keys made in a temporary directory), alternated
  ROUNDS times within this one run (each first in turn) so that both see the same machine load;
  ``auth_added_realtime_latency_p99``: on minus off (the goal: at most 0.1 ms;
  on a loaded machine the wall-clock difference is noise around the CPU cost above).
"""

from __future__ import annotations

import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_bringup_graph as graph_bench  # noqa: E402  (its graph run with the latency probe)

ROUNDS = 2
SECONDS = 10.0        # wall s sampled per run
WARM_UP = 4.0         # wall s after start before sampling (discovery, calibration)


def _cpu_us(fn, n: int = 3000) -> float:
    samples = []
    for _ in range(n):
        t0 = time.thread_time_ns()
        fn()
        samples.append(time.thread_time_ns() - t0)
    return statistics.median(samples) * 1e-3


def message_costs(key_dir: str) -> float:
    """Print the sign and verify costs; return their sum over the chain, us."""
    import rclpy.logging
    from tvc_interfaces.msg import Attitude, SpoolProfile, ValveCommand, ValveDemand
    from tvc_runtime.message_auth import MessageSigner, MessageVerifier

    class _Node:
        def get_logger(self):
            return rclpy.logging.get_logger('bench')

    cmd = ValveCommand(valves=[SpoolProfile(durations=[0.01, 0.005, 0.005], accelerations=[3.0, 0.0, -3.0])
                               for _ in range(2)])
    total = 0.0
    for name, msg, sender in (('attitude', Attitude(), 'estimator'), ('demand', ValveDemand(reason='ok'),
                                                                      'controller'), ('command', cmd, 'planner')):
        values = {'auth.key_dir': key_dir, 'auth.sender': sender, 'auth.accept': sender, 'auth.window': 5.0}
        signer, verifier = MessageSigner(values, type(msg)), MessageVerifier(_Node(), values, type(msg), name)
        sign = _cpu_us(lambda: signer.sign(msg))
        signed = []

        def fresh():
            signer.sign(msg)
            signed.append(verifier.accept(msg))
        both = _cpu_us(fresh)
        assert all(signed)
        verify = both - sign
        print(f'auth_sign_{name}: {sign:.1f} us', flush=True)
        print(f'auth_verify_{name}: {verify:.1f} us', flush=True)
        total += sign + verify
    print(f'auth_chain_cpu: {total:.1f} us', flush=True)
    return total


def _latencies(args: list[str]) -> np.ndarray:
    """Sensor-to-command latencies (s) of the real-time simulation graph with ``args``, after WARM_UP."""
    probe, _ = graph_bench.run(['mode:=realtime', 'duration:=0', *args], wall_limit=WARM_UP + SECONDS,
                               latency_after=WARM_UP)
    return probe.latencies()


def main() -> None:
    from tvc_runtime.authentication import create_keys
    with tempfile.TemporaryDirectory() as tmp:
        key_dir = os.path.join(tmp, 'keys')
        create_keys(key_dir)
        message_costs(key_dir)
        runs = {'off': [], 'on': []}
        args = {'off': ['auth:=off'], 'on': ['auth:=on', f'key_dir:={key_dir}']}
        for i in range(ROUNDS):                     # off first, then on first: no order effect
            for k in (('off', 'on') if i % 2 == 0 else ('on', 'off')):
                runs[k].append(_latencies(args[k]))
    p99 = {}
    for k, parts in runs.items():
        lat = np.concatenate(parts) * 1e3
        if lat.size == 0:
            print(f'auth_{k}_realtime_commands: 0 count', flush=True)
            continue
        p99[k] = np.percentile(lat, 99)
        print(f'auth_{k}_realtime_latency_p50: {np.percentile(lat, 50):.3f} ms', flush=True)
        print(f'auth_{k}_realtime_latency_p99: {p99[k]:.3f} ms', flush=True)
        print(f'auth_{k}_realtime_commands: {lat.size} count', flush=True)
    if len(p99) == 2:
        print(f'auth_added_realtime_latency_p99: {p99["on"] - p99["off"]:.3f} ms', flush=True)


if __name__ == '__main__':
    main()
