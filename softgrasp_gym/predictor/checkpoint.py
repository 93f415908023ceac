"""Checkpoints: safetensors weights + JSON config + sha256 (DESIGN.md principle 12).

A checkpoint is a directory of three files:

- ``model.safetensors``: the state dict: weights in ``weights_dtype`` (``float32``, or
  ``float16`` to halve a shipped file; loaded back as float32) and the normalisation
  buffers in float32.
- ``model.safetensors.sha256``: ``sha256sum`` format, ``"<64 hex>  model.safetensors"``
  (integrity against truncation; the shipped predictors' hashes are also recorded in
  :data:`~softgrasp_gym.predictor.pretrained.PRETRAINED_SHA256`).
- ``config.json``: everything needed to rebuild the network in code, and provenance:

  ``format`` (:data:`FORMAT_VERSION`), ``arch`` (a key of
  :data:`~softgrasp_gym.predictor.networks.ARCHITECTURES`), ``hparams`` (the constructor
  arguments), ``layout`` (a key of :data:`softgrasp_gym.sensors.imu.LAYOUTS`), ``n_imu``,
  ``sample_rate`` (Hz, default 70), ``normalisation`` (``{"mean": [[...]], "std": [[...]]}``,
  ``(n_imu, 6)``, a readable copy of the buffers), ``delta`` (s, GRU networks; else
  ``null``), ``classes``, plus any extra fields the caller passes (dataset hash, metrics,
  ``window`` = the training sequence length in samples used by the online FIFO, ...);
  ``weights_dtype`` when not float32.

:func:`load` verifies the sha256 before parsing anything (against the recorded hash too
when the directory carries a shipped predictor's name), rebuilds the network from
``arch`` + ``hparams`` and loads the tensors with strict key, shape and dtype matching;
NaN or infinite weights are refused, by :func:`save` as well. Nothing is ever unpickled
(no ``torch.load``). Every problem raises ``ValueError`` naming what was expected.
"""

from __future__ import annotations

import hashlib
import json
import math
import numbers
import os
import pathlib
from typing import Any

import numpy as np
import torch
from safetensors import SafetensorError
from safetensors.torch import load as st_load
from softgrasp_gym.tensor_files import save_tensors

from softgrasp_gym.io import atomic_write_bytes
from softgrasp_gym.predictor.networks import GRUPredictor, IMUNet, build_model
from softgrasp_gym.sensors.imu import LAYOUTS

WEIGHTS = "model.safetensors"
SHA256 = "model.safetensors.sha256"
CONFIG = "config.json"
FORMAT_VERSION = 1
DEFAULT_SAMPLE_RATE = 70.0

#: Fields :func:`save` derives from the model; a caller's value must agree with them.
DERIVED_FIELDS = ("format", "arch", "hparams", "n_imu", "normalisation", "delta", "classes")
REQUIRED_FIELDS = ("format", "arch", "hparams", "layout", "n_imu", "sample_rate", "normalisation", "classes")
#: Storage dtypes of the weights (the normalisation buffers always stay float32).
WEIGHT_DTYPES = {"float32": torch.float32, "float16": torch.float16}
NORM_BUFFERS = ("norm_mean", "norm_std")


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _layout_for(n_imu: int, layout: Any) -> str:
    if layout is None:
        matches = [name for name, n in LAYOUTS.items() if n == n_imu]
        if len(matches) != 1:
            raise ValueError(
                f"config must name the 'layout' for n_imu={n_imu}; expected one of {sorted(LAYOUTS)}"
            )
        return matches[0]
    if layout not in LAYOUTS:
        raise ValueError(f"unknown layout {layout!r}; expected one of {sorted(LAYOUTS)}")
    if LAYOUTS[layout] != n_imu:
        raise ValueError(f"layout {layout!r} has {LAYOUTS[layout]} IMUs but the model expects n_imu={n_imu}")
    return layout


def _sample_rate(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value) or value <= 0:
        raise ValueError(f"sample_rate must be a positive number of Hz, got {value!r}")
    return float(value)


def _normalisation(model: IMUNet) -> dict[str, list]:
    return {
        "mean": model.norm_mean.detach().cpu().double().tolist(),
        "std": model.norm_std.detach().cpu().double().tolist(),
    }


def _jsonable(value: Any) -> Any:
    """JSON round trip, so that comparisons see what the file will hold (tuples -> lists)."""
    return json.loads(json.dumps(value))


def model_config(model: IMUNet, config: dict[str, Any] | None = None) -> dict[str, Any]:
    """The full checkpoint config of ``model``: the caller's fields + the derived ones.

    Raises:
        ValueError: a caller field contradicts the model (e.g. another ``arch`` or
            ``n_imu``), an unknown layout, a bad sample rate or a non-JSON value.
    """
    if not isinstance(model, IMUNet):
        raise ValueError(f"expected a softgrasp_gym.predictor network, got {type(model).__name__}")
    config = {} if config is None else dict(config)
    try:
        config = _jsonable(config)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"config must be JSON-serialisable: {exc}") from exc
    derived = _jsonable(
        {
            "format": FORMAT_VERSION,
            "arch": model.ARCH,
            "hparams": model.hparams(),
            "n_imu": model.n_imu,
            "normalisation": _normalisation(model),
            "delta": model.delta if isinstance(model, GRUPredictor) else None,
            "classes": list(model.classes),
        }
    )
    for key, value in derived.items():
        if key in config and config[key] != value:
            raise ValueError(f"config[{key!r}] = {config[key]!r} contradicts the model, which has {value!r}")
    config.update(derived)
    config["layout"] = _layout_for(model.n_imu, config.get("layout"))
    config["sample_rate"] = _sample_rate(config.get("sample_rate", DEFAULT_SAMPLE_RATE))
    return config


def check_finite(tensors: dict[str, torch.Tensor], where: str) -> None:
    """Refuse tensors holding NaN or infinite values (a diverged or tampered model)."""
    bad = sorted(k for k, v in tensors.items() if v.is_floating_point() and not bool(torch.isfinite(v).all()))
    if bad:
        raise ValueError(f"{where} holds non-finite (NaN or infinite) values in {bad}; refusing it")


def save(
    model: IMUNet, config: dict[str, Any] | None, directory: str | os.PathLike, weights_dtype: str = "float32"
) -> dict[str, Any]:
    """Writes ``model.safetensors``, ``model.safetensors.sha256`` and ``config.json``.

    Args:
        model: a network of :mod:`softgrasp_gym.predictor.networks`.
        config: extra fields (``layout`` unless the IMU count names one layout,
            ``sample_rate`` if not 70 Hz, ``window``, dataset hash, metrics, ...).
        directory: created if missing; existing checkpoint files are replaced.
        weights_dtype: a key of :data:`WEIGHT_DTYPES`.

    Returns:
        The config as written.
    """
    if weights_dtype not in WEIGHT_DTYPES:
        raise ValueError(f"weights_dtype must be one of {sorted(WEIGHT_DTYPES)}, got {weights_dtype!r}")
    full = model_config(model, config)
    full.pop("weights_dtype", None)  # set from the argument only
    if weights_dtype != "float32":
        full["weights_dtype"] = weights_dtype
    tensors = {
        k: v.detach().to("cpu", WEIGHT_DTYPES["float32" if k in NORM_BUFFERS else weights_dtype], copy=True).contiguous()
        for k, v in model.state_dict().items()
    }
    check_finite(tensors, f"the state dict of {model.ARCH!r}")
    directory = pathlib.Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    data = save_tensors(tensors, metadata={"format": "pt", "arch": full["arch"], "layout": full["layout"]})
    atomic_write_bytes(directory / WEIGHTS, data)
    atomic_write_bytes(directory / SHA256, f"{_sha256(data)}  {WEIGHTS}\n".encode())
    atomic_write_bytes(directory / CONFIG, (json.dumps(full, indent=2, sort_keys=True) + "\n").encode())
    return full


def _read(directory: pathlib.Path, name: str) -> bytes:
    path = directory / name
    if not path.is_file():
        raise ValueError(f"checkpoint {directory} is missing {name}; expected {WEIGHTS}, {SHA256} and {CONFIG}")
    return path.read_bytes()


def load(
    directory: str | os.PathLike, device: str | torch.device = "cpu", sha256: str | None = None
) -> tuple[IMUNet, dict[str, Any]]:
    """Loads a checkpoint written by :func:`save`; the model is returned in ``eval()`` mode.

    Args:
        directory: the checkpoint folder.
        device: where the model goes.
        sha256: the weights' expected hash. Without it, a folder named like a shipped
            predictor must hold that predictor's weights
            (:data:`~softgrasp_gym.predictor.pretrained.PRETRAINED_SHA256`).

    Raises:
        ValueError: a missing file, a sha256 mismatch (truncated or tampered weights, or
            weights under a shipped name that are not the shipped ones), an unreadable
            config, an unknown architecture or layout, a config that contradicts itself,
            weights whose keys, shapes or dtypes do not match the network, or non-finite weights.
    """
    from softgrasp_gym.predictor.pretrained import PRETRAINED_SHA256

    directory = pathlib.Path(directory)
    if not directory.is_dir():
        raise ValueError(f"checkpoint directory {directory} does not exist")
    data = _read(directory, WEIGHTS)
    sha_text = _read(directory, SHA256).decode("ascii", errors="replace").split()
    expected = sha_text[0].lower() if sha_text else ""
    if len(expected) != 64 or any(c not in "0123456789abcdef" for c in expected):
        raise ValueError(f"{SHA256} must hold a 64-hex-digit sha256 of {WEIGHTS}, got {' '.join(sha_text)!r}")
    actual = _sha256(data)
    if actual != expected:
        raise ValueError(
            f"{WEIGHTS} sha256 mismatch: expected {expected} (from {SHA256}), got {actual}; "
            "the weights file is truncated or was modified"
        )
    if sha256 is not None and actual != sha256:
        raise ValueError(f"{directory / WEIGHTS} has sha256 {actual}, expected {sha256}: the weights were modified")
    shipped = PRETRAINED_SHA256.get(directory.name)
    if sha256 is None and shipped is not None and actual != shipped:
        raise ValueError(
            f"{directory / WEIGHTS} has sha256 {actual}, but the shipped predictor {directory.name!r} has {shipped} "
            "(recorded in softgrasp_gym.predictor.pretrained): these weights were modified, and a regenerated "
            f"{SHA256} does not make them the shipped ones; give your own model another folder name"
        )
    try:
        config = json.loads(_read(directory, CONFIG).decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{CONFIG} is not valid JSON: {exc}") from exc
    if not isinstance(config, dict):
        raise ValueError(f"{CONFIG} must hold a JSON object, got {type(config).__name__}")
    missing = [key for key in REQUIRED_FIELDS if key not in config]
    if missing:
        raise ValueError(f"{CONFIG} is missing fields {missing}; expected {list(REQUIRED_FIELDS)}")
    if config["format"] != FORMAT_VERSION:
        raise ValueError(f"unsupported checkpoint format {config['format']!r}; expected {FORMAT_VERSION}")

    model = build_model(config["arch"], config["hparams"])
    rebuilt = model_config(model, {"layout": config["layout"], "sample_rate": config["sample_rate"]})
    for key in ("n_imu", "delta", "classes"):
        if config.get(key) != rebuilt[key]:
            raise ValueError(
                f"{CONFIG} field {key!r} = {config.get(key)!r} does not match the network its "
                f"hparams build, which expects {rebuilt[key]!r}"
            )

    try:
        tensors = st_load(data)
    except (SafetensorError, ValueError, RuntimeError, OSError) as exc:
        raise ValueError(f"{WEIGHTS} is not a valid safetensors file: {exc}") from exc
    dtype_name = config.get("weights_dtype", "float32")
    if dtype_name not in WEIGHT_DTYPES:
        raise ValueError(f"{CONFIG} weights_dtype {dtype_name!r} is not one of {sorted(WEIGHT_DTYPES)}")
    _check_state(model, tensors, WEIGHT_DTYPES[dtype_name])
    check_finite(tensors, str(directory / WEIGHTS))
    model.load_state_dict({k: v.to(torch.float32) for k, v in tensors.items()}, strict=True)

    norm = config["normalisation"]
    try:
        mean = np.asarray(norm["mean"], dtype=np.float32)
        std = np.asarray(norm["std"], dtype=np.float32)
    except (TypeError, KeyError, ValueError) as exc:
        raise ValueError(f"{CONFIG} 'normalisation' must be {{'mean': ..., 'std': ...}} arrays: {exc}") from exc
    if not (
        mean.shape == model.sample_shape
        and std.shape == model.sample_shape
        and np.array_equal(mean, model.norm_mean.numpy())
        and np.array_equal(std, model.norm_std.numpy())
    ):
        raise ValueError(
            f"{CONFIG} 'normalisation' does not match the norm_mean / norm_std buffers in {WEIGHTS} "
            f"(expected {model.sample_shape} arrays equal to the stored buffers)"
        )
    model.to(device).eval()
    return model, config


def _check_state(model: IMUNet, tensors: dict[str, torch.Tensor], weights_dtype: torch.dtype) -> None:
    expected = {
        k: v if k in NORM_BUFFERS else v.to(weights_dtype) for k, v in model.state_dict().items()
    }
    missing = sorted(set(expected) - set(tensors))
    unexpected = sorted(set(tensors) - set(expected))
    if missing or unexpected:
        raise ValueError(
            f"{WEIGHTS} keys do not match architecture {model.ARCH!r}: missing {missing}, unexpected {unexpected}"
        )
    bad = [
        f"{key}: expected {tuple(ref.shape)} {ref.dtype}, got {tuple(tensors[key].shape)} {tensors[key].dtype}"
        for key, ref in expected.items()
        if tensors[key].shape != ref.shape or tensors[key].dtype != ref.dtype
    ]
    if bad:
        raise ValueError(f"{WEIGHTS} tensors do not match architecture {model.ARCH!r}: " + "; ".join(bad))


__all__ = ["CONFIG", "FORMAT_VERSION", "SHA256", "WEIGHTS", "WEIGHT_DTYPES", "load", "model_config", "save"]
