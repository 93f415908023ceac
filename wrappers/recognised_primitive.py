"""The recognised action primitive in the observation, and a phase gate for the failure
predictor's trigger (DeepDynamicHand's primitives, issue 15).

* :class:`StreamingRecogniser`: a trained primitive recogniser
  (:mod:`softgrasp_gym.predictor.primitive_recogniser`, three causal LSTM layers) run online
  over ``n_envs`` environments, one LSTM step per sample with the state carried, so step ``t``
  gives exactly what the recogniser gives at ``t`` on the whole sequence.
* :class:`RecognisedPrimitive` ``(env, recogniser=DEFAULT_RECOGNISER)``: adds
  ``primitive_probs`` (the six primitives' probabilities, ``PRIMITIVES`` order) and
  ``primitive_time`` (s since the recognised primitive, the argmax, last changed; capped at
  10 s) to the observation, and ``info["primitive"]`` (its name). The recogniser is restarted
  at reset and fed the reset observation first, as its training episodes were recorded.
* :class:`PhaseGate` ``(primitives=("close",), dwell=1.0)``: a decision of the failure
  predictor may count towards its trigger only while the recognised primitive is one of
  ``primitives`` and has been for at least ``dwell`` s. The default lets a slip be announced
  only once the hand has closed on the object and held it closed for 1 s: not while it
  approaches (the hand's own motion) nor while its fingers close. Given to
  :class:`~softgrasp_gym.wrappers.FailurePredictorObservation` (``gate=``), which must then
  wrap a :class:`RecognisedPrimitive`.

The recogniser's inputs per sample are the observation keys of its input set
(:data:`~softgrasp_gym.datasets.primitive_episodes.INPUT_SETS`, ``config["inputs"]``), the
glove as its newest sample ``obs["imu"][-1]``; its glove layout must be the env's. Needs the
``train`` extra (torch).
"""

from __future__ import annotations

import dataclasses
import os
import pathlib
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

import softgrasp_gym
from softgrasp_gym.datasets.primitive_episodes import INPUT_SETS
from softgrasp_gym.physics.primitive_labels import PRIMITIVES
from softgrasp_gym.wrappers.sensors import _imu_space

#: The recogniser the gate uses unless told otherwise: the glove-only LSTM of the ``averta17`` glove.
DEFAULT_RECOGNISER = "softhand-averta17-primitive-glove"
OBS_KEYS = ("primitive_probs", "primitive_time")
MAX_PRIMITIVE_TIME = 10.0  # s, cap of ``primitive_time``
WEIGHTS = pathlib.Path(softgrasp_gym.__file__).parent / "predictor" / "weights"


def resolve_recogniser(recogniser: Any):
    """``(model, standardiser, config)`` from a shipped name (``predictor/weights/<name>``), a
    directory written by :func:`~softgrasp_gym.predictor.primitive_recogniser.save_recogniser`,
    or such a triple."""
    from softgrasp_gym.predictor.primitive_recogniser import CONFIG_DEFAULTS, PrimitiveLSTM, load_recogniser

    if isinstance(recogniser, tuple) and len(recogniser) == 3 and isinstance(recogniser[0], PrimitiveLSTM):
        model, norm, config = recogniser
        return model, norm, {**CONFIG_DEFAULTS, **config}
    if not isinstance(recogniser, (str, os.PathLike)):
        raise ValueError(f"recogniser must be a shipped name, a directory or (model, standardiser, config), got {recogniser!r}")
    path = pathlib.Path(recogniser)
    if not path.is_dir():
        path = WEIGHTS / str(recogniser)
    if not (path / "config.json").is_file():
        shipped = sorted(p.name for p in WEIGHTS.glob("*primitive*") if (p / "config.json").is_file())
        raise ValueError(f"recogniser {str(recogniser)!r} is neither a recogniser directory nor a shipped name {shipped}")
    return load_recogniser(path)


def step_inputs(obs: dict[str, np.ndarray], inputs: str) -> np.ndarray:
    """One sample's recogniser inputs: the input set's observation keys, the glove's newest sample."""
    parts = [np.asarray(obs[key])[-1 if key == "imu" else slice(None)].reshape(-1) for key in INPUT_SETS[inputs]]
    return np.concatenate(parts).astype(np.float32)


class StreamingRecogniser:
    """A primitive recogniser over ``n_envs`` streams, its LSTM state carried sample to sample."""

    def __init__(self, recogniser: Any, n_envs: int = 1) -> None:
        import torch

        self.model, self.norm, self.config = resolve_recogniser(recogniser)
        self.name = pathlib.Path(recogniser).name if isinstance(recogniser, (str, os.PathLike)) else "recogniser"
        self.model.eval()
        if self.config["kind"] != "glove":
            raise ValueError(f"recogniser {recogniser!r} reads {self.config['kind']}; the online recogniser needs a glove one")
        self.inputs = str(self.config["inputs"])
        if self.inputs not in INPUT_SETS:
            raise ValueError(f"recogniser input set {self.inputs!r} is unknown; expected one of {sorted(INPUT_SETS)}")
        self.imu_layout = self.config["imu_layout"]
        self.n_inputs = int(self.config["n_inputs"])
        self.n_envs = n_envs
        self._torch = torch
        self._state = [(torch.zeros(1, n_envs, layer.hidden_size), torch.zeros(1, n_envs, layer.hidden_size))
                       for layer in self.model.layers]  # fmt: skip

    def reset(self, indices: Any = None) -> None:
        """Restart ``indices`` (all when ``None``) from the zero state."""
        idx = slice(None) if indices is None else self._torch.as_tensor(np.asarray(indices, dtype=np.int64))
        with self._torch.inference_mode():
            for h, c in self._state:
                h[:, idx], c[:, idx] = 0.0, 0.0

    def step(self, x: np.ndarray) -> np.ndarray:
        """Feed one sample per stream (``(n_envs, n_inputs)``); the primitives' probabilities ``(n_envs, 6)``."""
        x = np.asarray(x, dtype=np.float32)
        if x.shape != (self.n_envs, self.n_inputs) or not np.isfinite(x).all():
            raise ValueError(f"expected finite recogniser inputs ({self.n_envs}, {self.n_inputs}), got {x.shape}")
        torch = self._torch
        with torch.inference_mode():
            out = torch.from_numpy(self.norm(x))[:, None]
            for i, layer in enumerate(self.model.layers):
                out, self._state[i] = layer(out, self._state[i])
            return torch.softmax(self.model.head(out[:, 0]), dim=-1).numpy().astype(np.float32)

    def sequences(self, x: np.ndarray) -> np.ndarray:
        """Whole recordings at once: ``(n, T, n_inputs)`` -> probabilities ``(n, T, 6)``, each
        step from its past only (what :meth:`step` gives sample by sample from a reset)."""
        x = np.asarray(x, dtype=np.float32)
        if x.ndim != 3 or x.shape[2] != self.n_inputs or not np.isfinite(x).all():
            raise ValueError(f"expected finite recogniser inputs (n, T, {self.n_inputs}), got {x.shape}")
        with self._torch.inference_mode():
            logits = self.model(self._torch.from_numpy(self.norm(x)))
            return self._torch.softmax(logits, dim=-1).numpy().astype(np.float32)


def primitive_times(probs: np.ndarray, dt: float) -> np.ndarray:
    """``primitive_time`` along recordings: ``(n, T, 6)`` probabilities -> ``(n, T)`` s since the
    argmax last changed (0 at the first step), capped as in the observation."""
    current = np.asarray(probs).argmax(axis=-1)
    times = np.zeros(current.shape)
    for t in range(1, current.shape[1]):
        times[:, t] = np.where(current[:, t] == current[:, t - 1], times[:, t - 1] + dt, 0.0)
    return np.minimum(times, MAX_PRIMITIVE_TIME)


class RecognisedPrimitive(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Add the recognised primitive's probabilities and how long it has been recognised.

    Observation space: the env's ``Dict`` plus ``primitive_probs`` ``Box(0, 1, (6,))`` and
    ``primitive_time`` ``Box(0, 10, (1,))`` (s), float32; ``info["primitive"]`` names the
    recognised primitive.

    Raises:
        ValueError: an unknown recogniser, an observation without the recogniser's inputs or
            with another glove size, or one that already has these keys.
    """

    def __init__(self, env: gym.Env, recogniser: Any = DEFAULT_RECOGNISER) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, recogniser=recogniser)
        gym.Wrapper.__init__(self, env)
        imu = _imu_space(env)
        self.recogniser = StreamingRecogniser(recogniser, 1)
        names = env.observation_space.spaces
        keys = INPUT_SETS[self.recogniser.inputs]
        missing = [key for key in keys if key not in names]
        if missing:
            raise ValueError(f"the recogniser reads {missing} ({self.recogniser.inputs!r} inputs), which the env "
                             f"does not observe (it has {sorted(names)})")  # fmt: skip
        width = sum(int(np.prod(names[key].shape[1:] if key == "imu" else names[key].shape)) for key in keys)
        if width != self.recogniser.n_inputs:
            raise ValueError(f"the recogniser takes {self.recogniser.n_inputs} inputs per sample "
                             f"({self.recogniser.imu_layout} glove) but the env gives {width} ({imu.shape[1]} IMUs)")
        clash = sorted(set(OBS_KEYS) & set(names))
        if clash:
            raise ValueError(f"the observation already has {clash}: wrap with one RecognisedPrimitive only")
        self.observation_space = spaces.Dict({
            **names,
            "primitive_probs": spaces.Box(0.0, 1.0, shape=(len(PRIMITIVES),), dtype=np.float32),
            "primitive_time": spaces.Box(0.0, MAX_PRIMITIVE_TIME, shape=(1,), dtype=np.float32),
        })  # fmt: skip
        self.dt = float(env.unwrapped.dt)
        self._probs = np.zeros(len(PRIMITIVES), dtype=np.float32)
        self._current, self._since = -1, 0.0

    def _observe(self, obs: dict[str, Any], info: dict[str, Any], first: bool) -> tuple[dict, dict]:
        self._probs = self.recogniser.step(step_inputs(obs, self.recogniser.inputs)[None])[0]
        current = int(np.argmax(self._probs))
        self._since = 0.0 if first or current != self._current else self._since + self.dt
        self._current = current
        obs = {**obs, "primitive_probs": self._probs.copy(),
               "primitive_time": np.array([min(self._since, MAX_PRIMITIVE_TIME)], dtype=np.float32)}  # fmt: skip
        return obs, {**info, "primitive": PRIMITIVES[current]}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.recogniser.reset()
        return self._observe(obs, info, first=True)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        obs, info = self._observe(obs, info, first=False)
        return obs, reward, terminated, truncated, info


@dataclasses.dataclass(frozen=True)
class PhaseGate:
    """Where the failure predictor's decisions may count: the recognised primitive is one of
    ``primitives`` and has been for at least ``dwell`` seconds."""

    primitives: tuple[str, ...] = ("close",)
    dwell: float = 1.0

    def __post_init__(self) -> None:
        unknown = [p for p in self.primitives if p not in PRIMITIVES]
        if not self.primitives or unknown:
            raise ValueError(f"gate primitives must be a non-empty subset of {PRIMITIVES}, got {self.primitives!r}")
        if not (np.isfinite(self.dwell) and 0.0 <= self.dwell <= MAX_PRIMITIVE_TIME):
            raise ValueError(f"dwell must be in [0, {MAX_PRIMITIVE_TIME:g}] s, got {self.dwell!r}")

    def check_space(self, space: spaces.Dict) -> None:
        missing = [key for key in OBS_KEYS if key not in space.spaces]
        if missing:
            raise ValueError(f"a PhaseGate reads {missing}: wrap the env in a RecognisedPrimitive first")

    def allowed(self, probs: np.ndarray, time: np.ndarray) -> np.ndarray:
        """``(n,)`` bool from batched ``primitive_probs`` ``(n, 6)`` and ``primitive_time`` ``(n, 1)``."""
        index = np.asarray([PRIMITIVES.index(p) for p in self.primitives])
        current = np.asarray(probs).argmax(axis=-1)
        return np.isin(current, index) & (np.asarray(time).reshape(-1) >= self.dwell - 1e-9)
