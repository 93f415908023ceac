"""RewardWeights (a training reward from the task's terms), its hyper-parameters, and gSDE runs."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import softgrasp_gym  # noqa: F401
from softgrasp_gym.wrappers import RewardWeights

ENV_ID = "softgrasp/SlipHold-v0"
SQUEEZE = np.array([1.0, 0.0, 0.0], dtype=np.float32)  # the hardest grip: a large effort term


def rollout(env, steps: int = 40):
    env.reset(seed=4)
    out = []
    for _ in range(steps):
        _, reward, terminated, truncated, info = env.step(SQUEEZE)
        out.append((reward, dict(info["reward_terms"])))
        if terminated or truncated:
            break
    return out


def test_the_reward_is_the_terms_reweighted_and_info_is_unchanged():
    plain = rollout(gym.make(ENV_ID))
    weighted = rollout(RewardWeights(gym.make(ENV_ID), {"effort": 0.1, "hold": 2.0}))
    assert [terms for _, terms in weighted] == [terms for _, terms in plain]  # same episode, same terms
    for (reward, terms), (task_reward, _) in zip(weighted, plain):
        assert task_reward == pytest.approx(sum(terms.values()))
        expected = task_reward + (0.1 - 1.0) * terms["effort"] + (2.0 - 1.0) * terms["hold"]
        assert reward == pytest.approx(expected) and isinstance(reward, float)
    assert any(terms["effort"] < -0.3 for _, terms in plain)  # the effort term was exercised
    assert weighted[0][0] != plain[0][0]


def test_weights_of_one_leave_the_reward_as_it_was():
    plain = rollout(gym.make(ENV_ID), 10)
    same = rollout(RewardWeights(gym.make(ENV_ID), {"effort": 1.0, "drop": 1}), 10)
    assert [r for r, _ in same] == [r for r, _ in plain]


@pytest.mark.parametrize(
    ("weights", "message"),
    [
        ({"efort": 0.1}, "unknown reward term 'efort'; this task's terms are ('hold', 'effort', 'drop', 'crush')"),
        ({"effort": float("nan")}, "reward_weights['effort'] must be a finite number, got nan"),
        ({"effort": True}, "must be a finite number, got True"),
        ({"effort": "0.1"}, "must be a finite number, got '0.1'"),
        ({}, "non-empty mapping"),
        ([("effort", 0.1)], "non-empty mapping"),
    ],
)
def test_bad_weights_are_clear_errors(weights, message):
    with pytest.raises(ValueError) as error:
        RewardWeights(gym.make(ENV_ID), weights)
    assert message in str(error.value)


def _hp(tmp_path, text: str):
    pytest.importorskip("stable_baselines3")
    from softgrasp_gym.agents.hyperparams import load_hyperparams

    path = tmp_path / "hp.yml"
    path.write_text(f"{ENV_ID}: {text}")
    return load_hyperparams("ppo", ENV_ID, path)


def test_hyperparams_carry_reward_weights_and_gsde(tmp_path):
    hp = _hp(tmp_path, "{reward_weights: {effort: 0}, use_sde: true, sde_sample_freq: 70}")
    assert hp.reward_weights == {"effort": 0.0} and hp.use_sde is True
    kwargs = hp.algorithm_kwargs()
    assert "reward_weights" not in kwargs and kwargs["use_sde"] is True and kwargs["sde_sample_freq"] == 70
    default = _hp(tmp_path, "{n_envs: 1}")
    assert default.reward_weights is None and default.algorithm_kwargs()["use_sde"] is False


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("{reward_weights: {effort: .nan}}", "reward_weights['effort'] must be a finite number"),
        ("{reward_weights: 0.1}", "reward_weights: 0.1 is not a"),
        ("{use_sde: 1}", "use_sde: 1 is not a bool"),
        ("{sde_sample_freq: 0}", "sde_sample_freq must be -1 or >= 1, got 0"),
    ],
)
def test_bad_training_reward_or_exploration_is_a_clear_error(tmp_path, text, message):
    with pytest.raises(ValueError) as error:
        _hp(tmp_path, text)
    assert message in str(error.value)


def test_a_run_trains_on_the_weighted_reward_with_gsde_and_exports(tmp_path):
    pytest.importorskip("stable_baselines3")
    from softgrasp_gym.agents import safe_policy
    from softgrasp_gym.agents.evaluation import evaluate
    from softgrasp_gym.agents.training import train

    hp = tmp_path / "hp.yml"
    hp.write_text(f"{ENV_ID}: {{n_envs: 1, n_steps: 64, batch_size: 64, n_epochs: 1, imu_window: 2, "
                  "net_arch: [8], reward_weights: {unknown_term: 1.0}}")
    with pytest.raises(ValueError, match="unknown reward term 'unknown_term'"):
        train("ppo", ENV_ID, 0, tmp_path / "bad", timesteps=64, hyperparams_path=hp, eval_episodes=1,
              progress_bar=False, log=lambda _: None)
    hp.write_text(f"{ENV_ID}: {{n_envs: 1, n_steps: 64, batch_size: 64, n_epochs: 1, imu_window: 2, "
                  "net_arch: [8], reward_weights: {effort: 0.0}, use_sde: true, log_std_init: -2.0}")
    model = train("ppo", ENV_ID, 0, tmp_path / "run", timesteps=64, hyperparams_path=hp, eval_episodes=1,
                  progress_bar=False, log=lambda _: None)
    run = json.loads((tmp_path / "run" / "run.json").read_text())
    assert run["hyperparams"]["reward_weights"] == {"effort": 0.0} and run["hyperparams"]["use_sde"] is True
    with pytest.warns(UserWarning, match="unpickles code"):
        safe = safe_policy.export_policy(model, tmp_path / "safe", trust_pickle=True)
    assert json.loads((safe / "policy.json").read_text())["policy_kwargs"]["use_sde"] is True
    with pytest.warns(UserWarning):
        from_zip = evaluate(str(model), ENV_ID, 1, seed=2, trust_pickle=True)
    assert evaluate(str(safe), ENV_ID, 1, seed=2)["records"] == from_zip["records"]


def test_the_training_reward_adds_primed_predictor_shaping_under_the_observation_window(slip_net):
    pytest.importorskip("stable_baselines3")
    from softgrasp_gym.agents.training import ObservationSetup, TrainingReward

    reward = TrainingReward({"effort": 0.5}, str(slip_net), predictor_weight=10.0)
    venv = ObservationSetup(imu_window=2).make_vec("softgrasp/SlipHold-v2", 1, 0, {}, reward)
    plain = ObservationSetup(imu_window=2).make_vec("softgrasp/SlipHold-v2", 1, 0, {})
    venv.reset(), plain.reset()
    action = np.zeros((1, 3), dtype=np.float32)
    for _ in range(5):
        _, shaped, _, infos = venv.step(action)
        _, task, _, plain_infos = plain.step(action)
    terms = infos[0]["reward_terms"]
    assert {k: v for k, v in terms.items() if k != "predictor"} == plain_infos[0]["reward_terms"]
    expected = task[0] - 0.5 * terms["effort"] + terms["predictor"]
    assert shaped[0] == pytest.approx(expected, rel=1e-6) and "predictor" not in plain_infos[0]["reward_terms"]
    venv.close(), plain.close()


def test_predictor_reward_arguments_are_checked(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    from softgrasp_gym import cli

    code = cli.main(["train", "--algo", "ppo", "--env", ENV_ID, "--out", str(tmp_path / "run"), "--predictor-reward-weight", "3"])
    assert code == 2 and "give --predictor-reward" in capsys.readouterr().err and not (tmp_path / "run").exists()
    with pytest.raises(SystemExit):
        cli.main(["train", "--algo", "ppo", "--env", ENV_ID, "--out", str(tmp_path / "run"),
                  "--predictor-reward", "--predictor-reward-weight", "nan"])
