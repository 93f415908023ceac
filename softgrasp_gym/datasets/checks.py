"""Dataset checks with 95 % intervals: does a failure develop, are the classes mixed, and does
the class follow the physics of each trial rather than what was drawn?

- :func:`onset_to_drop`: the time from the slip onset to the drop over the failures that have
  both (median with a seeded percentile-bootstrap interval, quantiles, the share of at least
  1 s with a Wilson interval).
- :func:`class_mix`: the 3-class counts and shares (Wilson intervals), and which objects give
  each class.
- :func:`metadata_lookup`: the accuracy of predicting a label from the trial's metadata only:
  the majority label of its (object, scenario, grasp, mass bin) cell in a training file,
  evaluated on another file (root seeds never used for the training one), beside the
  majority-class rate; both with Wilson intervals. A lookup far above the majority rate
  means the draw, not the physics of the trial, decides the class.

Needs only NumPy.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from softgrasp_gym.datasets.storage import Dataset
from softgrasp_gym.intervals import wilson

MASS_BIN = 0.1  # kg: width of the lookup's mass bins
BOOTSTRAP_RESAMPLES = 10_000


def bootstrap_median(values: np.ndarray, seed: int = 0, resamples: int = BOOTSTRAP_RESAMPLES) -> tuple[float, float]:
    """95 % percentile-bootstrap interval of the median (seeded)."""
    values = np.asarray(values, dtype=np.float64)
    if values.size == 0:
        return math.nan, math.nan
    rng = np.random.default_rng(seed)
    medians = np.median(values[rng.integers(0, values.size, size=(resamples, values.size))], axis=1)
    lo, hi = np.percentile(medians, [2.5, 97.5])
    return float(lo), float(hi)


@dataclasses.dataclass
class Rate:
    """A proportion ``k / n`` with its Wilson interval."""

    k: int
    n: int

    @property
    def value(self) -> float:
        return self.k / self.n if self.n else math.nan

    @property
    def interval(self) -> tuple[float, float]:
        return wilson(self.k, self.n)

    def __str__(self) -> str:
        lo, hi = self.interval
        return f"{100 * self.value:.1f}% [{100 * lo:.1f}, {100 * hi:.1f}] ({self.k}/{self.n})"


@dataclasses.dataclass
class OnsetToDrop:
    times: np.ndarray  # s, one per failure with an onset and a drop
    failures: int  # failures in the file (some never dropped, or dropped at once)
    median_interval: tuple[float, float]

    @property
    def at_least_1s(self) -> Rate:
        return Rate(int(np.sum(self.times >= 1.0)), len(self.times))

    def summary(self) -> str:
        if len(self.times) == 0:
            return f"onset -> drop: no failure with both an onset and a drop ({self.failures} failures)"
        q10, q25, q50, q75, q90 = np.percentile(self.times, [10, 25, 50, 75, 90])
        lo, hi = self.median_interval
        return (
            f"onset -> drop over {len(self.times)} failures with a drop (of {self.failures}): median "
            f"{q50:.2f} s [{lo:.2f}, {hi:.2f}], quartiles {q25:.2f} / {q75:.2f} s, p10 / p90 {q10:.2f} / "
            f"{q90:.2f} s; at least 1 s: {self.at_least_1s}"
        )


def onset_to_drop(dataset: Dataset, seed: int = 0) -> OnsetToDrop:
    """Onset-to-drop times of a file's failures (those with both times)."""
    failures = [t for t in dataset if t.meta["failed"]]
    times = np.array(
        [t.meta["drop_time"] - t.meta["onset_time"] for t in failures
         if t.meta["drop_time"] is not None and t.meta["onset_time"] is not None]  # fmt: skip
    )
    return OnsetToDrop(times=times, failures=len(failures), median_interval=bootstrap_median(times, seed))


@dataclasses.dataclass
class ClassMix:
    counts: dict[str, int]
    by_object: dict[str, dict[str, int]]  # class -> object -> trials

    @property
    def n(self) -> int:
        return sum(self.counts.values())

    def rate(self, label: str) -> Rate:
        return Rate(self.counts.get(label, 0), self.n)

    def summary(self) -> str:
        parts = [f"{label} {self.rate(label)}" for label in self.counts]
        objects = "; ".join(f"{label} from {len(objs)} object(s) {dict(sorted(objs.items()))}"
                            for label, objs in self.by_object.items() if label != "success")  # fmt: skip
        return f"class mix over {self.n} trials: " + ", ".join(parts) + (f"; {objects}" if objects else "")


#: scenario parameters :func:`class_by_cell` averages per class, when the trials drew them
CELL_PARAMETERS = ("effort_fraction", "pull_force")


@dataclasses.dataclass
class CellClasses:
    """One (grasp, object) cell: its trials' classes and what they drew, by class."""

    grasp: str
    object: str
    counts: dict[str, int]
    means: dict[str, dict[str, float]]  # class -> scenario parameter -> mean over its trials

    def summary(self) -> str:
        def drawn(label: str) -> str:
            values = self.means.get(label, {})
            return "".join(f", {name} {value:.2f}" for name, value in values.items())

        parts = [f"{label} {n}{drawn(label)}" for label, n in self.counts.items()]
        return f"{self.grasp} {self.object} ({sum(self.counts.values())}): " + "; ".join(parts)


def class_by_cell(dataset: Dataset) -> list[CellClasses]:
    """The classes of each (grasp, object) cell and, per class, the mean of each drawn
    scenario parameter (:data:`CELL_PARAMETERS`): whether, within a cell, what the trial drew
    (a deeper sag, a stronger pull) decides the class, or the cell does."""
    cells: dict[tuple[str, str], dict[str, list[dict]]] = {}
    for t in dataset:
        label = t.meta["class3"] or "none"
        cells.setdefault((t.meta["grasp"], t.meta["object"]), {}).setdefault(label, []).append(
            t.meta.get("scenario_params") or {})
    out = []
    for (grasp, obj), by_class in sorted(cells.items()):
        means = {label: {name: float(np.mean([p[name] for p in params]))
                         for name in CELL_PARAMETERS if all(name in p for p in params)}
                 for label, params in sorted(by_class.items())}  # fmt: skip
        out.append(CellClasses(grasp, obj, {label: len(v) for label, v in sorted(by_class.items())}, means))
    return out


def class_mix(dataset: Dataset) -> ClassMix:
    """3-class counts (a failure of unknown direction counts as ``"none"``) and their objects."""
    counts: dict[str, int] = {}
    by_object: dict[str, dict[str, int]] = {}
    for t in dataset:
        label = t.meta["class3"] or "none"
        counts[label] = counts.get(label, 0) + 1
        objects = by_object.setdefault(label, {})
        objects[t.meta["object"]] = objects.get(t.meta["object"], 0) + 1
    return ClassMix(counts=dict(sorted(counts.items())), by_object=dict(sorted(by_object.items())))


def metadata_key(meta: dict) -> tuple:
    """The lookup's cell of a trial: object, scenario, grasp and 100 g mass bin."""
    return meta["object"], meta["scenario"], meta["grasp"], int(meta["mass"] // MASS_BIN)


@dataclasses.dataclass
class LookupResult:
    lookup: Rate  # accuracy of the cell-majority rule on the test items
    majority: Rate  # accuracy of the training majority class on the test items
    cells: int  # cells seen in training
    unseen: int  # test items whose cell was never seen (answered with the majority)

    @property
    def excess(self) -> float:
        return self.lookup.value - self.majority.value

    def summary(self) -> str:
        return (
            f"metadata lookup (object, scenario, grasp, {MASS_BIN * 1000:.0f} g mass bin; {self.cells} cells, "
            f"{self.unseen} test items in unseen cells): {self.lookup}; majority class {self.majority}; "
            f"excess {100 * self.excess:+.1f} points"
        )


def metadata_lookup(train_meta: list[dict], train_labels, test_meta: list[dict], test_labels) -> LookupResult:
    """Accuracy on the test items of the training majority label of each metadata cell
    (ties and unseen cells: the training majority class), beside the majority-class rate."""
    train_labels, test_labels = list(train_labels), list(test_labels)
    if not train_labels or not test_labels:
        raise ValueError("the metadata lookup needs training and test items")
    overall = _majority(train_labels)
    cells: dict[tuple, list] = {}
    for meta, label in zip(train_meta, train_labels):
        cells.setdefault(metadata_key(meta), []).append(label)
    rule = {key: _majority(labels, prefer=overall) for key, labels in cells.items()}
    keys = [metadata_key(m) for m in test_meta]
    predictions = [rule.get(key, overall) for key in keys]
    hits = sum(p == y for p, y in zip(predictions, test_labels))
    return LookupResult(
        lookup=Rate(hits, len(test_labels)),
        majority=Rate(sum(y == overall for y in test_labels), len(test_labels)),
        cells=len(rule),
        unseen=sum(key not in rule for key in keys),
    )


def _majority(labels: list, prefer=None):
    """The most frequent label; a tie goes to ``prefer`` if it is among the tied, else the
    smallest label (deterministic)."""
    counts: dict = {}
    for label in labels:
        counts[label] = counts.get(label, 0) + 1
    best = max(counts.values())
    tied = sorted(label for label, c in counts.items() if c == best)
    return prefer if prefer in tied else tied[0]
