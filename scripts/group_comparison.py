"""Compare leaderboard groups (one method over training seeds): each group's mean of a metric
with its 95 % Student t interval over the seeds, and each pair's difference with Welch's 95 %
interval and p-value, as a Markdown table.

    python scripts/group_comparison.py --task SlipHold-v0 --groups ppo-tuned ppo-tuned+predictor \
        ppo-tuned+predictor-reward [--metric success_rate] [--out docs/leaderboard/SlipHold-v0-groups.md]

Reads ``leaderboards/results/<task>/*.json`` through the leaderboard's loader (the entries'
``group`` field and the metric's ``value``); a group with fewer than two entries has no
interval and is refused.
"""

from __future__ import annotations

import argparse
import itertools
import pathlib

import numpy as np
from scipy import stats

from softgrasp_gym.io import atomic_write_text
from softgrasp_gym.leaderboard import load_tables


def group_values(task: str, metric: str) -> dict[str, list[float]]:
    """group -> the values of ``metric`` of its entries (validated by the leaderboard's loader),
    in the order of the entries' names; entries where the metric is n/a are left out."""
    table = next((t for t in load_tables() if t.spec.task == task), None)
    if table is None:
        raise SystemExit(f"no leaderboard task {task!r} under leaderboards/specs")
    names = [m.name for m in table.spec.metrics]
    if metric not in names:
        raise SystemExit(f"{task}: no metric {metric!r}; it has {names}")
    groups: dict[str, list[float]] = {}
    for doc in sorted(table.docs, key=lambda d: d["entry"]):
        value = doc["metrics"][metric]["value"]
        if doc["group"] is not None and value is not None:
            groups.setdefault(doc["group"], []).append(float(value))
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
        atomic_write_text(args.out, text)


if __name__ == "__main__":
    main()
