"""``softgrasp grasp-pose ...``: generate, info, train, evaluate, success (Choi et al. 2018).

Every argument is checked before any work (outputs included): a bad one is an argparse error
(exit status 2) naming it, and nothing is written. ``train``, ``evaluate`` and ``success`` need
the ``train`` extra (torch, scikit-learn).
"""

from __future__ import annotations

import argparse
import pathlib

from softgrasp_gym.arguments import positive_int, seed
from softgrasp_gym.io import check_writable


def add_parser(sub) -> argparse.ArgumentParser:
    """Add the ``grasp-pose`` command to the top-level sub-parsers ``sub``."""
    from softgrasp_gym.grasp_pose.dataset import MAX_PER_OBJECT, SPLITS
    from softgrasp_gym.models.hands import HANDS

    def per_object(text: str) -> int:
        value = positive_int(text)
        if value > MAX_PER_OBJECT:
            raise argparse.ArgumentTypeError(f"must be at most {MAX_PER_OBJECT}, got {value}")
        return value

    parser = sub.add_parser("grasp-pose", help="grasp poses from voxel grids (Choi 2018): labels, CNN, baselines")
    gsub = parser.add_subparsers(dest="grasp_pose_command", required=True)
    gen = gsub.add_parser("generate", help="try every grasp orientation on each object placement, into an HDF5 file")
    gen.add_argument("--split", required=True, choices=sorted(SPLITS), help="train: 10 objects, test: 10 unseen ones")
    gen.add_argument("--per-object", required=True, type=per_object, help="placements per object")
    gen.add_argument("--seed", required=True, type=seed, help="root seed of the placements, in [0, 2**32)")
    gen.add_argument("--hand", default="choi4", choices=sorted(HANDS))
    gen.add_argument("--out", required=True, type=pathlib.Path, help="output .h5 file")
    gen.add_argument("--workers", type=positive_int, default=1, help="parallel processes (default 1)")
    mode = gen.add_mutually_exclusive_group()
    mode.add_argument("--resume", action="store_true", help="continue a killed run from its part files")
    mode.add_argument("--overwrite", action="store_true", help="replace an existing output")
    gen.add_argument("--no-progress", action="store_true", help="hide the progress bar")

    info = gsub.add_parser("info", help="validate a labelled-grasps file and print its summary")
    info.add_argument("--data", required=True, type=pathlib.Path)

    train = gsub.add_parser("train", help="train the 3-D CNN or the FCN baseline on augmented training grids")
    train.add_argument("--arch", required=True, choices=("choi-3dcnn", "fcn"))
    train.add_argument("--data", required=True, type=pathlib.Path, help="labelled grasps of the training split")
    train.add_argument("--out", required=True, type=pathlib.Path, help="checkpoint directory")
    train.add_argument("--epochs", type=positive_int, default=15)
    train.add_argument("--batch-size", type=positive_int, default=64)
    train.add_argument("--seed", type=seed, default=0, help="initial weights and batch order, in [0, 2**32)")
    train.add_argument("--threads", type=positive_int, default=2, help="torch CPU threads")
    train.add_argument("--no-progress", action="store_true", help="hide the progress bars")

    evaluate = gsub.add_parser("evaluate", help="direction and wrist accuracy of every method on the test grids, "
                                                "noise and occlusion sweeps (JSON, table, plot)")  # fmt: skip
    evaluate.add_argument("--data", required=True, type=pathlib.Path, help="labelled grasps of the test split")
    evaluate.add_argument("--train-data", required=True, type=pathlib.Path, help="the training split (for the SVM)")
    evaluate.add_argument("--cnn", required=True, type=pathlib.Path, help="3-D CNN checkpoint directory")
    evaluate.add_argument("--fcn", required=True, type=pathlib.Path, help="FCN checkpoint directory")
    evaluate.add_argument("--out", required=True, type=pathlib.Path, help="output directory")
    evaluate.add_argument("--seed", type=seed, default=0, help="RAND's draws and the perturbations")

    success = gsub.add_parser("success", help="grasp the unseen objects with the 3-D CNN's poses, RAND's and PCA's")
    success.add_argument("--cnn", required=True, type=pathlib.Path, help="3-D CNN checkpoint directory")
    success.add_argument("--tries", type=positive_int, default=10, help="placements per object (default 10)")
    success.add_argument("--seed", type=seed, default=2, help="root seed of the placements")
    success.add_argument("--hand", default="choi4", choices=sorted(HANDS))
    success.add_argument("--out", required=True, type=pathlib.Path, help="output .json")
    success.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    return parser


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    """Run a parsed ``grasp-pose`` command; ``parser`` is the top-level parser (for errors)."""
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices["grasp-pose"]
    sub = next(a for a in sub._actions if isinstance(a, argparse._SubParsersAction)).choices[args.grasp_pose_command]
    from softgrasp_gym.grasp_pose import dataset

    if args.grasp_pose_command in ("train", "evaluate", "success"):
        from softgrasp_gym.grasp_pose import commands

        try:
            check_writable(args.out, directory=args.grasp_pose_command != "success")
            print(getattr(commands, args.grasp_pose_command)(args))
        except ValueError as error:  # bad files or checkpoints, unwritable outputs
            sub.error(str(error))
        return 0
    if args.grasp_pose_command == "generate":
        try:
            report = dataset.generate(args.split, args.per_object, args.seed, args.out, hand=args.hand,
                                      workers=args.workers, resume=args.resume, overwrite=args.overwrite,
                                      progress=not args.no_progress)  # fmt: skip
        except dataset.GraspDatasetError as error:
            sub.error(str(error))
        print(f"wrote {report.path}: {report.n_instances} instances x 24 poses; {report.ran} simulated, "
              f"{report.reused} parts reused, {report.regenerated} corrupt parts regenerated, "
              f"{report.errors} diverged trials (labelled failures); {report.wall_s:.1f} s")  # fmt: skip
        return 0
    try:
        labels = dataset.load_labels(args.data)
    except ValueError as error:
        sub.error(str(error))
    print(summary(labels))
    return 0


def summary(labels) -> str:
    """Per-object success rates of the poses and directions of a labelled-grasps file."""
    from softgrasp_gym.grasp_pose import poses

    a = labels.attrs
    lines = [f"split {a['split']}, hand {a['hand']}, root seed {a['root_seed']}, {len(labels)} instances "
             f"({a['per_object']} per object), softgrasp-gym {a['package_version']}, MuJoCo {a['mujoco_version']}",
             f"{'object':<24} poses ok  dirs ok  " + " ".join(f"{d[:8]:>8}" for d in poses.DIRECTIONS)]  # fmt: skip
    for name in dict.fromkeys(labels.objects):
        rows = labels.objects == name
        per_dir = labels.success[rows].mean(axis=(0, 2))
        lines.append(f"{name:<24} {labels.success[rows].mean():8.3f} {labels.directions[rows].mean():8.3f}  "
                     + " ".join(f"{v:8.3f}" for v in per_dir))  # fmt: skip
    lines.append(f"{'all':<24} {labels.success.mean():8.3f} {labels.directions.mean():8.3f}; "
                 f"no pose works on {int((~labels.success.any(axis=(1, 2))).sum())} instances; "
                 f"{int(labels.errors.sum())} diverged trials; pre-grasp reached in {labels.reached.mean():.3f}")
    return "\n".join(lines)


__all__ = ["add_parser", "run", "summary"]
