"""Compare leaderboard entries that ran the same episodes, episode by episode: each entry's
success rate with its Wilson 95 % interval, drops and crushes, and against the first entry the
discordant episodes (won by one entry only) with the exact McNemar p-value (a two-sided
binomial test on the discordant pairs), as a Markdown table.

    python scripts/paired_entries.py --task SlipHold-v3 --entries no_reaction privileged_disturbance \
        [DIR:ENTRY ...] [--results leaderboards/results] [--out docs/leaderboard/X.md]

Reads ``<results>/<task>/<entry>.episodes.jsonl`` (``leaderboard run --episode-records``; the
default ``<results>`` is ``leaderboards/results``; an entry given as ``DIR:ENTRY`` is read from
``DIR/<task>/``), and refuses entries whose episode seeds differ.
"""

from __future__ import annotations

import argparse
import pathlib

from scipy import stats

from softgrasp_gym.io import atomic_write_text
from softgrasp_gym.leaderboard import read_episode_records, wilson

OUTCOMES = ("success", "dropped", "crushed")


def records_folder(results: pathlib.Path, task: str, entry: str) -> tuple[pathlib.Path, str]:
    """The folder of ``entry``'s records (``DIR:ENTRY``: ``DIR/<task>``) and its name."""
    folder, _, name = entry.rpartition(":")
    return (pathlib.Path(folder) if folder else results) / task, name


def read_records(results: pathlib.Path, task: str, entry: str) -> list[dict]:
    folder, name = records_folder(results, task, entry)
    try:
        records = read_episode_records(folder, name)
    except ValueError as exc:
        raise SystemExit(str(exc)) from None
    bad = [i for i, r in enumerate(records) if not {"seed", *OUTCOMES} <= set(r)]
    if not records or bad:
        raise SystemExit(f"{folder / name}: expected records with 'seed' and {OUTCOMES}; bad records {bad[:5]}")
    return records


def table(task: str, entries: list[str], results: pathlib.Path) -> str:
    runs = {entry: read_records(results, task, entry) for entry in entries}
    seeds = [r["seed"] for r in runs[entries[0]]]
    for entry, records in runs.items():
        if [r["seed"] for r in records] != seeds:
            raise SystemExit(f"{entry} ran other episodes than {entries[0]} (episode seeds differ)")
    n = len(seeds)
    base = [r["success"] for r in runs[entries[0]]]
    names = [entry.rpartition(":")[2] for entry in entries]
    label = dict(zip(entries, names if len(set(names)) == len(names) else entries))
    sources = {}
    for entry in entries:
        sources.setdefault(str(records_folder(results, task, entry)[0]), []).append(label[entry])
    lines = [f"{task}, {n} episodes, paired by episode seed; against {label[entries[0]]}: episodes won only by the "
             "entry / only by it, exact McNemar p. Read from "
             + "; ".join(f"{folder}/ ({', '.join(found)})" for folder, found in sources.items()) + ".", "",
             "| entry | success [95 %] | drops | crushes | won only here / only there | McNemar p |",
             "|---|---|---|---|---|---|"]
    for entry, records in runs.items():
        won = [r["success"] for r in records]
        low, high = wilson(sum(won), n)
        rates = [sum(r[k] for r in records) / n for k in ("dropped", "crushed")]
        if entry == entries[0]:
            paired = "", ""
        else:
            here = sum(w and not b for w, b in zip(won, base))
            there = sum(b and not w for w, b in zip(won, base))
            p = stats.binomtest(min(here, there), here + there, 0.5).pvalue if here + there else 1.0
            paired = f"{here} / {there}", f"{p:.3g}"
        lines.append(f"| {label[entry]} | {sum(won) / n:.3f} [{low:.3f}, {high:.3f}] | {rates[0]:.3f} | {rates[1]:.3f} | "
                     f"{paired[0]} | {paired[1]} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--task", required=True, help="e.g. SlipHold-v3")
    parser.add_argument("--entries", nargs="+", required=True, help="ENTRY or DIR:ENTRY; the first is the reference")
    parser.add_argument("--results", type=pathlib.Path, default=pathlib.Path("leaderboards/results"))
    parser.add_argument("--out", type=pathlib.Path, default=None, help="also write the table here")
    args = parser.parse_args(argv)
    if len(args.entries) < 2:
        parser.error(f"--entries needs at least two entries to pair, got {args.entries}")
    text = table(args.task, args.entries, args.results)
    print(text, end="")
    if args.out is not None:
        atomic_write_text(args.out, text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
