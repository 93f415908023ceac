"""PrimitiveSelect-v0 and ReactiveAdapt-v0 (+ Continuous): the decision semantics, the mount
restriction, the wrappers, and one full grasp (the registry-wide contract is tests/test_envs.py)."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering; must precede importing mujoco

import pickle  # noqa: E402

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import softgrasp_gym  # noqa: E402, F401
from softgrasp_gym.controllers.covariation import BASIS  # noqa: E402
from softgrasp_gym.controllers.primitives import PRIMITIVE_NAMES  # noqa: E402
from softgrasp_gym.models.household import TRAIN_OBJECTS  # noqa: E402
from softgrasp_gym.tasks.reactive_adapt import MAX_ADAPTATION, covariation_objects  # noqa: E402
from softgrasp_gym.testing import assert_bit_identical  # noqa: E402
from softgrasp_gym.wrappers.primitives import ObjectView, OneDecision  # noqa: E402

SELECT, ADAPT, CONTINUOUS = (f"softgrasp/{n}-v0" for n in ("PrimitiveSelect", "ReactiveAdapt", "ReactiveAdaptContinuous"))


def test_first_action_decides_and_later_actions_are_ignored():
    a, b = gym.make(SELECT), gym.make(SELECT)
    obs_a, _ = a.reset(seed=4)
    obs_b, _ = b.reset(seed=4)
    assert obs_a["decided"][0] == 0 and not obs_a["primitive"].any()
    for step in range(60):
        ra = a.step(np.int64(1))
        rb = b.step(np.int64(1 if step == 0 else (step * 5) % 9))
        assert_bit_identical(ra, rb, f"step {step}")
    assert ra[0]["decided"][0] == 1 and ra[0]["primitive"][1] == 1 and ra[-1]["primitive"] == "top_left"


def test_the_arm_cannot_reach_lateral_and_says_so():
    env = gym.make(SELECT, mount="panda")
    try:
        obs, _ = env.reset(seed=0)
        lateral = PRIMITIVE_NAMES.index("lateral")
        assert obs["available"][lateral] == 0 and obs["available"][PRIMITIVE_NAMES.index("top")] == 1
        obs, reward, terminated, truncated, info = env.step(np.int64(lateral))
        assert terminated and not truncated and reward == 0.0
        assert info["unavailable"] and not info["is_success"] and info["primitive"] == "lateral"
    finally:
        env.close()
    floating = gym.make(SELECT)
    assert floating.reset(seed=0)[0]["available"].all()


def test_reactive_adapt_resets_at_the_felt_contact():
    env = gym.make(ADAPT)
    obs, info = env.reset(seed=2)
    assert info["object"] in covariation_objects("train")
    assert obs["decided"][0] == 0 and obs["primitive"].sum() == 1
    assert obs["detected"][0] == 1 and np.isfinite(obs["profile"]).all() and np.abs(obs["profile"]).max() > 0
    obs, _, _, _, info = env.step(np.int64(9))
    np.testing.assert_allclose(info["adaptation"], BASIS[9])
    assert obs["decided"][0] == 1


def test_continuous_adaptation_is_scaled_and_clipped():
    env = gym.make(CONTINUOUS)
    env.reset(seed=2)
    _, _, _, _, info = env.step(np.array([0.5, -3.0], dtype=np.float32))
    np.testing.assert_allclose(info["adaptation"], [0.5 * MAX_ADAPTATION, -MAX_ADAPTATION])


def test_one_decision_plays_the_episode_in_one_step():
    wrapped, plain = OneDecision(gym.make(ADAPT)), gym.make(ADAPT)
    wrapped.reset(seed=5)
    plain.reset(seed=5)
    obs, reward, terminated, truncated, info = wrapped.step(np.int64(3))
    total, done = 0.0, False
    while not done:
        p_obs, r, term, trunc, p_info = plain.step(np.int64(3))
        total, done = total + r, term or trunc
    assert terminated or truncated
    assert reward == total and info["is_success"] == p_info["is_success"]
    assert_bit_identical(obs, p_obs)


@pytest.mark.parametrize("mode", ["rgb", "depth"])
def test_object_view_renders_once_per_episode(mode):
    env = ObjectView(gym.make(SELECT), mode, (48, 64))
    try:
        obs, _ = env.reset(seed=1)
        image = obs[mode]
        assert env.observation_space.contains(obs)
        assert image.shape == ((48, 64, 3) if mode == "rgb" else (48, 64, 1))
        if mode == "rgb":
            assert image.dtype == np.uint8 and image.std() > 5
        else:
            assert 0.2 < image.min() < 1.0 and image.dtype == np.float32
        after, *_ = env.step(np.int64(0))
        np.testing.assert_array_equal(after[mode], image)  # the image the choice was made on
        clone = pickle.loads(pickle.dumps(env))
        np.testing.assert_array_equal(clone.reset(seed=1)[0][mode], image)
    finally:
        env.close()


def test_object_view_rejects_bad_arguments():
    with pytest.raises(ValueError, match="'ir'"):
        ObjectView(gym.make(SELECT), "ir")
    with pytest.raises(ValueError, match="size"):
        ObjectView(gym.make(SELECT), "rgb", (8, 8))


def test_a_success_is_a_5_s_hold_12_cm_up():
    """The human label on long objects lying at 45 degrees (Top-left / Top-right) lifts
    some; each success held the object through the whole hold."""
    bars = [o.spec.name for o in TRAIN_OBJECTS if o.kind == "bar"]
    env = gym.make(SELECT, objects=bars)
    successes = 0
    for seed in range(4):
        _, info = env.reset(seed=seed)
        rest = env.unwrapped.sim.object_pose()[0][2]
        action, done = PRIMITIVE_NAMES.index(info["configuration"]["label"]), False
        while not done:
            _, reward, terminated, truncated, info = env.step(np.int64(action))
            done = terminated or truncated
        if info["is_success"]:
            successes += 1
            assert reward == 1.0 and info["grasp_phase"] == "done"
            assert info["held_time"] >= 5.0 - 1e-9
            assert env.unwrapped.sim.object_pose()[0][2] - rest > 0.06
        else:
            assert reward == 0.0
    assert successes >= 1


def _first_steps(env: gym.Env, seed: int, action, n_steps: int) -> list:
    records = [env.reset(seed=seed)]
    records += [env.step(action) for _ in range(n_steps)]
    return records


@pytest.mark.parametrize("base, action", [(SELECT, np.int64(1)), (ADAPT, np.int64(3)),
                                          (CONTINUOUS, np.array([0.5, -0.5], dtype=np.float32))])
def test_v1_is_v0_on_physics_v2(base, action):
    """The v1 primitive tasks change only the physics: each steps as its v0 made with physics v2
    (the compliant pads), and unlike v0's default."""
    v1_id = base.replace("-v0", "-v1")
    v1, v0_on_v2, v0 = gym.make(v1_id), gym.make(base, physics="v2"), gym.make(base)
    assert v1.unwrapped.options.physics.name == "v2" and v0.unwrapped.options.physics.name == "v0"
    assert v1.unwrapped.options == v0_on_v2.unwrapped.options and v1.spec.max_episode_steps == v0.spec.max_episode_steps
    v1_records = _first_steps(v1, 3, action, 40)
    assert_bit_identical(v1_records, _first_steps(v0_on_v2, 3, action, 40), f"{v1_id} against {base} on physics v2")
    v0_records = _first_steps(v0, 3, action, 40)
    assert not np.array_equal(v1_records[-1][0]["imu"], v0_records[-1][0]["imu"])  # the pads change the physics
    assert gym.make(v1_id, physics="v0").unwrapped.options.physics.name == "v0"  # an explicit option still wins
