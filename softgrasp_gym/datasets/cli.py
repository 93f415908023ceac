"""``softgrasp dataset ...``: generate, info, plot, baseline, merge, export (hooked into ``softgrasp_gym.cli``).

Every argument is checked before any work, outputs included (:func:`softgrasp_gym.io.check_writable`):
a bad one is an argparse error (exit status 2) naming it, and nothing is written.
"""

from __future__ import annotations

import argparse
import pathlib

from softgrasp_gym.arguments import (
    finite_float,
    float_in,
    fraction,
    non_negative_float,
    non_negative_int,
    positive_int,
    seed,
)
from softgrasp_gym.io import check_writable, figure_suffixes

#: trial indices have 5 digits in the files (``trials/00042``)
MAX_TRIALS = 100_000


def _trial_count(text: str) -> int:
    value = positive_int(text)
    if value > MAX_TRIALS:
        raise argparse.ArgumentTypeError(f"must be at most {MAX_TRIALS} (5-digit trial indices), got {value}")
    return value


def add_parser(sub) -> argparse.ArgumentParser:
    """Add the ``dataset`` command to the top-level sub-parsers ``sub``."""
    from softgrasp_gym.datasets.protocols import DEFAULT_PHYSICS, DURATION_RANGE, PROTOCOLS, TRIAL_ENVS
    from softgrasp_gym.models.hands import HANDS

    dataset = sub.add_parser("dataset", help="labelled IMU datasets: generate, info, plot, baseline, merge, export")
    dsub = dataset.add_subparsers(dest="dataset_command", required=True)

    gen = dsub.add_parser("generate", help="simulate a protocol's trials into an HDF5 file")
    gen.add_argument("--protocol", required=True, choices=PROTOCOLS)
    gen.add_argument("--n", required=True, type=_trial_count, help=f"number of trials (indices 0..N-1, N <= {MAX_TRIALS})")
    gen.add_argument("--seed", required=True, type=seed, help="root seed of the trial specs, in [0, 2**32)")
    gen.add_argument("--hand", default="softhand", choices=sorted(HANDS))
    gen.add_argument("--physics", default=DEFAULT_PHYSICS, choices=sorted(TRIAL_ENVS),
                     help=f"physics version the trials run on (default {DEFAULT_PHYSICS})")
    gen.add_argument("--out", required=True, type=pathlib.Path, help="output .h5 file")
    gen.add_argument("--workers", type=positive_int, default=1, help="parallel processes (default 1)")
    gen.add_argument("--backend", choices=("local", "ray"), default="local",
                     help="where the trials run: local processes (default) or a Ray cluster (the ray extra)")
    gen.add_argument("--address", default=None,
                     help="with --backend ray: the cluster (auto or HOST:PORT; default: a new local instance)")
    mode = gen.add_mutually_exclusive_group()
    mode.add_argument("--resume", action="store_true", help="continue a killed run from its part files")
    mode.add_argument("--overwrite", action="store_true", help="replace an existing output")
    gen.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    gen.add_argument("--duration", type=float_in(*DURATION_RANGE, "s"), default=None,
                     help="seconds per trial, 1/70 to 600 (default: the protocol's, 7 s arapi2020, 11 s otherwise; "
                          "shorter for quick tests)")  # fmt: skip

    info = dsub.add_parser("info", help="validate a dataset file and print its summary")
    info.add_argument("--data", required=True, type=pathlib.Path)

    plot = dsub.add_parser("plot", help="PNG of one trial: labels, acceleration and gyro, events marked")
    plot.add_argument("--data", required=True, type=pathlib.Path)
    plot.add_argument("--trial", required=True, type=non_negative_int, help="protocol index of the trial")
    plot.add_argument("--out", required=True, type=pathlib.Path, help="output .png")

    base = dsub.add_parser("baseline", help="non-neural baselines: slip vs stable, and the leakage check")
    base.add_argument("--data", required=True, type=pathlib.Path)
    base.add_argument("--seed", type=seed, default=0, help="split seed")
    base.add_argument("--test-fraction", type=fraction, default=0.3, help="held-out fraction of trials")
    base.add_argument("--delta", type=non_negative_float, default=1.0, help="paper-2 cut before the drop (s)")
    base.add_argument("--offset", type=finite_float, default=0.0, help="aligned segments: start relative to the lift (s)")
    base.add_argument("--train", type=pathlib.Path, default=None,
                      help="a training file of other root seeds: fit the metadata lookup and the signal baseline "
                           "on it and score them on --data's Delta segments (lead mode) and trials")  # fmt: skip

    merge = dsub.add_parser("merge", help="one file of several of one protocol and glove (e.g. both hands: paper 1's mixed)")
    merge.add_argument("--data", required=True, type=pathlib.Path, nargs="+", help="two or more dataset .h5 files")
    merge.add_argument("--out", required=True, type=pathlib.Path, help="output .h5")

    export = dsub.add_parser("export", help="write a dataset file as a Minari dataset (needs the datasets extra)")
    export.add_argument("--data", required=True, type=pathlib.Path)
    export.add_argument("--format", default="minari", choices=("minari",))
    export.add_argument("--out", required=True, metavar="DATASET_ID",
                        help="Minari dataset id, [namespace/]name-vN (e.g. softgrasp/averta2021-v0)")
    export.add_argument("--root", type=pathlib.Path, default=None,
                        help="Minari datasets folder (default: $MINARI_DATASETS_PATH or ~/.minari/datasets)")
    return dataset


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    """Run a parsed ``dataset`` command; ``parser`` is the top-level parser (for errors)."""
    sub = _subparser(parser, "dataset", args.dataset_command)
    if args.dataset_command == "generate":
        return _generate(args, sub)
    if args.dataset_command == "export":
        return _export(args, sub)
    if args.dataset_command == "merge":
        from softgrasp_gym.datasets.storage import merge_datasets

        try:
            check_writable(args.out, suffixes=(".h5",))
            out = merge_datasets(args.data, args.out)
        except ValueError as error:
            sub.error(str(error))
        print(f"wrote {out}")
        return 0

    from softgrasp_gym.datasets.storage import load_dataset

    try:
        if args.dataset_command == "plot":
            check_writable(args.out, suffixes=figure_suffixes())
        data = load_dataset(args.data)
    except ValueError as error:  # softgrasp_gym.io.OutputError is one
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
                          duration=args.duration, backend=args.backend, address=args.address,
                          physics=args.physics)  # fmt: skip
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


def _export(args, sub) -> int:
    from softgrasp_gym.datasets.export import export_minari

    try:
        out = export_minari(args.data, args.out, args.root)
    except ValueError as error:
        sub.error(str(error))
    print(f"wrote Minari dataset {args.out} to {out}")
    return 0


def _info(args, data) -> int:
    a = data.attrs
    print(f"{args.data}: schema {a['schema_version']}, physics {a['physics']}, protocol {a['protocol']}, hand {a['hand']}, "
          f"layout {a['imu_layout']}, root seed {a['root_seed']}, {len(data)}/{a['n_trials']} trials stored, "
          f"{len(data.skipped)} skipped {[s['index'] for s in data.skipped] or ''}")  # fmt: skip
    print(f"class2: {data.class_counts('class2')}; class3: {data.class_counts('class3')}")
    from softgrasp_gym.datasets.checks import class_by_cell, class_mix, onset_to_drop

    print(class_mix(data).summary())
    print("by grasp and object (trials; per class: count and the mean drawn parameters):")
    for cell in class_by_cell(data):
        print("  " + cell.summary())
    print(onset_to_drop(data).summary())
    print(f"softgrasp-gym {a['package_version']}, MuJoCo {a['mujoco_version']}, {a['sample_rate']} Hz, "
          f"{a['duration']} s per trial, channels {a['channels']!r}")  # fmt: skip
    return 0


def _baseline(args, data, sub) -> int:
    from softgrasp_gym.datasets.baselines import leakage_baseline, slip_baseline
    from softgrasp_gym.datasets.segment import segment

    if args.train is not None:
        from softgrasp_gym.datasets.storage import load_dataset

        try:
            train = load_dataset(args.train)
        except ValueError as error:
            sub.error(str(error))
        return _cross_file(train, data, args.delta, sub)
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


def _cross_file(train, test, delta: float, sub) -> int:
    """The metadata lookup beside the majority rate and the signal baseline, fitted on
    ``train`` and scored on ``test`` (files of different root seeds)."""
    from softgrasp_gym.datasets.baselines import segment_signal_accuracy
    from softgrasp_gym.datasets.checks import Rate, metadata_lookup
    from softgrasp_gym.datasets.segment import segment

    for name, a in (("train", train.attrs), ("test", test.attrs)):
        print(f"{name}: {a['protocol']}, hand {a['hand']}, root seed {a['root_seed']}, {a['n_trials']} trials")
    if train.attrs["root_seed"] == test.attrs["root_seed"]:
        sub.error(f"--train and --data share root seed {test.attrs['root_seed']}: the check needs unseen seeds")
    lookup = metadata_lookup([t.meta for t in train], [t.class3 or "none" for t in train],
                             [t.meta for t in test], [t.class3 or "none" for t in test])  # fmt: skip
    print(f"whole trials, 3 classes: {lookup.summary()}")
    try:
        segs = {name: segment(ds, delta, mode="lead") for name, ds in (("train", train), ("test", test))}
    except ValueError as error:
        sub.error(str(error))
    by_index = {name: {t.index: t.meta for t in ds} for name, ds in (("train", train), ("test", test))}
    meta = {name: [by_index[name][int(i)] for i in segs[name].trial_index] for name in segs}
    lookup = metadata_lookup(meta["train"], segs["train"].label.tolist(), meta["test"], segs["test"].label.tolist())
    print(f"Delta = {delta:g} s segments (lead), {len(segs['test'])} test / {len(segs['train'])} train, "
          f"test classes {segs['test'].class_counts()}: {lookup.summary()}")  # fmt: skip
    try:
        hits, n = segment_signal_accuracy(segs["train"], segs["test"])
    except ValueError as error:
        print(f"  signal baseline: none ({error})")
        return 0
    signal = Rate(hits, n)
    print(f"  signal baseline (logistic regression on the segments' IMU features): {signal}; "
          f"{100 * (signal.value - lookup.lookup.value):+.1f} points over the lookup")  # fmt: skip
    return 0


def _subparser(parser: argparse.ArgumentParser, *names: str) -> argparse.ArgumentParser:
    """The nested sub-parser reached by ``names`` (its usage line goes with error messages)."""
    for name in names:
        action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        parser = action.choices[name]
    return parser
