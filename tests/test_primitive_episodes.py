"""The labelled action-primitive episodes (datasets/primitive_episodes.py)."""

from __future__ import annotations

import hashlib

import h5py
import numpy as np
import pytest

from softgrasp_gym.datasets.primitive_episodes import (
    FIELDS,
    INPUT_SETS,
    SCHEMA,
    SCRIPTS,
    draw_episode,
    features,
    generate,
    load_episodes,
    run_episode,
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
    assert hashlib.sha256(a.read_bytes()).digest() == hashlib.sha256(b.read_bytes()).digest()
    episodes, meta = load_episodes(a)
    assert meta["root_seed"] == 11 and meta["split"] == "test" and len(episodes) == 2
    assert meta["schema"] == SCHEMA and meta["imu_layout"] == "arapi16" and meta["frames"] is False
    for e in episodes:
        n = len(e["label"])
        assert "frame" not in e
        assert e["imu"].shape == (n, 16, 6) and e["wrist_quat"].shape == (n, 4)
        assert e["label"].max() < len(PRIMITIVES)
        assert features(e).shape == (n, 16 * 6 + 9) and np.isfinite(features(e)).all()
    scripts = [e["script"] for e in episodes]
    assert scripts == [draw_episode(s, "test")["script"] for s in np.random.SeedSequence(11).spawn(2)]


def test_frames_round_trip_byte_for_byte_and_move(tmp_path):
    a = generate(tmp_path / "a.h5", 2, 5, "train", frames=True, max_steps=12)
    b = generate(tmp_path / "b.h5", 2, 5, "train", frames=True, max_steps=12)
    assert a.read_bytes() == b.read_bytes()
    episodes, meta = load_episodes(a)
    assert meta["frames"] is True and meta["frame_size"] == (48, 48) and meta["max_steps"] == 12
    played = run_episode(draw_episode(np.random.SeedSequence(5).spawn(2)[0], "train"), frames=True, max_steps=12)
    for name in (*FIELDS, "frame"):
        np.testing.assert_array_equal(episodes[0][name], played[name])
    for e in episodes:
        assert e["frame"].shape == (12, 48, 48, 3) and e["frame"].dtype == np.uint8
        assert e["frame"].std() > 10  # an image, not a blank
        assert not np.array_equal(e["frame"][0], e["frame"][-1])  # the scene moved
    assert not np.array_equal(episodes[0]["frame"][0], episodes[1]["frame"][0])  # another episode, another scene
    signals_only, _ = load_episodes(a, frames=False)
    assert "frame" not in signals_only[0]
    np.testing.assert_array_equal(signals_only[1]["imu"], episodes[1]["imu"])


def test_the_averta17_glove_and_the_input_sets(tmp_path):
    path = generate(tmp_path / "g.h5", 1, 2, "test", imu_layout="averta17", max_steps=20)
    (episode,), meta = load_episodes(path)
    assert meta["imu_layout"] == "averta17" and meta["n_imu"] == 17
    assert episode["imu"].shape == (20, 17, 6)
    proprio, closure = features(episode, "glove+proprio"), features(episode, "glove+closure")
    assert proprio.shape == (20, 17 * 6 + 9) and closure.shape == (20, 17 * 6 + 1)
    np.testing.assert_array_equal(closure, proprio[:, : 17 * 6 + 1])  # the glove sample, then closure
    np.testing.assert_array_equal(closure[:, -1], episode["closure"])
    np.testing.assert_array_equal(features(episode, "glove"), proprio[:, : 17 * 6])
    assert np.array_equal(features(episode), proprio) and set(INPUT_SETS) == {"glove+proprio", "glove+closure", "glove"}


def test_bad_arguments_and_foreign_files_are_value_errors(tmp_path):
    with pytest.raises(ValueError, match="split"):
        generate(tmp_path / "x.h5", 1, 0, "val")
    for n in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="n_episodes"):
            generate(tmp_path / "x.h5", n, 0)
    with pytest.raises(ValueError, match="root_seed"):
        generate(tmp_path / "x.h5", 1, -3)
    with pytest.raises(ValueError, match="imu_layout"):
        generate(tmp_path / "x.h5", 1, 0, imu_layout="arapi17")
    with pytest.raises(ValueError, match="imu_layout"):
        run_episode(draw_episode(np.random.SeedSequence(0), "train"), imu_layout="glove")
    with pytest.raises(ValueError, match="frame_size"):
        generate(tmp_path / "x.h5", 1, 0, frames=True, frame_size=(48, 8))
    with pytest.raises(ValueError, match="frames"):
        generate(tmp_path / "x.h5", 1, 0, frames="yes")
    with pytest.raises(ValueError, match="max_steps"):
        generate(tmp_path / "x.h5", 1, 0, max_steps=0)
    with pytest.raises(ValueError, match="unknown inputs 'glove\\+effort'"):
        features({"label": np.zeros(3)}, "glove+effort")
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f.attrs["schema"] = "something/1"
    with pytest.raises(ValueError, match="schema") as error:
        load_episodes(tmp_path / "other.h5")
    assert "regenerate" not in str(error.value)
    with h5py.File(tmp_path / "old.h5", "w") as f:
        f.attrs["schema"] = "primitive_episodes/1"
    with pytest.raises(ValueError, match="primitive_episodes/2.*regenerate"):
        load_episodes(tmp_path / "old.h5")
    assert not (tmp_path / "x.h5").exists()
