"""softgrasp_gym.wrappers: checkers, determinism, correctness, composition, vector envs."""

from __future__ import annotations

import copy
import warnings

import gymnasium as gym
import numpy as np
import pytest

import softgrasp_gym  # noqa: F401  (registers the tasks)
from softgrasp_gym.sensors.noise import IMUNoiseSpec
from softgrasp_gym.testing import ALLOWED_WARNINGS, assert_bit_identical, rollout
from softgrasp_gym.wrappers import (
    DomainRandomization,
    IMUWindow,
    SensorDropout,
    SensorLatency,
    SensorNoise,
)

ENV_ID = "softgrasp/GraspLift-v0"
OPTIONS = {"objects": "cylinder_rough", "grasp": "lateral"}
WINDOW = 35  # the task's default imu_window

#: Checking a wrapped env is the point here, so Gymnasium's advice to check the unwrapped
#: env instead does not apply; everything else is what the registry tests allow.
ALLOWED = ALLOWED_WARNINGS + (
    ("is different from the unwrapped version", "the wrappers are what is being checked"),
)

DR_RANGES = {
    "mass_scale": (0.5, 2.0),
    "friction_scale": (0.6, 1.5),
    "stiffness_scale": (0.7, 1.4),
    "damping_scale": (0.5, 2.0),
}


def make(**extra):
    return gym.make(ENV_ID, **OPTIONS, **extra)


def stack(env):
    env = DomainRandomization(env, **DR_RANGES)
    env = SensorNoise(env, IMUNoiseSpec())
    env = SensorLatency(env, 2)
    env = SensorDropout(env, 0.3)
    return IMUWindow(env, 10)


FACTORIES = {
    "window-slice": lambda env: IMUWindow(env, 10),
    "window-buffer": lambda env: IMUWindow(env, 50),
    "noise": lambda env: SensorNoise(env, IMUNoiseSpec()),
    "latency": lambda env: SensorLatency(env, 3),
    "dropout": lambda env: SensorDropout(env, 0.5),
    "randomization": lambda env: DomainRandomization(env, **DR_RANGES),
    "stack": stack,
}


def unexpected(record):
    return [str(w.message) for w in record if not any(p in str(w.message) for p, _ in ALLOWED)]


@pytest.mark.parametrize("name", list(FACTORIES))
def test_checkers(name):
    from gymnasium.utils.env_checker import check_env as gym_check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        env = FACTORIES[name](make())
        try:
            gym_check_env(env, skip_render_check=True)
            sb3_check_env(env, warn=True, skip_render_check=True)
        finally:
            env.close()
    assert unexpected(record) == []


@pytest.mark.parametrize("name", list(FACTORIES))
def test_deterministic_and_in_space(name):
    envs = [FACTORIES[name](make()) for _ in range(2)]
    try:
        for i, (a, b) in enumerate(zip(*(rollout(env, 3, 50) for env in envs))):
            assert_bit_identical(a, b, f"{name} record {i}")
            assert a[0] in envs[0].observation_space, f"{name} record {i}"
    finally:
        for env in envs:
            env.close()


def paired(wrapper, n_steps=40, seed=5, **extra):
    """Step a wrapped env and a bare one with the same seed and actions (wrapper draws no rng)."""
    wrapped, raw = wrapper(make(**extra)), make(**extra)
    pairs = list(zip(rollout(wrapped, seed, n_steps), rollout(raw, seed, n_steps)))
    wrapped.close()
    raw.close()
    assert len(pairs) == n_steps + 1 + sum(bool(p[1][2] or p[1][3]) for p in pairs[1:])
    return [(w[0], r[0]) for w, r in pairs]


def test_latency_delays_by_n():
    n = 3
    pairs = paired(lambda env: SensorLatency(env, n))
    raw_imu = [r["imu"] for _, r in pairs]
    for t, (w, r) in enumerate(pairs):
        np.testing.assert_array_equal(w["imu"], raw_imu[max(t - n, 0)])
        np.testing.assert_array_equal(w["closure"], r["closure"])  # only the IMU is delayed
    assert not np.array_equal(raw_imu[-1], raw_imu[-1 - n])


def test_latency_zero_is_identity():
    for w, r in paired(lambda env: SensorLatency(env, 0), n_steps=10):
        assert_bit_identical(w, r)


@pytest.mark.parametrize("k", [1, 10, WINDOW, 50])
def test_window_has_last_k_samples_in_order(k):
    pairs = paired(lambda env: IMUWindow(env, k), n_steps=30)
    history = [pairs[0][1]["imu"][0]] * max(k, WINDOW) + [r["imu"][-1] for _, r in pairs[1:]]
    for t, (w, r) in enumerate(pairs):
        assert w["imu"].shape == (k, 16, 6) and w["imu"].dtype == np.float32
        expected = np.stack(history[: max(k, WINDOW) + t][-k:])
        np.testing.assert_array_equal(w["imu"], expected)
        if k <= WINDOW:  # sliced from the env's own window
            np.testing.assert_array_equal(w["imu"], r["imu"][-k:])
        else:  # ring buffer: the env's window is its newest WINDOW samples
            np.testing.assert_array_equal(w["imu"][-WINDOW:], r["imu"])
    assert IMUWindow(make(), k).observation_space["imu"].shape == (k, 16, 6)


def test_window_buffer_matches_env_window():
    # a larger env window sliced to k equals a ring buffer of k samples on a smaller one
    big = paired(lambda env: IMUWindow(env, 8), n_steps=20, imu_window=20)
    small = paired(lambda env: IMUWindow(env, 8), n_steps=20, imu_window=3)
    for (a, _), (b, _) in zip(big, small):
        np.testing.assert_array_equal(a["imu"], b["imu"])


def test_dropout_flags_match_dropped_imus():
    value = -7.5
    seen = []
    env = SensorDropout(make(), 0.5, value=value)
    for seed in range(4):
        obs, _ = env.reset(seed=seed)
        flags = obs["imu_dropped"].copy()
        assert flags.dtype == np.float32 and flags.shape == (16,)
        assert set(np.unique(flags)) <= {0.0, 1.0}
        seen.append(flags)
        for _ in range(5):
            dropped = obs["imu_dropped"] == 1.0
            np.testing.assert_array_equal(obs["imu_dropped"], flags)  # per episode
            assert (obs["imu"][:, dropped, :] == value).all()
            assert not (obs["imu"][:, ~dropped, :] == value).all(axis=(0, 2)).any()
            obs, *_ = env.step(env.action_space.sample())
    env.close()
    assert any(not np.array_equal(seen[0], s) for s in seen[1:])  # redrawn per episode
    assert 0 < np.mean(seen) < 1


@pytest.mark.parametrize("rate", [0.0, 1.0])
def test_dropout_extreme_rates(rate):
    env = SensorDropout(make(), rate)
    obs, _ = env.reset(seed=0)
    np.testing.assert_array_equal(obs["imu_dropped"], np.full(16, rate, dtype=np.float32))
    assert (obs["imu"] == 0.0).all() == (rate == 1.0)
    env.close()


def test_noise_off_is_identity_and_on_adds_noise():
    clean = {"imu_noise": False, "slip_vibration": False}
    for w, r in paired(lambda env: SensorNoise(env, IMUNoiseSpec.off()), n_steps=20, **clean):
        assert_bit_identical(w, r)
    white = IMUNoiseSpec.off().replace(white=True)
    pairs = paired(lambda env: SensorNoise(env, white), n_steps=20, **clean)
    diff = np.stack([w["imu"][-1] - r["imu"][-1] for w, r in pairs]).astype(np.float64)
    assert (diff != 0).mean() > 0.99
    assert 0.85 < diff[..., :3].std() / white.accel_white_std < 1.15
    assert 0.85 < diff[..., 3:].std() / white.gyro_white_std < 1.15
    pairs = paired(lambda env: SensorNoise(env, IMUNoiseSpec()), n_steps=20, **clean)
    # each sample is noised once: the noisy window shifts along with the clean one
    np.testing.assert_array_equal(pairs[5][0]["imu"][1:], pairs[6][0]["imu"][:-1])
    with pytest.raises(TypeError):
        SensorNoise(make(), {"white": True})


def hand_params(env):
    sim = env.unwrapped.sim
    m, dofs, body = sim.model, sim.hand_dofs(), sim.object_body()
    joints = np.unique(m.dof_jntid[dofs])
    return (
        float(m.body_mass[body]),
        m.body_inertia[body].copy(),
        m.geom_friction[sim.object_geoms(), 0].copy(),
        m.jnt_stiffness[joints].copy(),
        m.dof_damping[dofs].copy(),
    )


def test_randomization_applied_in_range_and_not_accumulating():
    ref = make()
    ref.reset(seed=0)
    _, _, _, stiffness0, damping0 = hand_params(ref)
    ref.close()
    assert (stiffness0 > 0).all() and (damping0 > 0).all()
    env = DomainRandomization(make(), **DR_RANGES)
    drawn = []
    for seed in range(6):
        _, info = env.reset(seed=seed if seed % 2 else None)
        f = info["randomization"]
        drawn.append(f["mass_scale"])
        for name, (lo, hi) in DR_RANGES.items():
            assert lo <= f[name] <= hi
        mass, inertia, friction, stiffness, damping = hand_params(env)
        base = env.unwrapped.sim.compiled(info["object"]).objects["object"]
        np.testing.assert_allclose(mass, info["mass"] * f["mass_scale"], rtol=1e-12)
        np.testing.assert_allclose(inertia, base.base_inertia * mass / base.base_mass, rtol=1e-12)
        np.testing.assert_allclose(friction, info["friction"] * f["friction_scale"], rtol=1e-12)
        np.testing.assert_allclose(stiffness, stiffness0 * f["stiffness_scale"], rtol=1e-12)
        np.testing.assert_allclose(damping, damping0 * f["damping_scale"], rtol=1e-12)
        assert f["mass"] == mass and f["friction"] == friction[0]
        _, _, _, _, step_info = env.step(env.action_space.sample())
        assert step_info["randomization"] == f
    assert len(set(drawn)) == len(drawn)
    # back to (1, 1): the nominal model, whatever the earlier episodes drew
    env.ranges = {name: (1.0, 1.0) for name in DR_RANGES}
    _, info = env.reset(seed=1)
    mass, _, friction, stiffness, damping = hand_params(env)
    assert mass == info["mass"] and (friction == info["friction"]).all()
    np.testing.assert_array_equal(stiffness, stiffness0)
    np.testing.assert_array_equal(damping, damping0)
    env.close()


def test_randomization_identity_matches_bare_env():
    pairs = paired(lambda env: DomainRandomization(env), n_steps=20)
    for w, r in pairs[:1]:  # the one draw per reset shifts the env's rng stream afterwards
        assert_bit_identical(w, r)


def test_randomization_changes_the_dynamics():
    lo = DomainRandomization(make(), stiffness_scale=(0.3, 0.3), damping_scale=(0.3, 0.3))
    hi = DomainRandomization(make(), stiffness_scale=(3.0, 3.0), damping_scale=(3.0, 3.0))
    closing = np.array([0, 0, 0, 0, 0, 0, 1.0], dtype=np.float32)
    out = []
    for env in (lo, hi):
        env.reset(seed=0)
        for _ in range(15):
            obs, *_ = env.step(closing)
        out.append(obs["closure"][0])
        env.close()
    assert out[0] != out[1]


@pytest.mark.parametrize(
    "build",
    [
        lambda: IMUWindow(make(), 0),
        lambda: IMUWindow(make(), 2.5),
        lambda: IMUWindow(make(), True),
        lambda: SensorLatency(make(), -1),
        lambda: SensorLatency(make(), 1.0),
        lambda: SensorDropout(make(), 1.5),
        lambda: SensorDropout(make(), -0.1),
        lambda: SensorDropout(make(), 0.1, value=float("nan")),
        lambda: SensorDropout(SensorDropout(make(), 0.1), 0.1),
        lambda: DomainRandomization(make(), mass_scale=(0.0, 1.0)),
        lambda: DomainRandomization(make(), friction_scale=(1.2, 1.1)),
        lambda: DomainRandomization(make(), stiffness_scale=(1.0,)),
        lambda: DomainRandomization(make(), damping_scale=(1.0, float("inf"))),
        lambda: DomainRandomization(make(), damping_scale=(-2.0, -1.0)),
    ],
)
def test_invalid_arguments(build):
    with pytest.raises(ValueError):
        build()


def test_make_vec_sync():
    envs = gym.make_vec(
        ENV_ID,
        num_envs=2,
        vectorization_mode="sync",
        wrappers=[
            lambda e: DomainRandomization(e, mass_scale=(0.8, 1.2)),
            lambda e: SensorLatency(e, 1),
            lambda e: SensorDropout(e, 0.5),
            lambda e: IMUWindow(e, 5),
        ],
        **OPTIONS,
    )
    try:
        obs, info = envs.reset(seed=0)
        assert obs["imu"].shape == (2, 5, 16, 6) and obs["imu_dropped"].shape == (2, 16)
        assert obs in envs.observation_space
        assert info["randomization"]["mass_scale"].shape == (2,)
        for _ in range(3):
            obs, *_ = envs.step(envs.action_space.sample())
        assert obs in envs.observation_space
    finally:
        envs.close()


def test_sb3_dummy_vec_env():
    from stable_baselines3.common.vec_env import DummyVecEnv

    venv = DummyVecEnv([lambda: stack(make()) for _ in range(2)])
    venv.seed(0)
    obs = venv.reset()
    assert obs["imu"].shape == (2, 10, 16, 6) and obs["imu_dropped"].shape == (2, 16)
    for _ in range(3):
        obs, reward, done, infos = venv.step(np.stack([venv.action_space.sample()] * 2))
    assert "randomization" in infos[0] and reward.shape == (2,)
    venv.close()


def test_wrappers_do_not_share_observations():
    env = SensorLatency(IMUWindow(make(), 4), 1)
    obs, _ = env.reset(seed=0)
    before = copy.deepcopy(obs)
    env.step(env.action_space.sample())
    assert_bit_identical(obs, before)
    env.close()
