"""Priming the online predictor with the pre-roll window (SlipHold-v2), and nothing else changed."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")

from gymnasium.vector import AutoresetMode  # noqa: E402
from predictor_fixtures import WINDOW  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

import softgrasp_gym  # noqa: E402, F401
from softgrasp_gym.agents import PredictorTrigger  # noqa: E402
from softgrasp_gym.agents.evaluation import load_policy  # noqa: E402
from softgrasp_gym.agents.training import ObservationSetup  # noqa: E402
from softgrasp_gym.predictor import OnlinePredictor, load  # noqa: E402
from softgrasp_gym.wrappers import (  # noqa: E402
    FailurePredictorObservation,
    FailurePredictorReward,
    IMUWindow,
    VecFailurePredictor,
    VectorFailurePredictor,
)

V2, V0 = "softgrasp/SlipHold-v2", "softgrasp/SlipHold-v0"
HOP = 14  # 5 Hz decisions at 70 Hz
N_IMU = 17


def fifo(online: OnlinePredictor, i: int) -> np.ndarray:
    """Env ``i``'s FIFO, oldest sample first."""
    order = (online._head[i] + np.arange(online.window)) % online.window
    return online._buffer[i, torch.as_tensor(order)].numpy()


def imu(rng: np.random.Generator, *shape: int) -> np.ndarray:
    return rng.normal(0.0, 3.0, size=(*shape, N_IMU, 6)).astype(np.float32)


def oracle_probs(model, mode: str, past: np.ndarray, pad_state) -> np.ndarray:
    """Softmax of the network's last output on ``past`` (``(n, t, n_imu, 6)``) as each mode sees it."""
    with torch.inference_mode():
        x = torch.from_numpy(past)
        if mode == "windowed":
            zeros = torch.zeros((x.shape[0], WINDOW, N_IMU, 6))
            out = model(torch.cat([zeros, x], dim=1)[:, -WINDOW:])
        else:
            out, _ = model.forward_stateful(x, tuple(s.repeat(1, x.shape[0], 1) for s in pad_state))
        return torch.softmax(out[:, -1], dim=-1).numpy()


# -- OnlinePredictor.prime ----------------------------------------------------------------
@pytest.mark.parametrize("mode", ["windowed", "streaming"])
@pytest.mark.parametrize("length", [5, WINDOW, 70])
def test_priming_equals_pushing_the_history_without_its_decisions(random_net, mode, length):
    model, config = load(random_net)
    rng = np.random.default_rng(length)
    history, samples = imu(rng, 2, length), imu(rng, 3 * HOP, 2)
    primed = OnlinePredictor(model, 2, config=config, mode=mode)
    pushed = OnlinePredictor(model, 2, config=config, mode=mode)
    primed.prime(None, history)
    for t in range(length):
        pushed.push(history[:, t])
    assert primed._count.tolist() == [0, 0]  # the 5 Hz phase starts at the first push
    if mode == "windowed":
        for i in range(2):
            np.testing.assert_array_equal(fifo(primed, i), fifo(pushed, i))
        expected = np.zeros((WINDOW, N_IMU, 6), dtype=np.float32)
        kept = min(length, WINDOW)
        expected[WINDOW - kept:] = history[1, length - kept:]
        np.testing.assert_array_equal(fifo(primed, 1), expected)
    else:
        for a, b in zip(primed._state, pushed._state):
            np.testing.assert_allclose(a.numpy(), b.numpy(), atol=1e-5)  # one call vs T steps: rounding
    decided = 0
    for j in range(samples.shape[0]):
        d = primed.push(samples[j])
        ref = pushed.push(samples[j])
        assert d.decided.tolist() == [(j + 1) % HOP == 0] * 2, j
        if d.decided.any():
            decided += 1
            past = np.concatenate([history, np.moveaxis(samples[: j + 1], 0, 1)], axis=1)
            np.testing.assert_allclose(d.probs, oracle_probs(model, mode, past, getattr(primed, "_pad_state", None)), atol=1e-5)
            if length % HOP == 0:  # the same ticks: the same numbers as the pushed history
                np.testing.assert_allclose(d.probs, ref.probs, atol=1e-5)
    assert decided == 3


@pytest.mark.parametrize("mode", ["windowed", "streaming"])
def test_primed_slip_decisions_count_from_the_pushes_only(slip_net, mode):
    model, config = load(slip_net)
    p = OnlinePredictor(model, 1, config=config, mode=mode)
    p.prime([0], imu(np.random.default_rng(0), 1, 70))  # 70 samples: 5 decisions if they were pushed
    fired = []
    for t in range(5 * HOP):
        d = p.push(imu(np.random.default_rng(t), 1))
        if d.trigger[0]:
            fired.append(t)
        if t == HOP - 1:
            assert d.run[0] == 1 and d.pred[0] == model.classes.index("central")
    assert fired == [5 * HOP - 1]  # the 5th "central" decision of the episode, as unprimed


@pytest.mark.parametrize("mode", ["windowed", "streaming"])
def test_unprimed_envs_and_resets_are_unchanged(random_net, mode):
    model, config = load(random_net)
    rng = np.random.default_rng(1)
    samples = imu(rng, 2 * HOP, 2)
    plain = OnlinePredictor(model, 2, config=config, mode=mode)
    mixed = OnlinePredictor(model, 2, config=config, mode=mode)
    history = imu(rng, 1, 40)
    mixed.prime([1], history)  # env 0 stays unprimed
    mixed.prime([], np.zeros((0, 3, N_IMU, 6)))  # nothing to prime: a no-op
    if mode == "streaming":
        assert not np.allclose(mixed._state[0][:, 1].numpy(), plain._state[0][:, 1].numpy())
    for j in range(samples.shape[0]):
        a, b = plain.push(samples[j]), mixed.push(samples[j])
        np.testing.assert_array_equal(b.probs[0], a.probs[0])
        if j == HOP - 1 and mode == "windowed":  # the primed env's first decision sees its past
            np.testing.assert_array_equal(fifo(mixed, 1)[: WINDOW - HOP], history[0, HOP - WINDOW:])
            np.testing.assert_array_equal(fifo(plain, 1)[: WINDOW - HOP], 0.0)
    mixed.reset([1])  # a reset forgets the primed past
    if mode == "windowed":
        np.testing.assert_array_equal(fifo(mixed, 1), 0.0)
    else:
        for s, pad in zip(mixed._state, mixed._pad_state):
            np.testing.assert_array_equal(s[:, 1].numpy(), pad[:, 0].numpy())


def test_prime_rows_follow_the_given_env_order(random_net):
    model, config = load(random_net)
    history = imu(np.random.default_rng(2), 2, 10)
    p = OnlinePredictor(model, 3, config=config)
    p.prime([2, 0], history)
    np.testing.assert_array_equal(fifo(p, 2)[-10:], history[0])
    np.testing.assert_array_equal(fifo(p, 0)[-10:], history[1])
    np.testing.assert_array_equal(fifo(p, 1), 0.0)


def test_bad_histories_are_clear_errors(random_net):
    model, config = load(random_net)
    p = OnlinePredictor(model, 2, config=config)
    good = np.zeros((2, 5, N_IMU, 6), dtype=np.float32)
    with pytest.raises(ValueError, match=r"expected history \(len\(env_indices\), T, n_imu, 6\) = \(2, T, 17, 6\).*\(2, 5, 16, 6\)"):
        p.prime(None, np.zeros((2, 5, 16, 6)))
    with pytest.raises(ValueError, match=r"= \(1, T, 17, 6\).*got \(2, 5, 17, 6\)"):
        p.prime([0], good)
    with pytest.raises(ValueError, match=r"T >= 1.*\(2, 0, 17, 6\)"):
        p.prime(None, np.zeros((2, 0, N_IMU, 6)))
    with pytest.raises(ValueError, match=r"got \(5, 17, 6\)"):
        p.prime([0], good[0])
    bad = good.copy()
    bad[1, 3, 2, 0] = np.nan
    with pytest.raises(ValueError, match=r"finite.*rows \[1\]"):
        p.prime(None, bad)
    bad[1, 3, 2, 0] = np.inf
    with pytest.raises(ValueError, match=r"finite.*rows \[1\]"):
        p.prime(None, bad)
    with pytest.raises(ValueError, match="real numbers, got dtype bool"):
        p.prime(None, good.astype(bool))
    with pytest.raises(ValueError, match="must not repeat"):
        p.prime([1, 1], good)
    p.push(np.zeros((2, N_IMU, 6)))
    with pytest.raises(ValueError, match=r"right after reset\(\): envs \[0, 1\]"):
        p.prime(None, good)
    p.reset([0])
    p.prime([0], good[:1])  # allowed again after the reset


# -- the env's flag and the consumers -----------------------------------------------------
def test_only_sliphold_v2_asks_for_priming():
    assert gym.make(V2).unwrapped.prime_predictors is True
    assert gym.make(V2).get_wrapper_attr("prime_predictors") is True
    for env_id in (V0, "softgrasp/SlipHold-v1", "softgrasp/GraspLift-v0"):
        assert gym.make(env_id).unwrapped.prime_predictors is False


def _step_all(n_steps, fpo, vec, trigger, obs_fpo, obs_vec):
    """Step the per-env wrapper, the SB3 one and feed the trigger; their probabilities agree."""
    grip = np.zeros((1, 3), dtype=np.float32)
    start = np.array([True])
    policy_obs = {k: v[None] for k, v in obs_fpo.items()}
    for step in range(n_steps):
        trigger.predict(policy_obs, None, start)
        start = np.array([False])
        np.testing.assert_allclose(trigger.features.probs[0], obs_fpo["failure_probs"], atol=1e-6, err_msg=str(step))
        np.testing.assert_allclose(obs_vec["failure_probs"][0], obs_fpo["failure_probs"], atol=1e-6, err_msg=str(step))
        obs_fpo, *_ = fpo.step(grip[0])
        obs_vec, *_ = vec.step(grip)
        policy_obs = {k: v[None] for k, v in obs_fpo.items()}
    return obs_fpo


@pytest.mark.parametrize("mode", ["windowed", "streaming"])
def test_v2_consumers_prime_and_agree(random_net, mode):
    fpo = FailurePredictorObservation(gym.make(V2), random_net, mode=mode)
    vec = VecFailurePredictor(DummyVecEnv([lambda: gym.make(V2)]), random_net, mode=mode)
    trigger = PredictorTrigger(fpo.action_space, 1, random_net, mode=mode, prime=True)
    assert fpo.prime and vec.prime.tolist() == [True]
    obs_fpo, _ = fpo.reset(seed=3)
    vec.seed(3)
    obs_vec = vec.reset()
    np.testing.assert_array_equal(obs_vec["imu"][0], obs_fpo["imu"])
    window = obs_fpo["imu"]
    assert window.shape[0] == 70 and np.abs(window).max() > 0
    trigger.predict({k: v[None] for k, v in obs_fpo.items()}, None, np.array([True]))
    online = fpo.predictor.online
    if mode == "windowed":
        np.testing.assert_array_equal(fifo(online, 0), window[-WINDOW:])  # the pre-roll, not zeros
        np.testing.assert_array_equal(fifo(vec.predictor.online, 0), window[-WINDOW:])
        np.testing.assert_array_equal(fifo(trigger.features.online, 0), window[-WINDOW:])
    else:
        assert not np.allclose(online._state[0].numpy(), online._pad_state[0].numpy())
        for other in (vec.predictor.online, trigger.features.online):
            np.testing.assert_allclose(other._state[0].numpy(), online._state[0].numpy(), atol=1e-6)
    _step_all(3 * HOP, fpo, vec, trigger, obs_fpo, obs_vec)
    unprimed = FailurePredictorObservation(gym.make(V2), random_net, mode=mode)
    unprimed.prime = False
    unprimed.reset(seed=3)
    for _ in range(HOP):
        obs_u, *_ = unprimed.step(np.zeros(3, dtype=np.float32))
    obs_p, _ = fpo.reset(seed=3)
    for _ in range(HOP):
        obs_p, *_ = fpo.step(np.zeros(3, dtype=np.float32))
    assert not np.allclose(obs_p["failure_probs"], obs_u["failure_probs"], atol=1e-6)  # priming is seen


def test_v2_sb3_auto_reset_primes_from_the_new_episode(random_net):
    vec = VecFailurePredictor(DummyVecEnv([lambda: gym.make(V2, max_episode_steps=5)] * 2), random_net, reward=True)
    vec.seed(0)
    vec.reset()
    for _ in range(5):
        obs, _, dones, infos = vec.step(np.zeros((2, 3), dtype=np.float32))
    assert dones.tolist() == [True, True]
    for i in range(2):
        assert not np.array_equal(obs["imu"][i], infos[i]["terminal_observation"]["imu"])
        np.testing.assert_array_equal(fifo(vec.predictor.online, i), obs["imu"][i][-WINDOW:])
    np.testing.assert_array_equal(vec.predictor.online._count, [0, 0])


@pytest.mark.parametrize("autoreset", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP, AutoresetMode.DISABLED])
def test_v2_gymnasium_vector_wrapper_primes_in_every_autoreset_mode(random_net, autoreset):
    env = VectorFailurePredictor(
        gym.make_vec(V2, 2, vectorization_mode="sync", vector_kwargs={"autoreset_mode": autoreset}, max_episode_steps=4),
        random_net,
    )
    assert env.prime.tolist() == [True, True]
    obs, _ = env.reset(seed=[5, 6])
    for i in range(2):
        np.testing.assert_array_equal(fifo(env.predictor.online, i), obs["imu"][i][-WINDOW:])
    zero = np.zeros((2, 3), dtype=np.float32)
    for _ in range(4):
        obs, _, term, trunc, _ = env.step(zero)
    assert trunc.all()
    if autoreset == AutoresetMode.NEXT_STEP:
        obs, *_ = env.step(zero)  # the reset step
    elif autoreset == AutoresetMode.DISABLED:
        obs, _ = env.reset(options={"reset_mask": np.array([True, False])})
    for i in [0] if autoreset == AutoresetMode.DISABLED else [0, 1]:
        np.testing.assert_array_equal(fifo(env.predictor.online, i), obs["imu"][i][-WINDOW:])
        assert env.predictor.online._count[i] == 0
    env.close()


def test_observation_setup_puts_the_priming_predictor_inside_the_imu_window(random_net):
    setup = ObservationSetup(imu_window=4, predictor=str(random_net))
    env = setup.wrap(gym.make(V2))
    assert isinstance(env, IMUWindow) and isinstance(env.env, FailurePredictorObservation)
    obs, _ = env.reset(seed=1)
    assert obs["imu"].shape == (4, N_IMU, 6)
    full = gym.make(V2).reset(seed=1)[0]["imu"]
    np.testing.assert_array_equal(fifo(env.env.predictor.online, 0), full[-WINDOW:])  # the full window
    plain = FailurePredictorObservation(IMUWindow(gym.make(V2), 4), random_net)  # today's order: 4 samples
    plain.reset(seed=1)
    np.testing.assert_array_equal(fifo(plain.predictor.online, 0)[-4:], full[-4:])
    np.testing.assert_array_equal(fifo(plain.predictor.online, 0)[:-4], 0.0)
    assert env.observation_space == plain.observation_space
    for _ in range(HOP):  # same per-step features as a predictor primed with the full window
        obs, *_ = env.step(np.zeros(3, dtype=np.float32))
    reference = FailurePredictorObservation(gym.make(V2), random_net)
    reference.reset(seed=1)
    for _ in range(HOP):
        ref, *_ = reference.step(np.zeros(3, dtype=np.float32))
    np.testing.assert_array_equal(obs["failure_probs"], ref["failure_probs"])
    venv = setup.make_vec(V2, 2, 0, {})
    assert not isinstance(venv, VecFailurePredictor)
    assert venv.observation_space == plain.observation_space
    inner = venv.envs[0]
    while not isinstance(inner, FailurePredictorObservation):
        inner = inner.env
    venv.reset()
    assert np.abs(fifo(inner.predictor.online, 0)).max() > 0
    venv.close()


# -- SlipHold-v0: nothing primes ---------------------------------------------------------
def test_v0_nothing_primes_and_features_are_todays(random_net):
    setup = ObservationSetup(imu_window=4, predictor=str(random_net))
    env = setup.wrap(gym.make(V0))
    assert isinstance(env, FailurePredictorObservation) and isinstance(env.env, IMUWindow)  # today's order
    venv = setup.make_vec(V0, 2, 0, {})
    assert isinstance(venv, VecFailurePredictor) and venv.prime.tolist() == [False, False]
    venv.close()
    fpo = FailurePredictorReward(FailurePredictorObservation(gym.make(V0), random_net), random_net)
    assert not fpo.prime and not fpo.env.prime
    model, config = load(random_net)
    today = OnlinePredictor(model, 1, config=config)  # the zero FIFO, fed one sample per step
    obs, _ = fpo.reset(seed=2)
    np.testing.assert_array_equal(fifo(fpo.env.predictor.online, 0), 0.0)
    np.testing.assert_array_equal(fifo(fpo.predictor.online, 0), 0.0)
    trigger = load_policy("predictor_trigger", V0, {}, predictor=str(random_net)).policy
    assert trigger.prime is False
    assert load_policy("predictor_trigger", V2, {}, predictor=str(random_net)).policy.prime is True
    trigger.predict({k: v[None] for k, v in obs.items()}, None, np.array([True]))
    np.testing.assert_array_equal(fifo(trigger.features.online, 0), 0.0)
    for step in range(2 * HOP):
        obs, *_ = fpo.step(np.zeros(3, dtype=np.float32))
        d = today.push(obs["imu"][-1][None])
        if d.decided[0]:
            np.testing.assert_array_equal(obs["failure_probs"], d.probs[0], err_msg=str(step))
