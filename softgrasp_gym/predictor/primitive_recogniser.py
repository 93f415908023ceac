"""Action-primitive recognisers on the glove and proprioception, and on rendered frames
(DeepDynamicHand, issue 15).

DeepDynamicHand encodes each video frame with a CNN and runs three LSTM layers (256, 256,
128) over the sequence: 85 % normalised per-frame accuracy, where an SVM on single frames gets
66 %. Here:

* :class:`PrimitiveLSTM`: the same three causal LSTM layers and a linear read-out on a named
  input set of per-sample signals (:func:`~softgrasp_gym.datasets.primitive_episodes.features`,
  standardised with the training set's mean and deviation), trained on whole episodes with
  class-balanced cross-entropy (:func:`train_lstm`).
* :class:`FramePrimitiveLSTM`: a small CNN frame encoder (:class:`FrameEncoder`, three strided
  convolutions and a 128-unit projection) under the same LSTM, trained end to end on frame
  sequences taken every ``stride``-th sample (a random phase per episode and epoch), pixels
  standardised per pixel and channel (:func:`train_frames`); :func:`predict_frames` holds each
  prediction for the ``stride`` samples up to the next frame (causal), so it labels every sample.
* :func:`train_svm`: the per-frame baseline (scikit-learn's RBF ``SVC``, balanced classes, on a
  seeded subsample of the training frames).
* the simplest baselines: :func:`majority_class` and :func:`time_lookup` (the most common
  training label at each step index, optionally class-balanced), which read no sensor.

:func:`normalised_accuracy` is the mean of the per-class recalls (DeepDynamicHand's normalised
accuracy) with the row-normalised confusion matrix; :func:`bootstrap_accuracies` resamples test
episodes (the same draws for every recogniser, so differences are paired) and
:func:`interval` reads a percentile interval off them. Both networks are saved as safetensors
(canonical bytes, float16 weights, float32 standardiser) with a JSON config that records its
``kind`` (``glove`` or ``frames``), ``inputs`` and ``imu_layout``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import pathlib
from collections.abc import Mapping

import numpy as np
import torch
from torch import nn

from softgrasp_gym.io import atomic_write_bytes, atomic_write_text
from softgrasp_gym.physics.primitive_labels import PRIMITIVES
from softgrasp_gym.tensor_files import save_tensors

HIDDEN = (256, 256, 128)
#: The frame encoder: output channels of its stride-2 convolutions (5x5, then 3x3) and the
#: size of its projection (the LSTM's input).
CONV_CHANNELS = (16, 32, 32)
FRAME_FEATURES = 128
#: Floor of the frames' per-pixel deviation (of 255): pixels that hardly change in training
#: (table, background) are not amplified into noise.
PIXEL_STD_FLOOR = 16.0
KINDS = ("glove", "frames")
#: What a config without the keys means (the recogniser shipped before they were recorded).
CONFIG_DEFAULTS = {"kind": "glove", "inputs": "glove+proprio", "imu_layout": "arapi16"}
#: The shipped recognisers (``weights/<name>/``, written by scripts/train_primitive_recogniser.py)
#: and the sha256 of their weights, recorded here: a regenerated config beside altered weights
#: fails. SHIPPED is the glove LSTM on glove + proprioception, SHIPPED_GATE the phase gate's
#: (averta17 glove + closure), SHIPPED_FRAMES the CNN+LSTM on frames.
SHIPPED = "softhand-arapi16-primitive-lstm"
SHIPPED_GATE = "softhand-averta17-primitive-gate"
SHIPPED_FRAMES = "softhand-arapi16-primitive-cnn-lstm"
SHIPPED_SHA256S = {
    SHIPPED: "e204867139dd4183e4530bd71e147bba3807201354e427b7729ca621fd8c6c66",
    SHIPPED_GATE: "7343d7c5e434b1e01330f67585c9118fbbb772ec55a057b3d8082df6a271d0f1",
    SHIPPED_FRAMES: "c9119997ef91f555fb11978ffd76077bad5259080751fc892c66f7aa014e5121",
}
SHIPPED_SHA256 = SHIPPED_SHA256S[SHIPPED]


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


class FrameEncoder(nn.Module):
    """``(N, 3, H, W)`` standardised pixels -> ``(N, features)``: stride-2 convolutions (5x5,
    3x3, 3x3, ReLU) and a linear projection (ReLU)."""

    def __init__(self, frame_size: tuple[int, int] = (48, 48), channels: tuple[int, ...] = CONV_CHANNELS,
                 features: int = FRAME_FEATURES) -> None:
        super().__init__()
        layers, c_in, (h, w) = [], 3, frame_size
        for i, c_out in enumerate(channels):
            k = 5 if i == 0 else 3
            layers += [nn.Conv2d(c_in, c_out, k, stride=2, padding=k // 2), nn.ReLU()]
            c_in, h, w = c_out, (h + 1) // 2, (w + 1) // 2
        self.conv = nn.Sequential(*layers)
        self.project = nn.Sequential(nn.Flatten(), nn.Linear(c_in * h * w, features), nn.ReLU())

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.project(self.conv(x))


class FramePrimitiveLSTM(nn.Module):
    """:class:`FrameEncoder` per frame under a :class:`PrimitiveLSTM`:
    ``(B, T, H, W, 3)`` standardised pixels -> ``(B, T, 6)`` logits (causal in time)."""

    def __init__(self, frame_size: tuple[int, int] = (48, 48), hidden: tuple[int, ...] = HIDDEN,
                 channels: tuple[int, ...] = CONV_CHANNELS, features: int = FRAME_FEATURES) -> None:
        super().__init__()
        self.frame_size = tuple(frame_size)
        self.encoder = FrameEncoder(self.frame_size, channels, features)
        self.lstm = PrimitiveLSTM(features, hidden)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b, t = x.shape[:2]
        codes = self.encoder(x.reshape(b * t, *x.shape[2:]).permute(0, 3, 1, 2))
        return self.lstm(codes.reshape(b, t, -1))


@dataclasses.dataclass(frozen=True)
class Standardiser:
    """Per-input mean and deviation of the training samples (deviation floored at ``floor``,
    1e-6 by default); for frames, per pixel and colour channel (``(H, W, 3)``)."""

    mean: np.ndarray
    std: np.ndarray

    @classmethod
    def fit(cls, sequences: list[np.ndarray], floor: float = 1e-6) -> Standardiser:
        n, total, squares = 0, 0.0, 0.0
        for s in sequences:  # one at a time in float64: frames would not fit at once
            x = s.reshape(-1, s.shape[-1]).astype(np.float64)
            n, total, squares = n + len(x), total + x.sum(axis=0), squares + np.square(x).sum(axis=0)
        mean = total / n
        std = np.sqrt(np.maximum(squares / n - mean**2, 0.0))
        return cls(mean.astype(np.float32), np.maximum(std, floor).astype(np.float32))

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return ((x - self.mean) / self.std).astype(np.float32)


def class_weights(labels: list[np.ndarray]) -> np.ndarray:
    """Inverse class frequency, mean 1 over the classes present (absent classes: 0)."""
    counts = np.bincount(np.concatenate(labels), minlength=len(PRIMITIVES)).astype(float)
    weights = np.where(counts > 0, 1.0 / np.maximum(counts, 1.0), 0.0)
    return weights / weights[counts > 0].mean()


def _check_training(inputs: list, labels: list, epochs: int, batch: int) -> None:
    if len(inputs) != len(labels) or not inputs:
        raise ValueError(f"need as many label sequences as input sequences (>= 1), got {len(inputs)} and {len(labels)}")
    if epochs < 1 or batch < 1:
        raise ValueError(f"epochs and batch must be >= 1, got {epochs} and {batch}")
    for x, y in zip(inputs, labels):
        if len(x) != len(y):
            raise ValueError(f"an input sequence of {len(x)} samples has {len(y)} labels")


def train_lstm(inputs: list[np.ndarray], labels: list[np.ndarray], seed: int, epochs: int = 30,
               batch: int = 8, lr: float = 2e-3, hidden: tuple[int, ...] = HIDDEN,
               progress: bool = False) -> tuple[PrimitiveLSTM, Standardiser, list[float]]:
    """Train on whole episodes (padded, masked); the model, its standardiser and the loss per epoch."""
    _check_training(inputs, labels, epochs, batch)
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    norm = Standardiser.fit(inputs)
    model = PrimitiveLSTM(inputs[0].shape[1], tuple(hidden))
    optimiser = torch.optim.Adam(model.parameters(), lr=lr)
    loss_fn = nn.CrossEntropyLoss(weight=torch.tensor(class_weights(labels), dtype=torch.float32), ignore_index=-1)
    history = []
    for _ in _epochs(epochs, progress, "glove LSTM"):
        total = 0.0
        for chunk in np.array_split(rng.permutation(len(inputs)), max(1, len(inputs) // batch)):
            x, y = _pad([norm(inputs[i]) for i in chunk], [labels[i] for i in chunk])
            total += _step(model, optimiser, loss_fn, x, y) * len(chunk)
        history.append(total / len(inputs))
    return model, norm, history


def _step(model: nn.Module, optimiser: torch.optim.Optimizer, loss_fn: nn.Module, x: torch.Tensor,
          y: torch.Tensor) -> float:
    """One optimiser step on a padded batch (gradient norm clipped at 1); its loss."""
    optimiser.zero_grad()
    loss = loss_fn(model(x).reshape(-1, len(PRIMITIVES)), y.reshape(-1))
    loss.backward()
    nn.utils.clip_grad_norm_(model.parameters(), 1.0)
    optimiser.step()
    return loss.item()


def _epochs(epochs: int, progress: bool, name: str):
    if not progress:
        return range(epochs)
    from tqdm import tqdm

    return tqdm(range(epochs), desc=name, unit="epoch")


def _pad(xs: list[np.ndarray], ys: list[np.ndarray]) -> tuple[torch.Tensor, torch.Tensor]:
    n = max(len(x) for x in xs)
    x = np.zeros((len(xs), n, *xs[0].shape[1:]), dtype=np.float32)
    y = np.full((len(xs), n), -1, dtype=np.int64)
    for i, (a, b) in enumerate(zip(xs, ys)):
        x[i, : len(a)], y[i, : len(b)] = a, b
    return torch.from_numpy(x), torch.from_numpy(y)


@torch.no_grad()
def predict_lstm(model: PrimitiveLSTM, norm: Standardiser, inputs: list[np.ndarray]) -> list[np.ndarray]:
    """Per-sample predicted primitive indices of each episode (causal: each from its past)."""
    model.eval()
    return [model(torch.from_numpy(norm(x))[None]).argmax(-1)[0].numpy() for x in inputs]


def train_frames(frames: list[np.ndarray], labels: list[np.ndarray], seed: int, stride: int = 3, epochs: int = 10,
                 batch: int = 4, lr: float = 2e-3, hidden: tuple[int, ...] = HIDDEN,
                 progress: bool = False) -> tuple[FramePrimitiveLSTM, Standardiser, list[float]]:
    """Train a :class:`FramePrimitiveLSTM` end to end on episodes of ``(T, H, W, 3)`` uint8
    frames, every ``stride``-th sample from a random phase (drawn per episode and epoch);
    class-balanced cross-entropy as :func:`train_lstm`. Pixels are standardised per pixel and
    channel (the training frames' mean image; deviation floored at :data:`PIXEL_STD_FLOOR`):
    with one mean per channel, the table that fills most of the frame drowned the hand and
    the loss stayed at ln 6 for 30 epochs (measured on a development set, not the test
    episodes). The model, its standardiser and the loss per epoch."""
    _check_training(frames, labels, epochs, batch)
    if stride < 1:
        raise ValueError(f"stride must be >= 1, got {stride}")
    if any(f.ndim != 4 or f.shape[-1] != 3 or f.dtype != np.uint8 for f in frames):
        raise ValueError("frames must be (T, H, W, 3) uint8 arrays")
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    shape = frames[0].shape[1:]
    flat = Standardiser.fit([f[::stride].reshape(len(f[::stride]), -1) for f in frames], floor=PIXEL_STD_FLOOR)
    norm = Standardiser(flat.mean.reshape(shape), flat.std.reshape(shape))
    model = FramePrimitiveLSTM(frames[0].shape[1:3], tuple(hidden))
    optimiser = torch.optim.Adam(model.parameters(), lr=lr)
    loss_fn = nn.CrossEntropyLoss(weight=torch.tensor(class_weights(labels), dtype=torch.float32), ignore_index=-1)
    history = []
    for _ in _epochs(epochs, progress, "frame CNN+LSTM"):
        model.train()
        total = 0.0
        for chunk in np.array_split(rng.permutation(len(frames)), max(1, len(frames) // batch)):
            phases = rng.integers(stride, size=len(chunk))
            x, y = _pad([norm(frames[i][p::stride]) for i, p in zip(chunk, phases)],
                        [labels[i][p::stride] for i, p in zip(chunk, phases)])  # fmt: skip
            total += _step(model, optimiser, loss_fn, x, y) * len(chunk)
        history.append(total / len(frames))
    return model, norm, history


@torch.no_grad()
def predict_frames(model: FramePrimitiveLSTM, norm: Standardiser, frames: list[np.ndarray], stride: int) -> list[np.ndarray]:
    """Per-sample predicted primitive indices: the model sees samples 0, stride, 2 stride, ...
    of each episode and each prediction holds until the next frame (causal)."""
    model.eval()
    out = []
    for f in frames:
        seen = model(torch.from_numpy(norm(f[::stride]))[None]).argmax(-1)[0].numpy()
        out.append(np.repeat(seen, stride)[: len(f)])
    return out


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


def majority_class(labels: list[np.ndarray]) -> int:
    """The most common training label (ties: the lowest index)."""
    return int(np.bincount(np.concatenate(labels), minlength=len(PRIMITIVES)).argmax())


def time_lookup(labels: list[np.ndarray], balanced: bool = False) -> np.ndarray:
    """A sensor-free baseline: per step index, the most common training label at that index
    (``balanced``: the most common after weighting each class by :func:`class_weights`);
    beyond the longest training episode, its last entry."""
    if not labels:
        raise ValueError("need at least one label sequence")
    k = len(PRIMITIVES)
    counts = np.zeros((max(len(y) for y in labels), k))
    for y in labels:
        np.add.at(counts, (np.arange(len(y)), y), 1.0)
    if balanced:
        counts = counts * class_weights(labels)
    return counts.argmax(axis=1)


def predict_time_lookup(table: np.ndarray, lengths: list[int]) -> list[np.ndarray]:
    """The lookup's labels for episodes of ``lengths`` samples."""
    return [table[np.minimum(np.arange(n), len(table) - 1)] for n in lengths]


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


def episode_confusions(y_true: list[np.ndarray], y_pred: list[np.ndarray]) -> np.ndarray:
    """Per-episode confusion counts ``(E, k, k)`` (rows: true, columns: predicted)."""
    if len(y_true) != len(y_pred) or not y_true:
        raise ValueError(f"need as many predicted as true episodes (>= 1), got {len(y_pred)} and {len(y_true)}")
    k = len(PRIMITIVES)
    out = np.zeros((len(y_true), k, k))
    for e, (t, p) in enumerate(zip(y_true, y_pred)):
        if np.shape(t) != np.shape(p):
            raise ValueError(f"episode {e}: {np.shape(t)} true labels, {np.shape(p)} predicted")
        np.add.at(out[e], (np.asarray(t), np.asarray(p)), 1.0)
    return out


def _accuracy_of_counts(counts: np.ndarray) -> np.ndarray:
    """Normalised accuracy of confusion counts ``(..., k, k)`` over the classes present."""
    rows = counts.sum(axis=-1)
    diag = np.diagonal(counts, axis1=-2, axis2=-1)
    present = rows > 0
    recalls = np.divide(diag, rows, out=np.zeros_like(diag), where=present)
    return recalls.sum(axis=-1) / present.sum(axis=-1)


def bootstrap_accuracies(confusions: Mapping[str, np.ndarray], n_boot: int = 2000, seed: int = 0) -> dict[str, np.ndarray]:
    """Normalised accuracy of each recogniser on ``n_boot`` resamples of the test episodes
    (with replacement; the same resamples for every recogniser, so differences are paired).
    ``confusions`` maps names to :func:`episode_confusions` of the same episodes."""
    sizes = {c.shape[0] for c in confusions.values()}
    if len(sizes) != 1 or n_boot < 1:
        raise ValueError(f"need confusions of the same episodes and n_boot >= 1, got sizes {sorted(sizes)}, n_boot {n_boot}")
    (n,) = sizes
    weights = np.random.default_rng(seed).multinomial(n, np.full(n, 1.0 / n), size=n_boot).astype(float)
    return {name: _accuracy_of_counts(np.einsum("be,ekl->bkl", weights, c)) for name, c in confusions.items()}


def interval(samples: np.ndarray, level: float = 0.95) -> tuple[float, float]:
    """The central percentile interval of bootstrap samples."""
    if not 0.0 < level < 1.0 or np.size(samples) == 0:
        raise ValueError(f"need samples and a level in (0, 1), got {np.size(samples)} samples, level {level}")
    low, high = np.percentile(samples, [50 * (1 - level), 50 * (1 + level)])
    return float(low), float(high)


def save_recogniser(directory: str | pathlib.Path, model: PrimitiveLSTM | FramePrimitiveLSTM, norm: Standardiser,
                    config: dict) -> str:
    """Write ``recogniser.safetensors`` (float16 weights, float32 standardiser) and
    ``config.json`` (with the file's sha256, the model's ``kind`` and, for frames, its
    ``frame_size``); the sha256."""
    directory = pathlib.Path(directory)
    config = {**CONFIG_DEFAULTS, **config}
    if isinstance(model, FramePrimitiveLSTM):
        config.update(kind="frames", frame_size=list(model.frame_size))
    elif isinstance(model, PrimitiveLSTM):
        config["kind"] = "glove"
    else:
        raise TypeError(f"cannot save a {type(model).__name__}")
    tensors = {f"model.{k}": v.detach().to(torch.float16).contiguous() for k, v in model.state_dict().items()}
    tensors["norm.mean"], tensors["norm.std"] = torch.from_numpy(norm.mean), torch.from_numpy(norm.std)
    data = save_tensors(tensors, {"primitives": json.dumps(PRIMITIVES)})
    atomic_write_bytes(directory / "recogniser.safetensors", data)
    digest = hashlib.sha256(data).hexdigest()
    atomic_write_text(directory / "config.json", json.dumps({**config, "sha256": digest}, indent=2, sort_keys=True) + "\n")
    return digest


def load_recogniser(directory: str | pathlib.Path) -> tuple[PrimitiveLSTM | FramePrimitiveLSTM, Standardiser, dict]:
    """The model (strict keys), standardiser and config written by :func:`save_recogniser`
    (a config without ``kind``, ``inputs`` or ``imu_layout`` reads as :data:`CONFIG_DEFAULTS`);
    ValueError if the weights' sha256 does not match the config's."""
    from safetensors.torch import load

    directory = pathlib.Path(directory)
    config = {**CONFIG_DEFAULTS, **json.loads((directory / "config.json").read_text())}
    data = (directory / "recogniser.safetensors").read_bytes()
    if hashlib.sha256(data).hexdigest() != config["sha256"]:
        raise ValueError(f"{directory / 'recogniser.safetensors'} does not match the sha256 in its config.json")
    if config["kind"] not in KINDS:
        raise ValueError(f"{directory}: unknown recogniser kind {config['kind']!r}; expected one of {KINDS}")
    tensors = load(data)
    if config["kind"] == "frames":
        model = FramePrimitiveLSTM(tuple(config["frame_size"]), tuple(config["hidden"]))
    else:
        model = PrimitiveLSTM(int(config["n_inputs"]), tuple(config["hidden"]))
    weights = {k[len("model."):]: v.float() for k, v in tensors.items() if k.startswith("model.")}
    if not all(torch.isfinite(v).all() for v in weights.values()):
        raise ValueError(f"{directory / 'recogniser.safetensors'} holds non-finite weights")
    model.load_state_dict(weights, strict=True)
    return model, Standardiser(tensors["norm.mean"].numpy(), tensors["norm.std"].numpy()), config


def load_shipped(directory: str | pathlib.Path | None = None, name: str = SHIPPED):
    """A shipped recogniser ``name`` (from ``directory``, default the package's copy), its
    weights checked against :data:`SHIPPED_SHA256S`."""
    if name not in SHIPPED_SHA256S:
        raise ValueError(f"unknown shipped recogniser {name!r}; expected one of {sorted(SHIPPED_SHA256S)}")
    directory = pathlib.Path(directory) if directory is not None else pathlib.Path(__file__).parent / "weights" / name
    model, norm, config = load_recogniser(directory)
    if config["sha256"] != SHIPPED_SHA256S[name]:
        raise ValueError(f"{directory} is not the shipped recogniser {name} (sha256 {config['sha256']}, "
                         f"expected {SHIPPED_SHA256S[name]})")  # fmt: skip
    return model, norm, config
