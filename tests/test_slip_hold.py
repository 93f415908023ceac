"""SlipHold-v0: the task's own behaviour (the registry-wide contract is in test_envs.py)."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import softgrasp_gym  # noqa: E402, F401
from softgrasp_gym.tasks import slip_hold  # noqa: E402

ENV_ID = "softgrasp/SlipHold-v0"


def play(env, seed: int, grip: float, tilt=(0.0, 0.0)):
    """One episode at a constant action; returns the reset info, the last info and the steps."""
    obs, first = env.reset(seed=seed)
    action = np.array([grip, *tilt], dtype=np.float32)
    steps, done = 0, False
    while not done:
        obs, reward, terminated, truncated, info = env.step(action)
        steps, done = steps + 1, terminated or truncated
    return first, info, steps, obs


def test_defaults_and_spaces():
    env = gym.make(ENV_ID)
    u = env.unwrapped
    assert u.options.imu_layout == "averta17"
    assert u.options.objects == slip_hold.DEFAULT_OBJECTS
    assert u.options.mass_range == slip_hold.DEFAULT_MASS_RANGE
    assert env.action_space.shape == (3,)
    assert env.observation_space["imu"].shape == (35, 17, 6)
    assert set(env.observation_space.spaces) == {"imu", "closure", "effort", "grip", "tilt", "fragile"}
    assert env.spec.max_episode_steps > slip_hold.EPISODE_STEPS


def test_episode_starts_from_a_lifted_settled_grasp():
    env = gym.make(ENV_ID, scenario="none").unwrapped
    obs, info = env.reset(seed=0)
    assert info["draws"] == 1 and info["lifted_at_start"]
    touching, on_table = env.sim.contacts()
    assert touching.sum() >= 3 and not on_table
    assert info["labels"]["phase"] in ("lifting", "holding")
    assert 0.0 < obs["closure"][0] < 1.0 and obs["effort"][0] > 0.3  # closed on the object, pushing
    assert not np.allclose(obs["imu"][0], obs["imu"][-1])  # the window holds the pre-roll's samples


def test_nominal_grip_holds_without_a_scenario():
    env = gym.make(ENV_ID, scenario="none", imu_noise=False)
    for seed in range(3):
        _, info, steps, _ = play(env, seed, 0.0)
        assert info["is_success"] and not info["dropped"] and not info["crushed"], (seed, info)
        assert steps == slip_hold.EPISODE_STEPS
        assert info["mean_effort"] == pytest.approx(slip_hold.GRIP_NOMINAL, abs=0.05)


def test_squeezing_saves_a_sagging_grip_that_the_nominal_grip_drops():
    spec = slip_hold.DEFAULT_SCENARIO_SPEC
    env = gym.make(ENV_ID, scenario="weak_closure", imu_noise=False, objects="handle_cylinder_rough")
    outcome = {0.0: [], 1.0: []}
    for seed in range(4):
        for grip in outcome:
            first, info, _, _ = play(env, seed, grip)
            assert spec.weak_effort[0] <= first["scenario_params"]["effort_fraction"] <= spec.weak_effort[1]
            outcome[grip].append(info["is_success"] or info["crushed"])  # held until the end or crushed
    assert sum(outcome[1.0]) > sum(outcome[0.0])
    assert sum(outcome[0.0]) < len(outcome[0.0])  # the sag does drop nominal grips


def test_a_hard_squeeze_crushes_a_fragile_object():
    env = gym.make(ENV_ID, scenario="none", imu_noise=False)
    seeds = [s for s in range(20) if env.reset(seed=s)[0]["fragile"][0] == 1.0][:2]
    for seed in seeds:
        _, info, steps, _ = play(env, seed, 1.0)
        assert info["crushed"] and not info["is_success"] and steps < slip_hold.EPISODE_STEPS
        assert info["normal_force"] > slip_hold.CRUSH_FORCE
        assert info["reward_terms"]["crush"] == -100.0
        _, info, _, _ = play(env, seed, 0.0)
        assert info["is_success"] and info["max_normal_force"] < slip_hold.CRUSH_FORCE


def test_releasing_the_grip_drops_the_object():
    env = gym.make(ENV_ID, scenario="none", imu_noise=False)
    _, info, steps, _ = play(env, 1, -1.0)
    assert info["dropped"] and not info["is_success"] and steps < 100
    assert info["reward_terms"]["drop"] == -100.0


def test_tilt_is_bounded():
    env = gym.make(ENV_ID, scenario="none", imu_noise=False)
    env.reset(seed=2)
    for _ in range(60):  # 0.86 s at 0.5 rad/s: beyond the 0.3 rad limit
        obs, *_ = env.step(np.array([0.0, 1.0, -1.0], dtype=np.float32))
    np.testing.assert_allclose(obs["tilt"], [slip_hold.MAX_TILT, -slip_hold.MAX_TILT], atol=1e-6)


def test_mass_scenario_hangs_a_load_after_the_hand_over():
    env = gym.make(ENV_ID, scenario="mass", imu_noise=False).unwrapped
    _, info = env.reset(seed=3)
    lo, hi = slip_hold.DEFAULT_MASS_RANGE
    assert lo <= info["mass"] <= hi  # the object keeps its drawn mass; the load comes later
    params = info["scenario_params"]
    assert slip_hold.LOAD_DELAY[0] <= params["load_delay"] <= slip_hold.LOAD_DELAY[1]
    load = next(p for p in env.sim.perturbations if isinstance(p, slip_hold.HangingLoad))
    assert load.mass == params["added_mass"] and load.start == env.sim.time


def test_invalid_options_name_the_value():
    with pytest.raises(ValueError, match="'nope'"):
        gym.make(ENV_ID, scenario="nope")
    with pytest.raises(ValueError, match="objects"):
        gym.make(ENV_ID, objects="nope")
