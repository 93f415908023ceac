"""How long a SlipHold drop takes: disturbance start -> drop and slip onset -> drop, from trigger-lead files.

Reads the per-episode records that ``scripts/trigger_lead.py`` wrote for the nominal grip's
episodes of a leaderboard spec (the disturbance start, the labelled slip onset and the drop,
in s) and prints, per scenario and over all dropped episodes, the median time from the
disturbance start to the drop and from the slip onset to the drop, with seeded bootstrap
95 % intervals, and the 10th percentile (the fastest tenth of the drops). A drop without a labelled drop time (the object left behind at the end)
counts at the episode's end. These are the times a squeeze has to arrive in: a reaction
lags the disturbance start by its delay plus the grip's slew.

    python scripts/drop_timing.py docs/leaderboard/SlipHold-v2-trigger-lead.json docs/leaderboard/SlipHold-v3-trigger-lead.json \
        [--out docs/leaderboard/drop-timing.md]
"""

from __future__ import annotations

import argparse
import collections
import json
import pathlib

import numpy as np

from softgrasp_gym.datasets.checks import bootstrap_median


def _cell(values: list[float]) -> str:
    if not values:
        return "–"
    lo, hi = bootstrap_median(np.asarray(values))
    return f"{np.median(values):.2f} [{lo:.2f}, {hi:.2f}], p10 {np.percentile(values, 10):.2f} (n {len(values)})"


def rows(path: pathlib.Path) -> list[str]:
    try:
        data = json.loads(path.read_text())
        records = [r for r in data["records"] if r["dropped"]]
        env_id = data["env_id"]
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise SystemExit(f"{path}: not a trigger-lead file of scripts/trigger_lead.py ({error})") from None
    after_start, after_onset = collections.defaultdict(list), collections.defaultdict(list)
    for r in records:
        drop = r["end"] if r["drop"] is None else r["drop"]
        for scenario in (r["scenario"], "all"):
            if r["disturbance"] is not None:
                after_start[scenario].append(drop - r["disturbance"])
            if r["slip_onset"] is not None:
                after_onset[scenario].append(drop - r["slip_onset"])
    scenarios = sorted(set(after_start) | set(after_onset), key=lambda s: (s == "all", s))
    return [f"| {env_id} | {s} | {_cell(after_start[s])} | {_cell(after_onset[s])} |" for s in scenarios]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("files", nargs="+", type=pathlib.Path, help="trigger-lead JSON files")
    parser.add_argument("--out", type=pathlib.Path, default=None, help="also write the table here")
    args = parser.parse_args()
    lines = ["| task | scenario | disturbance start -> drop, median s [95 %], p10 | slip onset -> drop, median s [95 %], p10 |",
             "|---|---|---|---|"]
    for path in args.files:
        lines += rows(path)
    text = "\n".join(lines) + "\n"
    if args.out is not None:
        args.out.write_text(text)
    print(text, end="")


if __name__ == "__main__":
    main()
