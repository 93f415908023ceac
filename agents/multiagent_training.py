"""Train both agents of ``dual_arm_recovery_v0`` with Stable-Baselines3: independent PPO learners.

SuperSuit's vector conversion (``pettingzoo_env_to_vec_env_v1``) trains one policy shared by
agents of one observation and action space; the holder and the helper share neither (their
``Dict`` observations differ, their actions are ``Box(3)`` and ``Box(7)``), so each agent has
its own PPO learner. They learn in alternating rounds, each against its partner's current
policy, frozen (independent learners, iterated best response): in a round one learner collects
its experience on :class:`AgentEnv`, a Gymnasium view of the PettingZoo env in which the other
agent acts with its policy (deterministically), and updates. The helper learns first, against
the protocol's holder (that round is training on ``softgrasp/DualArmRecovery-v0``); both get
the team's reward. Each agent's observation wrappers (:class:`~softgrasp_gym.agents.training.
ObservationSetup`: the last ``imu_window`` IMU samples, the predictor's features) come from
its hyper-parameters and ``predictor``, and are rebuilt for the partner by :class:`AgentFeatures`.

Outputs in ``out``: ``<agent>/model.zip`` and its ``run.json`` (``softgrasp export-policy``
reads both), ``<agent>-safe/`` (the safe policy, exported at the end), ``team.json`` (the
rounds with their budgets, seconds, mean returns and success rates; the agents' safe policies:
the leaderboard's two-agent entry, :mod:`softgrasp_gym.agents.recovery_evaluation`).

    python scripts/train_dual_arm.py team --out runs/dar-team --rounds 3 --timesteps 40000 --predictor softhand-averta17-gru1
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
import sys
import time
import warnings
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from softgrasp_gym.agents.hyperparams import HYPERPARAMS_DIR, load_hyperparams
from softgrasp_gym.agents.training import ObservationSetup, silent_logger, versions
from softgrasp_gym.io import atomic_path, atomic_write_text
from softgrasp_gym.tasks.dual_arm_recovery import AGENTS, HELPER, HELPER_HOME, HOLDER, HOLDER_PROTOCOL

#: the hyper-parameters of both learners (keys: the agents' ids below)
HYPERPARAMS = HYPERPARAMS_DIR / "dual_arm_recovery.yml"
AGENT_IDS = {HOLDER: "dual_arm_recovery_v0:holder", HELPER: "softgrasp/DualArmRecovery-v0"}
PROTOCOL = {HOLDER: HOLDER_PROTOCOL, HELPER: HELPER_HOME}


class AgentFeatures:
    """One agent's observation wrappers applied to its raw PettingZoo observations: the last
    ``imu_window`` IMU samples (as :class:`~softgrasp_gym.wrappers.IMUWindow` slices them) and
    the predictor's features (as :class:`~softgrasp_gym.wrappers.FailurePredictorObservation`
    adds them: the newest sample pushed at every step, the predictor restarted at reset)."""

    def __init__(self, setup: ObservationSetup, window: int) -> None:
        from softgrasp_gym.wrappers.predictor import PredictorFeatures

        if setup.imu_window is not None and setup.imu_window > window:
            raise ValueError(f"imu_window={setup.imu_window} exceeds the env's window of {window} samples")
        self.setup = setup
        self.predictor = None if setup.predictor is None else PredictorFeatures(setup.predictor, 1)

    def reset(self, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        if self.predictor is not None:
            self.predictor.reset()
        return self._wrap(obs)

    def step(self, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        if self.predictor is not None:
            self.predictor.push(obs["imu"][-1][None])
        return self._wrap(obs)

    def _wrap(self, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        out = dict(obs)
        if self.setup.imu_window is not None:
            out["imu"] = obs["imu"][-self.setup.imu_window :]
        if self.predictor is not None:
            out.update({key: value[0] for key, value in self.predictor.features().items()})
        return out


@dataclasses.dataclass
class Partner:
    """The agent a learner plays with: an SB3 policy (``predict``) and its observation wrappers;
    ``policy=None`` plays the protocol (the holder's nominal grip, the helper at home)."""

    agent: str
    policy: Any = None
    setup: ObservationSetup = ObservationSetup()


class AgentEnv(gym.Env):
    """The PettingZoo env ``dual_arm_recovery_v0`` seen by one agent, the other one played by
    ``partner``: spaces, observations, the team's reward, flags and infos are that agent's."""

    metadata = {"render_modes": []}

    def __init__(self, agent: str, partner: Partner, env_options: dict[str, Any] | None = None) -> None:
        from softgrasp_gym.multiagent import dual_arm_recovery_v0

        if agent not in AGENTS or partner.agent not in AGENTS or partner.agent == agent:
            raise ValueError(f"agent {agent!r} and partner {partner.agent!r} must be the two of {AGENTS}")
        self.agent, self.partner = agent, partner
        self.env = dual_arm_recovery_v0.parallel_env(**(env_options or {}))
        self.observation_space = self.env.observation_space(agent)
        self.action_space = self.env.action_space(agent)
        window = self.env.observation_space(partner.agent)["imu"].shape[0]
        self.features = AgentFeatures(partner.setup, window)
        self._partner_obs: dict[str, np.ndarray] | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        obs, infos = self.env.reset(seed=seed)
        self._partner_obs = self.features.reset(obs[self.partner.agent])
        return obs[self.agent], infos[self.agent]

    def _partner_action(self) -> np.ndarray:
        if self.partner.policy is None:
            return PROTOCOL[self.partner.agent]
        batch = {key: np.asarray(value)[None] for key, value in self._partner_obs.items()}
        return self.partner.policy.predict(batch, deterministic=True)[0][0]

    def step(self, action):
        actions = {self.agent: action, self.partner.agent: self._partner_action()}
        obs, rewards, terminations, truncations, infos = self.env.step(actions)
        self._partner_obs = self.features.step(obs[self.partner.agent])
        a = self.agent
        return obs[a], rewards[a], terminations[a], truncations[a], infos[a]

    def close(self) -> None:
        self.env.close()


def _vec_env(agent: str, partner: Partner, setup: ObservationSetup, n_envs: int, seed: int, env_options: dict[str, Any]):
    """A seeded ``DummyVecEnv`` of ``n_envs`` monitored agent views with the learner's wrappers."""
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    def make():
        return Monitor(setup.wrap(AgentEnv(agent, partner, env_options), predictor=False), info_keywords=("is_success",))

    venv = DummyVecEnv([make for _ in range(n_envs)])
    venv.seed(seed)
    if setup.predictor is not None:
        from softgrasp_gym.wrappers import VecFailurePredictor

        venv = VecFailurePredictor(venv, setup.predictor)
    return venv


def train_team(out: str | pathlib.Path, *, seed: int, rounds: int, timesteps: int, predictor: str | None = None,
               env_options: dict[str, Any] | None = None, hyperparams_path: str | pathlib.Path | None = None,
               progress_bar: bool = True, log: Callable[[str], None] = print) -> pathlib.Path:
    """Train the two learners for ``rounds`` alternating rounds of ``timesteps`` steps each (the
    helper first); write ``out`` (see the module doc) and return its ``team.json``.

    Raises:
        ValueError: a bad count, an unknown hyper-parameter, or an ``out`` that holds a team.
    """
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.utils import set_random_seed

    from softgrasp_gym.agents import safe_policy

    for name, value, least in (("rounds", rounds, 2), ("timesteps", timesteps, 1)):
        if isinstance(value, bool) or not isinstance(value, int) or value < least:
            raise ValueError(f"{name} must be an integer >= {least}, got {value!r} (a team needs both agents trained)")
    out = pathlib.Path(out)
    if (out / "team.json").exists():
        raise ValueError(f"{out} already holds a trained team (team.json); choose another --out")
    path = HYPERPARAMS if hyperparams_path is None else pathlib.Path(hyperparams_path)
    params = {agent: load_hyperparams("ppo", AGENT_IDS[agent], path) for agent in AGENTS}
    setups = {agent: ObservationSetup(imu_window=params[agent].imu_window, predictor=predictor) for agent in AGENTS}
    env_options = dict(env_options or {})
    torch.set_num_threads(1)
    set_random_seed(seed)
    round_seeds = [int(s.generate_state(1)[0]) for s in np.random.SeedSequence(seed).spawn(rounds)]
    models: dict[str, Any] = {}
    history = []
    order = [HELPER, HOLDER]
    for r in range(rounds):
        agent = order[r % 2]
        other = order[(r + 1) % 2]
        partner = Partner(other, models[other].policy if other in models else None, setups[other])
        hp = params[agent]
        venv = _vec_env(agent, partner, setups[agent], hp.n_envs, round_seeds[r], env_options)
        if agent in models:
            models[agent].set_env(venv)
        else:
            models[agent] = PPO(hp.policy, venv, seed=seed, verbose=0, device="cpu", **hp.algorithm_kwargs())
            models[agent].set_logger(silent_logger())
        log(f"round {r + 1}/{rounds}: {agent} learns for {timesteps} steps against the "
            f"{'protocol' if partner.policy is None else 'current'} {other}")
        start = time.perf_counter()
        models[agent].learn(total_timesteps=timesteps, reset_num_timesteps=False, progress_bar=progress_bar)
        seconds = time.perf_counter() - start
        episodes = list(models[agent].ep_info_buffer)
        history.append({
            "round": r + 1, "agent": agent, "timesteps": timesteps, "seconds": seconds, "seed": round_seeds[r],
            "episodes": len(episodes),
            "mean_return": float(np.mean([e["r"] for e in episodes])) if episodes else None,
            "success_rate": float(np.mean([e["is_success"] for e in episodes])) if episodes else None,
        })
        log(f"  {seconds:.0f} s ({timesteps / seconds:.0f} steps/s); last {len(episodes)} episodes: mean return "
            f"{history[-1]['mean_return']}, success {history[-1]['success_rate']}")
        venv.close()
    team = {"name": out.name, "seed": seed, "rounds": history, "predictor": predictor, "env_options": env_options,
            "hyperparams": {agent: dataclasses.asdict(params[agent]) for agent in AGENTS}, "agents": {},
            "command": sys.argv, "versions": versions()}
    for agent, model in models.items():
        run_dir = out / agent
        run_dir.mkdir(parents=True, exist_ok=True)
        with atomic_path(run_dir / "model.zip") as tmp:
            model.save(tmp)
        run = {"algo": "ppo", "env_id": AGENT_IDS[agent], "env_options": env_options, "seed": seed,
               "timesteps": int(model.num_timesteps), "hyperparams": dataclasses.asdict(params[agent]),
               "observation": dataclasses.asdict(setups[agent]), "arguments": {"rounds": rounds, "timesteps": timesteps},
               "command": sys.argv, "versions": versions(), "status": "done"}
        atomic_write_text(run_dir / "run.json", json.dumps(run, indent=2, sort_keys=True) + "\n")
        with warnings.catch_warnings():  # the zip was written just now, by this process
            warnings.filterwarnings("ignore", message="loading .* unpickles code", category=UserWarning)
            safe_policy.export_policy(run_dir / "model.zip", out / f"{agent}-safe", trust_pickle=True)
        team["agents"][agent] = f"{agent}-safe"
    atomic_write_text(out / "team.json", json.dumps(team, indent=2) + "\n")
    log(f"wrote {out / 'team.json'}")
    return out / "team.json"
