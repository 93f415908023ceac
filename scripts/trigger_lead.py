"""The online predictor's warning on a leaderboard's episodes: lead before each drop, false
triggers on held episodes, with 95 % intervals.

The nominal grip (``no_reaction``) plays every episode of the spec (its seeds, its options)
under :class:`~softgrasp_gym.wrappers.FailurePredictorObservation`, so the predictor sees
the failures as they happen; per episode it records the first trigger, the disturbance start
(SlipHold-v2's privileged clock; None on tasks without it), the labelled slip onset and the
drop (s after the hand-over). With ``--phase-gate RECOGNISER`` the trigger is gated by the
recognised phase (:class:`~softgrasp_gym.wrappers.PhaseGate` over a
:class:`~softgrasp_gym.wrappers.RecognisedPrimitive`); with ``--confidence C`` only slip
decisions of probability >= C count towards the trigger (``OnlinePredictor``'s ``confidence``).

    python scripts/trigger_lead.py --task SlipHold-v2 --predictor softhand-averta17-v1-gru1 \
        --out docs/leaderboard/SlipHold-v2-trigger-lead.json [--phase-gate softhand-averta17-primitive-glove]
"""

from __future__ import annotations

import argparse
import json
import pathlib

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import softgrasp_gym  # noqa: F401
from softgrasp_gym.agents.evaluation import episode_seeds
from softgrasp_gym.leaderboard import bootstrap_mean, git_commit, load_spec, wilson
from softgrasp_gym.wrappers import FailurePredictorObservation, PhaseGate, RecognisedPrimitive


def play(env: gym.Env, seed: int) -> dict:
    """One nominal-grip episode; times in s after the hand-over (None: never happened)."""
    obs, info = env.reset(seed=seed)
    handover = info["time"]
    trigger = disturbance = None
    while True:
        obs, _, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
        now = info["time"] - handover
        if trigger is None and info["predictor"]["triggered"]:
            trigger = now
        if disturbance is None and "disturbance" in obs and obs["disturbance"][0] > 0.5:
            disturbance = now - float(obs["disturbance"][1])
        if terminated or truncated:
            break
    labels = info["labels"]
    since = lambda t: None if t is None else t - handover  # noqa: E731
    return {"seed": seed, "scenario": info["scenario"], "object": info["object"], "dropped": info["dropped"],
            "held": bool(info["is_success"]), "trigger": trigger, "disturbance": disturbance,
            "slip_onset": since(labels["slip_onset"]), "drop": since(labels["drop_time"]) if info["dropped"] else None,
            "end": info["time"] - handover}


def _rate(k: int, n: int) -> dict:
    return {"value": k / n if n else None, "ci95": list(wilson(k, n)) if n else None, "k": k, "n": n}


def _lead(warned: list[dict], seed: int) -> dict | None:
    leads = np.array([r["end"] - r["trigger"] for r in warned])  # a drop ends its episode
    if not len(leads):
        return None
    low, high = bootstrap_mean(leads, seed)
    return {"median": float(np.median(leads)), "mean": float(leads.mean()), "ci95_mean": [low, high], "n": len(leads)}


def summary(records: list[dict], seed: int, clock: bool = True) -> dict:
    """Drops warned (by any trigger, and with the privileged disturbance ``clock`` by one after
    the disturbance started: a trigger before it has nothing to foresee; None without it),
    their lead, and triggers on held episodes."""
    drops = [r for r in records if r["dropped"]]
    held = [r for r in records if r["held"]]
    warned = [r for r in drops if r["trigger"] is not None]
    informed = [r for r in warned if r["disturbance"] is not None and r["trigger"] >= r["disturbance"]]
    triggered = [r for r in records if r["trigger"] is not None]
    early = [r for r in triggered if r["disturbance"] is None or r["trigger"] < r["disturbance"]]
    return {
        "episodes": len(records), "drops": len(drops), "held": len(held),
        "drops_warned": _rate(len(warned), len(drops)),
        "lead_s": _lead(warned, seed),
        "drops_warned_after_the_disturbance_start": _rate(len(informed), len(drops)) if clock else None,
        "lead_after_the_disturbance_start_s": _lead(informed, seed) if clock else None,
        "false_trigger_rate": _rate(sum(r["trigger"] is not None for r in held), len(held)),
        "triggers_before_any_disturbance": _rate(len(early), len(triggered)) if clock else None,
        "first_trigger_s": min((r["trigger"] for r in triggered), default=None),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="SlipHold-v2", help="leaderboard spec (its env must take privileged=True)")
    parser.add_argument("--predictor", required=True)
    parser.add_argument("--out", type=pathlib.Path, required=True)
    parser.add_argument("--phase-gate", default=None, metavar="RECOGNISER", help="gate the trigger by this recogniser's phase")
    parser.add_argument("--confidence", type=float, default=0.0,
                        help="least probability of a slip decision that counts towards the trigger, in [0, 1) (default 0)")
    args = parser.parse_args()
    if not 0.0 <= args.confidence < 1.0:
        parser.error(f"--confidence must be in [0, 1), got {args.confidence!r}")
    spec = load_spec(args.task)
    env = gym.make(spec.env_id, **spec.options, privileged=True)
    if args.phase_gate is None:
        env = FailurePredictorObservation(env, args.predictor, confidence=args.confidence)
    else:
        env = FailurePredictorObservation(RecognisedPrimitive(env, args.phase_gate), args.predictor,
                                          confidence=args.confidence, gate=PhaseGate())
    seeds = episode_seeds(spec.root_seed, spec.episodes)
    records = [play(env, seed) for seed in tqdm(seeds, desc=f"{args.task} trigger lead", unit="episode")]
    doc = {"task": args.task, "env_id": spec.env_id, "predictor": args.predictor, "phase_gate": args.phase_gate,
           "confidence": args.confidence, "root_seed": spec.root_seed,
           "commit": git_commit(), "summary": summary(records, spec.root_seed, "disturbance" in env.observation_space.spaces),
           "records": records}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(doc, indent=1) + "\n")
    print(json.dumps(doc["summary"], indent=1))


if __name__ == "__main__":
    main()
