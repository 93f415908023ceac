"""Which of the 24 grasp poses the Panda-like arm mount reaches, against the floating wrist.

    python scripts/grasp_pose_panda.py --labels data/grasp_pose/train.h5 [--objects 5] [--out docs/grasp_pose/panda.json]

Plays every pose on the first placement of the first ``--objects`` training objects with
``mount="panda"`` (the same env seeds as the labels) and compares, per pose, how often the
arm reached the pre-grasp (``info["pregrasp_reached"]``: within 1 cm and 0.05 rad when the
approach starts) and succeeded with the floating wrist's labels of the same placements.
"""

from __future__ import annotations

import argparse
import json
import pathlib

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import softgrasp_gym  # noqa: F401
from softgrasp_gym.grasp_pose import poses
from softgrasp_gym.grasp_pose.dataset import load_labels
from softgrasp_gym.grasp_pose.wrappers import GraspPoseBandit
from softgrasp_gym.io import atomic_write_text


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--labels", type=pathlib.Path, required=True)
    parser.add_argument("--objects", type=int, default=5)
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("docs/grasp_pose/panda.json"))
    args = parser.parse_args()
    labels = load_labels(args.labels)
    rows = list(range(args.objects))  # the first placement of each object
    reached = np.zeros((len(rows), poses.N_POSES), dtype=bool)
    success = np.zeros_like(reached)
    for r, i in enumerate(tqdm(rows, desc="placements")):
        env = GraspPoseBandit(gym.make("softgrasp/GraspPose-v0", objects=str(labels.objects[i]), mount="panda",
                                       imu_noise=False))  # fmt: skip
        for action in range(poses.N_POSES):
            obs, _ = env.reset(seed=int(labels.env_seed[i]))
            np.testing.assert_array_equal(obs["voxels"][0], labels.grids[i])  # the same view as the labels'
            _, _, _, _, info = env.step(action)
            reached[r, action] = bool(info["pregrasp_reached"])
            success[r, action] = bool(info["is_success"])
        env.close()
    floating = labels.success[rows].reshape(len(rows), -1)
    floating_reached = labels.reached[rows].reshape(len(rows), -1)
    table = {
        f"{poses.DIRECTIONS[d]}/{poses.WRIST_ANGLES[w]:.0f}": {
            "panda_reached": float(reached[:, a].mean()), "floating_reached": float(floating_reached[:, a].mean()),
            "panda_success": float(success[:, a].mean()), "floating_success": float(floating[:, a].mean()),
        }
        for a in range(poses.N_POSES)
        for d, w in [poses.decode(a)]
    }  # fmt: skip
    report = {
        "placements": [{"object": str(labels.objects[i]), "env_seed": int(labels.env_seed[i])} for i in rows],
        "per_pose": table,
        "panda_success": float(success.mean()), "floating_success": float(floating.mean()),
        "agreement": float((success == floating).mean()),
    }  # fmt: skip
    atomic_write_text(args.out, json.dumps(report, indent=2) + "\n")
    print(f"{'pose':<18} {'reach panda':>11} {'reach float':>11} {'ok panda':>9} {'ok float':>9}")
    for name, v in table.items():
        print(f"{name:<18} {v['panda_reached']:11.2f} {v['floating_reached']:11.2f} {v['panda_success']:9.2f} "
              f"{v['floating_success']:9.2f}")  # fmt: skip
    print(f"success: panda {report['panda_success']:.3f}, floating {report['floating_success']:.3f}; "
          f"same outcome {report['agreement']:.3f}")


if __name__ == "__main__":
    main()
