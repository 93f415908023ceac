"""Labelled action-primitive episodes (DeepDynamicHand, issue 15): the glove and the hand's
proprioception per sample, with the primitive of :mod:`softgrasp_gym.physics.primitive_labels`.

Each episode runs GraspLift-v0 (SoftHand, ``arapi16`` glove with its noise, floating wrist)
under one of three scripts, drawn uniformly: ``grasp`` (the scripted top grasp: rest,
approach, close), ``push`` (:class:`~softgrasp_gym.controllers.push.TablePush` 40 cm along
the table from the object's side: slide, edge, then an edge grasp) or ``tip`` (a 20 cm push
2-5 cm above the lateral start: slide, flip). The object is drawn from the script's objects
of the split (``train`` and ``test`` share none), the push speed from 0.05-0.08 m/s and the
waits from 0.1-0.5 s. Episode ``i`` of a file draws all of that, and its env seed, from child ``i`` of
``numpy.random.SeedSequence(root_seed)``, so a file is reproduced by its root seed alone.
No frames are rendered (the issue's rendered frames are not made here).

File layout (HDF5)::

    /                   attributes: schema ("primitive_episodes/1"), root_seed, split,
                        n_episodes, primitives (JSON list), imu_channels, sample_rate,
                        package_version, mujoco_version
    /episodes/00000     imu (T, n_imu, 6) float32: the newest glove sample (m/s^2, rad/s)
                        closure, effort (T,) float32; wrist_pos (T, 3), wrist_quat (T, 4)
                        float32; label (T,) uint8: index into ``primitives``
                        attributes: script, object, env_seed, speed, wait, height
"""

from __future__ import annotations

import json
import os
import pathlib
from typing import Any

import gymnasium as gym
import h5py
import mujoco
import numpy as np

import softgrasp_gym
from softgrasp_gym.controllers.push import TablePush
from softgrasp_gym.controllers.scripted import ScriptedGrasp
from softgrasp_gym.io import atomic_path
from softgrasp_gym.physics.primitive_labels import PRIMITIVES

SCHEMA = "primitive_episodes/1"
SPLITS = ("train", "test")
#: Per script: the grasp it starts from and its objects per split (none shared).
SCRIPTS: dict[str, tuple[str, dict[str, tuple[str, ...]]]] = {
    "grasp": ("top", {"train": ("cylinder_rough", "handle_sphere_rough", "everyday_tennis_ball_rough"),
                      "test": ("gp_can_rough", "gp_ball_rough")}),
    "push": ("lateral", {"train": ("everyday_box_rough", "lshape_rough"), "test": ("pyramid_rough", "gp_brick_rough")}),
    "tip": ("lateral", {"train": ("cylinder_rough", "handle_cylinder_rough", "everyday_food_box_rough"),
                        "test": ("gp_tall_box_rough", "gp_cereal_rough")}),
}  # fmt: skip
MAX_STEPS = 700
SPEED_RANGE = (0.05, 0.08)  # m/s
WAIT_RANGE = (0.1, 0.5)  # s
TIP_HEIGHT_RANGE = (0.02, 0.05)  # m
TRAVEL = {"push": 0.40, "tip": 0.20}  # m
FIELDS = ("imu", "closure", "effort", "wrist_pos", "wrist_quat", "label")


def draw_episode(seed: np.random.SeedSequence, split: str) -> dict[str, Any]:
    """An episode's script, object, env seed and script parameters, from its seed."""
    rng = np.random.default_rng(seed)
    script = sorted(SCRIPTS)[int(rng.integers(len(SCRIPTS)))]
    objects = SCRIPTS[script][1][split]
    return {
        "script": script,
        "object": objects[int(rng.integers(len(objects)))],
        "env_seed": int(rng.integers(2**31)),
        "speed": float(rng.uniform(*SPEED_RANGE)),
        "wait": float(rng.uniform(*WAIT_RANGE)),
        "height": float(rng.uniform(*TIP_HEIGHT_RANGE)) if script == "tip" else 0.0,
    }


def run_episode(episode: dict[str, Any]) -> dict[str, np.ndarray]:
    """Play one drawn episode; its per-sample arrays (the reset's sample first)."""
    grasp = SCRIPTS[episode["script"]][0]
    env = gym.make("softgrasp/GraspLift-v0", objects=episode["object"], grasp=grasp, max_episode_steps=MAX_STEPS)
    dt = env.unwrapped.task.control_dt
    if episode["script"] == "grasp":
        policy = ScriptedGrasp("top", dt)
    else:
        duration = TRAVEL[episode["script"]] / episode["speed"]
        push = TablePush(dt, wait=episode["wait"], height=episode["height"], speed=episode["speed"], duration=duration)
        actions = iter(push.actions(MAX_STEPS))
        policy = lambda obs: next(actions)  # noqa: E731
    obs, info = env.reset(seed=episode["env_seed"])
    rows = []
    while True:
        rows.append((obs["imu"][-1], obs["closure"][0], obs["effort"][0], obs["wrist_pos"], obs["wrist_quat"],
                     PRIMITIVES.index(info["labels"]["action_primitive"])))
        obs, _, terminated, truncated, info = env.step(policy(obs))
        if terminated or truncated:
            break
    env.close()
    columns = list(zip(*rows))
    dtypes = (np.float32,) * 5 + (np.uint8,)
    return {name: np.asarray(col, dtype=dtype) for name, col, dtype in zip(FIELDS, columns, dtypes)}


def generate(path: str | os.PathLike, n_episodes: int, root_seed: int, split: str = "train") -> pathlib.Path:
    """Write ``n_episodes`` episodes of a split to an HDF5 file (atomically); its path."""
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r}; expected one of {SPLITS}")
    if isinstance(n_episodes, bool) or not isinstance(n_episodes, int) or n_episodes < 1:
        raise ValueError(f"n_episodes must be a positive int, got {n_episodes!r}")
    if isinstance(root_seed, bool) or not isinstance(root_seed, int) or root_seed < 0:
        raise ValueError(f"root_seed must be a non-negative int, got {root_seed!r}")
    path = pathlib.Path(path)
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        f.attrs.update({
            "schema": SCHEMA, "root_seed": root_seed, "split": split, "n_episodes": n_episodes,
            "primitives": json.dumps(PRIMITIVES), "imu_channels": "ax ay az gx gy gz", "sample_rate": 70.0,
            "package_version": softgrasp_gym.__version__, "mujoco_version": mujoco.__version__,
        })  # fmt: skip
        for i, seed in enumerate(np.random.SeedSequence(root_seed).spawn(n_episodes)):
            episode = draw_episode(seed, split)
            group = f.create_group(f"episodes/{i:05d}")
            for name, array in run_episode(episode).items():
                group.create_dataset(name, data=array, compression="gzip")
            group.attrs.update(episode)
    return path


def load_episodes(path: str | os.PathLike) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """The episodes (arrays and attributes) and the root attributes of a file."""
    with h5py.File(path, "r") as f:
        if f.attrs.get("schema") != SCHEMA:
            raise ValueError(f"{path} is not a {SCHEMA} file (schema {f.attrs.get('schema')!r})")
        meta = dict(f.attrs)
        episodes = [{**{k: g[k][()] for k in FIELDS}, **dict(g.attrs)} for _, g in sorted(f["episodes"].items())]
    return episodes, meta


def features(episode: dict[str, Any]) -> np.ndarray:
    """Per-sample inputs (T, 6 n_imu + 9) float32: the glove sample, closure, effort, wrist pose."""
    parts = [episode["imu"].reshape(len(episode["label"]), -1), episode["closure"][:, None],
             episode["effort"][:, None], episode["wrist_pos"], episode["wrist_quat"]]  # fmt: skip
    return np.concatenate(parts, axis=1).astype(np.float32)
