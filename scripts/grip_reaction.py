"""Does a SlipHold-v2 (or -v3, -v4) policy react to the disturbance, or hold a grip it picks at the hand-over?

Plays each ``--policies`` entry (a safe policy directory or a baseline name) on ``--episodes``
development episodes (root ``--seed``, never the leaderboard spec's) and compares, per
disturbed episode, the mean grip action over the second before the disturbance starts with
the mean over 0.3-1.3 s after it (the slewed grip needs 0.3 s from nominal to full): the
mean paired change with its 95 % t interval over episodes. It also gives the mean grip per
object and per fragile flag, over the whole episode, to show what the grip follows instead.

    python scripts/grip_reaction.py --policies out/v2-runs/safe/ppo-tuned-seed0 privileged_disturbance \
        --out docs/leaderboard/SlipHold-v2-reaction.json
"""

from __future__ import annotations

import argparse
import collections
import json
import pathlib

import gymnasium as gym
import numpy as np
from scipy import stats
from tqdm import tqdm

import softgrasp_gym  # noqa: F401
from softgrasp_gym.agents.evaluation import episode_seeds, load_policy
from softgrasp_gym.tasks.slip_hold_v2 import disturbance_start

ENV_IDS = ("softgrasp/SlipHold-v2", "softgrasp/SlipHold-v3", "softgrasp/SlipHold-v4")  # the tasks with a disturbance clock
BEFORE = (-1.0, 0.0)  # s around the disturbance start
AFTER = (0.3, 1.3)


def episode(loaded, env: gym.Env, seed: int) -> dict:
    """One deterministic episode of ``env``: the grip actions, their times and what was drawn."""
    obs, _ = env.reset(seed=seed)
    sim = env.unwrapped.sim
    grips, times, state, first = [], [], None, True
    while True:
        batch = {key: np.asarray(value)[None] for key, value in obs.items()}
        action, state = loaded.policy.predict(batch, state=state, episode_start=np.array([first]), deterministic=True)
        first = False
        grips.append(float(np.clip(action[0, 0], -1.0, 1.0)))
        times.append(sim.time)
        obs, _, terminated, truncated, info = env.step(action[0])
        if terminated or truncated:
            break
    start = disturbance_start(sim.perturbations)
    grips, times = np.array(grips), np.array(times)
    record = {"seed": seed, "object": info["object"], "fragile": bool(info["fragile"]), "scenario": info["scenario"],
              "success": bool(info["is_success"]), "mean_grip": float(grips.mean()), "change": None}
    if start is not None:
        before = grips[(times >= start + BEFORE[0]) & (times < start + BEFORE[1])]
        after = grips[(times >= start + AFTER[0]) & (times < start + AFTER[1])]
        if before.size and after.size:  # the episode lasted into the window after the start
            record["change"] = float(after.mean() - before.mean())
    return record


def t_interval(values: list[float]) -> list[float]:
    if len(values) < 2:
        return [float("nan")] * 2
    half = stats.t.ppf(0.975, len(values) - 1) * np.std(values, ddof=1) / np.sqrt(len(values))
    return [float(np.mean(values) - half), float(np.mean(values) + half)]


def summary(records: list[dict]) -> dict:
    changes = [r["change"] for r in records if r["change"] is not None]
    by_object, by_flag = collections.defaultdict(list), collections.defaultdict(list)
    for r in records:
        by_object[r["object"]].append(r["mean_grip"])
        by_flag["fragile" if r["fragile"] else "sturdy"].append(r["mean_grip"])
    return {
        "episodes": len(records),
        "success_rate": float(np.mean([r["success"] for r in records])),
        "disturbed_episodes": len(changes),
        "grip_change_after_disturbance": float(np.mean(changes)) if changes else None,
        "grip_change_ci95": t_interval(changes),
        "mean_grip_by_object": {k: [float(np.mean(v)), len(v)] for k, v in sorted(by_object.items())},
        "mean_grip_by_flag": {k: [float(np.mean(v)), len(v)] for k, v in sorted(by_flag.items())},
        "episode_grip_spread": float(np.std([r["mean_grip"] for r in records])),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policies", nargs="+", required=True)
    parser.add_argument("--episodes", type=int, default=30)
    parser.add_argument("--seed", type=int, default=4242, help="root of the development episodes")
    parser.add_argument("--env", default=ENV_IDS[0], choices=ENV_IDS)
    parser.add_argument("--out", type=pathlib.Path, required=True)
    args = parser.parse_args()
    if args.episodes < 2:
        parser.error(f"--episodes must be >= 2 for an interval, got {args.episodes}")
    results = {"env_id": args.env, "root_seed": args.seed, "before_s": BEFORE, "after_s": AFTER, "policies": {}}
    for spec in args.policies:
        loaded = load_policy(spec, args.env, {})
        env = loaded.setup.wrap(gym.make(args.env, **loaded.env_options({})))
        try:
            records = [episode(loaded, env, seed) for seed in tqdm(episode_seeds(args.seed, args.episodes), desc=spec)]
        finally:
            env.close()
        results["policies"][spec] = {**summary(records), "records": records}
        s = results["policies"][spec]
        print(f"{spec}: success {s['success_rate']:.3f}; grip change after the disturbance "
              f"{s['grip_change_after_disturbance']:+.3f} {s['grip_change_ci95']} over {s['disturbed_episodes']} episodes; "
              f"by object {s['mean_grip_by_object']}; by flag {s['mean_grip_by_flag']}")
    args.out.write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
