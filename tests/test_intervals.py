"""The closed-form Wilson interval against SciPy's."""

import math

import pytest

from softgrasp_gym.intervals import wilson


@pytest.mark.parametrize("k, n", [(0, 1), (0, 10), (3, 10), (10, 10), (3, 17), (57, 360), (87, 100), (1, 2)])
def test_wilson_matches_scipy_and_contains_the_rate(k, n):
    stats = pytest.importorskip("scipy.stats")
    ci = stats.binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    low, high = wilson(k, n)
    assert (low, high) == pytest.approx((ci.low, ci.high), abs=1e-12)
    assert 0.0 <= low <= k / n <= high <= 1.0


def test_wilson_of_no_trials_is_nan():
    assert all(math.isnan(x) for x in wilson(0, 0))
