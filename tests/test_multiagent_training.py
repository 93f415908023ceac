"""Two SB3 learners on dual_arm_recovery_v0: the agent views, a tiny training run, its files and
its leaderboard entry."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("pettingzoo")
pytest.importorskip("stable_baselines3")

from softgrasp_gym.agents.multiagent_training import AgentEnv, Partner, train_team  # noqa: E402
from softgrasp_gym.agents.recovery_evaluation import load_entry, play_episode  # noqa: E402
from softgrasp_gym.tasks.dual_arm_recovery import HELPER, HOLDER  # noqa: E402
from softgrasp_gym.testing import assert_bit_identical  # noqa: E402

TINY = """\
softgrasp/DualArmRecovery-v0: {n_envs: 1, imu_window: 5, n_steps: 64, batch_size: 64, n_epochs: 1, net_arch: [16]}
dual_arm_recovery_v0:holder: {n_envs: 1, imu_window: 5, n_steps: 64, batch_size: 64, n_epochs: 1, net_arch: [16]}
"""


def test_the_helpers_view_with_the_protocol_holder_is_the_gymnasium_env():
    view, env = AgentEnv(HELPER, Partner(HOLDER)), gym.make("softgrasp/DualArmRecovery-v0")
    assert view.observation_space == env.observation_space and view.action_space == env.action_space
    assert_bit_identical(view.reset(seed=2), env.reset(seed=2), "reset")
    space = env.action_space
    space.seed(2)
    for step in range(15):
        action = space.sample()
        assert_bit_identical(view.step(action)[:4], env.step(action)[:4], f"step {step}")
    with pytest.raises(ValueError, match="must be the two of"):
        AgentEnv(HELPER, Partner(HELPER))


def test_a_team_trains_exports_and_plays_its_leaderboard_episode(tmp_path):
    hyperparams = tmp_path / "hp.yml"
    hyperparams.write_text(TINY)
    with pytest.raises(ValueError, match="rounds must be an integer >= 2"):
        train_team(tmp_path / "one", seed=0, rounds=1, timesteps=64, hyperparams_path=hyperparams)
    team_file = train_team(tmp_path / "team", seed=0, rounds=2, timesteps=128, predictor="softhand-averta17-gru1",
                           hyperparams_path=hyperparams, progress_bar=False, log=lambda _: None)
    team = json.loads(team_file.read_text())
    assert [(r["round"], r["agent"], r["timesteps"]) for r in team["rounds"]] == [(1, HELPER, 128), (2, HOLDER, 128)]
    assert set(team["agents"]) == {HOLDER, HELPER}
    for agent in (HOLDER, HELPER):
        run = json.loads((tmp_path / "team" / agent / "run.json").read_text())
        assert run["observation"] == {"imu_window": 5, "predictor": "softhand-averta17-gru1", "phase_gate": None}
    with pytest.raises(ValueError, match="already holds a trained team"):
        train_team(tmp_path / "team", seed=0, rounds=2, timesteps=64, hyperparams_path=hyperparams)
    options = {"scenario": "weak_closure", "objects": ["handle_cylinder_smooth"]}
    entry = load_entry(str(tmp_path / "team"), options)
    assert entry.team and set(entry.policies) == {HOLDER, HELPER}
    record = play_episode(entry, options, 0)
    alone = play_episode(load_entry("no_recovery", options), options, 0)
    assert record["truth"] == alone["truth"] and record["truth_drop"] == alone["truth_drop"]  # the same twin
    assert record["steps"] >= 1 and isinstance(record["success"], bool)
    assert np.isfinite(record["trigger_time"]) if record["trigger_time"] is not None else record["decision"] == "success"
