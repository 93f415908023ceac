"""Training of the grasp-pose networks (3-D CNN, FCN) on labelled-grasp samples.

Binary cross-entropy on the sigmoid outputs, only over the outputs a sample labels (its mask:
an instance's own grid labels the 6 directions and the top grasp's 4 wrist angles, a turned
grid only its direction's wrist angles), Adadelta (PyTorch's defaults, learning rate 1), a
fixed number of epochs (no early stopping: nothing of the test set is looked at). One seed
drives the initial weights and the batch order.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn
from tqdm import tqdm

from softgrasp_gym.grasp_pose.dataset import Samples


def masked_bce(logits: torch.Tensor, targets: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Mean binary cross-entropy over the labelled outputs."""
    loss = nn.functional.binary_cross_entropy_with_logits(logits, targets, reduction="none")
    return (loss * mask).sum() / mask.sum().clamp(min=1)


def fit(model: nn.Module, samples: Samples, epochs: int, seed: int, batch_size: int = 64,
        progress: bool = True) -> list[float]:  # fmt: skip
    """Train ``model`` in place; returns the mean training loss of every epoch."""
    if len(samples) == 0:
        raise ValueError("no training samples")
    seq = np.random.SeedSequence(seed)
    torch_seed, order_seed = seq.generate_state(2)
    torch.manual_seed(int(torch_seed))
    for module in model.modules():  # the seed above drives the initial weights
        if hasattr(module, "reset_parameters"):
            module.reset_parameters()
    rng = np.random.default_rng(int(order_seed))
    optimizer = torch.optim.Adadelta(model.parameters(), lr=1.0)
    grids = torch.from_numpy(samples.grids)
    targets = torch.from_numpy(samples.targets)
    mask = torch.from_numpy(samples.mask.astype(np.float32))
    history = []
    model.train()
    for epoch in range(epochs):
        order = torch.from_numpy(rng.permutation(len(samples)))
        total, seen = 0.0, 0
        bar = tqdm(range(0, len(order), batch_size), disable=not progress, desc=f"epoch {epoch + 1}/{epochs}", unit="batch")
        for start in bar:
            batch = order[start : start + batch_size]
            optimizer.zero_grad()
            loss = masked_bce(model(grids[batch]), targets[batch], mask[batch])
            loss.backward()
            optimizer.step()
            total += loss.item() * len(batch)
            seen += len(batch)
            bar.set_postfix(loss=f"{total / seen:.4f}")
        history.append(total / seen)
    model.eval()
    return history
