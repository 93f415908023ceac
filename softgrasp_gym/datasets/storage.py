"""HDF5 storage of labelled IMU datasets: the file layout, part files and the reader.

File layout (``schema_version`` 5; HDF5 file format 1.10 or later)::

    /                           root attributes:
        schema_version          int, 5 (2 added lift_speed; 3: physics v1, weak_ramp, pull_force, pull_delay;
                                4: physics v1 or v2; 5: v1, v2 or v3; the layout unchanged since 3). Files of
                                schemas 3 and 4 are read too.
        physics                 the physics version the trials ran on ("v1": GraspLift-v1, "v2": GraspLift-v2,
                                "v3": GraspLift-v3)
        protocol                "arapi2020" | "averta2021" | "everyday"
        hand                    "softhand" | "rbo" | ...
        imu_layout              "arapi16" | "averta17"
        root_seed               int, the root seed of the trial specs
        n_trials                int, trials requested (stored + skipped)
        sample_rate             float, 70.0 (Hz)
        duration                float, seconds recorded per trial
        package_version         softgrasp-gym version that wrote the file
        mujoco_version          MuJoCo version that simulated it
        channels                "ax ay az gx gy gz" (the last axis of ``imu``)
        skipped_trials          JSON list of {"index", "attempts", "errors"}: trials whose
                                every attempt raised PhysicsError (never silently dropped)
    /trials/00000               one group per stored trial, named by its 5-digit index
        imu          (T, n_imu, 6) float32  glove readings, noise included, SI units (gzip)
        y            (T,)  uint8    Arapi's per-sample failure label (1 from the slip onset)
        phase        (T,)  uint8    index into physics.labels.PHASES
        closure      (T,)  float32  closure encoder
        wrist_pose   (T, 7) float32 position + quaternion (wxyz), world frame
        object_pose  (T, 7) float32 position + quaternion (wxyz), world frame
        time         (T,)  float64  sample times (s)
        attributes: index, protocol, hand, imu_layout, object, grasp, scenario, intent,
            mass (kg), friction, scenario_params (JSON), pull_angles / weak_effort /
            weak_ramp / pull_force / pull_delay / mass_range (JSON, null when unused: the ranges the
            trial's scenario was drawn from), lift_speed (m/s, the scripted lift), env_seed (the seed of the attempt that
            produced the data), spec_env_seed (the trial spec's seed), attempts (1 = first
            try), failed, lift_time, onset_time, drop_time (s, NaN when absent),
            onset_index (-1 when absent), direction, class2, class3 ("" when absent; class3
            is absent for a failure of unknown direction)

A part file (``PATH.parts/00000.h5``, written during generation) holds one trial in a group
``trial`` laid out as above, plus the root attributes ``schema_version``, ``physics``, ``protocol``,
``hand``, ``root_seed``, ``duration`` and ``index`` so a resumed run can check that it belongs to the
same generation; a trial that could not be simulated leaves a part with ``skipped=1`` and
no ``trial`` group.

:func:`load_dataset` reads a file back into memory and validates it: a file that is not
HDF5, truncated or corrupt, of another schema version, or missing a field raises a
``ValueError`` naming the problem.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import pathlib
from typing import Any

import h5py
import numpy as np

from softgrasp_gym.io import atomic_path

SCHEMA_VERSION = 5
#: the schema versions the reader accepts (all share one layout) and the physics versions a file
#: of each can be made on
SCHEMA_PHYSICS = {3: ("v1",), 4: ("v1", "v2"), 5: ("v1", "v2", "v3")}
READABLE_SCHEMAS = tuple(SCHEMA_PHYSICS)
#: HDF5 format bounds: 1.10 features (compact chunk indexes: ~20 kB less per trial)
LIBVER = ("v110", "latest")
SAMPLE_RATE = 70.0
CHANNELS = "ax ay az gx gy gz"

#: dataset name -> (dtype, trailing shape; None = n_imu)
ARRAYS: dict[str, tuple[np.dtype, tuple]] = {
    "imu": (np.dtype(np.float32), (None, 6)),
    "y": (np.dtype(np.uint8), ()),
    "phase": (np.dtype(np.uint8), ()),
    "closure": (np.dtype(np.float32), ()),
    "wrist_pose": (np.dtype(np.float32), (7,)),
    "object_pose": (np.dtype(np.float32), (7,)),
    "time": (np.dtype(np.float64), ()),
}
ROOT_ATTRS = (
    "schema_version", "physics", "protocol", "hand", "imu_layout", "root_seed", "n_trials", "sample_rate",
    "duration", "package_version", "mujoco_version", "channels", "skipped_trials",
)  # fmt: skip
#: trial attribute -> kind ("str", "int", "float", "opt_float", "opt_int", "opt_str", "bool", "json")
TRIAL_ATTRS: dict[str, str] = {
    "index": "int",
    "protocol": "str",
    "hand": "str",
    "imu_layout": "str",
    "object": "str",
    "grasp": "str",
    "scenario": "str",
    "intent": "str",
    "mass": "float",
    "friction": "float",
    "scenario_params": "json",
    "pull_angles": "json",
    "weak_effort": "json",
    "weak_ramp": "json",
    "pull_force": "json",
    "pull_delay": "json",
    "mass_range": "json",
    "lift_speed": "float",
    "env_seed": "int",
    "spec_env_seed": "int",
    "attempts": "int",
    "failed": "bool",
    "lift_time": "opt_float",
    "onset_time": "opt_float",
    "drop_time": "opt_float",
    "onset_index": "opt_int",
    "direction": "opt_str",
    "class2": "str",
    "class3": "opt_str",
}
HEADER_ATTRS = ("schema_version", "physics", "protocol", "hand", "root_seed", "duration")
PART_ATTRS = (*HEADER_ATTRS, "index")


@dataclasses.dataclass
class TrialData:
    """One stored trial: the arrays of :class:`~softgrasp_gym.datasets.trial.TrialRecord`
    plus its metadata (``None`` restored for absent values)."""

    index: int
    imu: np.ndarray
    y: np.ndarray
    phase: np.ndarray
    closure: np.ndarray
    wrist_pose: np.ndarray
    object_pose: np.ndarray
    time: np.ndarray
    meta: dict[str, Any]

    @property
    def class2(self) -> str:
        return self.meta["class2"]

    @property
    def class3(self) -> str | None:
        return self.meta["class3"]

    def sample_index(self, t: float | None) -> int | None:
        """Index of the sample recorded at time ``t`` (s), ``None`` for ``None``."""
        if t is None:
            return None
        return int(min(np.searchsorted(self.time, t - 1e-9), len(self.time) - 1))


@dataclasses.dataclass
class Dataset:
    """A whole dataset in memory: root attributes, trials (by increasing index), skipped."""

    path: pathlib.Path
    attrs: dict[str, Any]
    trials: list[TrialData]
    skipped: list[dict]

    def __len__(self) -> int:
        return len(self.trials)

    def __getitem__(self, i: int) -> TrialData:
        return self.trials[i]

    def __iter__(self):
        return iter(self.trials)

    @property
    def indices(self) -> np.ndarray:
        return np.array([t.index for t in self.trials], dtype=np.int64)

    def trial(self, index: int) -> TrialData:
        """The trial whose protocol index is ``index`` (not its position)."""
        for t in self.trials:
            if t.index == index:
                return t
        skipped = [s["index"] for s in self.skipped]
        why = " (it was skipped: every attempt diverged)" if index in skipped else ""
        raise KeyError(f"trial {index} is not in {self.path}{why}")

    def class_counts(self, which: str = "class3") -> dict[str, int]:
        counts: dict[str, int] = {}
        for t in self.trials:
            key = str(t.meta[which])
            counts[key] = counts.get(key, 0) + 1
        return counts


# --------------------------------------------------------------------------- encoding


def _encode(kind: str, value: Any) -> Any:
    if kind == "json":
        return json.dumps(_jsonable(value), sort_keys=True)
    if kind == "opt_float":
        return float("nan") if value is None else float(value)
    if kind == "opt_int":
        return -1 if value is None else int(value)
    if kind == "opt_str":
        return "" if value is None else str(value)
    if kind == "bool":
        return np.uint8(bool(value))
    if kind == "int":
        return np.int64(value)
    if kind == "float":
        return float(value)
    return str(value)


def _decode(kind: str, value: Any) -> Any:
    if isinstance(value, bytes):
        value = value.decode()
    if kind == "json":
        return json.loads(value)
    if kind == "opt_float":
        return None if math.isnan(float(value)) else float(value)
    if kind == "opt_int":
        return None if int(value) < 0 else int(value)
    if kind == "opt_str":
        return None if str(value) == "" else str(value)
    if kind == "bool":
        return bool(value)
    if kind == "int":
        return int(value)
    if kind == "float":
        return float(value)
    return str(value)


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def record_meta(record, attempts: int, spec_env_seed: int) -> dict[str, Any]:
    """The stored metadata of a :class:`TrialRecord` (decoded form: ``None`` for absent)."""
    meta, labels = record.meta, record.labels
    return {
        "index": meta["index"],
        "protocol": meta["protocol"],
        "hand": meta["hand"],
        "imu_layout": meta["imu_layout"],
        "object": meta["object"],
        "grasp": meta["grasp"],
        "scenario": meta["scenario"],
        "intent": meta["intent"],
        "mass": meta["mass"],
        "friction": meta["friction"],
        "scenario_params": meta["scenario_params"],
        "pull_angles": meta["pull_angles"],
        "weak_effort": meta["weak_effort"],
        "weak_ramp": meta["weak_ramp"],
        "pull_force": meta["pull_force"],
        "pull_delay": meta["pull_delay"],
        "mass_range": meta["mass_range"],
        "lift_speed": meta["lift_speed"],
        "env_seed": meta["env_seed"],
        "spec_env_seed": spec_env_seed,
        "attempts": attempts,
        "failed": labels.failed,
        "lift_time": labels.lift_time,
        "onset_time": labels.onset_time,
        "drop_time": labels.drop_time,
        "onset_index": labels.onset_index,
        "direction": labels.direction,
        "class2": labels.class2,
        "class3": labels.class3,
    }


def write_trial_group(group: h5py.Group, record, meta: dict[str, Any], compression: int = 6) -> None:
    """Write one trial's arrays and attributes into ``group``."""
    for name, (dtype, _) in ARRAYS.items():
        data = np.ascontiguousarray(getattr(record, name), dtype=dtype)
        kwargs = {}
        if name == "imu":
            # quantised noisy IMU words compress best unshuffled, accelerometers and gyros
            # in separate chunks; level 4, not 9: an 11 s averta17 trial (314 kB raw) takes
            # 133 kB in 8 ms of CPU against 129 kB in 63 ms (a tenth of the trial's simulation)
            kwargs = {"compression": "gzip", "compression_opts": 4, "shuffle": False,
                      "chunks": (*data.shape[:2], 3)}  # fmt: skip
        elif data.size > 64:
            kwargs = {"compression": "gzip", "compression_opts": compression, "shuffle": True, "chunks": data.shape}
        group.create_dataset(name, data=data, **kwargs)
    group.attrs.update(encode_meta(meta))


def encode_meta(meta: dict[str, Any]) -> dict[str, Any]:
    """Trial metadata (decoded form) as stored attributes: ``TRIAL_ATTRS`` keys, HDF5 types."""
    return {key: _encode(kind, meta[key]) for key, kind in TRIAL_ATTRS.items()}


# --------------------------------------------------------------------------- part files


def part_path(parts_dir: pathlib.Path, index: int) -> pathlib.Path:
    return parts_dir / f"{index:05d}.h5"


def write_part(
    parts_dir: pathlib.Path,
    index: int,
    header: dict[str, Any],
    record=None,
    meta: dict[str, Any] | None = None,
    skipped: dict | None = None,
) -> pathlib.Path:
    """Atomically write the part file of trial ``index`` (a record, or a skip entry)."""
    final = part_path(parts_dir, index)
    with atomic_path(final) as tmp, h5py.File(tmp, "w", libver=LIBVER) as f:
        for key in HEADER_ATTRS:
            f.attrs[key] = header[key]
        f.attrs["index"] = np.int64(index)
        if skipped is not None:
            f.attrs["skipped"] = np.uint8(1)
            f.attrs["skip"] = json.dumps(_jsonable(skipped))
        else:
            f.attrs["skipped"] = np.uint8(0)
            write_trial_group(f.create_group("trial"), record, meta)
    return final


def read_part_status(path: pathlib.Path, header: dict[str, Any]) -> tuple[str, Any]:
    """Check a part file: ``("ok", None)``, ``("skipped", entry)``, ``("corrupt", why)`` or
    ``("foreign", why)`` (a valid part of another generation)."""
    try:
        with h5py.File(path, "r") as f:
            attrs = {k: _plain(v) for k, v in f.attrs.items()}
            missing = [k for k in PART_ATTRS if k not in attrs]
            if missing:
                return "corrupt", f"missing part attributes {missing}"
            for key in HEADER_ATTRS:
                if attrs[key] != header[key]:
                    return "foreign", f"{key}={attrs[key]!r}, this run has {header[key]!r}"
            expected_index = int(path.stem)
            if attrs["index"] != expected_index:
                return "corrupt", f"index attribute {attrs['index']} != file name {expected_index}"
            if attrs.get("skipped"):
                return "skipped", json.loads(attrs["skip"])
            if "trial" not in f:
                return "corrupt", "no 'trial' group"
            _read_trial(f["trial"], f"{path}:trial", n_imu=None)
    except ValueError as error:
        return "corrupt", str(error)
    except (OSError, KeyError, RuntimeError) as error:
        return "corrupt", f"unreadable ({error})"
    return "ok", None


def _plain(value: Any) -> Any:
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.generic):
        return value.item()
    return value


# --------------------------------------------------------------------------- reader


def _read_trial(group: h5py.Group, where: str, n_imu: int | None) -> TrialData:
    arrays = {}
    length = None
    for name, (dtype, tail) in ARRAYS.items():
        if name not in group:
            raise ValueError(f"{where}: missing dataset {name!r}")
        ds = group[name]
        if not isinstance(ds, h5py.Dataset):
            raise ValueError(f"{where}: {name!r} is not a dataset")
        if ds.dtype != dtype:
            raise ValueError(f"{where}/{name}: dtype {ds.dtype}, expected {dtype}")
        shape = ds.shape
        tail = tuple(n_imu if (d is None and n_imu is not None) else d for d in tail)
        if len(shape) != 1 + len(tail) or any(d is not None and s != d for s, d in zip(shape[1:], tail)):
            expected = ", ".join(["T", *map(str, tail)])
            raise ValueError(f"{where}/{name}: shape {shape}, expected ({expected})")
        if length is None:
            length = shape[0]
        elif shape[0] != length:
            raise ValueError(f"{where}/{name}: {shape[0]} samples, 'imu' has {length}")
        try:
            arrays[name] = ds[()]
        except (OSError, RuntimeError) as error:
            raise ValueError(f"{where}/{name}: data unreadable, file truncated or corrupt ({error})") from None
    if length == 0:
        raise ValueError(f"{where}: empty trial")
    meta = {}
    for key, kind in TRIAL_ATTRS.items():
        if key not in group.attrs:
            raise ValueError(f"{where}: missing attribute {key!r}")
        try:
            meta[key] = _decode(kind, group.attrs[key])
        except (TypeError, ValueError) as error:
            raise ValueError(f"{where}: attribute {key!r} malformed ({error})") from None
    return TrialData(index=meta["index"], meta=meta, **arrays)


def load_dataset(path: str | os.PathLike) -> Dataset:
    """Read and validate a dataset file.

    Raises:
        ValueError: the file is missing, not HDF5, truncated or corrupt, of an unsupported
            schema version, or lacks a required attribute, dataset or trial (the message
            names which).
    """
    path = pathlib.Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: no such dataset file")
    try:
        f = h5py.File(path, "r")
    except OSError as error:
        raise ValueError(f"{path}: not a readable HDF5 file (truncated or corrupt?): {error}") from None
    try:
        with f:
            return _read_dataset(f, path)
    except (OSError, RuntimeError, KeyError) as error:
        raise ValueError(f"{path}: file truncated or corrupt ({error})") from None


def _read_dataset(f: h5py.File, path: pathlib.Path) -> Dataset:
    attrs = {k: _plain(v) for k, v in f.attrs.items()}
    if "schema_version" not in attrs:
        raise ValueError(f"{path}: missing root attribute 'schema_version' (not a softgrasp dataset?)")
    if attrs["schema_version"] not in READABLE_SCHEMAS:
        raise ValueError(
            f"{path}: schema_version {attrs['schema_version']} is not supported (this reader reads {READABLE_SCHEMAS})"
        )
    missing = [k for k in ROOT_ATTRS if k not in attrs]
    if missing:
        raise ValueError(f"{path}: missing root attribute(s) {missing}")
    physics = SCHEMA_PHYSICS[attrs["schema_version"]]
    if attrs["physics"] not in physics:
        raise ValueError(f"{path}: physics {attrs['physics']!r}, a schema {attrs['schema_version']} file is made on {physics}")
    if attrs["channels"] != CHANNELS:
        raise ValueError(f"{path}: channels {attrs['channels']!r}, expected {CHANNELS!r}")
    try:
        skipped = json.loads(attrs["skipped_trials"])
    except (TypeError, ValueError):
        raise ValueError(f"{path}: root attribute 'skipped_trials' is not JSON") from None
    attrs["skipped_trials"] = skipped
    if "trials" not in f or not isinstance(f["trials"], h5py.Group):
        raise ValueError(f"{path}: missing group 'trials'")
    trials = []
    n_imu = None
    for name in sorted(f["trials"]):
        trial = _read_trial(f["trials"][name], f"{path}:trials/{name}", n_imu)
        n_imu = trial.imu.shape[1]
        if name != f"{trial.index:05d}":
            raise ValueError(f"{path}:trials/{name}: index attribute {trial.index} does not match its name")
        trials.append(trial)
    n_trials = int(attrs["n_trials"])
    stored = {t.index for t in trials}
    skipped_idx = {int(s["index"]) for s in skipped}
    expected = set(range(n_trials))
    if stored & skipped_idx:
        raise ValueError(f"{path}: trials {sorted(stored & skipped_idx)} are both stored and skipped")
    if stored | skipped_idx != expected:
        lost = sorted(expected - stored - skipped_idx)
        extra = sorted((stored | skipped_idx) - expected)
        raise ValueError(f"{path}: n_trials={n_trials} but trials {lost[:10]} missing / {extra[:10]} unexpected")
    return Dataset(path=path, attrs=attrs, trials=trials, skipped=skipped)


# --------------------------------------------------------------------------- merging


def merge_datasets(paths: list[str | os.PathLike], out: str | os.PathLike) -> pathlib.Path:
    """Write the trials of several files of one protocol and glove (e.g. one per hand: paper
    1's "mixed" column) into one file, atomically.

    Trials are renumbered in order (file by file, by index), each keeping its attributes
    (its ``hand`` among them); skipped trials follow the stored ones. The root attributes
    are the files' shared ones, ``hand`` joins the hands (``"softhand+rbo"``), ``root_seed``
    is -1 and ``sources`` (JSON) lists each file's path, hand, root seed and trial count.

    Raises:
        ValueError: fewer than two files, an invalid file, or files that differ in protocol,
            glove, physics, duration or sample rate.
    """
    if len(paths) < 2:
        raise ValueError(f"merging needs at least two files, got {len(paths)}")
    datasets = [load_dataset(p) for p in paths]
    first = datasets[0].attrs
    for ds in datasets[1:]:
        for key in ("schema_version", "physics", "protocol", "imu_layout", "sample_rate", "duration"):
            if ds.attrs[key] != first[key]:
                raise ValueError(f"{ds.path}: {key}={ds.attrs[key]!r}, {datasets[0].path} has {first[key]!r}")
    hands = list(dict.fromkeys(ds.attrs["hand"] for ds in datasets))
    sources = [{"path": str(ds.path), "hand": ds.attrs["hand"], "root_seed": int(ds.attrs["root_seed"]),
                "n_trials": int(ds.attrs["n_trials"])} for ds in datasets]  # fmt: skip
    stored = [(ds, t.index) for ds in datasets for t in ds]
    skipped = [{**s, "source": str(ds.path)} for ds in datasets for s in ds.skipped]
    out = pathlib.Path(out)
    with atomic_path(out) as tmp, h5py.File(tmp, "w", libver=LIBVER) as f:
        trials = f.create_group("trials")
        for new, (ds, old) in enumerate(stored):
            with h5py.File(ds.path, "r") as source:
                source.copy(source["trials"][f"{old:05d}"], trials, name=f"{new:05d}")
            trials[f"{new:05d}"].attrs["index"] = np.int64(new)
        for new, entry in enumerate(skipped, start=len(stored)):
            entry["index"] = new
        root = {key: first[key] for key in ROOT_ATTRS if key not in ("hand", "root_seed", "n_trials", "skipped_trials")}
        root.update(hand="+".join(hands), root_seed=np.int64(-1), n_trials=np.int64(len(stored) + len(skipped)),
                    skipped_trials=json.dumps(_jsonable(skipped)), sources=json.dumps(sources))  # fmt: skip
        for key, value in root.items():
            f.attrs[key] = value
    return out
