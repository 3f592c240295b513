"""A paired A/B comparison of the real-time sensor-to-command latency, with its own A/A noise.

Two variants of the real-time simulation graph (A the reference, B the one
with something added beside the loop) run in many short rounds, one run of
each per round, in the alternating order A B, B A, A B, ... so that neither
variant is always first after the other and slow drifts of the machine's load
fall on both alike.  Each run is a fresh graph (:func:`graph_latencies`, the
same process ordering every time) sampled after a warm-up.

Per run the latency's p50 and p99 are taken; per round the difference B - A
(the runs of a round are adjacent in time).  The reported effect is the median
of those paired differences with a distribution-free confidence interval from
the sign test (:func:`median_ci`: order statistics of the differences, exact
coverage of at least ``level``).  The noise is the same statistic between
successive A runs (A/A: ``A[i+1] - A[i]``, which share a run each, so their
interval is indicative only) and the median of its absolute value: what two
runs of one variant differ by on this machine now.  An effect is beyond noise
(``*_beyond_noise``) when its interval leaves out zero and its median exceeds
that A/A median absolute difference; the A/A interval shows how wide a null
effect looks (one that leaves out zero says the load drifted during the run).
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
from tvc_testing.fixtures import next_domain_id

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_bringup_graph as graph_bench  # noqa: E402  (its graph run with the latency probe)

ROUNDS = 10             # 10 paired differences: the sign-test interval drops the extreme one at each end
SECONDS = 14.0          # wall s sampled per run (20 runs: about 7 min with warm-up, start and stop)
WARM_UP = 4.0           # wall s after start before sampling (discovery, the plant's calibration)
FIXED_DOMAINS = range(74, 98)   # the fixed DDS domains of the other benches (bench_bringup_graph's 77 among them)


def reserve_domain() -> int:
    """A DDS domain for this process's graphs: reserved against concurrent tests, none of the benches' fixed ones.

    A second graph on the same domain (another bench run beside this one) would
    double the probe's sensor sets and mix its latencies.
    """
    while (domain := next_domain_id()) in FIXED_DOMAINS:
        pass
    return domain


def order(rounds: int) -> list[tuple[int, str]]:
    """``(round, variant)`` in run order: A B, B A, A B, ..."""
    return [(i, v) for i in range(rounds) for v in (('A', 'B') if i % 2 == 0 else ('B', 'A'))]


def median_ci(d, level: float = 0.95) -> tuple[float, float, float, float]:
    """Median of ``d`` and the sign test's confidence interval for it.

    The interval ``[d_(k), d_(n+1-k)]`` (order statistics, 1-based) holds the
    population median with probability ``1 - 2 P(X < k)``, ``X ~ Bin(n, 1/2)``,
    whatever the distribution; ``k`` is the largest that keeps that at least
    ``level`` (at least 1: with fewer than 6 values the interval is the range and
    its coverage below 95 %).

    Returns
    -------
    tuple of float
        Median, interval's low and high end, and the interval's exact coverage.
    """
    d = np.sort(np.asarray(d, float))
    n = d.size
    if n == 0:
        return (math.nan,) * 4
    tail = [math.comb(n, j) / 2.0 ** n for j in range(n + 1)]    # P(X = j)
    k = 1
    while k + 1 <= (n + 1) // 2 and 1.0 - 2.0 * sum(tail[:k + 1]) >= level:
        k += 1
    coverage = 1.0 - 2.0 * sum(tail[:k])
    return float(np.median(d)), float(d[k - 1]), float(d[n - k]), coverage


@dataclass
class PairedResult:
    """Per-run latency percentiles of both variants, in run order within each round.

    Attributes
    ----------
    a, b : ndarray, shape (rounds, 2)
        p50 and p99 of each round's A and B run, s (NaN for a run without samples).
    counts : ndarray, shape (rounds, 2)
        Latency samples of each round's A and B run.
    """

    a: np.ndarray
    b: np.ndarray
    counts: np.ndarray

    def added(self, column: int):
        """Median B - A of the rounds' percentile ``column`` (0: p50, 1: p99) and its sign-test CI."""
        d = self.b[:, column] - self.a[:, column]
        return median_ci(d[np.isfinite(d)])

    def aa(self, column: int) -> np.ndarray:
        """Differences of percentile ``column`` between successive A runs, ``A[i+1] - A[i]``, s."""
        d = np.diff(self.a[:, column])
        return d[np.isfinite(d)]

    def noise(self, column: int):
        """Median of the A/A differences and its sign-test CI (indicative: successive differences share runs)."""
        return median_ci(self.aa(column))


def beyond_noise(median: float, low: float, high: float, noise: float) -> bool:
    """Whether a paired effect is measurable: its interval leaves out zero and it exceeds the A/A noise.

    ``noise`` is the median absolute difference between successive A runs: an
    interval that leaves out zero by less than that is the machine's drift between
    runs, not the variant (both s, or any one unit).
    """
    return (low > 0.0 or high < 0.0) and abs(median) > noise


def percentiles(lat: np.ndarray) -> tuple[float, float]:
    """p50 and p99 of latencies, s (NaN without samples)."""
    return (float(np.percentile(lat, 50)), float(np.percentile(lat, 99))) if lat.size else (math.nan, math.nan)


def paired(run_a: Callable[[int], np.ndarray], run_b: Callable[[int], np.ndarray], rounds: int = ROUNDS,
           log: Callable[[str], None] | None = None) -> PairedResult:
    """Run A and B ``rounds`` times each in the alternating order; ``run_x(round)`` returns its latencies, s."""
    graph_bench.DOMAIN = reserve_domain()
    a, b = np.full((rounds, 2), math.nan), np.full((rounds, 2), math.nan)
    counts = np.zeros((rounds, 2), int)
    for i, v in order(rounds):
        t0 = time.monotonic()
        lat = (run_a if v == 'A' else run_b)(i)
        (a if v == 'A' else b)[i] = percentiles(lat)
        counts[i, v == 'B'] = lat.size
        if log:
            p50, p99 = (a if v == 'A' else b)[i] * 1e3
            log(f'round {i} {v}: {lat.size} samples, p50 {p50:.3f} ms, p99 {p99:.3f} ms '
                f'({time.monotonic() - t0:.0f} s)')
    return PairedResult(a, b, counts)


def graph_latencies(args: list[str], seconds: float = SECONDS, warm_up: float = WARM_UP,
                    sample_after: float | None = None):
    """Sensor-to-command latencies (s) of the real-time simulation graph with ``args`` after ``warm_up``.

    Returns the latencies and ``bench_bringup_graph.run``'s per-process stats (CPU, RSS sampled
    after ``sample_after`` when given).
    """
    probe, stats = graph_bench.run(['mode:=realtime', 'duration:=0', *args], wall_limit=warm_up + seconds,
                                   latency_after=warm_up, sample_after=sample_after)
    return probe.latencies(), stats


def report(prefix: str, result: PairedResult, names: tuple[str, str] = ('off', 'on')) -> None:
    """Print the figures of a paired comparison as ``NAME: VALUE UNIT`` lines.

    ``<prefix>_<A>_latency_p50/p99``, ``<prefix>_<B>_latency_p50/p99``: median over the rounds
    of each run's percentile; ``<prefix>_added_latency_p50/p99_median`` with ``_ci95_low`` and
    ``_ci95_high``: the paired difference B - A, and ``_beyond_noise`` (:func:`beyond_noise`, 1 or
    0); ``<prefix>_noise_latency_p50/p99_median``, ``_ci95_low/_high`` and
    ``_abs_median``: the same between successive A runs (A/A); ``<prefix>_added_ci_coverage``:
    the sign-test interval's exact coverage.
    """
    for column, q in enumerate(('p50', 'p99')):
        for name, x in zip(names, (result.a, result.b)):
            print(f'{prefix}_{name}_latency_{q}: {np.nanmedian(x[:, column]) * 1e3:.3f} ms', flush=True)
        med, lo, hi, _ = result.added(column)
        aa = result.aa(column)
        noise = float(np.median(np.abs(aa))) if aa.size else math.nan
        print(f'{prefix}_added_latency_{q}_median: {med * 1e3:.3f} ms', flush=True)
        print(f'{prefix}_added_latency_{q}_ci95_low: {lo * 1e3:.3f} ms', flush=True)
        print(f'{prefix}_added_latency_{q}_ci95_high: {hi * 1e3:.3f} ms', flush=True)
        print(f'{prefix}_added_latency_{q}_beyond_noise: {int(beyond_noise(med, lo, hi, noise))} bool', flush=True)
        med, lo, hi, _ = result.noise(column)
        print(f'{prefix}_noise_latency_{q}_median: {med * 1e3:.3f} ms', flush=True)
        print(f'{prefix}_noise_latency_{q}_ci95_low: {lo * 1e3:.3f} ms', flush=True)
        print(f'{prefix}_noise_latency_{q}_ci95_high: {hi * 1e3:.3f} ms', flush=True)
        print(f'{prefix}_noise_latency_{q}_abs_median: {noise * 1e3:.3f} ms', flush=True)
    print(f'{prefix}_added_ci_coverage: {result.added(0)[3] * 100:.1f} %', flush=True)
    print(f'{prefix}_rounds: {result.a.shape[0]} count', flush=True)
    print(f'{prefix}_samples_per_run: {int(np.median(result.counts))} count', flush=True)
