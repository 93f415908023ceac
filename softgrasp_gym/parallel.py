"""Where embarrassingly parallel work runs: a local process pool or a Ray cluster.

:func:`run_tasks` runs ``fn(*args)`` for every ``args`` of a list and yields ``(position,
result)`` as each call finishes, behind one progress bar; dataset generation (trials),
leaderboard runs (episode chunks) and multi-seed training (seeds) use it. Each call must
depend only on its arguments, so every backend and worker count give the same results.

* ``"local"`` (default): ``workers`` spawned processes (``concurrent.futures``), or this
  process when ``workers`` is 1.
* ``"ray"`` (the ``ray`` extra): one Ray task per call, one CPU each, so the cluster's CPUs set
  the parallelism. It joins the running Ray instance if the process already called
  ``ray.init``, else ``ray.init(address=address)`` (``None``: a new local instance;
  ``"auto"`` or ``"HOST:PORT"``: a cluster) and shuts it down at the end. Workers import
  ``softgrasp_gym`` by name, so every node needs the package installed, and outputs written by
  the workers (dataset parts, training runs) need a folder every node sees.

A failed call cancels the calls not yet finished and re-raises its error; results of the
finished ones have been yielded already (the callers write them crash-safely and resume).
Local workers exit within :data:`PARENT_POLL` seconds of their parent's death (a killed
``softgrasp leaderboard run`` leaves no orphan processes computing on).
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any

BACKENDS = ("local", "ray")
PARENT_POLL = 1.0  # s between a local worker's checks that its parent still lives


def check_backend(backend: str, workers: int = 1, address: str | None = None) -> None:
    """Validate backend settings before any work (``ValueError`` naming the bad value).

    Raises:
        ValueError: unknown backend, ``workers`` not a positive integer, ``workers`` > 1 or
            ``address`` with a backend that does not take it, or Ray not installed.
    """
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; expected one of {BACKENDS}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be a positive integer, got {workers!r}")
    if backend == "local" and address is not None:
        raise ValueError(f"address {address!r} is for backend 'ray'; the local backend runs on this machine")
    if backend == "ray":
        if workers != 1:
            raise ValueError(f"workers={workers} sizes the local process pool; with backend 'ray' the "
                             "cluster's CPUs set the parallelism (one CPU per task)")
        _ray()


def _ray():
    try:
        import ray
    except ImportError as error:
        raise ValueError("backend 'ray' needs Ray: pip install 'softgrasp-gym[ray]'") from error
    return ray


def run_tasks(
    fn: Callable[..., Any],
    calls: Sequence[tuple],
    *,
    backend: str = "local",
    workers: int = 1,
    address: str | None = None,
    progress: bool = True,
    desc: str | None = None,
    unit: str = "task",
    weights: Sequence[int] | None = None,
) -> Iterator[tuple[int, Any]]:
    """Run ``fn(*calls[i])`` for every ``i``; yield ``(i, result)`` in the order they finish.

    Args:
        fn: a module-level function (workers import it by name).
        calls: the argument tuples, one per call.
        backend, workers, address: see the module docs (checked by :func:`check_backend`).
        progress: show a ``tqdm`` bar; it counts ``weights[i]`` per finished call (default 1),
            e.g. the episodes of a chunk, in ``unit``.
    """
    from tqdm import tqdm

    check_backend(backend, workers, address)
    weights = [1] * len(calls) if weights is None else list(weights)
    if len(weights) != len(calls):
        raise ValueError(f"weights has {len(weights)} entries for {len(calls)} calls")
    calls = list(calls)
    results = _ray_tasks(fn, calls, address) if backend == "ray" else _local_tasks(fn, calls, workers)
    with tqdm(total=sum(weights), disable=not progress, desc=desc, unit=unit) as bar:
        for i, result in results:
            bar.update(weights[i])
            yield i, result


def _local_tasks(fn, calls, workers) -> Iterator[tuple[int, Any]]:
    if workers == 1 or len(calls) <= 1:
        for i, args in enumerate(calls):
            yield i, fn(*args)
        return
    context = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(min(workers, len(calls)), mp_context=context,
                                                initializer=_exit_with_parent, initargs=(os.getpid(),)) as pool:
        futures = {pool.submit(fn, *args): i for i, args in enumerate(calls)}
        try:
            for future in concurrent.futures.as_completed(futures):
                yield futures[future], future.result()
        except BaseException:
            for future in futures:
                future.cancel()
            raise


def _exit_with_parent(parent: int) -> None:
    """A local worker's initializer: a daemon thread ends the worker once ``parent`` is gone
    (a killed parent runs no clean-up, and its workers would finish their calls unseen)."""

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL)
        os._exit(1)

    threading.Thread(target=watch, daemon=True, name="exit-with-parent").start()


def _ray_tasks(fn, calls, address) -> Iterator[tuple[int, Any]]:
    ray = _ray()
    started = not ray.is_initialized()
    if started:
        ray.init(address=address, include_dashboard=False)
    try:
        remote = ray.remote(num_cpus=1, max_retries=0)(fn)
        pending = {remote.remote(*args): i for i, args in enumerate(calls)}
        try:
            while pending:
                (done,), _ = ray.wait(list(pending), num_returns=1)
                i = pending.pop(done)
                yield i, ray.get(done)
        except BaseException:
            for ref in pending:
                ray.cancel(ref, force=True)
            raise
    finally:
        if started:
            ray.shutdown()
