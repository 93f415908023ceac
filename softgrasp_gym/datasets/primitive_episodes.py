"""Labelled action-primitive episodes (DeepDynamicHand, issue 15): the glove, the hand's
proprioception and (optionally) a small rendered frame per sample, with the primitive of
:mod:`softgrasp_gym.physics.primitive_labels`.

Each episode runs GraspLift-v0 (SoftHand, the ``imu_layout`` glove with its noise:
``arapi16`` or ``averta17``, floating wrist) under one of three scripts, drawn uniformly:
``grasp`` (the scripted top grasp: rest, approach, close), ``push``
(:class:`~softgrasp_gym.controllers.push.TablePush` 40 cm along the table from the object's
side: slide, edge, then an edge grasp) or ``tip`` (a 20 cm push 2-5 cm above the lateral
start: slide, flip). The object is drawn from the script's objects of the split (``train``
and ``test`` share none), the push speed from 0.05-0.08 m/s and the waits from 0.1-0.5 s.
Episode ``i`` of a file draws all of that, and its env seed, from child ``i`` of
``numpy.random.SeedSequence(root_seed)``, so a file is reproduced by its root seed alone
(byte for byte on one machine: HDF5 timestamps are off and rendering is deterministic there;
another OpenGL driver may render other pixels).

Frames (``frames=True``): each sample's ``frame_size`` RGB image from the fixed free camera
:data:`CAMERA`, at the table's ``+x`` side looking along ``-x`` and 30 deg down at a point
13 cm along ``+y`` (the push direction) and 8 cm above the table's centre, 0.85 m away: it
sees the hand's lateral start (about -0.1 m), the object, the top grasp's lift and the table's
``+y`` edge (0.35 m, where pushes end). Shadows, reflections and the skybox are turned off:
under software EGL they made a 48x48 frame cost ~95 ms, without them ~9.5 ms (measured), and
at 48 pixels they carry nothing the recogniser needs. Rendering needs an OpenGL backend
(``MUJOCO_GL=egl`` headless). Without frames a file holds the signals only (cheap).

The named input sets of :func:`features` (:data:`INPUT_SETS`): ``glove+proprio`` (the
glove's newest sample, closure, effort, wrist position and quaternion; the default) and
``glove+closure`` (the glove sample and closure only: what every task observes, SlipHold
and DualArmRecovery included, whose observations have no wrist pose or effort) and ``glove``
(the glove sample alone: what the failure predictors' dataset trials record per sample).

File layout (HDF5)::

    /                   attributes: schema ("primitive_episodes/2"), root_seed, split,
                        n_episodes, primitives (JSON list), imu_layout, n_imu,
                        imu_channels, sample_rate, frames (bool), frame_size (H, W),
                        camera (JSON: lookat, distance, azimuth, elevation), max_steps,
                        package_version, mujoco_version
    /episodes/00000     imu (T, n_imu, 6) float32: the newest glove sample (m/s^2, rad/s)
                        closure, effort (T,) float32; wrist_pos (T, 3), wrist_quat (T, 4)
                        float32; label (T,) uint8: index into ``primitives``;
                        frame (T, H, W, 3) uint8 (only when ``frames``)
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
from softgrasp_gym.sensors.imu import LAYOUTS

SCHEMA = "primitive_episodes/2"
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
SIGNALS = ("imu", "closure", "effort", "wrist_pos", "wrist_quat")
FIELDS = (*SIGNALS, "label")
#: The free camera of the frames: look-at point (m), distance (m), azimuth and elevation (deg).
CAMERA = ((0.0, 0.13, 0.08), 0.85, 180.0, -30.0)
FRAME_SIZE = (48, 48)  # (height, width) pixels
#: Named input sets of :func:`features`: the signals, in order, concatenated per sample.
INPUT_SETS: dict[str, tuple[str, ...]] = {
    "glove+proprio": SIGNALS,
    "glove+closure": ("imu", "closure"),
    "glove": ("imu",),
}
DEFAULT_INPUTS = "glove+proprio"
DEFAULT_IMU_LAYOUT = "arapi16"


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


def _check_layout(imu_layout: str) -> None:
    if imu_layout not in LAYOUTS:
        raise ValueError(f"unknown imu_layout {imu_layout!r}; expected one of {sorted(LAYOUTS)}")


def _check_steps(max_steps: int) -> None:
    if isinstance(max_steps, bool) or not isinstance(max_steps, int) or not 1 <= max_steps <= MAX_STEPS:
        raise ValueError(f"max_steps must be an int in [1, {MAX_STEPS}], got {max_steps!r}")


def _check_size(frame_size: tuple[int, int]) -> tuple[int, int]:
    size = tuple(frame_size)
    if len(size) != 2 or not all(isinstance(v, int) and not isinstance(v, bool) and 16 <= v <= 256 for v in size):
        raise ValueError(f"frame_size must be (height, width) integers in [16, 256], got {frame_size!r}")
    return size  # type: ignore[return-value]


class FrameCamera:
    """Renders :data:`CAMERA` views of one compiled scene (shadows, reflection, skybox off)."""

    def __init__(self, model: mujoco.MjModel, size: tuple[int, int] = FRAME_SIZE) -> None:
        self.renderer = mujoco.Renderer(model, *size)
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION, mujoco.mjtRndFlag.mjRND_SKYBOX):
            self.renderer._scene.flags[flag] = 0  # the Renderer exposes no setter for its scene flags
        self.camera = mujoco.MjvCamera()
        lookat, self.camera.distance, self.camera.azimuth, self.camera.elevation = CAMERA
        self.camera.lookat[:] = lookat

    def __call__(self, data: mujoco.MjData) -> np.ndarray:
        self.renderer.update_scene(data, camera=self.camera)
        return self.renderer.render().copy()

    def close(self) -> None:
        self.renderer.close()


def run_episode(episode: dict[str, Any], imu_layout: str = DEFAULT_IMU_LAYOUT, frames: bool = False,
                frame_size: tuple[int, int] = FRAME_SIZE, max_steps: int = MAX_STEPS) -> dict[str, np.ndarray]:
    """Play one drawn episode (at most ``max_steps`` steps); its per-sample arrays (the
    reset's sample first), with ``frame`` (T, H, W, 3) uint8 when ``frames``."""
    _check_layout(imu_layout)
    frame_size = _check_size(frame_size)
    _check_steps(max_steps)
    grasp = SCRIPTS[episode["script"]][0]
    env = gym.make("softgrasp/GraspLift-v0", objects=episode["object"], grasp=grasp, imu_layout=imu_layout,
                   max_episode_steps=max_steps)  # fmt: skip
    dt = env.unwrapped.task.control_dt
    if episode["script"] == "grasp":
        policy = ScriptedGrasp("top", dt)
    else:
        duration = TRAVEL[episode["script"]] / episode["speed"]
        push = TablePush(dt, wait=episode["wait"], height=episode["height"], speed=episode["speed"], duration=duration)
        actions = iter(push.actions(MAX_STEPS))
        policy = lambda obs: next(actions)  # noqa: E731
    obs, info = env.reset(seed=episode["env_seed"])
    sim = env.unwrapped.sim
    camera = FrameCamera(sim.model, frame_size) if frames else None
    rows, images = [], []
    try:
        while True:
            rows.append((obs["imu"][-1], obs["closure"][0], obs["effort"][0], obs["wrist_pos"], obs["wrist_quat"],
                         PRIMITIVES.index(info["labels"]["action_primitive"])))
            if camera is not None:
                images.append(camera(sim.data))
            obs, _, terminated, truncated, info = env.step(policy(obs))
            if terminated or truncated:
                break
    finally:
        if camera is not None:
            camera.close()
        env.close()
    columns = list(zip(*rows))
    dtypes = (np.float32,) * 5 + (np.uint8,)
    arrays = {name: np.asarray(col, dtype=dtype) for name, col, dtype in zip(FIELDS, columns, dtypes)}
    if frames:
        arrays["frame"] = np.stack(images)
    return arrays


def generate(path: str | os.PathLike, n_episodes: int, root_seed: int, split: str = "train", *,
             imu_layout: str = DEFAULT_IMU_LAYOUT, frames: bool = False, frame_size: tuple[int, int] = FRAME_SIZE,
             max_steps: int = MAX_STEPS, progress: bool = False) -> pathlib.Path:
    """Write ``n_episodes`` episodes of a split to an HDF5 file (atomically); its path.
    ``max_steps`` below :data:`MAX_STEPS` cuts every episode short (for tests)."""
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r}; expected one of {SPLITS}")
    if isinstance(n_episodes, bool) or not isinstance(n_episodes, int) or n_episodes < 1:
        raise ValueError(f"n_episodes must be a positive int, got {n_episodes!r}")
    if isinstance(root_seed, bool) or not isinstance(root_seed, int) or root_seed < 0:
        raise ValueError(f"root_seed must be a non-negative int, got {root_seed!r}")
    _check_layout(imu_layout)
    if not isinstance(frames, bool):
        raise ValueError(f"frames must be a bool, got {frames!r}")
    frame_size = _check_size(frame_size)
    _check_steps(max_steps)
    seeds = np.random.SeedSequence(root_seed).spawn(n_episodes)
    if progress:
        from tqdm import tqdm

        seeds = tqdm(seeds, desc=f"{split} episodes", unit="ep")
    path = pathlib.Path(path)
    with atomic_path(path) as tmp, h5py.File(tmp, "w", track_order=False) as f:
        f.attrs.update({
            "schema": SCHEMA, "root_seed": root_seed, "split": split, "n_episodes": n_episodes,
            "primitives": json.dumps(PRIMITIVES), "imu_layout": imu_layout, "n_imu": LAYOUTS[imu_layout],
            "imu_channels": "ax ay az gx gy gz", "sample_rate": 70.0, "frames": frames,
            "frame_size": np.asarray(frame_size, dtype=np.int64), "camera": json.dumps(CAMERA), "max_steps": max_steps,
            "package_version": softgrasp_gym.__version__, "mujoco_version": mujoco.__version__,
        })  # fmt: skip
        for i, seed in enumerate(seeds):
            episode = draw_episode(seed, split)
            group = f.create_group(f"episodes/{i:05d}", track_order=False)
            for name, array in run_episode(episode, imu_layout, frames, frame_size, max_steps).items():
                chunks = (min(len(array), 64), *array.shape[1:]) if name == "frame" else True
                group.create_dataset(name, data=array, compression="gzip", chunks=chunks, track_times=False)
            group.attrs.update(episode)
    return path


def load_episodes(path: str | os.PathLike, frames: bool = True) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """The episodes (arrays and attributes) and the root attributes of a file; ``frames=False``
    leaves a frame file's frames on disk. ValueError for another schema."""
    with h5py.File(path, "r") as f:
        schema = f.attrs.get("schema")
        if schema != SCHEMA:
            hint = " (an older primitive_episodes file: regenerate it with generate())" if (
                isinstance(schema, str) and schema.startswith("primitive_episodes/")) else ""
            raise ValueError(f"{path} is not a {SCHEMA} file (schema {schema!r}){hint}")
        meta = dict(f.attrs)
        meta["frames"] = bool(meta["frames"])
        meta["frame_size"] = tuple(int(v) for v in meta["frame_size"])
        names = FIELDS + (("frame",) if meta["frames"] and frames else ())
        episodes = [{**{k: g[k][()] for k in names}, **dict(g.attrs)} for _, g in sorted(f["episodes"].items())]
    return episodes, meta


def features(episode: dict[str, Any], inputs: str = DEFAULT_INPUTS) -> np.ndarray:
    """Per-sample inputs (T, n) float32 of a named input set (:data:`INPUT_SETS`):
    ``glove+proprio`` 6 n_imu + 9 (glove sample, closure, effort, wrist pose), ``glove+closure``
    6 n_imu + 1, ``glove`` 6 n_imu."""
    if inputs not in INPUT_SETS:
        raise ValueError(f"unknown inputs {inputs!r}; expected one of {sorted(INPUT_SETS)}")
    n = len(episode["label"])
    parts = [episode[name].reshape(n, -1) for name in INPUT_SETS[inputs]]
    return np.concatenate(parts, axis=1).astype(np.float32)
