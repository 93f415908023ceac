"""When does reacting early pay on SlipHold-v2's task? The privileged reactions against the sag's speed and the physics.

SlipHold-v2's design acceptance (issue 18) asks that the squeeze at the disturbance start
beat the squeeze 0.5 s later and the one at the labelled slip onset by 10 points each. It is
missed on physics v1 (SlipHold-v2) and v2 (SlipHold-v3). This script plays the three
privileged reactions and NoReaction on SlipHold-v2's task on the development episodes
(``--seed`` 31337, never the specs' seeds), for each physics in ``--physics`` (v0: rigid
pads, Coulomb friction; v2: the compliant pads and velocity-strengthening friction of
SlipHold-v3) and each sag duration in ``--sag-ramps`` (``weak_ramp`` of the scenario spec,
s; the task's own is 0.5-2 s, the papers' 3-6 s). Everything else is the task's (loads and
pulls ramped over 0.5 s). Success rates come with Wilson 95 % intervals and by scenario.
``--policies`` plays other leaderboard baselines instead (e.g. ``predictor_trigger`` with
``--predictor``, ``fragile_flag``).

    python scripts/reaction_timing.py [--episodes 60] [--physics v0,v2] [--sag-ramps 0.5:2.0,0.3:0.6,0.15:0.3]
                                      [--policies P,...] [--predictor NAME] [--workers 2]
                                      [--out docs/leaderboard/reaction-timing.json]
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import json
import pathlib
from concurrent.futures import ProcessPoolExecutor

from tqdm import tqdm

from softgrasp_gym.agents.evaluation import BASELINES, evaluate
from softgrasp_gym.leaderboard import git_commit, wilson
from softgrasp_gym.physics.versions import PHYSICS
from softgrasp_gym.tasks.slip_hold_v2 import V2_SCENARIO_SPEC

ENV_ID = "softgrasp/SlipHold-v2"
POLICIES = ("privileged_disturbance", "privileged_disturbance_late", "privileged_slip_onset", "no_reaction")
LABELS = {"privileged_disturbance": "at the disturbance start", "privileged_disturbance_late": "0.5 s later",
          "privileged_slip_onset": "at the slip onset", "no_reaction": "NoReaction",
          "predictor_trigger": "PredictorTrigger", "fragile_flag": "fragile-flag rule", "max_grip": "MaxGrip"}


def sag_ramp(text: str) -> tuple[float, float]:
    """``LO:HI`` (s) -> ``(LO, HI)``; argparse error for anything else."""
    try:
        lo, hi = (float(part) for part in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"sag ramp {text!r} is not LO:HI in seconds, e.g. 0.5:2.0") from None
    if not 0 < lo <= hi:
        raise argparse.ArgumentTypeError(f"sag ramp {text!r} needs 0 < LO <= HI")
    return lo, hi


def run(job: tuple[str, tuple[float, float], str, int, int, str | None]) -> dict:
    physics, ramp, policy, episodes, seed, predictor = job
    predictor = predictor if policy == "predictor_trigger" else None  # the other baselines take none
    spec = dataclasses.replace(V2_SCENARIO_SPEC, weak_ramp=ramp)
    result = evaluate(policy, ENV_ID, episodes, seed, {"physics": physics, "scenario_spec": spec}, predictor)
    records = result["records"]
    wins = sum(r["success"] for r in records)
    by_scenario = collections.defaultdict(lambda: [0, 0])
    for r in records:
        by_scenario[r["scenario"]][0] += int(r["success"])
        by_scenario[r["scenario"]][1] += 1
    return {"physics": physics, "sag_ramp": list(ramp), "policy": policy, "predictor": predictor, "episodes": len(records),
            "success_rate": wins / len(records), "ci95": list(wilson(wins, len(records))),
            "drop_rate": result["metrics"]["drop_rate"], "crush_rate": result["metrics"]["crush_rate"],
            "by_scenario": {name: f"{k}/{n}" for name, (k, n) in sorted(by_scenario.items())}}


def table(rows: list[dict]) -> str:
    lines = ["| physics | sag ramp (s) | reaction | success [95 %] | drops | crushes | won by scenario |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        lo, hi = r["ci95"]
        scenarios = ", ".join(f"{k} {v}" for k, v in r["by_scenario"].items())
        name = LABELS.get(r["policy"], r["policy"]) + (f" ({r['predictor']})" if r.get("predictor") else "")
        lines.append(f"| {r['physics']} | {r['sag_ramp'][0]}-{r['sag_ramp'][1]} | {name} | "
                     f"{r['success_rate']:.3f} [{lo:.3f}, {hi:.3f}] | {r['drop_rate']:.3f} | {r['crush_rate']:.3f} | "
                     f"{scenarios} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=60)
    parser.add_argument("--seed", type=int, default=31337, help="root of the development episode seeds")
    parser.add_argument("--physics", default="v0,v2", help="comma-separated physics versions")
    parser.add_argument("--sag-ramps", default="0.5:2.0,0.3:0.6,0.15:0.3", help="comma-separated LO:HI sag durations (s)")
    parser.add_argument("--policies", default=",".join(POLICIES), help="comma-separated leaderboard baselines")
    parser.add_argument("--predictor", default=None, help="predictor_trigger's predictor (name or directory)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("docs/leaderboard/reaction-timing.json"))
    args = parser.parse_args()
    physics = args.physics.split(",")
    unknown = sorted(set(physics) - set(PHYSICS))
    if unknown:
        parser.error(f"--physics: unknown versions {unknown}; expected from {sorted(PHYSICS)}")
    if args.episodes < 1 or args.workers < 1:
        parser.error(f"--episodes and --workers must be >= 1, got {args.episodes} and {args.workers}")
    policies = args.policies.split(",")
    unknown = sorted(set(policies) - set(BASELINES))
    if unknown:
        parser.error(f"--policies: unknown baselines {unknown}; expected from {list(BASELINES)}")
    if args.predictor is not None and "predictor_trigger" not in policies:
        parser.error(f"--predictor {args.predictor!r} is read only by predictor_trigger, which --policies {args.policies!r} lacks")
    try:
        ramps = [sag_ramp(text) for text in args.sag_ramps.split(",")]
    except argparse.ArgumentTypeError as error:
        parser.error(f"--sag-ramps: {error}")
    jobs = [(p, ramp, policy, args.episodes, args.seed, args.predictor)
            for p in physics for ramp in ramps for policy in policies]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(tqdm(pool.map(run, jobs), total=len(jobs), desc="configurations"))
    out = {"env_id": ENV_ID, "seed": args.seed, "episodes": args.episodes, "commit": git_commit(), "rows": rows}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=1) + "\n")
    args.out.with_suffix(".md").write_text(table(rows) + "\n")
    print(table(rows))


if __name__ == "__main__":
    main()
