"""Train a learned reaction on ReactiveAdapt-v0 or -v1 (one decision per episode) with SB3's DQN or PPO.

The env is wrapped in ``ReactionFeatures`` (the fingertip profile, the primitive, detected)
and ``OneDecision`` (the episode is one step: a contextual bandit, so the discount is moot),
on the household *training* objects of the covariation kinds. Writes ``model.zip`` and
``run.json`` (command, commit, algorithm, hyper-parameters, budget, seconds) in ``--out``.

    python scripts/train_reaction.py --algo dqn --timesteps 1500 --seed 0 --out runs/reaction/dqn-0
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time

import gymnasium as gym

import softgrasp_gym  # noqa: F401
from softgrasp_gym.agents.training import silent_logger
from softgrasp_gym.io import atomic_write_text
from softgrasp_gym.leaderboard import git_commit
from softgrasp_gym.wrappers.primitives import OneDecision, ReactionFeatures

HYPERPARAMS = {
    # one-step episodes: every transition is terminal, so gamma never multiplies a bootstrap
    "dqn": {"learning_rate": 1e-3, "buffer_size": 20_000, "learning_starts": 200, "batch_size": 64,
            "train_freq": 1, "gradient_steps": 1, "target_update_interval": 100, "exploration_fraction": 0.5,
            "exploration_final_eps": 0.05, "gamma": 0.0, "policy_kwargs": {"net_arch": [64, 64]}},
    "ppo": {"learning_rate": 3e-4, "n_steps": 128, "batch_size": 64, "n_epochs": 10, "gamma": 0.0,
            "gae_lambda": 1.0, "ent_coef": 0.01, "policy_kwargs": {"net_arch": [64, 64]}},
}


ENVS = ("softgrasp/ReactiveAdapt-v0", "softgrasp/ReactiveAdapt-v1")


def make_env(env_id: str, seed: int) -> gym.Env:
    env = OneDecision(ReactionFeatures(gym.make(env_id)))
    env.reset(seed=seed)
    return env


def main(argv: list[str] | None = None) -> int:
    import torch
    from stable_baselines3 import DQN, PPO

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", choices=ENVS, default=ENVS[0])
    parser.add_argument("--algo", choices=sorted(HYPERPARAMS), default="dqn")
    parser.add_argument("--timesteps", type=int, default=1500, help="episodes (one step each)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=pathlib.Path, required=True)
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    env = make_env(args.env, args.seed)
    algo = {"dqn": DQN, "ppo": PPO}[args.algo]
    model = algo("MlpPolicy", env, seed=args.seed, device="cpu", verbose=0, **HYPERPARAMS[args.algo])
    model.set_logger(silent_logger())
    start = time.perf_counter()
    model.learn(total_timesteps=args.timesteps, progress_bar=True)
    seconds = time.perf_counter() - start
    args.out.mkdir(parents=True, exist_ok=True)
    model.save(args.out / "model.zip")
    run = {"command": " ".join(["python", *sys.argv]), "commit": git_commit(), "algo": args.algo, "seed": args.seed,
           "timesteps": args.timesteps, "hyperparams": HYPERPARAMS[args.algo], "seconds": seconds,
           "env_id": args.env, "wrappers": ["ReactionFeatures", "OneDecision"]}
    atomic_write_text(args.out / "run.json", json.dumps(run, indent=2) + "\n")
    print(f"{args.algo} seed {args.seed}: {args.timesteps} episodes in {seconds:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
