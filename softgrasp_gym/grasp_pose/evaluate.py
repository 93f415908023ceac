"""Evaluation of grasp-pose choosers beside Choi et al. 2018: accuracy on test grids, noise and
occlusion sweeps, grasp success on unseen objects. Every rate comes with its 95 % Wilson interval.

**Accuracy.** Direction accuracy: over the test instances where some direction works, the share
whose highest-scored direction works. Wrist accuracy: over the (instance, direction) pairs where
some wrist angle works, the share whose highest-scored wrist angle on that direction's grid (an
instance's own grid for top, the turned grid otherwise) works. The paper's protocol, with
"works" meaning the simulated grasp lifted and held the object 3 s.

**Robustness.** Each test grid a chooser sees is perturbed: ``noise`` turns that fraction of its
free voxels occupied; ``occlusion`` removes its ``k`` outermost occupied voxel planes from one
side (+-x or +-y, drawn per grid).

**Grasp success.** Fresh placements of the unseen objects (``tries`` per object, env seeds
:func:`~softgrasp_gym.grasp_pose.dataset.instance_seed` of the run's root seed), one grasp each,
as GraspPose-v0 plays it. The network's pose: the most probable direction among those with
``p > 0.5`` (the most probable if none), then on that direction's turned grid the most probable
wrist angle among those with ``p > 0.5`` (likewise): the first pose of the paper's "in order of
probability" list, tried once per placement.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from softgrasp_gym.grasp_pose import poses
from softgrasp_gym.grasp_pose.dataset import Samples, instance_seed, hand_layout, split_objects
from softgrasp_gym.intervals import wilson

#: Choi et al. 2018, Table (test grids of 10 unseen objects): (direction, wrist) accuracy.
PAPER = {
    "RAND": (0.2667, 0.3167),
    "PCA": (0.9655, 0.9749),
    "SVM": (0.9309, 0.8084),
    "FCN": (1.0, 0.7273),
    "3D CNN": (0.9760, 0.9977),
}
PAPER_SUCCESS = {"3D CNN": 0.87, "RAND": 0.15}
NOISE_LEVELS = (0.0, 0.002, 0.005, 0.01, 0.02, 0.05)
OCCLUSION_LEVELS = (0, 1, 2, 3, 4, 6, 8)


def rate(successes: int, n: int) -> dict:
    lo, hi = wilson(int(successes), int(n))
    return {"k": int(successes), "n": int(n), "rate": successes / n if n else math.nan, "ci95": [lo, hi]}


def accuracy(scores: np.ndarray, samples: Samples) -> dict[str, dict]:
    """Direction and wrist accuracy of ``scores`` ``(M, 10)`` on test samples (see the module doc)."""
    t = samples.targets > 0.5
    rows = (samples.kind == 0) & t[:, :6].any(axis=1)
    direction = t[rows, np.argmax(scores[rows, :6], axis=1)]
    rows = t[:, 6:].any(axis=1)
    wrist = t[rows, 6 + np.argmax(scores[rows, 6:], axis=1)]
    return {"direction": rate(direction.sum(), direction.size), "wrist": rate(wrist.sum(), wrist.size)}


def add_noise(grids: np.ndarray, fraction: float, rng: np.random.Generator) -> np.ndarray:
    """Turn ``fraction`` of the free voxels occupied (independently per voxel)."""
    if not 0.0 <= fraction <= 1.0:
        raise ValueError(f"noise fraction {fraction} must lie in [0, 1]")
    noisy = grids.copy()
    noisy[(rng.random(grids.shape) < fraction) & (grids < 0)] = 1
    return noisy


def occlude(grids: np.ndarray, planes: int, rng: np.random.Generator) -> np.ndarray:
    """Remove the ``planes`` outermost occupied planes of each grid from a random side (+-x, +-y)."""
    if isinstance(planes, bool) or not isinstance(planes, (int, np.integer)) or planes < 0:
        raise ValueError(f"planes={planes!r} must be a non-negative integer")
    out = grids.copy()
    for grid, side in zip(out, rng.integers(4, size=len(grids))):
        axis, from_high = divmod(int(side), 2)
        filled = np.flatnonzero((grid > 0).any(axis=tuple(a for a in range(3) if a != axis)))
        if planes == 0 or len(filled) == 0:
            continue
        cut = filled[-planes:] if from_high else filled[:planes]
        index = [slice(None)] * 3
        index[axis] = cut
        grid[tuple(index)] = -1
    return out


Scorer = Callable[[np.ndarray], np.ndarray]


def sweeps(scorers: dict[str, Scorer], samples: Samples, seed: int) -> dict[str, dict]:
    """Accuracy of every scorer at every noise and occlusion level (same perturbed grids for all)."""
    out: dict[str, dict] = {"noise": {}, "occlusion": {}}
    seq = np.random.SeedSequence(seed)
    noise_seed, occlusion_seed = seq.spawn(2)
    for kind, levels, perturb, sub in (("noise", NOISE_LEVELS, add_noise, noise_seed),
                                       ("occlusion", OCCLUSION_LEVELS, occlude, occlusion_seed)):  # fmt: skip
        for level, level_seed in zip(levels, sub.spawn(len(levels))):
            grids = perturb(samples.grids, level, np.random.default_rng(level_seed))
            out[kind][str(level)] = {name: accuracy(score(grids), samples) for name, score in scorers.items()}
    return out


def plot_sweeps(results: dict, path) -> None:
    """Accuracy against noise and occlusion, direction and wrist, with the 95 % intervals."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from softgrasp_gym.io import atomic_path

    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharey=True)
    for col, (kind, label) in enumerate((("noise", "noise voxels (fraction of free voxels)"),
                                         ("occlusion", "removed voxel planes"))):  # fmt: skip
        levels = list(results[kind])
        x = [float(v) for v in levels]
        for row, measure in enumerate(("direction", "wrist")):
            ax = axes[row, col]
            names = list(results[kind][levels[0]])
            dodge = 0.008 * (x[-1] - x[0])  # side by side, so the intervals stay readable
            for i, name in enumerate(names):
                values = [results[kind][v][name][measure] for v in levels]
                rates = np.array([v["rate"] for v in values])
                lo = rates - np.array([v["ci95"][0] for v in values])
                hi = np.array([v["ci95"][1] for v in values]) - rates
                shifted = np.array(x) + (i - (len(names) - 1) / 2) * dodge
                ax.errorbar(shifted, rates, yerr=[lo, hi], marker="o", markersize=4, capsize=2, label=name)
            ax.set_xlabel(label)
            ax.set_ylabel(f"{measure} accuracy")
            ax.set_ylim(0, 1.02)
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("GraspPose-v0 test grids (10 unseen objects): robustness, 95 % Wilson intervals")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)


def network_chooser(model) -> Callable[[np.ndarray, np.random.Generator], int]:
    """The paper's choice from a grid: direction then wrist angle, ``p > 0.5`` first (module doc)."""
    from softgrasp_gym.predictor.voxnet import probabilities
    from softgrasp_gym.sensors.depth import VOXEL_SIZE, VoxelGrid

    def choose(grid: np.ndarray, rng: np.random.Generator) -> int:
        p = probabilities(model, grid[None])[0].numpy()
        direction = int(np.argmax(p[:6]))
        turned = poses.direction_grid(VoxelGrid(grid, np.zeros(3), VOXEL_SIZE), direction).grid
        wrist = int(np.argmax(probabilities(model, turned[None])[0].numpy()[6:]))
        return poses.encode(direction, wrist)

    return choose


def random_chooser(grid: np.ndarray, rng: np.random.Generator) -> int:
    return int(rng.integers(poses.N_POSES))


def pca_chooser(grid: np.ndarray, rng: np.random.Generator) -> int:
    from softgrasp_gym.grasp_pose.baselines import pca_scores
    from softgrasp_gym.sensors.depth import VOXEL_SIZE, VoxelGrid

    direction = int(np.argmax(pca_scores(grid[None])[0, :6]))
    turned = poses.direction_grid(VoxelGrid(grid, np.zeros(3), VOXEL_SIZE), direction).grid
    return poses.encode(direction, int(np.argmax(pca_scores(turned[None])[0, 6:])))


def grasp_success(choosers: dict[str, Callable], tries: int, seed: int, hand: str = "choi4",
                  split: str = "test", progress: bool = True) -> dict:  # fmt: skip
    """Each chooser grasps every object of ``split`` ``tries`` times (the same placements for all)."""
    import gymnasium as gym
    from tqdm import tqdm

    import softgrasp_gym  # noqa: F401
    from softgrasp_gym.grasp_pose.wrappers import GraspPoseBandit

    objects = split_objects(split)
    trials = {name: [] for name in choosers}
    bar = tqdm(total=len(objects) * tries * len(choosers), disable=not progress, desc="grasps", unit="grasp")
    for j, name in enumerate(objects):
        env = GraspPoseBandit(gym.make("softgrasp/GraspPose-v0", objects=name, hand=hand, imu_layout=hand_layout(hand),
                                       imu_noise=False))  # fmt: skip
        for t in range(tries):
            env_seed = instance_seed(seed, j * tries + t)
            for chooser_name, choose in choosers.items():
                obs, _ = env.reset(seed=env_seed)
                rng = np.random.default_rng([seed, j, t])
                pose = choose(obs["voxels"][0], rng)
                _, reward, _, _, info = env.step(pose)
                trials[chooser_name].append({"object": name, "try": t, "env_seed": env_seed, "pose": pose,
                                             "success": bool(info["is_success"])})  # fmt: skip
                bar.update(1)
        env.close()
    bar.close()
    out = {}
    for chooser_name, rows in trials.items():
        k = sum(r["success"] for r in rows)
        per_object = {o: rate(sum(r["success"] for r in rows if r["object"] == o), tries) for o in objects}
        out[chooser_name] = {"overall": rate(k, len(rows)), "per_object": per_object, "trials": rows}
    return out
