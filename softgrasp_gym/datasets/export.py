"""Export a dataset file to Minari, the offline-RL community's format (``softgrasp dataset export``).

Needs the ``datasets`` extra (``minari[hdf5]``). One Minari episode per stored trial, in
trial order (skipped trials have none):

- ``observations``: a ``Dict`` with the keys and bounds of the GraspLift observation at
  ``imu_window=1``: ``imu`` ``(1, n_imu, 6)`` (the glove as recorded, noise included),
  ``closure`` ``(1,)``, ``wrist_pos`` ``(3,)`` and ``wrist_quat`` ``(4,)`` (wxyz). The
  env's ``effort`` is not recorded in the files.
- ``actions``: the scripted controller's commands (wrist velocity and closure, ``(7,)``).
  The files do not store them; they are replayed exactly, since the controller is
  feed-forward (:func:`~softgrasp_gym.datasets.trial.scripted_controller`: its ``k``-th
  command depends only on the trial's grasp, lift speed and ``k``).
- The reset observation is not recorded, so an episode starts at the first sample (after
  the first command): ``T`` samples give ``T - 1`` steps.
- ``rewards`` are 0: the trials define no reward (the labels are the targets).
  ``terminations`` are all false; ``truncations`` true at the last step (a trial is a
  fixed-length recording).
- ``infos`` (one entry per observation): ``time`` (s), ``y`` (Arapi's per-sample failure
  label), ``phase`` (index into :data:`~softgrasp_gym.physics.labels.PHASES`),
  ``object_pose`` ``(7,)`` (privileged).
- Episode metadata (``dataset.storage.get_episode_metadata``): every trial attribute of
  the HDF5 file (object, scenario, mass, class2, class3, onset and drop times, ...), encoded
  as there (``NaN`` / ``-1`` / ``""`` when absent, JSON for dicts); the episode ``seed`` is
  the trial's env seed. The dataset metadata's ``softgrasp`` key holds the file's root
  attributes.

The dataset is built in a hidden temporary folder beside its final place and renamed into
place when complete.
"""

from __future__ import annotations

import dataclasses
import os
import pathlib
from typing import Any

import gymnasium as gym
import numpy as np

from softgrasp_gym.datasets.protocols import TRIAL_ENVS
from softgrasp_gym.datasets.storage import Dataset, encode_meta, load_dataset
from softgrasp_gym.datasets.trial import scripted_controller
from softgrasp_gym.io import atomic_directory, check_writable
from softgrasp_gym.physics.labels import PHASES

OBSERVATION_KEYS = ("imu", "closure", "wrist_pos", "wrist_quat")


def minari_root(root: str | os.PathLike | None = None) -> pathlib.Path:
    """The Minari datasets folder: ``root``, else ``$MINARI_DATASETS_PATH``, else
    ``~/.minari/datasets`` (where :func:`minari.load_dataset` looks)."""
    if root is not None:
        return pathlib.Path(root)
    env = os.environ.get("MINARI_DATASETS_PATH")
    return pathlib.Path(env) if env else pathlib.Path.home() / ".minari" / "datasets"


def check_dataset_id(dataset_id: str) -> str:
    """``dataset_id`` if it is a Minari id, ``[namespace/]name-vN``; else a ``ValueError``."""
    from minari.dataset.minari_dataset import parse_dataset_id

    try:
        parse_dataset_id(dataset_id)
    except (TypeError, ValueError):
        raise ValueError(
            f"{dataset_id!r} is not a Minari dataset id; expected [namespace/]name-vN, e.g. softgrasp/averta2021-v0"
        ) from None
    return dataset_id


def _minari():
    try:
        import minari
    except ImportError:
        raise ValueError("the Minari export needs the datasets extra: pip install 'softgrasp-gym[datasets]'") from None
    return minari


def export_minari(data: str | os.PathLike | Dataset, dataset_id: str,
                  root: str | os.PathLike | None = None) -> pathlib.Path:  # fmt: skip
    """Write the dataset file ``data`` as the Minari dataset ``dataset_id`` under ``root``
    (see :func:`minari_root`); returns its folder.

    Raises:
        ValueError: minari is not installed, a bad id, an invalid dataset file, or an
            output that exists or cannot be written (checked before any work).
    """
    _minari()
    check_dataset_id(dataset_id)
    out = minari_root(root) / dataset_id
    if out.exists():
        raise ValueError(f"Minari dataset {dataset_id!r} already exists at {out}; choose another id or version")
    check_writable(out, directory=True)
    dataset = data if isinstance(data, Dataset) else load_dataset(data)
    if not len(dataset) or min(len(t.time) for t in dataset) < 2:
        raise ValueError(f"{dataset.path}: every exported trial needs 2 samples or more (one step), and one trial at least")

    from minari.dataset.minari_storage import MinariStorage

    attrs = dataset.attrs
    env_id = TRIAL_ENVS[attrs["physics"]]  # the env the trials ran on: recover_environment() gives it
    env = gym.make(env_id, hand=attrs["hand"], imu_layout=attrs["imu_layout"], imu_window=1)
    try:
        observation_space = gym.spaces.Dict({k: env.observation_space[k] for k in OBSERVATION_KEYS})
        action_space, dt = env.action_space, env.unwrapped.dt
    finally:
        env.close()
    env_spec = dataclasses.replace(
        gym.spec(env_id), max_episode_steps=None,
        kwargs={"hand": attrs["hand"], "imu_layout": attrs["imu_layout"], "imu_window": 1},
    )  # fmt: skip
    with atomic_directory(out) as tmp:
        storage = MinariStorage.new(tmp / "data", observation_space, action_space, env_spec, data_format="hdf5")
        storage.update_metadata(_metadata(dataset, dataset_id))
        storage.update_episodes(_episode(trial, observation_space, dt) for trial in dataset)
        storage.update_episode_metadata(encode_meta(trial.meta) for trial in dataset)
    return out


def _episode(trial, space: gym.spaces.Dict, dt: float):
    from minari.data_collector import EpisodeBuffer

    n = len(trial.time)
    controller = scripted_controller(trial.meta["grasp"], trial.meta["lift_speed"], dt)
    actions = np.stack([controller({}) for _ in range(n)])
    wrist = trial.wrist_pose
    observations = {
        "imu": trial.imu[:, None],
        "closure": trial.closure[:, None],
        "wrist_pos": np.clip(wrist[:, :3], space["wrist_pos"].low, space["wrist_pos"].high),
        "wrist_quat": np.ascontiguousarray(wrist[:, 3:]),
    }
    truncations = np.zeros(n - 1, dtype=bool)
    truncations[-1:] = True
    return EpisodeBuffer(
        seed=int(trial.meta["env_seed"]),
        observations=observations,
        actions=actions[1:],  # sample k follows command k; the reset observation is not stored
        rewards=np.zeros(n - 1),
        terminations=np.zeros(n - 1, dtype=bool),
        truncations=truncations,
        infos={"time": trial.time, "y": trial.y, "phase": trial.phase, "object_pose": trial.object_pose},
    )


def _metadata(dataset: Dataset, dataset_id: str) -> dict[str, Any]:
    import mujoco
    from minari import __version__ as minari_version

    import softgrasp_gym

    attrs = dataset.attrs
    return {
        "dataset_id": dataset_id,
        "minari_version": minari_version,
        "algorithm_name": "softgrasp_gym scripted grasp (approach, close, slow lift; feed-forward)",
        "author": {"softgrasp-gym"},
        "description": (
            f"softgrasp-gym {attrs['protocol']} protocol, {attrs['hand']} hand, {attrs['imu_layout']} IMU glove, "
            f"root seed {attrs['root_seed']}: {len(dataset)} simulated grasp trials at {attrs['sample_rate']} Hz "
            f"({len(dataset.skipped)} skipped). Observations: glove IMUs, closure, wrist pose; actions: the "
            "scripted controller's commands; rewards: 0 (labelled trials, no reward); infos: time, y (per-sample "
            f"failure label), phase (index into {list(PHASES)}), object_pose; episode metadata: the trial's "
            "labels and parameters. See softgrasp_gym/datasets/export.py."
        ),
        "requirements": [f"softgrasp-gym=={softgrasp_gym.__version__}", f"mujoco=={mujoco.__version__}"],
        "softgrasp": {**attrs, "source": dataset.path.name},
    }


__all__ = ["OBSERVATION_KEYS", "check_dataset_id", "export_minari", "minari_root"]
