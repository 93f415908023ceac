"""Failure-predictor wrappers: spaces, checkers, determinism, shaping, the batched VecEnv version."""

from __future__ import annotations

import copy
import warnings

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")

from predictor_fixtures import tiny_predictor  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

import softgrasp_gym  # noqa: E402, F401
from softgrasp_gym.testing import ALLOWED_WARNINGS, assert_bit_identical, rollout  # noqa: E402
from softgrasp_gym.wrappers import (  # noqa: E402
    FailurePredictorObservation,
    FailurePredictorReward,
    IMUWindow,
    VecFailurePredictor,
)
from softgrasp_gym.wrappers.predictor import MAX_TIME_SINCE_TRIGGER, shaping  # noqa: E402

ENV_ID = "softgrasp/SlipHold-v0"


def make(**options):
    return gym.make(ENV_ID, **options)


def test_observation_space_and_features(random_net):
    env = FailurePredictorObservation(make(), random_net)
    space = env.observation_space
    assert space["failure_probs"].shape == (3,)
    assert space["failure_trigger"].shape == (1,) and space["time_since_trigger"].high[0] == MAX_TIME_SINCE_TRIGGER
    obs, info = env.reset(seed=0)
    np.testing.assert_array_equal(obs["failure_probs"], [1.0, 0.0, 0.0])  # no evidence yet
    assert info["predictor"]["risk"] == 0.0
    for step in range(1, 30):
        obs, *_ , info = env.step(np.zeros(3, dtype=np.float32))
        assert space.contains(obs), step
        if step < 14:  # the first decision comes with the 14th sample (5 Hz at 70 Hz)
            np.testing.assert_array_equal(obs["failure_probs"], [1.0, 0.0, 0.0])
    assert obs["failure_probs"].sum() == pytest.approx(1.0, abs=1e-5)
    assert not np.array_equal(obs["failure_probs"], [1.0, 0.0, 0.0])


def test_trigger_and_time_since_trigger(slip_net):
    env = FailurePredictorObservation(make(), slip_net)
    env.reset(seed=0)
    triggers = []
    for _ in range(100):
        obs, *_, info = env.step(np.zeros(3, dtype=np.float32))
        triggers.append((obs["failure_trigger"][0], obs["time_since_trigger"][0]))
        if info.get("dropped") or info.get("is_success"):
            break
    fired = [i for i, (t, _) in enumerate(triggers) if t == 1.0]
    assert fired[0] == 5 * 14 - 1  # the 5th "central" decision, at the 70th sample
    assert info["predictor"]["trigger_class"] == "central"
    assert triggers[fired[0]][1] == 0.0
    assert triggers[fired[0] + 7][1] == pytest.approx(7 / 70, abs=1e-6)
    env.reset(seed=1)  # a new episode starts untriggered
    obs, *_ = env.step(np.zeros(3, dtype=np.float32))
    assert obs["failure_trigger"][0] == 0.0


def test_checkers_pass(random_net):
    from gymnasium.utils.env_checker import check_env as gym_check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = FailurePredictorReward(FailurePredictorObservation(IMUWindow(make(), 4), random_net))
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        gym_check_env(env, skip_render_check=True)
        sb3_check_env(env, warn=True, skip_render_check=True)
    # checking the wrapper is the point here, so the checker's "use env.unwrapped" advice does not apply
    allowed = [*ALLOWED_WARNINGS, ("We recommend using the raw environment", "the wrapper is under test")]
    unexpected = [str(w.message) for w in record if not any(p in str(w.message) for p, _ in allowed)]
    assert unexpected == []


def test_wrapped_env_is_deterministic_under_a_seed(random_net):
    def wrapped():
        return FailurePredictorReward(FailurePredictorObservation(make(), random_net), weight=2.0)

    a = list(rollout(wrapped(), seed=4, n_steps=40))
    b = list(rollout(wrapped(), seed=4, n_steps=40))
    assert_bit_identical(a, b)


def test_reward_term_is_reported_and_potential_based_shaping_telescopes(random_net):
    env = FailurePredictorReward(make(scenario="none"), random_net, weight=3.0, gamma=1.0)
    env.reset(seed=5)
    total, risks = 0.0, []
    for step in range(150):  # hold, then open the hand: the object drops, the episode terminates
        grip = 0.0 if step < 60 else -1.0
        obs, reward, terminated, truncated, info = env.step(np.array([grip, 0.0, 0.0], dtype=np.float32))
        terms = info["reward_terms"]
        assert reward == sum(terms.values())
        total += terms["predictor"]
        risks.append(env._risk)
        if terminated or truncated:
            break
    assert terminated and max(risks) > 0.0
    assert total == pytest.approx(0.0, abs=1e-9)  # phi(s_0) = 0 and phi(terminal) = 0


def test_shaping_forms():
    assert shaping(0.2, 0.5, False, weight=2.0, potential=True, gamma=0.9) == pytest.approx(0.9 * -1.0 + 0.4)
    assert shaping(0.2, 0.5, True, weight=2.0, potential=True, gamma=0.9) == pytest.approx(0.4)
    assert shaping(0.2, 0.5, False, weight=2.0, potential=False, gamma=0.9) == pytest.approx(-1.0)


@pytest.mark.parametrize("net", ["random_net", "slip_net"])
def test_vec_wrapper_matches_the_per_env_wrappers(net, request):
    net = request.getfixturevalue(net)
    options = {"scenario": "none"}
    seeds = [11, 12]

    def per_env(i):
        return lambda: FailurePredictorReward(FailurePredictorObservation(make(**options), net), weight=2.0)

    reference = DummyVecEnv([per_env(i) for i in range(2)])
    batched = VecFailurePredictor(DummyVecEnv([lambda: make(**options) for _ in range(2)]), net,
                                  observation=True, reward=True, weight=2.0)
    assert reference.observation_space == batched.observation_space
    for venv in (reference, batched):
        venv.seed(seeds[0])
    space = copy.deepcopy(reference.action_space)
    space.seed(0)
    obs_r, obs_b = reference.reset(), batched.reset()
    ends = 0
    release = {1: range(25, 35), 0: range(60, 70)}  # open the hand: episodes end at different steps
    for step in range(80):
        actions = np.stack([space.sample() for _ in range(2)])
        actions[:, 0] = [-1.0 if step in release[i] else 0.3 for i in range(2)]
        obs_r, rew_r, done_r, info_r = reference.step(actions)
        obs_b, rew_b, done_b, info_b = batched.step(actions)
        np.testing.assert_array_equal(done_r, done_b)
        np.testing.assert_allclose(rew_b, rew_r, rtol=1e-6, atol=1e-6, err_msg=f"step {step}")
        for key in ("failure_probs", "failure_trigger", "time_since_trigger"):
            np.testing.assert_allclose(obs_b[key], obs_r[key], atol=1e-6, err_msg=f"{key} step {step}")
            for i in np.flatnonzero(done_r):
                np.testing.assert_allclose(info_b[i]["terminal_observation"][key],
                                           info_r[i]["terminal_observation"][key], atol=1e-6)
        np.testing.assert_array_equal(obs_b["imu"], obs_r["imu"])
        ends += int(done_r.sum())
    assert ends >= 2


def test_bad_predictors_and_envs_are_clear_errors(tmp_path):
    arapi = tiny_predictor(tmp_path / "arapi", n_imu=16)
    with pytest.raises(ValueError, match="expects 16 IMUs but the env observes 17"):
        FailurePredictorObservation(make(), arapi)
    with pytest.raises(ValueError, match="no-such-predictor"):
        FailurePredictorObservation(make(), "no-such-predictor")
    with pytest.raises(ValueError, match="weight"):
        FailurePredictorReward(make(), arapi, weight=-1.0)
    with pytest.raises(ValueError, match="already has"):
        FailurePredictorObservation(FailurePredictorObservation(make(), arapi_net := tiny_predictor(tmp_path / "a17")), arapi_net)
