"""The paired A/B latency harness of the benches (bench/paired_latency.py): run order and statistics."""

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import binom

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'bench'))
import paired_latency  # noqa: E402


def test_order_alternates_and_runs_each_variant_once_a_round():
    assert paired_latency.order(4) == [(0, 'A'), (0, 'B'), (1, 'B'), (1, 'A'), (2, 'A'), (2, 'B'), (3, 'B'), (3, 'A')]


@pytest.mark.parametrize('n', [6, 8, 12, 16])
def test_sign_interval_coverage_is_the_binomial_one_and_at_least_95_percent(n):
    med, lo, hi, coverage = paired_latency.median_ci(np.arange(n, dtype=float))
    k = int(lo) + 1                                   # the order statistics taken (1-based)
    assert hi == n - k and med == (n - 1) / 2
    assert coverage == pytest.approx(1 - 2 * binom.cdf(k - 1, n, 0.5), abs=1e-12)
    assert coverage >= 0.95
    assert 1 - 2 * binom.cdf(k, n, 0.5) < 0.95       # the narrowest interval that keeps 95 %


def test_sign_interval_holds_the_median_of_a_skewed_distribution():
    rng = np.random.default_rng(1)
    trials = [paired_latency.median_ci(rng.exponential(size=12)) for _ in range(2000)]
    hits = np.mean([lo <= np.log(2) <= hi for _, lo, hi, _ in trials])
    assert hits > trials[0][3] - 0.025        # exact coverage 96.1 %, 2000 trials: sd 0.4 %


def test_added_latency_and_noise_from_per_run_percentiles():
    a = np.array([[3.0, 9.0], [3.2, 9.5], [2.9, 8.0], [3.1, 12.0], [3.0, 9.0], [3.3, 9.1]]) * 1e-3
    result = paired_latency.PairedResult(a, a + [0.5e-3, 1e-3], np.full((6, 2), 100))
    assert result.added(0)[:3] == pytest.approx((0.5e-3, 0.5e-3, 0.5e-3))
    assert result.added(1)[:3] == pytest.approx((1e-3, 1e-3, 1e-3))
    np.testing.assert_allclose(result.aa(0), np.diff(a[:, 0]))
    assert result.noise(0)[0] == pytest.approx(np.median(np.diff(a[:, 0])))
    result.b[2, 0] = np.nan                          # a run without samples is left out
    assert result.added(0)[:3] == pytest.approx((0.5e-3, 0.5e-3, 0.5e-3))


def test_beyond_noise_needs_an_interval_without_zero_and_more_than_the_aa_noise():
    assert paired_latency.beyond_noise(1.0, 0.5, 1.5, 0.3)
    assert paired_latency.beyond_noise(-1.0, -1.5, -0.5, 0.3)           # a measurable reduction
    assert not paired_latency.beyond_noise(1.0, -0.1, 1.5, 0.3)          # the interval holds zero
    assert not paired_latency.beyond_noise(0.2, 0.1, 0.4, 0.3)           # within the run-to-run drift
    assert not paired_latency.beyond_noise(1.0, 0.5, 1.5, float('nan'))  # no A/A noise to judge by
