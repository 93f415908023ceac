"""Dataset generation throughput: trials/s per core and wall time, extrapolated to 1800 trials.

Runs ``softgrasp_gym.datasets.generate.generate`` (the code behind ``softgrasp dataset
generate``: spawned worker processes, one atomic part file per trial, final consolidation)
on ``--n`` trials of a protocol into a temporary folder, and reports the wall time, trials/s,
trials/s per worker, the workers' CPU time per trial (what one uncontended core does; on a
busy machine the wall-clock rate understates it) and the time 1800 trials (Averta 2021's
campaign) would take at that rate with the same number of workers, and with more workers
assuming linear scaling. Retries of diverging trials are included, as in real use.

    python benchmarks/dataset_throughput.py [--n 40] [--workers 2] [--protocol averta2021] [--physics v1]
    python benchmarks/dataset_throughput.py --full      # the real thing: 1800 trials
"""

from __future__ import annotations

import argparse
import os
import pathlib
import resource
import tempfile
import time

from softgrasp_gym.datasets.generate import generate
from softgrasp_gym.datasets.protocols import DEFAULT_PHYSICS, TRIAL_ENVS

TARGET_TRIALS = 1800
TARGET_S = 600.0  # 10 minutes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=40, help="trials to generate (default 40)")
    parser.add_argument("--full", action="store_true", help=f"generate all {TARGET_TRIALS} trials")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--protocol", default="averta2021")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--physics", default=DEFAULT_PHYSICS, choices=sorted(TRIAL_ENVS))
    parser.add_argument("--keep", type=pathlib.Path, default=None, help="keep the generated file at this path")
    args = parser.parse_args()
    n = TARGET_TRIALS if args.full else args.n
    cpus = os.cpu_count()
    print(f"{args.protocol} on physics {args.physics}: {n} trials, root seed {args.seed}, {args.workers} workers, "
          f"{cpus} CPUs")  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        out = args.keep or pathlib.Path(tmp) / "bench.h5"
        start = time.perf_counter()
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        report = generate(args.protocol, n, args.seed, "softhand", out, workers=args.workers, overwrite=True,
                          physics=args.physics)  # fmt: skip
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)  # the reaped worker processes
        worker_cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        size = out.stat().st_size
    rate = n / wall
    per_core = rate / args.workers
    full = TARGET_TRIALS / rate
    per_trial_kb = size / max(report.stored, 1) / 1e3
    print(f"wall time {wall:.1f} s for {n} trials ({report.stored} stored, {len(report.skipped)} skipped, "
          f"{report.retried} retried); file {size / 1e6:.1f} MB ({per_trial_kb:.0f} kB/trial)")  # fmt: skip
    print(f"throughput {rate:.2f} trials/s = {per_core:.2f} trials/s per worker ({1 / per_core:.2f} s per trial)")
    if worker_cpu > 0:
        cpu_rate = n / worker_cpu
        print(f"worker CPU time {worker_cpu:.1f} s = {worker_cpu / n:.2f} CPU s per trial: {cpu_rate:.2f} trials/s "
              f"per uncontended core; {TARGET_TRIALS} trials on {args.workers} such cores: "
              f"{TARGET_TRIALS / (cpu_rate * args.workers) / 60:.1f} min")  # fmt: skip
        print(f"wall / CPU: {wall * args.workers / worker_cpu:.2f} (1.0 = the workers had their cores to themselves)")
    verdict = "meets" if full <= TARGET_S else "misses"
    print(f"extrapolated {TARGET_TRIALS} trials on {args.workers} workers: {full / 60:.1f} min "
          f"({verdict} the {TARGET_S / 60:.0f}-minute target)")  # fmt: skip
    needed = TARGET_TRIALS / (per_core * TARGET_S)
    print(f"workers needed for {TARGET_TRIALS} trials in {TARGET_S / 60:.0f} min at this per-worker rate "
          f"(linear scaling): {needed:.1f}")  # fmt: skip
    for w in (4, 8, 16):
        print(f"  {w:>2} workers: {TARGET_TRIALS / (per_core * w) / 60:.1f} min (if scaling is linear)")


if __name__ == "__main__":
    main()
