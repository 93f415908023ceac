"""Non-neural baselines on a dataset: is the signal there, and is nothing else?

- :func:`slip_baseline`: windowed RMS and spectral-band features of the IMUs, one logistic
  regression (scikit-learn), per-window labels from ``Y`` (slipping from stable), split by trial.
- :func:`leakage_baseline`: classifiers that see only a segment's length, padding and
  position in its trial; on a leak-free segmentation they score at the majority-class rate.
  The nearest-centroid and k-NN rules are written here because their tie-breaking is part of
  the check (constant features must give the majority class, not the first index).

Needs scikit-learn (the ``train`` extra).
"""

from __future__ import annotations

import dataclasses

import numpy as np

try:
    from sklearn.linear_model import LogisticRegression
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
except ImportError as error:
    raise ImportError("the dataset baselines need scikit-learn: pip install 'softgrasp-gym[train]'") from error

from softgrasp_gym.datasets.segment import stratified_split
from softgrasp_gym.datasets.storage import SAMPLE_RATE, Dataset

BANDS = ((0.5, 3.0), (3.0, 8.0), (8.0, 15.0), (15.0, 35.0))  # Hz; 35 Hz is Nyquist at 70 Hz


# --------------------------------------------------------------------------- features


def window_starts(n_samples: int, window: int, hop: int) -> np.ndarray:
    return np.arange(0, n_samples - window + 1, hop)


def window_features(
    imu: np.ndarray, window: int = 35, hop: int = 17, bands=BANDS, sample_rate: float = SAMPLE_RATE
) -> np.ndarray:
    """Features of every window of one trial's ``(T, n_imu, 6)`` IMU stream.

    Per IMU channel: the mean (the glove's orientation in gravity, the gyro bias), the log
    RMS of the mean-removed signal, and the log power in each band of ``bands`` (Hann-windowed
    periodogram). Returns ``(n_windows, n_imu * 6 * (2 + len(bands)))`` float64.
    """
    starts = window_starts(len(imu), window, hop)
    x = imu.reshape(len(imu), -1).astype(np.float64)
    idx = starts[:, None] + np.arange(window)[None, :]
    w = x[idx]  # (n_windows, window, channels)
    mean = w.mean(axis=1)
    centred = w - mean[:, None, :]
    rms = np.sqrt((centred**2).mean(axis=1))
    taper = np.hanning(window)[None, :, None]
    power = np.abs(np.fft.rfft(centred * taper, axis=1)) ** 2
    freqs = np.fft.rfftfreq(window, 1.0 / sample_rate)
    nyquist = sample_rate / 2.0
    band_power = [
        power[:, (freqs >= lo) & ((freqs < hi) | ((hi >= nyquist) & (freqs <= hi))), :].sum(axis=1)
        for lo, hi in bands
    ]
    eps = 1e-9
    parts = [mean, np.log(rms + eps)] + [np.log(b + eps) for b in band_power]
    return np.concatenate(parts, axis=1)


def window_labels(y: np.ndarray, window: int = 35, hop: int = 17) -> np.ndarray:
    """Per-window label: 1 (slipping) when most of the window's samples have ``Y = 1``."""
    starts = window_starts(len(y), window, hop)
    idx = starts[:, None] + np.arange(window)[None, :]
    return (y[idx].mean(axis=1) >= 0.5).astype(np.int64)


# --------------------------------------------------------------------------- classifiers


def logistic_regression(l2: float, n: int) -> LogisticRegression:
    """Logistic regression (L-BFGS; multinomial beyond two classes) minimising the summed
    log-loss plus ``l2 * n / 2`` times the squared weights (``C = 1 / (l2 * n)``, the bias
    unpenalised): ``l2`` is the ridge penalty per sample of ``n``. Expects standardised features."""
    return LogisticRegression(C=1.0 / (l2 * n), tol=1e-10, max_iter=1000)


def _majority(y: np.ndarray, n_classes: int) -> int:
    return int(np.argmax(np.bincount(y, minlength=n_classes)))


def _nearest_centroid(xtr, ytr, xte, n_classes: int) -> np.ndarray:
    prior = np.bincount(ytr, minlength=n_classes)
    present = np.flatnonzero(prior)
    centroids = np.stack([xtr[ytr == c].mean(axis=0) for c in present])
    d = ((xte[:, None, :] - centroids[None]) ** 2).sum(axis=2)
    # ties (e.g. constant features) go to the most frequent class
    d = np.round(d, 12) - 1e-9 * prior[present][None, :]
    return present[np.argmin(d, axis=1)]


def _knn(xtr, ytr, xte, n_classes: int, k: int = 5) -> np.ndarray:
    prior = np.bincount(ytr, minlength=n_classes)
    out = np.empty(len(xte), dtype=np.int64)
    for i, q in enumerate(xte):
        d = np.round(((xtr - q) ** 2).sum(axis=1), 12)
        kth = np.sort(d)[min(k, len(d)) - 1]
        votes = np.bincount(ytr[d <= kth], minlength=n_classes)  # every tie votes
        out[i] = np.argmax(votes + 1e-6 * prior)
    return out


# --------------------------------------------------------------------------- slip baseline


@dataclasses.dataclass
class SlipBaselineResult:
    accuracy: float  # held-out windows of the split ``seed``
    majority_rate: float  # accuracy of always answering the train majority, same split
    balanced_accuracy: float
    n_train_trials: int
    n_test_trials: int
    n_train_windows: int
    n_test_windows: int
    slipping_fraction_test: float
    split_accuracies: list[float]  # the splits ``seed, seed + 1, ...``
    split_majority_rates: list[float]

    @property
    def mean_accuracy(self) -> float:
        return float(np.mean(self.split_accuracies))

    def summary(self) -> str:
        return (
            f"slip vs stable, logistic regression on windowed RMS + band-power IMU features: "
            f"held-out accuracy {self.accuracy:.3f} (balanced {self.balanced_accuracy:.3f}; "
            f"majority-class rate {self.majority_rate:.3f}); "
            f"{self.n_train_trials} train / {self.n_test_trials} test trials, "
            f"{self.n_train_windows} / {self.n_test_windows} windows, "
            f"{100 * self.slipping_fraction_test:.1f}% slipping test windows; "
            f"over {len(self.split_accuracies)} trial splits: {self.mean_accuracy:.3f} "
            f"+- {np.std(self.split_accuracies):.3f} (majority {np.mean(self.split_majority_rates):.3f})"
        )


def slip_baseline(
    dataset: Dataset,
    test_fraction: float = 0.3,
    seed: int = 0,
    window: int = 35,
    hop: int = 17,
    l2: float = 1e-2,
    repeats: int = 5,
) -> SlipBaselineResult:
    """Held-out accuracy of a logistic regression separating slipping from stable windows.

    Trials are split (stratified by ``class2``, seeded) before windowing, so no trial has
    windows on both sides. The headline figures are those of split ``seed``; the splits
    ``seed .. seed + repeats - 1`` give the mean and spread.
    """
    if len(dataset) < 4:
        raise ValueError(f"need at least 4 trials for a train/test split, got {len(dataset)}")
    if not 0.0 < test_fraction < 1.0:
        raise ValueError(f"test_fraction must be in (0, 1), got {test_fraction}")
    class2 = np.array([t.class2 == "failure" for t in dataset], dtype=np.int64)
    features = [window_features(t.imu, window, hop) for t in dataset]
    labels = [window_labels(t.y, window, hop) for t in dataset]
    runs = []
    for s in range(seed, seed + max(1, repeats)):
        split = stratified_split(class2, (1.0 - test_fraction, 0.0, test_fraction), s)
        if len(split["test"]) == 0 or len(split["train"]) == 0:
            raise ValueError("the split left an empty train or test set; use more trials")
        xtr = np.concatenate([features[p] for p in split["train"]])
        ytr = np.concatenate([labels[p] for p in split["train"]])
        xte = np.concatenate([features[p] for p in split["test"]])
        yte = np.concatenate([labels[p] for p in split["test"]])
        pred = make_pipeline(StandardScaler(), logistic_regression(l2, len(ytr))).fit(xtr, ytr).predict(xte)
        recalls = [float(np.mean(pred[yte == c] == c)) for c in (0, 1) if np.any(yte == c)]
        runs.append({
            "accuracy": float(np.mean(pred == yte)),
            "majority_rate": float(np.mean(yte == _majority(ytr, 2))),
            "balanced_accuracy": float(np.mean(recalls)),
            "n_train_trials": len(split["train"]),
            "n_test_trials": len(split["test"]),
            "n_train_windows": len(ytr),
            "n_test_windows": len(yte),
            "slipping_fraction_test": float(np.mean(yte)),
        })  # fmt: skip
    return SlipBaselineResult(
        **runs[0],
        split_accuracies=[r["accuracy"] for r in runs],
        split_majority_rates=[r["majority_rate"] for r in runs],
    )


# --------------------------------------------------------------------------- leakage baseline


@dataclasses.dataclass
class LeakageResult:
    features: tuple[str, ...]
    accuracy: dict[str, float]  # classifier -> mean held-out accuracy over the splits
    majority_rate: float  # mean held-out rate of the train-majority class
    n_splits: int
    n_items: int

    @property
    def worst_excess(self) -> float:
        """How far the best non-signal classifier beats the majority-class rate."""
        return max(self.accuracy.values()) - self.majority_rate

    def summary(self) -> str:
        accs = ", ".join(f"{k} {v:.3f}" for k, v in self.accuracy.items())
        return (
            f"leakage ({'+'.join(self.features)} only, {self.n_items} segments, mean of "
            f"{self.n_splits} splits): {accs}; majority-class rate {self.majority_rate:.3f}; "
            f"excess {self.worst_excess:+.3f}"
        )


def leakage_baseline(segments, n_splits: int = 10, seed: int = 0, features=None) -> LeakageResult:
    """Held-out accuracy of classifiers that see only non-signal properties of segments.

    ``segments`` is a :class:`~softgrasp_gym.datasets.segment.Segments`; the features are
    its :meth:`~softgrasp_gym.datasets.segment.Segments.leak_features` (length, padding,
    start / end sample in the trial, end relative to the lift). Each split trains on the
    ``train + val`` part (80%) and tests on ``test`` (20%), as a model would be judged.
    """
    names, x = segments.leak_features(features)
    y = segments.label
    k = int(y.max()) + 1 if len(y) else 1
    scores: dict[str, list[float]] = {"majority": [], "nearest_centroid": [], "logistic": [], "knn5": []}
    majority_rates = []
    for s in range(n_splits):
        split = stratified_split(y, seed=seed + s)
        tr = np.concatenate([split["train"], split["val"]])
        te = split["test"]
        if len(te) == 0 or len(tr) == 0:
            raise ValueError("too few segments for a held-out split")
        scale = StandardScaler().fit(x[tr])
        xtr, xte = scale.transform(x[tr]), scale.transform(x[te])
        majority = _majority(y[tr], k)
        majority_rates.append(float(np.mean(y[te] == majority)))
        scores["majority"].append(majority_rates[-1])
        scores["nearest_centroid"].append(float(np.mean(_nearest_centroid(xtr, y[tr], xte, k) == y[te])))
        if len(np.unique(y[tr])) > 1:
            logistic = logistic_regression(1e-3, len(tr)).fit(xtr, y[tr]).predict(xte)
        else:  # one class: scikit-learn refuses to fit, the answer is that class
            logistic = np.full(len(te), majority)
        scores["logistic"].append(float(np.mean(logistic == y[te])))
        scores["knn5"].append(float(np.mean(_knn(xtr, y[tr], xte, k) == y[te])))
    return LeakageResult(
        features=tuple(names),
        accuracy={name: float(np.mean(v)) for name, v in scores.items()},
        majority_rate=float(np.mean(majority_rates)),
        n_splits=n_splits,
        n_items=len(y),
    )


# --------------------------------------------------------------------------- cross-file checks


def segment_features(segments, window: int = 35, hop: int = 17) -> np.ndarray:
    """One feature vector per segment: the mean and the maximum over its windows of
    :func:`window_features` (the padding left out)."""
    rows = []
    for x, pad in zip(segments.x, segments.pad):
        f = window_features(x[int(pad):], window, hop)
        rows.append(np.concatenate([f.mean(axis=0), f.max(axis=0)]))
    return np.stack(rows)


def segment_signal_accuracy(train, test, l2: float = 1e-2) -> tuple[int, int]:
    """Test hits and items of a logistic regression on :func:`segment_features`, trained on the
    ``train`` segments (another file, other root seeds) and evaluated on the ``test`` ones."""
    if len(np.unique(train.label)) < 2:
        raise ValueError("the training segments hold one class only")
    model = make_pipeline(StandardScaler(), logistic_regression(l2, len(train)))
    predicted = model.fit(segment_features(train), train.label).predict(segment_features(test))
    return int(np.sum(predicted == test.label)), len(test)
