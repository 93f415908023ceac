"""Share of samples labelled with each action primitive (``info["labels"]["action_primitive"]``)
on seeded scripted episodes of every task, as a markdown table.

    python scripts/primitive_label_counts.py [--episodes 10]
"""

from __future__ import annotations

import argparse
import collections

import gymnasium as gym
import numpy as np

import softgrasp_gym  # noqa: F401  (registers the tasks)
from softgrasp_gym.controllers.primitives import PRIMITIVE_NAMES
from softgrasp_gym.controllers.push import TablePush
from softgrasp_gym.controllers.scripted import ScriptedGrasp
from softgrasp_gym.physics.primitive_labels import PRIMITIVES

DT = 1.0 / 70.0
LOW = ["everyday_box_rough", "lshape_rough", "pyramid_rough"]
TALL = ["cylinder_rough", "handle_cylinder_rough", "everyday_food_box_rough"]


def scripted_grasp(info):
    script = ScriptedGrasp("top", DT)
    return lambda obs, info: script(obs)


def push(duration):
    def policy(info):
        actions = iter(TablePush(DT, duration=duration).actions(100_000))
        return lambda obs, info: next(actions)
    return policy


def human_label(info):
    return lambda obs, info: PRIMITIVE_NAMES.index(info["configuration"]["label"])


def constant(value):
    return lambda info: (lambda obs, info: value)


CASES = (
    ("GraspLift-v0, scripted top grasp, cylinders", "softgrasp/GraspLift-v0",
     {"objects": ["cylinder_rough", "cylinder_smooth"]}, scripted_grasp, ("action_primitive",)),
    ("GraspLift-v0, 8 s push, low objects", "softgrasp/GraspLift-v0", {"grasp": "lateral", "objects": LOW}, push(8.0),
     ("action_primitive",)),
    ("GraspLift-v0, 4 s push, tall objects", "softgrasp/GraspLift-v0", {"grasp": "lateral", "objects": TALL}, push(4.0),
     ("action_primitive",)),
    ("PrimitiveSelect-v0, human label", "softgrasp/PrimitiveSelect-v0", {}, human_label, ("action_primitive",)),
    ("ReactiveAdapt-v0, no adaptation", "softgrasp/ReactiveAdapt-v0", {}, constant(0), ("action_primitive",)),
    ("SlipHold-v0, nominal grip", "softgrasp/SlipHold-v0", {}, constant(np.zeros(3, np.float32)),
     ("action_primitive",)),
    ("DualArmRecovery-v0, helper still", "softgrasp/DualArmRecovery-v0", {}, constant(np.zeros(7, np.float32)),
     ("action_primitive", "helper_action_primitive")),
)  # fmt: skip


def count(env_id, options, make_policy, keys, episodes):
    """Per key: label -> (samples, episodes in which it occurs)."""
    env = gym.make(env_id, **options)
    samples = {k: collections.Counter() for k in keys}
    occurs = {k: collections.Counter() for k in keys}
    for seed in range(episodes):
        obs, info = env.reset(seed=seed)
        policy = make_policy(info)
        seen = {k: [info["labels"][k]] for k in keys}
        while True:
            obs, _, terminated, truncated, info = env.step(policy(obs, info))
            for k in keys:
                seen[k].append(info["labels"][k])
            if terminated or truncated:
                break
        for k in keys:
            samples[k].update(seen[k])
            occurs[k].update(set(seen[k]))
    env.close()
    return samples, occurs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--episodes", type=int, default=10)
    args = parser.parse_args()
    if args.episodes < 1:
        parser.error("--episodes must be >= 1")
    print("| episodes | hand | samples | " + " | ".join(PRIMITIVES) + " |")
    print("|---|---|---|" + "---|" * len(PRIMITIVES))
    for name, env_id, options, policy, keys in CASES:
        samples, occurs = count(env_id, options, policy, keys, args.episodes)
        for k in keys:
            total = sum(samples[k].values())
            cells = [f"{100 * samples[k][p] / total:.1f} % ({occurs[k][p]})" for p in PRIMITIVES]
            hand = "helper" if k.startswith("helper") else "hand"
            print(f"| {name} | {hand} | {total} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
