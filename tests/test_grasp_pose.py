"""GraspPose-v0 (Choi et al. 2018): the 24 poses and their grid geometry, the task, its wrappers,
the labelled-grasps files (crash safety, augmentation), the baselines and the metrics."""

from __future__ import annotations

import gymnasium as gym
import h5py
import numpy as np
import pytest

import softgrasp_gym  # noqa: F401  (registers the tasks)
from softgrasp_gym.grasp_pose import dataset, poses
from softgrasp_gym.grasp_pose.baselines import TOP_CLOSING, pca_scores, rand_scores
from softgrasp_gym.grasp_pose.evaluate import accuracy, add_noise, occlude
from softgrasp_gym.grasp_pose.wrappers import DepthObservation, GraspPoseBandit, MultiDiscreteGraspPose
from softgrasp_gym.sensors.depth import VOXEL_SIZE, VoxelGrid

MIRROR = np.diag([1.0, -1.0, 1.0])


def box_grid(lo, hi) -> np.ndarray:
    """A grid with the voxels ``lo <= index < hi`` occupied."""
    grid = np.full((32, 32, 32), -1, dtype=np.int8)
    grid[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]] = 1
    return grid


# -- poses -------------------------------------------------------------------------------------
def test_pose_indices_round_trip_and_refuse_bad_values():
    assert [poses.encode(*poses.decode(i)) for i in range(24)] == list(range(24))
    assert poses.decode(13) == (3, 1)  # front, 45 degrees
    with pytest.raises(ValueError, match="24"):
        poses.decode(24)
    with pytest.raises(ValueError, match="direction 6"):
        poses.encode(6, 0)


@pytest.mark.parametrize("index", range(24))
def test_hand_rotations_and_their_mirrors(index):
    d, w = poses.decode(index)
    rot = poses.hand_rotation(d, w)
    np.testing.assert_allclose(rot.T @ rot, np.eye(3), atol=1e-12)
    assert np.linalg.det(rot) == pytest.approx(1.0)
    np.testing.assert_allclose(rot[:, 2], -poses.APPROACH[d])  # palm normal (-z) along the approach
    md, mw = poses.MIRROR_DIRECTION[d], poses.MIRROR_WRIST[w]
    np.testing.assert_allclose(MIRROR @ poses.APPROACH[d], poses.APPROACH[md], atol=1e-12)
    mirrored = MIRROR @ poses.closing_axis(d, w)
    assert abs(mirrored @ poses.closing_axis(md, mw)) == pytest.approx(1.0)  # same axis (a half turn apart)


@pytest.mark.parametrize("direction", range(6))
def test_down_rotation_makes_every_direction_a_top_grasp(direction):
    rot = poses.down_rotation(direction)
    assert np.linalg.det(rot) == pytest.approx(1.0)
    np.testing.assert_allclose(rot @ poses.APPROACH[direction], [0, 0, -1], atol=1e-12)
    for w in range(4):
        np.testing.assert_allclose(rot @ poses.closing_axis(direction, w), TOP_CLOSING[w], atol=1e-12)


def test_direction_grid_turns_an_upright_box_onto_its_side():
    grid = VoxelGrid(box_grid((12, 14, 0), (20, 18, 24)), np.zeros(3), VOXEL_SIZE)  # 8 x 4 x 24 voxels
    assert poses.direction_grid(grid, 0) is grid
    left = poses.direction_grid(grid, 1).occupied()
    extents = left.max(axis=0) - left.min(axis=0) + 1
    np.testing.assert_array_equal(extents, [24, 8, 4])  # z (u0) -> x, x -> y, y -> z: lying, 4 high
    assert left[:, 2].min() == 0 and abs(left[:, 0].min() - (31 - left[:, 0].max())) <= 1  # lower centre
    diagonal = poses.direction_grid(grid, 2).grid > 0  # 45 degrees: the volume kept, no holes
    assert 0.9 <= diagonal.sum() / (grid.grid > 0).sum() <= 1.6
    for line in diagonal.reshape(32, -1).T:  # along x, every line through the box is one run
        filled = np.flatnonzero(line)
        assert len(filled) == 0 or filled[-1] - filled[0] + 1 == len(filled)


def test_grasp_point_is_the_first_voxel_along_the_direction():
    grid = VoxelGrid(box_grid((10, 12, 0), (22, 20, 16)), np.array([1.0, 2.0, 0.0]), 0.01)
    top = poses.grasp_point(grid, 0)
    np.testing.assert_allclose(top, [1.16, 2.16, 0.16], atol=1e-9)  # the top face, centre column
    front = poses.grasp_point(grid, 3)
    np.testing.assert_allclose(front, [1.10, 2.16, 0.08], atol=1e-9)  # the -x face, half height
    left = poses.grasp_point(grid, 1)  # approaching along -y: the +y face
    np.testing.assert_allclose(left[1], 2.20, atol=1e-9)
    with pytest.raises(ValueError, match="empty"):
        poses.grasp_point(VoxelGrid(np.full((32, 32, 32), -1, np.int8), np.zeros(3), 0.01), 0)


def test_mirror_and_shift():
    grid = box_grid((3, 4, 0), (5, 9, 2))
    np.testing.assert_array_equal(poses.mirror_grid(poses.mirror_grid(grid)), grid)
    mirrored = np.argwhere(poses.mirror_grid(grid) > 0)
    assert (mirrored[:, 1].min(), mirrored[:, 1].max()) == (31 - 8, 31 - 4)
    shifted = np.argwhere(poses.shift_grid(grid, (2, -1, 1)) > 0)
    np.testing.assert_array_equal(shifted.min(axis=0), [5, 3, 1])
    assert (poses.shift_grid(grid, (-4, 0, 0)) > 0).sum() == (grid > 0).sum() / 2  # half shifted out


# -- task and wrappers ----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def can_top_grasp():
    env = gym.make("softgrasp/GraspPose-v0", objects="gp_can_rough", imu_noise=False)
    obs, info = env.reset(seed=0)
    records = [(obs, 0.0, False, False, info)]
    while not (records[-1][2] or records[-1][3]):
        records.append(env.step(poses.encode(0, 0)))
    env.close()
    return records


def test_the_view_gives_the_object_and_the_grid_stays(can_top_grasp):
    obs, _, _, _, info = can_top_grasp[0]
    assert obs["voxels"].shape == (1, 32, 32, 32) and obs["voxels"].dtype == np.int8
    occupied = np.argwhere(obs["voxels"][0] > 0)
    assert info["n_points"] > 300 and len(occupied) > 100
    height = (occupied[:, 2].max() + 1) * VOXEL_SIZE
    assert 0.10 <= height <= 0.125  # the can is 120 mm tall, its bottom 4 mm go with the table
    for record in can_top_grasp[1:]:
        np.testing.assert_array_equal(record[0]["voxels"], obs["voxels"])


def test_a_top_grasp_lifts_the_can_and_pays_once(can_top_grasp):
    rewards = [r[1] for r in can_top_grasp[1:]]
    info = can_top_grasp[-1][4]
    phases = [r[4]["phase"] for r in can_top_grasp[1:]]
    assert list(dict.fromkeys(phases)) == ["move", "settle", "approach", "close", "lift", "hold"]
    assert info["is_success"] and can_top_grasp[-1][2] and sum(rewards) == 1.0 == rewards[-1]
    assert info["grasp_pose"] == {"index": 0, "direction": "top", "wrist_deg": 0.0} and info["pregrasp_reached"]
    assert info["held_time"] >= 3.0 - 1e-9 and info["lift_height"] > 0.05


def test_only_the_first_action_counts_and_bad_ones_are_refused():
    env = gym.make("softgrasp/GraspPose-v0", objects="gp_ball_rough", imu_noise=False)
    assert env.action_space == gym.spaces.Discrete(24)
    env.reset(seed=1)
    _, _, _, _, info = env.step(14)
    for action in (0, 23, 5):
        _, _, _, _, info = env.step(action)
    assert info["grasp_pose"]["index"] == 14
    for bad, message in ((24, "not an integer in \\[0, 24\\)"), (1.5, "not an integer"), (np.zeros(2), "shape")):
        with pytest.raises(ValueError, match=message):
            env.step(bad)
    env.close()


@pytest.mark.parametrize(("hand", "layout", "render"), [("choi4", "arapi13", True), ("softhand", "arapi16", False)])
def test_the_task_passes_the_env_checkers_and_is_deterministic(hand, layout, render):
    """Gymnasium's and SB3's checkers (the paper's gripper and the SoftHand as the second option),
    and two envs of one seed bit-identical (grid, IMU, rewards, infos)."""
    from softgrasp_gym.testing import check_determinism, check_registered_env

    unexpected = check_registered_env("softgrasp/GraspPose-v0", check_render=render, hand=hand, imu_layout=layout)
    assert [f"{w.category.__name__}: {w.message}" for w in unexpected] == []
    check_determinism("softgrasp/GraspPose-v0", seed=7, n_steps=40, hand=hand, imu_layout=layout)


def test_wrappers():
    env = MultiDiscreteGraspPose(gym.make("softgrasp/GraspPose-v0", objects="gp_egg_smooth", imu_noise=False))
    assert env.action(np.array([2, 3])) == 11
    with pytest.raises(ValueError, match="2 integers"):
        env.action(np.array([0.5, 1.0]))
    depth = DepthObservation(env)
    obs, _ = depth.reset(seed=2)
    assert obs["depth"].shape == (240, 320) and depth.observation_space.contains(obs)
    bandit = GraspPoseBandit(gym.make("softgrasp/GraspPose-v0", objects="gp_egg_smooth", imu_noise=False))
    bandit.reset(seed=2)
    _, reward, terminated, truncated, info = bandit.step(poses.encode(1, 0))  # from the left: fails
    assert (terminated or truncated) and reward == float(info["is_success"])


# -- labelled grasps ---------------------------------------------------------------------------------
def fake_instance(split, index, root_seed, per_object, hand):
    """A labelled instance without simulation: a box whose size and labels follow the index."""
    rng = np.random.default_rng([root_seed, index])
    return {"grid": box_grid((10, 12, 0), (14 + index % 5, 18, 6 + index)), "success": rng.random((6, 4)) < 0.3,
            "errors": np.zeros((6, 4), bool), "reached": np.ones((6, 4), bool),
            "object": dataset.split_objects(split)[index % 10], "env_seed": dataset.instance_seed(root_seed, index),
            "n_points": 100 + index, "mass": 0.1}  # fmt: skip


@pytest.fixture
def fake_labeller(monkeypatch):
    calls = []

    def label(*args):
        calls.append(args[1])
        return fake_instance(*args)

    monkeypatch.setattr(dataset, "label_instance", label)
    return calls


def test_generation_is_resumable_and_refuses_foreign_parts(tmp_path, fake_labeller):
    out = tmp_path / "train.h5"
    dataset.generate("train", 2, 5, out, progress=False)
    labels = dataset.load_labels(out)
    assert len(labels) == 20 and fake_labeller == list(range(20))
    np.testing.assert_array_equal(labels.success[7], fake_instance("train", 7, 5, 2, "choi4")["success"])
    assert labels.objects[7] == "gp_tube_smooth" and labels.objects[17] == "gp_tube_smooth"  # the objects take turns
    with pytest.raises(dataset.GraspDatasetError, match="already exists"):
        dataset.generate("train", 2, 5, out, progress=False)
    # a killed run: some parts, one of them corrupt; --resume redoes only what is missing or bad
    parts = out.with_name(out.name + ".parts")
    parts.mkdir()
    header = {"schema_version": 1, "split": "train", "hand": "choi4", "root_seed": 5, "per_object": 2}
    for i in range(6):
        dataset._write_part(parts, i, header, fake_instance("train", i, 5, 2, "choi4"))
    (parts / "00003.h5").write_bytes(b"not hdf5")
    fake_labeller.clear()
    dataset.generate("train", 2, 5, out, resume=True, progress=False)
    assert fake_labeller == [3, *range(6, 20)]
    resumed = dataset.load_labels(out)
    np.testing.assert_array_equal(resumed.grids, labels.grids)
    np.testing.assert_array_equal(resumed.success, labels.success)
    fake_labeller.clear()  # resuming a finished file does nothing; another seed is refused
    assert dataset.generate("train", 2, 5, out, resume=True, progress=False).ran == 0 and fake_labeller == []
    with pytest.raises(dataset.GraspDatasetError, match="other settings"):
        dataset.generate("train", 2, 6, out, resume=True, progress=False)
    parts.mkdir()
    dataset._write_part(parts, 0, {**header, "root_seed": 6}, fake_instance("train", 0, 6, 2, "choi4"))
    with pytest.raises(dataset.GraspDatasetError, match="another generation"):
        dataset.generate("train", 2, 5, out, resume=True, progress=False)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"split": "valid"}, "'valid'"), ({"per_object": 0}, "per_object"), ({"root_seed": -1}, "root seed"),
    ({"hand": "claw"}, "'claw'"), ({"workers": 0}, "workers"),
])  # fmt: skip
def test_bad_generation_settings_write_nothing(tmp_path, kwargs, message):
    settings = {"split": "train", "per_object": 1, "root_seed": 0, "out": tmp_path / "x.h5", **kwargs}
    with pytest.raises(dataset.GraspDatasetError, match=message):
        dataset.generate(progress=False, **settings)
    assert list(tmp_path.iterdir()) == []


def test_corrupt_file_is_refused(tmp_path):
    path = tmp_path / "bad.h5"
    with h5py.File(path, "w") as f:
        f.attrs["schema_version"] = 1
        f["grids"] = np.zeros((2, 32, 32, 32), np.int8)
    with pytest.raises(ValueError, match="missing"):
        dataset.load_labels(path)
    path.write_bytes(b"truncated")
    with pytest.raises(ValueError, match="not a readable"):
        dataset.load_labels(path)


def test_samples_masks_mirrors_and_shifts(tmp_path, fake_labeller):
    dataset.generate("train", 1, 3, tmp_path / "t.h5", progress=False)
    labels = dataset.load_labels(tmp_path / "t.h5")
    plain = dataset.samples(labels)
    assert len(plain) == 6 * len(labels)
    own = plain.kind == 0
    assert plain.mask[own].all() and not plain.mask[~own, :6].any() and plain.mask[~own, 6:].all()
    np.testing.assert_array_equal(plain.targets[own, :6], labels.directions)
    np.testing.assert_array_equal(plain.targets[plain.kind == 3, 6:], labels.success[:, 3])
    full = dataset.samples(labels, mirror=True, shifts=True)
    assert len(full) == 180 * len(labels)  # 2 worlds x 6 grids x (1 + 14 shifts), the paper's 30 per grid
    first = full.instance == 0
    mirrored_own = full.grids[first][full.kind[first] == 0][15]  # the mirrored world's own grid, unshifted
    np.testing.assert_array_equal(mirrored_own, poses.mirror_grid(labels.grids[0]))
    target = full.targets[first][full.kind[first] == 0][15]
    np.testing.assert_array_equal(target[:6], labels.directions[0][list(poses.MIRROR_DIRECTION)])
    np.testing.assert_array_equal(target[6:], labels.success[0, 0][list(poses.MIRROR_WRIST)])


# -- baselines and metrics -------------------------------------------------------------------------------
def test_pca_grasps_across_the_long_axis():
    lying = box_grid((4, 14, 0), (28, 18, 4))  # long along x
    upright = box_grid((14, 14, 0), (18, 18, 24))
    scores = pca_scores(np.stack([lying, upright]))
    assert np.argmax(scores[0, :6]) == 0 and TOP_CLOSING[np.argmax(scores[0, 6:])] @ [1, 0, 0] == pytest.approx(0)
    assert np.argmax(scores[1, :6]) == 1  # a side, the first of the tied ones
    assert np.all(pca_scores(np.full((1, 32, 32, 32), -1, np.int8)) == 0)
    a, b = rand_scores(3, np.random.default_rng(4)), rand_scores(3, np.random.default_rng(4))
    np.testing.assert_array_equal(a, b)


def test_accuracy_counts_the_right_samples():
    targets = np.zeros((3, 10), np.float32)
    targets[0, [1, 2, 6]] = 1  # own grid: left or left_front; wrist 0
    targets[1, [7]] = 1  # a turned grid: wrist 45
    samples = dataset.Samples(np.zeros((3, 32, 32, 32), np.int8), targets, np.ones((3, 10), bool),
                              np.arange(3), np.array([0, 2, 4]))  # fmt: skip  (the third labels nothing)
    scores = np.zeros((3, 10))
    scores[0, 2], scores[0, 9], scores[1, 7] = 1, 1, 1
    result = accuracy(scores, samples)
    assert (result["direction"]["k"], result["direction"]["n"]) == (1, 1)
    assert (result["wrist"]["k"], result["wrist"]["n"]) == (1, 2)


def test_perturbations():
    grid = box_grid((10, 10, 0), (20, 20, 10))[None]
    noisy = add_noise(grid, 0.05, np.random.default_rng(0))
    added = ((noisy > 0) & (grid < 0)).sum() / (grid < 0).sum()
    assert added == pytest.approx(0.05, abs=0.005) and (noisy[grid > 0] > 0).all()
    cut = occlude(grid, 3, np.random.default_rng(0))
    assert (grid > 0).sum() - (cut > 0).sum() == 3 * 10 * 10
    with pytest.raises(ValueError, match="planes"):
        occlude(grid, -1, np.random.default_rng(0))

