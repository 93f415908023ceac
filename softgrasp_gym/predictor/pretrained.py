"""Shipped failure predictors, trained by the suite's own commands on its own datasets.

The checkpoints live inside the package (``softgrasp_gym/predictor/weights/<name>/``);
``weights/MODEL_CARD.md`` gives, for each, the command, data, seeds and evaluation figures.
Nothing is downloaded: :func:`load_pretrained` reads the packaged files through
:func:`~softgrasp_gym.predictor.checkpoint.load`, which checks the sha256 and matches the
keys strictly.
"""

from __future__ import annotations

import importlib.resources
import pathlib

import torch

from softgrasp_gym.predictor.checkpoint import load
from softgrasp_gym.predictor.networks import IMUNet

#: name -> what it is (hand, IMU layout, network); the directory under ``weights/``.
PRETRAINED: dict[str, str] = {
    "softhand-arapi16-classifier": "SoftHand, arapi16 glove: Arapi 2020 CNN, whole-trial success/failure",
    "softhand-arapi16-predictor": "SoftHand, arapi16 glove: Arapi 2020 CNN+LSTM, per-step failure",
    "softhand-averta17-gru1": "SoftHand, averta17 glove: Averta 2021 GRU, delta 1 s, success/central/lateral",
    "softhand-averta17-gru2": "SoftHand, averta17 glove: Averta 2021 GRU, delta 2 s, success/central/lateral",
    "softhand-averta17-gru3": "SoftHand, averta17 glove: Averta 2021 GRU, delta 3 s, success/central/lateral",
}


def pretrained_dir(name: str) -> pathlib.Path:
    """The packaged checkpoint directory of ``name``."""
    if name not in PRETRAINED:
        raise ValueError(f"unknown pretrained predictor {name!r}; expected one of {sorted(PRETRAINED)}")
    root = importlib.resources.files("softgrasp_gym.predictor") / "weights" / name
    return pathlib.Path(str(root))


def load_pretrained(name: str, device: str | torch.device = "cpu") -> tuple[IMUNet, dict]:
    """The shipped network ``name`` (in ``eval()`` mode) and its config.

    Raises:
        ValueError: an unknown name, or packaged files that fail the checkpoint checks.
    """
    return load(pretrained_dir(name), device=device)


__all__ = ["PRETRAINED", "load_pretrained", "pretrained_dir"]
