"""Which grasp holds which object, per physics version: the README's "Protocols" table.

The scripted grasp at full effort, free (no scenario), on GraspLift of each physics version,
for every eigen-object and handle, both grasps and both hands, ``--seeds`` seeds per cell
(default 2). A cell prints ``+`` when every seed held the object (GraspLift's success: lifted
10 cm and held 3 s), ``-`` when none did, else ``k of n``.

    python scripts/protocol_grasps.py [--physics v1,v2] [--seeds 2] [--workers 2]
"""

from __future__ import annotations

import argparse
import concurrent.futures

import gymnasium as gym

import softgrasp_gym  # noqa: F401  (registers the tasks)
from softgrasp_gym.controllers import ScriptedGrasp
from softgrasp_gym.models.objects import OBJECT_GROUPS
from softgrasp_gym.physics.versions import PHYSICS
from softgrasp_gym.testing import hand_layouts

OBJECTS = OBJECT_GROUPS["eigen"] + OBJECT_GROUPS["handles"]
HANDS = ("softhand", "rbo")
GRASPS = ("top", "lateral")


def held(args: tuple[str, str, str, str, int]) -> bool:
    """Whether the scripted grasp held the object (GraspLift's success) in one seeded episode."""
    physics, hand, obj, grasp, seed = args
    env = gym.make(f"softgrasp/GraspLift-{physics}", hand=hand, imu_layout=hand_layouts(hand)[0], objects=obj,
                   grasp=grasp)  # fmt: skip
    obs, info = env.reset(seed=seed)
    policy = ScriptedGrasp(grasp, env.unwrapped.control_dt)
    terminated = truncated = False
    while not (terminated or truncated):
        obs, _, terminated, truncated, info = env.step(policy(obs))
    env.close()
    return bool(info["is_success"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--physics", default="v1,v2", help="comma-separated physics versions (default v1,v2)")
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    versions = args.physics.split(",")
    unknown = [v for v in versions if v not in PHYSICS]
    if unknown:
        parser.error(f"--physics: unknown version(s) {unknown}; expected from {sorted(PHYSICS)}")
    if args.seeds < 1:
        parser.error(f"--seeds: must be a positive number of seeds, got {args.seeds}")
    cells = [(v, h, o, g) for o in OBJECTS for v in versions for h in HANDS for g in GRASPS]
    jobs = [(*cell, seed) for cell in cells for seed in range(args.seeds)]
    with concurrent.futures.ProcessPoolExecutor(args.workers) as pool:
        results = dict(zip(jobs, pool.map(held, jobs)))
    columns = [(v, h, g) for v in versions for h in HANDS for g in GRASPS]
    print("| object | " + " | ".join(f"{v} {h} {g}" for v, h, g in columns) + " |")
    print("|---|" + "---|" * len(columns))
    for obj in OBJECTS:
        marks = []
        for v, h, g in columns:
            k = sum(results[v, h, obj, g, s] for s in range(args.seeds))
            marks.append("+" if k == args.seeds else "-" if k == 0 else f"{k} of {args.seeds}")
        print(f"| `{obj}` | " + " | ".join(marks) + " |")


if __name__ == "__main__":
    main()
