"""Failure-predictor wrappers: a trained predictor's output in the observation or the reward.

The predictor runs online as on the real glove (:class:`~softgrasp_gym.predictor.OnlinePredictor`,
the paper's 5 Hz FIFO and ``k``-in-a-row trigger): at every step it is fed the newest sample
of the policy's (noisy) observation, ``obs["imu"][-1]``; at reset it is restarted (zero FIFO)
and fed nothing, so each episode is predicted from its first step on. An env whose
``prime_predictors`` is true (SlipHold-v2: :attr:`SoftGraspEnv.prime_predictors
<softgrasp_gym.envs.adapter.SoftGraspEnv.prime_predictors>`) instead has its predictor
primed at reset with the reset observation's ``"imu"`` window, the pre-roll samples
(:meth:`~softgrasp_gym.predictor.OnlinePredictor.prime`): the wrapper must then see the
env's full window (wrap it inside an :class:`~softgrasp_gym.wrappers.IMUWindow`). Before
the first decision the class probabilities read "success" with certainty (no evidence of
a slip).

* :class:`FailurePredictorObservation`: adds ``failure_probs`` (class probabilities,
  ``(n_classes,)``), ``failure_trigger`` (1 once the trigger fired this episode) and
  ``time_since_trigger`` (s, 0 before the trigger, capped at 10 s).
* :class:`FailurePredictorReward`: adds the shaping term ``"predictor"`` to the reward and
  to ``info["reward_terms"]``, from the predicted risk ``r = 1 - p(success)``: with
  ``potential=True`` (default) ``gamma * phi' - phi`` with ``phi = -weight * r`` (``phi' = 0``
  on termination), which leaves the optimal policies unchanged (Ng et al. 1999); otherwise
  ``-weight * r'``. Stacked on a :class:`FailurePredictorObservation` it reuses its decisions.
* :class:`VecFailurePredictor`: the same for a Stable-Baselines3 ``VecEnv``, one batched
  forward pass per vector step (the per-env wrappers' numbers, up to float rounding of
  batched matrix products); SB3's auto-reset is handled (``terminal_observation`` gets the
  features of the last step).
* :class:`VectorFailurePredictor`: the same for a Gymnasium ``VectorEnv`` (``gym.make_vec``,
  ``SyncVectorEnv``, ``AsyncVectorEnv``), in every autoreset mode, one batched forward pass
  per vector step.

``predictor`` is a pretrained name (:func:`softgrasp_gym.predictor.load_pretrained`), a
checkpoint directory (:func:`softgrasp_gym.predictor.load`) or a ``(model, config)`` pair.
Needs the ``train`` extra (torch, Stable-Baselines3).
"""

from __future__ import annotations

import os
import pathlib
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from softgrasp_gym.wrappers.sensors import _imu_space

#: The predictor SlipHold's wrappers and baselines use unless told otherwise.
DEFAULT_PREDICTOR = "softhand-averta17-gru1"
MAX_TIME_SINCE_TRIGGER = 10.0  # s, cap of the ``time_since_trigger`` feature
FEATURE_KEYS = ("failure_probs", "failure_trigger", "time_since_trigger")
PRIME_ATTR = "prime_predictors"


def primes_predictors(env: gym.Env) -> bool:
    """Whether ``env`` asks for predictors primed with its reset window (``prime_predictors``)."""
    return bool(getattr(env.unwrapped, PRIME_ATTR, False))


def sb3_primes(venv) -> np.ndarray:
    """``(num_envs,)`` bool: which envs of an SB3 ``VecEnv`` ask for priming."""
    if not venv.has_attr(PRIME_ATTR):
        return np.zeros(venv.num_envs, dtype=bool)
    return np.array(venv.get_attr(PRIME_ATTR), dtype=bool)


def _vector_primes(env: gym.vector.VectorEnv) -> np.ndarray:
    """``(num_envs,)`` bool: which sub-envs of a Gymnasium ``VectorEnv`` ask for priming."""
    call = getattr(env.unwrapped, "call", None)  # Sync/AsyncVectorEnv; asked so no worker raises
    if call is None or not all(call("has_wrapper_attr", PRIME_ATTR)):
        return np.zeros(env.num_envs, dtype=bool)
    return np.array(call(PRIME_ATTR), dtype=bool)


def resolve_predictor(predictor: Any) -> tuple[Any, dict[str, Any]]:
    """``(model, config)`` from a pretrained name, a checkpoint directory or such a pair."""
    from softgrasp_gym import predictor as package

    if isinstance(predictor, tuple) and len(predictor) == 2:
        model, config = predictor
        if not isinstance(model, package.IMUNet) or not isinstance(config, dict):
            raise ValueError(f"a (model, config) predictor needs an IMUNet and a dict, got {predictor!r}")
        return model, config
    if not isinstance(predictor, (str, os.PathLike)):
        raise ValueError(
            f"predictor must be a pretrained name, a checkpoint directory or (model, config), got {predictor!r}"
        )
    if pathlib.Path(predictor).is_dir():
        return package.load(predictor)
    load_pretrained = getattr(package, "load_pretrained", None)
    if load_pretrained is None:
        raise ValueError(f"predictor {str(predictor)!r} is not a checkpoint directory, and no pretrained weights ship")
    try:
        return load_pretrained(str(predictor))
    except (KeyError, ValueError, FileNotFoundError) as error:
        raise ValueError(
            f"predictor {str(predictor)!r} is neither a checkpoint directory nor a pretrained name: {error}"
        ) from error


class PredictorFeatures:
    """One :class:`OnlinePredictor` over ``n_envs`` environments and the features it yields."""

    def __init__(self, predictor: Any, n_envs: int, *, mode: str = "windowed", k: int = 5, inference_rate: float = 5.0,
                 confidence: float = 0.0):
        from softgrasp_gym.predictor import OnlinePredictor

        model, config = resolve_predictor(predictor)
        self.online = OnlinePredictor(model, n_envs, config=config, mode=mode, k=k, inference_rate=inference_rate,
                                      confidence=confidence)
        self.n_envs = n_envs
        self.classes = tuple(model.classes)
        self.n_imu = model.n_imu
        self.success = self.online.success
        self.dt = 1.0 / self.online.sample_rate
        self.probs = np.zeros((n_envs, len(self.classes)), dtype=np.float32)
        self.triggered = np.zeros(n_envs, dtype=bool)
        self.trigger_class = np.full(n_envs, -1, dtype=np.int64)
        self.since = np.zeros(n_envs)
        self.reset()

    def spaces(self) -> dict[str, spaces.Box]:
        return {
            "failure_probs": spaces.Box(0.0, 1.0, shape=(len(self.classes),), dtype=np.float32),
            "failure_trigger": spaces.Box(0.0, 1.0, shape=(1,), dtype=np.float32),
            "time_since_trigger": spaces.Box(0.0, MAX_TIME_SINCE_TRIGGER, shape=(1,), dtype=np.float32),
        }

    def check_env_space(self, space: spaces.Box) -> None:
        if space.shape[1] != self.n_imu:
            raise ValueError(f"the predictor expects {self.n_imu} IMUs but the env observes {space.shape[1]}")

    def reset(self, indices: Any = None, history: Any = None) -> None:
        """Restart ``indices`` (all when ``None``); with ``history``, ``(len(indices), T, n_imu, 6)``
        oldest first, prime them with it (:meth:`OnlinePredictor.prime`)."""
        idx = np.arange(self.n_envs) if indices is None else np.asarray(indices, dtype=np.int64)
        self.online.reset(idx)
        if history is not None:
            self.online.prime(idx, history)
        self.probs[idx] = 0.0
        self.probs[idx, self.success] = 1.0
        self.triggered[idx] = False
        self.trigger_class[idx] = -1
        self.since[idx] = 0.0

    def restart(self, indices: Any, windows: Any, prime: np.ndarray) -> None:
        """Restart ``indices``, priming those flagged in ``prime`` (``(n_envs,)`` bool) with their
        rows of ``windows`` (the batched reset observation's ``"imu"``, ``(n_envs, T, n_imu, 6)``)."""
        idx = np.asarray(indices, dtype=np.int64).reshape(-1)
        primed = prime[idx]
        self.reset(idx[~primed])
        if primed.any():
            self.reset(idx[primed], history=np.asarray(windows)[idx[primed]])

    def push(self, samples: np.ndarray, allowed: np.ndarray | None = None) -> np.ndarray:
        """Feed one sample per env (``(n_envs, n_imu, 6)``); return this push's trigger flags.
        ``allowed``: ``(n_envs,)`` bool, whose decisions may count towards the trigger (a gate)."""
        was = self.triggered.copy()
        d = self.online.push(np.asarray(samples, dtype=np.float32), allowed)
        self.probs[d.decided] = d.probs[d.decided]
        self.since[was] += self.dt
        self.triggered = d.triggered.copy()
        self.trigger_class = d.trigger_class.copy()
        return d.trigger

    def risk(self) -> np.ndarray:
        return 1.0 - self.probs[:, self.success].astype(np.float64)

    def features(self) -> dict[str, np.ndarray]:
        """Batched features, ``(n_envs, ...)`` float32."""
        return {
            "failure_probs": self.probs.copy(),
            "failure_trigger": self.triggered.astype(np.float32)[:, None],
            "time_since_trigger": np.minimum(self.since, MAX_TIME_SINCE_TRIGGER).astype(np.float32)[:, None],
        }

    def info(self, i: int) -> dict[str, Any]:
        cls = int(self.trigger_class[i])
        return {
            "probs": self.probs[i].copy(),
            "risk": float(self.risk()[i]),
            "triggered": bool(self.triggered[i]),
            "trigger_class": self.classes[cls] if cls >= 0 else None,
        }


def _find(env: gym.Env, kind: type) -> gym.Env | None:
    while isinstance(env, gym.Wrapper):
        if isinstance(env, kind):
            return env
        env = env.env
    return None


class FailurePredictorObservation(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Add the online predictor's probabilities, trigger and time since trigger.

    Observation space: the env's ``Dict`` plus ``failure_probs`` ``Box(0, 1, (n_classes,))``,
    ``failure_trigger`` ``Box(0, 1, (1,))`` and ``time_since_trigger`` ``Box(0, 10, (1,))``
    (s), all float32. ``info["predictor"]``: ``probs``, ``risk``, ``triggered``,
    ``trigger_class``. On an env with ``prime_predictors`` the predictor is primed at reset
    with the reset observation's ``"imu"`` window.

    Args:
        env: env with a ``Dict`` observation holding ``"imu"`` ``(window, n_imu, 6)``.
        predictor: pretrained name, checkpoint directory or ``(model, config)``.
        mode, k, inference_rate, confidence: as :class:`~softgrasp_gym.predictor.OnlinePredictor`.
        gate: a :class:`~softgrasp_gym.wrappers.PhaseGate`: decisions count towards the
            trigger only in the phases it allows, read from the ``primitive_probs`` and
            ``primitive_time`` of an inner :class:`~softgrasp_gym.wrappers.RecognisedPrimitive`.

    Raises:
        ValueError: no ``"imu"`` Box, an IMU count the predictor was not trained on, an
            unknown predictor, or a gate without the recognised primitive in the observation.
    """

    def __init__(self, env: gym.Env, predictor: Any = DEFAULT_PREDICTOR, *, mode: str = "windowed",
                 k: int = 5, inference_rate: float = 5.0, confidence: float = 0.0, gate: Any = None) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, predictor=predictor, mode=mode, k=k, inference_rate=inference_rate,
                                                 confidence=confidence, gate=gate)  # fmt: skip
        gym.Wrapper.__init__(self, env)
        imu = _imu_space(env)
        if gate is not None:
            from softgrasp_gym.wrappers.recognised_primitive import PhaseGate

            if not isinstance(gate, PhaseGate):
                raise ValueError(f"gate must be a PhaseGate or None, got {gate!r}")
            gate.check_space(env.observation_space)
        self.gate = gate
        self.predictor = PredictorFeatures(predictor, 1, mode=mode, k=k, inference_rate=inference_rate,
                                           confidence=confidence)
        self.predictor.check_env_space(imu)
        clash = sorted(set(FEATURE_KEYS) & set(env.observation_space.spaces))
        if clash:
            raise ValueError(f"the observation already has {clash}: wrap with one predictor observation only")
        self.observation_space = spaces.Dict({**env.observation_space.spaces, **self.predictor.spaces()})
        self.prime = primes_predictors(env)

    def _augment(self, obs: dict[str, Any]) -> dict[str, Any]:
        return {**obs, **{key: value[0] for key, value in self.predictor.features().items()}}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.predictor.reset(history=np.asarray(obs["imu"])[None] if self.prime else None)
        return self._augment(obs), {**info, "predictor": self.predictor.info(0)}

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        allowed = None if self.gate is None else self.gate.allowed(obs["primitive_probs"][None], obs["primitive_time"][None])
        self.predictor.push(obs["imu"][-1][None], allowed)
        return self._augment(obs), reward, terminated, truncated, {**info, "predictor": self.predictor.info(0)}


def shaping(risk_before: float, risk_after: float, terminated: bool, *, weight: float, potential: bool, gamma: float) -> float:
    """The ``"predictor"`` reward term for one transition (see the module docs)."""
    if not potential:
        return -weight * risk_after
    after = 0.0 if terminated else -weight * risk_after
    return gamma * after - (-weight * risk_before)


def _check_shaping(weight: float, gamma: float) -> None:
    if not (np.isfinite(weight) and weight >= 0):
        raise ValueError(f"weight must be a finite number >= 0, got {weight!r}")
    if not 0.0 <= gamma <= 1.0:
        raise ValueError(f"gamma must be in [0, 1], got {gamma!r}")


class FailurePredictorReward(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Shape the reward with the predicted failure risk (term ``"predictor"`` in ``info``).

    Args:
        env: env with a ``Dict`` observation holding ``"imu"``.
        predictor: ``None`` reuses an inner :class:`FailurePredictorObservation`'s decisions
            (and runs :data:`DEFAULT_PREDICTOR` if there is none); otherwise as for it.
        weight: scale of the risk (>= 0).
        potential: potential-based shaping (default) or a plain per-step risk penalty.
        gamma: the learner's discount, for the potential-based form.
        mode, k, inference_rate: as :class:`~softgrasp_gym.predictor.OnlinePredictor`.

    Its own predictor is primed as :class:`FailurePredictorObservation`'s.
    """

    def __init__(self, env: gym.Env, predictor: Any = None, *, weight: float = 1.0, potential: bool = True,
                 gamma: float = 0.99, mode: str = "windowed", k: int = 5, inference_rate: float = 5.0) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self, predictor=predictor, weight=weight, potential=potential, gamma=gamma,
            mode=mode, k=k, inference_rate=inference_rate,
        )
        gym.Wrapper.__init__(self, env)
        _check_shaping(weight, gamma)
        self.weight, self.potential, self.gamma = float(weight), bool(potential), float(gamma)
        self.predictor: PredictorFeatures | None = None
        if predictor is not None or _find(env, FailurePredictorObservation) is None:
            self.predictor = PredictorFeatures(
                DEFAULT_PREDICTOR if predictor is None else predictor, 1, mode=mode, k=k, inference_rate=inference_rate
            )
            self.predictor.check_env_space(_imu_space(env))
        self.prime = primes_predictors(env)
        self._risk = 0.0

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        if self.predictor is not None:
            self.predictor.reset(history=np.asarray(obs["imu"])[None] if self.prime else None)
        self._risk = 0.0
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if self.predictor is None:
            risk = info["predictor"]["risk"]
        else:
            self.predictor.push(obs["imu"][-1][None])
            risk = float(self.predictor.risk()[0])
        term = shaping(self._risk, risk, terminated, weight=self.weight, potential=self.potential, gamma=self.gamma)
        self._risk = risk
        terms = {**info.get("reward_terms", {}), "predictor": term}
        return obs, float(reward) + term, terminated, truncated, {**info, "reward_terms": terms}


def _vec_env_wrapper():
    from stable_baselines3.common.vec_env import VecEnvWrapper

    return VecEnvWrapper


class VecFailurePredictor(_vec_env_wrapper()):
    """Batched predictor features and/or shaping for an SB3 ``VecEnv`` (one forward per step).

    Args:
        venv: vector env of a ``Dict`` observation holding ``"imu"``.
        predictor: pretrained name, checkpoint directory or ``(model, config)``.
        observation: add the :class:`FailurePredictorObservation` features.
        reward: add the :class:`FailurePredictorReward` term (``weight``, ``potential``,
            ``gamma`` as there); the shaped term is in ``infos[i]["reward_terms"]["predictor"]``.
        mode, k, inference_rate: as :class:`~softgrasp_gym.predictor.OnlinePredictor`.

    Sub-envs with ``prime_predictors`` (``venv.get_attr``) are primed with their reset
    observation's ``"imu"`` window, at :meth:`reset` and at SB3's auto-resets.
    """

    def __init__(self, venv, predictor: Any = DEFAULT_PREDICTOR, *, observation: bool = True, reward: bool = False,
                 weight: float = 1.0, potential: bool = True, gamma: float = 0.99, mode: str = "windowed",
                 k: int = 5, inference_rate: float = 5.0) -> None:
        if not (observation or reward):
            raise ValueError("VecFailurePredictor needs observation=True, reward=True or both")
        _check_shaping(weight, gamma)
        space = venv.observation_space
        if not isinstance(space, spaces.Dict) or "imu" not in space.spaces:
            raise ValueError(f"expected a Dict observation space with an 'imu' entry, got {space}")
        self.predictor = PredictorFeatures(predictor, venv.num_envs, mode=mode, k=k, inference_rate=inference_rate)
        self.predictor.check_env_space(space["imu"])
        if observation:
            space = spaces.Dict({**space.spaces, **self.predictor.spaces()})
        super().__init__(venv, observation_space=space)
        self.observation, self.reward = observation, reward
        self.weight, self.potential, self.gamma = float(weight), bool(potential), float(gamma)
        self.prime = sb3_primes(venv)
        self._risk = np.zeros(venv.num_envs)

    def _augment(self, obs: dict[str, np.ndarray], features: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        return {**obs, **features} if self.observation else obs

    def reset(self):
        obs = self.venv.reset()
        self.predictor.restart(np.arange(self.num_envs), obs["imu"], self.prime)
        self._risk[:] = 0.0
        return self._augment(obs, self.predictor.features())

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        newest = np.stack([
            (info["terminal_observation"] if done else {"imu": obs["imu"][i]})["imu"][-1]
            for i, (done, info) in enumerate(zip(dones, infos))
        ])
        self.predictor.push(newest)
        features, risk = self.predictor.features(), self.predictor.risk()
        rewards = np.asarray(rewards, dtype=np.float64).copy()
        for i, (done, info) in enumerate(zip(dones, infos)):
            if self.observation and done:
                info["terminal_observation"] = {**info["terminal_observation"], **{k: v[i] for k, v in features.items()}}
            if self.observation:
                info["predictor"] = self.predictor.info(i)
            if self.reward:
                terminated = bool(done) and not info.get("TimeLimit.truncated", False)
                term = shaping(self._risk[i], float(risk[i]), terminated,
                               weight=self.weight, potential=self.potential, gamma=self.gamma)
                rewards[i] = float(rewards[i]) + term
                info["reward_terms"] = {**info.get("reward_terms", {}), "predictor": term}
        self._risk = risk.copy()
        done_idx = np.flatnonzero(dones)
        if done_idx.size:  # obs[i] is already the next episode's first observation
            self.predictor.restart(done_idx, obs["imu"], self.prime)
            self._risk[done_idx] = 0.0
        return self._augment(obs, self.predictor.features()), rewards.astype(np.float32), dones, infos


class VectorFailurePredictor(gym.vector.VectorWrapper):
    """Batched predictor features and/or shaping for a Gymnasium ``VectorEnv`` (one forward per step).

    The per-env wrappers' numbers over ``gym.make_vec`` / ``SyncVectorEnv`` / ``AsyncVectorEnv``
    (up to float rounding of batched matrix products), in any of Gymnasium's autoreset modes:
    ``NEXT_STEP`` (a sub-env's reset step restarts its predictor and adds no shaping term),
    ``SAME_STEP`` (``infos["final_obs"]`` gets the features of the last step) and ``DISABLED``
    (``reset(options={"reset_mask": m})`` restarts the masked predictors). Sub-envs with
    ``prime_predictors`` are primed at each restart with the new episode's first ``"imu"``
    window.

    ``infos["predictor"]`` holds the batched ``probs``, ``risk``, ``triggered`` and
    ``trigger_class``; the shaped term is ``infos["reward_terms"]["predictor"]``.

    Args:
        env: vector env of a ``Dict`` observation holding ``"imu"``.
        predictor, observation, reward, weight, potential, gamma, mode, k, inference_rate:
            as :class:`VecFailurePredictor`.
    """

    def __init__(self, env: gym.vector.VectorEnv, predictor: Any = DEFAULT_PREDICTOR, *, observation: bool = True,
                 reward: bool = False, weight: float = 1.0, potential: bool = True, gamma: float = 0.99,
                 mode: str = "windowed", k: int = 5, inference_rate: float = 5.0) -> None:
        from gymnasium.vector import AutoresetMode
        from gymnasium.vector.utils import batch_space

        super().__init__(env)
        if not (observation or reward):
            raise ValueError("VectorFailurePredictor needs observation=True, reward=True or both")
        _check_shaping(weight, gamma)
        space = env.single_observation_space
        if not isinstance(space, spaces.Dict) or "imu" not in space.spaces:
            raise ValueError(f"expected a Dict observation space with an 'imu' entry, got {space}")
        self.autoreset_mode = AutoresetMode(env.metadata.get("autoreset_mode", AutoresetMode.NEXT_STEP))
        self.predictor = PredictorFeatures(predictor, env.num_envs, mode=mode, k=k, inference_rate=inference_rate)
        self.predictor.check_env_space(space["imu"])
        if observation:
            clash = sorted(set(FEATURE_KEYS) & set(space.spaces))
            if clash:
                raise ValueError(f"the observation already has {clash}: wrap with one predictor observation only")
            self.single_observation_space = spaces.Dict({**space.spaces, **self.predictor.spaces()})
            self.observation_space = batch_space(self.single_observation_space, env.num_envs)
        self.observation, self.reward = observation, reward
        self.weight, self.potential, self.gamma = float(weight), bool(potential), float(gamma)
        self.prime = _vector_primes(env)
        self._risk = np.zeros(env.num_envs)
        self._restart = np.zeros(env.num_envs, dtype=bool)  # NEXT_STEP: reset by the coming step

    def _augment(self, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        return {**obs, **self.predictor.features()} if self.observation else obs

    def _info(self, infos: dict[str, Any]) -> dict[str, Any]:
        if not self.observation:
            return infos
        p, every = self.predictor, np.ones(self.num_envs, dtype=bool)
        classes = np.array([p.classes[c] if c >= 0 else None for c in p.trigger_class], dtype=object)
        batch = {"probs": p.probs.copy(), "risk": p.risk(), "triggered": p.triggered.copy(), "trigger_class": classes}
        return {**infos, "predictor": {**batch, **{f"_{key}": every for key in batch}}, "_predictor": every}

    def reset(self, *, seed: Any = None, options: dict[str, Any] | None = None):
        mask = (options or {}).get("reset_mask")  # read first: the vector env pops it
        obs, infos = self.env.reset(seed=seed, options=options)
        idx = np.arange(self.num_envs) if mask is None else np.flatnonzero(mask)
        self.predictor.restart(idx, obs["imu"], self.prime)
        self._risk[idx] = 0.0
        self._restart[idx] = False
        return self._augment(obs), self._info(infos)

    def step(self, actions):
        from gymnasium.vector import AutoresetMode

        obs, rewards, terminations, truncations, infos = self.env.step(actions)
        done = np.logical_or(terminations, truncations)
        same_step = self.autoreset_mode == AutoresetMode.SAME_STEP
        newest = np.array(obs["imu"][:, -1], dtype=np.float32)
        if same_step:
            for i in np.flatnonzero(done):
                newest[i] = infos["final_obs"][i]["imu"][-1]
        self.predictor.push(newest)
        restarted = np.flatnonzero(self._restart)
        # a NEXT_STEP reset step: the per-env wrappers push nothing, obs is the first observation
        self.predictor.restart(restarted, obs["imu"], self.prime)
        risk = self.predictor.risk()
        live = ~self._restart
        rewards = np.asarray(rewards, dtype=np.float64).copy()
        if self.reward:
            terms = np.zeros(self.num_envs)
            for i in np.flatnonzero(live):
                terms[i] = shaping(self._risk[i], float(risk[i]), bool(terminations[i]),
                                   weight=self.weight, potential=self.potential, gamma=self.gamma)
            rewards += terms
            reward_terms = dict(infos.get("reward_terms", {}))
            reward_terms["predictor"], reward_terms["_predictor"] = terms, live.copy()
            infos = {**infos, "reward_terms": reward_terms, "_reward_terms": infos.get("_reward_terms", live) | live}
        self._risk = risk.copy()
        self._risk[restarted] = 0.0
        if same_step and self.observation and done.any():
            features = self.predictor.features()
            final = np.array(infos["final_obs"], dtype=object)
            for i in np.flatnonzero(done):
                final[i] = {**final[i], **{key: value[i] for key, value in features.items()}}
            infos = {**infos, "final_obs": final}
        if same_step:
            self.predictor.restart(np.flatnonzero(done), obs["imu"], self.prime)
            self._risk[done] = 0.0
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            self._restart = done.copy()
        return self._augment(obs), rewards, terminations, truncations, self._info(infos)
