"""Generate the labelled action-primitive episodes, train the glove LSTM and the per-frame SVM,
evaluate both on episodes of unseen seeds and objects, write the LSTM and a results page.

    python scripts/train_primitive_recogniser.py [--train 60] [--test 30] [--epochs 40]
        [--out softgrasp_gym/predictor/weights/softhand-arapi16-primitive-lstm] [--data /tmp/primitive-episodes]

The train file's root seed is 1501, the test file's 1502 (test objects, ``split="test"``);
the networks' seed is 0. The reported LSTM figures are those of the saved (float16) weights,
loaded back.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

import numpy as np
import torch

from softgrasp_gym.datasets.primitive_episodes import SCRIPTS, features, generate, load_episodes
from softgrasp_gym.io import atomic_write_text
from softgrasp_gym.physics.primitive_labels import PRIMITIVES
from softgrasp_gym.predictor.primitive_recogniser import (
    HIDDEN,
    load_recogniser,
    normalised_accuracy,
    predict_lstm,
    save_recogniser,
    train_lstm,
    train_svm,
)

TRAIN_SEED, TEST_SEED, NET_SEED = 1501, 1502, 0
PAPER = {"lstm": 0.85, "svm": 0.66}


def table(confusion: np.ndarray) -> str:
    head = "| true \\ predicted | " + " | ".join(PRIMITIVES) + " |\n|---|" + "---|" * len(PRIMITIVES) + "\n"
    return head + "".join(f"| {p} | " + " | ".join(f"{v:.2f}" for v in row) + " |\n" for p, row in zip(PRIMITIVES, confusion))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--train", type=int, default=60)
    parser.add_argument("--test", type=int, default=30)
    parser.add_argument("--epochs", type=int, default=40)
    parser.add_argument("--out", default="softgrasp_gym/predictor/weights/softhand-arapi16-primitive-lstm")
    parser.add_argument("--data", default="/tmp/primitive-episodes")
    args = parser.parse_args()
    if min(args.train, args.test, args.epochs) < 1:
        parser.error("--train, --test and --epochs must be >= 1")
    torch.set_num_threads(1)
    data, out, times = pathlib.Path(args.data), pathlib.Path(args.out), {}
    for split, n, seed in (("train", args.train, TRAIN_SEED), ("test", args.test, TEST_SEED)):
        start = time.perf_counter()
        generate(data / f"{split}.h5", n, seed, split)
        times[f"generate_{split}"] = round(time.perf_counter() - start, 1)
    train, _ = load_episodes(data / "train.h5")
    test, _ = load_episodes(data / "test.h5")
    xs, ys = [features(e) for e in train], [e["label"].astype(np.int64) for e in train]
    xt, yt = [features(e) for e in test], np.concatenate([e["label"] for e in test]).astype(np.int64)
    start = time.perf_counter()
    model, norm, history = train_lstm(xs, ys, NET_SEED, epochs=args.epochs)
    times["train_lstm"] = round(time.perf_counter() - start, 1)
    config = {"n_inputs": int(xs[0].shape[1]), "hidden": list(HIDDEN), "primitives": list(PRIMITIVES),
              "epochs": args.epochs, "net_seed": NET_SEED, "train_root_seed": TRAIN_SEED, "train_episodes": args.train,
              "test_root_seed": TEST_SEED, "test_episodes": args.test, "final_loss": history[-1]}  # fmt: skip
    save_recogniser(out, model, norm, config)
    model, norm, _ = load_recogniser(out)
    lstm = normalised_accuracy(yt, np.concatenate(predict_lstm(model, norm, xt)))
    start = time.perf_counter()
    svm_model = train_svm(xs, ys, NET_SEED)
    svm = normalised_accuracy(yt, svm_model.predict(np.concatenate(xt)))
    times["train_svm"] = round(time.perf_counter() - start, 1)
    train_frames = np.bincount(np.concatenate(ys), minlength=len(PRIMITIVES))
    test_frames = np.bincount(yt, minlength=len(PRIMITIVES))
    page = f"""# Action-primitive recognition on the glove (issue 15)

Written by `python scripts/train_primitive_recogniser.py --train {args.train} --test {args.test} --epochs {args.epochs}`
(one CPU thread). Train: {args.train} episodes, root seed {TRAIN_SEED}, objects
{json.dumps({k: v[1]["train"] for k, v in SCRIPTS.items()})}; test: {args.test} episodes, root seed {TEST_SEED},
unseen objects {json.dumps({k: v[1]["test"] for k, v in SCRIPTS.items()})}. Frames per primitive
({", ".join(PRIMITIVES)}): train {train_frames.tolist()}, test {test_frames.tolist()}.

| recogniser | normalised per-frame accuracy (test) | DeepDynamicHand (video) |
|---|---|---|
| LSTM 256/256/128 on glove + proprioception (float16 weights as shipped) | {lstm[0]:.3f} | {PAPER["lstm"]:.2f} |
| per-frame SVM (RBF, balanced, 6000 training frames) | {svm[0]:.3f} | {PAPER["svm"]:.2f} |

Per-class recall, LSTM: {json.dumps({k: round(v, 3) for k, v in lstm[1].items()})}

Per-class recall, SVM: {json.dumps({k: round(v, 3) for k, v in svm[1].items()})}

LSTM confusion (rows normalised):

{table(lstm[2])}
SVM confusion (rows normalised):

{table(svm[2])}
Times (s): {json.dumps(times)}. LSTM training loss per epoch: {[round(v, 3) for v in history]}.
"""
    atomic_write_text(out / "RESULTS.md", page)
    print(page)


if __name__ == "__main__":
    main()
