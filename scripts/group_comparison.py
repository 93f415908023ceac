"""Compare leaderboard groups (one method over training seeds): each group's mean of a metric
with its 95 % Student t interval over the seeds, and each pair's difference with Welch's 95 %
interval and p-value, as a Markdown table.

    python scripts/group_comparison.py --task SlipHold-v0 --groups ppo-tuned ppo-tuned+predictor \
        ppo-tuned+predictor-reward [--metric success_rate] [--out docs/leaderboard/SlipHold-v0-groups.md]

Reads ``leaderboards/results/<task>/*.json`` (the entries' ``group`` field and the metric's
``value``); a group with fewer than two entries has no interval and is refused.
"""

from __future__ import annotations

import argparse
import itertools
import json
import pathlib

import numpy as np
from scipy import stats

RESULTS = pathlib.Path("leaderboards/results")


def group_values(task: str, metric: str) -> dict[str, list[float]]:
    """group -> the values of ``metric`` of its entries, in the order of the entries' names."""
    folder = RESULTS / task
    if not folder.is_dir():
        raise SystemExit(f"no results folder {folder}")
    groups: dict[str, list[float]] = {}
    for path in sorted(folder.glob("*.json")):
        result = json.loads(path.read_text())
        if result.get("group") is None:
            continue
        if metric not in result["metrics"]:
            raise SystemExit(f"{path}: no metric {metric!r}; it has {sorted(result['metrics'])}")
        groups.setdefault(result["group"], []).append(float(result["metrics"][metric]["value"]))
    return groups


def t_interval(values: np.ndarray) -> tuple[float, float]:
    """95 % Student t interval of the mean."""
    ci = stats.ttest_1samp(values, 0.0).confidence_interval(0.95)
    return float(ci.low), float(ci.high)


def welch(a: np.ndarray, b: np.ndarray) -> tuple[float, float, float, float]:
    """``mean(a) - mean(b)``, Welch's 95 % interval of it and the two-sided p-value."""
    test = stats.ttest_ind(a, b, equal_var=False)
    ci = test.confidence_interval(0.95)
    return float(a.mean() - b.mean()), float(ci.low), float(ci.high), float(test.pvalue)


def table(task: str, names: list[str], metric: str) -> str:
    groups = group_values(task, metric)
    missing = [n for n in names if n not in groups]
    if missing:
        raise SystemExit(f"{task}: no entries of group(s) {missing}; groups there: {sorted(groups)}")
    small = [n for n in names if len(groups[n]) < 2]
    if small:
        raise SystemExit(f"{task}: group(s) {small} have fewer than 2 entries: no interval over seeds")
    values = {n: np.array(groups[n]) for n in names}
    lines = [f"# {task}: {metric} of groups over training seeds", "",
             "| group | entries | per entry | mean [95 % t over seeds] |", "|---|---|---|---|"]
    for n in names:
        lo, hi = t_interval(values[n])
        per = ", ".join(f"{v:.3f}" for v in values[n])
        lines.append(f"| {n} | {len(values[n])} | {per} | {values[n].mean():.3f} [{lo:.3f}, {hi:.3f}] |")
    lines += ["", "| difference | mean | Welch 95 % interval | p |", "|---|---|---|---|"]
    for a, b in itertools.combinations(names, 2):
        diff, lo, hi, p = welch(values[a], values[b])
        lines.append(f"| {a} - {b} | {diff:+.3f} | [{lo:+.3f}, {hi:+.3f}] | {p:.3f} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--task", required=True, help="a leaderboard task, e.g. SlipHold-v0")
    parser.add_argument("--groups", nargs="+", required=True, help="groups to compare (at least one)")
    parser.add_argument("--metric", default="success_rate")
    parser.add_argument("--out", type=pathlib.Path, default=None, help="also write the table here")
    args = parser.parse_args()
    text = table(args.task, args.groups, args.metric)
    print(text, end="")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text)


if __name__ == "__main__":
    main()
