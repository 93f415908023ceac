"""Tiny failure predictors saved as real checkpoints, for the wrapper and agent tests."""

from __future__ import annotations

import pathlib

import torch

from softgrasp_gym.predictor import GRUPredictor, save

WINDOW = 28  # FIFO length (samples) of the tiny predictors: 0.4 s at 70 Hz


def tiny_predictor(directory: pathlib.Path, n_imu: int = 17, seed: int = 0, slip: bool = False) -> pathlib.Path:
    """A 1-layer, 8-unit GRU checkpoint; ``slip=True`` makes it always decide "central"."""
    torch.manual_seed(seed)
    model = GRUPredictor(1, n_imu, layers=1, hidden=8).eval()
    if slip:
        with torch.no_grad():
            model.head.weight.zero_()
            model.head.bias.copy_(torch.tensor([0.0, 5.0, 0.0]))
    save(model, {"window": WINDOW}, directory)
    return directory
