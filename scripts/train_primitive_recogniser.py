"""Generate labelled action-primitive episodes, train the recognisers, evaluate them on episodes
of unseen seeds and objects beside the simplest baselines, write the networks and a results page.

    MUJOCO_GL=egl python scripts/train_primitive_recogniser.py [--train 90] [--test 60]
        [--imu-layout arapi16] [--inputs glove+proprio] [--frames | --no-frames]
        [--train-seed 1501] [--test-seed 1503] [--epochs 40] [--frame-epochs 40] [--stride 2]
        [--out softgrasp_gym/predictor/weights/softhand-arapi16-primitive-lstm]
        [--frame-out softgrasp_gym/predictor/weights/softhand-arapi16-primitive-cnn-lstm]
        [--data /tmp/primitive-episodes]

Trained and compared (seed 0 for every learner, one CPU thread):

* the glove LSTM 256/256/128 on ``--inputs`` (written to ``--out``);
* with ``--frames`` (the default), the CNN+LSTM on the 48x48 frames, every ``--stride``-th
  sample, each prediction held to the next frame (written to ``--frame-out``), and a per-frame
  SVM on the frames' pixels (average-pooled to 12x12);
* the per-frame SVM on ``--inputs`` (RBF, balanced, 6000 training frames);
* two baselines that read no sensor: the majority class and the time lookup (the most common
  training label at each step index; plainly and class-balanced).

Figures: normalised per-frame accuracy on the test file, with 95 % bootstrap intervals over
test episodes (2000 resamples, the same for every recogniser) and paired intervals of the
differences. The networks' figures are those of the saved (float16) weights, loaded back.
The page goes to ``RESULTS.md`` (and ``results.json``) in ``--out`` and ``--frame-out``.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import shlex
import subprocess
import sys
import time

import numpy as np
import torch

from softgrasp_gym.datasets.primitive_episodes import (
    CAMERA,
    INPUT_SETS,
    SCRIPTS,
    features,
    generate,
    load_episodes,
)
from softgrasp_gym.io import atomic_write_text
from softgrasp_gym.physics.primitive_labels import PRIMITIVES
from softgrasp_gym.predictor.primitive_recogniser import (
    HIDDEN,
    bootstrap_accuracies,
    episode_confusions,
    interval,
    load_recogniser,
    majority_class,
    normalised_accuracy,
    predict_frames,
    predict_lstm,
    predict_time_lookup,
    save_recogniser,
    time_lookup,
    train_frames,
    train_lstm,
    train_svm,
)
from softgrasp_gym.sensors.imu import LAYOUTS

NET_SEED, N_BOOT, SVM_FRAMES, POOL = 0, 2000, 6000, 4
PAPER = {"lstm": "0.85", "svm": "0.66"}


def table(confusion: np.ndarray) -> str:
    head = "| true \\ predicted | " + " | ".join(PRIMITIVES) + " |\n|---|" + "---|" * len(PRIMITIVES) + "\n"
    return head + "".join(f"| {p} | " + " | ".join(f"{v:.2f}" for v in row) + " |\n" for p, row in zip(PRIMITIVES, confusion))


def pooled(frames: np.ndarray) -> np.ndarray:
    """(T, H, W, 3) uint8 -> (T, H/POOL * W/POOL * 3) float32 block means (the pixel SVM's input)."""
    t, h, w, c = frames.shape
    x = frames[:, : h - h % POOL, : w - w % POOL].astype(np.float32) / 255.0
    return x.reshape(t, h // POOL, POOL, w // POOL, POOL, c).mean(axis=(2, 4)).reshape(t, -1)


def git_state() -> str:
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True, text=True,
                               check=True).stdout.strip()  # fmt: skip
    except (OSError, subprocess.CalledProcessError):
        return "unknown (not a git checkout)"
    return commit + (" (with uncommitted changes)" if dirty else " (clean tree)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--train", type=int, default=90)
    parser.add_argument("--test", type=int, default=60)
    parser.add_argument("--imu-layout", default="arapi16", choices=sorted(LAYOUTS))
    parser.add_argument("--inputs", default="glove+proprio", choices=sorted(INPUT_SETS))
    parser.add_argument("--frames", action=argparse.BooleanOptionalAction, default=True)
    parser.add_argument("--train-seed", type=int, default=1501)
    parser.add_argument("--test-seed", type=int, default=1503)
    parser.add_argument("--epochs", type=int, default=40)
    parser.add_argument("--frame-epochs", type=int, default=40)
    parser.add_argument("--stride", type=int, default=2)
    parser.add_argument("--out", default="softgrasp_gym/predictor/weights/softhand-arapi16-primitive-lstm")
    parser.add_argument("--frame-out", default="softgrasp_gym/predictor/weights/softhand-arapi16-primitive-cnn-lstm")
    parser.add_argument("--data", default="/tmp/primitive-episodes")
    args = parser.parse_args()
    if min(args.train, args.test, args.epochs, args.frame_epochs, args.stride) < 1:
        parser.error("--train, --test, --epochs, --frame-epochs and --stride must be >= 1")
    if args.train_seed == args.test_seed:
        parser.error("--train-seed and --test-seed must differ")
    torch.set_num_threads(1)
    command = "MUJOCO_GL=egl python " + shlex.join(["scripts/train_primitive_recogniser.py", *sys.argv[1:]])
    commit = git_state()
    data, times = pathlib.Path(args.data), {}
    outs = [pathlib.Path(args.out)] + ([pathlib.Path(args.frame_out)] if args.frames else [])
    files = {}
    for split, n, seed in (("train", args.train, args.train_seed), ("test", args.test, args.test_seed)):
        start = time.perf_counter()
        files[split] = data / f"{split}-{args.imu_layout}-{seed}-{n}{'-frames' if args.frames else ''}.h5"
        generate(files[split], n, seed, split, imu_layout=args.imu_layout, frames=args.frames, progress=True)
        times[f"generate_{split}"] = round(time.perf_counter() - start, 1)
    train, _ = load_episodes(files["train"])
    test, _ = load_episodes(files["test"])
    xs, ys = [features(e, args.inputs) for e in train], [e["label"].astype(np.int64) for e in train]
    xt, yt = [features(e, args.inputs) for e in test], [e["label"].astype(np.int64) for e in test]
    common = {"primitives": list(PRIMITIVES), "imu_layout": args.imu_layout, "net_seed": NET_SEED,
              "train_root_seed": args.train_seed, "train_episodes": args.train,
              "test_root_seed": args.test_seed, "test_episodes": args.test}  # fmt: skip
    predictions, notes = {}, {}

    start = time.perf_counter()
    model, norm, history = train_lstm(xs, ys, NET_SEED, epochs=args.epochs, progress=True)
    times["train_glove_lstm"] = round(time.perf_counter() - start, 1)
    save_recogniser(args.out, model, norm, {**common, "inputs": args.inputs, "n_inputs": int(xs[0].shape[1]),
                                            "hidden": list(HIDDEN), "epochs": args.epochs, "final_loss": history[-1]})
    model, norm, glove_config = load_recogniser(args.out)
    predictions["glove_lstm"] = predict_lstm(model, norm, xt)
    notes["glove_lstm"] = f"LSTM 256/256/128 on {args.inputs} ({xs[0].shape[1]} inputs, float16 weights as shipped)"
    frame_history = None
    if args.frames:
        start = time.perf_counter()
        frames = [e["frame"] for e in train]
        model, norm, frame_history = train_frames(frames, ys, NET_SEED, stride=args.stride, epochs=args.frame_epochs,
                                                  progress=True)  # fmt: skip
        times["train_frame_cnn_lstm"] = round(time.perf_counter() - start, 1)
        save_recogniser(args.frame_out, model, norm, {**common, "inputs": "frames", "stride": args.stride,
                                                      "hidden": list(HIDDEN), "epochs": args.frame_epochs,
                                                      "final_loss": frame_history[-1]})  # fmt: skip
        model, norm, _ = load_recogniser(args.frame_out)
        predictions["frame_cnn_lstm"] = predict_frames(model, norm, [e["frame"] for e in test], args.stride)
        notes["frame_cnn_lstm"] = (f"CNN + LSTM 256/256/128 on 48x48 frames, every {args.stride}. sample "
                                   "(float16 weights as shipped)")
        start = time.perf_counter()
        svm = train_svm([pooled(f) for f in frames], ys, NET_SEED, max_frames=SVM_FRAMES)
        predictions["frame_svm"] = [svm.predict(pooled(e["frame"])) for e in test]
        times["frame_svm"] = round(time.perf_counter() - start, 1)
        notes["frame_svm"] = f"per-frame SVM on pixels (12x12 block means, RBF, balanced, {SVM_FRAMES} training frames)"
        del frames
    start = time.perf_counter()
    svm = train_svm(xs, ys, NET_SEED, max_frames=SVM_FRAMES)
    predictions["glove_svm"] = [svm.predict(x) for x in xt]
    times["glove_svm"] = round(time.perf_counter() - start, 1)
    notes["glove_svm"] = f"per-frame SVM on {args.inputs} (RBF, balanced, {SVM_FRAMES} training frames)"
    lengths = [len(y) for y in yt]
    predictions["majority"] = [np.full(n, majority_class(ys)) for n in lengths]
    notes["majority"] = f"majority class ({PRIMITIVES[majority_class(ys)]}), no sensor"
    predictions["time_lookup"] = predict_time_lookup(time_lookup(ys), lengths)
    notes["time_lookup"] = "time lookup: most common training label at the step index, no sensor"
    predictions["time_lookup_balanced"] = predict_time_lookup(time_lookup(ys, balanced=True), lengths)
    notes["time_lookup_balanced"] = "time lookup, class-balanced (label counts weighted as the losses), no sensor"

    confusions = {k: episode_confusions(yt, p) for k, p in predictions.items()}
    boots = bootstrap_accuracies(confusions, N_BOOT, seed=NET_SEED)
    y_all = np.concatenate(yt)
    results = {}
    for name, p in predictions.items():
        mean, recalls, confusion = normalised_accuracy(y_all, np.concatenate(p))
        results[name] = {"accuracy": mean, "ci95": interval(boots[name]), "recalls": recalls,
                         "confusion": confusion.round(4).tolist()}  # fmt: skip
    learners = [k for k in ("frame_cnn_lstm", "glove_lstm", "frame_svm", "glove_svm") if k in results]
    best_baseline = max(("majority", "time_lookup", "time_lookup_balanced"), key=lambda k: results[k]["accuracy"])
    pairs = [(a, b) for i, a in enumerate(learners) for b in learners[i + 1:]] + [(a, best_baseline) for a in learners]
    diffs = {f"{a} - {b}": (results[a]["accuracy"] - results[b]["accuracy"], interval(boots[a] - boots[b])) for a, b in pairs}
    paper = {"frame_cnn_lstm": PAPER["lstm"], "glove_lstm": PAPER["lstm"] + " (video)", "frame_svm": PAPER["svm"],
             "glove_svm": PAPER["svm"] + " (video)"}  # fmt: skip
    train_frames_n = np.bincount(np.concatenate(ys), minlength=len(PRIMITIVES))
    test_frames_n = np.bincount(y_all, minlength=len(PRIMITIVES))
    rows = "".join(f"| {notes[k]} | {r['accuracy']:.3f} | [{r['ci95'][0]:.3f}, {r['ci95'][1]:.3f}] | {paper.get(k, '-')} |\n"
                   for k, r in results.items())  # fmt: skip
    diff_rows = "".join(f"| {k} | {d:+.3f} | [{lo:+.3f}, {hi:+.3f}] |\n" for k, (d, (lo, hi)) in diffs.items())
    recall_rows = "".join(f"| {k} | " + " | ".join(f"{r['recalls'].get(p, float('nan')):.2f}" for p in PRIMITIVES) + " |\n"
                          for k, r in results.items())  # fmt: skip
    confusion_text = "".join(f"{notes[k]}:\n\n{table(np.array(results[k]['confusion']))}\n"
                             for k in (*learners, "time_lookup_balanced"))  # fmt: skip
    frame_text = (f"Frames: 48x48 RGB from the free camera {json.dumps(CAMERA)} (look-at m, distance m, azimuth, "
                  f"elevation deg; `datasets/primitive_episodes.CAMERA`). The CNN+LSTM trains on every {args.stride}. "
                  f"sample from a random phase per episode and epoch ({args.frame_epochs} epochs) and is evaluated "
                  f"on samples 0, {args.stride}, {2 * args.stride}, ..., each prediction held for the next "
                  f"{args.stride - 1} sample(s), so every recogniser is scored on every test sample.\n\n"
                  if args.frames else "No frames (`--no-frames`).\n\n")
    page = f"""# Action-primitive recognition (issue 15): {args.imu_layout} glove, inputs {args.inputs}

Written by `{command}` at commit {commit}, one CPU thread. Train: {args.train} episodes, root seed
{args.train_seed}, objects {json.dumps({k: v[1]["train"] for k, v in SCRIPTS.items()})}; test:
{args.test} episodes, root seed {args.test_seed}, unseen objects
{json.dumps({k: v[1]["test"] for k, v in SCRIPTS.items()})}. Samples per primitive
({", ".join(PRIMITIVES)}): train {train_frames_n.tolist()}, test {test_frames_n.tolist()}.

{frame_text}Normalised per-frame accuracy (mean per-class recall) on all {len(y_all)} test samples; 95 %
intervals: percentiles of {N_BOOT} bootstrap resamples of the {args.test} test episodes (the same resamples
for every row).

| recogniser | normalised accuracy | 95 % interval | DeepDynamicHand |
|---|---|---|---|
{rows}
Paired differences (same resamples; an interval that excludes 0 tells the two apart):

| difference | value | 95 % interval |
|---|---|---|
{diff_rows}
Per-class recall:

| recogniser | {" | ".join(PRIMITIVES)} |
|---|{"---|" * len(PRIMITIVES)}
{recall_rows}
Confusion matrices (rows: true primitive, normalised; columns: predicted):

{confusion_text}Times (s): {json.dumps(times)}.
Glove LSTM training loss per epoch: {[round(v, 3) for v in history]}.
""" + (f"Frame CNN+LSTM training loss per epoch: {[round(v, 3) for v in frame_history]}.\n" if frame_history else "")
    summary = {"command": command, "commit": commit, "times": times, "results": results,
               "differences": {k: {"value": d, "ci95": ci} for k, (d, ci) in diffs.items()},
               "glove_sha256": glove_config["sha256"]}  # fmt: skip
    for out in outs:
        atomic_write_text(out / "RESULTS.md", page)
        atomic_write_text(out / "results.json", json.dumps(summary, indent=1, sort_keys=True) + "\n")
    print(page)


if __name__ == "__main__":
    main()
