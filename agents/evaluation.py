"""Evaluate a policy on a task (``softgrasp evaluate``), one seeded episode at a time.

Episode ``i`` is reset with the ``i``-th seed spawned from the root seed
(``numpy.random.SeedSequence(root).spawn``), so every policy meets the same episodes. A
policy is a baseline name (``random``, ``no_reaction``, ``max_grip``, ``predictor_trigger``)
or the ``model.zip`` of a ``softgrasp train`` run, whose ``run.json`` says which algorithm
and observation wrappers to rebuild.

Loading an SB3 ``.zip`` unpickles code: evaluate only files you trust.
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
import time
from typing import Any

import gymnasium as gym
import numpy as np

from softgrasp_gym.agents import baselines
from softgrasp_gym.agents.training import ObservationSetup, algorithms, check_env_id

BASELINES = ("random", "no_reaction", "max_grip", "predictor_trigger")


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


def load_policy(spec: str, env_id: str, env_options: dict[str, Any], seed: int = 0, predictor: str | None = None) -> LoadedPolicy:
    """A baseline by name, or an SB3 model from a run's ``model.zip`` (trusted files only).

    Raises:
        ValueError: an unknown name, a missing file or ``run.json``, a run on another
            env, or a policy whose action or observation space does not match the env.
    """
    probe = gym.make(env_id, **env_options)
    try:
        space = probe.action_space
        if spec == "random":
            return LoadedPolicy(baselines.RandomPolicy(space, seed), ObservationSetup(), spec)
        if spec == "no_reaction":
            return LoadedPolicy(baselines.NoReaction(space), ObservationSetup(), spec)
        if spec == "max_grip":
            return LoadedPolicy(baselines.MaxGrip(space), ObservationSetup(), spec)
        if spec == "predictor_trigger":
            from softgrasp_gym.wrappers.predictor import DEFAULT_PREDICTOR

            name = f"{spec} ({predictor or DEFAULT_PREDICTOR})"
            return LoadedPolicy(baselines.PredictorTrigger(space, 1, predictor), ObservationSetup(), name)
        path = pathlib.Path(spec)
        if path.suffix != ".zip":
            raise ValueError(f"unknown policy {spec!r}; expected one of {BASELINES} or a model .zip")
        if not path.is_file():
            raise ValueError(f"policy file {spec!r} does not exist")
        run_file = path.parent / "run.json"
        if not run_file.is_file():
            raise ValueError(f"{spec}: no run.json beside it (a model written by softgrasp train is expected)")
        run = json.loads(run_file.read_text())
        if run["env_id"] != env_id:
            raise ValueError(f"{spec} was trained on {run['env_id']!r}, not on {env_id!r}")
        setup = ObservationSetup(**run["observation"])
        model = algorithms()[run["algo"]].load(path, device="cpu")
        env = setup.wrap(probe)
        if model.action_space != env.action_space:
            raise ValueError(f"{spec} acts in {model.action_space}, but {env_id} expects {env.action_space}")
        if model.observation_space != env.observation_space:
            raise ValueError(f"{spec} observes {model.observation_space}, but the env gives {env.observation_space}")
        name = path.parent.name + (f" (+ predictor {setup.predictor})" if setup.predictor else "")
        return LoadedPolicy(model, setup, name)
    finally:
        probe.close()


def run_episodes(
    loaded: LoadedPolicy,
    env_id: str,
    env_options: dict[str, Any],
    seeds: list[int],
) -> list[dict[str, Any]]:
    """Play one episode per seed (deterministic actions); one record per episode."""
    env = loaded.setup.wrap(gym.make(env_id, **env_options))
    records = []
    try:
        for seed in seeds:
            obs, info = env.reset(seed=seed)
            start, total, steps, done = True, 0.0, 0, False
            while not done:
                batch = {key: value[None] for key, value in obs.items()}
                action, _ = loaded.policy.predict(batch, None, np.array([start]), deterministic=True)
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
                "physics_error": "physics_error" in info,
                "object": info["object"],
                "scenario": info["scenario"],
                "fragile": bool(info.get("fragile", False)),
            })
    finally:
        env.close()
    return records


def summarize(records: list[dict[str, Any]]) -> dict[str, float]:
    """Success, drop and crush rates, mean effort, return and length."""
    def mean(key: str) -> float:
        return float(np.mean([r[key] for r in records]))

    return {
        "success_rate": mean("success"),
        "drop_rate": mean("dropped"),
        "crush_rate": mean("crushed"),
        "mean_effort": mean("mean_effort"),
        "mean_return": mean("return"),
        "mean_length": mean("length"),
    }


def evaluate(policy: str, env_id: str, episodes: int, seed: int, env_options: dict[str, Any] | None = None,
             predictor: str | None = None) -> dict[str, Any]:
    """Evaluate ``policy`` on ``episodes`` seeded episodes; metrics, episodes/s and records."""
    import torch

    torch.set_num_threads(1)
    check_env_id(env_id)
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    env_options = dict(env_options or {})
    loaded = load_policy(policy, env_id, env_options, seed, predictor)
    start = time.perf_counter()
    records = run_episodes(loaded, env_id, env_options, episode_seeds(seed, episodes))
    seconds = time.perf_counter() - start
    return {
        "policy": policy,
        "env_id": env_id,
        "seed": seed,
        "episodes": episodes,
        "metrics": summarize(records),
        "episodes_per_second": episodes / seconds,
        "records": records,
    }
