"""The training prior as a chooser, and what every method picks on the test grids.

    python scripts/grasp_pose_prior.py --data data/grasp_pose/test.h5 --train-data data/grasp_pose/train.h5 \
        --cnn data/grasp_pose/choi-3dcnn --fcn data/grasp_pose/fcn [--tries 10 --seed 2] \
        [--out docs/grasp_pose/prior.json]

PRIOR ignores the grid: its scores are the training samples' label rates per output (the share
of the mirrored training grids on which each direction, and each wrist angle, works), so it
always picks the same direction and the same wrist angle. It is scored like the other methods:
direction and wrist accuracy on the test grids (:func:`~softgrasp_gym.grasp_pose.evaluate.accuracy`)
and grasp success on the same fresh placements as ``softgrasp grasp-pose success`` with the
same ``--tries`` and ``--seed``. The choices of RAND (seed 0 as in evaluate), PCA, SVM, FCN and the
3-D CNN on the test grids are counted per direction (own grids) and per wrist angle (every grid).
"""

from __future__ import annotations

import argparse
import json
import pathlib
import subprocess
import time

import numpy as np

from softgrasp_gym.grasp_pose import dataset, poses
from softgrasp_gym.io import atomic_write_text


def main() -> None:
    from softgrasp_gym.grasp_pose.baselines import GridSVM, pca_scores, rand_scores
    from softgrasp_gym.grasp_pose.evaluate import accuracy, grasp_success
    from softgrasp_gym.predictor import voxnet

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--data", type=pathlib.Path, required=True)
    parser.add_argument("--train-data", type=pathlib.Path, required=True)
    parser.add_argument("--cnn", type=pathlib.Path, required=True)
    parser.add_argument("--fcn", type=pathlib.Path, required=True)
    parser.add_argument("--tries", type=int, default=10)
    parser.add_argument("--seed", type=int, default=2)
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("docs/grasp_pose/prior.json"))
    args = parser.parse_args()
    train = dataset.samples(dataset.load_labels(args.train_data), mirror=True)
    test = dataset.samples(dataset.load_labels(args.data))
    prior = (train.targets * train.mask).sum(axis=0) / train.mask.sum(axis=0)
    direction, wrist = int(np.argmax(prior[:6])), int(np.argmax(prior[6:]))
    pose = poses.encode(direction, wrist)
    t0 = time.perf_counter()
    success = grasp_success({"PRIOR": lambda grid, rng: pose}, args.tries, args.seed, progress=False)["PRIOR"]
    cnn, _ = voxnet.load(args.cnn)
    fcn, _ = voxnet.load(args.fcn)
    scorers = {
        "PRIOR": lambda g: np.broadcast_to(prior, (len(g), len(prior))),
        "RAND": lambda g: rand_scores(len(g), np.random.default_rng(np.random.SeedSequence([0, 1]))),
        "PCA": pca_scores,
        "SVM": GridSVM().fit(train).scores,
        "FCN": lambda g: voxnet.probabilities(fcn, g).numpy(),
        "3D CNN": lambda g: voxnet.probabilities(cnn, g).numpy(),
    }
    own = test.kind == 0
    choices = {}
    for name, score in scorers.items():
        s = np.asarray(score(test.grids))
        d = np.bincount(np.argmax(s[own, :6], axis=1), minlength=6)
        w = np.bincount(np.argmax(s[:, 6:], axis=1), minlength=4)
        choices[name] = {"direction": dict(zip(poses.DIRECTIONS, d.tolist())),
                         "wrist_deg": {f"{a:.0f}": int(v) for a, v in zip(poses.WRIST_ANGLES, w)}}  # fmt: skip
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip() or None
    report = {
        "commit": commit,
        "prior": dict(zip(voxnet.OUTPUTS, np.round(prior, 4).tolist())),
        "prior_pose": {"index": pose, "direction": poses.DIRECTIONS[direction], "wrist_deg": poses.WRIST_ANGLES[wrist]},
        "accuracy": accuracy(np.broadcast_to(prior, (len(test), len(prior))), test),
        "success": {"tries_per_object": args.tries, "seed": args.seed, "overall": success["overall"],
                    "per_object": success["per_object"], "seconds": round(time.perf_counter() - t0)},
        "test_grids": len(test), "choices_on_test_grids": choices,
    }  # fmt: skip
    atomic_write_text(args.out, json.dumps(report, indent=2) + "\n")
    a, o = report["accuracy"], success["overall"]
    print(f"PRIOR pose {report['prior_pose']}: direction {a['direction']['rate']:.3f}, wrist {a['wrist']['rate']:.3f}, "
          f"success {o['rate']:.3f} ({o['k']}/{o['n']})")  # fmt: skip
    for name, c in choices.items():
        print(f"{name:<7} directions {c['direction']} wrists {c['wrist_deg']}")


if __name__ == "__main__":
    main()
