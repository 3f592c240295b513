"""The cost of the authenticated chain (issue 12, item 4).

Figures (``NAME: VALUE UNIT``):

* ``auth_sign_<msg>`` / ``auth_verify_<msg>``: CPU time (``time.thread_time_ns``,
  median of 3000) of signing one message (canonical encoding, counter,
  HMAC-SHA256) and of verifying it (encoding, tag, freshness), for the three
  authenticated types; ``auth_chain_cpu``: the sum over the chain (attitude,
  demand and command each signed once and verified once).
* the real-time sensor-to-command latency of the simulation graph (plant,
  estimator, trajectory, controller, planner as processes; :class:`LatencyProbe`)
  with authentication off (A) and on (B, keys made in a temporary directory),
  as a paired comparison (:mod:`paired_latency`: its ``ROUNDS`` rounds of one run
  each, alternating order): ``auth_off/on_latency_p50/p99``,
  ``auth_added_latency_p50/p99_median`` with its ``_ci95_low/high`` and the
  A/A noise ``auth_noise_latency_*``.  The goal, at most 0.1 ms added to the
  p99, is shown when ``auth_added_latency_p99_ci95_high`` is at most 0.1 ms.  On
  a loaded machine the wall-clock difference is noise around the CPU cost above.

``python bench_bringup_auth.py [ROUNDS [SECONDS]]`` runs fewer or shorter rounds.
"""

from __future__ import annotations

import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import paired_latency  # noqa: E402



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


def main(rounds: int = paired_latency.ROUNDS, seconds: float = paired_latency.SECONDS) -> None:
    from tvc_runtime.authentication import create_keys
    with tempfile.TemporaryDirectory() as tmp:
        key_dir = os.path.join(tmp, 'keys')
        create_keys(key_dir)
        message_costs(key_dir)
        args = {'off': ['auth:=off'], 'on': ['auth:=on', f'key_dir:={key_dir}']}
        result = paired_latency.paired(
            *(lambda i, k=k: paired_latency.graph_latencies(args[k], seconds)[0] for k in ('off', 'on')),
            rounds=rounds, log=lambda line: print(line, file=sys.stderr, flush=True))
    paired_latency.report('auth', result, names=('off', 'on'))


if __name__ == '__main__':
    main(*(f(a) for f, a in zip((int, float), sys.argv[1:])))
