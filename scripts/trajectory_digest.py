"""Print a sha256 digest of seeded rollouts of every task, to check that a refactor keeps
trajectories bit-identical (run before and after, on one machine, and compare the lines).
Each env line digests every observation, reward and the whole info (labels, reward terms,
task figures); each trial line a dataset trial's arrays and labels.

    python scripts/trajectory_digest.py [--steps 120] [--mount floating]
"""

from __future__ import annotations

import argparse
import hashlib

import gymnasium as gym
import numpy as np

import softgrasp_gym  # noqa: F401  (registers the tasks)

CASES = (
    ("softgrasp/GraspLift-v0", {"hand": "softhand", "objects": "all", "scenario": ["none", "tether", "mass", "pull", "weak_closure"]}),
    ("softgrasp/GraspLift-v0", {"hand": "softhand", "grasp": "lateral", "imu_layout": "averta17", "objects": "handles"}),
    ("softgrasp/GraspLift-v0", {"hand": "rbo", "objects": "eigen", "scenario": ["tether", "pull"]}),
    ("softgrasp/SlipHold-v0", {}),
    ("softgrasp/SlipHold-v0", {"scenario": "mass"}),
    ("softgrasp/SlipHold-v0", {"hand": "rbo", "imu_layout": "arapi16", "objects": "cylinder_rough"}),
    ("softgrasp/GraspLift-v1", {"objects": "all", "scenario": ["none", "tether", "mass", "pull", "weak_closure"]}),
    ("softgrasp/GraspLift-v2", {"objects": "all", "scenario": ["none", "tether", "pull"]}),
    ("softgrasp/GraspLift-v3", {"objects": "all", "scenario": ["none", "tether", "mass", "pull", "weak_closure"]}),
    ("softgrasp/GraspLift-v3", {"hand": "rbo", "imu_layout": "arapi16", "objects": "eigen"}),
    ("softgrasp/SlipHold-v1", {}),
    ("softgrasp/SlipHold-v2", {}),
    ("softgrasp/SlipHold-v3", {}),
    ("softgrasp/SlipHold-v3", {"privileged": True}),
    ("softgrasp/SlipHold-v4", {}),
    ("softgrasp/DualArmRecovery-v1", {}),
    ("softgrasp/ReactiveAdapt-v1", {}),
    ("softgrasp/PrimitiveSelect-v1", {}),
)


def _update(h, value) -> None:
    """Feed a nested info value into ``h``: arrays by their bytes, dicts in key order."""
    if isinstance(value, dict):
        for key in sorted(value):
            h.update(repr(key).encode())
            _update(h, value[key])
    elif isinstance(value, (list, tuple)):
        for item in value:
            _update(h, item)
    elif isinstance(value, np.ndarray):
        h.update(np.ascontiguousarray(value).tobytes())
    else:
        h.update(repr(value).encode())


def digest(env_id: str, options: dict, seed: int, steps: int, extra: dict) -> str:
    env = gym.make(env_id, **options, **extra)
    env.action_space.seed(seed)
    h = hashlib.sha256()
    obs, info = env.reset(seed=seed)
    for _ in range(steps):
        for key in sorted(obs):
            h.update(np.ascontiguousarray(obs[key]).tobytes())
        _update(h, info)
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        h.update(np.float64(reward).tobytes())
        if terminated or truncated:
            obs, info = env.reset()
    env.close()
    return h.hexdigest()[:16]


def trial_digest(protocol: str, index: int, physics: str) -> str:
    """Digest of one scripted dataset trial (the datasets' code path) on ``physics``, 4 s of it."""
    from softgrasp_gym.datasets.protocols import trial_spec
    from softgrasp_gym.datasets.trial import run_trial

    record = run_trial(trial_spec(protocol, index, 0, "softhand"), duration=4.0, physics=physics)
    h = hashlib.sha256()
    for array in (record.imu, record.closure, record.wrist_pose, record.object_pose, record.y, record.phase,
                  record.time):  # fmt: skip
        h.update(np.ascontiguousarray(array).tobytes())
    _update(h, record.meta)
    _update(h, vars(record.labels))
    return h.hexdigest()[:16]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=120)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--mount", default=None)
    args = parser.parse_args()
    extra = {} if args.mount is None else {"mount": args.mount}
    for env_id, options in CASES:
        for seed in range(args.seeds):
            print(env_id, options, seed, digest(env_id, options, seed, args.steps, extra), flush=True)
    if args.mount is None:
        for physics in ("v1", "v3"):
            for protocol in ("arapi2020", "averta2021"):
                for index in range(3):
                    print("trial", physics, protocol, index, trial_digest(protocol, index, physics), flush=True)


if __name__ == "__main__":
    main()
