"""Learning curves over training seeds: success of SB3's periodic evaluations, mean and 95 %
interval (Student t over the seeds) per method, as a PNG and a JSON table beside it.

    python scripts/learning_curves.py --runs out/v2-runs/ppo out/v2-runs/ppo-predictor \
        --labels PPO "PPO + predictor" --out docs/leaderboard/SlipHold-v2-learning.png

Each ``--runs`` folder holds ``seed-N/eval/evaluations.npz`` (``softgrasp train --seeds``:
the ``EvalCallback``'s ``timesteps`` and per-episode ``successes``).
"""

from __future__ import annotations

import argparse
import json
import pathlib

import numpy as np
from scipy import stats


def method_curve(runs: pathlib.Path) -> dict:
    """Per evaluation: timesteps, the seeds' success rates, their mean and 95 % interval."""
    files = sorted(runs.glob("seed-*/eval/evaluations.npz"))
    if not files:
        raise SystemExit(f"{runs}: no seed-*/eval/evaluations.npz (train with softgrasp train --seeds)")
    curves, steps = [], None
    for path in files:
        data = np.load(path)
        if "successes" not in data or data["successes"].size == 0:
            raise SystemExit(f"{path} has no successes: the env's info must carry is_success")
        if steps is not None and not np.array_equal(steps, data["timesteps"]):
            raise SystemExit(f"{path}: evaluated at other timesteps than {files[0]}")
        steps = data["timesteps"]
        curves.append(data["successes"].mean(axis=1))
    rates = np.stack(curves)  # (seeds, evaluations)
    mean = rates.mean(axis=0)
    if len(files) > 1:
        half = stats.t.ppf(0.975, len(files) - 1) * rates.std(axis=0, ddof=1) / np.sqrt(len(files))
    else:
        half = np.full_like(mean, np.nan)
    return {"seeds": [p.parent.parent.name for p in files], "timesteps": steps.tolist(), "success": rates.tolist(),
            "mean": mean.tolist(), "ci95": np.stack([mean - half, mean + half], axis=1).tolist()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=pathlib.Path, nargs="+", required=True)
    parser.add_argument("--labels", nargs="+", required=True)
    parser.add_argument("--out", type=pathlib.Path, required=True, help="PNG path; the JSON goes beside it")
    args = parser.parse_args()
    if len(args.labels) != len(args.runs):
        parser.error(f"{len(args.runs)} --runs but {len(args.labels)} --labels")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    table = {label: method_curve(runs) for label, runs in zip(args.labels, args.runs)}
    figure, axes = plt.subplots(figsize=(6, 3.5), layout="constrained")
    for label, curve in table.items():
        low, high = np.array(curve["ci95"]).T
        axes.plot(curve["timesteps"], curve["mean"], marker="o", label=f"{label} ({len(curve['seeds'])} seeds)")
        axes.fill_between(curve["timesteps"], low, high, alpha=0.2)
    axes.set_xlabel("training steps")
    axes.set_ylabel("evaluation success rate")
    axes.set_ylim(0, 1)
    axes.legend()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(args.out, dpi=120)
    args.out.with_suffix(".json").write_text(json.dumps(table, indent=1) + "\n")
    print(f"wrote {args.out} and {args.out.with_suffix('.json')}")


if __name__ == "__main__":
    main()
