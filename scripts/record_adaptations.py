"""Record the 13 basis adaptation profiles of the covariation reaction (controllers/data/adaptations.npz).

For each registered hand (in its first glove layout: a hand's layouts share the fingertip
IMUs), covariation primitive (Top, Top-left, Top-right, Lateral) and basis adaptation
``i``, the start is misplaced by ``-BASIS[i]`` (the situation adaptation ``i`` corrects) on
household *training* objects of a kind labelled with that primitive, the approach runs until
the glove detects the contact and the fingertip profile over ``T`` (0.2 s) is recorded, with
the default IMU noise. ``alpha_i`` is the mean of ``--recordings`` profiles (the detected
ones); ``--eval`` more per situation, never averaged in, measure how often the covariation
rule picks the situation's adaptation. Every recording's generator is
``SeedSequence(seed, spawn_key=(hand, primitive, i, r))``.

    python scripts/record_adaptations.py --out softgrasp_gym/controllers/data/adaptations.npz \
        --report docs/primitives/adaptations.md
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import sys
from importlib.metadata import version

import numpy as np
from tqdm import tqdm

from softgrasp_gym.controllers.covariation import BASIS, COVARIATION_PRIMITIVES, select
from softgrasp_gym.controllers.primitives import hand_axes, object_box, primitive, start_pose
from softgrasp_gym.controllers.reactions import approach_basis
from softgrasp_gym.io import atomic_path, atomic_write_text
from softgrasp_gym.leaderboard import git_commit
from softgrasp_gym.models.hands import HANDS
from softgrasp_gym.models.household import KIND_BY_NAME, PLACEMENT_YAWS, TRAIN_OBJECTS, YAW_JITTER
from softgrasp_gym.models.objects import OBJECTS
from softgrasp_gym.sim import ObjectPlacement
from softgrasp_gym.tasks.options import TaskOptions
from softgrasp_gym.tasks.reactive_adapt import ReactiveAdapt
from softgrasp_gym.testing import hand_layouts



def training_placements(name: str) -> list[tuple[str, float]]:
    """(object, yaw in deg) of the training objects whose kind takes primitive ``name``."""
    out = []
    for obj in TRAIN_OBJECTS:
        kind = KIND_BY_NAME[obj.kind]
        out += [(obj.spec.name, yaw) for yaw in PLACEMENT_YAWS[kind.name] if kind.label(math.radians(yaw)) == name]
    return out


def record(task: ReactiveAdapt, name: str, obj: str, yaw: float, move: np.ndarray, rng: np.random.Generator):
    """Profile ``(T, n_tips)`` and whether the glove detected the contact, for a start
    misplaced by ``-move`` (approach basis, m)."""
    p = primitive(name)
    basis = approach_basis(p, hand_axes(p))
    envelope, _ = task.hand_geometry(obj)
    lead = task.timing.approach_speed * task.timing.detector.arming_time
    pos, quat, travel = start_pose(p, envelope, object_box(OBJECTS[obj].parts, yaw), offset=-move @ basis, lead=lead)
    spec = OBJECTS[obj]
    task.sim.reset(rng, [ObjectPlacement(obj, spec.base_mass, spec.friction, yaw=yaw)], {task.sim.hand_names[0]: (pos, quat)})
    task.begin_grasp(obj, p, travel)
    while not task.grasp.needs_adaptation:
        task.grasp.command()
        task.sim.step(0.0)
        task.grasp.observe()
    return task.grasp.profile.copy(), bool(task.grasp.detected)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--recordings", type=int, default=6)
    parser.add_argument("--eval", type=int, default=3)
    parser.add_argument("--seed", type=int, default=13)
    parser.add_argument("--out", type=pathlib.Path, required=True)
    parser.add_argument("--report", type=pathlib.Path, required=True)
    args = parser.parse_args(argv)
    arrays, detected, accuracy, objects, confusion = {}, {}, {}, {}, {}
    jobs = [(h, p) for h in HANDS for p in COVARIATION_PRIMITIVES]
    bar = tqdm(total=len(jobs) * len(BASIS) * (args.recordings + args.eval), unit="recording")
    for hi, hand in enumerate(HANDS):
        options = {"hand": hand, "imu_layout": hand_layouts(hand)[0], "objects": [o.spec.name for o in TRAIN_OBJECTS]}
        task = ReactiveAdapt(TaskOptions.from_kwargs(options))
        dt = task.control_dt
        for pi, name in enumerate(COVARIATION_PRIMITIVES):
            places = training_placements(name)
            objects[name] = sorted({o for o, _ in places})
            samples = max(1, round(task.timing.profile_time / dt))
            tips = len(task.hand_geometry(places[0][0])[1])
            profiles = np.zeros((len(BASIS), args.recordings, samples, tips))
            found = np.zeros((len(BASIS), args.recordings), dtype=bool)
            held_out = []
            for i, move in enumerate(BASIS):
                for r in range(args.recordings + args.eval):
                    rng = np.random.default_rng(np.random.SeedSequence(args.seed, spawn_key=(hi, pi, i, r)))
                    obj, yaw = places[r % len(places)]
                    yaw = math.radians(yaw) + float(rng.uniform(-YAW_JITTER, YAW_JITTER))
                    profile, hit = record(task, name, obj, yaw, move, rng)
                    if r < args.recordings:
                        profiles[i, r], found[i, r] = profile, hit
                    else:
                        held_out.append((i, profile))
                    bar.update()
            templates = np.stack([profiles[i][found[i]].mean(axis=0) if found[i].any() else profiles[i].mean(axis=0)
                                  for i in range(len(BASIS))])
            arrays[f"templates/{hand}/{name}"] = templates.astype(np.float32)
            matrix = np.zeros((len(BASIS), len(BASIS)), dtype=int)
            for i, profile in held_out:
                matrix[i, select(profile, templates, dt)] += 1
            key = f"{hand}/{name}"
            detected[key] = float(found.mean())
            accuracy[key] = float(np.trace(matrix) / matrix.sum())
            confusion[key] = matrix.tolist()
    bar.close()
    meta = {
        "command": " ".join(["python", *sys.argv]),
        "commit": git_commit(),
        "seed": args.seed,
        "recordings": args.recordings,
        "eval_recordings": args.eval,
        "basis": BASIS.tolist(),
        "dt": dt,
        "objects": objects,
        "detected": detected,
        "selection_accuracy": accuracy,
        "confusion": confusion,
        "versions": {"softgrasp-gym": version("softgrasp-gym"), "mujoco": version("mujoco")},
    }
    with atomic_path(args.out) as tmp, open(tmp, "wb") as handle:
        np.savez_compressed(handle, meta=json.dumps(meta), **arrays)
    lines = ["# Basis adaptation profiles", "", f"Recorded by `{meta['command']}` at commit `{meta['commit']}`.", "",
             f"{args.recordings} profiles per situation averaged, {args.eval} held out per situation (13 situations): "
             "how often the covariation rule picks the adaptation that corrects the held-out start (chance 1/13 = 0.077),"
             " and how often the glove detected the contact during the recordings.", "",
             "| hand | primitive | selection accuracy (held out) | contact detected |", "|---|---|---|---|"]
    lines += [f"| {k.split('/')[0]} | {k.split('/')[1]} | {accuracy[k]:.3f} ({int(np.trace(confusion[k]))}/"
              f"{len(BASIS) * args.eval}) | {detected[k]:.3f} |" for k in accuracy]
    atomic_write_text(args.report, "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
