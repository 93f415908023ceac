"""Dataset checks (onset -> drop, class mix, metadata lookup) and their intervals."""

from __future__ import annotations

import pathlib
import shutil
import subprocess
import sys

import h5py
import numpy as np
import pytest

from softgrasp_gym.datasets.checks import (
    MASS_BIN,
    bootstrap_median,
    class_by_cell,
    class_mix,
    metadata_key,
    metadata_lookup,
    onset_to_drop,
)
from softgrasp_gym.datasets.storage import load_dataset

DATA = pathlib.Path(__file__).parent / "data"


def test_bootstrap_median_is_seeded_and_brackets_the_median():
    values = np.random.default_rng(0).exponential(1.0, size=200)
    lo, hi = bootstrap_median(values, seed=3)
    assert (lo, hi) == bootstrap_median(values, seed=3)
    assert lo < np.median(values) < hi
    assert hi - lo < 0.5


def test_onset_to_drop_and_class_mix_read_the_labels():
    data = load_dataset(DATA / "sample_averta2021.h5")
    result = onset_to_drop(data)
    expected = [t.meta["drop_time"] - t.meta["onset_time"] for t in data
                if t.meta["failed"] and t.meta["drop_time"] is not None]  # fmt: skip
    assert sorted(result.times.tolist()) == pytest.approx(sorted(expected))
    assert result.failures == data.class_counts("class2")["failure"]
    assert result.at_least_1s.k == sum(v >= 1.0 for v in expected)
    lo, hi = result.median_interval
    assert lo <= np.median(expected) <= hi
    assert "onset -> drop" in result.summary()
    mix = class_mix(data)
    assert mix.counts == {str(k): v for k, v in data.class_counts("class3").items()}
    assert mix.n == len(data)
    for label, objects in mix.by_object.items():
        assert sum(objects.values()) == mix.counts[label]


def test_class_by_cell_counts_each_cell_and_averages_what_its_classes_drew():
    data = load_dataset(DATA / "sample_averta2021.h5")
    cells = class_by_cell(data)
    assert sum(sum(c.counts.values()) for c in cells) == len(data)
    assert len({(c.grasp, c.object) for c in cells}) == len(cells)
    for cell in cells:
        trials = [t for t in data if (t.meta["grasp"], t.meta["object"]) == (cell.grasp, cell.object)]
        for label, n in cell.counts.items():
            mine = [t.meta["scenario_params"] for t in trials if (t.meta["class3"] or "none") == label]
            assert len(mine) == n
            for name in ("effort_fraction", "pull_force"):  # every averta2021 trial draws both
                assert cell.means[label][name] == pytest.approx(np.mean([p[name] for p in mine]))
        assert cell.summary().startswith(f"{cell.grasp} {cell.object} ({len(trials)}): ")
    arapi = class_by_cell(load_dataset(DATA / "sample_arapi2020.h5"))
    assert all(not values for c in arapi for values in c.means.values())  # a tether draws neither


def _meta(obj, mass, scenario="sag_pull", grasp="top"):
    return {"object": obj, "scenario": scenario, "grasp": grasp, "mass": mass}


def test_metadata_lookup_scores_what_the_draw_decides():
    """A label that follows the object is found by the lookup; one that does not is not."""
    rng = np.random.default_rng(0)
    objects = ["a", "b", "c"]
    train = [_meta(objects[i % 3], rng.uniform(0.2, 0.7)) for i in range(90)]
    test = [_meta(objects[i % 3], rng.uniform(0.2, 0.7)) for i in range(60)]
    by_object = {"a": "success", "b": "central", "c": "lateral"}
    decided = metadata_lookup(train, [by_object[m["object"]] for m in train],
                              test, [by_object[m["object"]] for m in test])  # fmt: skip
    assert decided.lookup.value == 1.0 and decided.excess > 0.6
    labels = ["success", "central", "lateral"]
    noise = metadata_lookup(train, [labels[i] for i in rng.integers(3, size=90)],
                            test, [labels[i] for i in rng.integers(3, size=60)])  # fmt: skip
    assert abs(noise.excess) < 0.2
    lo, hi = noise.lookup.interval
    assert lo <= noise.lookup.value <= hi


def test_metadata_lookup_cells_and_unseen_ones():
    assert metadata_key(_meta("a", 0.25)) == ("a", "sag_pull", "top", int(0.25 // MASS_BIN))
    train = [_meta("a", 0.25), _meta("a", 0.26), _meta("a", 0.27), _meta("b", 0.3)]
    result = metadata_lookup(train, ["central", "central", "success", "success"],
                             [_meta("a", 0.29), _meta("z", 0.3)], ["central", "success"])  # fmt: skip
    # cell (a, 0.2 kg) -> central; unseen z -> the training majority (a tie: central < success)
    assert result.lookup.k == 1 and result.unseen == 1 and result.cells == 2
    with pytest.raises(ValueError, match="training and test"):
        metadata_lookup([], [], [_meta("a", 0.3)], ["central"])


def _softgrasp(*args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "softgrasp_gym.cli", "dataset", *args],
                          capture_output=True, text=True, timeout=600)  # fmt: skip


def test_cli_info_and_cross_file_baseline(tmp_path):
    sample = DATA / "sample_averta2021.h5"
    info = _softgrasp("info", "--data", str(sample))
    assert info.returncode == 0, info.stderr
    assert "class mix over 16 trials" in info.stdout and "onset -> drop" in info.stdout
    assert "by grasp and object" in info.stdout and "pull_force" in info.stdout
    same = _softgrasp("baseline", "--data", str(sample), "--train", str(sample))
    assert same.returncode == 2 and "share root seed" in same.stderr
    other = tmp_path / "other_seed.h5"
    shutil.copy(sample, other)
    with h5py.File(other, "a") as f:
        f.attrs["root_seed"] = np.int64(99)
    cross = _softgrasp("baseline", "--data", str(sample), "--train", str(other))
    assert cross.returncode == 0, cross.stderr
    assert "metadata lookup" in cross.stdout and "majority class" in cross.stdout and "signal baseline" in cross.stdout


def test_merge_renumbers_trials_and_refuses_other_protocols(tmp_path):
    from softgrasp_gym.datasets.storage import merge_datasets

    sample = DATA / "sample_arapi2020.h5"
    other = tmp_path / "rbo.h5"
    shutil.copy(sample, other)
    with h5py.File(other, "a") as f:
        f.attrs["hand"] = "rbo"
    out = merge_datasets([sample, other], tmp_path / "mixed.h5")
    merged, a = load_dataset(out), load_dataset(sample)
    assert len(merged) == 2 * len(a) and merged.attrs["hand"] == "softhand+rbo" and merged.attrs["root_seed"] == -1
    assert [t.index for t in merged] == list(range(len(merged)))
    for k, t in enumerate(a):
        for copy in (merged.trial(k), merged.trial(k + len(a))):
            assert np.array_equal(copy.imu, t.imu) and copy.meta["object"] == t.meta["object"]
    with pytest.raises(ValueError, match="at least two"):
        merge_datasets([sample], tmp_path / "one.h5")
    with pytest.raises(ValueError, match="protocol"):
        merge_datasets([sample, DATA / "sample_averta2021.h5"], tmp_path / "bad.h5")
    cli = _softgrasp("merge", "--data", str(sample), str(DATA / "sample_averta2021.h5"), "--out", str(tmp_path / "x.h5"))
    assert cli.returncode == 2 and "protocol" in cli.stderr and not (tmp_path / "x.h5").exists()
