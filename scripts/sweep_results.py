"""Table of PPO runs on SlipHold-v2's development episodes: the sweep (scripts/sliphold_v2_sweep.sh)
and the tuned seeds (scripts/sliphold_v2_leaderboard.sh select).

Reads ``<config>-seed<k>.json`` and the reference policies' ``ref-<policy>.json``
(``softgrasp evaluate --out``) from ``--results`` and writes a markdown table: per config, the success of each seed, the success over every seed's episodes
pooled (Wilson 95 % interval), drops, crushes, the mean effort on sturdy and on fragile
objects (did the learner read the ``fragile`` flag?) and the task's return (the spec's
reward, whatever reward the run trained on).

    python scripts/sweep_results.py --results docs/leaderboard/sweep --out docs/leaderboard/sweep/RESULTS.md
"""

from __future__ import annotations

import argparse
import collections
import json
import pathlib
import re

import numpy as np

from softgrasp_gym.leaderboard import wilson

NAME = re.compile(r"^(?P<config>.+)-seed(?P<seed>\d+)\.json$")
REFERENCE = re.compile(r"^ref-(?P<policy>.+)\.json$")


def load(results: pathlib.Path) -> tuple[dict[str, dict[int, dict]], dict[str, dict[int, dict]]]:
    """The configs' runs and the references, each ``{name: {seed: result}}`` (a reference has one, 0)."""
    runs: dict[str, dict[int, dict]] = collections.defaultdict(dict)
    references: dict[str, dict[int, dict]] = {}
    for path in sorted(results.glob("*.json")):
        if match := REFERENCE.match(path.name):
            references[f"ref: {match['policy']}"] = {0: json.loads(path.read_text())}
        elif match := NAME.match(path.name):
            runs[match["config"]][int(match["seed"])] = json.loads(path.read_text())
    if not runs:
        raise SystemExit(f"no <config>-seed<k>.json results in {results}")
    return runs, references


def row(config: str, seeds: dict[int, dict]) -> str:
    records = [r for seed in sorted(seeds) for r in seeds[seed]["records"]]
    per_seed = ", ".join(f"{seeds[s]['metrics']['success_rate']:.3f}" for s in sorted(seeds))
    wins = sum(r["success"] for r in records)
    lo, hi = wilson(wins, len(records))

    def effort(fragile: bool) -> str:
        values = [r["mean_effort"] for r in records if r["fragile"] == fragile]
        return f"{np.mean(values):.2f}" if values else "-"

    rate = lambda key: np.mean([r[key] for r in records])  # noqa: E731
    return (f"| {config} | {per_seed} | {wins / len(records):.3f} [{lo:.3f}, {hi:.3f}] ({wins}/{len(records)}) | "
            f"{rate('dropped'):.3f} | {rate('crushed'):.3f} | {effort(False)} | {effort(True)} | "
            f"{np.mean([r['return'] for r in records]):.1f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--results", type=pathlib.Path, required=True)
    parser.add_argument("--out", type=pathlib.Path, required=True)
    parser.add_argument("--title", default="SlipHold-v2 PPO sweep")
    args = parser.parse_args()
    runs, references = load(args.results)
    first = next(iter(next(iter(runs.values())).values()))
    lines = [
        f"# {args.title}: {first['episodes']} development episodes per seed (root seed {first['seed']})",
        "",
        "Made by `scripts/sliphold_v2_sweep.sh` or `scripts/sliphold_v2_leaderboard.sh select` (commands and",
        "commits in COMMAND); configs in `agents/hyperparams/sweeps/`. Effort: the episode's mean motor force / nominal limit.",
        "Return: the task's reward, whatever reward the run trained on.",
        "",
        "| config | success per seed | success, seeds pooled [95 %] | drops | crushes | effort, sturdy | effort, fragile | return |",
        "|---|---|---|---|---|---|---|---|",
        *(row(config, runs[config]) for config in sorted(runs)),
        *(row(name, references[name]) for name in sorted(references)),
        "",
    ]
    args.out.write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
