"""Choi et al. 2018's grasp-pose 3-D CNN and the FCN baseline, with safetensors checkpoints.

Both networks take voxel grids ``(batch, 32, 32, 32)`` or ``(batch, 1, 32, 32, 32)`` (``+1``
occupied, ``-1`` free, any dtype) and return 10 logits: 6 grasp directions then 4 wrist angles
(:mod:`softgrasp_gym.grasp_pose.poses`), independent probabilities through a sigmoid.

- :class:`GraspPoseCNN` (``"choi-3dcnn"``): Conv 32 x 5^3 -> Conv 32 x 3^3 -> MaxPool 2^3 ->
  Dense 128 -> Dense 6 + 4, ReLU between. The paper gives no strides; the first convolution
  has VoxNet's stride 2 (Maturana and Scherer 2015, the 3-D CNN it follows): at stride 1 the
  dense layer would take 70 304 inputs (9 M weights) and an epoch of 21 600 grids would take
  22 min on one CPU core instead of 2 (``stride`` is a hyper-parameter).
- :class:`GraspPoseFCN` (``"fcn"``): the paper's fully connected baseline, 2 hidden layers
  (256 and 128 units, ReLU) on the flattened grid.

Checkpoints are the failure predictors' format (:mod:`softgrasp_gym.predictor.checkpoint`):
``model.safetensors``, its ``.sha256`` and ``config.json`` (``format``, ``arch``, ``hparams``,
``outputs``, plus the caller's fields); :func:`load` checks the hash first (against the one
recorded in :data:`~softgrasp_gym.predictor.pretrained.GRASP_POSE_SHA256` for a directory named
like a shipped network), rebuilds the network in code and loads the tensors with strict keys,
shapes and dtypes; non-finite weights are refused on save and load. Nothing is unpickled.
"""

from __future__ import annotations

import json
import os
import pathlib
from typing import Any

import torch
from safetensors import SafetensorError
from safetensors.torch import load as st_load
from softgrasp_gym.tensor_files import save_tensors
from torch import nn

from softgrasp_gym.io import atomic_write_bytes
from softgrasp_gym.predictor.checkpoint import CONFIG, FORMAT_VERSION, SHA256, WEIGHTS, _read, _sha256, check_finite

GRID = 32
OUTPUTS = ("top", "left", "left_front", "front", "right_front", "right", "wrist_0", "wrist_45", "wrist_90", "wrist_135")


def _as_input(grids: torch.Tensor) -> torch.Tensor:
    if grids.dim() == 4:
        grids = grids.unsqueeze(1)
    if grids.shape[1:] != (1, GRID, GRID, GRID):
        raise ValueError(f"expected grids (batch, [1,] {GRID}, {GRID}, {GRID}), got {tuple(grids.shape)}")
    return grids.float()


class GraspPoseCNN(nn.Module):
    """The paper's 3-D CNN (see the module doc)."""

    ARCH = "choi-3dcnn"

    def __init__(self, channels: int = 32, stride: int = 2, hidden: int = 128) -> None:
        super().__init__()
        for name, value in (("channels", channels), ("stride", stride), ("hidden", hidden)):
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        self.channels, self.stride, self.hidden = channels, stride, hidden
        self.features = nn.Sequential(
            nn.Conv3d(1, channels, 5, stride=stride), nn.ReLU(),
            nn.Conv3d(channels, channels, 3), nn.ReLU(),
            nn.MaxPool3d(2), nn.Flatten(),
        )  # fmt: skip
        n = ((GRID - 5) // stride + 1 - 2) // 2
        if n < 1:
            raise ValueError(f"stride {stride} leaves nothing of a {GRID}^3 grid")
        self.head = nn.Sequential(nn.Linear(channels * n**3, hidden), nn.ReLU(), nn.Linear(hidden, len(OUTPUTS)))

    def hparams(self) -> dict[str, int]:
        return {"channels": self.channels, "stride": self.stride, "hidden": self.hidden}

    def forward(self, grids: torch.Tensor) -> torch.Tensor:
        return self.head(self.features(_as_input(grids)))


class GraspPoseFCN(nn.Module):
    """The fully connected baseline: the flattened grid through 2 hidden layers."""

    ARCH = "fcn"

    def __init__(self, hidden: tuple[int, int] = (256, 128)) -> None:
        super().__init__()
        hidden = tuple(hidden)
        if len(hidden) != 2 or not all(isinstance(h, int) and not isinstance(h, bool) and h >= 1 for h in hidden):
            raise ValueError(f"hidden must be 2 layer sizes >= 1, got {hidden!r}")
        self.hidden = hidden
        self.layers = nn.Sequential(
            nn.Flatten(), nn.Linear(GRID**3, hidden[0]), nn.ReLU(), nn.Linear(hidden[0], hidden[1]), nn.ReLU(),
            nn.Linear(hidden[1], len(OUTPUTS)),
        )  # fmt: skip

    def hparams(self) -> dict[str, Any]:
        return {"hidden": list(self.hidden)}

    def forward(self, grids: torch.Tensor) -> torch.Tensor:
        return self.layers(_as_input(grids))


NETWORKS: dict[str, type[nn.Module]] = {GraspPoseCNN.ARCH: GraspPoseCNN, GraspPoseFCN.ARCH: GraspPoseFCN}


def build(arch: str, hparams: dict[str, Any]) -> nn.Module:
    """A network from its architecture name and constructor arguments."""
    if arch not in NETWORKS:
        raise ValueError(f"unknown grasp-pose architecture {arch!r}; expected one of {sorted(NETWORKS)}")
    if not isinstance(hparams, dict):
        raise ValueError(f"hparams must be a JSON object, got {hparams!r}")
    try:
        return NETWORKS[arch](**{k: tuple(v) if isinstance(v, list) else v for k, v in hparams.items()})
    except TypeError as error:
        raise ValueError(f"bad hparams for {arch!r}: {error}") from None


def save(model: nn.Module, config: dict[str, Any] | None, directory: str | os.PathLike) -> dict[str, Any]:
    """Write ``model.safetensors``, its ``.sha256`` and ``config.json`` into ``directory``."""
    if type(model) not in NETWORKS.values():
        raise ValueError(f"expected a grasp-pose network, got {type(model).__name__}")
    full = json.loads(json.dumps(dict(config or {})))
    derived = {"format": FORMAT_VERSION, "arch": model.ARCH, "hparams": model.hparams(), "outputs": list(OUTPUTS)}
    for key, value in json.loads(json.dumps(derived)).items():
        if key in full and full[key] != value:
            raise ValueError(f"config[{key!r}] = {full[key]!r} contradicts the model, which has {value!r}")
        full[key] = value
    tensors = {k: v.detach().to("cpu", torch.float32, copy=True).contiguous() for k, v in model.state_dict().items()}
    check_finite(tensors, f"the state dict of {model.ARCH!r}")
    directory = pathlib.Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    data = save_tensors(tensors, metadata={"format": "pt", "arch": model.ARCH})
    atomic_write_bytes(directory / WEIGHTS, data)
    atomic_write_bytes(directory / SHA256, f"{_sha256(data)}  {WEIGHTS}\n".encode())
    atomic_write_bytes(directory / CONFIG, (json.dumps(full, indent=2, sort_keys=True) + "\n").encode())
    return full


def load(directory: str | os.PathLike, sha256: str | None = None) -> tuple[nn.Module, dict[str, Any]]:
    """Load a checkpoint written by :func:`save` (``eval()`` mode, CPU); ValueError naming any
    problem (missing file, hash mismatch, bad config, keys/shapes/dtypes, non-finite weights)."""
    from softgrasp_gym.predictor.pretrained import GRASP_POSE_SHA256

    directory = pathlib.Path(directory)
    if not directory.is_dir():
        raise ValueError(f"checkpoint directory {directory} does not exist")
    data = _read(directory, WEIGHTS)
    recorded = _read(directory, SHA256).decode("ascii", errors="replace").split()
    actual = _sha256(data)
    if not recorded or recorded[0].lower() != actual:
        raise ValueError(f"{WEIGHTS} sha256 mismatch: {SHA256} says {' '.join(recorded)!r}, the file has {actual}; "
                         "the weights file is truncated or was modified")  # fmt: skip
    expected = sha256 if sha256 is not None else GRASP_POSE_SHA256.get(directory.name)
    if expected is not None and actual != expected:
        raise ValueError(f"{directory / WEIGHTS} has sha256 {actual}, expected {expected} (recorded in "
                         "softgrasp_gym.predictor.pretrained): the weights were modified")  # fmt: skip
    try:
        config = json.loads(_read(directory, CONFIG).decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"{CONFIG} is not valid JSON: {error}") from None
    if not isinstance(config, dict) or config.get("format") != FORMAT_VERSION or config.get("outputs") != list(OUTPUTS):
        raise ValueError(f"{CONFIG} is not a grasp-pose checkpoint config (format {FORMAT_VERSION}, outputs {list(OUTPUTS)})")
    model = build(config.get("arch"), config.get("hparams"))
    try:
        tensors = st_load(data)
    except (SafetensorError, ValueError, RuntimeError, OSError) as error:
        raise ValueError(f"{WEIGHTS} is not a valid safetensors file: {error}") from None
    expected_state = model.state_dict()
    missing, unexpected = sorted(set(expected_state) - set(tensors)), sorted(set(tensors) - set(expected_state))
    if missing or unexpected:
        raise ValueError(f"{WEIGHTS} keys do not match {model.ARCH!r}: missing {missing}, unexpected {unexpected}")
    bad = [f"{k}: expected {tuple(v.shape)} float32, got {tuple(tensors[k].shape)} {tensors[k].dtype}"
           for k, v in expected_state.items() if tensors[k].shape != v.shape or tensors[k].dtype != torch.float32]
    if bad:
        raise ValueError(f"{WEIGHTS} tensors do not match {model.ARCH!r}: " + "; ".join(bad))
    check_finite(tensors, str(directory / WEIGHTS))
    model.load_state_dict(tensors, strict=True)
    return model.eval(), config


def load_pretrained(name: str = "choi4-3dcnn") -> tuple[nn.Module, dict[str, Any]]:
    """The shipped grasp-pose network ``name`` (:data:`~softgrasp_gym.predictor.pretrained.GRASP_POSE_PRETRAINED`)."""
    import importlib.resources

    from softgrasp_gym.predictor.pretrained import GRASP_POSE_PRETRAINED, GRASP_POSE_SHA256

    if name not in GRASP_POSE_PRETRAINED:
        raise ValueError(f"unknown pretrained grasp-pose network {name!r}; expected one of {sorted(GRASP_POSE_PRETRAINED)}")
    root = pathlib.Path(str(importlib.resources.files("softgrasp_gym.predictor") / "weights" / name))
    return load(root, sha256=GRASP_POSE_SHA256[name])


@torch.no_grad()
def probabilities(model: nn.Module, grids, batch_size: int = 256) -> torch.Tensor:
    """Sigmoid outputs ``(n, 10)`` of a network on grids ``(n, 32, 32, 32)`` (numpy or torch)."""
    grids = torch.as_tensor(grids)
    model.eval()
    return torch.cat([torch.sigmoid(model(grids[i : i + batch_size])) for i in range(0, len(grids), batch_size)])


__all__ = ["GraspPoseCNN", "GraspPoseFCN", "NETWORKS", "OUTPUTS", "build", "load", "load_pretrained", "probabilities", "save"]
