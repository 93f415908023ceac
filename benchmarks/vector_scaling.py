"""Vector-env scaling: total steps/s of n worker processes against n x one env.

One env steps in this process (``gym.make``, reset when an episode ends; actions
``--actions zero`` (default: on SlipHold-v0 the nominal grip, a held object, contacts every
step) or seeded ``random``); then ``n`` copies step in ``n`` worker processes, through Gymnasium's
``AsyncVectorEnv`` (``gym.make_vec(..., vectorization_mode="async")``) and SB3's
``SubprocVecEnv``, for every ``n`` in ``--workers``. Each measurement times ``--steps`` vector
steps after the reset (autoresets included, start-up excluded) and is repeated
``--repeats`` times; the table gives the medians, and the efficiency is total steps/s
divided by ``n`` x the single env's steps/s (1.0 is linear scaling; above the number of
cores it can only fall).

    python benchmarks/vector_scaling.py [--env softgrasp/SlipHold-v0] [--workers 1,2,4] [--steps 300] [--actions zero]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import gymnasium as gym
import numpy as np

import softgrasp_gym  # noqa: F401  (registers the tasks)


def _actions(space: gym.Space, steps: int, seed: int, kind: str) -> list:
    space.seed(seed)
    return [space.sample() if kind == "random" else np.zeros_like(space.sample()) for _ in range(steps)]


def single_env(env_id: str, steps: int, seed: int, kind: str) -> float:
    env = gym.make(env_id)
    env.reset(seed=seed)
    actions = _actions(env.action_space, steps, seed, kind)
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    seconds = time.perf_counter() - start
    env.close()
    return steps / seconds


def gymnasium_async(env_id: str, n: int, steps: int, seed: int, kind: str) -> float:
    env = gym.make_vec(env_id, n, vectorization_mode="async")
    env.reset(seed=seed)
    actions = _actions(env.action_space, steps, seed, kind)
    start = time.perf_counter()
    for action in actions:
        env.step(action)  # NEXT_STEP autoreset
    seconds = time.perf_counter() - start
    env.close()
    return n * steps / seconds


def sb3_subproc(env_id: str, n: int, steps: int, seed: int, kind: str) -> float:
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = make_vec_env(f"softgrasp_gym:{env_id}", n_envs=n, seed=seed, vec_env_cls=SubprocVecEnv)
    venv.reset()
    actions = [np.stack([a] * n) for a in _actions(venv.action_space, steps, seed, kind)]
    start = time.perf_counter()
    for action in actions:
        venv.step(action)  # SB3 resets a finished env inside the step
    seconds = time.perf_counter() - start
    venv.close()
    return n * steps / seconds


BACKENDS = {"gymnasium-async": gymnasium_async, "sb3-subproc": sb3_subproc}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="softgrasp/SlipHold-v0")
    parser.add_argument("--actions", default="zero", choices=("zero", "random"))
    parser.add_argument("--workers", default="1,2,4", help="comma-separated worker counts (default 1,2,4)")
    parser.add_argument("--steps", type=int, default=300, help="vector steps per measurement (default 300)")
    parser.add_argument("--repeats", type=int, default=3, help="measurements per row, median reported (default 3)")
    parser.add_argument("--backends", default=",".join(BACKENDS), help=f"comma-separated, of {sorted(BACKENDS)}")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    workers = [int(w) for w in args.workers.split(",")]
    if any(w < 1 for w in workers):
        parser.error(f"--workers must be positive integers, got {args.workers!r}")
    backends = args.backends.split(",")
    unknown = sorted(set(backends) - set(BACKENDS))
    if unknown:
        parser.error(f"unknown backends {unknown}; expected some of {sorted(BACKENDS)}")
    print(f"{args.env}, {args.actions} actions: {args.steps} steps per measurement, median of {args.repeats}, "
          f"{os.cpu_count()} CPUs")
    # interleave the single-env baseline with the vector runs so a busy machine hits both alike
    single, rows = [], {(b, n): [] for b in backends for n in workers}
    for repeat in range(args.repeats):
        single.append(single_env(args.env, args.steps, args.seed + repeat, args.actions))
        for backend in backends:
            for n in workers:
                rows[backend, n].append(BACKENDS[backend](args.env, n, args.steps, args.seed + repeat, args.actions))
    one = statistics.median(single)
    print(f"one env in this process: {one:.0f} steps/s")
    print("| backend | workers | total steps/s | steps/s per worker | efficiency vs n x one env |")
    print("|---|---|---|---|---|")
    for (backend, n), values in rows.items():
        total = statistics.median(values)
        print(f"| {backend} | {n} | {total:.0f} | {total / n:.0f} | {total / (n * one):.2f} |")


if __name__ == "__main__":
    main()
