"""The labelled action-primitive episodes (datasets/primitive_episodes.py)."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from softgrasp_gym.datasets.primitive_episodes import (
    FIELDS,
    SCRIPTS,
    draw_episode,
    features,
    generate,
    load_episodes,
)
from softgrasp_gym.physics.primitive_labels import PRIMITIVES


def test_the_splits_share_no_object():
    for _, objects in SCRIPTS.values():
        assert not set(objects["train"]) & set(objects["test"])


def test_draws_follow_the_seed_and_the_split():
    seeds = np.random.SeedSequence(3).spawn(40)
    train = [draw_episode(s, "train") for s in seeds]
    assert train == [draw_episode(s, "train") for s in np.random.SeedSequence(3).spawn(40)]
    assert {e["script"] for e in train} == set(SCRIPTS)
    for e in train:
        assert e["object"] in SCRIPTS[e["script"]][1]["train"]
        assert (e["height"] > 0) == (e["script"] == "tip")
    test = [draw_episode(s, "test") for s in seeds]
    assert all(e["object"] in SCRIPTS[e["script"]][1]["test"] for e in test)


def test_a_file_is_reproduced_by_its_root_seed(tmp_path):
    a = generate(tmp_path / "a.h5", 2, 11, "test")
    b = generate(tmp_path / "b.h5", 2, 11, "test")
    episodes, meta = load_episodes(a)
    again, _ = load_episodes(b)
    assert meta["root_seed"] == 11 and meta["split"] == "test" and len(episodes) == 2
    for e, f in zip(episodes, again):
        for name in FIELDS:
            np.testing.assert_array_equal(e[name], f[name])
        n = len(e["label"])
        assert e["imu"].shape == (n, 16, 6) and e["wrist_quat"].shape == (n, 4)
        assert e["label"].max() < len(PRIMITIVES)
        assert features(e).shape == (n, 16 * 6 + 9) and np.isfinite(features(e)).all()
    scripts = [e["script"] for e in episodes]
    assert scripts == [draw_episode(s, "test")["script"] for s in np.random.SeedSequence(11).spawn(2)]


def test_bad_arguments_and_foreign_files_are_value_errors(tmp_path):
    with pytest.raises(ValueError, match="split"):
        generate(tmp_path / "x.h5", 1, 0, "val")
    for n in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="n_episodes"):
            generate(tmp_path / "x.h5", n, 0)
    with pytest.raises(ValueError, match="root_seed"):
        generate(tmp_path / "x.h5", 1, -3)
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f.attrs["schema"] = "something/1"
    with pytest.raises(ValueError, match="schema"):
        load_episodes(tmp_path / "other.h5")
    assert not (tmp_path / "x.h5").exists()
