"""Baseline policies of ``softgrasp/SlipHold-v0`` with Stable-Baselines3's ``predict`` interface.

Every policy here (and a loaded SB3 model) answers
``predict(obs, state=None, episode_start=None, deterministic=True) -> (actions, state)`` on a
batch of observations (a dict of arrays with a leading env axis, as an SB3 ``VecEnv``
returns them), so :mod:`softgrasp_gym.agents.evaluation` and the leaderboard treat them
alike. ``episode_start`` (``(n_envs,)`` bool) flags observations that begin an episode.

Actions follow SlipHold: ``[grip, tilt_x, tilt_y]`` in [-1, 1]; ``grip`` 0 is the
nominal grip, +1 the hardest squeeze. The wrist is never tilted by these baselines. The
privileged reactions (:class:`DisturbanceReaction`, :class:`SlipOnsetReaction`) read what
only the simulator knows (SlipHold-v2's ``privileged=True`` observation): ceilings for the
leaderboard, ranked apart from the policies that see only the glove.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

ACTION_SHAPE = (3,)  # SlipHold-v0: grip, tilt_x, tilt_y
GRIP = 0


def check_action_space(space: spaces.Space, policy: str) -> None:
    """A clear error unless ``space`` is SlipHold's ``Box(-1, 1, (3,))``."""
    if not (isinstance(space, spaces.Box) and space.shape == ACTION_SHAPE
            and np.all(space.low == -1.0) and np.all(space.high == 1.0)):
        raise ValueError(f"{policy} acts on SlipHold-v0's Box(-1, 1, {ACTION_SHAPE}) actions; the env has {space}")


def _n_envs(obs: dict[str, np.ndarray]) -> int:
    imu = np.asarray(obs["imu"])
    if imu.ndim != 4:
        raise ValueError(f"expected a batch of observations, obs['imu'] of shape (n_envs, window, n_imu, 6), got {imu.shape}")
    return imu.shape[0]


class ConstantGrip:
    """Hold the grip at ``grip`` (in [-1, 1]) all episode."""


    def __init__(self, action_space: spaces.Space, grip: float) -> None:
        check_action_space(action_space, type(self).__name__)
        if not -1.0 <= grip <= 1.0:
            raise ValueError(f"grip must be in [-1, 1], got {grip!r}")
        self.action_space = action_space
        self.grip = float(grip)

    def predict(self, obs, state=None, episode_start=None, deterministic: bool = True):
        actions = np.zeros((_n_envs(obs), *ACTION_SHAPE), dtype=np.float32)
        actions[:, GRIP] = self.grip
        return actions, state


class NoReaction(ConstantGrip):
    """The nominal grip throughout: what the hand does without any sensing."""


    def __init__(self, action_space: spaces.Space) -> None:
        super().__init__(action_space, 0.0)


class MaxGrip(ConstantGrip):
    """Always squeeze as hard as possible."""


    def __init__(self, action_space: spaces.Space) -> None:
        super().__init__(action_space, 1.0)


class FragileFlagRule:
    """The nominal grip on fragile objects, the hardest squeeze on the others, all episode
    (reads the observed ``fragile`` flag; a reference rule, not privileged)."""

    def __init__(self, action_space: spaces.Space) -> None:
        check_action_space(action_space, "FragileFlagRule")
        self.action_space = action_space

    def predict(self, obs, state=None, episode_start=None, deterministic: bool = True):
        actions = np.zeros((_n_envs(obs), *ACTION_SHAPE), dtype=np.float32)
        actions[:, GRIP] = np.where(np.asarray(obs["fragile"])[:, 0] > 0.5, 0.0, 1.0)
        return actions, state


#: Grip action of the privileged reactions on fragile objects: a 1.22x force limit, about
#: 100 N of hand normal force (below SlipHold's 105 N crush threshold; measured on v2).
FRAGILE_SQUEEZE = 0.7


#: The observation entries the privileged reactions read (SlipHold-v2 with ``privileged=True``).
PRIVILEGED_KEYS = ("disturbance", "slipping", "fragile")


class _PrivilegedReaction:
    """Nominal grip until ``fires(obs)`` is first true in an episode, then the squeeze
    (``FRAGILE_SQUEEZE`` on fragile objects, +1 on the others) to the episode's end.
    Reads SlipHold-v2's privileged observation (``gym.make(..., privileged=True)``)."""

    def __init__(self, action_space: spaces.Space) -> None:
        check_action_space(action_space, type(self).__name__)
        self.action_space = action_space
        self._on = np.zeros(0, dtype=bool)

    def fires(self, obs) -> np.ndarray:
        raise NotImplementedError

    def predict(self, obs, state=None, episode_start=None, deterministic: bool = True):
        missing = [key for key in PRIVILEGED_KEYS if key not in obs]
        if missing:
            raise ValueError(f"{type(self).__name__} reads the privileged observation {missing}: "
                             "make the env with privileged=True (SlipHold-v2 to -v4)")
        n = _n_envs(obs)
        if self._on.shape != (n,):
            self._on = np.zeros(n, dtype=bool)
        if episode_start is not None:
            self._on[np.asarray(episode_start, dtype=bool)] = False
        self._on |= self.fires(obs)
        squeeze = np.where(np.asarray(obs["fragile"])[:, 0] > 0.5, FRAGILE_SQUEEZE, 1.0)
        actions = np.zeros((n, *ACTION_SHAPE), dtype=np.float32)
        actions[:, GRIP] = np.where(self._on, squeeze, 0.0)
        return actions, state


class DisturbanceReaction(_PrivilegedReaction):
    """Squeeze ``lag`` s after the scenario's disturbance starts (privileged)."""

    def __init__(self, action_space: spaces.Space, lag: float = 0.0) -> None:
        super().__init__(action_space)
        if not (np.isfinite(lag) and lag >= 0):
            raise ValueError(f"lag must be a finite number of seconds >= 0, got {lag!r}")
        self.lag = float(lag)

    def fires(self, obs) -> np.ndarray:
        disturbance = np.asarray(obs["disturbance"])
        return (disturbance[:, 0] > 0.5) & (disturbance[:, 1] >= self.lag - 1e-6)


class SlipOnsetReaction(_PrivilegedReaction):
    """Squeeze at the labelled slip onset (5 mm or 0.08 rad in the palm; privileged)."""

    def fires(self, obs) -> np.ndarray:
        return np.asarray(obs["slipping"])[:, 0] > 0.5


class RandomPolicy:
    """Uniform random actions from a seeded copy of the action space."""


    def __init__(self, action_space: spaces.Box, seed: int) -> None:
        if not isinstance(action_space, spaces.Box):
            raise ValueError(f"RandomPolicy needs a Box action space, got {action_space}")
        self.action_space = spaces.Box(action_space.low, action_space.high, dtype=action_space.dtype)
        self.action_space.seed(seed)

    def predict(self, obs, state=None, episode_start=None, deterministic: bool = True):
        return np.stack([self.action_space.sample() for _ in range(_n_envs(obs))]), state


class PredictorTrigger:
    """Squeeze once the online predictor triggers (Averta et al. 2021: the same slip class
    decided ``k = 5`` times in a row at 5 Hz), nominal grip before.

    The predictor is fed the newest IMU sample of each observation, restarted at every
    ``episode_start`` (as :class:`~softgrasp_gym.wrappers.FailurePredictorObservation`
    does, so both see the same numbers), one batched forward pass per call. With ``prime``
    (for envs whose ``prime_predictors`` is true, SlipHold-v2) it is primed at each
    ``episode_start`` with that observation's ``"imu"`` window, the pre-roll samples.

    Args:
        action_space: the env's (SlipHold-v0's) action space.
        n_envs: observations per call.
        predictor: pretrained name, checkpoint directory or ``(model, config)``.
        squeeze: grip action after the trigger, in [-1, 1].
        mode, k, inference_rate, confidence: as :class:`~softgrasp_gym.predictor.OnlinePredictor`
            (``confidence``: a slip decision counts towards the ``k`` only at this probability).
        prime: prime the predictor at ``episode_start`` with ``obs["imu"]``.
    """

    def __init__(self, action_space: spaces.Space, n_envs: int = 1, predictor: Any = None, *, squeeze: float = 1.0,
                 mode: str = "windowed", k: int = 5, inference_rate: float = 5.0, confidence: float = 0.0,
                 prime: bool = False) -> None:
        from softgrasp_gym.wrappers.predictor import DEFAULT_PREDICTOR, PredictorFeatures

        check_action_space(action_space, "PredictorTrigger")
        if not -1.0 <= squeeze <= 1.0:
            raise ValueError(f"squeeze must be in [-1, 1], got {squeeze!r}")
        self.action_space = action_space
        self.squeeze = float(squeeze)
        self.prime = bool(prime)
        self.features = PredictorFeatures(
            DEFAULT_PREDICTOR if predictor is None else predictor, n_envs, mode=mode, k=k, inference_rate=inference_rate,
            confidence=confidence,
        )

    def predict(self, obs, state=None, episode_start=None, deterministic: bool = True):
        n = _n_envs(obs)
        if n != self.features.n_envs:
            raise ValueError(f"PredictorTrigger was built for {self.features.n_envs} envs, got a batch of {n}")
        if episode_start is None:
            raise ValueError("PredictorTrigger.predict needs episode_start, (n_envs,) bool, to restart the predictor")
        starts = np.asarray(episode_start, dtype=bool)
        if not starts.all():
            self.features.push(np.asarray(obs["imu"])[:, -1])
        if starts.any():
            idx = np.flatnonzero(starts)
            self.features.reset(idx, history=np.asarray(obs["imu"])[idx] if self.prime else None)
        actions = np.zeros((n, *ACTION_SHAPE), dtype=np.float32)
        actions[:, GRIP] = np.where(self.features.triggered, self.squeeze, 0.0)
        return actions, state
