"""Safe policies: exported from an SB3 zip, loaded without unpickling, acting as the zip did;
a zip carrying a pickle payload is refused unless --trust-pickle, and then nothing runs."""

from __future__ import annotations

import base64
import contextlib
import json
import pickle
import shutil
import zipfile

import gymnasium as gym
import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")

from safetensors.torch import load_file, save_file  # noqa: E402
from stable_baselines3 import PPO  # noqa: E402

import softgrasp_gym  # noqa: E402, F401
from softgrasp_gym import cli  # noqa: E402
from softgrasp_gym.agents import safe_policy  # noqa: E402
from softgrasp_gym.agents.evaluation import evaluate, load_policy, run_episodes  # noqa: E402
from softgrasp_gym.agents.training import ObservationSetup  # noqa: E402

ENV_ID = "softgrasp/SlipHold-v0"
REPO = __import__("pathlib").Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """An untrained PPO run directory as ``softgrasp train`` writes it, weights randomised so
    that actions differ from observation to observation."""
    directory = tmp_path_factory.mktemp("runs") / "ppo-tiny"
    directory.mkdir()
    setup = ObservationSetup(imu_window=3)
    venv = setup.make_vec(ENV_ID, 1, 0, {})
    model = PPO("MultiInputPolicy", venv, seed=0, device="cpu", n_steps=64, batch_size=64,
                policy_kwargs={"net_arch": [16], "activation_fn": torch.nn.Tanh})
    with torch.no_grad():
        for parameter in model.policy.parameters():
            parameter.normal_(0.0, 0.3, generator=torch.Generator().manual_seed(parameter.numel()))
    model.save(directory / "model.zip")
    venv.close()
    record = {"algo": "ppo", "env_id": ENV_ID, "env_options": {}, "seed": 0, "observation": {"imu_window": 3, "predictor": None}}
    (directory / "run.json").write_text(json.dumps(record))
    return directory


@pytest.fixture(scope="module")
def exported(run, tmp_path_factory):
    out = tmp_path_factory.mktemp("safe") / "ppo-tiny"
    with pytest.warns(UserWarning, match="unpickles code"):
        safe_policy.export_policy(run / "model.zip", out, trust_pickle=True)
    return out


def test_export_writes_two_plain_files(exported, run):
    assert sorted(p.name for p in exported.iterdir()) == ["policy.json", "policy.safetensors"]
    config = json.loads((exported / "policy.json").read_text())
    assert config["algorithm"] == "ppo" and config["policy_class"] == "MultiInputPolicy"
    assert config["policy_kwargs"]["activation_fn"] == "torch.nn.Tanh" and config["policy_kwargs"]["net_arch"] == [16]
    assert config["observation"] == {"imu_window": 3, "predictor": None} and config["name"] == "ppo-tiny"
    assert config["observation_space"]["spaces"][4][1] == {"type": "Box", "shape": [3, 17, 6], "dtype": "float32",
                                                          "low": "-inf", "high": "inf"}
    assert config["source"]["sha256"] == safe_policy._sha256((run / "model.zip").read_bytes())


def test_the_exported_policy_acts_as_the_zip(exported, run):
    with pytest.warns(UserWarning):
        zipped = load_policy(str(run / "model.zip"), ENV_ID, {}, trust_pickle=True)
    safe = load_policy(str(exported), ENV_ID, {})
    assert safe.name == zipped.name == "ppo-tiny" and safe.setup == zipped.setup
    space = zipped.policy.observation_space
    space.seed(0)
    batch = {key: np.stack([space[key].sample() for _ in range(64)]) for key in space.spaces}
    for deterministic in (True, False):
        torch.manual_seed(1)
        a, _ = zipped.policy.predict(batch, deterministic=deterministic)
        torch.manual_seed(1)
        b, _ = safe.policy.predict(batch, deterministic=deterministic)
        np.testing.assert_array_equal(a, b)
    assert len({tuple(row) for row in a}) > 1  # the check is not between constant policies
    with pytest.warns(UserWarning):
        from_zip = evaluate(str(run / "model.zip"), ENV_ID, 1, seed=3, trust_pickle=True)
    assert evaluate(str(exported), ENV_ID, 1, seed=3)["records"] == from_zip["records"]
    assert from_zip["records"][0]["seconds"] == pytest.approx(from_zip["records"][0]["length"] / 70.0)


def _payload_zip(run, tmp_path):
    """A copy of the run whose zip unpickles ``exec`` of a marker-file write."""
    marker = tmp_path / "pwned"

    class Payload:
        def __reduce__(self):
            return exec, (f"open({str(marker)!r}, 'w').write('ran')",)

    evil = tmp_path / "evil"
    shutil.copytree(run, evil)
    with zipfile.ZipFile(run / "model.zip") as source, zipfile.ZipFile(evil / "model.zip", "w") as target:
        for item in source.infolist():
            data = source.read(item)
            if item.filename == "data":
                doc = json.loads(data)
                doc["observation_space"][":serialized:"] = base64.b64encode(pickle.dumps(Payload())).decode()
                data = json.dumps(doc).encode()
            target.writestr(item, data)
    return evil / "model.zip", marker


def test_a_pickle_payload_is_refused_without_the_flag_and_nothing_runs(run, tmp_path, capsys):
    model, marker = _payload_zip(run, tmp_path)
    with pytest.raises(ValueError, match="refusing to load .* --trust-pickle"):
        load_policy(str(model), ENV_ID, {})
    assert cli.main(["evaluate", "--policy", str(model), "--env", ENV_ID, "--episodes", "1"]) == 2
    assert "refusing to load" in capsys.readouterr().err
    root = tmp_path / "boards"
    shutil.copytree(REPO / "leaderboards" / "specs", root / "specs")
    assert cli.main(["leaderboard", "run", "--task", "SlipHold-v0", "--entry", "evil", "--policy", str(model),
                     "--root", str(root), "--episodes", "1"]) == 2
    assert cli.main(["export-policy", "--model", str(model), "--out", str(tmp_path / "out")]) == 2
    assert "--trust-pickle" in capsys.readouterr().err
    video = tmp_path / "episode.gif"
    with pytest.raises(SystemExit) as exit_code:  # the render command's parser reports it
        cli.main(["render", "--video", str(video), "--policy", str(model), "--env", ENV_ID, "--steps", "2"])
    assert exit_code.value.code == 2 and "--trust-pickle" in capsys.readouterr().err
    assert not marker.exists() and not (root / "results").exists() and not (tmp_path / "out").exists()
    assert not video.exists()
    # the payload is live: trusting the file runs it (then SB3 fails on the garbage space)
    with pytest.warns(UserWarning, match="unpickles code"), contextlib.suppress(Exception):
        load_policy(str(model), ENV_ID, {}, trust_pickle=True)
    assert marker.read_text() == "ran"


def _tamper(exported, tmp_path, edit_config=None, edit_tensors=None):
    copy = tmp_path / "tampered"
    shutil.copytree(exported, copy)
    config = json.loads((copy / "policy.json").read_text())
    if edit_tensors is not None:
        tensors = load_file(copy / "policy.safetensors")
        edit_tensors(tensors)
        save_file(tensors, copy / "policy.safetensors")
        config["weights_sha256"] = safe_policy._sha256((copy / "policy.safetensors").read_bytes())
    if edit_config is not None:
        edit_config(config)
    (copy / "policy.json").write_text(json.dumps(config))
    return copy


def _nan(tensors):
    tensors["action_net.weight"][0, 0] = float("nan")


def _extra(tensors):
    tensors["extra"] = torch.zeros(1)


@pytest.mark.parametrize(
    ("edit_config", "edit_tensors", "message"),
    [
        (lambda c: c.update(weights_sha256="0" * 64), None, "truncated or was modified"),
        (lambda c: c.update(policy_class="CnnPolicy"), None, "policy_class 'CnnPolicy' is not one of"),
        (lambda c: c.update(algorithm="dqn"), None, "unknown algorithm 'dqn'"),
        (lambda c: c["policy_kwargs"].update(activation_fn="os.system"), None, "'os.system' is not one of"),
        (lambda c: c.update(format_version=2), None, "is not 'softgrasp-policy' v1"),
        (lambda c: c["observation"].update(imu_window=5), None, "observes"),
        (lambda c: c.update(env_id="softgrasp/GraspLift-v0"), None, "was trained on 'softgrasp/GraspLift-v0'"),
        (None, _nan, r"non-finite \(NaN or infinite\) values in \['action_net.weight'\]"),
        (None, _extra, r"unexpected \['extra'\]"),
    ],
)
def test_a_tampered_safe_policy_is_refused(exported, tmp_path, edit_config, edit_tensors, message):
    copy = _tamper(exported, tmp_path, edit_config, edit_tensors)
    with pytest.raises(ValueError, match=message):
        load_policy(str(copy), ENV_ID, {})


def test_spaces_round_trip_through_json():
    spaces = gym.spaces
    space = spaces.Dict([("b", spaces.Box(np.array([0.0, -np.inf]), np.array([1.0, 2.0]), dtype=np.float64)),
                         ("a", spaces.Discrete(4, start=1)), ("c", spaces.MultiDiscrete([2, 3])),
                         ("d", spaces.MultiBinary(5))])
    data = json.loads(json.dumps(safe_policy.space_to_json(space)))
    rebuilt = safe_policy.space_from_json(data)
    assert rebuilt == space and list(rebuilt.spaces) == ["b", "a", "c", "d"]  # order kept: it orders the features
    with pytest.raises(ValueError, match="a Box bound must be a number"):
        safe_policy.space_from_json({"type": "Box", "shape": [1], "dtype": "float32", "low": "nan?", "high": 1})
    with pytest.raises(ValueError, match="cannot export a Text space"):
        safe_policy.space_to_json(spaces.Text(5))


def test_export_refuses_without_trust_and_into_a_non_empty_folder(run, tmp_path):
    with pytest.raises(ValueError, match="pass --trust-pickle"):
        safe_policy.export_policy(run / "model.zip", tmp_path / "out")
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "keep.txt").write_text("mine")
    with pytest.raises(ValueError, match="not empty"):
        safe_policy.export_policy(run / "model.zip", tmp_path / "full", trust_pickle=True)
    assert sorted(p.name for p in (tmp_path / "full").iterdir()) == ["keep.txt"]
    assert not (tmp_path / "out").exists()


def test_a_sac_policy_round_trips(tmp_path):
    from stable_baselines3 import SAC

    run = tmp_path / "sac-tiny"
    run.mkdir()
    venv = ObservationSetup().make_vec(ENV_ID, 1, 0, {})
    model = SAC("MultiInputPolicy", venv, seed=0, device="cpu", buffer_size=10, policy_kwargs={"net_arch": [8]})
    model.save(run / "model.zip")
    venv.close()
    (run / "run.json").write_text(json.dumps({"algo": "sac", "env_id": ENV_ID, "observation": {"imu_window": None, "predictor": None}}))
    with pytest.warns(UserWarning):
        safe_policy.export_policy(run / "model.zip", tmp_path / "safe", trust_pickle=True)
    policy, config = safe_policy.load_safe_policy(tmp_path / "safe")
    assert config["algorithm"] == "sac" and config["policy_kwargs"]["activation_fn"] == "torch.nn.ReLU"
    space = policy.observation_space
    space.seed(1)
    batch = {key: np.stack([space[key].sample() for _ in range(16)]) for key in space.spaces}
    np.testing.assert_array_equal(policy.predict(batch, deterministic=True)[0], model.predict(batch, deterministic=True)[0])


# -- recurrent policies (sb3-contrib RecurrentPPO) ------------------------------------------
@pytest.fixture(scope="module")
def recurrent_run(tmp_path_factory):
    """An untrained RecurrentPPO run, LSTM and heads randomised so that the state matters."""
    from sb3_contrib import RecurrentPPO

    directory = tmp_path_factory.mktemp("runs") / "lstm-tiny"
    directory.mkdir()
    setup = ObservationSetup(imu_window=1)
    venv = setup.make_vec(ENV_ID, 1, 0, {})
    model = RecurrentPPO("MultiInputLstmPolicy", venv, seed=0, device="cpu", n_steps=64, batch_size=64,
                         policy_kwargs={"net_arch": [16], "lstm_hidden_size": 12, "n_lstm_layers": 2,
                                        "enable_critic_lstm": False})
    with torch.no_grad():
        for parameter in model.policy.parameters():
            parameter.normal_(0.0, 0.2, generator=torch.Generator().manual_seed(parameter.numel()))
    model.save(directory / "model.zip")
    venv.close()
    record = {"algo": "recurrent_ppo", "env_id": ENV_ID, "env_options": {}, "seed": 0,
              "observation": {"imu_window": 1, "predictor": None}}
    (directory / "run.json").write_text(json.dumps(record))
    return directory


def _rollout(policy, seed, carry_state):
    """One SlipHold-v0 episode's return, the LSTM state carried between steps or reset each step."""
    env = ObservationSetup(imu_window=1).wrap(gym.make(ENV_ID))
    obs, _ = env.reset(seed=seed)
    state, start, total, done = None, True, 0.0, False
    while not done:
        action, state = policy.predict({k: v[None] for k, v in obs.items()}, state, np.array([start]), deterministic=True)
        obs, reward, terminated, truncated, _ = env.step(action[0])
        total, done, start = total + float(reward), terminated or truncated, not carry_state
    env.close()
    return total


def test_a_recurrent_policy_exports_with_its_lstm_and_is_evaluated_with_its_state_carried(recurrent_run, tmp_path):
    out = tmp_path / "lstm-tiny"
    with pytest.warns(UserWarning, match="unpickles code"):
        safe_policy.export_policy(recurrent_run / "model.zip", out, trust_pickle=True)
    config = json.loads((out / "policy.json").read_text())
    assert config["algorithm"] == "recurrent_ppo" and config["policy_class"] == "MultiInputLstmPolicy"
    assert {k: config["policy_kwargs"][k] for k in ("lstm_hidden_size", "n_lstm_layers", "shared_lstm",
                                                    "enable_critic_lstm")} == {
        "lstm_hidden_size": 12, "n_lstm_layers": 2, "shared_lstm": False, "enable_critic_lstm": False}
    with pytest.warns(UserWarning):
        zipped = load_policy(str(recurrent_run / "model.zip"), ENV_ID, {}, trust_pickle=True)
    safe = load_policy(str(out), ENV_ID, {})
    # the same actions over a sequence, the state carried
    space = zipped.policy.observation_space
    space.seed(0)
    states = [None, None]
    for step in range(5):
        batch = {key: np.stack([space[key].sample() for _ in range(3)]) for key in space.spaces}
        starts = np.array([step == 0] * 3)
        (a, states[0]), (b, states[1]) = (p.policy.predict(batch, s, starts, deterministic=True)
                                          for p, s in zip((zipped, safe), states))
        np.testing.assert_array_equal(a, b)
    # evaluation carries the state within an episode: its return is the carried rollout's, not the reset one's
    seed = 3  # a sturdy object, held without a scenario: the whole hold is played
    carried, reset = _rollout(safe.policy, seed, True), _rollout(safe.policy, seed, False)
    assert carried != reset  # the state changes what the policy does
    record = run_episodes(safe, ENV_ID, {}, [seed])[0]
    assert record["length"] > 100 and record["return"] == carried
    assert run_episodes(zipped, ENV_ID, {}, [seed])[0]["return"] == carried
