"""Training of the papers' predictors on a stored dataset (``softgrasp predictor train``).

Settings (``../shared/docs/SEED-DIGEST.md`` sections 1-2) are the defaults of
:data:`DEFAULTS`: classifier C Adam lr 1e-3 batch 10, predictor P RMSprop lr 1e-4 batch 8,
both 30 epochs (Arapi et al. 2020); GRU Adam (lr 1e-3, the PyTorch default; the paper gives
none) with cross-entropy and early stopping (Averta et al. 2021), batch 8 (not given).

Data views and splits:

- ``classifier`` / ``predictor``: whole trials (:func:`~softgrasp_gym.datasets.segment.sequences`),
  an 80/20 train/test split stratified by the 2-class label, with ``val_fraction`` (default
  0.2) of the train part held out for early stopping, i.e. 64/16/20. The classifier learns
  the trial label; the predictor the per-sample label ``Y`` (cross-entropy over all steps).
- ``gru``: 3-class segments (:func:`~softgrasp_gym.datasets.segment.segment`, ``lead`` mode
  by default: 2 s segments, each failure's ending exactly ``delta`` before its drop, the
  paper's cut; ``segment_mode="aligned"`` for the start-aligned rule, ``"stream"`` to add
  success windows from the whole streams, as the online loop sees them) and Averta's
  stratified 56/24/20 split of the trials (a trial's segments stay in one part); the loss is
  the cross-entropy of the last step's logits (the sequence decision).

Early stopping: after each epoch the validation loss is computed; the weights of the best
epoch are kept and training stops after ``patience`` epochs without an improvement of more
than :data:`MIN_DELTA` (a loss creeping towards zero does not hold training open). The input
normalisation is fit on the training split only. Everything is seeded from ``seed``
(``torch.manual_seed`` and a numpy ``Generator`` for the batch order), so one machine gives
identical weights for identical arguments.

Fine-tuning (paper 1's retraining on two unseen objects): ``init`` starts from a
checkpoint's weights and keeps its input normalisation; ``objects`` restricts the training
file to the trials of those objects (the same restriction applies before the split).

The checkpoint is written into a temporary sibling directory and renamed to ``out`` at the
end, so a failed run leaves nothing behind.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
import os
import pathlib
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch import nn

from softgrasp_gym.io import atomic_directory, check_writable
from softgrasp_gym.predictor import checkpoint
from softgrasp_gym.predictor.networks import build_model, normalization_from_data

ARCHS = ("classifier", "predictor", "gru")
DELTAS = (1, 2, 3)
METRICS = "metrics.jsonl"

#: The papers' optimiser settings per architecture.
DEFAULTS: dict[str, dict[str, Any]] = {
    "classifier": {"optimizer": "adam", "lr": 1e-3, "batch_size": 10, "epochs": 30},
    "predictor": {"optimizer": "rmsprop", "lr": 1e-4, "batch_size": 8, "epochs": 30},
    "gru": {"optimizer": "adam", "lr": 1e-3, "batch_size": 8, "epochs": 30},
}
DEFAULT_PATIENCE = 5
MIN_DELTA = 1e-4  # validation-loss decrease that counts as an improvement for early stopping
DEFAULT_VAL_FRACTION = 0.2
DEFAULT_SEGMENT_MODE = "lead"  # GRU segments (softgrasp_gym.datasets.segment.segment)


def file_sha256(path: str | os.PathLike) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


@dataclass
class Split:
    """Arrays of one data view and its ``train``/``val``/``test`` positions."""

    x: np.ndarray  # (n, T, n_imu, 6)
    target: np.ndarray  # classifier/gru: (n,); predictor: (n, T)
    positions: dict[str, np.ndarray]
    classes: tuple[str, ...]
    trial_index: np.ndarray
    weight: np.ndarray | None = None  # (n,) loss weights (GRU segments); None: all 1


def select_objects(dataset, objects=None, exclude=None):
    """``dataset`` restricted to the trials of ``objects`` and without those of ``exclude``.

    Raises:
        ValueError: an object that no trial of the file uses, or nothing left.
    """
    if not objects and not exclude:
        return dataset
    present = sorted({t.meta["object"] for t in dataset})
    for name in [*(objects or ()), *(exclude or ())]:
        if name not in present:
            raise ValueError(f"no trial of {dataset.path} uses object {name!r}; its objects are {present}")
    keep = [t for t in dataset if (not objects or t.meta["object"] in objects)
            and t.meta["object"] not in (exclude or ())]  # fmt: skip
    if not keep:
        raise ValueError(f"no trial of {dataset.path} is left after selecting objects={objects} exclude={exclude}")
    return dataclasses.replace(dataset, trials=keep)


def split_fractions(arch: str, val_fraction: float = DEFAULT_VAL_FRACTION) -> tuple[float, float, float]:
    if arch == "gru":
        return (0.56, 0.24, 0.20)
    return (0.8 * (1 - val_fraction), 0.8 * val_fraction, 0.2)


def data_view(
    dataset,
    arch: str,
    delta: int | None,
    seed: int,
    val_fraction: float = DEFAULT_VAL_FRACTION,
    need_split: bool = True,
    segment_mode: str = DEFAULT_SEGMENT_MODE,
) -> Split:
    """The training view of ``dataset`` for ``arch`` and its seeded stratified split.

    ``need_split=False`` (evaluation on another file) skips the non-empty train/val check.

    Raises:
        ValueError: the dataset does not fit the architecture (e.g. no 3-class segments for
            the GRU at this delta, a single class, too few trials for the split).
    """
    from softgrasp_gym.datasets.segment import segment, sequences, stratified_split

    if arch not in ARCHS:
        raise ValueError(f"unknown architecture {arch!r}; expected one of {ARCHS}")
    if len(dataset) == 0:
        raise ValueError("the dataset holds no trials")
    if arch == "gru":
        if delta not in DELTAS:
            raise ValueError(f"the GRU needs delta in {DELTAS} seconds, got {delta!r}")
        try:
            segs = segment(dataset, float(delta), mode=segment_mode)
        except ValueError as exc:
            raise ValueError(f"the dataset has no usable 3-class segments for delta={delta} s: {exc}") from None
        present = sorted(set(segs.label.tolist()))
        if len(present) < 2:
            raise ValueError(
                f"3-class segments for delta={delta} s hold a single class ({segs.class_counts()}); "
                "the GRU needs at least two"
            )
        x, target, classes, trial_index = segs.x, segs.label, segs.classes, segs.trial_index
        weight = segs.weight if segs.extra.any() else None  # all 1 without mode stream's extra windows
        positions = segs.split(split_fractions(arch, val_fraction), seed)
    else:
        weight = None
        if delta is not None:
            raise ValueError(f"--delta applies to the GRU only, not to {arch!r}")
        seqs = sequences(dataset)
        if len(set(seqs.class2.tolist())) < 2:
            raise ValueError(f"the {arch} needs both success and failure trials; the dataset has one class only")
        x, classes, trial_index = seqs.x, seqs.classes, seqs.trial_index
        target = seqs.class2 if arch == "classifier" else seqs.y.astype(np.int64)
        positions = stratified_split(seqs.class2, split_fractions(arch, val_fraction), seed)
    for name in ("train", "val") if need_split else ():
        if len(positions[name]) == 0:
            raise ValueError(f"too few trials ({len(np.unique(trial_index))}) for a non-empty {name} split")
    return Split(np.asarray(x, np.float32), np.asarray(target, np.int64), positions, tuple(classes), trial_index,
                 weight)  # fmt: skip


def _weights_sha(directory: str | os.PathLike) -> str:
    return file_sha256(pathlib.Path(directory) / checkpoint.WEIGHTS)


def _loss(model, arch: str, xb: torch.Tensor, yb: torch.Tensor, wb: torch.Tensor | None = None) -> torch.Tensor:
    """Mean cross-entropy of a batch (weighted by ``wb``, the items' loss weights, if given)."""
    if arch == "classifier":
        logits = model(xb)
        return nn.functional.cross_entropy(logits, yb)
    if arch == "gru":
        if wb is None:
            return nn.functional.cross_entropy(model.sequence_logits(xb), yb)
        return (nn.functional.cross_entropy(model.sequence_logits(xb), yb, reduction="none") * wb).sum() / wb.sum()
    logits = model(xb)  # (B, T, 2)
    return nn.functional.cross_entropy(logits.reshape(-1, logits.shape[-1]), yb.reshape(-1))


def _predict(model, arch: str, xb: torch.Tensor) -> torch.Tensor:
    if arch == "gru":
        return model.sequence_logits(xb).argmax(-1)
    return model(xb).argmax(-1)


def _evaluate(model, arch, x, y, batch_size, w=None) -> tuple[float, float]:
    """Mean loss (weighted by ``w``, the items' loss weights, else by items) and accuracy (per
    item; per step for the predictor)."""
    model.eval()
    total, weight, correct, count = 0.0, 0.0, 0, 0
    with torch.no_grad():
        for i in range(0, len(x), batch_size):
            xb, yb = torch.from_numpy(x[i : i + batch_size]), torch.from_numpy(y[i : i + batch_size])
            wb = None if w is None else torch.from_numpy(w[i : i + batch_size])
            batch_weight = len(xb) if wb is None else float(wb.sum())
            total += float(_loss(model, arch, xb, yb, wb)) * batch_weight
            weight += batch_weight
            pred = _predict(model, arch, xb)
            correct += int((pred == yb).sum())
            count += yb.numel()
    return total / weight, correct / count


def train(
    arch: str,
    data: str | os.PathLike,
    out: str | os.PathLike,
    delta: int | None = None,
    epochs: int | None = None,
    seed: int = 0,
    patience: int | None = DEFAULT_PATIENCE,
    hparams: dict[str, Any] | None = None,
    lr: float | None = None,
    batch_size: int | None = None,
    val_fraction: float = DEFAULT_VAL_FRACTION,
    progress: bool = True,
    init: str | os.PathLike | None = None,
    objects: list[str] | None = None,
    weights_dtype: str = "float32",
    segment_mode: str = DEFAULT_SEGMENT_MODE,
) -> dict[str, Any]:
    """Trains ``arch`` on the dataset file ``data`` and writes a checkpoint to ``out``.

    Args:
        delta: GRU anticipation (1, 2, 3 s; default 1); must be ``None`` for the others.
        epochs: maximum epochs (default: the paper's 30); early stopping may stop sooner.
        patience: epochs without a better validation loss before stopping; ``None``
            disables early stopping (the best-validation weights are still kept).
        hparams: overrides of the network's constructor arguments (e.g. tiny test models).
        lr, batch_size: override the papers' optimiser settings.
        init: checkpoint directory to fine-tune from (same architecture, layout, classes
            and delta); its normalisation is kept.
        objects: train on the trials of these objects only.
        weights_dtype: storage dtype of the saved weights (``float16`` halves the file).
        segment_mode: GRU segmentation rule (``lead``, ``stream``: ``lead`` plus windows from the
            successes' whole streams, or ``aligned``; ``paper`` leaks).

    Returns:
        The checkpoint config as written.

    Raises:
        ValueError: bad arguments, a missing / corrupt dataset, a dataset that does not fit
            the architecture, or an ``out`` that exists and is not an empty folder or cannot be
            written. Nothing is written then.
    """
    from softgrasp_gym.datasets.storage import load_dataset

    if arch not in ARCHS:
        raise ValueError(f"unknown architecture {arch!r}; expected one of {ARCHS}")
    settings = dict(DEFAULTS[arch])
    if arch == "gru" and delta is None:
        delta = 1
    if epochs is not None:
        settings["epochs"] = epochs
    if lr is not None:
        settings["lr"] = lr
    if batch_size is not None:
        settings["batch_size"] = batch_size
    for key in ("epochs", "batch_size"):
        v = settings[key]
        if isinstance(v, bool) or not isinstance(v, int) or v <= 0:
            raise ValueError(f"{key} must be a positive integer, got {v!r}")
    if not (isinstance(settings["lr"], (int, float)) and np.isfinite(settings["lr"]) and settings["lr"] > 0):
        raise ValueError(f"lr must be a positive number, got {settings['lr']!r}")
    if patience is not None and (isinstance(patience, bool) or not isinstance(patience, int) or patience <= 0):
        raise ValueError(f"patience must be a positive integer or None, got {patience!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    if not 0.0 < val_fraction < 1.0:
        raise ValueError(f"val_fraction must be in (0, 1), got {val_fraction!r}")
    if weights_dtype not in checkpoint.WEIGHT_DTYPES:
        raise ValueError(f"weights_dtype must be one of {sorted(checkpoint.WEIGHT_DTYPES)}, got {weights_dtype!r}")
    if init is not None and hparams:
        raise ValueError("hparams cannot be combined with init: the network comes from the checkpoint")
    hparams = dict(hparams or {})
    fixed = sorted(set(hparams) & {"n_imu", "classes", "delta"})
    if fixed:
        raise ValueError(f"hparams may not set {fixed}: they come from the dataset and --delta")
    out = check_writable(out, directory=True)
    if out.exists() and any(out.iterdir()):
        raise ValueError(f"output {out} already exists and is not an empty directory")

    data = pathlib.Path(data)
    dataset = select_objects(load_dataset(data), objects)
    sha = file_sha256(data)
    view = data_view(dataset, arch, delta, seed, val_fraction, segment_mode=segment_mode)
    layout = dataset.attrs["imu_layout"]
    rate = float(dataset.attrs.get("sample_rate", checkpoint.DEFAULT_SAMPLE_RATE))
    n_imu = view.x.shape[2]

    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    kwargs = dict(n_imu=n_imu, classes=list(view.classes))
    if arch == "gru":
        kwargs["delta"] = delta
    kwargs.update(hparams)
    tr, va = view.positions["train"], view.positions["val"]
    if init is None:
        model = build_model(arch, kwargs)
        model.set_normalization(*normalization_from_data(view.x[tr]))
    else:
        model, start = checkpoint.load(init)
        for key, want in (("arch", arch), ("layout", layout), ("classes", list(view.classes)), ("delta", delta)):
            if start.get(key) != want:
                raise ValueError(f"init checkpoint {init} has {key}={start.get(key)!r}; this training needs {want!r}")
    x_tr, y_tr = view.x[tr], view.target[tr]
    x_va, y_va = view.x[va], view.target[va]
    w_tr, w_va = (None, None) if view.weight is None else (view.weight[tr], view.weight[va])

    params = model.parameters()
    if settings["optimizer"] == "adam":
        opt = torch.optim.Adam(params, lr=settings["lr"])
    else:
        opt = torch.optim.RMSprop(params, lr=settings["lr"])

    with atomic_directory(out) as tmp:
        from tqdm import tqdm

        best_loss, best_state, best_epoch, stale = float("inf"), None, 0, 0
        epochs_run = 0
        bar = tqdm(range(1, settings["epochs"] + 1), desc=f"train {arch}", disable=not progress, unit="epoch")
        with open(tmp / METRICS, "w") as log:
            for epoch in bar:
                t0 = time.perf_counter()
                model.train()
                order = rng.permutation(len(x_tr))
                total, n_seen = 0.0, 0
                for i in range(0, len(order), settings["batch_size"]):
                    idx = order[i : i + settings["batch_size"]]
                    xb, yb = torch.from_numpy(x_tr[idx]), torch.from_numpy(y_tr[idx])
                    wb = None if w_tr is None else torch.from_numpy(w_tr[idx])
                    opt.zero_grad()
                    loss = _loss(model, arch, xb, yb, wb)
                    loss.backward()
                    opt.step()
                    batch_weight = len(idx) if wb is None else float(wb.sum())
                    total += loss.item() * batch_weight
                    n_seen += batch_weight
                train_loss = total / n_seen
                _, train_acc = _evaluate(model, arch, x_tr, y_tr, settings["batch_size"], w_tr)
                val_loss, val_acc = _evaluate(model, arch, x_va, y_va, settings["batch_size"], w_va)
                epochs_run = epoch
                improved = val_loss < best_loss
                stale = 0 if val_loss < best_loss - MIN_DELTA else stale + 1
                if improved:
                    best_loss, best_epoch = val_loss, epoch
                    best_state = copy.deepcopy(model.state_dict())
                row = dict(epoch=epoch, train_loss=train_loss, train_acc=train_acc, val_loss=val_loss,
                           val_acc=val_acc, best=improved, seconds=round(time.perf_counter() - t0, 3))  # fmt: skip
                log.write(json.dumps(row) + "\n")
                log.flush()
                bar.set_postfix(loss=f"{train_loss:.3f}", val_loss=f"{val_loss:.3f}", val_acc=f"{val_acc:.3f}")
                if patience is not None and stale >= patience:
                    break
        model.load_state_dict(best_state)
        val_loss, val_acc = _evaluate(model, arch, x_va, y_va, settings["batch_size"], w_va)
        train_loss, train_acc = _evaluate(model, arch, x_tr, y_tr, settings["batch_size"], w_tr)
        config = {
            "layout": layout,
            "sample_rate": rate,
            "window": int(view.x.shape[1]),
            "dataset": {"path": str(data), "sha256": sha, "protocol": dataset.attrs.get("protocol")},
            "seed": seed,
            "objects": sorted(objects) if objects else None,
            "init": None if init is None else {"path": str(init), "weights_sha256": _weights_sha(init)},
            "split": {
                "fractions": list(split_fractions(arch, val_fraction)),
                "val_fraction": None if arch == "gru" else val_fraction,
                "stratified_by": "class3" if arch == "gru" else "class2",
                "sizes": {k: int(len(v)) for k, v in view.positions.items()},
                "segment_mode": segment_mode if arch == "gru" else None,
            },
            "training": dict(settings, patience=patience, epochs_run=epochs_run, best_epoch=best_epoch),
            "epochs_run": epochs_run,
            "final_metrics": {"train_loss": train_loss, "train_acc": train_acc, "val_loss": val_loss,
                              "val_acc": val_acc, "best_epoch": best_epoch},  # fmt: skip
        }
        written = checkpoint.save(model, config, tmp, weights_dtype=weights_dtype)
    return written


__all__ = ["ARCHS", "DEFAULTS", "DELTAS", "Split", "data_view", "file_sha256", "select_objects", "split_fractions", "train"]
