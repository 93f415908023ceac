"""The MuJoCo Warp backend on Warp's CPU device: one step against ``mj_step``, the batched
GraspLift-v0 against the CPU env, and its errors.

Tolerances (float32 on Warp against float64 in MuJoCo, one 2.04 ms physics step):
contact-free, qpos 1e-6, qvel 1e-5, IMU readings 1e-4 (m/s^2, rad/s); a held grasp of the
handle sphere (condim 6, elliptic cones, impratio 200, noslip), qpos 1e-6, qvel 1e-4, IMU
2e-3. Measured: 1e-7, 3e-7, 1.3e-5 and 1e-7, 3e-5, 4e-4. Batched env against the CPU env
over 4 control steps (28 physics steps) of an approach: IMU 3e-2 (measured 1.4e-2, on
fingers closing at up to 10 m/s^2), closure, effort, wrist pose and reward terms 2e-5
(measured 7e-6).
"""

from __future__ import annotations

import copy

import gymnasium as gym
import mujoco
import numpy as np
import pytest

pytest.importorskip("mujoco_warp")

import softgrasp_gym  # noqa: E402, F401
from softgrasp_gym.batched import BatchedGraspLift, UnsupportedModelError, warp_model  # noqa: E402
from softgrasp_gym.batched.grasp_lift import FIXED, reward_terms, rotate_quats  # noqa: E402
from softgrasp_gym.batched.model import require_warp  # noqa: E402
from softgrasp_gym.controllers.wrist import rotate_quat  # noqa: E402
from softgrasp_gym.models.objects import OBJECTS  # noqa: E402
from softgrasp_gym.tasks import rewards  # noqa: E402

OBJECT = "handle_sphere_rough"


def _one_step(env: gym.Env, move_object_up: float = 0.0) -> tuple[mujoco.MjData, object, mujoco.MjModel]:
    """One mj_step and one MuJoCo Warp step from the env's current state."""
    warp, mjw = require_warp()
    model, data = env.unwrapped.model, copy.copy(env.unwrapped.data)
    if move_object_up:
        body = env.unwrapped.sim.object_body()
        data.qpos[model.jnt_qposadr[model.body_jntadr[body]] + 2] += move_object_up
        mujoco.mj_forward(model, data)
    wmodel, host = warp_model(model, "cpu")
    with warp.ScopedDevice("cpu"):
        wdata = mjw.put_data(host, data, nworld=1, nconmax=64, njmax=512)
        reference = copy.copy(data)
        mujoco.mj_step(model, reference)
        mjw.step(wmodel, wdata)
    return reference, wdata, model


def _assert_close(reference, wdata, model, qpos, qvel, imu):
    np.testing.assert_allclose(wdata.qpos.numpy()[0], reference.qpos, atol=qpos, rtol=0)
    np.testing.assert_allclose(wdata.qvel.numpy()[0], reference.qvel, atol=qvel, rtol=0)
    np.testing.assert_allclose(wdata.sensordata.numpy()[0], reference.sensordata, atol=imu, rtol=0)
    assert model.nsensordata == 6 * 16 + 6  # 16 IMUs (acc + gyro) and the wrist's force and torque


def test_contact_free_step_matches_mj_step():
    env = gym.make("softgrasp/GraspLift-v0", objects=OBJECT)
    env.reset(seed=0)
    reference, wdata, model = _one_step(env, move_object_up=0.3)  # the object in the air, the hand in free space
    assert reference.ncon == 0 and int(wdata.nacon.numpy()[0]) == 0
    _assert_close(reference, wdata, model, qpos=1e-6, qvel=1e-5, imu=1e-4)


@pytest.mark.parametrize("seed", [0, 1])
def test_held_grasp_step_matches_mj_step(seed):
    env = gym.make("softgrasp/SlipHold-v0", objects=OBJECT, imu_layout="arapi16")
    env.reset(seed=seed)  # the hand holds the lifted sphere
    reference, wdata, model = _one_step(env)
    assert reference.ncon >= 4 and int(wdata.nacon.numpy()[0]) == reference.ncon
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and model.opt.noslip_iterations > 0
    assert 6 in model.geom_condim
    _assert_close(reference, wdata, model, qpos=1e-6, qvel=1e-4, imu=2e-3)


def test_warp_model_clears_only_the_auto_reset_flag_on_a_copy():
    env = gym.make("softgrasp/GraspLift-v0", objects=OBJECT)
    env.reset(seed=0)
    model = env.unwrapped.model
    flag = int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
    assert model.opt.disableflags & flag
    _, host = warp_model(model, "cpu")
    assert model.opt.disableflags & flag  # the env's own model is untouched
    assert host.opt.disableflags == model.opt.disableflags & ~flag


def test_an_unsupported_model_feature_is_named():
    env = gym.make("softgrasp/GraspLift-v0", objects=OBJECT)
    env.reset(seed=0)
    model = copy.copy(env.unwrapped.model)
    model.opt.solver = mujoco.mjtSolver.mjSOL_PGS
    with pytest.raises(UnsupportedModelError, match="mjSOL_PGS"):
        warp_model(model, "cpu")


# -- BatchedGraspLift ----------------------------------------------------------------------
@pytest.fixture(scope="module")
def batched():
    env = BatchedGraspLift(2, object=OBJECT, device="cpu")
    yield env
    env.close()


def _cpu_env():
    """The CPU GraspLift-v0 the batched env stands for (its object, base mass and friction, fixed options)."""
    mass, friction = OBJECTS[OBJECT].base_mass, OBJECTS[OBJECT].friction
    return gym.make("softgrasp/GraspLift-v0", objects=OBJECT, mass_range=(mass, mass),
                    friction_range=(friction, friction), **FIXED)


def test_batched_env_follows_the_cpu_env(batched):
    """The first steps of an approach (hand moving down, closing; the object on the table)."""
    seeds = [5, 6]
    obs, _ = batched.reset(seed=seeds)
    assert batched.observation_space.contains(obs)
    cpus = [_cpu_env() for _ in seeds]
    reference = [env.reset(seed=s)[0] for env, s in zip(cpus, seeds)]
    for key in obs:
        np.testing.assert_array_equal(obs[key], np.stack([r[key] for r in reference]), err_msg=key)
    actions = np.zeros((2, 7), dtype=np.float32)
    actions[:, 2], actions[:, 3], actions[:, 6] = -0.4, [0.2, -0.2], [1.0, 0.5]
    for step in range(4):
        obs, rew, term, trunc, info = batched.step(actions)
        assert batched.observation_space.contains(obs)
        for i, env in enumerate(cpus):
            ref_obs, ref_rew, ref_term, ref_trunc, ref_info = env.step(actions[i])
            assert (term[i], trunc[i]) == (ref_term, ref_trunc)
            np.testing.assert_allclose(obs["imu"][i], ref_obs["imu"], atol=3e-2, err_msg=f"step {step}")
            for key in ("closure", "effort", "wrist_pos", "wrist_quat"):
                np.testing.assert_allclose(obs[key][i], ref_obs[key], atol=2e-5, err_msg=f"{key} step {step}")
            for name, value in ref_info["reward_terms"].items():
                assert info["reward_terms"][name][i] == pytest.approx(value, abs=2e-5), (name, step)
            assert rew[i] == pytest.approx(ref_rew, abs=1e-4)


def test_batched_env_restarts_finished_worlds_next_step(batched, monkeypatch):
    monkeypatch.setattr(batched, "max_episode_steps", 2)
    batched.reset(seed=3)
    zeros = np.zeros((2, 7), dtype=np.float32)
    batched.step(zeros)
    _, _, term, trunc, _ = batched.step(zeros)
    assert trunc.all() and not term.any()
    obs, rew, term, trunc, info = batched.step(zeros)  # NEXT_STEP: the reset observation, no reward
    assert not (term.any() or trunc.any()) and (rew == 0.0).all()
    assert not info["_reward_terms"].any()
    np.testing.assert_array_equal(obs["imu"][:, 0], obs["imu"][:, -1])  # a fresh window: the settled sample
    obs, rew, *_ = batched.step(zeros)
    assert (rew != 0.0).all()


def test_batched_reward_terms_equal_the_task_terms():
    rng = np.random.default_rng(0)
    n = 50
    args = (rng.uniform(0, 0.3, n), rng.integers(0, 6, n), 6, rng.uniform(-0.05, 0.2, n), rng.random(n) < 0.5,
            rng.random(n) < 0.5, rng.random(n) < 0.5, rng.uniform(-1, 1, (n, 7)))
    terms = reward_terms(*args)
    dist, touching, parts, gain, at_target, done, dropped, actions = args
    for i in range(n):
        expected = {"reach": rewards.reach(dist[i]), "contact": rewards.contact(touching[i], parts),
                    "lift": rewards.lift(gain[i], 0.10), "hold": rewards.hold(at_target[i]),
                    "success": rewards.success(done[i]), "drop": rewards.drop(dropped[i]),
                    "control": rewards.control_cost(actions[i])}
        for name, value in expected.items():
            assert terms[name][i] == pytest.approx(value, abs=1e-12), name
    quats = rng.normal(size=(n, 4))
    quats /= np.linalg.norm(quats, axis=1, keepdims=True)
    rotvecs = rng.normal(size=(n, 3)) * 0.05
    rotvecs[0] = 0.0
    np.testing.assert_allclose(rotate_quats(quats, rotvecs), [rotate_quat(q, r) for q, r in zip(quats, rotvecs)],
                               atol=1e-12)


@pytest.mark.parametrize("kwargs, message", [
    ({"imu_noise": True}, "needs imu_noise=False"),
    ({"scenario": "pull"}, "needs scenario='none'"),
    ({"mount": "panda"}, "needs mount='floating'"),
    ({"domain": 1}, "option 'domain' is not supported"),
    ({"object": "teapot"}, "unknown object 'teapot'"),
    ({"device": "cuda:7"}, "unknown Warp device 'cuda:7'"),
])
def test_batched_env_refuses_what_it_does_not_support(kwargs, message):
    with pytest.raises(ValueError, match=message):
        BatchedGraspLift(2, **kwargs)


def test_batched_env_checks_actions(batched):
    batched.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(7,\), expected \(2, 7\)"):
        batched.step(np.zeros(7))
    bad = np.zeros((2, 7))
    bad[1, 3] = np.nan
    with pytest.raises(ValueError, match=r"NaN or inf for envs \[1\]"):
        batched.step(bad)
    with pytest.raises(ValueError, match="num_envs must be a positive integer, got 0"):
        BatchedGraspLift(0)
