"""Helper policies of ``softgrasp/DualArmRecovery-v0`` and ``-v1``, the oracle trigger and the
always-on trigger.

Policies answer SB3's batched ``predict(obs, state, episode_start, deterministic)`` as the
other baselines (:mod:`softgrasp_gym.agents.baselines`):

* :class:`NoRecovery`: the helper waits at home all episode (``HELPER_HOME``).
* :class:`ScriptedRecovery`: the paper's controller
  (:class:`~softgrasp_gym.controllers.recovery.RecoveryPrimitive`), started by the trigger it
  observes: ``failure_trigger`` and ``failure_probs`` of
  :class:`~softgrasp_gym.wrappers.FailurePredictorObservation` (the shipped GRU in the online
  loop: 5 Hz FIFO, the same slip class 5 times in a row) or of :class:`OracleSlipObservation`
  (the true onset and direction). The slip class is the argmax of ``failure_probs`` at the
  step the trigger first reads 1 (the decision that completed the run).

:class:`OracleSlipObservation` adds the predictor wrapper's keys, computed from the ground
truth: from the labelled slip onset (:mod:`softgrasp_gym.physics.labels`), ``failure_trigger``
is 1 and ``failure_probs`` is one-hot on the labelled direction. :class:`AlwaysSlipObservation`
adds them with a trigger from the first step on, its class looked up from the holder's grasp:
the baseline that sends the helper out in every episode, with no prediction at all.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from softgrasp_gym.controllers.recovery import RecoveryConfig, RecoveryPrimitive
from softgrasp_gym.physics.labels import CLASSES_3
from softgrasp_gym.tasks.dual_arm_recovery import HELPER_HOME

ACTION_SHAPE = (7,)  # DualArmRecovery-v0's helper: wrist velocities (6), closure
TRIGGER_KEYS = ("failure_probs", "failure_trigger", "time_since_trigger")
MAX_TIME_SINCE_TRIGGER = 10.0  # s, as the predictor wrapper's


def check_action_space(space: spaces.Space, policy: str) -> None:
    """A clear error unless ``space`` is the helper's ``Box(-1, 1, (7,))``."""
    if not (isinstance(space, spaces.Box) and space.shape == ACTION_SHAPE
            and np.all(space.low == -1.0) and np.all(space.high == 1.0)):
        raise ValueError(f"{policy} acts on DualArmRecovery-v0's Box(-1, 1, {ACTION_SHAPE}) helper actions; "
                         f"the env has {space}")


def _batch(obs: dict[str, np.ndarray]) -> int:
    imu = np.asarray(obs["imu"])
    if imu.ndim != 4:
        raise ValueError(f"expected a batch of observations, obs['imu'] of shape (n_envs, window, n_imu, 6), got {imu.shape}")
    return imu.shape[0]


class NoRecovery:
    """The helper waits at home, hand open, all episode."""

    def __init__(self, action_space: spaces.Space) -> None:
        check_action_space(action_space, "NoRecovery")
        self.action_space = action_space

    def predict(self, obs, state=None, episode_start=None, deterministic: bool = True):
        return np.tile(HELPER_HOME.astype(np.float32), (_batch(obs), 1)), state


class ScriptedRecovery:
    """Averta 2021's regrasp on the trigger the observation carries (see the module doc).

    Args:
        action_space: the env's (the helper's) action space.
        n_envs: observations per call.
        control_dt: the env's control period (s).
        classes: the class order of ``failure_probs`` (the shipped GRUs' and the oracle's).
        config: the regrasp's geometry, speeds and stop force.
    """

    def __init__(self, action_space: spaces.Space, n_envs: int = 1, control_dt: float = 1.0 / 70.0,
                 classes: tuple[str, ...] = CLASSES_3, config: RecoveryConfig | None = None) -> None:
        check_action_space(action_space, "ScriptedRecovery")
        if n_envs < 1:
            raise ValueError(f"n_envs must be >= 1, got {n_envs!r}")
        self.action_space = action_space
        self.classes = tuple(classes)
        self.primitives = [RecoveryPrimitive(control_dt, config) for _ in range(n_envs)]

    def predict(self, obs, state=None, episode_start=None, deterministic: bool = True):
        n = _batch(obs)
        if n != len(self.primitives):
            raise ValueError(f"ScriptedRecovery was built for {len(self.primitives)} envs, got a batch of {n}")
        missing = [key for key in TRIGGER_KEYS[:2] if key not in obs]
        if missing:
            raise ValueError(f"ScriptedRecovery needs the trigger in the observation ({missing} missing): wrap the env "
                             "with FailurePredictorObservation or OracleSlipObservation")
        starts = np.zeros(n, dtype=bool) if episode_start is None else np.asarray(episode_start, dtype=bool)
        actions = np.empty((n, *ACTION_SHAPE), dtype=np.float32)
        for i, primitive in enumerate(self.primitives):
            one = {key: np.asarray(value[i]) for key, value in obs.items()}
            if starts[i]:
                primitive.reset()
            if primitive.phase == "wait" and float(one["failure_trigger"][0]) > 0.5:
                slip = self.classes[int(np.argmax(one["failure_probs"]))]
                if slip != "success":
                    primitive.start(slip, one)
            actions[i] = primitive(one)
        return actions, state


def _trigger_spaces(env: gym.Env) -> spaces.Dict:
    """``env``'s observation space with the predictor wrapper's keys; ValueError if it has them."""
    clash = sorted(set(TRIGGER_KEYS) & set(env.observation_space.spaces))
    if clash:
        raise ValueError(f"the observation already has {clash}: wrap with one trigger source only")
    return spaces.Dict({
        **env.observation_space.spaces,
        "failure_probs": spaces.Box(0.0, 1.0, shape=(len(CLASSES_3),), dtype=np.float32),
        "failure_trigger": spaces.Box(0.0, 1.0, shape=(1,), dtype=np.float32),
        "time_since_trigger": spaces.Box(0.0, MAX_TIME_SINCE_TRIGGER, shape=(1,), dtype=np.float32),
    })


class OracleSlipObservation(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """The predictor wrapper's keys from the ground truth: a perfect, on-time slip classifier.

    ``failure_probs`` (``Box(0, 1, (3,))``, classes ``success, central, lateral``) is one-hot
    on ``success`` until the labelled slip onset (``info["labels"]["slipping"]``), then on
    the labelled direction; ``failure_trigger`` (``Box(0, 1, (1,))``) is 1 from the onset on;
    ``time_since_trigger`` (``Box(0, 10, (1,))``, s) counts from it.
    """

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)
        self.observation_space = _trigger_spaces(env)
        self._onset: float | None = None

    def _augment(self, obs: dict[str, Any], info: dict[str, Any]) -> dict[str, Any]:
        labels = info["labels"]
        probs = np.zeros(len(CLASSES_3), dtype=np.float32)
        if labels["slipping"] and labels["slip_direction"] in CLASSES_3:
            if self._onset is None:
                self._onset = float(info["time"])
            probs[CLASSES_3.index(labels["slip_direction"])] = 1.0
        else:
            probs[CLASSES_3.index("success")] = 1.0
        since = 0.0 if self._onset is None else min(float(info["time"]) - self._onset, MAX_TIME_SINCE_TRIGGER)
        return {**obs, "failure_probs": probs,
                "failure_trigger": np.array([float(self._onset is not None)], dtype=np.float32),
                "time_since_trigger": np.array([since], dtype=np.float32)}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._onset = None
        return self._augment(obs, info), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self._augment(obs, info), reward, terminated, truncated, info


#: The slip a holder's grasp is lost by, as far as the grasp alone tells: a top grasp lets the
#: object fall out through the palm (central), a lateral grasp lets it slide out sideways.
GRASP_SLIP = {"top": "central", "lateral": "lateral"}


class AlwaysSlipObservation(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """The predictor wrapper's keys for a trigger that fires at once in every episode.

    ``failure_trigger`` is 1 from the reset on; ``failure_probs`` is one-hot on the slip class
    of the holder's grasp (:data:`GRASP_SLIP`, from ``info["grasp"]``); ``time_since_trigger``
    counts from the reset. With :class:`ScriptedRecovery`, the helper goes to catch the object
    in every episode: what a warning adds is what a trigger earns above this.
    """

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)
        self.observation_space = _trigger_spaces(env)
        self._probs = np.zeros(len(CLASSES_3), dtype=np.float32)
        self._start = 0.0

    def _augment(self, obs: dict[str, Any], info: dict[str, Any]) -> dict[str, Any]:
        since = min(float(info["time"]) - self._start, MAX_TIME_SINCE_TRIGGER)
        return {**obs, "failure_probs": self._probs.copy(), "failure_trigger": np.ones(1, dtype=np.float32),
                "time_since_trigger": np.array([since], dtype=np.float32)}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        if info["grasp"] not in GRASP_SLIP:
            raise ValueError(f"AlwaysSlipObservation knows the grasps {sorted(GRASP_SLIP)}, got {info['grasp']!r}")
        self._probs = np.zeros(len(CLASSES_3), dtype=np.float32)
        self._probs[CLASSES_3.index(GRASP_SLIP[info["grasp"]])] = 1.0
        self._start = float(info["time"])
        return self._augment(obs, info), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self._augment(obs, info), reward, terminated, truncated, info
