"""Vector-env scaling: total steps/s of n worker processes against n x one env.

One env steps in this process (``gym.make``, reset when an episode ends; actions
``--actions zero`` (default: on SlipHold-v0 the nominal grip, a held object, contacts every
step) or seeded ``random``); then ``n`` copies step in ``n`` worker processes, through Gymnasium's
``AsyncVectorEnv`` (``gym.make_vec(..., vectorization_mode="async")``) and SB3's
``SubprocVecEnv``, for every ``n`` in ``--workers``. Each measurement times ``--steps`` vector
steps after the reset (autoresets included, start-up excluded) and is repeated
``--repeats`` times; the table gives the medians, and the efficiency is total steps/s
divided by ``n`` x the single env's steps/s (1.0 is linear scaling; above the number of
cores it can only fall). On a machine other work shares, wall-clock rates understate what
free cores would do, so the table also gives the CPU time the workers spent per env step
(``/proc/PID/stat``, Linux) and the CPU efficiency: one env's CPU time per step over it
(1.0: the vector env adds no CPU work per step).

    python benchmarks/vector_scaling.py [--env softgrasp/SlipHold-v0] [--workers 1,2,4] [--steps 300] [--actions zero]
"""

from __future__ import annotations

import argparse
import os
import pathlib
import statistics
import time

import gymnasium as gym
import numpy as np

import softgrasp_gym  # noqa: F401  (registers the tasks)


def _actions(space: gym.Space, steps: int, seed: int, kind: str) -> list:
    space.seed(seed)
    return [space.sample() if kind == "random" else np.zeros_like(space.sample()) for _ in range(steps)]


def cpu_seconds(pids: list[int]) -> float:
    """User + system CPU time of these processes (s), from ``/proc/PID/stat``."""
    ticks = os.sysconf("SC_CLK_TCK")
    total = 0
    for pid in pids:
        fields = pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        total += int(fields[11]) + int(fields[12])  # utime, stime
    return total / ticks


def single_env(env_id: str, steps: int, seed: int, kind: str) -> tuple[float, float]:
    """(steps/s, CPU s per step) of one env in this process."""
    env = gym.make(env_id)
    env.reset(seed=seed)
    actions = _actions(env.action_space, steps, seed, kind)
    start, cpu = time.perf_counter(), time.process_time()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
    env.close()
    return steps / seconds, cpu / steps


def _timed(step, actions, pids: list[int], n: int) -> tuple[float, float]:
    """(total env steps/s, worker CPU s per env step) over ``actions``."""
    start, cpu = time.perf_counter(), cpu_seconds(pids)
    for action in actions:
        step(action)
    seconds, cpu = time.perf_counter() - start, cpu_seconds(pids) - cpu
    return n * len(actions) / seconds, cpu / (n * len(actions))


def gymnasium_async(env_id: str, n: int, steps: int, seed: int, kind: str) -> tuple[float, float]:
    env = gym.make_vec(env_id, n, vectorization_mode="async")
    env.reset(seed=seed)
    actions = _actions(env.action_space, steps, seed, kind)
    result = _timed(env.step, actions, [p.pid for p in env.processes], n)  # NEXT_STEP autoreset
    env.close()
    return result


def sb3_subproc(env_id: str, n: int, steps: int, seed: int, kind: str) -> tuple[float, float]:
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = make_vec_env(f"softgrasp_gym:{env_id}", n_envs=n, seed=seed, vec_env_cls=SubprocVecEnv)
    venv.reset()
    actions = [np.stack([a] * n) for a in _actions(venv.action_space, steps, seed, kind)]
    result = _timed(venv.step, actions, [p.pid for p in venv.processes], n)  # SB3 resets inside the step
    venv.close()
    return result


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
    one, one_cpu = statistics.median(s[0] for s in single), statistics.median(s[1] for s in single)
    print(f"one env in this process: {one:.0f} steps/s, {1000 * one_cpu:.2f} CPU ms per step")
    print("| backend | workers | total steps/s | steps/s per worker | efficiency vs n x one env "
          "| worker CPU ms per step | CPU efficiency |")
    print("|---|---|---|---|---|---|---|")
    for (backend, n), values in rows.items():
        total, cpu = statistics.median(v[0] for v in values), statistics.median(v[1] for v in values)
        print(f"| {backend} | {n} | {total:.0f} | {total / n:.0f} | {total / (n * one):.2f} "
              f"| {1000 * cpu:.2f} | {one_cpu / cpu:.2f} |")


if __name__ == "__main__":
    main()
