"""``softgrasp dataset ...``: generate, info, plot, baseline (hooked into ``softgrasp_gym.cli``)."""

from __future__ import annotations

import argparse
import pathlib

from softgrasp_gym.arguments import (
    fraction,
    non_negative_float,
    non_negative_int,
    positive_float,
    positive_int,
)


def add_parser(sub) -> argparse.ArgumentParser:
    """Add the ``dataset`` command to the top-level sub-parsers ``sub``."""
    from softgrasp_gym.datasets.protocols import PROTOCOLS
    from softgrasp_gym.models.hands import HANDS

    dataset = sub.add_parser("dataset", help="labelled IMU datasets: generate, info, plot, baseline")
    dsub = dataset.add_subparsers(dest="dataset_command", required=True)

    gen = dsub.add_parser("generate", help="simulate a protocol's trials into an HDF5 file")
    gen.add_argument("--protocol", required=True, choices=PROTOCOLS)
    gen.add_argument("--n", required=True, type=positive_int, help="number of trials (indices 0..N-1)")
    gen.add_argument("--seed", required=True, type=non_negative_int, help="root seed of the trial specs")
    gen.add_argument("--hand", default="softhand", choices=sorted(HANDS))
    gen.add_argument("--out", required=True, type=pathlib.Path, help="output .h5 file")
    gen.add_argument("--workers", type=positive_int, default=1, help="parallel processes (default 1)")
    mode = gen.add_mutually_exclusive_group()
    mode.add_argument("--resume", action="store_true", help="continue a killed run from its part files")
    mode.add_argument("--overwrite", action="store_true", help="replace an existing output")
    gen.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    gen.add_argument("--duration", type=positive_float, default=None,
                     help="seconds per trial (default: the protocol's, 7 s arapi2020, 9 s otherwise; shorter for quick tests)")  # fmt: skip

    info = dsub.add_parser("info", help="validate a dataset file and print its summary")
    info.add_argument("--data", required=True, type=pathlib.Path)

    plot = dsub.add_parser("plot", help="PNG of one trial: labels, acceleration and gyro, events marked")
    plot.add_argument("--data", required=True, type=pathlib.Path)
    plot.add_argument("--trial", required=True, type=non_negative_int, help="protocol index of the trial")
    plot.add_argument("--out", required=True, type=pathlib.Path, help="output .png")

    base = dsub.add_parser("baseline", help="non-neural baselines: slip vs stable, and the leakage check")
    base.add_argument("--data", required=True, type=pathlib.Path)
    base.add_argument("--seed", type=non_negative_int, default=0, help="split seed")
    base.add_argument("--test-fraction", type=fraction, default=0.3, help="held-out fraction of trials")
    base.add_argument("--delta", type=non_negative_float, default=1.0, help="paper-2 cut before the drop (s)")
    base.add_argument("--offset", type=float, default=0.0, help="aligned segments: start relative to the lift (s)")
    return dataset


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    """Run a parsed ``dataset`` command; ``parser`` is the top-level parser (for errors)."""
    sub = _subparser(parser, "dataset", args.dataset_command)
    if args.dataset_command == "generate":
        return _generate(args, sub)

    from softgrasp_gym.datasets.storage import load_dataset

    try:
        data = load_dataset(args.data)
    except ValueError as error:
        sub.error(str(error))
    if args.dataset_command == "info":
        return _info(args, data)
    if args.dataset_command == "plot":
        from softgrasp_gym.datasets.plot import plot_trial

        try:
            out = plot_trial(data, args.trial, args.out)
        except KeyError as error:
            sub.error(error.args[0])
        print(f"wrote {out}")
        return 0
    return _baseline(args, data, sub)


def _generate(args, sub) -> int:
    from softgrasp_gym.datasets.generate import GenerationError, generate
    try:
        report = generate(args.protocol, args.n, args.seed, args.hand, args.out, workers=args.workers,
                          resume=args.resume, overwrite=args.overwrite, progress=not args.no_progress,
                          duration=args.duration)  # fmt: skip
    except GenerationError as error:
        sub.error(str(error))
    if report.already_complete:
        print(f"{report.path} is already complete ({args.n} trials)")
        return 0
    skipped = [s["index"] for s in report.skipped]
    print(
        f"wrote {report.path}: {report.stored} trials stored, {len(skipped)} skipped {skipped or ''}; "
        f"{report.ran} simulated ({report.retried} after a retry), {report.reused_parts} parts reused, "
        f"{report.regenerated_parts} corrupt parts regenerated; {report.wall_s:.1f} s"
    )
    return 0


def _info(args, data) -> int:
    a = data.attrs
    print(f"{args.data}: schema {a['schema_version']}, protocol {a['protocol']}, hand {a['hand']}, "
          f"layout {a['imu_layout']}, root seed {a['root_seed']}, {len(data)}/{a['n_trials']} trials stored, "
          f"{len(data.skipped)} skipped {[s['index'] for s in data.skipped] or ''}")  # fmt: skip
    print(f"class2: {data.class_counts('class2')}; class3: {data.class_counts('class3')}")
    print(f"softgrasp-gym {a['package_version']}, MuJoCo {a['mujoco_version']}, {a['sample_rate']} Hz, "
          f"{a['duration']} s per trial, channels {a['channels']!r}")  # fmt: skip
    return 0


def _baseline(args, data, sub) -> int:
    from softgrasp_gym.datasets.baselines import leakage_baseline, slip_baseline
    from softgrasp_gym.datasets.segment import segment

    try:
        print(slip_baseline(data, test_fraction=args.test_fraction, seed=args.seed).summary())
    except ValueError as error:
        sub.error(str(error))
    for mode in ("aligned", "paper"):
        try:
            segs = segment(data, args.delta, mode=mode, offset=args.offset if mode == "aligned" else 0.0)
        except ValueError as error:
            print(f"paper-2 segments ({mode}, delta {args.delta} s): none ({error})")
            continue
        print(f"paper-2 segments ({mode}, delta {args.delta} s): {len(segs)} of {segs.x.shape[1]} samples, "
              f"classes {segs.class_counts()}, excluded {segs.excluded}")  # fmt: skip
        if len(set(segs.label.tolist())) < 2:
            print("  leakage check: needs two classes")
            continue
        print("  " + leakage_baseline(segs, seed=args.seed).summary())
    return 0


def _subparser(parser: argparse.ArgumentParser, *names: str) -> argparse.ArgumentParser:
    """The nested sub-parser reached by ``names`` (its usage line goes with error messages)."""
    for name in names:
        action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        parser = action.choices[name]
    return parser
