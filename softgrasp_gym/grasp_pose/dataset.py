"""Labelled grasps of Choi et al. 2018's protocol, simulated: every grasp orientation tried on
every object placement, written crash-safely, read back validated, augmented at load time.

**Instances.** A split (``train``: the 10 objects of ``grasp_pose_train``; ``test``: the 10
unseen objects of ``grasp_pose_test``) with ``per_object`` placements per object has
``10 * per_object`` instances; instance ``i`` is object ``i % 10`` (the objects take turns, so
any first ``10 k`` instances cover every object ``k`` times) placed by the env seed
:func:`instance_seed` ``(root_seed, i)`` (yaw uniform, ``GraspPose-v0``'s reset). Each
instance is reset 24 times with that seed (the same placement and voxel grid, checked) and
played once per pose through :class:`~softgrasp_gym.grasp_pose.wrappers.GraspPoseBandit`,
with noise-free IMUs (the glove plays no part in the labels). A pose is labelled successful
when the episode succeeded; a pose whose physics diverged is labelled a failure and flagged in
``errors``. The labels depend only on ``(split, i, root_seed, per_object, hand)``, whatever the
number of workers; re-run the command after a physics change to relabel.

**Crash safety** as :mod:`softgrasp_gym.datasets.generate`: each finished instance is written
atomically to ``OUT.parts/00042.h5``; the parts are consolidated into ``OUT`` atomically at the
end; ``resume`` keeps valid parts, regenerates corrupt ones and refuses parts of another
generation.

**File** (HDF5, :data:`SCHEMA_VERSION`): root attributes ``schema_version``, ``split``,
``hand``, ``imu_layout``, ``root_seed``, ``per_object``, ``objects`` (JSON list), ``directions``,
``wrist_angles`` (JSON), ``package_version``, ``mujoco_version``; datasets ``grids`` ``(N, 32,
32, 32)`` int8 (gzip), ``success`` and ``errors`` ``(N, 6, 4)`` bool, ``reached`` ``(N, 6, 4)``
bool (the pre-grasp reached), ``object`` ``(N,)`` str, ``env_seed`` ``(N,)`` int64,
``n_points`` ``(N,)`` int64, ``mass`` ``(N,)`` float64.

**Samples** (:func:`samples`): the grids the networks see. Per instance, its grid (labels: the
6 directions, a direction being right when any of its wrist angles succeeded, and the top
grasp's 4 wrist angles) and the grid turned for each side direction (labels: that direction's
4 wrist angles only); a mask says which of the 10 outputs a sample labels. The paper's
augmentation: ``mirror`` adds the y-mirrored world (grids mirrored, labels permuted),
``shifts`` 14 translations of every grid (by 1 and 2 voxels along +-x and +-y, 1 voxel along the
4 diagonals, 1 and 2 voxels up): with both, 2 x 15 = 30 grids for each.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import functools
import json
import multiprocessing
import pathlib
import shutil
import time

import h5py
import numpy as np
from tqdm import tqdm

from softgrasp_gym.arguments import SEED_LIMIT
from softgrasp_gym.grasp_pose import poses
from softgrasp_gym.io import atomic_path, check_writable, fsync_dir

SCHEMA_VERSION = 1
SPLITS = {"train": "grasp_pose_train", "test": "grasp_pose_test"}
MAX_PER_OBJECT = 10_000
LIBVER = ("v110", "latest")
HEADER = ("schema_version", "split", "hand", "root_seed", "per_object")
#: the 14 translations of the augmentation (voxels along x, y, z)
SHIFTS = (
    *((s, 0, 0) for s in (-2, -1, 1, 2)),
    *((0, s, 0) for s in (-2, -1, 1, 2)),
    *((sx, sy, 0) for sx in (-1, 1) for sy in (-1, 1)),
    (0, 0, 1),
    (0, 0, 2),
)
N_OUT = len(poses.DIRECTIONS) + len(poses.WRIST_ANGLES)


class GraspDatasetError(ValueError):
    """Bad settings, an output in the way, or an invalid file."""


def split_objects(split: str) -> tuple[str, ...]:
    from softgrasp_gym.models.objects import OBJECT_GROUPS

    if split not in SPLITS:
        raise GraspDatasetError(f"unknown split {split!r}; expected one of {sorted(SPLITS)}")
    return OBJECT_GROUPS[SPLITS[split]]


def instance_seed(root_seed: int, index: int) -> int:
    """The env seed of instance ``index``."""
    seq = np.random.SeedSequence(int(root_seed), spawn_key=(int(index),))
    return int(seq.generate_state(1, dtype=np.uint32)[0])


def hand_layout(hand: str) -> str:
    """The first glove layout of a registered hand (the labels do not depend on it)."""
    from softgrasp_gym.testing import hand_layouts

    return hand_layouts(hand)[0]


def label_instance(split: str, index: int, root_seed: int, per_object: int, hand: str) -> dict:
    """Try the 24 poses on instance ``index``; its grid and labels."""
    import gymnasium as gym

    import softgrasp_gym  # noqa: F401  (registers the tasks)
    from softgrasp_gym.grasp_pose.wrappers import GraspPoseBandit

    objects = split_objects(split)
    name = objects[index % len(objects)]
    seed = instance_seed(root_seed, index)
    env = GraspPoseBandit(gym.make("softgrasp/GraspPose-v0", objects=name, hand=hand, imu_layout=hand_layout(hand),
                                   imu_noise=False))  # fmt: skip
    shape = (len(poses.DIRECTIONS), len(poses.WRIST_ANGLES))
    success, errors, reached = (np.zeros(shape, dtype=bool) for _ in range(3))
    grid = None
    try:
        for action in range(poses.N_POSES):
            obs, info = env.reset(seed=seed)
            if grid is None:
                grid, n_points, mass = obs["voxels"][0], int(info["n_points"]), float(info["mass"])
            elif not np.array_equal(grid, obs["voxels"][0]):
                raise RuntimeError(f"instance {index}: the grid changed between resets with seed {seed}")
            _, _, _, _, info = env.step(action)
            d, w = poses.decode(action)
            success[d, w] = bool(info["is_success"])
            errors[d, w] = "physics_error" in info
            reached[d, w] = bool(info.get("pregrasp_reached"))
    finally:
        env.close()
    return {"grid": grid, "success": success, "errors": errors, "reached": reached, "object": name,
            "env_seed": seed, "n_points": n_points, "mass": mass}  # fmt: skip


def _part_path(parts: pathlib.Path, index: int) -> pathlib.Path:
    return parts / f"{index:05d}.h5"


def _write_part(parts: pathlib.Path, index: int, header: dict, record: dict) -> None:
    with atomic_path(_part_path(parts, index)) as tmp, h5py.File(tmp, "w", libver=LIBVER) as f:
        for key, value in header.items():
            f.attrs[key] = value
        f.attrs["index"] = np.int64(index)
        for key in ("grid", "success", "errors", "reached"):
            f.create_dataset(key, data=record[key])
        for key in ("object", "env_seed", "n_points", "mass"):
            f.attrs[key] = record[key]


def _read_part(path: pathlib.Path, header: dict) -> tuple[str, dict | str]:
    """``("ok", record)``, ``("corrupt", why)`` or ``("foreign", why)``."""
    try:
        with h5py.File(path, "r") as f:
            attrs = {k: _plain(v) for k, v in f.attrs.items()}
            for key, value in header.items():
                if key not in attrs:
                    return "corrupt", f"missing attribute {key!r}"
                if attrs[key] != value:
                    return "foreign", f"{key}={attrs[key]!r}, this run has {value!r}"
            if attrs.get("index") != int(path.stem):
                return "corrupt", f"index {attrs.get('index')!r} in {path.name}"
            record = {key: f[key][()] for key in ("grid", "success", "errors", "reached")}
            record.update({key: attrs[key] for key in ("object", "env_seed", "n_points", "mass")})
    except (OSError, KeyError) as error:
        return "corrupt", str(error)
    return "ok", record


def _plain(value):
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.generic):
        return value.item()
    return value


def _run_one(index, split, root_seed, per_object, hand, parts, header) -> int:
    _write_part(pathlib.Path(parts), index, header, label_instance(split, index, root_seed, per_object, hand))
    return index


@dataclasses.dataclass
class GenerationReport:
    path: pathlib.Path
    n_instances: int
    ran: int
    reused: int
    regenerated: int
    errors: int
    wall_s: float


def generate(split: str, per_object: int, root_seed: int, out, hand: str = "choi4", workers: int = 1,
             resume: bool = False, overwrite: bool = False, progress: bool = True) -> GenerationReport:  # fmt: skip
    """Label every instance of ``split`` into the HDF5 file ``out`` (see the module doc).

    Raises:
        GraspDatasetError: bad settings or an output in the way (before any work), or parts of
            another generation in ``OUT.parts``.
    """
    from softgrasp_gym.models.hands import HANDS

    t0 = time.perf_counter()
    objects = split_objects(split)
    if hand not in HANDS:
        raise GraspDatasetError(f"unknown hand {hand!r}; expected one of {sorted(HANDS)}")
    for name, value, limit in (("per_object", per_object, MAX_PER_OBJECT), ("workers", workers, 1024)):
        if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= limit:
            raise GraspDatasetError(f"{name} must be an integer in [1, {limit}], got {value!r}")
    if isinstance(root_seed, bool) or not isinstance(root_seed, int) or not 0 <= root_seed < SEED_LIMIT:
        raise GraspDatasetError(f"the root seed must be an integer in [0, 2**32), got {root_seed!r}")
    if resume and overwrite:
        raise GraspDatasetError("resume and overwrite are mutually exclusive")
    try:
        out = check_writable(out)
    except ValueError as error:
        raise GraspDatasetError(str(error)) from None
    parts = out.with_name(out.name + ".parts")
    if not (resume or overwrite) and (out.exists() or parts.exists()):
        raise GraspDatasetError(f"{out if out.exists() else parts} already exists; pass --resume or --overwrite")
    header = {"schema_version": SCHEMA_VERSION, "split": split, "hand": hand, "root_seed": root_seed,
              "per_object": per_object}  # fmt: skip
    n = len(objects) * per_object
    if resume and out.exists() and not parts.exists():  # a finished run: check it is this one
        labels = load_labels(out)
        differs = {k: (labels.attrs.get(k), v) for k, v in header.items() if labels.attrs.get(k) != v}
        if differs or len(labels) != n:
            raise GraspDatasetError(f"{out} was made with other settings {differs or {'instances': len(labels)}}; "
                                    "use --overwrite")  # fmt: skip
        return GenerationReport(out, n, 0, n, 0, int(labels.errors.sum()), time.perf_counter() - t0)
    if overwrite and parts.exists():
        shutil.rmtree(parts)
    todo, reused, regenerated = list(range(n)), 0, 0
    if resume and parts.exists():
        todo = []
        for i in range(n):
            path = _part_path(parts, i)
            status, why = _read_part(path, header) if path.exists() else ("missing", None)
            if status == "foreign":
                raise GraspDatasetError(f"{parts} holds parts of another generation ({path.name}: {why}); use --overwrite")
            if status == "ok":
                reused += 1
            else:
                regenerated += status == "corrupt"
                path.unlink(missing_ok=True)
                todo.append(i)
    parts.mkdir(parents=True, exist_ok=True)
    for stray in parts.glob(".*.tmp-*"):
        stray.unlink()
    bar = tqdm(total=len(todo), disable=not progress, desc=f"grasp-pose {split} instances", unit="instance")
    job = functools.partial(_run_one, split=split, root_seed=root_seed, per_object=per_object, hand=hand,
                            parts=str(parts), header=header)  # fmt: skip
    try:
        if workers == 1:
            for i in todo:
                job(i)
                bar.update(1)
        else:
            context = multiprocessing.get_context("spawn")
            with concurrent.futures.ProcessPoolExecutor(min(workers, max(len(todo), 1)), mp_context=context) as pool:
                futures = [pool.submit(job, i) for i in todo]
                for future in concurrent.futures.as_completed(futures):
                    future.result()
                    bar.update(1)
    finally:
        bar.close()
    n_errors = _consolidate(out, parts, header, n, objects, hand)
    shutil.rmtree(parts)
    fsync_dir(out.parent)
    return GenerationReport(out, n, len(todo), reused, regenerated, n_errors, time.perf_counter() - t0)


def _consolidate(out: pathlib.Path, parts: pathlib.Path, header: dict, n: int, objects, hand: str) -> int:
    import mujoco

    import softgrasp_gym

    records = []
    for i in range(n):
        status, record = _read_part(_part_path(parts, i), header)
        if status != "ok":
            raise GraspDatasetError(f"part {i} of {parts} is {status}: {record}")
        records.append(record)
    with atomic_path(out) as tmp, h5py.File(tmp, "w", libver=LIBVER) as f:
        for key, value in header.items():
            f.attrs[key] = value
        f.attrs.update({
            "imu_layout": hand_layout(hand),
            "objects": json.dumps(list(objects)),
            "directions": json.dumps(list(poses.DIRECTIONS)),
            "wrist_angles": json.dumps(list(poses.WRIST_ANGLES)),
            "package_version": softgrasp_gym.__version__,
            "mujoco_version": mujoco.__version__,
        })  # fmt: skip
        f.create_dataset("grids", data=np.stack([r["grid"] for r in records]), compression="gzip", chunks=True)
        for key in ("success", "errors", "reached"):
            f.create_dataset(key, data=np.stack([r[key] for r in records]))
        f.create_dataset("object", data=np.array([r["object"] for r in records], dtype=h5py.string_dtype()))
        f.create_dataset("env_seed", data=np.array([r["env_seed"] for r in records], dtype=np.int64))
        f.create_dataset("n_points", data=np.array([r["n_points"] for r in records], dtype=np.int64))
        f.create_dataset("mass", data=np.array([r["mass"] for r in records], dtype=np.float64))
    return int(sum(r["errors"].sum() for r in records))


@dataclasses.dataclass(frozen=True)
class GraspLabels:
    """A labelled-grasps file in memory (see the module doc for the fields)."""

    grids: np.ndarray
    success: np.ndarray
    errors: np.ndarray
    reached: np.ndarray
    objects: np.ndarray
    env_seed: np.ndarray
    n_points: np.ndarray
    attrs: dict

    def __len__(self) -> int:
        return len(self.grids)

    @property
    def directions(self) -> np.ndarray:
        """``(N, 6)``: a direction is right when any of its wrist angles succeeded."""
        return self.success.any(axis=2)


def load_labels(path) -> GraspLabels:
    """Read and validate a labelled-grasps file; ValueError naming what is wrong."""
    path = pathlib.Path(path)
    try:
        with h5py.File(path, "r") as f:
            attrs = {k: _plain(v) for k, v in f.attrs.items()}
            if attrs.get("schema_version") != SCHEMA_VERSION:
                raise GraspDatasetError(f"{path}: schema_version {attrs.get('schema_version')!r}, expected {SCHEMA_VERSION}")
            data = {k: f[k][()] for k in ("grids", "success", "errors", "reached", "object", "env_seed", "n_points")}
    except OSError as error:
        raise GraspDatasetError(f"{path} is not a readable labelled-grasps file: {error}") from None
    except KeyError as error:
        raise GraspDatasetError(f"{path} is missing {error}") from None
    n = len(data["grids"])
    shapes = {"grids": (n, 32, 32, 32), "success": (n, 6, 4), "errors": (n, 6, 4), "reached": (n, 6, 4)}
    for key, shape in shapes.items():
        if data[key].shape != shape:
            raise GraspDatasetError(f"{path}: {key} has shape {data[key].shape}, expected {shape}")
    if not np.isin(data["grids"], (-1, 1)).all():
        raise GraspDatasetError(f"{path}: grids hold values other than -1 and +1")
    objects = np.array([o.decode() if isinstance(o, bytes) else o for o in data["object"]])
    return GraspLabels(data["grids"], data["success"], data["errors"], data["reached"], objects,
                       data["env_seed"], data["n_points"], attrs)  # fmt: skip


@dataclasses.dataclass(frozen=True)
class Samples:
    """Grids and their 10 labels (6 directions, 4 wrist angles) with the mask of what is labelled.

    ``instance`` is the labelled instance each grid comes from, ``kind`` 0 for an instance's own
    grid (directions and top wrist angles) and ``1..5`` for the grid turned for that direction
    (its wrist angles).
    """

    grids: np.ndarray  # (M, 32, 32, 32) int8
    targets: np.ndarray  # (M, 10) float32
    mask: np.ndarray  # (M, 10) bool
    instance: np.ndarray  # (M,) int64
    kind: np.ndarray  # (M,) int64

    def __len__(self) -> int:
        return len(self.grids)


def _instance_samples(grid: np.ndarray, success: np.ndarray, voxel_size: float):
    """The 6 grids of one instance (own grid, then the side directions turned down) and labels."""
    from softgrasp_gym.sensors.depth import VoxelGrid

    vg = VoxelGrid(grid, np.zeros(3), voxel_size)
    out = []
    for direction in range(len(poses.DIRECTIONS)):
        target = np.zeros(N_OUT, dtype=np.float32)
        mask = np.zeros(N_OUT, dtype=bool)
        target[6:] = success[direction]
        mask[6:] = True
        if direction == 0:
            target[:6] = success.any(axis=1)
            mask[:6] = True
        out.append((poses.direction_grid(vg, direction).grid, target, mask, direction))
    return out


def samples(labels: GraspLabels, mirror: bool = False, shifts: bool = False, voxel_size: float | None = None) -> Samples:
    """The network samples of a file (see the module doc); ``mirror`` adds the mirrored world,
    ``shifts`` the 14 translations of every grid (both: the paper's augmentation)."""
    from softgrasp_gym.sensors.depth import VOXEL_SIZE

    voxel_size = VOXEL_SIZE if voxel_size is None else voxel_size
    grids, targets, masks, instances, kinds = [], [], [], [], []
    mirror_d, mirror_w = np.array(poses.MIRROR_DIRECTION), np.array(poses.MIRROR_WRIST)
    for i, (grid, success) in enumerate(zip(labels.grids, labels.success)):
        worlds = [(grid, success)]
        if mirror:  # the mirrored world: success'[d', w'] = success[d, w]
            mirrored = np.zeros_like(success)
            mirrored[mirror_d[:, None], mirror_w[None, :]] = success
            worlds.append((poses.mirror_grid(grid), mirrored))
        for world_grid, world_success in worlds:
            for g, target, mask, kind in _instance_samples(world_grid, world_success, voxel_size):
                for shift in ((0, 0, 0), *SHIFTS) if shifts else ((0, 0, 0),):
                    grids.append(poses.shift_grid(g, shift) if any(shift) else g)
                    targets.append(target)
                    masks.append(mask)
                    instances.append(i)
                    kinds.append(kind)
    return Samples(np.stack(grids), np.stack(targets), np.stack(masks), np.array(instances), np.array(kinds))
