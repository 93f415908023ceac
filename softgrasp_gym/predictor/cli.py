"""``softgrasp predictor ...``: train, evaluate (hooked into ``softgrasp_gym.cli``).

The top-level parser hands the words after ``predictor`` to :func:`main` unparsed, so that
``softgrasp`` itself never imports torch (the ``train`` extra) unless this command runs.
"""

from __future__ import annotations

import argparse
import pathlib

from softgrasp_gym.arguments import json_object, positive_float, positive_int, seed
from softgrasp_gym.datasets.cli import _subparser


def _names(text: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise argparse.ArgumentTypeError(f"expected comma-separated object names, got {text!r}")
    return names


def add_parser(sub) -> argparse.ArgumentParser:
    """Add the ``predictor`` command to the top-level sub-parsers ``sub``."""
    from softgrasp_gym.datasets.segment import MODES
    from softgrasp_gym.predictor.train import ARCHS, DEFAULT_PATIENCE, DEFAULT_SEGMENT_MODE, DELTAS

    pred = sub.add_parser("predictor", help="failure predictors: train, evaluate")
    psub = pred.add_subparsers(dest="predictor_command", required=True)

    tr = psub.add_parser("train", help="train a paper network on a dataset file into a checkpoint directory")
    tr.add_argument("--arch", required=True, choices=ARCHS)
    tr.add_argument("--data", required=True, type=pathlib.Path, help="dataset .h5")
    tr.add_argument("--out", required=True, type=pathlib.Path, help="checkpoint directory (must not exist)")
    tr.add_argument("--delta", type=positive_int, choices=DELTAS, default=None, help="GRU anticipation (s), default 1")
    tr.add_argument("--epochs", type=positive_int, default=None, help="max epochs (default: the paper's 30)")
    tr.add_argument("--seed", type=seed, default=0, help="in [0, 2**32)")
    tr.add_argument("--patience", type=positive_int, default=DEFAULT_PATIENCE,
                    help=f"early stopping: epochs without a better validation loss (default {DEFAULT_PATIENCE})")
    tr.add_argument("--no-early-stopping", action="store_true", help="run all epochs (keeps the best weights)")
    tr.add_argument("--lr", type=positive_float, default=None, help="override the paper's learning rate")
    tr.add_argument("--batch-size", type=positive_int, default=None, help="override the paper's batch size")
    tr.add_argument("--hparams", type=json_object, default=None,
                    help='JSON overrides of the network constructor, e.g. \'{"hidden": 8}\' (tiny test models)')
    tr.add_argument("--segment-mode", choices=MODES, default=DEFAULT_SEGMENT_MODE,
                    help=f"GRU segments (default {DEFAULT_SEGMENT_MODE}; 'paper' leaks the label, see datasets/segment.py)")
    tr.add_argument("--init", type=pathlib.Path, default=None, help="checkpoint to fine-tune from (keeps its normalisation)")
    tr.add_argument("--objects", type=_names, default=None, help="train on these objects only (comma-separated)")
    tr.add_argument("--weights-dtype", choices=("float32", "float16"), default="float32",
                    help="storage dtype of the saved weights (float16 halves the file)")
    tr.add_argument("--no-progress", action="store_true", help="hide the progress bar")

    ev = psub.add_parser("evaluate", help="metrics, figures and a comparison with the papers")
    ev.add_argument("--model", required=True, type=pathlib.Path, help="checkpoint directory")
    ev.add_argument("--data", required=True, type=pathlib.Path, help="dataset .h5")
    ev.add_argument("--out", required=True, type=pathlib.Path, help="output directory (must not exist)")
    ev.add_argument("--objects", type=_names, default=None, help="evaluate these objects only (comma-separated)")
    ev.add_argument("--exclude-objects", type=_names, default=None, help="leave these objects out (comma-separated)")
    ev.add_argument("--phase-gate", default=None, metavar="RECOGNISER",
                    help="also report the online trigger gated by the phase this primitive recogniser reads "
                         "(a shipped name, e.g. softhand-averta17-primitive-glove, or a directory)")
    ev.add_argument("--calibrate-on", type=pathlib.Path, default=None, metavar="DATA",
                    help="also report a confidence trigger calibrated on this dataset .h5 (its validation split "
                         "when it is the model's training file) to at most --max-false-triggers on successes")
    ev.add_argument("--max-false-triggers", type=float, default=10.0, metavar="PCT",
                    help="target of --calibrate-on, %% of success trials falsely triggered (default 10)")
    return pred


def main(argv: list[str] | None = None) -> int:
    """``softgrasp predictor ARGV...``: parse and run (argparse errors exit with status 2)."""
    parser = argparse.ArgumentParser(prog="softgrasp", description="failure predictors: train, evaluate")
    add_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["predictor", *(argv or [])])
    return run(args, parser)


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    """Run a parsed ``predictor`` command; ``parser`` is the top-level parser (for errors)."""
    sub = _subparser(parser, "predictor", args.predictor_command)

    if args.predictor_command == "train":
        from softgrasp_gym.predictor.train import train

        if args.delta is not None and args.arch != "gru":
            sub.error(f"--delta applies to --arch gru only, not {args.arch}")
        try:
            config = train(args.arch, args.data, args.out, delta=args.delta, epochs=args.epochs, seed=args.seed,
                           patience=None if args.no_early_stopping else args.patience, hparams=args.hparams,
                           lr=args.lr, batch_size=args.batch_size, progress=not args.no_progress, init=args.init,
                           objects=args.objects, weights_dtype=args.weights_dtype,
                           segment_mode=args.segment_mode)  # fmt: skip
        except ValueError as error:
            sub.error(str(error))
        m = config["final_metrics"]
        print(f"wrote {args.out}: {config['arch']} ({config['epochs_run']} epochs, best {m['best_epoch']}), "
              f"val loss {m['val_loss']:.4f}, val acc {m['val_acc']:.3f}")  # fmt: skip
        return 0
    from softgrasp_gym.predictor.evaluate import evaluate

    try:
        result = evaluate(args.model, args.data, args.out, objects=args.objects, exclude_objects=args.exclude_objects,
                          phase_gate=args.phase_gate, calibrate_on=args.calibrate_on,
                          max_false_triggers=args.max_false_triggers)
    except ValueError as error:
        sub.error(str(error))
    print((args.out / "comparison.md").read_text(), end="")
    print(f"wrote {args.out} ({result['n_items']} items, {result['subset']} subset)")
    return 0
