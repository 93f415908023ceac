"""Which of a leaderboard's episodes no listed policy wins: the union of the entries' successes,
episode by episode (from their ``<entry>.episodes.jsonl``, ``leaderboard run --episode-records``).

    python scripts/winnable_episodes.py --task SlipHold-v2 --entries no_reaction max_grip fragile_flag \\
        privileged_disturbance privileged_disturbance_late privileged_slip_onset \\
        --out docs/leaderboard/SlipHold-v2-winnable.json

Every entry must have played the same seeds. The report gives the episodes won by at least one
entry (with a 95 % Wilson interval), each entry's wins that no other entry has, and every
episode that none wins (seed, object, scenario, fragile, how each entry lost it).

``--try-grips 0.1 0.2 ...`` then plays each of those episodes again at every fixed grip listed
(``constant_grip:G``, on the spec's env and options) and adds their outcomes: whether a grip
between the entries' would have won it.
"""

from __future__ import annotations

import argparse
import json
import pathlib

from softgrasp_gym.io import atomic_write_text
from softgrasp_gym.leaderboard import git_commit, read_episode_records, wilson


def load_records(folder: pathlib.Path, entry: str) -> list[dict]:
    try:
        return read_episode_records(folder, entry)
    except ValueError as exc:
        raise SystemExit(str(exc)) from None


def outcome(record: dict) -> str:
    if record["success"]:
        return "held"
    return "crushed" if record["crushed"] else "dropped" if record["dropped"] else "lost"


def report(records: dict[str, list[dict]]) -> dict:
    """The union of successes over ``records`` (entry -> records, same seeds in the same order)."""
    seeds = {entry: [r["seed"] for r in rs] for entry, rs in records.items()}
    first = next(iter(seeds.values()))
    if any(s != first for s in seeds.values()):
        raise SystemExit(f"the entries played different seeds: {sorted(seeds)}")
    won = [any(rs[i]["success"] for rs in records.values()) for i in range(len(first))]
    only = {entry: sum(rs[i]["success"] and sum(o[i]["success"] for o in records.values()) == 1 for i in range(len(first)))
            for entry, rs in records.items()}  # fmt: skip
    example = next(iter(records.values()))
    unwon = [{"seed": example[i]["seed"], "object": example[i]["object"], "scenario": example[i]["scenario"],
              "fragile": example[i]["fragile"], "outcomes": {e: outcome(rs[i]) for e, rs in records.items()}}
             for i in range(len(first)) if not won[i]]  # fmt: skip
    k, n = sum(won), len(won)
    return {"episodes": n, "won_by_some_entry": {"k": k, "value": k / n, "ci95": list(wilson(k, n))},
            "only_this_entry_wins": only, "won_by_no_entry": unwon}  # fmt: skip


def try_grips(task: str, root: pathlib.Path, unwon: list[dict], grips: list[float]) -> None:
    """Add each fixed grip's outcome to every unwon episode's ``outcomes`` (played on the spec)."""
    from softgrasp_gym.agents.evaluation import load_policy, run_episodes
    from softgrasp_gym.leaderboard import load_spec

    spec = load_spec(task, root)
    seeds = [episode["seed"] for episode in unwon]
    for grip in grips:
        policy = f"constant_grip:{grip:g}"
        records = run_episodes(load_policy(policy, spec.env_id, spec.options), spec.env_id, spec.options, seeds)
        for episode, record in zip(unwon, records):
            episode["outcomes"][policy] = outcome(record)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--task", required=True)
    parser.add_argument("--entries", nargs="+", required=True)
    parser.add_argument("--root", type=pathlib.Path, default=pathlib.Path("leaderboards"))
    parser.add_argument("--out", type=pathlib.Path, required=True)
    parser.add_argument("--try-grips", type=float, nargs="+", default=[], metavar="G",
                        help="fixed grips in [-1, 1] to play the unwon episodes at")
    args = parser.parse_args()
    folder = args.root / "results" / args.task
    doc = {"task": args.task, "entries": args.entries, "commit": git_commit(),
           **report({entry: load_records(folder, entry) for entry in args.entries})}  # fmt: skip
    if args.try_grips:
        try_grips(args.task, args.root, doc["won_by_no_entry"], args.try_grips)
        won = [e for e in doc["won_by_no_entry"] if "held" in e["outcomes"].values()]
        doc["tried_grips"] = args.try_grips
        doc["won_by_a_tried_grip"] = {"k": len(won), "of": len(doc["won_by_no_entry"])}
    atomic_write_text(args.out, json.dumps(doc, indent=1) + "\n")
    print(json.dumps({k: v for k, v in doc.items() if k != "won_by_no_entry"}, indent=1))
    print(f"{len(doc['won_by_no_entry'])} episodes won by no entry; wrote {args.out}")


if __name__ == "__main__":
    main()
