"""Every task under Gymnasium's and SB3's vector envs (in-process and in sub-processes), and the
batched predictor wrappers."""

from __future__ import annotations

import copy

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import softgrasp_gym  # noqa: F401  (registers the tasks)
from softgrasp_gym.envs import task_ids
from softgrasp_gym.testing import PHYSICS_ONLY_VERSIONS, case_id

N_ENVS = 2
#: one id per task code: an id of PHYSICS_ONLY_VERSIONS vectorises as its earlier one
TASK_IDS = [env_id for env_id in task_ids() if env_id not in PHYSICS_ONLY_VERSIONS]
#: each task code with its default options, and one case whose options (another hand, glove and
#: mount) the sub-processes must receive
VEC_CASES = [(env_id, {}) for env_id in TASK_IDS] + [
    ("softgrasp/GraspLift-v3", {"hand": "choi4", "imu_layout": "arapi13", "mount": "panda"})]
vec_cases = pytest.mark.parametrize(("env_id", "options"), VEC_CASES, ids=[case_id(*case) for case in VEC_CASES])
SEEDS = [3, 4]


def _actions(space: gym.Space, n_steps: int, seed: int = 0) -> list[np.ndarray]:
    space = copy.deepcopy(space)
    space.seed(seed)
    return [space.sample() for _ in range(n_steps)]


def _assert_obs_equal(a: dict, b: dict, where: str) -> None:
    assert set(a) == set(b), where
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=f"{where}: {key}")


@vec_cases
def test_make_vec_sync_and_async_equal_single_envs(env_id, options):
    """Seeded sub-envs of gym.make_vec (both modes) step bit for bit like single envs,
    through a time-limit autoreset (NEXT_STEP)."""
    singles = [gym.make(env_id, max_episode_steps=4, **options) for _ in range(N_ENVS)]
    vecs = {mode: gym.make_vec(env_id, N_ENVS, vectorization_mode=mode, max_episode_steps=4, **options)
            for mode in ("sync", "async")}
    try:
        space = vecs["sync"].single_observation_space
        assert vecs["async"].single_observation_space == space == singles[0].observation_space
        ref = [env.reset(seed=s)[0] for env, s in zip(singles, SEEDS)]
        results = {mode: vec.reset(seed=SEEDS)[0] for mode, vec in vecs.items()}
        for mode, obs in results.items():
            assert vecs[mode].observation_space.contains(obs)
            for i in range(N_ENVS):
                _assert_obs_equal({k: v[i] for k, v in obs.items()}, ref[i], f"{mode} reset env {i}")
        done = np.zeros(N_ENVS, dtype=bool)
        for step, action in enumerate(_actions(singles[0].action_space, 6)):
            out = []
            for i, env in enumerate(singles):
                if done[i]:  # NEXT_STEP: the step after the end resets
                    obs, _ = env.reset()
                    out.append((obs, 0.0, False, False))
                else:
                    obs, reward, terminated, truncated, _ = env.step(action)
                    out.append((obs, reward, terminated, truncated))
            for mode, vec in vecs.items():
                obs, rewards, terminations, truncations, infos = vec.step(np.stack([action] * N_ENVS))
                for i in range(N_ENVS):
                    _assert_obs_equal({k: v[i] for k, v in obs.items()}, out[i][0], f"{mode} step {step} env {i}")
                    assert (rewards[i], terminations[i], truncations[i]) == out[i][1:], f"{mode} step {step}"
                assert infos["_object"].all()
            done = np.array([o[2] or o[3] for o in out])
        assert step >= 4  # the time limit ended and restarted every episode
    finally:
        for env in [*singles, *vecs.values()]:
            env.close()


@vec_cases
def test_sb3_subproc_vec_env_equals_dummy_vec_env(env_id, options):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    # SubprocVecEnv's workers start by forkserver and make the env by id: the "module:" prefix
    # has gym.make import softgrasp_gym (which registers the tasks) in the worker first
    venvs = [make_vec_env(f"softgrasp_gym:{env_id}", n_envs=N_ENVS, seed=7, vec_env_cls=cls, env_kwargs=options)
             for cls in (DummyVecEnv, SubprocVecEnv)]
    try:
        first = [venv.reset() for venv in venvs]
        _assert_obs_equal(*first, "reset")
        for step, action in enumerate(_actions(venvs[0].action_space, 5)):
            (obs_a, rew_a, done_a, _), (obs_b, rew_b, done_b, _) = (v.step(np.stack([action] * N_ENVS)) for v in venvs)
            _assert_obs_equal(obs_a, obs_b, f"step {step}")
            np.testing.assert_array_equal(rew_a, np.float32(rew_b))  # DummyVecEnv keeps float32 rewards
            np.testing.assert_array_equal(done_a, done_b)
    finally:
        for venv in venvs:
            venv.close()


# -- the batched failure-predictor wrappers ---------------------------------------------------
ENV_ID = "softgrasp/SlipHold-v0"
OPTIONS = {"scenario": "none"}
#: open the hand over these steps: the episodes end at different steps and restart
RELEASE = {1: range(25, 35), 0: range(60, 70)}


@pytest.fixture(scope="module")
def nets(tmp_path_factory):
    pytest.importorskip("torch")
    from predictor_fixtures import tiny_predictor

    root = tmp_path_factory.mktemp("nets")
    return {"random": tiny_predictor(root / "random"), "slip": tiny_predictor(root / "slip", slip=True)}


def _release_actions(space: gym.Space, n_steps: int) -> list[np.ndarray]:
    actions = []
    for step, action in enumerate(_actions(space, n_steps)):
        batch = np.stack([action] * N_ENVS)
        batch[:, 0] = [-1.0 if step in RELEASE[i] else 0.3 for i in range(N_ENVS)]
        actions.append(batch)
    return actions


@pytest.mark.parametrize("autoreset", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
@pytest.mark.parametrize("net", ["random", "slip"])
def test_vector_wrapper_matches_the_per_env_wrappers(nets, net, autoreset):
    from softgrasp_gym.wrappers import FailurePredictorObservation, FailurePredictorReward, VectorFailurePredictor

    net = nets[net]
    kwargs = {"vectorization_mode": "sync", "vector_kwargs": {"autoreset_mode": autoreset}, **OPTIONS}
    reference = gym.make_vec(ENV_ID, N_ENVS, wrappers=[
        lambda env: FailurePredictorReward(FailurePredictorObservation(env, net, k=2), weight=2.0)], **kwargs)
    batched = VectorFailurePredictor(gym.make_vec(ENV_ID, N_ENVS, **kwargs), net, k=2, reward=True, weight=2.0)
    assert batched.single_observation_space == reference.single_observation_space
    assert batched.observation_space == reference.observation_space
    obs_r, info_r = reference.reset(seed=SEEDS)
    obs_b, info_b = batched.reset(seed=SEEDS)
    np.testing.assert_array_equal(info_b["predictor"]["risk"], [0.0, 0.0])
    ends = triggers = 0
    for step, actions in enumerate(_release_actions(reference.single_action_space, 80)):
        obs_r, rew_r, term_r, trunc_r, info_r = reference.step(actions)
        obs_b, rew_b, term_b, trunc_b, info_b = batched.step(actions)
        np.testing.assert_array_equal(term_b, term_r)
        np.testing.assert_array_equal(trunc_b, trunc_r)
        np.testing.assert_allclose(rew_b, rew_r, rtol=1e-6, atol=1e-6, err_msg=f"step {step}")
        assert batched.observation_space.contains(obs_b)
        for key in ("failure_probs", "failure_trigger", "time_since_trigger"):
            np.testing.assert_allclose(obs_b[key], obs_r[key], atol=1e-6, err_msg=f"{key} step {step}")
            if autoreset == AutoresetMode.SAME_STEP:
                for i in np.flatnonzero(term_r | trunc_r):
                    np.testing.assert_allclose(info_b["final_obs"][i][key], info_r["final_obs"][i][key], atol=1e-6)
        np.testing.assert_array_equal(obs_b["imu"], obs_r["imu"])
        terms_r = info_r.get("reward_terms", {})
        if "predictor" in terms_r:
            live = terms_r["_predictor"]
            np.testing.assert_allclose(info_b["reward_terms"]["predictor"][live], terms_r["predictor"][live], atol=1e-6)
        for i in range(N_ENVS):
            if info_r["_predictor"][i]:
                np.testing.assert_allclose(info_b["predictor"]["risk"][i], info_r["predictor"]["risk"][i], atol=1e-6)
                assert info_b["predictor"]["trigger_class"][i] == info_r["predictor"]["trigger_class"][i]
        ends += int((term_r | trunc_r).sum())
        triggers += int(obs_b["failure_trigger"].sum())
    assert ends >= 2
    assert triggers > 0  # k=2: the trigger and time-since-trigger paths are exercised
    reference.close()
    batched.close()


def test_vector_wrapper_in_disabled_autoreset_restarts_masked_envs(nets):
    from softgrasp_gym.wrappers import VectorFailurePredictor

    env = gym.make_vec(ENV_ID, N_ENVS, vectorization_mode="sync",
                       vector_kwargs={"autoreset_mode": AutoresetMode.DISABLED}, **OPTIONS)
    wrapped = VectorFailurePredictor(env, nets["slip"], k=1)
    wrapped.reset(seed=SEEDS)
    zero = np.zeros((N_ENVS, 3), dtype=np.float32)
    for _ in range(14):  # the first decision, "central", triggers at k=1
        obs, *_ = wrapped.step(zero)
    np.testing.assert_array_equal(obs["failure_trigger"][:, 0], [1.0, 1.0])
    obs, info = wrapped.reset(options={"reset_mask": np.array([True, False])})
    np.testing.assert_array_equal(obs["failure_trigger"][:, 0], [0.0, 1.0])
    np.testing.assert_array_equal(obs["failure_probs"][0], [1.0, 0.0, 0.0])
    assert list(info["predictor"]["trigger_class"]) == [None, "central"]
    wrapped.close()


def test_vector_wrapper_under_async_equals_sync(nets):
    from softgrasp_gym.wrappers import VectorFailurePredictor

    runs = []
    for mode in ("sync", "async"):
        env = VectorFailurePredictor(gym.make_vec(ENV_ID, N_ENVS, vectorization_mode=mode, **OPTIONS),
                                     nets["random"], reward=True)
        env.reset(seed=SEEDS)
        runs.append([env.step(a)[:2] for a in _release_actions(env.single_action_space, 30)])
        env.close()
    for step, ((obs_s, rew_s), (obs_a, rew_a)) in enumerate(zip(*runs)):
        _assert_obs_equal(obs_s, obs_a, f"step {step}")
        np.testing.assert_array_equal(rew_s, rew_a)


def test_sb3_wrapper_over_subproc_vec_env_equals_dummy(nets):
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    from softgrasp_gym.wrappers import VecFailurePredictor

    def make():  # runs in a forkserver worker: the prefix imports softgrasp_gym there
        return gym.make(f"softgrasp_gym:{ENV_ID}", **OPTIONS)

    venvs = [VecFailurePredictor(cls([make] * N_ENVS), nets["random"], reward=True) for cls in (DummyVecEnv, SubprocVecEnv)]
    for venv in venvs:
        venv.seed(SEEDS[0])
    _assert_obs_equal(*(venv.reset() for venv in venvs), "reset")
    for step, actions in enumerate(_release_actions(venvs[0].action_space, 40)):
        (obs_a, rew_a, done_a, _), (obs_b, rew_b, done_b, _) = (venv.step(actions) for venv in venvs)
        _assert_obs_equal(obs_a, obs_b, f"step {step}")
        # DummyVecEnv rounds the env reward to float32 before the shaping term is added
        np.testing.assert_allclose(rew_a, rew_b, rtol=1e-6, atol=1e-6)
        np.testing.assert_array_equal(done_a, done_b)
    for venv in venvs:
        venv.close()


def test_vector_wrapper_errors_name_the_problem(nets):
    from softgrasp_gym.wrappers import FailurePredictorObservation, VectorFailurePredictor

    env = gym.make_vec(ENV_ID, N_ENVS, vectorization_mode="sync")
    with pytest.raises(ValueError, match="observation=True, reward=True or both"):
        VectorFailurePredictor(env, nets["random"], observation=False)
    with pytest.raises(ValueError, match="gamma must be in"):
        VectorFailurePredictor(env, nets["random"], reward=True, gamma=2.0)
    with pytest.raises(TypeError, match="VectorEnv"):
        VectorFailurePredictor(gym.make(ENV_ID), nets["random"])
    twice = gym.make_vec(ENV_ID, N_ENVS, vectorization_mode="sync",
                         wrappers=[lambda e: FailurePredictorObservation(e, nets["random"])])
    with pytest.raises(ValueError, match="already has"):
        VectorFailurePredictor(twice, nets["random"])
    flat = gym.make_vec("CartPole-v1", N_ENVS, vectorization_mode="sync")
    with pytest.raises(ValueError, match="Dict observation space with an 'imu' entry"):
        VectorFailurePredictor(flat, nets["random"])
    for e in (env, twice, flat):
        e.close()
