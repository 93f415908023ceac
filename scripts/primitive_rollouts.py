"""Seeded rollouts of a policy on PrimitiveSelect or ReactiveAdapt (v0, or v1 on physics v2), one record per episode.

Episode ``i`` is reset with the ``i``-th seed of ``SeedSequence(root_seed).spawn(episodes)``
(the leaderboards' seeds), so every policy meets the same configurations. Policies:

* PrimitiveSelect: ``fixed:NAME`` (one primitive), ``label`` (the configuration's human label:
  a perfect classifier), ``kind:FILE`` (the best primitive of the object's kind, a JSON table
  made from training rollouts by ``scripts/primitive_results.py``), ``classifier:DIR`` (the
  RGB classifier of ``scripts/train_primitive_classifier.py``);
* ReactiveAdapt: ``adapt:I`` (basis adaptation ``I``; 0 = no reaction), ``covariation``,
  ``correction`` (privileged: the basis adaptation nearest to undoing the configuration's
  localisation error, what a perfect reaction would pick), ``sb3:ZIP`` (a model trained by
  ``scripts/train_reaction.py``, on the ``OneDecision`` view).

Each record: seed, object, kind, label, yaw, error, primitive, adaptation, success, dropped,
unavailable, detected, the detection step and MuJoCo's first hand contact (object or table)
in control periods since the primitive started (PrimitiveSelect only), steps, physics error.

    python scripts/primitive_rollouts.py --env softgrasp/PrimitiveSelect-v0 --objects household_test \\
        --episodes 111 --root-seed 20261313 --policy fixed:top --out runs/primitives/test/fixed-top.json
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import sys
import time
from concurrent.futures import ProcessPoolExecutor

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

import softgrasp_gym  # noqa: E402, F401
from softgrasp_gym.agents.evaluation import episode_seeds  # noqa: E402
from softgrasp_gym.controllers.primitives import PRIMITIVE_NAMES  # noqa: E402
from softgrasp_gym.io import atomic_write_text  # noqa: E402
from softgrasp_gym.leaderboard import git_commit  # noqa: E402
from softgrasp_gym.models.household import HOUSEHOLD  # noqa: E402
from softgrasp_gym.models.objects import resolve_objects  # noqa: E402
from softgrasp_gym.wrappers.primitives import ObjectView  # noqa: E402

ENVS = tuple(f"softgrasp/{task}-v{version}" for version in (0, 1)
             for task in ("PrimitiveSelect", "ReactiveAdapt", "ReactiveAdaptContinuous"))


def make_policy(spec: str, env: gym.Env):
    """``(obs, info) -> action`` for a policy spec (see the module doc)."""
    from softgrasp_gym.agents import primitives as baselines

    kind, _, arg = spec.partition(":")
    if kind == "fixed":
        policy = baselines.FixedPrimitive(arg)
        return lambda obs, info: policy.index
    if kind == "label":
        return lambda obs, info: PRIMITIVE_NAMES.index(info["configuration"]["label"])
    if kind == "kind":
        table = json.loads(pathlib.Path(arg).read_text())["best"]
        return lambda obs, info: PRIMITIVE_NAMES.index(table[HOUSEHOLD[info["object"]].kind])
    if kind == "classifier":
        policy = baselines.PrimitiveClassifier(arg)
        return lambda obs, info: int(policy.predict({"rgb": obs["rgb"][None]})[0][0])
    if kind == "adapt":
        policy = baselines.ConstantAdaptation(int(arg))
        return lambda obs, info: policy.index
    if kind == "covariation":
        policy = baselines.Covariation(env.unwrapped.options.hand_name)
        return lambda obs, info: int(policy.predict({k: v[None] for k, v in obs.items()})[0][0])
    if kind == "correction":
        return correction
    if kind == "sb3":
        from stable_baselines3 import DQN, PPO

        from softgrasp_gym.wrappers.primitives import reaction_features

        run = json.loads((pathlib.Path(arg).parent / "run.json").read_text())
        model = {"dqn": DQN, "ppo": PPO}[run["algo"]].load(arg, device="cpu")
        return lambda obs, info: model.predict(reaction_features(obs), deterministic=True)[0]
    raise ValueError(f"unknown policy {spec!r}")


def correction(obs, info) -> int:
    """The basis adaptation nearest to the move that undoes the localisation error (the start
    was planned on an object believed ``error`` away from where it is)."""
    from softgrasp_gym.controllers.covariation import BASIS
    from softgrasp_gym.controllers.primitives import hand_axes, primitive
    from softgrasp_gym.controllers.reactions import approach_basis

    p = primitive(info["primitive"])
    move = approach_basis(p, hand_axes(p)) @ -np.array([*info["configuration"]["error"], 0.0])
    return int(np.argmin(np.linalg.norm(BASIS - move, axis=1)))


def first_contact(sim) -> bool:
    """Whether any hand geom touches the object or the table (MuJoCo's contact list)."""
    hand, obj = sim.geom_masks()
    table = sim.model.geom(sim.blueprint.table_geom).id
    geoms = sim.data.contact.geom[: sim.data.ncon]
    if len(geoms) == 0:
        return False
    other = np.where(hand[geoms[:, 0]], geoms[:, 1], geoms[:, 0])
    return bool((hand[geoms].any(axis=1) & (obj[other] | (other == table))).any())


def run_chunk(env_id: str, options: dict, policy_spec: str, seeds: list[int]) -> list[dict]:
    import torch

    torch.set_num_threads(1)
    env = gym.make(env_id, **options)
    if policy_spec.startswith("classifier:"):
        env = ObjectView(env, "rgb", (96, 96))
    policy = make_policy(policy_spec, env)
    selects = "PrimitiveSelect" in env_id
    records = []
    for seed in seeds:
        obs, info = env.reset(seed=seed)
        task = env.unwrapped.task
        action = policy(obs, info)
        contact, steps, done = None, 0, False
        while not done:
            obs, reward, terminated, truncated, info = env.step(action)
            steps += 1
            done = terminated or truncated
            grasp = task.grasp
            if contact is None and grasp is not None and selects and first_contact(task.sim):
                contact = grasp.steps
        config = info["configuration"]
        records.append({
            "seed": seed, "object": info["object"], "kind": HOUSEHOLD[info["object"]].kind if info["object"] in HOUSEHOLD else "",
            "label": config["label"], "yaw": config["yaw"], "error": config["error"], "primitive": info["primitive"],
            "adaptation": info.get("adaptation"), "success": bool(info["is_success"]), "dropped": bool(info["dropped"]),
            "unavailable": bool(info["unavailable"]), "detected": info["detected"], "detection_step": info["detection_step"],
            "contact_step": contact, "phase": info["grasp_phase"], "steps": steps,
            "physics_error": info.get("physics_error", ""),
        })
    env.close()
    return records


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", choices=ENVS, required=True)
    parser.add_argument("--objects", required=True, help="an object group or comma-separated names")
    parser.add_argument("--options", default="{}", help="more gym.make options, as JSON")
    parser.add_argument("--episodes", type=int, required=True)
    parser.add_argument("--root-seed", type=int, required=True)
    parser.add_argument("--policy", required=True)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--chunk", type=int, default=10)
    parser.add_argument("--out", type=pathlib.Path, required=True)
    args = parser.parse_args(argv)
    objects = list(resolve_objects(args.objects.split(",") if "," in args.objects else args.objects))
    options = {"objects": objects, **json.loads(args.options)}
    seeds = episode_seeds(args.root_seed, args.episodes)
    chunks = [seeds[i : i + args.chunk] for i in range(0, len(seeds), args.chunk)]
    start = time.perf_counter()
    results: list[list[dict]] = [[] for _ in chunks]
    with ProcessPoolExecutor(max_workers=args.workers) as pool, tqdm(total=len(seeds), unit="episode",
                                                                      desc=f"{args.policy}") as bar:
        futures = {pool.submit(run_chunk, args.env, options, args.policy, c): i for i, c in enumerate(chunks)}
        for future in futures:
            results[futures[future]] = future.result()
            bar.update(len(chunks[futures[future]]))
    records = [r for chunk in results for r in chunk]
    doc = {
        "command": " ".join(["python", *sys.argv]), "commit": git_commit(), "env_id": args.env,
        "options": options, "root_seed": args.root_seed, "episodes": args.episodes, "policy": args.policy,
        "seconds": time.perf_counter() - start, "records": records,
    }
    atomic_write_text(args.out, json.dumps(doc, indent=1) + "\n")
    print(f"{args.policy}: success {np.mean([r['success'] for r in records]):.3f} over {len(records)} episodes")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
