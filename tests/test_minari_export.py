"""``softgrasp dataset export --format minari``: the file as a Minari dataset, loadable with
``minari.load_dataset``, the same numbers, the controller's commands replayed exactly."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

minari = pytest.importorskip("minari")

from softgrasp_gym.cli import main  # noqa: E402
from softgrasp_gym.datasets import trial as trial_module  # noqa: E402
from softgrasp_gym.datasets.generate import generate  # noqa: E402
from softgrasp_gym.datasets.storage import load_dataset  # noqa: E402

SAMPLE = pathlib.Path(__file__).parent / "data" / "sample_arapi2020.h5"


@pytest.fixture
def root(tmp_path, monkeypatch):
    folder = tmp_path / "minari"
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(folder))
    return folder


def test_export_loads_with_minari_and_keeps_every_number(root, capsys):
    assert main(["dataset", "export", "--data", str(SAMPLE), "--format", "minari", "--out", "softgrasp/arapi-v0"]) == 0
    assert "wrote Minari dataset softgrasp/arapi-v0" in capsys.readouterr().out
    assert list(minari.list_local_datasets()) == ["softgrasp/arapi-v0"]
    exported = minari.load_dataset("softgrasp/arapi-v0")
    source = load_dataset(SAMPLE)
    assert exported.total_episodes == len(source)
    assert exported.total_steps == sum(len(t.time) - 1 for t in source)
    metadata = list(exported.storage.get_episode_metadata(range(len(source))))
    for episode, trial, meta in zip(exported.iterate_episodes(), source, metadata):
        n = len(trial.time)
        obs = episode.observations
        np.testing.assert_array_equal(obs["imu"][:, 0], trial.imu)
        np.testing.assert_array_equal(obs["closure"][:, 0], trial.closure)
        np.testing.assert_array_equal(obs["wrist_quat"], trial.wrist_pose[:, 3:])
        assert exported.observation_space.contains({k: v[0] for k, v in obs.items()})
        assert episode.actions.shape == (n - 1, 7) and exported.action_space.contains(episode.actions[0])
        assert not episode.rewards.any() and not episode.terminations.any()
        assert episode.truncations.tolist() == [False] * (n - 2) + [True]
        for key in ("time", "y", "phase", "object_pose"):
            np.testing.assert_array_equal(episode.infos[key], getattr(trial, key))
        assert (meta["index"], meta["object"], meta["class2"], meta["seed"]) == (
            trial.index, trial.meta["object"], trial.class2, trial.meta["env_seed"])
        assert meta["class3"] == (trial.class3 or "")
    assert exported.storage.metadata["softgrasp"]["protocol"] == "arapi2020"
    env = exported.recover_environment()
    assert set(exported.observation_space.spaces) <= set(env.observation_space.spaces)
    assert env.spec.id == "softgrasp/GraspLift-v1"  # the env the sample's trials ran on (physics v1)
    env.close()


def test_actions_are_the_commands_the_trials_ran(tmp_path, root, monkeypatch):
    sent: dict[int, list[np.ndarray]] = {}
    make = trial_module.make_trial_env

    def spying_env(spec, physics):
        env = make(spec, physics)
        before_step, actions = env.task.before_step, sent.setdefault(spec.env_seed, [])
        env.task.before_step = lambda action: (actions.append(np.array(action)), before_step(action))[1]
        return env

    monkeypatch.setattr(trial_module, "make_trial_env", spying_env)
    data = tmp_path / "d.h5"
    generate("arapi2020", 2, 3, "softhand", data, progress=False, duration=2.5)
    main(["dataset", "export", "--data", str(data), "--out", "short-v1"])
    exported = minari.load_dataset("short-v1")
    for episode, trial in zip(exported.iterate_episodes(), load_dataset(data)):
        commands = np.stack(sent[trial.meta["env_seed"]])
        assert commands.shape == (len(trial.time), 7)
        np.testing.assert_array_equal(episode.actions, commands[1:])
        assert np.abs(commands[:, :3]).max() > 0 and commands[-1, 6] == 1.0  # moved, then closed


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--out", "averta2021"], "'averta2021' is not a Minari dataset id; expected [namespace/]name-vN"),
        (["--out", "a b-v0"], "is not a Minari dataset id"),
        (["--out", "x-v0", "--format", "d4rl"], "invalid choice: 'd4rl'"),
        (["--out", "x-v0", "--data", "missing.h5"], "no such dataset file"),
    ],
)
def test_bad_exports_are_errors_that_write_nothing(root, capsys, argv, message):
    argv = ["--data", str(SAMPLE), *argv] if "--data" not in argv else argv
    with pytest.raises(SystemExit) as exit_info:
        main(["dataset", "export", *argv])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not root.exists() or not any(root.rglob("*"))


def test_an_existing_dataset_is_left_alone(root, capsys):
    main(["dataset", "export", "--data", str(SAMPLE), "--out", "x-v0", "--root", str(root)])
    before = sorted(p.relative_to(root) for p in root.rglob("*"))
    with pytest.raises(SystemExit):
        main(["dataset", "export", "--data", str(SAMPLE), "--out", "x-v0"])
    assert "Minari dataset 'x-v0' already exists" in capsys.readouterr().err
    assert sorted(p.relative_to(root) for p in root.rglob("*")) == before
