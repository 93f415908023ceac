"""Re-label a few instances of labelled-grasps files with the current tree and compare them bit for
bit with the stored labels (the files do not record the commit that made them).

    python scripts/grasp_pose_relabel_check.py --data data/grasp_pose/train.h5 data/grasp_pose/test.h5 \
        [--instances 3] [--seed 0] [--out docs/grasp_pose/relabel_check.json]

Per file, ``--instances`` instance indices drawn with ``--seed`` (without replacement) are played
again through :func:`softgrasp_gym.grasp_pose.dataset.label_instance` with the file's split, root
seed, placements per object and hand; the grid, the 24 success labels, the diverged flags and the
pre-grasp flags must all be identical. Exits 1 when any differs.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import subprocess
import sys
import time

import numpy as np

from softgrasp_gym.grasp_pose import dataset
from softgrasp_gym.io import atomic_write_text

FIELDS = {"grid": "grids", "success": "success", "errors": "errors", "reached": "reached"}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--data", type=pathlib.Path, nargs="+", required=True)
    parser.add_argument("--instances", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=pathlib.Path)
    args = parser.parse_args()
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip() or None
    report = {"commit": commit, "seed": args.seed, "files": {}}
    ok = True
    for k, path in enumerate(args.data):
        labels = dataset.load_labels(path)
        a = labels.attrs
        rng = np.random.default_rng([args.seed, k])
        chosen = sorted(int(i) for i in rng.choice(len(labels), size=min(args.instances, len(labels)), replace=False))
        rows = []
        for i in chosen:
            t0 = time.perf_counter()
            record = dataset.label_instance(a["split"], i, int(a["root_seed"]), int(a["per_object"]), a["hand"])
            same = {key: bool(np.array_equal(record[key], getattr(labels, attr)[i])) for key, attr in FIELDS.items()}
            ok &= all(same.values())
            rows.append({"index": i, "object": record["object"], "identical": same,
                         "poses_ok": int(record["success"].sum()), "seconds": round(time.perf_counter() - t0, 1)})  # fmt: skip
            print(f"{path.name} instance {i} ({record['object']}): {same}", flush=True)
        report["files"][path.name] = {"split": a["split"], "root_seed": a["root_seed"], "per_object": a["per_object"],
                                      "hand": a["hand"], "instances": rows}  # fmt: skip
    report["all_identical"] = bool(ok)
    if args.out:
        atomic_write_text(args.out, json.dumps(report, indent=2) + "\n")
    print("all identical" if ok else "LABELS DIFFER from this tree's")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
