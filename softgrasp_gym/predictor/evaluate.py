"""Evaluation of a trained checkpoint against the papers (``softgrasp predictor evaluate``).

Which items are evaluated: when the dataset file is the one the checkpoint was trained on
(same sha256), its held-out *test* split (the same seeded split as in training); otherwise
every item of the file (``"subset": "all"``).

Metrics (all computed from the model's outputs):

- classifier: whole-trial accuracy, per-class accuracy and the 2x2 confusion matrix.
- predictor: per-step accuracy and confusion (``Y`` vs the per-step decision), the trial
  decision "any step predicted failure" (accuracy, confusion), failures detected before
  their drop (%), anticipation time per failure trial (``event - first predicted failure``,
  the event being the drop or, without a drop, the slip onset; seconds, negative = late;
  distribution and mean over the trials with a predicted failure), and false alarms on the
  success trials (% with any failure predicted; the papers' "no false alarm" figure is
  100 minus it).
- gru: 3-class confusion and accuracy of the sequence decision (last step).
- online (recurrent networks: predictor and gru): every evaluated trial is replayed whole,
  sample by sample, through :class:`~softgrasp_gym.predictor.online.OnlinePredictor` (5 Hz,
  k = 5) in both modes: the agreement of the windowed and streaming decisions (% of the 5 Hz
  decisions), and for the windowed reference the trigger figures: failures triggered
  before their drop (%), with the right slip class (gru), the lead time (drop - trigger),
  false triggers on success trials, and the online trial accuracy (a success without a
  trigger, a failure triggered before its drop, with its class for the gru); the phase at
  which successes were falsely triggered; and the same figures under other trigger rules
  computed from the same decisions (:func:`first_triggers`): closure-gated (no trigger
  before the hand has closed and settled, from its own encoder), a confidence threshold,
  and both; with ``phase_gate`` (a primitive recogniser), phase-gated: decisions count only
  where the default :class:`~softgrasp_gym.wrappers.PhaseGate` allows them, from the
  recogniser's causal reading of the glove (and closure) of each trial; with
  ``calibrate_on``, a confidence threshold calibrated on other trials to a false-trigger
  target (:func:`calibrate_confidence`; ``online["calibration"]`` records how).

``objects`` / ``exclude_objects`` restrict the evaluated file to some objects (every item
of the restricted file is evaluated; the unseen-objects protocol). A checkpoint fine-tuned
on some objects of the same file cannot be evaluated on those objects.

Outputs in ``out``: ``evaluation.json``, ``confusion.png``, ``anticipation.png``
(predictor) and ``comparison.md`` (these figures beside the papers' reference numbers).
"""

from __future__ import annotations

import dataclasses
import json
import os
import pathlib
from typing import Any

import numpy as np
import torch

from softgrasp_gym.io import atomic_directory, check_writable
from softgrasp_gym.predictor import checkpoint
from softgrasp_gym.predictor.online import OnlinePredictor
from softgrasp_gym.predictor.train import DEFAULT_SEGMENT_MODE, data_view, file_sha256, select_objects

EVALUATION = "evaluation.json"
COMPARISON = "comparison.md"

#: The papers' reported figures (reference only; never compared as if measured here).
#: Arapi et al. 2020: per hand (SoftHand / RBO / mixed); Averta et al. 2021: GRU test accuracy.
PAPER = {
    "arapi2020": {
        "classifier_accuracy_pct": {"SoftHand": 93.0, "RBO": 100.0, "mixed": 95.0},
        "predictor_step_accuracy_pct": {"SoftHand": 85.8, "RBO": 94.2, "mixed": 90.6},
        "predictor_failures_detected_before_pct": {"mixed": 100.0},
        "predictor_mean_anticipation_s": {"mixed": 1.96},
        "predictor_success_no_false_alarm_pct": {"mixed": 83.3},
    },
    "averta2021": {"gru_test_accuracy_pct": {"1": 87.0, "2": 84.0, "3": 76.0}},
}


def _pct(num: float, den: float) -> float | None:
    return None if den == 0 else 100.0 * float(num) / float(den)


def _confusion(true: np.ndarray, pred: np.ndarray, n: int) -> list[list[int]]:
    m = np.zeros((n, n), dtype=np.int64)
    np.add.at(m, (np.asarray(true, np.int64).ravel(), np.asarray(pred, np.int64).ravel()), 1)
    return m.tolist()


def _row_normalised(m: list[list[int]]) -> list[list[float | None]]:
    return [[_pct(v, sum(row)) for v in row] for row in m]


def _predict(model, arch: str, x: np.ndarray, batch: int = 16) -> np.ndarray:
    outs = []
    with torch.no_grad():
        for i in range(0, len(x), batch):
            xb = torch.from_numpy(np.ascontiguousarray(x[i : i + batch]))
            logits = model.sequence_logits(xb) if arch == "gru" else model(xb)
            outs.append(logits.argmax(-1).numpy())
    return np.concatenate(outs) if outs else np.zeros((0,), np.int64)


def _event_index(trial) -> int | None:
    """Drop sample of a failure trial (its slip onset without a drop)."""
    drop = trial.sample_index(trial.meta.get("drop_time"))
    if drop is not None:
        return drop
    onset = trial.meta.get("onset_index")
    return onset if onset is not None else trial.sample_index(trial.meta.get("onset_time"))


def evaluate(
    model_dir: str | os.PathLike,
    data: str | os.PathLike,
    out: str | os.PathLike,
    objects: list[str] | None = None,
    exclude_objects: list[str] | None = None,
    phase_gate: str | None = None,
    calibrate_on: str | os.PathLike | None = None,
    max_false_triggers: float = 10.0,
) -> dict[str, Any]:
    """Evaluates the checkpoint ``model_dir`` on the dataset file ``data``; writes ``out``.

    With ``calibrate_on`` (a dataset file; recurrent networks only) the online figures add a
    confidence rule whose threshold is calibrated there (:func:`calibrate_confidence`) to at
    most ``max_false_triggers`` % false triggers on successes: on the validation split when it
    is the checkpoint's training file, else on all its trials; never on the evaluated trials.

    Raises:
        ValueError: a bad checkpoint or dataset, a dataset whose layout does not match the
            model, nothing to evaluate, objects the model was fine-tuned on, an unknown
            ``phase_gate`` recogniser or one of another glove, a calibration file that is the
            evaluated one (outside its training split) or of another glove, a
            ``max_false_triggers`` outside [0, 100), or an ``out`` that exists and is not an
            empty folder or cannot be written (all checked before the work).
    """
    from softgrasp_gym.datasets.segment import evaluation_mode
    from softgrasp_gym.datasets.storage import load_dataset

    out = check_writable(out, directory=True)
    if out.exists() and any(out.iterdir()):
        raise ValueError(f"output {out} already exists and is not an empty directory")
    model, config = checkpoint.load(model_dir)
    recogniser = None if phase_gate is None else _gate_recogniser(phase_gate, config)
    arch = config["arch"]
    data = pathlib.Path(data)
    dataset = load_dataset(data)
    if dataset.attrs["imu_layout"] != config["layout"]:
        raise ValueError(f"dataset layout {dataset.attrs['imu_layout']!r} does not match the model's {config['layout']!r}")
    sha = file_sha256(data)
    same = sha == (config.get("dataset") or {}).get("sha256")
    if objects or exclude_objects:
        dataset = select_objects(dataset, objects, exclude_objects)
        seen = set(config.get("objects") or ()) & {t.meta["object"] for t in dataset}
        if same and seen:
            raise ValueError(f"the model was trained on objects {sorted(seen)} of this file; exclude them")
        same = False  # every item of the restricted file
    seed = int(config.get("seed", 0))
    val_fraction = (config.get("split") or {}).get("val_fraction") or 0.2
    mode = evaluation_mode((config.get("split") or {}).get("segment_mode") or DEFAULT_SEGMENT_MODE)
    view = data_view(dataset, arch, config.get("delta"), seed, val_fraction, need_split=same, segment_mode=mode)
    pos = view.positions["test"] if same else np.arange(len(view.x))
    if len(pos) == 0:
        raise ValueError("nothing to evaluate: the test split is empty")
    calibration_set = None if calibrate_on is None else _calibration_set(
        calibrate_on, config, seed, val_fraction, mode, evaluated_sha=None if same else sha,
        max_false_triggers=max_false_triggers)  # fmt: skip
    x, target = view.x[pos], view.target[pos]
    pred = _predict(model, arch, x)
    rate = float(config.get("sample_rate", checkpoint.DEFAULT_SAMPLE_RATE))
    classes = list(config["classes"])
    result: dict[str, Any] = {
        "arch": arch,
        "delta": config.get("delta"),
        "model": str(model_dir),
        "data": {"path": str(data), "sha256": sha, "protocol": dataset.attrs.get("protocol")},
        "subset": "test" if same else "all",
        "objects": objects,
        "exclude_objects": exclude_objects,
        "n_items": int(len(pos)),
        "classes": classes,
    }
    anticipation: list[float] = []
    if arch == "classifier":
        conf = _confusion(target, pred, len(classes))
        result["trial"] = {
            "accuracy_pct": _pct(np.sum(pred == target), len(target)),
            "per_class_accuracy_pct": {c: _pct(conf[i][i], sum(conf[i])) for i, c in enumerate(classes)},
            "confusion": conf,
        }
    elif arch == "gru":
        conf = _confusion(target, pred, len(classes))
        result["sequence"] = {
            "accuracy_pct": _pct(np.sum(pred == target), len(target)),
            "per_class_accuracy_pct": {c: _pct(conf[i][i], sum(conf[i])) for i, c in enumerate(classes)},
            "confusion": conf,
            "confusion_row_pct": _row_normalised(conf),
        }
    else:
        step_conf = _confusion(target, pred, 2)
        trial_true = np.array([dataset.trial(int(i)).meta["class2"] == "failure" for i in view.trial_index[pos]], int)
        trial_pred = np.any(pred == 1, axis=1).astype(int)
        per_trial = []
        for k, i in enumerate(view.trial_index[pos]):
            trial = dataset.trial(int(i))
            hits = np.flatnonzero(pred[k] == 1)
            first = int(hits[0]) if len(hits) else None
            row = {"trial": int(i), "class2": trial.meta["class2"], "first_predicted_failure_s": None
                   if first is None else first / rate}  # fmt: skip
            if trial.meta["class2"] == "failure":
                event = _event_index(trial)
                row["event_s"] = None if event is None else event / rate
                if first is not None and event is not None:
                    row["anticipation_s"] = (event - first) / rate
                    anticipation.append(row["anticipation_s"])
                row["detected_before_drop"] = bool(first is not None and event is not None and first < event)
            per_trial.append(row)
        failures = [r for r in per_trial if r["class2"] == "failure"]
        successes = [r for r in per_trial if r["class2"] == "success"]
        false_alarms = sum(r["first_predicted_failure_s"] is not None for r in successes)
        tconf = _confusion(trial_true, trial_pred, 2)
        result["step"] = {
            "accuracy_pct": _pct(np.sum(pred == target), target.size),
            "confusion": step_conf,
            "confusion_row_pct": _row_normalised(step_conf),
        }
        result["trial"] = {
            "decision": "failure if any step is predicted failure",
            "accuracy_pct": _pct(np.sum(trial_pred == trial_true), len(trial_true)),
            "confusion": tconf,
        }
        result["failures"] = {
            "n": len(failures),
            "detected_before_drop_pct": _pct(sum(r["detected_before_drop"] for r in failures), len(failures)),
            "anticipation_s": anticipation,
            "mean_anticipation_s": float(np.mean(anticipation)) if anticipation else None,
            "median_anticipation_s": float(np.median(anticipation)) if anticipation else None,
        }
        result["successes"] = {
            "n": len(successes),
            "false_alarm_pct": _pct(false_alarms, len(successes)),
            "no_false_alarm_pct": _pct(len(successes) - false_alarms, len(successes)),
        }
        result["per_trial"] = per_trial
    if arch in ("predictor", "gru"):
        trials = [dataset.trial(int(i)) for i in np.unique(view.trial_index[pos])]
        calibration = None
        if calibration_set is not None:
            cal_trials, subset, record = calibration_set
            calibration = {**calibrate_confidence(model, config, cal_trials, subset, max_false_triggers), "data": record}
        result["online"] = online_figures(model, config, trials, recogniser=recogniser, calibration=calibration)
        if calibration is not None:
            result["online"]["calibration"] = calibration
    result["paper_reference"] = PAPER["averta2021" if arch == "gru" else "arapi2020"]

    with atomic_directory(out) as tmp:
        (tmp / EVALUATION).write_text(json.dumps(result, indent=2) + "\n")
        conf = result["step"]["confusion"] if arch == "predictor" else result[
            "sequence" if arch == "gru" else "trial"]["confusion"]
        _plot_confusion(conf, classes if arch != "predictor" else ["no failure", "failure"], tmp / "confusion.png",
                        f"{arch} confusion ({result['subset']}, {result['n_items']} items)")  # fmt: skip
        if arch == "predictor":
            _plot_histogram(anticipation, tmp / "anticipation.png")
        (tmp / COMPARISON).write_text(comparison_markdown(result))
    return result


def _calibration_set(path: str | os.PathLike, config: dict[str, Any], seed: int, val_fraction: float, mode: str,
                     evaluated_sha: str | None, max_false_triggers: float) -> tuple:  # fmt: skip
    """``(trials, subset, file record)``: the calibration trials of :func:`calibrate_confidence`
    (the training file's validation split, else every trial of the file), checked, and the
    file's path and sha256."""
    from softgrasp_gym.datasets.storage import load_dataset

    if config["arch"] not in ("predictor", "gru"):
        raise ValueError(f"a calibrated trigger needs a recurrent network (predictor, gru), not {config['arch']!r}")
    if not 0.0 <= float(max_false_triggers) < 100.0:
        raise ValueError(f"max_false_triggers must be a percentage in [0, 100), got {max_false_triggers!r}")
    path = pathlib.Path(path)
    sha = file_sha256(path)
    if sha == evaluated_sha:
        raise ValueError(f"calibration file {path} is the evaluated file: calibrating on the test trials")
    dataset = load_dataset(path)
    if dataset.attrs["imu_layout"] != config["layout"]:
        raise ValueError(f"calibration file layout {dataset.attrs['imu_layout']!r} does not match the model's "
                         f"{config['layout']!r}")  # fmt: skip
    record = {"path": str(path), "sha256": sha}
    if sha != (config.get("dataset") or {}).get("sha256"):
        return list(dataset), "calibration-file", record
    view = data_view(dataset, config["arch"], config.get("delta"), seed, val_fraction, segment_mode=mode)
    val_trials = np.unique(view.trial_index[view.positions["val"]])
    return [dataset.trial(int(i)) for i in val_trials], "validation", record


def _trigger_class_of(classes: list[str], trial) -> int:
    """Index of the class a right trigger names: the slip direction (gru) or ``failure``."""
    name = trial.class3 if trial.class3 in classes else "failure"
    return classes.index(name) if name in classes else -1


#: Closure-gated trigger rule: no trigger until this long after the closure encoder first
#: read ``GATE_CLOSURE`` (the hand has closed on the object and settled); the encoder is the
#: hand's own sensor, so the rule runs online as the glove does.
GATE_CLOSURE = 0.3
GATE_DELAY = 1.0  # s
#: Confidence rule: a decision counts towards the k in a row only if its slip class has at
#: least this probability (the argmax rule is ``CONFIDENCE = 0``).
CONFIDENCE = 0.9


#: Name of the phase-gated rule (the default PhaseGate: recognised "close" for >= 1 s).
PHASE_GATE_RULE = "phase-gated (recognised close for 1 s; {recogniser})"


def first_triggers(probs: np.ndarray, ticks: np.ndarray, success: int, k: int, confidence: float = 0.0,
                   allowed: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """First trigger of each trial under a trigger rule, from the recorded 5 Hz decisions.

    Args:
        probs: ``(n_ticks, n_trials, n_classes)`` softmax of each decision.
        ticks: ``(n_ticks,)`` sample index of each decision.
        success: index of the no-slip class.
        k: decisions of one slip class in a row that fire the trigger.
        confidence: minimum probability of that class for a decision to count.
        allowed: ``(n_trials, T)`` bool, where a decision may count (``None``: everywhere);
            a decision that may not count breaks the run.

    Returns:
        ``(first, cls)``: the sample index (-1: never) and class of each trial's first trigger.
    """
    n = probs.shape[1]
    first, cls = np.full(n, -1), np.full(n, -1)
    run, run_class = np.zeros(n, dtype=int), np.full(n, -1)
    for tick, p in zip(ticks, probs):
        pred = p.argmax(axis=1)
        counts = (pred != success) & (p[np.arange(n), pred] >= confidence)
        if allowed is not None:
            counts &= allowed[:, tick]
        run = np.where(counts & (pred == run_class), run + 1, np.where(counts, 1, 0))
        run_class = np.where(counts, pred, -1)
        new = (run == k) & (first < 0)
        first[new], cls[new] = tick, pred[new]
    return first, cls


def closure_gate(trials: list, sample_rate: float) -> np.ndarray:
    """``(n_trials, T)`` bool: :data:`GATE_DELAY` after the encoder first read :data:`GATE_CLOSURE`."""
    allowed = np.zeros((len(trials), len(trials[0].time)), dtype=bool)
    delay = int(round(GATE_DELAY * sample_rate))
    for row, t in zip(allowed, trials):
        closed = np.flatnonzero(t.closure >= GATE_CLOSURE)
        if closed.size:
            row[closed[0] + delay :] = True
    return allowed


#: The signals a dataset trial records, as a recogniser reads them (per sample).
TRIAL_SIGNALS = {"imu": lambda t: t.imu.reshape(len(t.time), -1), "closure": lambda t: t.closure[:, None]}


def _gate_recogniser(name: str, config: dict[str, Any]):
    """The phase gate's recogniser, checked against the predictor's glove and the trials' signals."""
    from softgrasp_gym.datasets.primitive_episodes import INPUT_SETS
    from softgrasp_gym.wrappers.recognised_primitive import StreamingRecogniser

    recogniser = StreamingRecogniser(name)
    if recogniser.imu_layout != config["layout"]:
        raise ValueError(f"phase-gate recogniser {name!r} reads the {recogniser.imu_layout!r} glove, "
                         f"the predictor the {config['layout']!r} one")  # fmt: skip
    if not set(INPUT_SETS[recogniser.inputs]) <= set(TRIAL_SIGNALS):
        raise ValueError(f"phase-gate recogniser {name!r} reads {recogniser.inputs!r}; dataset trials record "
                         f"only {sorted(TRIAL_SIGNALS)}")  # fmt: skip
    return recogniser


def phase_gate_mask(recogniser, trials: list, sample_rate: float) -> np.ndarray:
    """``(n_trials, T)`` bool: where the default :class:`~softgrasp_gym.wrappers.PhaseGate`
    lets a decision count, from the recogniser's causal reading of each trial."""
    from softgrasp_gym.datasets.primitive_episodes import INPUT_SETS
    from softgrasp_gym.wrappers.recognised_primitive import PhaseGate, primitive_times

    x = np.stack([np.concatenate([TRIAL_SIGNALS[key](t) for key in INPUT_SETS[recogniser.inputs]], -1) for t in trials])
    probs = recogniser.sequences(x)
    times = primitive_times(probs, 1.0 / sample_rate)
    return PhaseGate().allowed(probs.reshape(-1, probs.shape[-1]), times.reshape(-1)).reshape(times.shape)


@dataclasses.dataclass(frozen=True)
class Replay:
    """Whole trials replayed through the online loop: each 5 Hz decision (``preds``, ``probs``:
    ``(n_ticks, n_trials[, n_classes])``, at samples ``ticks``) and each trial's first trigger
    under the paper's rule (sample ``first``, -1: never; class ``cls``)."""

    preds: np.ndarray
    probs: np.ndarray
    ticks: np.ndarray
    first: np.ndarray
    cls: np.ndarray
    window: int


def replay(model, config: dict[str, Any], trials: list, mode: str, k: int = 5, rate: float = 5.0) -> Replay:
    """Replays whole ``trials`` (of one length) sample by sample through an :class:`OnlinePredictor`."""
    lengths = {len(t.time) for t in trials}
    if len(lengths) != 1:
        raise ValueError(f"online replay needs trials of one length, got lengths {sorted(lengths)}")
    x = np.stack([t.imu for t in trials]).astype(np.float32)  # (n, T, n_imu, 6)
    online = OnlinePredictor(model, len(trials), config=config, mode=mode, k=k, inference_rate=rate)
    preds, probs, ticks = [], [], []
    first, cls = np.full(len(trials), -1), np.full(len(trials), -1)
    for step in range(x.shape[1]):
        d = online.push(x[:, step])
        if d.decided.any():
            preds.append(d.pred.copy())
            probs.append(d.probs.copy())
            ticks.append(step)
        new = d.trigger & (first < 0)
        first[new], cls[new] = step, d.pred[new]
    return Replay(np.stack(preds), np.stack(probs), np.array(ticks), first, cls, online.window)


#: Thresholds tried by :func:`calibrate_confidence`, lowest first.
CALIBRATION_GRID = tuple(np.round(np.arange(0.50, 0.995, 0.01), 2)) + (0.995, 0.999)
#: Name of the calibrated confidence rule in ``online["trigger_rules"]``.
CALIBRATED_RULE = "confidence >= {threshold:g} (calibrated: <= {target:g} % false triggers on {n} {subset} successes)"


def calibrate_confidence(model, config: dict[str, Any], trials: list, subset: str, target_pct: float, k: int = 5,
                         rate: float = 5.0) -> dict[str, Any]:  # fmt: skip
    """The lowest confidence of :data:`CALIBRATION_GRID` whose online false triggers on the
    successes of the calibration ``trials`` (named ``subset``) are at most ``target_pct`` (else
    the grid's highest). False triggers cannot rise with the threshold (a decision below it
    breaks the run), so the lowest such threshold keeps the most warnings.
    """
    successes = np.array([t.class2 == "success" for t in trials])
    if not successes.any():
        raise ValueError(f"the calibration trials ({subset}) hold no success to count false triggers on")
    run = replay(model, config, trials, "windowed", k, rate)
    success = list(model.classes).index("success")
    rates = {}
    for threshold in CALIBRATION_GRID:
        first, _ = first_triggers(run.probs, run.ticks, success, k, confidence=float(threshold))
        rates[float(threshold)] = float(100.0 * np.mean(first[successes] >= 0))
        if rates[float(threshold)] <= target_pct:
            break
    threshold = float(threshold)
    return {
        "subset": subset,
        "n_trials": len(trials),
        "n_successes": int(successes.sum()),
        "target_false_trigger_pct": float(target_pct),
        "threshold": threshold,
        "false_trigger_pct": rates[threshold],
        "reached": rates[threshold] <= target_pct,
        "false_trigger_pct_by_threshold": rates,
    }


def online_figures(model, config: dict[str, Any], trials: list, k: int = 5, rate: float = 5.0,
                   recogniser=None, calibration: dict[str, Any] | None = None) -> dict[str, Any]:  # fmt: skip
    """Replays whole trials through the online loop in both modes (see the module docstring);
    with ``recogniser`` (a :class:`~softgrasp_gym.wrappers.recognised_primitive.StreamingRecogniser`)
    also under the phase gate; with ``calibration`` (:func:`calibrate_confidence`) also under
    its threshold."""
    runs = {mode: replay(model, config, trials, mode, k, rate) for mode in ("windowed", "streaming")}
    agree = runs["windowed"].preds == runs["streaming"].preds
    windowed = runs["windowed"]
    first, cls, probs, ticks = windowed.first, windowed.cls, windowed.probs, windowed.ticks
    sample_rate = float(config["sample_rate"])
    classes = list(model.classes)
    figures = _trigger_figures(trials, first, cls, classes, sample_rate)
    success = classes.index("success")
    rules = {
        "argmax, k in a row (the paper's)": (first, cls),
        f"closure-gated ({GATE_DELAY:g} s after the encoder reads {GATE_CLOSURE:g})": first_triggers(
            probs, ticks, success, k, allowed=closure_gate(trials, sample_rate)),
        f"confidence >= {CONFIDENCE:g}": first_triggers(probs, ticks, success, k, confidence=CONFIDENCE),
        f"closure-gated and confidence >= {CONFIDENCE:g}": first_triggers(
            probs, ticks, success, k, confidence=CONFIDENCE, allowed=closure_gate(trials, sample_rate)),
    }  # fmt: skip
    if recogniser is not None:
        gate = PHASE_GATE_RULE.format(recogniser=recogniser.name)
        rules[gate] = first_triggers(probs, ticks, success, k, allowed=phase_gate_mask(recogniser, trials, sample_rate))
    if calibration is not None:
        name = CALIBRATED_RULE.format(threshold=calibration["threshold"], target=calibration["target_false_trigger_pct"],
                                      n=calibration["n_successes"], subset=calibration["subset"])
        rules[name] = first_triggers(probs, ticks, success, k, confidence=calibration["threshold"])
    phases = _false_trigger_phases(trials, first)
    return {
        "inference_rate_hz": rate,
        "k": k,
        "window": windowed.window,
        "n_trials": len(trials),
        "n_decisions": int(agree.size),
        "streaming_agreement_pct": _pct(agree.sum(), agree.size),
        **figures,
        "successes_false_trigger_phase": phases,
        "trigger_rules": {name: _trigger_figures(trials, f, c, classes, sample_rate) for name, (f, c) in rules.items()},
    }


def _false_trigger_phases(trials: list, first: np.ndarray) -> dict[str, int]:
    """Phase (the label's) at the first trigger of each falsely triggered success trial."""
    from softgrasp_gym.physics.labels import PHASES

    counts: dict[str, int] = {}
    for t, step in zip(trials, first):
        if t.class2 == "success" and step >= 0:
            name = PHASES[int(t.phase[step])]
            counts[name] = counts.get(name, 0) + 1
    return counts


def _trigger_figures(trials: list, first: np.ndarray, cls: np.ndarray, classes: list[str],
                     sample_rate: float) -> dict[str, Any]:  # fmt: skip
    """Trigger figures of one rule: failures triggered before the drop (with the right class),
    the lead time, false triggers on successes and the online trial accuracy."""
    fail_rows, success_rows = [], []
    for t, step, c in zip(trials, first, cls):
        event = _event_index(t)
        triggered = step >= 0 and (event is None or step < event)
        if t.class2 == "success":
            success_rows.append(step >= 0)
            continue
        wanted = _trigger_class_of(classes, t)
        lead = None if step < 0 or event is None else (event - step) / sample_rate
        fail_rows.append((triggered, triggered and c == wanted, lead))
    n_f, n_s = len(fail_rows), len(success_rows)
    correct = sum(r[1] for r in fail_rows) + sum(not r for r in success_rows)
    leads = [r[2] for r in fail_rows if r[0] and r[2] is not None]
    return {
        "n_failures": n_f,
        "n_successes": n_s,
        "failures_triggered_before_drop_pct": _pct(sum(r[0] for r in fail_rows), n_f),
        "failures_triggered_right_class_pct": _pct(sum(r[1] for r in fail_rows), n_f),
        "mean_trigger_lead_s": float(np.mean(leads)) if leads else None,
        "median_trigger_lead_s": float(np.median(leads)) if leads else None,
        "successes_false_trigger_pct": _pct(sum(success_rows), n_s),
        "online_trial_accuracy_pct": _pct(correct, n_f + n_s),
    }


def _fmt(v: float | None, unit: str = "%") -> str:
    if v is None:
        return "n/a"
    return f"{v:.1f}{unit}" if unit == "%" else f"{v:.2f} {unit}"


def comparison_markdown(result: dict[str, Any]) -> str:
    """The measured figures beside the papers' (reference numbers labelled as such)."""
    arch = result["arch"]
    lines = [
        f"# {arch} evaluation vs the papers",
        "",
        f"Measured here: {result['n_items']} items ({result['subset']} subset) of `{result['data']['path']}`. "
        "Paper columns are the papers' reported numbers (reference only, not measured here).",
        "",
    ]
    if arch == "gru":
        ref = PAPER["averta2021"]["gru_test_accuracy_pct"]
        lines += ["| metric | measured | paper (Averta 2021), Delta 1 / 2 / 3 s |", "|---|---|---|"]
        lines.append(f"| test accuracy, Delta {result['delta']} s | {_fmt(result['sequence']['accuracy_pct'])} | "
                     f"{ref['1']:.0f}% / {ref['2']:.0f}% / {ref['3']:.0f}% |")  # fmt: skip
    else:
        ref = PAPER["arapi2020"]
        lines += ["| metric | measured | paper (Arapi 2020), SoftHand / RBO / mixed |", "|---|---|---|"]

        def hands(d):
            return " / ".join(f"{d[k]:g}%" if k in d else "-" for k in ("SoftHand", "RBO", "mixed"))

        if arch == "classifier":
            lines.append(f"| classifier trial accuracy | {_fmt(result['trial']['accuracy_pct'])} | "
                         f"{hands(ref['classifier_accuracy_pct'])} |")  # fmt: skip
        else:
            f, s = result["failures"], result["successes"]
            lines += [
                f"| predictor per-step accuracy | {_fmt(result['step']['accuracy_pct'])} | "
                f"{hands(ref['predictor_step_accuracy_pct'])} |",
                f"| trial accuracy (any failure predicted) | {_fmt(result['trial']['accuracy_pct'])} | - |",
                f"| failures detected before the drop | {_fmt(f['detected_before_drop_pct'])} | "
                f"{hands(ref['predictor_failures_detected_before_pct'])} |",
                f"| mean anticipation | {_fmt(f['mean_anticipation_s'], 's')} | - / - / "
                f"{ref['predictor_mean_anticipation_s']['mixed']:g} s |",
                f"| success trials without false alarm | {_fmt(s['no_false_alarm_pct'])} | "
                f"{hands(ref['predictor_success_no_false_alarm_pct'])} |",
            ]
    online = result.get("online")
    if online:
        lines += [
            "",
            f"Online loop ({online['inference_rate_hz']:g} Hz, k = {online['k']}, FIFO {online['window']} samples), "
            f"{online['n_trials']} whole trials replayed:",
            "",
            "| online metric | measured |",
            "|---|---|",
            f"| streaming / windowed decision agreement | {_fmt(online['streaming_agreement_pct'])} "
            f"of {online['n_decisions']} |",
            f"| failures triggered before the drop | {_fmt(online['failures_triggered_before_drop_pct'])} |",
            f"| ... with the right class | {_fmt(online['failures_triggered_right_class_pct'])} |",
            f"| mean trigger lead (drop - trigger) | {_fmt(online['mean_trigger_lead_s'], 's')} |",
            f"| false triggers on success trials | {_fmt(online['successes_false_trigger_pct'])} |",
            f"| online trial accuracy | {_fmt(online['online_trial_accuracy_pct'])} |",
            "",
            f"False triggers on successes by phase at the trigger: {online['successes_false_trigger_phase'] or 'none'}.",
            "",
            "| trigger rule | false triggers on successes | failures triggered before the drop | ... right class "
            "| mean lead | online trial accuracy |",
            "|---|---|---|---|---|---|",
            *(f"| {name} | {_fmt(r['successes_false_trigger_pct'])} | {_fmt(r['failures_triggered_before_drop_pct'])} "
              f"| {_fmt(r['failures_triggered_right_class_pct'])} | {_fmt(r['mean_trigger_lead_s'], 's')} "
              f"| {_fmt(r['online_trial_accuracy_pct'])} |" for name, r in online["trigger_rules"].items()),
        ]
    return "\n".join(lines) + "\n"


def _plot_confusion(conf: list[list[int]], labels: list[str], path: pathlib.Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    m = np.asarray(conf)
    fig, ax = plt.subplots(figsize=(4 + 0.5 * len(labels), 3.5 + 0.5 * len(labels)))
    ax.imshow(m, cmap="Blues")
    for (i, j), v in np.ndenumerate(m):
        ax.text(j, i, str(v), ha="center", va="center")
    ax.set_xticks(range(len(labels)), labels)
    ax.set_yticks(range(len(labels)), labels)
    ax.set_xlabel("predicted")
    ax.set_ylabel("true")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _plot_histogram(values: list[float], path: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.5))
    if values:
        ax.hist(values, bins=min(20, max(1, len(values))))
        ax.axvline(float(np.mean(values)), color="k", linestyle="--", label=f"mean {np.mean(values):.2f} s")
        ax.legend()
    else:
        ax.text(0.5, 0.5, "no failure predicted", ha="center", va="center", transform=ax.transAxes)
    ax.set_xlabel("anticipation (event - first predicted failure), s")
    ax.set_ylabel("failure trials")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


__all__ = ["COMPARISON", "EVALUATION", "PAPER", "comparison_markdown", "evaluate"]
