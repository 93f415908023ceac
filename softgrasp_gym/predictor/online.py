"""Online failure prediction over many environments at once (Averta et al. 2021's loop).

Reference loop (``mode="windowed"``, the paper's): each environment has a first-in
first-out window of the last ``N`` samples (``N`` = the training sequence length),
zero-initialised; the IMUs stream at 70 Hz and inference runs at 5 Hz, i.e. after every
14th sample of that environment (``sample_rate / inference_rate``), on the whole window;
the decision is the network's last-step output. A *trigger* fires when the same slip class
(any class but ``"success"``) is decided ``k = 5`` times in a row.

Streaming (``mode="streaming"``, recurrent networks only): the network's recurrent state is
carried from sample to sample, so each sample costs one recurrent step, O(1) in ``N``,
instead of re-running ``N`` steps at every inference. Decisions and the trigger are taken
at the same 5 Hz ticks as in the reference. The stream starts (and restarts on
:meth:`OnlinePredictor.reset`) from the state the network reaches after ``N`` zero samples,
the equivalent of the zero-initialised FIFO (the zero state when ``N`` is unknown).

When the two modes differ. The window re-runs the network from the zero state over
``N - t`` zeros and the ``t`` samples seen so far; the stream has run over ``N`` zeros and
the same ``t`` samples. The inputs are the same but (1) the zero prefix before the first
sample is shorter in the window (``N - t`` instead of ``N``), which matters only while the
network still remembers where its state started, and (2) once ``t > N`` the window has
forgotten the samples older than ``N`` while the stream has not. A network that forgets
faster than ``N`` samples gives the same decisions in both modes (up to float rounding on
near ties); one with a longer memory can differ, and then the stream is the one that
matches how the network was trained on whole sequences.

Priming (:meth:`OnlinePredictor.prime`): right after a reset, an environment's past can
be loaded from samples recorded before the episode (SlipHold-v2's pre-roll window), so the
first decisions see real history instead of zeros: the FIFO then holds the last
``min(T, N)`` of the ``T`` samples (zeros before them if ``T < N``); the stream advances its
start state through all ``T``. Priming decides nothing and keeps the sample count at 0, so
the 5 Hz ticks still count from the first pushed sample.

All environments are handled in one forward pass per :meth:`OnlinePredictor.push`
(``samples``: ``(n_envs, n_imu, 6)``); each environment keeps its own sample count, so an
environment reset in the middle of others infers on its own 5 Hz phase.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import os
from typing import Any, Sequence

import numpy as np
import torch

from softgrasp_gym.predictor.networks import IMUNet, RecurrentNet

MODES = ("windowed", "streaming")
DEFAULT_SAMPLE_RATE = 70.0


@dataclasses.dataclass
class Decisions:
    """What :meth:`OnlinePredictor.push` returns, one entry per environment.

    Attributes:
        decided: ``(n_envs,)`` bool, an inference (a 5 Hz tick) happened at this push.
        pred: ``(n_envs,)`` int, the latest decided class index (``-1`` before the first).
        probs: ``(n_envs, n_classes)`` float32, softmax of the latest decision (NaN before).
        run: ``(n_envs,)`` int, consecutive decisions of the same slip class, up to now.
        trigger: ``(n_envs,)`` bool, the run reached ``k`` at this push (once per run).
        triggered: ``(n_envs,)`` bool, a trigger fired since the last reset (latched).
        trigger_class: ``(n_envs,)`` int, the slip class of the first trigger since the
            last reset, ``-1`` if none.
    """

    decided: np.ndarray
    pred: np.ndarray
    probs: np.ndarray
    run: np.ndarray
    trigger: np.ndarray
    triggered: np.ndarray
    trigger_class: np.ndarray


class OnlinePredictor:
    """Batched online inference and the k-in-a-row slip trigger.

    Args:
        model: a network of :mod:`softgrasp_gym.predictor.networks`; set to ``eval()``.
        n_envs: number of environments pushed together.
        config: the checkpoint config (from :func:`~softgrasp_gym.predictor.checkpoint.load`);
            its ``sample_rate`` must equal ``sample_rate`` and its ``n_imu`` the model's;
            its ``window`` is the default FIFO length.
        sample_rate: the caller's IMU rate in Hz (70 for the suite's gloves).
        mode: ``"windowed"`` (the paper's FIFO, any network) or ``"streaming"`` (recurrent
            networks).
        window: FIFO length ``N`` in samples (default ``config["window"]``); required for
            ``"windowed"``; in ``"streaming"`` it sets the zero prefix of the start state.
        inference_rate: decisions per second (5 Hz); ``sample_rate / inference_rate`` must
            be a whole number of samples (70 Hz: 5 -> every 14, 10 -> every 7).
        k: consecutive identical slip decisions that fire the trigger (5).
        confidence: in [0, 1), the least probability of its class for a slip decision to count
            towards the ``k``; one below it breaks the run, as a "success" decision does (0: the
            paper's rule; the model card calibrates one per network, the rule of
            :func:`~softgrasp_gym.predictor.evaluate.first_triggers`).

    Raises:
        ValueError: any argument out of range, a sample-rate or layout mismatch between the
            config and the caller/model, or streaming with a non-recurrent network.
    """

    def __init__(
        self,
        model: IMUNet,
        n_envs: int,
        *,
        config: dict[str, Any] | None = None,
        sample_rate: float = DEFAULT_SAMPLE_RATE,
        mode: str = "windowed",
        window: int | None = None,
        inference_rate: float = 5.0,
        k: int = 5,
        confidence: float = 0.0,
    ):
        if not isinstance(model, IMUNet):
            raise ValueError(f"expected a softgrasp_gym.predictor network, got {type(model).__name__}")
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        if mode == "streaming" and not isinstance(model, RecurrentNet):
            raise ValueError(
                f"streaming needs a recurrent network (Predictor or GRUPredictor), got {type(model).__name__}"
            )
        self.n_envs = _int(n_envs, "n_envs")
        self.k = _int(k, "k")
        if isinstance(confidence, bool) or not isinstance(confidence, (int, float)) or not 0.0 <= confidence < 1.0:
            raise ValueError(f"confidence must be a number in [0, 1), got {confidence!r}")
        self.confidence = float(confidence)
        self.sample_rate = _rate(sample_rate, "sample_rate")
        self.inference_rate = _rate(inference_rate, "inference_rate")
        hop = self.sample_rate / self.inference_rate
        if abs(hop - round(hop)) > 1e-9 or round(hop) < 1:
            raise ValueError(
                f"inference_rate must divide sample_rate {self.sample_rate:g} Hz into a whole number "
                f"of samples (e.g. 5 Hz -> every 14 at 70 Hz), got {self.inference_rate:g} Hz"
            )
        self.hop = int(round(hop))
        if config is not None:
            trained = config.get("sample_rate")
            if trained is None or not math.isclose(float(trained), self.sample_rate, rel_tol=1e-9):
                raise ValueError(
                    f"the model was trained at sample_rate {trained!r} Hz (config) but the caller "
                    f"streams at {self.sample_rate:g} Hz; expected equal rates"
                )
            if config.get("n_imu", model.n_imu) != model.n_imu:
                raise ValueError(f"config n_imu {config.get('n_imu')!r} does not match the model's {model.n_imu}")
            if window is None:
                window = config.get("window")
        if window is None and mode == "windowed":
            raise ValueError("windowed mode needs the FIFO length: pass window= or a config with 'window'")
        self.window = None if window is None else _int(window, "window")
        self.mode = mode
        self.model = model.eval()
        self.classes = model.classes
        self.success = self.classes.index("success")
        self.config = config
        self._device = model.norm_mean.device
        self._sample_shape = (self.n_envs, *model.sample_shape)

        n, n_cls = self.n_envs, model.n_classes
        self._count = np.zeros(n, dtype=np.int64)
        self._pred = np.full(n, -1, dtype=np.int64)
        self._probs = np.full((n, n_cls), np.nan, dtype=np.float32)
        self._run_class = np.full(n, -1, dtype=np.int64)
        self._run = np.zeros(n, dtype=np.int64)
        self._triggered = np.zeros(n, dtype=bool)
        self._trigger_class = np.full(n, -1, dtype=np.int64)
        if mode == "windowed":
            self._buffer = torch.zeros((n, self.window, *model.sample_shape), device=self._device)
            self._head = np.zeros(n, dtype=np.int64)  # next slot to write = oldest sample
            self._arange = np.arange(self.window)
        else:
            with torch.inference_mode():
                if self.window:
                    zeros = torch.zeros((1, self.window, *model.sample_shape), device=self._device)
                    _, pad = model.forward_stateful(zeros, None)
                else:
                    pad = model.zero_state(1)
            self._pad_state = tuple(s.clone() for s in pad)
            self._state = tuple(s.repeat(1, n, 1).contiguous() for s in self._pad_state)

    @classmethod
    def from_checkpoint(cls, directory: str | os.PathLike, n_envs: int, **kwargs: Any) -> "OnlinePredictor":
        """Loads a checkpoint and wraps it; ``kwargs`` as for the constructor."""
        from softgrasp_gym.predictor.checkpoint import load

        device = kwargs.pop("device", "cpu")
        model, config = load(directory, device=device)
        return cls(model, n_envs, config=config, **kwargs)

    # ------------------------------------------------------------------------------------
    def reset(self, env_indices: Sequence[int] | np.ndarray | None = None) -> None:
        """Restarts the given environments (all when ``None``): empty (zero) FIFO, start
        state, sample count, decisions and trigger."""
        idx = self._indices(env_indices)
        if idx.size == 0:
            return
        self._count[idx] = 0
        self._pred[idx] = -1
        self._probs[idx] = np.nan
        self._run_class[idx] = -1
        self._run[idx] = 0
        self._triggered[idx] = False
        self._trigger_class[idx] = -1
        t_idx = torch.as_tensor(idx, device=self._device)
        with torch.inference_mode():
            if self.mode == "windowed":
                self._buffer[t_idx] = 0.0
                self._head[idx] = 0
            else:
                for s, pad in zip(self._state, self._pad_state):
                    s[:, t_idx] = pad

    def prime(self, env_indices: Sequence[int] | np.ndarray | None, history: Any) -> None:
        """Loads ``history`` as the past of environments just reset (all when ``None``).

        Windowed: the FIFO holds the last ``min(T, window)`` samples, zeros before them if
        ``T < window``, the next push overwriting the oldest. Streaming: the start state is
        advanced through all ``T`` samples. No decision is made and the sample count stays
        0, so the 5 Hz ticks count from the first :meth:`push`.

        Args:
            env_indices: the environments, in the order of ``history``'s rows (distinct
                integers, or an ``(n_envs,)`` bool mask).
            history: ``(len(env_indices), T, n_imu, 6)`` raw IMU readings, oldest first,
                ``T >= 1``, finite.

        Raises:
            ValueError: a wrong shape, non-finite values, or an environment that was pushed
                samples since its reset.
        """
        idx = self._indices(env_indices, ordered=True)
        x = self._check_history(history, idx.size)
        if idx.size == 0:
            return
        pushed = idx[self._count[idx] != 0]
        if pushed.size:
            raise ValueError(f"prime right after reset(): envs {pushed.tolist()} were pushed samples since their reset")
        t_idx = torch.as_tensor(idx, device=self._device)
        with torch.inference_mode():
            if self.mode == "windowed":
                t = min(x.shape[1], self.window)
                fifo = torch.zeros((idx.size, self.window, *self.model.sample_shape), device=self._device)
                fifo[:, self.window - t :] = x[:, x.shape[1] - t :]
                self._buffer[t_idx] = fifo
                self._head[idx] = 0
            else:
                start = tuple(pad.repeat(1, idx.size, 1) for pad in self._pad_state)
                _, state = self.model.forward_stateful(x, start)
                for s, primed in zip(self._state, state):
                    s[:, t_idx] = primed

    def push(self, samples: Any, allowed: Any = None) -> Decisions:
        """Adds one sample per environment and runs the due inferences in one forward pass.

        Args:
            samples: ``(n_envs, n_imu, 6)`` raw IMU readings (numpy or torch), finite.
            allowed: ``(n_envs,)`` bool, whose decisions at this sample may count towards the
                trigger (``None``: all). A decision that may not count is still made and
                reported, but it breaks its environment's run, as a "success" decision does:
                a trigger gate (:class:`~softgrasp_gym.wrappers.PhaseGate`).

        Returns:
            The :class:`Decisions` of all environments after this sample.

        Raises:
            ValueError: wrong shape (e.g. a glove with another IMU count) or NaN / inf, or an
                ``allowed`` that is not ``(n_envs,)`` bool.
        """
        x = self._check(samples)
        gate = self._check_allowed(allowed)
        self._count += 1
        due = np.flatnonzero(self._count % self.hop == 0)
        logits = None
        with torch.inference_mode():
            if self.mode == "windowed":
                rows = torch.arange(self.n_envs, device=self._device)
                self._buffer[rows, torch.as_tensor(self._head, device=self._device)] = x
                self._head = (self._head + 1) % self.window
                if due.size:
                    order = (self._head[due, None] + self._arange) % self.window  # oldest first
                    windows = self._buffer[
                        torch.as_tensor(due, device=self._device)[:, None], torch.as_tensor(order, device=self._device)
                    ]
                    out = self.model(windows)
                    logits = out[:, -1] if out.ndim == 3 else out
            else:
                out, self._state = self.model.forward_stateful(x[:, None], self._state)
                if due.size:
                    logits = out[torch.as_tensor(due, device=self._device), 0] if due.size < self.n_envs else out[:, 0]
        trigger = np.zeros(self.n_envs, dtype=bool)
        if logits is not None:
            probs = torch.softmax(logits.float(), dim=-1).cpu().numpy()
            self._update(due, probs, trigger, gate[due])
        decided = np.zeros(self.n_envs, dtype=bool)
        decided[due] = True
        return Decisions(
            decided=decided,
            pred=self._pred.copy(),
            probs=self._probs.copy(),
            run=self._run.copy(),
            trigger=trigger,
            triggered=self._triggered.copy(),
            trigger_class=self._trigger_class.copy(),
        )

    # ------------------------------------------------------------------------------------
    def _update(self, due: np.ndarray, probs: np.ndarray, trigger: np.ndarray, counts: np.ndarray) -> None:
        pred = probs.argmax(axis=1)
        self._pred[due] = pred
        self._probs[due] = probs
        slip = (pred != self.success) & counts & (probs[np.arange(due.size), pred] >= self.confidence)
        same = slip & (pred == self._run_class[due])
        run = np.where(same, self._run[due] + 1, np.where(slip, 1, 0))
        self._run[due] = run
        self._run_class[due] = np.where(slip, pred, -1)
        fired = run == self.k
        trigger[due] = fired
        first = fired & ~self._triggered[due]
        self._trigger_class[due[first]] = pred[first]
        self._triggered[due] |= fired

    def _check(self, samples: Any) -> torch.Tensor:
        if isinstance(samples, torch.Tensor):
            x = samples.detach()
            if x.is_complex() or x.dtype == torch.bool:
                raise ValueError(f"samples must be real numbers, got dtype {x.dtype}")
        else:
            try:
                arr = np.asarray(samples)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"samples must be a numeric array {self._sample_shape}: {exc}") from exc
            if arr.dtype.kind not in "fiu":
                raise ValueError(f"samples must be real numbers, got dtype {arr.dtype}")
            x = torch.from_numpy(np.ascontiguousarray(arr, dtype=np.float32))
        if tuple(x.shape) != self._sample_shape:
            n_imu = self._sample_shape[1]
            got = f"{x.shape[1]} IMUs" if x.ndim == 3 else "another rank"
            raise ValueError(
                f"expected samples (n_envs, n_imu, 6) = {self._sample_shape} ({n_imu} IMUs x 6 channels "
                f"for the model's layout), got {tuple(x.shape)} ({got})"
            )
        x = x.to(device=self._device, dtype=torch.float32)
        if x.device.type == "cpu":
            finite = np.isfinite(x.numpy()).reshape(self.n_envs, -1).all(axis=1)
        else:
            finite = torch.isfinite(x).flatten(1).all(dim=1).cpu().numpy()
        if not finite.all():
            bad = np.flatnonzero(~finite).tolist()
            raise ValueError(f"samples must be finite (no NaN / inf); non-finite samples for envs {bad}")
        return x

    def _check_allowed(self, allowed: Any) -> np.ndarray:
        if allowed is None:
            return np.ones(self.n_envs, dtype=bool)
        arr = np.asarray(allowed)
        if arr.dtype != bool or arr.shape != (self.n_envs,):
            raise ValueError(f"allowed must be an ({self.n_envs},) bool array, got {arr.dtype} {arr.shape}")
        return arr

    def _check_history(self, history: Any, n: int) -> torch.Tensor:
        expected = f"(len(env_indices), T, n_imu, 6) = ({n}, T, {', '.join(map(str, self._sample_shape[1:]))})"
        if isinstance(history, torch.Tensor):
            history = history.detach().cpu().numpy()
        try:
            arr = np.asarray(history)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"history must be a numeric array {expected}: {exc}") from exc
        if arr.dtype.kind not in "fiu":
            raise ValueError(f"history must be real numbers, got dtype {arr.dtype}")
        if arr.ndim != 4 or arr.shape[0] != n or arr.shape[1] < 1 or arr.shape[2:] != self._sample_shape[1:]:
            raise ValueError(f"expected history {expected} with T >= 1, oldest first; got {arr.shape}")
        finite = np.isfinite(arr).all(axis=(1, 2, 3))
        if not finite.all():
            raise ValueError(f"history must be finite (no NaN / inf); non-finite rows {np.flatnonzero(~finite).tolist()}")
        return torch.from_numpy(np.ascontiguousarray(arr, dtype=np.float32)).to(self._device)

    def _indices(self, env_indices: Any, ordered: bool = False) -> np.ndarray:
        """Sorted unique indices, or with ``ordered`` the given order (no repeats allowed)."""
        if env_indices is None:
            return np.arange(self.n_envs)
        idx = np.asarray(env_indices)
        if idx.dtype == bool:
            if idx.shape != (self.n_envs,):
                raise ValueError(f"a boolean env mask must have shape ({self.n_envs},), got {idx.shape}")
            return np.flatnonzero(idx)
        idx = idx.reshape(-1)
        if idx.size and (not np.issubdtype(idx.dtype, np.integer) or idx.min() < 0 or idx.max() >= self.n_envs):
            raise ValueError(f"env_indices must be integers in [0, {self.n_envs}), got {env_indices!r}")
        if not ordered:
            return np.unique(idx.astype(np.int64))
        if np.unique(idx).size != idx.size:
            raise ValueError(f"env_indices must not repeat an env, got {env_indices!r}")
        return idx.astype(np.int64)


def _int(value: Any, name: str) -> int:
    if not isinstance(value, numbers.Integral) or isinstance(value, bool) or value < 1:
        raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    return int(value)


def _rate(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a positive number of Hz, got {value!r}")
    return float(value)


__all__ = ["Decisions", "MODES", "OnlinePredictor"]
