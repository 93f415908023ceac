"""Tables of the primitive tasks from the rollouts of scripts/primitive_rollouts.py.

``oracle``: from the training rollouts of the nine fixed primitives, the best primitive of
each household kind (highest success; ties: the chapter's order) -> ``--oracle-out`` (JSON,
the table the ``kind:`` policy reads).

``report``: from the test rollouts, one leaderboard results file per policy (95 % Wilson
intervals, the spec's seeds, the rollouts' commit) and ``docs/primitives/RESULTS.md``: every
entry, the upper bound (a configuration counts if any fixed primitive held it), the
per-primitive table beside the chapter's, the classifier's accuracy, the glove's contact
detection against MuJoCo's first hand contact.

    python scripts/primitive_results.py oracle --runs runs/primitives/train --oracle-out docs/primitives/kind_oracle.json
    python scripts/primitive_results.py report --runs runs/primitives/test --out docs/primitives/RESULTS.md
"""

from __future__ import annotations

import argparse
import collections
import datetime
import json
import pathlib
import re
import sys
from importlib.metadata import version

import numpy as np

from softgrasp_gym.agents.evaluation import episode_seeds
from softgrasp_gym.controllers.primitives import CHAPTER_OVERALL, CHAPTER_SUCCESS, PRIMITIVE_NAMES
from softgrasp_gym.io import atomic_write_text
from softgrasp_gym.leaderboard import SCHEMA_VERSION, load_spec, metric_values, validate_results, wilson

TASKS = {f"softgrasp/{task}-v{version}": f"{task}-v{version}" for task in ("PrimitiveSelect", "ReactiveAdapt")
         for version in (0, 1)}
DT = 1.0 / 70.0


def load_runs(directory: pathlib.Path) -> list[dict]:
    runs = [json.loads(p.read_text()) for p in sorted(directory.glob("*.json"))]
    if not runs:
        raise SystemExit(f"no rollout files in {directory}")
    return runs


def rate(values) -> str:
    values = [bool(v) for v in values]
    if not values:
        return "-"
    low, high = wilson(sum(values), len(values))
    return f"{np.mean(values):.3f} [{low:.3f}, {high:.3f}] ({sum(values)}/{len(values)})"


def oracle(args) -> int:
    runs = [r for r in load_runs(args.runs) if r["policy"].startswith("fixed:")]
    success: dict[str, dict[str, list[bool]]] = collections.defaultdict(lambda: collections.defaultdict(list))
    for run in runs:
        for record in run["records"]:
            success[record["kind"]][run["policy"].split(":")[1]].append(record["success"])
    table = {kind: {p: float(np.mean(v)) for p, v in rates.items()} for kind, rates in sorted(success.items())}
    best = {kind: max(PRIMITIVE_NAMES, key=lambda p: (rates.get(p, 0.0), -PRIMITIVE_NAMES.index(p)))
            for kind, rates in table.items()}
    doc = {"command": " ".join(["python", *sys.argv]), "rollouts": sorted({r["commit"] for r in runs}),
           "episodes": {r["policy"]: r["episodes"] for r in runs}, "root_seed": runs[0]["root_seed"],
           "best": best, "success": table}
    atomic_write_text(args.oracle_out, json.dumps(doc, indent=2) + "\n")
    for kind, p in best.items():
        print(f"{kind:8s} -> {p:12s} ({table[kind][p]:.2f})")
    return 0


ENTRY_NAMES = {"label": "human-label", "correction": "correction-oracle", "covariation": "covariation",
               "classifier": "cnn-classifier"}


def entry_name(policy: str) -> str:
    kind, _, arg = policy.partition(":")
    if kind in ENTRY_NAMES:
        return ENTRY_NAMES[kind]
    if kind == "fixed":
        return f"fixed-{arg.replace('_', '-')}"
    if kind == "adapt":
        return "no-reaction" if arg == "0" else f"adaptation-{arg}"
    if kind == "kind":
        return "kind-oracle"
    return f"{kind}-{pathlib.Path(arg).parent.name if kind == 'sb3' else pathlib.Path(arg).name}"


def entry_group(policy: str) -> str | None:
    """The seeds of one learner form a group (``sb3-dqn-0``, ``sb3-dqn-1`` -> ``sb3-dqn``); the rest stand alone."""
    return re.sub(r"-\d+$", "", entry_name(policy)) if policy.startswith("sb3:") else None


def write_results(run: dict, root: pathlib.Path) -> dict:
    task = TASKS[run["env_id"]]
    spec = load_spec(task, root)
    records = run["records"]
    if ([r["seed"] for r in records] != episode_seeds(spec.root_seed, spec.episodes)
            or run["options"]["objects"] != spec.options["objects"]):
        raise SystemExit(f"{run['policy']}: the rollouts are not the spec's episodes ({task})")
    doc = {
        "schema_version": SCHEMA_VERSION, "task": spec.task, "spec_version": spec.spec_version, "env_id": spec.env_id,
        "entry": entry_name(run["policy"]), "policy": run["policy"], "group": entry_group(run["policy"]),
        "versions": {"softgrasp-gym": version("softgrasp-gym"), "mujoco": version("mujoco")},
        "commit": run["commit"], "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "root_seed": spec.root_seed, "seeds": [r["seed"] for r in records], "episodes": len(records),
        "metrics": metric_values(spec, records), "episodes_per_second": len(records) / run["seconds"],
    }
    validate_results(doc, spec)
    atomic_write_text(root / "results" / spec.task / f"{doc['entry']}.json", json.dumps(doc, indent=2) + "\n")
    return doc


def detection_table(runs: list[dict]) -> list[str]:
    """The glove's detector against MuJoCo's first hand contact, over every fixed-primitive episode."""
    records = [r for run in runs if run["policy"].startswith("fixed:") for r in run["records"] if not r["unavailable"]]
    touched = [r for r in records if r["contact_step"] is not None]
    detected = [r for r in touched if r["detected"]]
    delays = np.array([(r["detection_step"] - r["contact_step"]) * DT * 1000 for r in detected])
    early = [r["detected"] and r["detection_step"] < r["contact_step"] for r in touched]
    missed = [not r["detected"] for r in touched]
    untouched = [r for r in records if r["contact_step"] is None]
    rng = np.random.default_rng(0)
    boot = [np.median(rng.choice(delays, len(delays))) for _ in range(10_000)]
    lines = ["| measure | value [95 % interval] |", "|---|---|",
             f"| episodes with a hand contact during the approach | {len(touched)} of {len(records)} |",
             f"| detected | {rate([r['detected'] for r in touched])} |",
             f"| false detection (before MuJoCo's first contact) | {rate(early)} |",
             f"| missed (no detection before the approach ran out) | {rate(missed)} |",
             f"| delay, median (ms) | {np.median(delays):.1f} [{np.percentile(boot, 2.5):.1f}, {np.percentile(boot, 97.5):.1f}] |",
             f"| delay, mean +- sd (ms) | {delays.mean():.1f} +- {delays.std():.1f} |",
             f"| delay within one sample (-14.3 to +14.3 ms) | {rate(np.abs(delays) <= DT * 1000 + 1e-9)} |",
             f"| no contact at all during the approach | {len(untouched)} episodes, detected in {sum(bool(r['detected']) for r in untouched)} |"]
    per = collections.defaultdict(list)
    for r in touched:
        per[r["primitive"]].append(r)
    lines += ["", "| primitive | detected | false detection | median delay (ms) |", "|---|---|---|---|"]
    for p in PRIMITIVE_NAMES:
        rs = per.get(p, [])
        d = [(r["detection_step"] - r["contact_step"]) * DT * 1000 for r in rs if r["detected"]]
        lines.append(f"| {p} | {rate([r['detected'] for r in rs])} | "
                     f"{rate([r['detected'] and r['detection_step'] < r['contact_step'] for r in rs])} | "
                     f"{np.median(d) if d else float('nan'):.1f} |")
    return lines


def report(args) -> int:
    runs = load_runs(args.runs)
    docs = {run["policy"]: write_results(run, args.root) for run in runs}
    select = [r for r in runs if "PrimitiveSelect" in r["env_id"]]
    adapt = [r for r in runs if "ReactiveAdapt" in r["env_id"]]
    for group in (select, adapt):
        if len({r["env_id"] for r in group}) > 1:
            raise SystemExit(f"{args.runs}: rollouts of {sorted({r['env_id'] for r in group})}; report one version at a time")
    lines = ["# Primitive tasks: results", "", f"Made by `{' '.join(['python', *sys.argv])}` from the rollouts in "
             f"`{args.runs}` (commits {', '.join(sorted({r['commit'][:8] for r in runs}))}). Rates with 95 % Wilson intervals.", ""]
    fixed = {r["policy"].split(":")[1]: r for r in select if r["policy"].startswith("fixed:")}
    if select:
        lines += [f"## {TASKS[select[0]['env_id']]}: 111 test configurations of the 24 unseen objects", "",
                  "| entry | policy | success |", "|---|---|---|"]
        for run in sorted(select, key=lambda r: -docs[r["policy"]]["metrics"]["success_rate"]["value"]):
            lines.append(f"| {docs[run['policy']]['entry']} | `{run['policy']}` | {rate([x['success'] for x in run['records']])} |")
        if len(fixed) == len(PRIMITIVE_NAMES):
            any_ok = [any(fixed[p]["records"][i]["success"] for p in PRIMITIVE_NAMES) for i in range(len(fixed["top"]["records"]))]
            lines += [f"| upper bound | any fixed primitive holds the configuration | {rate(any_ok)} |", ""]
            records = fixed["top"]["records"]
            lines += ["### Per primitive, beside the chapter's", "",
                      "The chapter's rates are over the configurations its classifier gave each primitive (81.1 % "
                      "overall, 90 of 111). Here: each primitive on the test configurations whose human label it is "
                      "(what a perfect classifier would run), and on all 111.", "",
                      "| primitive | chapter | here, on its labelled configurations | here, on all 111 |", "|---|---|---|---|"]
            labelled = []
            for p in PRIMITIVE_NAMES:
                mine = [fixed[p]["records"][i]["success"] for i, r in enumerate(records) if r["label"] == p]
                labelled += mine
                lines.append(f"| {p} | {CHAPTER_SUCCESS[p]:.1f} % | {rate(mine)} | "
                             f"{rate([x['success'] for x in fixed[p]['records']])} |")
            lines += [f"| overall | {CHAPTER_OVERALL:.1f} % | {rate(labelled)} | |", ""]
        for run in select:
            if run["policy"].startswith("classifier:"):
                hits = [x["primitive"] == x["label"] for x in run["records"]]
                lines += [f"Classifier accuracy on the 111 test configurations (vs the human label): {rate(hits)}; "
                          "the chapter's classifier: 95 %.", ""]
        lines += ["### Contact detection from the fingertip IMUs", "",
                  "Over every episode of the nine fixed primitives (first contact: any hand geom touching the object or "
                  "the table in MuJoCo's contact list, at the 70 Hz sample; delay = detection sample - that sample).",
                  "", *detection_table(select), ""]
    if adapt:
        lines += [f"## {TASKS[adapt[0]['env_id']]}: 111 test configurations (objects labelled Top, Top-left, Top-right, Lateral)", "",
                  "| entry | policy | success |", "|---|---|---|"]
        for run in sorted(adapt, key=lambda r: -docs[r["policy"]]["metrics"]["success_rate"]["value"]):
            lines.append(f"| {docs[run['policy']]['entry']} | `{run['policy']}` | {rate([x['success'] for x in run['records']])} |")
        lines.append("")
    atomic_write_text(args.out, "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    o = sub.add_parser("oracle")
    o.add_argument("--runs", type=pathlib.Path, required=True)
    o.add_argument("--oracle-out", type=pathlib.Path, required=True)
    r = sub.add_parser("report")
    r.add_argument("--runs", type=pathlib.Path, required=True)
    r.add_argument("--root", type=pathlib.Path, default=pathlib.Path("leaderboards"))
    r.add_argument("--out", type=pathlib.Path, required=True)
    args = parser.parse_args(argv)
    return oracle(args) if args.command == "oracle" else report(args)


if __name__ == "__main__":
    raise SystemExit(main())
