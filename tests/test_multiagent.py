"""The PettingZoo envs dual_arm_recovery_v0 and _v1: PettingZoo's own tests over real episodes, for
every hand x glove layout x mount (v1: the papers' case; softgrasp_gym.testing), and the contract
beyond them."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering; must precede importing mujoco

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

pytest.importorskip("pettingzoo")

from softgrasp_gym.multiagent import ENVS, dual_arm_recovery_v0, dual_arm_recovery_v1  # noqa: E402
from softgrasp_gym.tasks.dual_arm_recovery import HELPER, HOLDER, HOLDER_PROTOCOL  # noqa: E402
from softgrasp_gym.testing import (  # noqa: E402
    PAPER_CASE,
    PHYSICS_ONLY_VERSIONS,
    assert_bit_identical,
    case_id,
    check_pettingzoo_determinism,
    check_pettingzoo_env,
    pettingzoo_cases,
)

CASES = list(pettingzoo_cases())


@pytest.mark.parametrize(("name", "options"), CASES, ids=[case_id(*case) for case in CASES])
def test_pettingzoo_tests_pass_without_unexpected_warnings(name, options):
    # parallel_api_test, api_test, parallel_seed_test, seed_test, max_cycles_test and, on the
    # paper's case, render_test (tests/test_envs.py renders every case); the allow-list
    # (agent names, the roles' different spaces) is justified in softgrasp_gym.testing
    paper = options == PAPER_CASE
    unexpected = check_pettingzoo_env(name, num_cycles=3, check_render=paper, **options)
    assert [f"{w.category.__name__}: {w.message}" for w in unexpected] == []


def test_every_pettingzoo_env_and_case_is_covered():
    assert set(ENVS) == {"dual_arm_recovery_v0", "dual_arm_recovery_v1"}
    assert {name for name, _ in CASES} == set(ENVS)
    assert {o["mount"] for name, o in CASES if name not in PHYSICS_ONLY_VERSIONS} == {"floating", "panda"}
    assert [o for name, o in CASES if name in PHYSICS_ONLY_VERSIONS] == [PAPER_CASE]


def test_v1_is_v0_on_physics_v2_and_the_gymnasium_v1():
    """dual_arm_recovery_v1 changes only the physics: it steps as v0 made with physics v2, and with the
    protocol's holder as softgrasp/DualArmRecovery-v1."""
    v1, v0_on_v2 = dual_arm_recovery_v1.parallel_env(), dual_arm_recovery_v0.parallel_env(physics="v2")
    assert v1.metadata["name"] == "dual_arm_recovery_v1" and v1.options == v0_on_v2.options
    assert dual_arm_recovery_v1.DEFAULTS == gym.spec("softgrasp/DualArmRecovery-v1").kwargs
    assert v1.options.physics.name == "v2" and dual_arm_recovery_v0.parallel_env().options.physics.name == "v1"
    assert dual_arm_recovery_v1.raw_env(physics="v1").parallel.options.physics.name == "v1"  # an explicit option wins
    gym_v1 = gym.make("softgrasp/DualArmRecovery-v1")
    obs, _ = gym_v1.reset(seed=4)
    assert_bit_identical(v1.reset(seed=4), v0_on_v2.reset(seed=4), "reset")
    assert_bit_identical(obs, v1.reset(seed=4)[0][HELPER], "reset against the Gymnasium env")
    space = gym_v1.action_space
    space.seed(0)
    for step in range(15):
        action = space.sample()
        actions = {HOLDER: HOLDER_PROTOCOL, HELPER: action}
        result = v1.step(actions)
        assert_bit_identical(result, v0_on_v2.step(actions), f"step {step}")
        assert_bit_identical(gym_v1.step(action)[0], result[0][HELPER], f"step {step} against the Gymnasium env")


def test_same_seed_is_bit_identical_across_resets():
    check_pettingzoo_determinism("dual_arm_recovery_v0", seed=3, n_steps=40, hand="softhand", imu_layout="averta17",
                                 mount="panda")


def test_with_the_protocol_holder_the_episode_is_the_gymnasium_envs():
    env = gym.make("softgrasp/DualArmRecovery-v0")
    par = dual_arm_recovery_v0.parallel_env()
    space = env.action_space
    space.seed(0)
    obs, info = env.reset(seed=4)
    pobs, pinfos = par.reset(seed=4)
    assert_bit_identical(obs, pobs[HELPER], "reset observation")
    assert_bit_identical(info, pinfos[HELPER], "reset info")
    for step in range(25):
        action = space.sample()
        obs, reward, terminated, truncated, info = env.step(action)
        pobs, rewards, terminations, truncations, infos = par.step({HOLDER: HOLDER_PROTOCOL, HELPER: action})
        assert_bit_identical(obs, pobs[HELPER], f"step {step} observation")
        # the team's reward adds the holder's squeeze term, 0 at the protocol's grip
        assert infos[HELPER]["reward_terms"]["squeeze"] == 0.0
        assert rewards[HELPER] == rewards[HOLDER] == reward
        assert (terminated, truncated) == (terminations[HELPER], truncations[HELPER])


def test_bad_actions_raise_before_anything_is_stepped():
    par = dual_arm_recovery_v0.parallel_env()
    par.reset(seed=0)
    before = par.sim.data.qpos.copy()
    good = {HOLDER: np.zeros(3), HELPER: np.zeros(7)}
    for actions, message in [({HOLDER: np.zeros(3)}, r"missing for agents \['helper'\]"),
                             ({**good, HOLDER: np.zeros(2)}, r"shape \(2,\)"),
                             ({**good, HELPER: np.r_[np.zeros(6), np.nan]}, "NaN or inf")]:
        with pytest.raises(ValueError, match=message):
            par.step(actions)
    np.testing.assert_array_equal(par.sim.data.qpos, before)
    aec = dual_arm_recovery_v0.env()
    aec.reset(seed=0)
    with pytest.raises(ValueError, match="NaN or inf"):
        aec.step(np.array([np.inf, 0.0, 0.0]))
    assert aec.agent_selection == HOLDER  # the refused action was not taken
    with pytest.raises(ValueError, match="unknown render_mode 'human'"):
        dual_arm_recovery_v0.parallel_env(render_mode="human")
    with pytest.raises(ValueError, match="max_cycles must be None or an int >= 1, got 0"):
        dual_arm_recovery_v0.parallel_env(max_cycles=0)
    with pytest.raises(ValueError, match="unknown task option"):
        dual_arm_recovery_v0.parallel_env(colour="red")


def test_a_physics_error_truncates_every_agent(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo appends its instability warnings to ./MUJOCO_LOG.TXT
    par = dual_arm_recovery_v0.parallel_env()
    par.reset(seed=0)
    par.sim.data.qvel[:] = 1e12
    obs, rewards, terminations, truncations, infos = par.step({HOLDER: np.zeros(3), HELPER: np.zeros(7)})
    assert truncations == {HOLDER: True, HELPER: True} and terminations == {HOLDER: False, HELPER: False}
    assert all(infos[a]["physics_error"] for a in (HOLDER, HELPER)) and rewards == {HOLDER: 0.0, HELPER: 0.0}
    assert par.agents == [] and all(par.observation_space(a).contains(obs[a]) for a in (HOLDER, HELPER))
    with pytest.raises(RuntimeError, match="reset"):
        par.step({HOLDER: np.zeros(3), HELPER: np.zeros(7)})
