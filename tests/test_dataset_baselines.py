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

#: held-out accuracies and majority rates over the 5 trial splits, and the balanced accuracy:
#: the numpy solver of commit 6566356 run on the schema-3 samples (tests/data/README.md)
NUMPY_FIGURES = {
    "arapi2020": ([0.9490740740740741, 0.9768518518518519, 0.9490740740740741, 0.9629629629629629, 0.9675925925925926],
                  [0.8425925925925926, 0.8333333333333334, 0.8564814814814815, 0.8009259259259259, 0.8611111111111112],
                  0.8382352941176471),
    "averta2021": ([0.9454545454545454, 0.9545454545454546, 0.9681818181818181, 0.9818181818181818, 0.9318181818181818],
                   [0.7, 0.7681818181818182, 0.85, 0.7954545454545454, 0.8363636363636363],
                   0.9090909090909092),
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
    expected = {"majority": 0.5, "nearest_centroid": 0.8, "logistic": 0.825, "knn5": 0.825}
    assert result.accuracy == pytest.approx(expected, abs=1e-12)
