"""Views of a stored dataset, computed at load time (storage keeps whole trials).

Paper 1 (Arapi 2020): :func:`sequences`, whole trials with the per-sample label ``Y`` and
the trial's 2-class label.

Paper 2 (Averta 2021): :func:`segment`, 3-class segments (success / central / lateral) that
end ``delta`` seconds before the drop, so that a model must anticipate it. Two rules:

``mode="paper"``, the paper's rule: a segment starts at the lift start and ends at the drop
(a success at the trial end; a failure without a drop at its slip onset), the last
``delta`` seconds are cut and segments are zero-padded at the start to a common length. In
the simulation this rule leaks the label: a success segment always runs to the end of the
trial, so it is the longest, and failures of different kinds drop at different times after
the lift (e.g. Arapi's tethered objects later than the ones that slip out at once), so the
segment length, the padding and the end time predict the class without any sensor.

``mode="aligned"`` (the default), equal lengths by construction: every segment starts at the
same time relative to the lift start (``offset``, default 0: the lift start, as in the
paper) and has the same length ``length``; a failure is kept only if its drop comes at
least ``delta`` seconds after the segment's end, so that the segment never holds the last
``delta`` seconds before the drop (Averta's cut; the lead is at least ``delta``). Length,
padding and time axis are then identical for every segment, so nothing but the sensor
signals can tell the classes apart; the leakage test in ``tests/test_datasets.py`` checks
it with classifiers that see only those properties. Failures dropping too early for
``delta`` are excluded and counted (``excluded["drop_before_delta"]``).

``mode="lead"``, equal lengths, every failure segment ending exactly ``delta`` seconds before
its drop (the paper's cut, so the network sees the slip as it develops): all segments are
``length`` long (default :data:`LEAD_LENGTH`); a failure's ends ``delta`` before its drop,
and must end after the lift start (else it is excluded as ``drop_before_delta``); a
success's ends at a time after its lift start drawn from the failures' own end times
(seeded by the trial index), so that end times follow one distribution for successes and
failures. Central and lateral failures keep their own end times: where their drops come at
different times, the end time tells them apart (use ``aligned`` to rule that out).
A segment may begin before the lift start (the closing phase).

``mode="stream"``, ``lead``'s segments plus windows from the whole streams of the successes:
each success trial adds :data:`STREAM_WINDOWS` more success segments of the same length,
ending at 5 Hz decision ticks (every :data:`STREAM_TICK` samples) drawn uniformly over the
whole trial (seeded by the trial index), zero-padded at the start when they end within the
first ``length`` seconds, as the online loop's zero-initialised window is. The online loop
decides on every tick of a trial, from the approach to the end, while ``lead`` shows the
network a success only at the failures' end times; these windows show it the rest of the
stream. What they add is a training set: evaluate on ``lead`` segments
(:func:`evaluation_mode`). The extra windows are the rows with ``extra`` set.

All rules exclude, and count, trials whose 3-class label is ``None`` (a failure of unknown
direction) and trials without a lift start. Splits: :func:`stratified_split` (56/24/20,
stratified by class, seeded).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from softgrasp_gym.datasets.storage import SAMPLE_RATE, Dataset
from softgrasp_gym.physics.labels import CLASSES_2, CLASSES_3

MODES = ("aligned", "lead", "paper", "stream")
LEAD_LENGTH = 2.0  # s, default segment length of modes "lead" and "stream"
STREAM_WINDOWS = 6  # mode "stream": extra success windows per success trial
STREAM_TICK = 14  # samples between online decisions (70 Hz / 5 Hz)
LEAK_FEATURES = ("length", "pad", "start_rel", "end_rel")


@dataclasses.dataclass
class Sequences:
    """Paper 1: whole trials. ``x`` ``(n, T, n_imu, 6)``, ``y`` ``(n, T)`` uint8, ``class2``
    ``(n,)`` (index into ``CLASSES_2``: 0 success, 1 failure), ``trial_index`` ``(n,)``."""

    x: np.ndarray
    y: np.ndarray
    class2: np.ndarray
    trial_index: np.ndarray
    classes: tuple[str, ...] = CLASSES_2


def sequences(dataset: Dataset) -> Sequences:
    """All trials as whole sequences with Arapi's per-sample ``Y`` and the 2-class label."""
    lengths = {len(t.time) for t in dataset}
    if len(lengths) > 1:
        raise ValueError(f"trials of different lengths {sorted(lengths)}; cannot stack")
    return Sequences(
        x=np.stack([t.imu for t in dataset]),
        y=np.stack([t.y for t in dataset]),
        class2=np.array([CLASSES_2.index(t.class2) for t in dataset], dtype=np.int64),
        trial_index=dataset.indices,
    )


@dataclasses.dataclass
class Segments:
    """Paper 2 segments.

    Attributes:
        x: ``(n, L, n_imu, 6)`` float32, zero-padded at the start.
        label: ``(n,)`` index into ``CLASSES_3``.
        length: ``(n,)`` samples of signal in each segment (``L - pad``).
        pad: ``(n,)`` zero samples at the start.
        start, end: ``(n,)`` first and one-past-last trial sample of the signal part.
        lift: ``(n,)`` trial sample of the lift start.
        trial_index: ``(n,)`` protocol index of each segment's trial.
        excluded: reason -> number of trials left out.
        extra: ``(n,)`` bool, the whole-stream success windows of mode ``stream``.
    """

    x: np.ndarray
    label: np.ndarray
    length: np.ndarray
    pad: np.ndarray
    start: np.ndarray
    end: np.ndarray
    lift: np.ndarray
    trial_index: np.ndarray
    delta: float
    mode: str
    excluded: dict[str, int]
    extra: np.ndarray | None = None
    classes: tuple[str, ...] = CLASSES_3

    def __post_init__(self) -> None:
        if self.extra is None:
            self.extra = np.zeros(len(self.label), dtype=bool)

    @property
    def weight(self) -> np.ndarray:
        """``(n,)`` the loss weight of each segment: a trial's segments share its weight of 1
        (1 each but in mode ``stream``, so that its loss keeps ``lead``'s class mix and only
        adds what a success looks like)."""
        _, inverse, per_trial = np.unique(self.trial_index, return_inverse=True, return_counts=True)
        return 1.0 / per_trial[inverse]

    def __len__(self) -> int:
        return len(self.label)

    def class_counts(self) -> dict[str, int]:
        return {c: int(np.sum(self.label == i)) for i, c in enumerate(self.classes)}

    def split(self, fractions=(0.56, 0.24, 0.20), seed: int = 0) -> dict[str, np.ndarray]:
        """Stratified ``train``/``val``/``test`` positions (Averta's 56/24/20, seeded), by trial:
        the trials are split as their first segments are, and every segment follows its trial."""
        first = ~self.extra
        parts = stratified_split(self.label[first], fractions, seed)
        return {k: np.flatnonzero(np.isin(self.trial_index, self.trial_index[first][v])) for k, v in parts.items()}

    def leak_features(self, names=None) -> tuple[tuple[str, ...], np.ndarray]:
        """Non-signal properties of each segment: ``length``, ``pad``, ``start_rel`` /
        ``end_rel`` (first / one-past-last signal sample relative to the lift start: the
        segment's time axis), and on request ``start_abs`` / ``end_abs`` (trial samples)."""
        names = tuple(names) if names is not None else LEAK_FEATURES
        table = {
            "length": self.length,
            "pad": self.pad,
            "start_rel": self.start - self.lift,
            "end_rel": self.end - self.lift,
            "start_abs": self.start,
            "end_abs": self.end,
        }
        unknown = [n for n in names if n not in table]
        if unknown:
            raise ValueError(f"unknown leak feature(s) {unknown}; expected from {tuple(table)}")
        return names, np.stack([table[n] for n in names], axis=1).astype(np.float64)


def stratified_split(labels: np.ndarray, fractions=(0.56, 0.24, 0.20), seed: int = 0) -> dict[str, np.ndarray]:
    """Positions of ``train`` / ``val`` / ``test`` items, stratified by label (seeded).

    Each class is shuffled and cut in the given fractions (rounded; the train part takes the
    remainder), so every split holds each class in the same proportion, to rounding.
    """
    fractions = tuple(float(f) for f in fractions)
    if len(fractions) != 3 or min(fractions) < 0 or abs(sum(fractions) - 1.0) > 1e-9:
        raise ValueError(f"fractions must be three non-negative numbers summing to 1, got {fractions}")
    labels = np.asarray(labels)
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(0x5E6,)))
    parts: dict[str, list] = {"train": [], "val": [], "test": []}
    for c in np.unique(labels):
        members = rng.permutation(np.flatnonzero(labels == c))
        n_test = int(round(fractions[2] * len(members)))
        n_val = int(round(fractions[1] * len(members)))
        parts["test"].extend(members[:n_test])
        parts["val"].extend(members[n_test : n_test + n_val])
        parts["train"].extend(members[n_test + n_val :])
    return {k: np.sort(np.asarray(v, dtype=np.int64)) for k, v in parts.items()}


def _event_index(trial) -> int:
    """Paper 2's end event of a trial: the drop (a failure without a drop: its onset; a
    success: one past its last sample)."""
    if trial.class2 == "success":
        return len(trial.time)
    drop = trial.sample_index(trial.meta["drop_time"])
    if drop is not None:
        return drop
    onset = trial.meta["onset_index"]
    return onset if onset is not None else trial.sample_index(trial.meta["onset_time"])


def _lead_rows(candidates, cut: int, length: float, rate: float, excluded: dict, delta: float):
    """Rows of mode ``lead``: failures end ``cut`` samples before their drop, successes at
    an end offset from the lift drawn from the failures' (``numpy`` generator seeded by the
    trial index, so a trial always gets the same draw)."""
    n_samples = max(1, int(round(length * rate)))
    rows, offsets = [], []
    for trial, lift, event in candidates:
        if trial.class2 != "failure":
            continue
        end = event - cut
        if end - lift < 1:
            excluded["drop_before_delta"] += 1
        elif end - n_samples < 0:
            excluded["too_short"] += 1
        else:
            rows.append((trial, lift, end - n_samples, end))
            offsets.append(end - lift)
    if not rows:
        raise ValueError(
            f"no failure drops more than delta={delta} s after its lift start, so no failure segment can "
            f"be made; {len(candidates)} candidate trials, excluded: {excluded}. Pass a smaller delta."
        )
    for trial, lift, _ in candidates:
        if trial.class2 != "success":
            continue
        end = lift + offsets[int(np.random.default_rng(trial.index).integers(len(offsets)))]
        if end - n_samples < 0 or end > len(trial.time):
            excluded["too_short"] += 1
            continue
        rows.append((trial, lift, end - n_samples, end))
    rows.sort(key=lambda row: row[0].index)
    return n_samples, rows


def _stream_rows(rows, n_samples: int) -> list:
    """Mode ``stream``'s extra rows: :data:`STREAM_WINDOWS` windows of each success of ``rows``
    ending at distinct decision ticks drawn over its whole trial (seeded by the trial index;
    a trial with fewer ticks gives them all)."""
    extra = []
    for trial, lift, _, _ in rows:
        if trial.class2 != "success":
            continue
        ticks = np.arange(STREAM_TICK, len(trial.time) + 1, STREAM_TICK)
        rng = np.random.default_rng(np.random.SeedSequence(trial.index, spawn_key=(0x57,)))
        for end in np.sort(rng.choice(ticks, size=min(STREAM_WINDOWS, len(ticks)), replace=False)).tolist():
            extra.append((trial, lift, max(0, end - n_samples), end))
    return extra


def segment(
    dataset: Dataset,
    delta: float,
    mode: str = "aligned",
    length: float | None = None,
    offset: float = 0.0,
) -> Segments:
    """Averta 2021's 3-class segments with the last ``delta`` seconds before the drop cut.

    Args:
        delta: seconds cut before the drop (the paper uses 1, 2 and 3); >= 0.
        mode: ``"aligned"`` (equal lengths and times by construction, leak-free),
            ``"lead"`` (equal lengths, failures end ``delta`` before the drop),
            ``"stream"`` (``lead`` plus windows from the successes' whole streams) or
            ``"paper"`` (the paper's rule; leaks the label through the length).
        length: seconds per segment (``aligned``, ``lead`` and ``stream``). ``aligned``: ``None`` picks
            the median, over the failures that can hold at least one sample, of the time
            from the segment start to ``delta`` before their drop (capped so that success
            segments end ``delta`` before the trial end); ``lead``: ``None`` is
            :data:`LEAD_LENGTH`.
        offset: ``aligned`` only: segment start relative to the lift start (s); negative
            values include the closing phase.

    Raises:
        ValueError: bad arguments, or no segment could be made (e.g. every failure drops
            sooner than ``delta`` after the segment start; the message gives the counts).
    """
    if mode not in MODES:
        raise ValueError(f"unknown segmentation mode {mode!r}; expected one of {MODES}")
    if not (np.isfinite(delta) and delta >= 0):
        raise ValueError(f"delta must be a non-negative number of seconds, got {delta}")
    if length is not None and not (np.isfinite(length) and length > 0):
        raise ValueError(f"length must be a positive number of seconds, got {length}")
    if mode == "paper" and (length is not None or offset != 0.0):
        raise ValueError("length and offset apply to modes 'aligned' and 'lead' only")
    if mode in ("lead", "stream") and offset != 0.0:
        raise ValueError("offset applies to mode='aligned' only")
    rate = float(dataset.attrs.get("sample_rate", SAMPLE_RATE))
    cut = int(round(delta * rate))
    excluded = {"no_class3": 0, "no_lift": 0, "drop_before_delta": 0, "too_short": 0}
    candidates = []
    for trial in dataset:
        if trial.class3 is None:
            excluded["no_class3"] += 1
            continue
        lift = trial.sample_index(trial.meta["lift_time"])
        if lift is None:
            excluded["no_lift"] += 1
            continue
        candidates.append((trial, lift, _event_index(trial)))

    if mode == "paper":
        rows = []
        for trial, lift, event in candidates:
            end = event - cut
            if end - lift < 1:
                excluded["too_short"] += 1
                continue
            rows.append((trial, lift, lift, end))
        if not rows:
            raise ValueError(f"no segment is at least one sample long with delta={delta} s (excluded: {excluded})")
        n_samples = max(end - start for _, _, start, end in rows)
    elif mode in ("lead", "stream"):
        n_samples, rows = _lead_rows(candidates, cut, length or LEAD_LENGTH, rate, excluded, delta)
    else:
        shift = int(round(offset * rate))
        if length is None:
            usable = [event - cut - (lift + shift) for trial, lift, event in candidates if trial.class2 == "failure"]
            usable = [u for u in usable if u >= 1]
            if not usable:
                raise ValueError(
                    f"no failure drops more than delta={delta} s after the segment start (offset {offset} s from "
                    f"the lift start), so no failure segment can be made; {len(candidates)} candidate trials, "
                    f"excluded: {excluded}. Pass a negative offset or a smaller delta."
                )
            n_samples = int(np.median(usable))
            room = [len(t.time) - cut - (lift + shift) for t, lift, _ in candidates if t.class2 == "success"]
            if room:
                n_samples = max(1, min(n_samples, min(room)))
        else:
            n_samples = max(1, int(round(length * rate)))
        rows = []
        for trial, lift, event in candidates:
            start = lift + shift
            end = start + n_samples
            if start < 0:
                excluded["too_short"] += 1  # the segment would begin before the recording
                continue
            if end > event - cut:
                key = "drop_before_delta" if trial.class2 == "failure" else "too_short"
                excluded[key] += 1
                continue
            rows.append((trial, lift, start, end))
        if not rows:
            raise ValueError(f"no segment fits length {n_samples} samples with delta={delta} s (excluded: {excluded})")
    n_first = len(rows)
    if mode == "stream":
        rows = rows + _stream_rows(rows, n_samples)

    first = rows[0][0].imu
    x = np.zeros((len(rows), n_samples, first.shape[1], first.shape[2]), dtype=np.float32)
    lengths, pads, starts, ends, lifts, labels, indices = [], [], [], [], [], [], []
    for k, (trial, lift, start, end) in enumerate(rows):
        n = end - start
        x[k, n_samples - n :] = trial.imu[start:end]
        lengths.append(n)
        pads.append(n_samples - n)
        starts.append(start)
        ends.append(end)
        lifts.append(lift)
        labels.append(CLASSES_3.index(trial.class3))
        indices.append(trial.index)
    as_int = lambda v: np.asarray(v, dtype=np.int64)  # noqa: E731
    return Segments(
        x=x,
        label=as_int(labels),
        length=as_int(lengths),
        pad=as_int(pads),
        start=as_int(starts),
        end=as_int(ends),
        lift=as_int(lifts),
        trial_index=as_int(indices),
        delta=float(delta),
        mode=mode,
        excluded=excluded,
        extra=np.arange(len(rows)) >= n_first,
    )


def evaluation_mode(mode: str) -> str:
    """The segments a network trained on ``mode``'s is tested on: ``stream``'s extra windows
    are training data, so it is tested on ``lead``'s; every other mode on its own."""
    return "lead" if mode == "stream" else mode


__all__ = ["LEAD_LENGTH", "MODES", "STREAM_TICK", "STREAM_WINDOWS", "Segments", "Sequences", "evaluation_mode",
           "segment", "sequences", "stratified_split"]
