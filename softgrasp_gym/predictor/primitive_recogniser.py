"""Action-primitive recognisers on the glove and proprioception (DeepDynamicHand, issue 15).

DeepDynamicHand encodes each video frame with a CNN and runs three LSTM layers (256, 256,
128) over the sequence: 85 % normalised per-frame accuracy, where an SVM on single frames gets
66 %. Here the per-sample inputs are the glove's newest sample and the hand's proprioception
(:func:`~softgrasp_gym.datasets.primitive_episodes.features`, standardised with the training
set's mean and deviation): :class:`PrimitiveLSTM` is the same three causal LSTM layers and a
linear read-out, trained on whole episodes with class-balanced cross-entropy;
:func:`train_svm` the per-frame baseline (scikit-learn's RBF ``SVC``, balanced classes, on a
seeded subsample of the training frames). :func:`normalised_accuracy` is the mean of the
per-class recalls (DeepDynamicHand's normalised accuracy) with the row-normalised confusion
matrix. The LSTM is saved as safetensors (canonical bytes, float16 weights) with a JSON config.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import pathlib

import numpy as np
import torch
from torch import nn

from softgrasp_gym.io import atomic_write_bytes, atomic_write_text
from softgrasp_gym.physics.primitive_labels import PRIMITIVES
from softgrasp_gym.tensor_files import save_tensors

HIDDEN = (256, 256, 128)
#: The shipped recogniser (``weights/<name>/``, written by scripts/train_primitive_recogniser.py)
#: and the sha256 of its weights, recorded here: a regenerated config beside altered weights fails.
SHIPPED = "softhand-arapi16-primitive-lstm"
SHIPPED_SHA256 = "14b83fd73266e329053495bf4ac9b0698c4ce9241b1772dab4b1b1b0c6c61cf7"


class PrimitiveLSTM(nn.Module):
    """Three unidirectional LSTM layers and a linear read-out: ``(B, T, n_inputs) -> (B, T, 6)`` logits."""

    def __init__(self, n_inputs: int, hidden: tuple[int, ...] = HIDDEN) -> None:
        super().__init__()
        sizes = (n_inputs, *hidden)
        self.layers = nn.ModuleList(nn.LSTM(a, b, batch_first=True) for a, b in zip(sizes[:-1], sizes[1:]))
        self.head = nn.Linear(hidden[-1], len(PRIMITIVES))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        for layer in self.layers:
            x, _ = layer(x)
        return self.head(x)


@dataclasses.dataclass(frozen=True)
class Standardiser:
    """Per-input mean and deviation of the training samples (deviation floored at 1e-6)."""

    mean: np.ndarray
    std: np.ndarray

    @classmethod
    def fit(cls, sequences: list[np.ndarray]) -> Standardiser:
        x = np.concatenate(sequences)
        return cls(x.mean(axis=0).astype(np.float32), np.maximum(x.std(axis=0), 1e-6).astype(np.float32))

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return ((x - self.mean) / self.std).astype(np.float32)


def class_weights(labels: list[np.ndarray]) -> np.ndarray:
    """Inverse class frequency, mean 1 over the classes present (absent classes: 0)."""
    counts = np.bincount(np.concatenate(labels), minlength=len(PRIMITIVES)).astype(float)
    weights = np.where(counts > 0, 1.0 / np.maximum(counts, 1.0), 0.0)
    return weights / weights[counts > 0].mean()


def train_lstm(inputs: list[np.ndarray], labels: list[np.ndarray], seed: int, epochs: int = 30,
               batch: int = 8, lr: float = 2e-3) -> tuple[PrimitiveLSTM, Standardiser, list[float]]:
    """Train on whole episodes (padded, masked); the model, its standardiser and the loss per epoch."""
    if len(inputs) != len(labels) or not inputs:
        raise ValueError(f"need as many label sequences as input sequences (>= 1), got {len(inputs)} and {len(labels)}")
    if epochs < 1 or batch < 1:
        raise ValueError(f"epochs and batch must be >= 1, got {epochs} and {batch}")
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    norm = Standardiser.fit(inputs)
    model = PrimitiveLSTM(inputs[0].shape[1])
    optimiser = torch.optim.Adam(model.parameters(), lr=lr)
    loss_fn = nn.CrossEntropyLoss(weight=torch.tensor(class_weights(labels), dtype=torch.float32), ignore_index=-1)
    history = []
    for _ in range(epochs):
        total = 0.0
        for chunk in np.array_split(rng.permutation(len(inputs)), max(1, len(inputs) // batch)):
            x, y = _pad([norm(inputs[i]) for i in chunk], [labels[i] for i in chunk])
            optimiser.zero_grad()
            loss = loss_fn(model(x).reshape(-1, len(PRIMITIVES)), y.reshape(-1))
            loss.backward()
            nn.utils.clip_grad_norm_(model.parameters(), 1.0)
            optimiser.step()
            total += loss.item() * len(chunk)
        history.append(total / len(inputs))
    return model, norm, history


def _pad(xs: list[np.ndarray], ys: list[np.ndarray]) -> tuple[torch.Tensor, torch.Tensor]:
    n = max(len(x) for x in xs)
    x = np.zeros((len(xs), n, xs[0].shape[1]), dtype=np.float32)
    y = np.full((len(xs), n), -1, dtype=np.int64)
    for i, (a, b) in enumerate(zip(xs, ys)):
        x[i, : len(a)], y[i, : len(b)] = a, b
    return torch.from_numpy(x), torch.from_numpy(y)


@torch.no_grad()
def predict_lstm(model: PrimitiveLSTM, norm: Standardiser, inputs: list[np.ndarray]) -> list[np.ndarray]:
    """Per-sample predicted primitive indices of each episode (causal: each from its past)."""
    model.eval()
    return [model(torch.from_numpy(norm(x))[None]).argmax(-1)[0].numpy() for x in inputs]


def train_svm(inputs: list[np.ndarray], labels: list[np.ndarray], seed: int, max_frames: int = 6000):
    """The per-frame baseline: standardised inputs, RBF SVC with balanced class weights, fit on
    at most ``max_frames`` training frames drawn without replacement (seeded)."""
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    x, y = np.concatenate(inputs), np.concatenate(labels)
    keep = np.random.default_rng(seed).permutation(len(y))[:max_frames]
    svm = make_pipeline(StandardScaler(), SVC(kernel="rbf", class_weight="balanced", random_state=seed))
    return svm.fit(x[keep], y[keep])


def normalised_accuracy(y_true: np.ndarray, y_pred: np.ndarray) -> tuple[float, dict[str, float], np.ndarray]:
    """Mean per-class recall over the classes present, the recalls, the row-normalised confusion
    matrix (rows: true primitive, columns: predicted; rows of absent classes are zeros)."""
    y_true, y_pred = np.asarray(y_true), np.asarray(y_pred)
    if y_true.shape != y_pred.shape or y_true.size == 0:
        raise ValueError(f"need equal, non-empty label arrays, got {y_true.shape} and {y_pred.shape}")
    k = len(PRIMITIVES)
    confusion = np.zeros((k, k))
    np.add.at(confusion, (y_true, y_pred), 1.0)
    counts = confusion.sum(axis=1)
    confusion = np.divide(confusion, counts[:, None], out=np.zeros_like(confusion), where=counts[:, None] > 0)
    recalls = {PRIMITIVES[i]: float(confusion[i, i]) for i in range(k) if counts[i] > 0}
    return float(np.mean(list(recalls.values()))), recalls, confusion


def save_recogniser(directory: str | pathlib.Path, model: PrimitiveLSTM, norm: Standardiser, config: dict) -> str:
    """Write ``recogniser.safetensors`` (float16 weights, float32 standardiser) and
    ``config.json`` (with the file's sha256); the sha256."""
    directory = pathlib.Path(directory)
    tensors = {f"model.{k}": v.detach().to(torch.float16).contiguous() for k, v in model.state_dict().items()}
    tensors["norm.mean"], tensors["norm.std"] = torch.from_numpy(norm.mean), torch.from_numpy(norm.std)
    data = save_tensors(tensors, {"primitives": json.dumps(PRIMITIVES)})
    atomic_write_bytes(directory / "recogniser.safetensors", data)
    digest = hashlib.sha256(data).hexdigest()
    atomic_write_text(directory / "config.json", json.dumps({**config, "sha256": digest}, indent=2, sort_keys=True) + "\n")
    return digest


def load_recogniser(directory: str | pathlib.Path) -> tuple[PrimitiveLSTM, Standardiser, dict]:
    """The model (strict keys), standardiser and config written by :func:`save_recogniser`;
    ValueError if the weights' sha256 does not match the config's."""
    from safetensors.torch import load

    directory = pathlib.Path(directory)
    config = json.loads((directory / "config.json").read_text())
    data = (directory / "recogniser.safetensors").read_bytes()
    if hashlib.sha256(data).hexdigest() != config["sha256"]:
        raise ValueError(f"{directory / 'recogniser.safetensors'} does not match the sha256 in its config.json")
    tensors = load(data)
    model = PrimitiveLSTM(int(config["n_inputs"]), tuple(config["hidden"]))
    weights = {k[len("model."):]: v.float() for k, v in tensors.items() if k.startswith("model.")}
    if not all(torch.isfinite(v).all() for v in weights.values()):
        raise ValueError(f"{directory / 'recogniser.safetensors'} holds non-finite weights")
    model.load_state_dict(weights, strict=True)
    return model, Standardiser(tensors["norm.mean"].numpy(), tensors["norm.std"].numpy()), config


def load_shipped(directory: str | pathlib.Path | None = None) -> tuple[PrimitiveLSTM, Standardiser, dict]:
    """The shipped recogniser (from ``directory``, default the package's copy), its weights
    checked against :data:`SHIPPED_SHA256`."""
    directory = pathlib.Path(directory) if directory is not None else pathlib.Path(__file__).parent / "weights" / SHIPPED
    model, norm, config = load_recogniser(directory)
    if config["sha256"] != SHIPPED_SHA256:
        raise ValueError(f"{directory} is not the shipped recogniser (sha256 {config['sha256']}, expected {SHIPPED_SHA256})")
    return model, norm, config
