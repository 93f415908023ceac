"""``softgrasp dataset baseline`` on scikit-learn reports the figures of the numpy Newton solver it
replaced (same objective: summed log-loss + ``l2 * n / 2`` squared weights, unpenalised bias)."""

from __future__ import annotations

import pathlib

import pytest

pytest.importorskip("sklearn")

from softgrasp_gym.datasets.baselines import leakage_baseline, slip_baseline  # noqa: E402
from softgrasp_gym.datasets.segment import segment  # noqa: E402
from softgrasp_gym.datasets.storage import load_dataset  # noqa: E402

DATA = pathlib.Path(__file__).parent / "data"

#: held-out accuracies and majority rates over the 5 trial splits, from the numpy solver (commit 6566356)
NUMPY_FIGURES = {
    "arapi2020": ([0.9523809523809523, 0.8941798941798942, 0.9312169312169312, 0.8941798941798942, 0.9417989417989417],
                  [0.6666666666666666, 0.5978835978835979, 0.5608465608465608, 0.6455026455026455, 0.6137566137566137],
                  0.9285714285714286),
    "averta2021": ([0.8818181818181818, 0.9409090909090909, 0.9863636363636363, 0.9363636363636364, 0.9727272727272728],
                   [0.8590909090909091, 0.7272727272727273, 0.5227272727272727, 0.7863636363636364, 0.75],
                   0.5806451612903226),
}  # fmt: skip


@pytest.mark.parametrize("name", sorted(NUMPY_FIGURES))
def test_slip_baseline_keeps_the_numpy_figures(name):
    accuracies, majority, balanced = NUMPY_FIGURES[name]
    result = slip_baseline(load_dataset(DATA / f"sample_{name}.h5"), test_fraction=0.3, seed=0, repeats=5)
    assert result.split_accuracies == pytest.approx(accuracies, abs=1e-12)
    assert result.split_majority_rates == pytest.approx(majority, abs=1e-12)
    assert result.balanced_accuracy == pytest.approx(balanced, abs=1e-12)


def test_leakage_logistic_keeps_the_numpy_figures():
    """The 3-class case: the paper's segmentation leaks the label through the length."""
    segs = segment(load_dataset(DATA / "sample_arapi2020.h5"), 0.0, mode="paper")
    result = leakage_baseline(segs, n_splits=10)
    expected = {"majority": 0.4, "nearest_centroid": 0.8, "logistic": 0.9, "knn5": 0.8}
    assert result.accuracy == pytest.approx(expected, abs=1e-12)
