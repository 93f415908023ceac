"""Compare two dataset files made from the same trial specs (same protocol, root seed and hand)
on other physics versions: how often each trial gets the same class, and how far its drop moves.

    python scripts/compare_datasets.py --a data/dev/averta_v2.h5 --b data/dev/averta_v3.h5

Prints each file's class mix and onset -> drop figures (the dataset checks'), the per-trial class agreement (with its
95 % Wilson interval and the confusion of A's class against B's), and the drop-time difference
B - A over the trials that drop in both.
"""

from __future__ import annotations

import argparse
import collections

import numpy as np

from softgrasp_gym.datasets.checks import class_mix, onset_to_drop
from softgrasp_gym.datasets.storage import load_dataset
from softgrasp_gym.intervals import wilson


def _dropped(meta: dict) -> bool:
    """The trial failed with a recorded drop (a failure without one has no drop time)."""
    return bool(meta["failed"]) and meta["drop_time"] is not None and np.isfinite(meta["drop_time"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--a", required=True, help="the reference file")
    parser.add_argument("--b", required=True, help="the file compared with it")
    args = parser.parse_args()
    data_a, data_b = load_dataset(args.a), load_dataset(args.b)
    for key in ("protocol", "root_seed", "hand"):
        if data_a.attrs[key] != data_b.attrs[key]:
            parser.error(f"the files differ in {key}: {data_a.attrs[key]!r} against {data_b.attrs[key]!r}; "
                         "only files of the same trial specs compare")  # fmt: skip
    for name, data in (("A", data_a), ("B", data_b)):
        print(f"{name}: physics {data.attrs['physics']}, {len(data)} trials; {class_mix(data).summary()}; "
              f"{onset_to_drop(data).summary()}")  # fmt: skip
    a, b = ({t.index: t.meta for t in data} for data in (data_a, data_b))
    common = sorted(set(a) & set(b))
    same = sum(a[i]["class3"] == b[i]["class3"] for i in common)
    lo, hi = wilson(same, len(common))
    print(f"same class in {same} of {len(common)} trials: {100 * same / len(common):.1f} % [{100 * lo:.1f}, {100 * hi:.1f}]")
    confusion = collections.Counter((a[i]["class3"], b[i]["class3"]) for i in common if a[i]["class3"] != b[i]["class3"])
    print("changed (A -> B): " + (", ".join(f"{x} -> {y}: {n}" for (x, y), n in sorted(confusion.items())) or "none"))
    both = [i for i in common if _dropped(a[i]) and _dropped(b[i])]
    if both:
        shift = np.array([b[i]["drop_time"] - a[i]["drop_time"] for i in both])
        print(f"drop time B - A over {len(both)} trials dropped in both: median {np.median(shift):+.3f} s, "
              f"|B - A| median {np.median(np.abs(shift)):.3f} s, 90th percentile {np.percentile(np.abs(shift), 90):.3f} s")


if __name__ == "__main__":
    main()
