"""Baselines of the primitive tasks, with Stable-Baselines3's batched ``predict`` interface.

PrimitiveSelect-v0 (``Discrete(9)``, the first action chooses):

* :class:`FixedPrimitive` ``(k)``: always primitive ``k``.
* :class:`PrimitiveClassifier`: the chapter's high level with a small CNN in place of its
  YOLOv2 crop + fine-tuned Inception-v3: from the ``ObjectView`` RGB image (96 x 96) to the
  human label (:func:`train_classifier`; needs the ``train`` extra, torch).

ReactiveAdapt-v0 (``Discrete(13)``, the first action adapts):

* :class:`ConstantAdaptation` ``(i)``: always basis adaptation ``i`` (``0``: no reaction).
* :class:`Covariation` ``(hand)``: the chapter's rule on ``obs["profile"]`` with the shipped
  recordings of the primitive in ``obs["primitive"]``.

Privileged references (the human label, the best primitive of the object's kind on the
training rollouts) need the episode's info and live in ``scripts/primitive_rollouts.py``.
"""

from __future__ import annotations

import json
import pathlib
from typing import Any

import numpy as np

from softgrasp_gym.controllers.covariation import COVARIATION_PRIMITIVES, N_ADAPTATIONS, load_templates, select
from softgrasp_gym.controllers.primitives import PRIMITIVE_NAMES

CONTROL_DT = 1.0 / 70.0


def _batch(obs: dict[str, np.ndarray], key: str) -> np.ndarray:
    value = np.asarray(obs[key])
    if value.ndim < 2:
        raise ValueError(f"expected a batch of observations (a leading env axis) in obs[{key!r}], got shape {value.shape}")
    return value


class FixedPrimitive:
    """Always choose primitive ``index`` (a name or an index of ``PRIMITIVE_NAMES``)."""

    def __init__(self, index: int | str) -> None:
        if isinstance(index, str):
            if index not in PRIMITIVE_NAMES:
                raise ValueError(f"unknown primitive {index!r}; expected one of {PRIMITIVE_NAMES}")
            index = PRIMITIVE_NAMES.index(index)
        if not 0 <= int(index) < len(PRIMITIVE_NAMES):
            raise ValueError(f"primitive index {index!r} outside [0, {len(PRIMITIVE_NAMES)})")
        self.index = int(index)

    def predict(self, obs, state=None, episode_start=None, deterministic: bool = True):
        n = _batch(obs, "descriptor").shape[0]
        return np.full(n, self.index, dtype=np.int64), state


class ConstantAdaptation:
    """Always basis adaptation ``index`` (``0`` is no adaptation)."""

    def __init__(self, index: int = 0) -> None:
        if not 0 <= int(index) < N_ADAPTATIONS:
            raise ValueError(f"adaptation index {index!r} outside [0, {N_ADAPTATIONS})")
        self.index = int(index)

    def predict(self, obs, state=None, episode_start=None, deterministic: bool = True):
        n = _batch(obs, "profile").shape[0]
        return np.full(n, self.index, dtype=np.int64), state


class Covariation:
    """The chapter's covariation rule on the observed profile (recordings of ``hand``)."""

    def __init__(self, hand: str) -> None:
        self.templates = {p: load_templates(hand, p) for p in COVARIATION_PRIMITIVES}

    def predict(self, obs, state=None, episode_start=None, deterministic: bool = True):
        profiles, primitives = _batch(obs, "profile"), _batch(obs, "primitive")
        actions = []
        for profile, onehot in zip(profiles, primitives):
            templates = self.templates[COVARIATION_PRIMITIVES[int(np.argmax(onehot))]]
            actions.append(select(profile.reshape(templates.shape[1:]), templates, CONTROL_DT))
        return np.array(actions, dtype=np.int64), state


# --- the RGB primitive classifier ---------------------------------------------------------------

CLASSIFIER_WEIGHTS = "classifier.safetensors"
CLASSIFIER_CONFIG = "classifier.json"


def make_network(n_classes: int = len(PRIMITIVE_NAMES)):
    """The small CNN: 3 conv blocks (16, 32, 64 channels, 3x3, ReLU, 2x2 max-pool), global
    average pooling, a 64-unit hidden layer, ``n_classes`` logits; input ``(N, 3, 96, 96)``
    in [0, 1]."""
    import torch.nn as nn

    def block(c_in, c_out):
        return [nn.Conv2d(c_in, c_out, 3, padding=1), nn.ReLU(), nn.MaxPool2d(2)]

    return nn.Sequential(*block(3, 16), *block(16, 32), *block(32, 64), nn.AdaptiveAvgPool2d(1), nn.Flatten(),
                         nn.Linear(64, 64), nn.ReLU(), nn.Linear(64, n_classes))


def train_classifier(images: np.ndarray, labels: np.ndarray, seed: int, epochs: int = 30, batch: int = 64,
                     lr: float = 2e-3, augment: bool = True):
    """Train :func:`make_network` on ``uint8 (N, H, W, 3)`` images and label indices (Adam,
    cross-entropy, one torch thread, seeded; horizontal-shift augmentation of up to 8 pixels)."""
    import torch

    torch.manual_seed(seed)
    torch.set_num_threads(1)
    rng = np.random.default_rng(seed)
    net = make_network()
    optimiser = torch.optim.Adam(net.parameters(), lr=lr)
    x = torch.from_numpy(images).permute(0, 3, 1, 2).float() / 255.0
    y = torch.from_numpy(np.asarray(labels, dtype=np.int64))
    for _ in range(epochs):
        order = rng.permutation(len(x))
        for start in range(0, len(x), batch):
            idx = torch.from_numpy(order[start : start + batch])
            xb = x[idx]
            if augment:
                shift = int(rng.integers(-8, 9)), int(rng.integers(-8, 9))
                xb = torch.roll(xb, shifts=shift, dims=(2, 3))
            loss = torch.nn.functional.cross_entropy(net(xb), y[idx])
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
    return net.eval()


def save_classifier(net, directory: str | pathlib.Path, config: dict[str, Any]) -> None:
    """``classifier.safetensors`` and ``classifier.json`` (the training record) in ``directory``."""
    from safetensors.torch import save_file

    from softgrasp_gym.io import atomic_path, atomic_write_text

    directory = pathlib.Path(directory)
    with atomic_path(directory / CLASSIFIER_WEIGHTS) as tmp:
        save_file({k: v.contiguous() for k, v in net.state_dict().items()}, str(tmp))
    atomic_write_text(directory / CLASSIFIER_CONFIG, json.dumps(config, indent=2) + "\n")


class PrimitiveClassifier:
    """Choose the primitive the classifier predicts from ``obs["rgb"]`` (``uint8 (N, 96, 96, 3)``)."""

    def __init__(self, directory: str | pathlib.Path) -> None:
        import torch
        from safetensors.torch import load_file

        directory = pathlib.Path(directory)
        self.config = json.loads((directory / CLASSIFIER_CONFIG).read_text())
        self.net = make_network()
        self.net.load_state_dict(load_file(str(directory / CLASSIFIER_WEIGHTS)), strict=True)
        self.net.eval()
        self._torch = torch

    def logits(self, images: np.ndarray) -> np.ndarray:
        torch = self._torch
        with torch.no_grad():
            x = torch.from_numpy(np.asarray(images)).permute(0, 3, 1, 2).float() / 255.0
            return self.net(x).numpy()

    def predict(self, obs, state=None, episode_start=None, deterministic: bool = True):
        return self.logits(_batch(obs, "rgb")).argmax(axis=1).astype(np.int64), state
