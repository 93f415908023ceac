"""Generate a labelled dataset: run trials ``0..N-1`` of a protocol in parallel, crash-safely.

Each trial ``i`` is :func:`~softgrasp_gym.datasets.protocols.trial_spec` ``(protocol, i,
root_seed, hand)``; the data of a trial depend only on its spec, so the same root seed gives
the same file whatever the number of workers. A trial whose simulation raises
:class:`~softgrasp_gym.sim.PhysicsError` is retried with the env seeds
:func:`attempt_seed` ``(spec.env_seed, k)``, ``k = 1, 2`` (3 attempts in all, recorded in the
trial's ``attempts`` attribute); when every attempt fails the trial is listed in the file's
``skipped_trials`` attribute.

Crash safety: every finished trial is written atomically (temporary name, fsync,
``os.replace``) as its own part file in ``PATH.parts/``; at the end the parts are copied
into a temporary file that replaces ``PATH`` atomically, and the parts folder is removed.
A killed run leaves only complete parts (and stray temporaries, deleted on resume);
``resume=True`` validates each part, keeps the good ones, regenerates corrupt ones and
runs the rest, so the final file equals that of an uninterrupted run.

``backend="ray"`` runs the trials as Ray tasks (:mod:`softgrasp_gym.parallel`, the ``ray``
extra) instead of the local process pool; each task is the same :func:`run_index`, so the
parts, the file and the resume are the same.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import json
import multiprocessing
import os
import pathlib
import shutil
import time

import h5py
import numpy as np
from tqdm import tqdm

from softgrasp_gym.arguments import SEED_LIMIT
from softgrasp_gym.datasets.protocols import (
    DEFAULT_PHYSICS,
    LAYOUT,
    PROTOCOLS,
    check_duration,
    check_physics,
    check_protocol,
    trial_duration,
    trial_spec,
)
from softgrasp_gym.datasets import storage
from softgrasp_gym.io import atomic_path, check_writable, fsync_dir
from softgrasp_gym.models.hands import HANDS
from softgrasp_gym.parallel import check_backend, run_tasks

MAX_ATTEMPTS = 3


class GenerationError(ValueError):
    """Bad generation settings or an output that is in the way (raised before any work)."""


@dataclasses.dataclass
class GenerationReport:
    path: pathlib.Path
    n_trials: int
    stored: int
    skipped: list[dict]
    reused_parts: int
    regenerated_parts: int
    ran: int
    retried: int
    wall_s: float
    already_complete: bool = False


def attempt_seed(env_seed: int, attempt: int) -> int:
    """The env seed of retry ``attempt`` (0: the spec's own seed)."""
    if attempt == 0:
        return int(env_seed)
    seq = np.random.SeedSequence(int(env_seed), spawn_key=(attempt,))
    return int(seq.generate_state(1, dtype=np.uint32)[0])


def parts_dir_for(out: pathlib.Path) -> pathlib.Path:
    return out.with_name(out.name + ".parts")


def check_settings(protocol: str, n: int, root_seed: int, hand: str, workers: int = 1,
                   physics: str = DEFAULT_PHYSICS) -> None:  # fmt: skip
    """Validate the scalar settings (cheap; raises GenerationError)."""
    try:
        check_protocol(protocol)
        check_physics(physics)
    except ValueError as error:
        raise GenerationError(str(error)) from None
    if hand not in HANDS:
        raise GenerationError(f"unknown hand {hand!r}; expected one of {sorted(HANDS)}")
    if not _is_int(n) or n <= 0:
        raise GenerationError(f"the number of trials must be a positive integer, got {n!r}")
    if not _is_int(root_seed) or not 0 <= root_seed < SEED_LIMIT:
        raise GenerationError(f"the root seed must be an integer in [0, 2**32), got {root_seed!r}")
    if not _is_int(workers) or workers < 1:
        raise GenerationError(f"workers must be >= 1, got {workers!r}")


def _is_int(value) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


def check_buildable(protocol: str, hand: str, root_seed: int = 0, physics: str = DEFAULT_PHYSICS) -> None:
    """Fail early when ``hand`` cannot run ``protocol`` (e.g. ``rbo`` has no ``averta17``
    glove) or the protocol's objects are missing: builds the env of trial 0 once."""
    from softgrasp_gym.datasets.trial import make_trial_env

    try:
        spec = trial_spec(protocol, 0, root_seed, hand)
    except KeyError as error:
        raise GenerationError(
            f"protocol {protocol!r} needs the object group {error.args[0]!r}, which this version of "
            "softgrasp_gym.models.objects does not define"
        ) from None
    try:
        env = make_trial_env(spec, physics)
    except ValueError as error:
        raise GenerationError(
            f"hand {hand!r} cannot run protocol {protocol!r} (IMU layout {LAYOUT[protocol]!r}): {error}"
        ) from None
    env.close()


def _header(protocol: str, hand: str, root_seed: int, duration: float, physics: str) -> dict:
    return {
        "schema_version": storage.SCHEMA_VERSION,
        "physics": physics,
        "protocol": protocol,
        "hand": hand,
        "root_seed": int(root_seed),
        "duration": float(duration),
    }


def run_index(protocol: str, index: int, root_seed: int, hand: str, parts_dir: str, duration: float,
              physics: str = DEFAULT_PHYSICS, max_attempts: int = MAX_ATTEMPTS) -> tuple[int, str, int]:  # fmt: skip
    """Simulate trial ``index`` on ``physics`` (with retries) and write its part; returns
    (index, status, attempts)."""
    from softgrasp_gym.datasets.trial import run_trial
    from softgrasp_gym.sim import PhysicsError

    parts = pathlib.Path(parts_dir)
    header = _header(protocol, hand, root_seed, duration, physics)
    spec = trial_spec(protocol, index, root_seed, hand)
    errors = []
    for attempt in range(max_attempts):
        seed = attempt_seed(spec.env_seed, attempt)
        try:
            record = run_trial(dataclasses.replace(spec, env_seed=seed), duration, physics)
        except PhysicsError as error:
            errors.append({"env_seed": seed, "error": str(error)})
            continue
        meta = storage.record_meta(record, attempts=attempt + 1, spec_env_seed=spec.env_seed)
        storage.write_part(parts, index, header, record=record, meta=meta)
        return index, "ok", attempt + 1
    entry = {"index": index, "attempts": max_attempts, "errors": errors}
    storage.write_part(parts, index, header, skipped=entry)
    return index, "skipped", max_attempts


def _matches(path: pathlib.Path, header: dict, n: int) -> str | None:
    """Why the existing complete file at ``path`` differs from these settings (None: same)."""
    try:
        with h5py.File(path, "r") as f:
            attrs = {k: storage._plain(v) for k, v in f.attrs.items()}
    except OSError as error:
        return f"unreadable ({error})"
    want = {**header, "n_trials": n}
    for key, value in want.items():
        if attrs.get(key) != value:
            return f"{key}={attrs.get(key)!r}, this run has {value!r}"
    return None


def generate(
    protocol: str,
    n: int,
    root_seed: int,
    hand: str,
    out: str | os.PathLike,
    workers: int = 1,
    resume: bool = False,
    overwrite: bool = False,
    progress: bool = True,
    duration: float | None = None,
    backend: str = "local",
    address: str | None = None,
    physics: str = DEFAULT_PHYSICS,
) -> GenerationReport:
    """Generate trials ``0..n-1`` of ``protocol`` on ``physics`` into the HDF5 file ``out``,
    each ``duration`` seconds long (default: the protocol's), on ``workers`` local processes
    or, with ``backend="ray"``, on the Ray cluster at ``address`` (None: a new local instance).

    Raises:
        GenerationError: bad settings, ``out`` (or its parts folder) exists without
            ``resume``/``overwrite``, the hand cannot run the protocol, or the parts folder
            holds parts of another generation; nothing is written in these cases.
    """
    t0 = time.perf_counter()
    check_settings(protocol, n, root_seed, hand, workers, physics)
    try:
        check_backend(backend, workers, address)
    except ValueError as error:
        raise GenerationError(str(error)) from None
    if resume and overwrite:
        raise GenerationError("resume and overwrite are mutually exclusive")
    try:
        duration = trial_duration(protocol) if duration is None else check_duration(duration)
        out = check_writable(out)
    except ValueError as error:  # softgrasp_gym.io.OutputError is one
        raise GenerationError(str(error)) from None
    parts = parts_dir_for(out)
    if not (resume or overwrite) and (out.exists() or parts.exists()):
        what = out if out.exists() else parts
        raise GenerationError(f"{what} already exists; pass --resume to continue it or --overwrite to replace it")
    check_buildable(protocol, hand, root_seed, physics)
    header = _header(protocol, hand, root_seed, duration, physics)
    if resume and out.exists() and not parts.exists():
        why = _matches(out, header, n)
        if why is not None:
            raise GenerationError(f"{out} exists and was made with other settings ({why}); use --overwrite")
        try:
            storage.load_dataset(out)
        except ValueError as error:
            raise GenerationError(f"{out} exists but is not a valid dataset ({error}); use --overwrite") from None
        return GenerationReport(out, n, 0, [], 0, 0, 0, 0, time.perf_counter() - t0, already_complete=True)

    todo, reused, regenerated = _scan_parts(parts, header, n, resume)
    out.parent.mkdir(parents=True, exist_ok=True)
    if overwrite and parts.exists():
        shutil.rmtree(parts)
    parts.mkdir(exist_ok=True)
    for stray in [*parts.glob(".*.tmp-*"), *out.parent.glob(f".{out.name}.tmp-*")]:
        stray.unlink()  # temporaries of a killed run (parts, or the consolidated file)

    if backend == "ray":
        calls = [(protocol, i, root_seed, hand, str(parts.resolve()), duration, physics) for i in todo]
        tasks = run_tasks(run_index, calls, backend="ray", address=address, progress=progress,
                          desc=f"{protocol} trials", unit="trial")
        statuses = {index: (status, attempts) for _, (index, status, attempts) in tasks}
    else:
        statuses = _run(protocol, todo, root_seed, hand, parts, duration, physics, workers, progress)
    skipped, stored = _consolidate(out, parts, header, n)
    shutil.rmtree(parts)
    fsync_dir(out.parent)
    retried = sum(1 for status, attempts in statuses.values() if status == "ok" and attempts > 1)
    return GenerationReport(out, n, stored, skipped, reused, regenerated, len(todo), retried,
                            time.perf_counter() - t0)  # fmt: skip


def _scan_parts(parts: pathlib.Path, header: dict, n: int, resume: bool) -> tuple[list[int], int, int]:
    """Indices still to run; deletes corrupt parts (resume only, after checking them all)."""
    if not (resume and parts.exists()):
        return list(range(n)), 0, 0
    todo, corrupt, reused = [], [], 0
    for i in range(n):
        path = storage.part_path(parts, i)
        if not path.exists():
            todo.append(i)
            continue
        status, why = storage.read_part_status(path, header)
        if status == "foreign":
            raise GenerationError(
                f"{parts} holds parts of another generation ({path.name}: {why}); use --overwrite"
            )
        if status == "corrupt":
            corrupt.append(path)
            todo.append(i)
        else:
            reused += 1
    for path in corrupt:
        path.unlink()
    return todo, reused, len(corrupt)


def _run(protocol, todo, root_seed, hand, parts, duration, physics, workers, progress) -> dict[int, tuple[str, int]]:
    statuses: dict[int, tuple[str, int]] = {}
    bar = tqdm(total=len(todo), disable=not progress, desc=f"{protocol} trials", unit="trial")
    try:
        if workers == 1 or len(todo) <= 1:
            for i in todo:
                index, status, attempts = run_index(protocol, i, root_seed, hand, str(parts), duration, physics)
                statuses[index] = (status, attempts)
                bar.update(1)
            return statuses
        context = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(min(workers, len(todo)), mp_context=context) as pool:
            futures = [pool.submit(run_index, protocol, i, root_seed, hand, str(parts), duration, physics)
                       for i in todo]  # fmt: skip
            try:
                for future in concurrent.futures.as_completed(futures):
                    index, status, attempts = future.result()
                    statuses[index] = (status, attempts)
                    bar.update(1)
            except BaseException:
                for future in futures:
                    future.cancel()
                raise
        return statuses
    finally:
        bar.close()


def _consolidate(out: pathlib.Path, parts: pathlib.Path, header: dict, n: int) -> tuple[list[dict], int]:
    """Copy every part into a temporary file that then atomically replaces ``out``."""
    import mujoco

    import softgrasp_gym

    skipped: list[dict] = []
    stored = 0
    imu_layout = None
    with atomic_path(out) as tmp, h5py.File(tmp, "w", libver=storage.LIBVER) as f:
        trials = f.create_group("trials")
        for i in range(n):
            path = storage.part_path(parts, i)
            with h5py.File(path, "r") as part:
                if part.attrs.get("skipped"):
                    skipped.append(json.loads(storage._plain(part.attrs["skip"])))
                    continue
                imu_layout = storage._plain(part["trial"].attrs["imu_layout"])
                part.copy(part["trial"], trials, name=f"{i:05d}")
                stored += 1
        root = {
            **header,
            "imu_layout": imu_layout if imu_layout is not None else LAYOUT[header["protocol"]],
            "n_trials": np.int64(n),
            "sample_rate": storage.SAMPLE_RATE,
            "package_version": softgrasp_gym.__version__,
            "mujoco_version": mujoco.__version__,
            "channels": storage.CHANNELS,
            "skipped_trials": json.dumps(skipped),
        }
        for key, value in root.items():
            f.attrs[key] = value
    return skipped, stored


__all__ = ["GenerationError", "GenerationReport", "MAX_ATTEMPTS", "PROTOCOLS", "attempt_seed", "generate"]
