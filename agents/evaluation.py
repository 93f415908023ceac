"""Evaluate a policy on a task (``softgrasp evaluate``), one seeded episode at a time.

Episode ``i`` is reset with the ``i``-th seed spawned from the root seed
(``numpy.random.SeedSequence(root).spawn``), so every policy meets the same episodes. A
policy is a baseline name (``random``, ``no_reaction``, ``max_grip``, ``fragile_flag``,
``predictor_trigger``, ``predictor_trigger:<c>``, ``constant_grip:<g>``, or a privileged
reference of SlipHold-v2: ``privileged_disturbance``, ``privileged_disturbance_late``,
``privileged_slip_onset``, which run the env with ``privileged=True``),
a safe policy directory (:mod:`~softgrasp_gym.agents.safe_policy`, loaded without unpickling),
or, with ``trust_pickle``, the ``model.zip`` of a ``softgrasp train`` run; ``policy.json`` or
``run.json`` says which algorithm and observation wrappers to rebuild.
"""

from __future__ import annotations

import dataclasses
import pathlib
import time
from typing import Any

import gymnasium as gym
import numpy as np

from softgrasp_gym.agents import baselines
from softgrasp_gym.agents.training import ObservationSetup, algorithms, check_env_id

#: Privileged references: name -> the lag (s) after the disturbance start, or None for the
#: reaction at the labelled slip onset.
PRIVILEGED_BASELINES = {"privileged_disturbance": 0.0, "privileged_disturbance_late": 0.5, "privileged_slip_onset": None}
BASELINES = ("random", "no_reaction", "max_grip", "fragile_flag", "predictor_trigger", *PRIVILEGED_BASELINES)
#: ``constant_grip:<g>``: the grip action held at ``g`` in [-1, 1] all episode (0 is
#: ``no_reaction``'s nominal grip, 1 ``max_grip``'s full squeeze)
CONSTANT_GRIP = "constant_grip:"
#: ``predictor_trigger:<c>``: ``predictor_trigger`` counting only the slip decisions whose
#: probability is at least ``c`` in [0, 1) towards its k in a row (a confidence threshold, such
#: as the one the model card calibrates; 0 is ``predictor_trigger``'s rule)
CONFIDENT_TRIGGER = "predictor_trigger:"
POLICY_FORMS = (f"{CONSTANT_GRIP}G (G in [-1, 1])", f"{CONFIDENT_TRIGGER}C (C in [0, 1))")


def _parameter(spec: str, prefix: str, low: float, high: float, high_included: bool, meaning: str,
               hint: str = "") -> float | None:
    """The number after ``prefix`` in ``spec``, None if ``spec`` has another form; a ``ValueError``
    naming a number outside [low, high] (or [low, high))."""
    if not spec.startswith(prefix):
        return None
    text = spec[len(prefix):]
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (low <= value <= high if high_included else low <= value < high):
        interval = f"[{low:g}, {high:g}{']' if high_included else ')'}"
        raise ValueError(f"policy {spec!r}: {meaning} must be a number in {interval}{hint}, got {text!r}")
    return value


def constant_grip_level(spec: str) -> float | None:
    """The grip of a ``constant_grip:<g>`` policy, None for any other policy; a ``ValueError``
    naming a level that is not a number in [-1, 1]."""
    return _parameter(spec, CONSTANT_GRIP, -1.0, 1.0, True, "the constant grip", " (0 the nominal grip, 1 the full squeeze)")


def trigger_confidence(spec: str) -> float | None:
    """The confidence threshold of ``predictor_trigger`` (0) or ``predictor_trigger:<c>``, None for
    any other policy; a ``ValueError`` naming a threshold that is not a number in [0, 1)."""
    if spec == "predictor_trigger":
        return 0.0
    return _parameter(spec, CONFIDENT_TRIGGER, 0.0, 1.0, False, "the trigger's confidence threshold")


def episode_seeds(root: int, n: int) -> list[int]:
    """``n`` episode seeds spawned from one root seed."""
    return [int(child.generate_state(1)[0]) for child in np.random.SeedSequence(root).spawn(n)]


@dataclasses.dataclass
class LoadedPolicy:
    """A policy, the observation wrappers it expects, and its name (baseline, or run
    directory, with the predictor it uses)."""

    policy: Any
    setup: ObservationSetup
    name: str
    privileged: bool = False

    def env_options(self, options: dict[str, Any]) -> dict[str, Any]:
        """The ``gym.make`` options this policy runs with: ``options``, privileged if it is."""
        return {**options, "privileged": True} if self.privileged else dict(options)


def _setup(observation: Any, where: str) -> ObservationSetup:
    """The observation wrappers a run recorded (``run.json`` or ``policy.json``)."""
    valid = (
        isinstance(observation, dict)
        and set(observation) <= {"imu_window", "predictor", "phase_gate"}
        and (observation.get("imu_window") is None or type(observation["imu_window"]) is int)
        and all(observation.get(key) is None or isinstance(observation[key], str) for key in ("predictor", "phase_gate"))
    )
    if not valid:
        raise ValueError(f"{where}: 'observation' must be {{'imu_window': int or null, 'predictor': str or null, "
                         f"'phase_gate': str or null}}, got {observation!r}")
    return ObservationSetup(**observation)


def _baseline(spec: str, env: gym.Env, seed: int, predictor: str | None) -> LoadedPolicy:
    space = env.action_space
    if spec == "random":
        return LoadedPolicy(baselines.RandomPolicy(space, seed), ObservationSetup(), spec)
    if spec == "no_reaction":
        return LoadedPolicy(baselines.NoReaction(space), ObservationSetup(), spec)
    if spec == "max_grip":
        return LoadedPolicy(baselines.MaxGrip(space), ObservationSetup(), spec)
    if spec == "fragile_flag":
        return LoadedPolicy(baselines.FragileFlagRule(space), ObservationSetup(), spec)
    level = constant_grip_level(spec)
    if level is not None:
        return LoadedPolicy(baselines.ConstantGrip(space, level), ObservationSetup(), spec)
    if spec in PRIVILEGED_BASELINES:
        lag = PRIVILEGED_BASELINES[spec]
        policy = baselines.SlipOnsetReaction(space) if lag is None else baselines.DisturbanceReaction(space, lag)
        return LoadedPolicy(policy, ObservationSetup(), spec, privileged=True)
    from softgrasp_gym.wrappers.predictor import DEFAULT_PREDICTOR, primes_predictors

    name = f"{spec} ({predictor or DEFAULT_PREDICTOR})"
    trigger = baselines.PredictorTrigger(space, 1, predictor, confidence=trigger_confidence(spec),
                                         prime=primes_predictors(env))  # SlipHold-v2: pre-roll
    return LoadedPolicy(trigger, ObservationSetup(), name)


def _trained(spec: str, trust_pickle: bool) -> tuple[Any, str, ObservationSetup, str]:
    """Policy, env id trained on, observation wrappers and run name of a safe directory or a zip."""
    from softgrasp_gym.agents import safe_policy

    path = pathlib.Path(spec)
    if safe_policy.is_safe_policy(path):
        policy, config = safe_policy.load_safe_policy(path)
        return policy, config["env_id"], _setup(config["observation"], str(path / safe_policy.CONFIG)), config["name"]
    if path.suffix != ".zip":
        raise ValueError(f"unknown policy {spec!r}; expected one of {BASELINES}, {', '.join(POLICY_FORMS)}, "
                         "a safe policy directory (softgrasp export-policy) or a model .zip (with --trust-pickle)")
    run = safe_policy.read_run(path)
    if not trust_pickle:
        raise ValueError(f"refusing to load {spec}: an SB3 .zip runs pickled code when loaded; export it once "
                         "with `softgrasp export-policy` and evaluate the directory, or pass --trust-pickle "
                         "if you trust this file")
    setup = _setup(run["observation"], str(path.parent / "run.json"))
    safe_policy.unpickle_warning(path)
    return algorithms()[run["algo"]].load(path, device="cpu"), run["env_id"], setup, path.parent.name


def load_policy(spec: str, env_id: str, env_options: dict[str, Any], seed: int = 0, predictor: str | None = None,
                *, trust_pickle: bool = False) -> LoadedPolicy:
    """A baseline by name, a safe policy directory (``softgrasp export-policy``), or, with
    ``trust_pickle``, an SB3 ``model.zip`` of a ``softgrasp train`` run (unpickled, with a warning).

    Raises:
        ValueError: an unknown name, a missing file or ``run.json``, a zip without
            ``trust_pickle`` (refused before it is opened), a safe policy that fails its
            checks, a run on another env, or a policy whose action or observation space
            does not match the env.
    """
    if spec in BASELINES or constant_grip_level(spec) is not None or trigger_confidence(spec) is not None:
        privileged = spec in PRIVILEGED_BASELINES
        probe = gym.make(env_id, **{**env_options, "privileged": True} if privileged else env_options)
        try:
            missing = [k for k in baselines.PRIVILEGED_KEYS if privileged and k not in probe.observation_space.spaces]
            if missing:
                raise ValueError(f"{spec} reacts to the privileged observation {missing}, which {env_id} does not "
                                 "have (SlipHold-v2 to -v4 do)")
            return _baseline(spec, probe, seed, predictor)
        finally:
            probe.close()
    policy, trained_on, setup, name = _trained(spec, trust_pickle)
    if trained_on != env_id:
        raise ValueError(f"{spec} was trained on {trained_on!r}, not on {env_id!r}")
    env = setup.wrap(gym.make(env_id, **env_options))
    try:
        if policy.action_space != env.action_space:
            raise ValueError(f"{spec} acts in {policy.action_space}, but {env_id} expects {env.action_space}")
        if policy.observation_space != env.observation_space:
            raise ValueError(f"{spec} observes {policy.observation_space}, but the env gives {env.observation_space}")
    finally:
        env.close()
    return LoadedPolicy(policy, setup, name + (f" (+ predictor {setup.predictor})" if setup.predictor else ""))


def run_episodes(
    loaded: LoadedPolicy,
    env_id: str,
    env_options: dict[str, Any],
    seeds: list[int],
) -> list[dict[str, Any]]:
    """Play one episode per seed (deterministic actions); one record per episode, its
    length in steps and in simulated seconds (``env.unwrapped.dt`` per step)."""
    env = loaded.setup.wrap(gym.make(env_id, **loaded.env_options(env_options)))
    dt = float(env.unwrapped.dt)
    records = []
    try:
        for seed in seeds:
            obs, info = env.reset(seed=seed)
            state, start, total, steps, done = None, True, 0.0, 0, False
            while not done:  # a recurrent policy's state is carried, and reset by ``start``
                batch = {key: value[None] for key, value in obs.items()}
                action, state = loaded.policy.predict(batch, state, np.array([start]), deterministic=True)
                obs, reward, terminated, truncated, info = env.step(action[0])
                start, total, steps = False, total + float(reward), steps + 1
                done = terminated or truncated
            records.append({
                "seed": seed,
                "success": bool(info.get("is_success", False)),
                "dropped": bool(info.get("dropped", False)),
                "crushed": bool(info.get("crushed", False)),
                "mean_effort": float(info.get("mean_effort", np.nan)),
                "return": total,
                "length": steps,
                "seconds": steps * dt,
                "physics_error": "physics_error" in info,
                "object": info["object"],
                "scenario": info["scenario"],
                "fragile": bool(info.get("fragile", False)),
            })
    finally:
        env.close()
    return records


def summarize(records: list[dict[str, Any]]) -> dict[str, float]:
    """Success, drop and crush rates, mean effort, return, length (steps) and duration (s)."""
    def mean(key: str) -> float:
        return float(np.mean([r[key] for r in records]))

    return {
        "success_rate": mean("success"),
        "drop_rate": mean("dropped"),
        "crush_rate": mean("crushed"),
        "mean_effort": mean("mean_effort"),
        "mean_return": mean("return"),
        "mean_length": mean("length"),
        "mean_seconds": mean("seconds"),
    }


def evaluate(policy: str, env_id: str, episodes: int, seed: int, env_options: dict[str, Any] | None = None,
             predictor: str | None = None, *, trust_pickle: bool = False) -> dict[str, Any]:
    """Evaluate ``policy`` (see :func:`load_policy`) on ``episodes`` seeded episodes;
    metrics, episodes/s and records."""
    import torch

    torch.set_num_threads(1)
    check_env_id(env_id)
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    env_options = dict(env_options or {})
    loaded = load_policy(policy, env_id, env_options, seed, predictor, trust_pickle=trust_pickle)
    start = time.perf_counter()
    records = run_episodes(loaded, env_id, env_options, episode_seeds(seed, episodes))
    seconds = time.perf_counter() - start
    return {
        "policy": policy,
        "env_id": env_id,
        "seed": seed,
        "episodes": episodes,
        "privileged": loaded.privileged,
        "metrics": summarize(records),
        "episodes_per_second": episodes / seconds,
        "records": records,
    }
