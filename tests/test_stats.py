"""The leaderboard's intervals come from scipy.stats and equal the hand-written ones they replaced."""

from __future__ import annotations

import math

import numpy as np
import pytest

from softgrasp_gym.leaderboard import bootstrap_mean, wilson

pytest.importorskip("scipy")


def reference_wilson(successes: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The suite's hand-written Wilson interval before scipy (commit 6566356)."""
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == n else min(1.0, centre + half)
    return low, high


def reference_bootstrap(values: np.ndarray, seed: int, resamples: int = 10_000) -> tuple[float, float]:
    """The suite's hand-written percentile bootstrap before scipy (commit 6566356)."""
    rng = np.random.default_rng(seed)
    means = values[rng.integers(0, len(values), size=(resamples, len(values)))].mean(axis=1)
    low, high = np.percentile(means, [2.5, 97.5])
    return float(low), float(high)


def test_wilson_equals_the_hand_written_interval():
    worst = max(
        abs(a - b)
        for n in [*range(1, 31), 99, 100, 101, 137, 500]
        for k in range(n + 1)
        for a, b in zip(wilson(k, n), reference_wilson(k, n))
    )
    assert worst < 1e-9, worst
    # published figures (leaderboards/results/SlipHold-v0): 68 and 0 successes in 100 episodes
    assert wilson(68, 100) == pytest.approx((0.5833738138954762, 0.7633085267500092), abs=1e-12)
    for n in (1, 20, 100, 137):
        assert wilson(0, n)[0] == 0.0 and wilson(n, n)[1] == 1.0  # exact ends (the schema's bounds)
    assert wilson(0, 100)[1] == pytest.approx(0.03699349820698568, abs=1e-12)


@pytest.mark.parametrize("n", [2, 7, 50, 100])
def test_bootstrap_equals_the_hand_written_percentile_bootstrap(n):
    rng = np.random.default_rng(n)
    for values in (rng.normal(3.0, 1.0, size=n), rng.random(n) ** 3, (rng.random(n) < 0.3).astype(float)):
        seed = int(rng.integers(2**32))
        low, high = bootstrap_mean(values, seed)
        ref = reference_bootstrap(values, seed)
        assert abs(low - ref[0]) < 1e-9 and abs(high - ref[1]) < 1e-9, (low, high, ref)
    values = np.random.default_rng(0).normal(3.0, 1.0, size=50)
    assert bootstrap_mean(values, 1) == pytest.approx((2.876972223730711, 3.381252893103758), abs=1e-12)


def test_bootstrap_of_constant_and_single_values():
    assert bootstrap_mean(np.full(10, 0.25), 3) == (0.25, 0.25)
    assert bootstrap_mean(np.array([0.7]), 3) == (0.7, 0.7)
