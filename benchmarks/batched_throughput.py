"""Batched MuJoCo Warp throughput: GraspLift-v0 steps/s against the number of worlds N.

For each N in ``--worlds``, :class:`softgrasp_gym.batched.BatchedGraspLift` steps N worlds
of one object ``--steps`` times (the hand moving down onto the object and closing), after
one untimed step that compiles or loads the kernels; "physics" times the 7 MuJoCo Warp
substeps alone, "env" the whole vector step (wrist targets, transfers, contacts,
observation, reward). The CPU env (``gym.make``, MuJoCo's C engine, noise and slip
vibration off as in the batched variant) runs the same actions for comparison. Medians of
``--repeats``. Kernels compile on first use (about 35-45 s per model on 2 cores, cached in
``~/.cache/warp``).

    python benchmarks/batched_throughput.py --device cpu [--worlds 1,4,16] [--steps 10]
    python benchmarks/batched_throughput.py --device cuda:0 --worlds 1,64,1024,4096 --steps 100
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import numpy as np

from softgrasp_gym.batched import BatchedGraspLift
from softgrasp_gym.batched.grasp_lift import FIXED
from softgrasp_gym.models.objects import OBJECTS


def _actions(n: int) -> np.ndarray:
    actions = np.zeros((n, 7), dtype=np.float32)
    actions[:, 2], actions[:, 6] = -0.3, 1.0  # down onto the object, closing
    return actions


def cpu_env(obj: str, steps: int) -> float:
    spec = OBJECTS[obj]
    env = gym.make("softgrasp/GraspLift-v0", objects=obj, mass_range=(spec.base_mass,) * 2,
                   friction_range=(spec.friction,) * 2, **FIXED)
    env.reset(seed=0)
    action = _actions(1)[0]
    start = time.perf_counter()
    for _ in range(steps):
        env.step(action)
    seconds = time.perf_counter() - start
    env.close()
    return steps / seconds


def batched(env: BatchedGraspLift, steps: int) -> tuple[float, float]:
    """(env steps/s, physics steps/s), both counting every world."""
    env.reset(seed=0)
    actions = _actions(env.num_envs)
    env.step(actions)  # compile / load the kernels
    physics, start = 0.0, time.perf_counter()
    for _ in range(steps):
        env._command(actions)
        tick = time.perf_counter()
        with env.warp.ScopedDevice(env.device):
            for _ in range(env.n_substeps):
                env.mjw.step(env.model, env.data)
            env.warp.synchronize_device(env.device)
        physics += time.perf_counter() - tick
        env._outcome(actions)
    total = time.perf_counter() - start
    return env.num_envs * steps / total, env.num_envs * steps / physics


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default=None, help="Warp device (cpu, cuda:0; default: Warp's preferred)")
    parser.add_argument("--worlds", default="1,4,16", help="comma-separated world counts (default 1,4,16)")
    parser.add_argument("--steps", type=int, default=10, help="timed vector steps per measurement (default 10)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--object", default="handle_sphere_rough", choices=sorted(OBJECTS))
    args = parser.parse_args()
    worlds = [int(n) for n in args.worlds.split(",")]
    cpu = statistics.median(cpu_env(args.object, max(args.steps, 50)) for _ in range(args.repeats))
    print(f"GraspLift-v0, {args.object}, {args.steps} steps per measurement, median of {args.repeats}")
    print(f"CPU env (MuJoCo C, one process): {cpu:.0f} steps/s")
    print("| device | worlds | env steps/s | physics steps/s | env / CPU env |")
    print("|---|---|---|---|---|")
    for n in worlds:
        env = BatchedGraspLift(n, object=args.object, device=args.device)
        runs = [batched(env, args.steps) for _ in range(args.repeats)]
        total, physics = statistics.median(r[0] for r in runs), statistics.median(r[1] for r in runs)
        print(f"| {env.device} | {n} | {total:.1f} | {physics:.1f} | {total / cpu:.3f} |")
        env.close()


if __name__ == "__main__":
    main()
