"""Agents: baselines, typed hyper-parameters, evaluation, and the end-to-end training smoke test."""

from __future__ import annotations

import json
import shutil

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")


import softgrasp_gym  # noqa: E402, F401
from softgrasp_gym import cli, leaderboard  # noqa: E402
from softgrasp_gym.agents import MaxGrip, NoReaction, PredictorTrigger, RandomPolicy  # noqa: E402
from softgrasp_gym.agents.evaluation import episode_seeds, evaluate, load_policy  # noqa: E402
from softgrasp_gym.agents.hyperparams import (  # noqa: E402
    HYPERPARAMS_DIR,
    PPOHyperparams,
    RecurrentPPOHyperparams,
    SACHyperparams,
    load_hyperparams,
    parse,
)
from softgrasp_gym.wrappers import FailurePredictorObservation  # noqa: E402

ENV_ID = "softgrasp/SlipHold-v0"
REPO = __import__("pathlib").Path(__file__).resolve().parents[1]


def batch(obs):
    return {k: v[None] for k, v in obs.items()}


# -- baselines ----------------------------------------------------------------------------
def test_constant_baselines_act_on_the_grip_only():
    space = gym.make(ENV_ID).action_space
    obs = {"imu": np.zeros((3, 35, 17, 6), dtype=np.float32)}
    actions, _ = NoReaction(space).predict(obs)
    np.testing.assert_array_equal(actions, np.zeros((3, 3)))
    actions, _ = MaxGrip(space).predict(obs)
    np.testing.assert_array_equal(actions, [[1.0, 0.0, 0.0]] * 3)
    a, _ = RandomPolicy(space, seed=3).predict(obs)
    b, _ = RandomPolicy(space, seed=3).predict(obs)
    assert a.shape == (3, 3) and np.array_equal(a, b) and space.contains(a[0])


def test_a_policy_for_another_action_space_is_refused():
    grasp_lift = gym.make("softgrasp/GraspLift-v0").action_space
    for cls in (NoReaction, MaxGrip):
        with pytest.raises(ValueError, match=r"Box\(-1, 1, \(3,\)\).*\(7,\)"):
            cls(grasp_lift)


def test_predictor_trigger_squeezes_when_the_wrapper_triggers(slip_net):
    env = FailurePredictorObservation(gym.make(ENV_ID, scenario="none"), slip_net)
    policy = PredictorTrigger(env.action_space, 1, slip_net)
    obs, _ = env.reset(seed=0)
    start = True
    for step in range(80):
        action, _ = policy.predict(batch(obs), None, np.array([start]))
        assert action[0, 0] == (1.0 if obs["failure_trigger"][0] else 0.0), step
        obs, *_ = env.step(action[0])
        start = False
    assert obs["failure_trigger"][0] == 1.0  # fired at the 70th sample: the squeeze was checked
    with pytest.raises(ValueError, match="episode_start"):
        policy.predict(batch(obs))


def test_a_confident_predictor_trigger_is_named_by_its_threshold(slip_net):
    plain = load_policy("predictor_trigger", ENV_ID, {}, predictor=str(slip_net))
    confident = load_policy("predictor_trigger:0.62", ENV_ID, {}, predictor=str(slip_net))
    assert plain.policy.features.online.confidence == 0.0
    assert confident.policy.features.online.confidence == 0.62
    assert confident.name == f"predictor_trigger:0.62 ({slip_net})"
    wrapped = FailurePredictorObservation(gym.make(ENV_ID), slip_net, confidence=0.62)
    assert wrapped.predictor.online.confidence == 0.62 == wrapped._saved_kwargs["confidence"]
    for spec in ("predictor_trigger:1", "predictor_trigger:", "predictor_trigger:-0.1", "predictor_trigger:high"):
        with pytest.raises(ValueError, match=r"the trigger's confidence threshold must be a number in \[0, 1\)"):
            load_policy(spec, ENV_ID, {}, predictor=str(slip_net))


# -- hyper-parameters ---------------------------------------------------------------------
def test_shipped_hyperparams_parse_into_typed_objects():
    ppo = load_hyperparams("ppo", ENV_ID)
    assert isinstance(ppo, PPOHyperparams) and ppo.net_arch == (64, 64) and isinstance(ppo.learning_rate, float)
    kwargs = ppo.algorithm_kwargs()
    assert "imu_window" not in kwargs and kwargs["policy_kwargs"]["net_arch"] == [64, 64]
    assert isinstance(load_hyperparams("sac", ENV_ID), SACHyperparams)


SHIPPED_HYPERPARAMS = [("ppo", "ppo.yml"), ("recurrent_ppo", "recurrent_ppo.yml"), ("sac", "sac.yml")] + [
    ("ppo", f"sweeps/{path.name}") for path in sorted((HYPERPARAMS_DIR / "sweeps").glob("*.yml"))
]


@pytest.mark.parametrize(("algo", "name"), SHIPPED_HYPERPARAMS)
def test_every_shipped_config_parses_for_each_env_it_names(algo, name):
    import yaml

    path = HYPERPARAMS_DIR / name
    env_ids = list(yaml.safe_load(path.read_text()))
    assert env_ids
    for env_id in env_ids:
        hp = load_hyperparams(algo, env_id, path)
        assert hp.n_timesteps >= 1 and hp.algorithm_kwargs()["policy_kwargs"]["net_arch"] == list(hp.net_arch)


def test_the_sac_config_of_sliphold_v2_trains_on_the_tuned_reward():
    sac = load_hyperparams("sac", "softgrasp/SlipHold-v2")
    tuned = load_hyperparams("ppo", "softgrasp/SlipHold-v2", HYPERPARAMS_DIR / "sweeps/sliphold_v2_effort0-gsde.yml")
    assert sac.reward_weights == tuned.reward_weights == {"effort": 0.0}
    assert sac.imu_window == tuned.imu_window and sac.n_timesteps == 100_000


def test_the_recurrent_config_of_sliphold_v2_is_the_tuned_ppo_with_an_lstm_for_memory():
    recurrent = load_hyperparams("recurrent_ppo", "softgrasp/SlipHold-v2")
    tuned = load_hyperparams("ppo", "softgrasp/SlipHold-v2", HYPERPARAMS_DIR / "sweeps/sliphold_v2_effort0-gsde.yml")
    assert isinstance(recurrent, RecurrentPPOHyperparams) and recurrent.policy == "MultiInputLstmPolicy"
    assert recurrent.imu_window == 1 and tuned.imu_window == 5  # the LSTM instead of the frame stack
    shared = ("reward_weights", "use_sde", "log_std_init", "n_envs", "n_steps", "batch_size", "n_epochs", "learning_rate",
              "net_arch")
    assert {k: getattr(recurrent, k) for k in shared} == {k: getattr(tuned, k) for k in shared}
    policy_kwargs = recurrent.algorithm_kwargs()["policy_kwargs"]
    assert policy_kwargs["lstm_hidden_size"] == 64 and policy_kwargs["enable_critic_lstm"] is True
    assert "lstm_hidden_size" not in recurrent.algorithm_kwargs()


@pytest.mark.parametrize(
    ("entries", "message"),
    [
        ({"shared_lstm": True}, "shared_lstm and enable_critic_lstm are both true"),
        ({"lstm_hidden_size": 0}, "lstm_hidden_size must be >= 1, got 0"),
        ({"n_lstm_layers": 0}, "n_lstm_layers must be >= 1, got 0"),
        ({"lstm_hidden_size": 8.5}, "lstm_hidden_size: 8.5 is not a int"),
    ],
)
def test_bad_recurrent_hyperparams_are_clear_errors(entries, message):
    with pytest.raises(ValueError, match=message):
        parse("recurrent_ppo", entries)


def test_recurrent_ppo_trains_and_records_its_lstm(tmp_path, monkeypatch):
    import tempfile

    from sb3_contrib import RecurrentPPO

    from softgrasp_gym.agents.training import train

    scratch = tmp_path / "tmp"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))  # where SB3's default logger makes its folder
    hp = tmp_path / "hp.yml"
    hp.write_text(f"{ENV_ID}: {{n_envs: 2, imu_window: 1, n_steps: 32, batch_size: 32, n_epochs: 1, lstm_hidden_size: 8}}\n")
    model = train("recurrent_ppo", ENV_ID, 0, tmp_path / "run", timesteps=64, hyperparams_path=hp, eval_episodes=1,
                  progress_bar=False, log=lambda _: None)
    record = json.loads((tmp_path / "run" / "run.json").read_text())
    assert record["algo"] == "recurrent_ppo" and record["status"] == "done"
    assert record["hyperparams"]["policy"] == "MultiInputLstmPolicy"
    assert RecurrentPPO.load(model, device="cpu").policy.lstm_actor.hidden_size == 8
    assert list(scratch.glob("SB3-*")) == []  # no empty SB3-<date> log folder left behind


def test_subprocess_training_envs_step_as_the_in_process_ones(slip_net):
    from softgrasp_gym.agents.training import ObservationSetup, TrainingReward

    setup, reward = ObservationSetup(imu_window=2, predictor=str(slip_net)), TrainingReward({"effort": 0.5})
    venvs = [setup.make_vec(ENV_ID, 2, 7, {}, reward, vec_env=kind) for kind in ("dummy", "subproc")]
    assert [type(v.venv).__name__ for v in venvs] == ["DummyVecEnv", "SubprocVecEnv"]  # the predictor batched over both
    try:
        first = [v.reset() for v in venvs]
        assert all(np.array_equal(first[0][k], first[1][k]) for k in first[0])
        actions = np.random.default_rng(0).uniform(-1, 1, (30, 2, 3)).astype(np.float32)
        for action in actions:
            (obs_a, rew_a, done_a, _), (obs_b, rew_b, done_b, _) = (v.step(action) for v in venvs)
            assert all(np.array_equal(obs_a[k], obs_b[k]) for k in obs_a)
            assert np.array_equal(rew_a, rew_b) and np.array_equal(done_a, done_b)
    finally:
        for v in venvs:
            v.close()
    with pytest.raises(ValueError, match="vec_env must be one of"):
        setup.make_vec(ENV_ID, 1, 0, {}, vec_env="ray")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("softgrasp/SlipHold-v0: {vec_env: threads}", "vec_env must be one of ('dummy', 'subproc')"),
        ("softgrasp/SlipHold-v0: {n_stepz: 5}", "unknown hyper-parameter(s) ['n_stepz']"),
        ("softgrasp/SlipHold-v0: {learning_rate: \"__import__('os').getcwd()\"}", "learning_rate"),
        ("softgrasp/SlipHold-v0: {n_envs: 2.5}", "n_envs"),
        ("softgrasp/SlipHold-v0: {activation: gelu}", "'gelu'"),
        ("softgrasp/GraspLift-v0: {n_envs: 2}", "no hyper-parameters for env id 'softgrasp/SlipHold-v0'"),
    ],
)
def test_bad_hyperparams_are_clear_errors(tmp_path, text, message):
    path = tmp_path / "hp.yml"
    path.write_text(text)
    with pytest.raises(ValueError) as error:
        load_hyperparams("ppo", ENV_ID, path)
    assert message in str(error.value)


def test_unknown_algorithm_and_env_are_clear_errors(tmp_path, capsys):
    with pytest.raises(ValueError, match="unknown algorithm 'dqn'"):
        load_hyperparams("dqn", ENV_ID)
    code = cli.main(["train", "--algo", "ppo", "--env", "softgrasp/Nope-v0", "--out", str(tmp_path / "run")])
    assert code == 2 and "unknown env id 'softgrasp/Nope-v0'" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()
    with pytest.raises(SystemExit):
        cli.main(["train", "--algo", "dqn", "--env", ENV_ID, "--out", str(tmp_path / "run")])


# -- evaluation ---------------------------------------------------------------------------
def test_evaluation_is_seeded_and_reports_the_metrics():
    a = evaluate("no_reaction", ENV_ID, 2, seed=4)
    b = evaluate("no_reaction", ENV_ID, 2, seed=4)
    assert a["records"] == b["records"]
    assert [r["seed"] for r in a["records"]] == episode_seeds(4, 2)
    assert set(a["metrics"]) == {"success_rate", "drop_rate", "crush_rate", "mean_effort", "mean_return", "mean_length",
                                 "mean_seconds"}
    dt = gym.make(ENV_ID).unwrapped.dt
    assert all(r["seconds"] == r["length"] * dt for r in a["records"]) and a["metrics"]["mean_seconds"] > 0
    assert a["episodes_per_second"] > 0


def test_unknown_policies_are_clear_errors(tmp_path):
    with pytest.raises(ValueError, match="unknown policy 'greedy'"):
        load_policy("greedy", ENV_ID, {})
    with pytest.raises(ValueError, match="does not exist"):
        load_policy(str(tmp_path / "model.zip"), ENV_ID, {})
    (tmp_path / "policy.json").write_text("{}")
    with pytest.raises(ValueError, match="missing policy.safetensors"):
        load_policy(str(tmp_path), ENV_ID, {})


def test_a_constant_grip_policy_holds_its_level_between_the_nominal_and_the_full_grip():
    records = {}
    grips = {"no_reaction": 0.0, "constant_grip:0.0": 0.0, "constant_grip:0.5": 0.5, "max_grip": 1.0, "constant_grip:1": 1.0}
    for spec, grip in grips.items():
        loaded = load_policy(spec, ENV_ID, {})
        obs, _ = (env := gym.make(ENV_ID)).reset(seed=3)
        action, _ = loaded.policy.predict(batch(obs))
        records[spec] = evaluate(spec, ENV_ID, 1, seed=5)["records"][0]
        assert loaded.name == spec and action[0, 0] == grip
        env.close()
    assert records["constant_grip:0.0"] == records["no_reaction"]
    assert records["constant_grip:1"] == records["max_grip"]
    assert records["no_reaction"]["mean_effort"] < records["constant_grip:0.5"]["mean_effort"] < records["max_grip"]["mean_effort"]


@pytest.mark.parametrize("spec", ["constant_grip:1.5", "constant_grip:", "constant_grip:nan", "constant_grip:half"])
def test_a_bad_constant_grip_is_a_clear_error(spec):
    with pytest.raises(ValueError, match=r"the constant grip must be a number in \[-1, 1\]"):
        load_policy(spec, ENV_ID, {})


# -- end to end (the CI training smoke test) ----------------------------------------------
def test_train_save_load_evaluate_and_leaderboard_end_to_end(tmp_path, slip_net, capsys):
    hp = tmp_path / "hp.yml"
    hp.write_text(f"{ENV_ID}: {{n_envs: 2, imu_window: 5, n_steps: 128, batch_size: 128, n_epochs: 2}}\n")
    run = tmp_path / "run"
    argv = ["train", "--algo", "ppo", "--env", ENV_ID, "--seed", "1", "--timesteps", "512", "--out", str(run),
            "--hyperparams", str(hp), "--predictor-observation", str(slip_net), "--eval-episodes", "1", "--no-progress"]
    assert cli.main(argv) == 0
    record = json.loads((run / "run.json").read_text())
    assert record["status"] == "done" and record["seed"] == 1 and record["timesteps"] == 512
    assert record["observation"] == {"imu_window": 5, "predictor": str(slip_net), "phase_gate": None}
    assert record["command"] and record["arguments"]["algo"] == "ppo"
    assert (run / "best" / "best_model.zip").is_file() and list((run / "checkpoints").glob("*.zip"))
    # the same run directory is refused, nothing overwritten
    assert cli.main(argv) == 2 and "already holds" in capsys.readouterr().err

    out = tmp_path / "eval.json"
    with pytest.warns(UserWarning, match="unpickles code"):
        assert cli.main(["evaluate", "--policy", str(run / "model.zip"), "--env", ENV_ID, "--episodes", "2",
                         "--out", str(out), "--trust-pickle"]) == 0
    result = json.loads(out.read_text())
    assert result["episodes"] == 2 and 0.0 <= result["metrics"]["success_rate"] <= 1.0

    # the safe export (with the predictor observation) gives the zip's results on the leaderboard
    safe = tmp_path / "safe" / "run"
    with pytest.warns(UserWarning):
        assert cli.main(["export-policy", "--model", str(run / "model.zip"), "--out", str(safe), "--trust-pickle"]) == 0
    root = tmp_path / "boards"
    shutil.copytree(REPO / "leaderboards" / "specs", root / "specs")
    with pytest.warns(UserWarning):
        assert cli.main(["leaderboard", "run", "--task", "SlipHold-v0", "--entry", "zip", "--policy",
                         str(run / "model.zip"), "--root", str(root), "--episodes", "2", "--trust-pickle"]) == 0
    assert cli.main(["leaderboard", "run", "--task", "SlipHold-v0", "--entry", "smoke", "--policy",
                     str(safe), "--root", str(root), "--episodes", "2"]) == 0
    doc = json.loads((root / "results" / "SlipHold-v0" / "smoke.json").read_text())
    leaderboard.validate_results(doc, leaderboard.load_spec("SlipHold-v0", root))
    assert doc["policy"] == f"run (+ predictor {slip_net})" and doc["episodes"] == 2
    assert doc["metrics"] == json.loads((root / "results" / "SlipHold-v0" / "zip.json").read_text())["metrics"]
    assert cli.main(["leaderboard", "render", "--root", str(root)]) == 0
    assert "| smoke |" in (root / "README.md").read_text()

    # a model trained with the predictor observation cannot act in the plain env
    other = tmp_path / "plain"
    (other).mkdir()
    shutil.copy(run / "model.zip", other / "model.zip")
    (other / "run.json").write_text(json.dumps({**record, "observation": {"imu_window": 5, "predictor": None}}))
    with pytest.warns(UserWarning), pytest.raises(ValueError, match="observes"):
        load_policy(str(other / "model.zip"), ENV_ID, {}, trust_pickle=True)
