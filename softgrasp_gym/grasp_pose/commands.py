"""The ``softgrasp grasp-pose train / evaluate / success`` commands (need the ``train`` extra).

Each takes the parsed arguments, writes its outputs atomically and returns a summary to print.
"""

from __future__ import annotations

import json
import pathlib
import time

import numpy as np

from softgrasp_gym.grasp_pose import dataset
from softgrasp_gym.grasp_pose.evaluate import PAPER, PAPER_SUCCESS
from softgrasp_gym.io import atomic_directory, atomic_write_text

METHODS = ("RAND", "PCA", "SVM", "FCN", "3D CNN")


def _file_sha256(path) -> str:
    from softgrasp_gym.predictor.train import file_sha256

    return file_sha256(path)


def _dataset_info(path, labels) -> dict:
    a = labels.attrs
    return {"path": pathlib.Path(path).name, "sha256": _file_sha256(path), "split": a["split"], "hand": a["hand"],
            "root_seed": a["root_seed"], "per_object": a["per_object"], "instances": len(labels),
            "mujoco_version": a["mujoco_version"], "package_version": a["package_version"]}  # fmt: skip


def train(args) -> str:
    """Train a network on the augmented training samples into a checkpoint directory."""
    import torch

    from softgrasp_gym.grasp_pose.train import fit
    from softgrasp_gym.predictor import voxnet

    labels = dataset.load_labels(args.data)
    if labels.attrs["split"] != "train":
        raise ValueError(f"{args.data} holds the {labels.attrs['split']!r} split; train on the 'train' split")
    samples = dataset.samples(labels, mirror=True, shifts=True)
    torch.set_num_threads(args.threads)
    model = voxnet.build(args.arch, {})
    t0 = time.perf_counter()
    history = fit(model, samples, args.epochs, args.seed, args.batch_size, progress=not args.no_progress)
    config = {
        "dataset": _dataset_info(args.data, labels),
        "training": {"samples": len(samples), "epochs": args.epochs, "batch_size": args.batch_size,
                     "seed": args.seed, "optimizer": "Adadelta (lr 1, PyTorch defaults)",
                     "loss": "binary cross-entropy over the labelled outputs", "augmentation": "mirror + 14 shifts",
                     "loss_history": history, "seconds": round(time.perf_counter() - t0, 1),
                     "torch_threads": args.threads, "torch_version": torch.__version__},  # fmt: skip
    }
    with atomic_directory(args.out) as tmp:
        voxnet.save(model, config, tmp)
    return f"wrote {args.out}: {args.arch}, {len(samples)} samples, {args.epochs} epochs, final loss {history[-1]:.4f}"


def evaluate(args) -> str:
    """Accuracy of RAND, PCA, SVM, FCN and the 3-D CNN on the test grids, and the sweeps."""
    from softgrasp_gym.grasp_pose.baselines import GridSVM, pca_scores, rand_scores
    from softgrasp_gym.grasp_pose.evaluate import accuracy, plot_sweeps, sweeps
    from softgrasp_gym.predictor import voxnet

    test_labels, train_labels = dataset.load_labels(args.data), dataset.load_labels(args.train_data)
    if test_labels.attrs["split"] != "test" or train_labels.attrs["split"] != "train":
        raise ValueError("--data must hold the 'test' split and --train-data the 'train' split")
    cnn, cnn_config = voxnet.load(args.cnn)
    fcn, fcn_config = voxnet.load(args.fcn)
    if cnn_config["arch"] != "choi-3dcnn" or fcn_config["arch"] != "fcn":
        raise ValueError(f"--cnn must be a choi-3dcnn checkpoint and --fcn an fcn one, got {cnn_config['arch']!r}, "
                         f"{fcn_config['arch']!r}")  # fmt: skip
    test = dataset.samples(test_labels)
    t0 = time.perf_counter()
    svm = GridSVM().fit(dataset.samples(train_labels, mirror=True))
    svm_seconds = time.perf_counter() - t0
    rand_seed = np.random.SeedSequence([args.seed, 1])
    scorers = {
        "RAND": lambda g: rand_scores(len(g), np.random.default_rng(rand_seed)),
        "PCA": pca_scores,
        "SVM": svm.scores,
        "FCN": lambda g: voxnet.probabilities(fcn, g).numpy(),
        "3D CNN": lambda g: voxnet.probabilities(cnn, g).numpy(),
    }
    results = {name: accuracy(score(test.grids), test) for name, score in scorers.items()}
    robustness = sweeps(scorers, test, args.seed)
    report = {
        "test": _dataset_info(args.data, test_labels),
        "train": _dataset_info(args.train_data, train_labels),
        "test_grids": len(test),
        "cnn": {"path": str(args.cnn), "weights_sha256": _file_sha256(pathlib.Path(args.cnn) / "model.safetensors")},
        "fcn": {"path": str(args.fcn), "weights_sha256": _file_sha256(pathlib.Path(args.fcn) / "model.safetensors")},
        "svm": {"model": "sklearn SVC (RBF, C 1, gamma scale)", "train_samples": "mirrored, not shifted",
                "seconds": round(svm_seconds, 1)},
        "seed": args.seed,
        "accuracy": results,
        "paper": {k: {"direction": v[0], "wrist": v[1]} for k, v in PAPER.items()},
        "robustness": robustness,
    }
    with atomic_directory(args.out) as tmp:
        atomic_write_text(tmp / "evaluation.json", json.dumps(report, indent=2) + "\n")
        atomic_write_text(tmp / "comparison.md", comparison_table(results))
        plot_sweeps(robustness, tmp / "robustness.png")
    return comparison_table(results)


def _fmt(r: dict) -> str:
    return f"{100 * r['rate']:.1f}% [{100 * r['ci95'][0]:.1f}, {100 * r['ci95'][1]:.1f}] ({r['k']}/{r['n']})"


def comparison_table(results: dict) -> str:
    """Markdown table: our accuracies with 95 % intervals beside the paper's."""
    lines = ["| approach | direction acc (ours, 95 % CI) | paper | wrist acc (ours, 95 % CI) | paper |",
             "|---|---|---|---|---|"]  # fmt: skip
    for name in METHODS:
        r, (pd, pw) = results[name], PAPER[name]
        lines.append(f"| {name} | {_fmt(r['direction'])} | {100 * pd:.2f}% | {_fmt(r['wrist'])} | {100 * pw:.2f}% |")
    return "\n".join(lines) + "\n"


def success(args) -> str:
    """Grasp success on the unseen objects: the 3-D CNN's poses against RAND's (and PCA's)."""
    from softgrasp_gym.grasp_pose.evaluate import grasp_success, network_chooser, pca_chooser, random_chooser
    from softgrasp_gym.predictor import voxnet

    cnn, config = voxnet.load(args.cnn)
    if config["arch"] != "choi-3dcnn":
        raise ValueError(f"--cnn must be a choi-3dcnn checkpoint, got {config['arch']!r}")
    t0 = time.perf_counter()
    choosers = {"3D CNN": network_chooser(cnn), "RAND": random_chooser, "PCA": pca_chooser}
    results = grasp_success(choosers, args.tries, args.seed, args.hand, progress=not args.no_progress)
    report = {"tries_per_object": args.tries, "seed": args.seed, "hand": args.hand, "seconds": round(time.perf_counter() - t0),
              "cnn": {"path": str(args.cnn), "weights_sha256": _file_sha256(pathlib.Path(args.cnn) / "model.safetensors")},
              "paper": PAPER_SUCCESS, "results": results}  # fmt: skip
    atomic_write_text(args.out, json.dumps(report, indent=2) + "\n")
    lines = [f"{name}: {_fmt(r['overall'])} (paper: {PAPER_SUCCESS.get(name, '-')})" for name, r in results.items()]
    return "\n".join(lines)
