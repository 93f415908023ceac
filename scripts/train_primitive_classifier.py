"""Train the small-CNN RGB primitive classifier (agents/primitives.py) on training configurations.

Stands in for the chapter's YOLOv2 crop + fine-tuned Inception-v3 (95 % on its 36 objects'
videos): a 3-block CNN from the 96 x 96 ``ObjectView`` image of PrimitiveSelect-v0 (rendered at
reset, before the hand moves) to the configuration's human label. Images come from
``--episodes`` seeded resets on the household *training* objects (seeds
``SeedSequence(root_seed).spawn``); the last ``--validation`` share of them is held out to
report the accuracy on unseen configurations of the training objects. The test objects are
never rendered here (their accuracy comes from the leaderboard rollouts).

    python scripts/train_primitive_classifier.py --out docs/primitives/classifier
"""

from __future__ import annotations

import argparse
import os
import pathlib
import sys
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

import softgrasp_gym  # noqa: E402, F401
from softgrasp_gym.agents.evaluation import episode_seeds  # noqa: E402
from softgrasp_gym.agents.primitives import PrimitiveClassifier, save_classifier, train_classifier  # noqa: E402
from softgrasp_gym.controllers.primitives import PRIMITIVE_NAMES  # noqa: E402
from softgrasp_gym.leaderboard import git_commit  # noqa: E402
from softgrasp_gym.wrappers.primitives import VIEW, ObjectView  # noqa: E402

SIZE = (96, 96)


def render_dataset(root_seed: int, episodes: int) -> tuple[np.ndarray, np.ndarray]:
    env = ObjectView(gym.make("softgrasp/PrimitiveSelect-v0", objects="household_train"), "rgb", SIZE)
    images, labels = [], []
    for seed in tqdm(episode_seeds(root_seed, episodes), unit="image", desc="render"):
        obs, info = env.reset(seed=seed)
        images.append(obs["rgb"])
        labels.append(PRIMITIVE_NAMES.index(info["configuration"]["label"]))
    env.close()
    return np.stack(images), np.array(labels)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=1500)
    parser.add_argument("--validation", type=float, default=0.2)
    parser.add_argument("--root-seed", type=int, default=20261302)
    parser.add_argument("--seed", type=int, default=0, help="training seed (weights, batches, augmentation)")
    parser.add_argument("--epochs", type=int, default=30)
    parser.add_argument("--out", type=pathlib.Path, required=True)
    args = parser.parse_args(argv)
    images, labels = render_dataset(args.root_seed, args.episodes)
    n_train = int(round(len(images) * (1 - args.validation)))
    start = time.perf_counter()
    net = train_classifier(images[:n_train], labels[:n_train], args.seed, epochs=args.epochs)
    seconds = time.perf_counter() - start
    config = {
        "command": " ".join(["python", *sys.argv]), "commit": git_commit(), "root_seed": args.root_seed,
        "seed": args.seed, "episodes": args.episodes, "train_images": n_train, "validation_images": len(images) - n_train,
        "epochs": args.epochs, "image_size": list(SIZE), "view": {"lookat": list(VIEW[0]), "distance": VIEW[1],
                                                               "azimuth": VIEW[2], "elevation": VIEW[3]},
        "classes": list(PRIMITIVE_NAMES), "train_seconds": seconds,
    }
    save_classifier(net, args.out, config)
    classifier = PrimitiveClassifier(args.out)
    predicted = np.concatenate([classifier.logits(images[i : i + 256]).argmax(1) for i in range(0, len(images), 256)])
    config["train_accuracy"] = float(np.mean(predicted[:n_train] == labels[:n_train]))
    config["validation_accuracy"] = float(np.mean(predicted[n_train:] == labels[n_train:]))
    save_classifier(net, args.out, config)
    print(f"train accuracy {config['train_accuracy']:.3f}, validation {config['validation_accuracy']:.3f} "
          f"({len(images) - n_train} held-out configurations of the training objects), {seconds:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
