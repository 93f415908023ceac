"""The local and Ray backends (softgrasp_gym.parallel): leaderboard runs and multi-seed training
give the same outputs on both, resume after a crash, and bad settings are clear errors.

Ray runs on a local instance of 2 CPUs (``ray.init(num_cpus=2)``), started once per module.
"""

from __future__ import annotations

import json
import pathlib
import shutil

import numpy as np
import pytest

from softgrasp_gym import cli, leaderboard, parallel
from softgrasp_gym.datasets.generate import attempt_seed

ray = pytest.importorskip("ray")

REPO = pathlib.Path(__file__).resolve().parents[1]
ENV_ID = "softgrasp/SlipHold-v0"
#: result fields that say when and how fast a run went, not what it measured
TIMING = ("created", "episodes_per_second")


@pytest.fixture(scope="module")
def ray_instance():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


@pytest.fixture
def board(tmp_path):
    root = tmp_path / "boards"
    shutil.copytree(REPO / "leaderboards" / "specs", root / "specs")
    return root


def _doc(root: pathlib.Path, entry: str) -> dict:
    doc = json.loads((root / "results" / "SlipHold-v0" / f"{entry}.json").read_text())
    return {k: v for k, v in doc.items() if k not in TIMING and k != "entry"}


def test_run_tasks_gives_every_result_on_every_backend(ray_instance):
    calls = [(7, attempt) for attempt in range(5)]
    expected = {i: attempt_seed(*args) for i, args in enumerate(calls)}
    for backend, workers in (("local", 1), ("local", 2), ("ray", 1)):
        got = dict(parallel.run_tasks(attempt_seed, calls, backend=backend, workers=workers, progress=False))
        assert got == expected, backend


@pytest.mark.parametrize("settings, message", [
    (("dask", 1, None), "unknown backend 'dask'"),
    (("local", 0, None), "workers must be a positive integer, got 0"),
    (("local", 1, "auto"), "address 'auto' is for backend 'ray'"),
    (("ray", 2, None), "workers=2 sizes the local process pool"),
])
def test_bad_backend_settings_are_clear_errors(settings, message):
    with pytest.raises(ValueError, match=message):
        parallel.check_backend(*settings)


def test_a_failing_task_raises_its_error_on_every_backend(ray_instance):
    calls = [(1, 0), ("not a seed", 1), (2, 0)]
    for backend in ("local", "ray"):
        with pytest.raises(ValueError, match="invalid literal for int.*'not a seed'"):  # Ray re-raises its type
            list(parallel.run_tasks(attempt_seed, calls, backend=backend, progress=False))


# -- dataset generation ------------------------------------------------------------------------
DATASET = ("arapi2020", 3, 11, "softhand")


def _same_dataset(a: pathlib.Path, b: pathlib.Path) -> None:
    from softgrasp_gym.datasets.storage import load_dataset

    da, db = load_dataset(a), load_dataset(b)
    assert da.indices.tolist() == db.indices.tolist() and da.skipped == db.skipped and len(da) == 3
    for ta, tb in zip(da, db):
        for name in ("imu", "y", "phase", "closure", "wrist_pose", "object_pose", "time"):
            assert getattr(ta, name).tobytes() == getattr(tb, name).tobytes(), (ta.index, name)
        assert ta.meta == tb.meta


def test_dataset_generate_on_ray_equals_local_and_resumes(ray_instance, tmp_path, capsys):
    from softgrasp_gym.datasets.generate import generate, parts_dir_for, run_index

    local, remote = tmp_path / "local.h5", tmp_path / "ray.h5"
    generate(*DATASET, local, progress=False, duration=0.5)
    args = ["dataset", "generate", "--protocol", "arapi2020", "--n", "3", "--seed", "11", "--duration", "0.5",
            "--no-progress", "--backend", "ray"]
    assert cli.main([*args, "--out", str(remote)]) == 0
    _same_dataset(local, remote)
    # a killed run: one part written; the Ray resume runs the other two
    cut = tmp_path / "cut.h5"
    parts_dir_for(cut).mkdir()
    run_index("arapi2020", 1, 11, "softhand", str(parts_dir_for(cut)), 0.5)
    capsys.readouterr()
    assert cli.main([*args, "--out", str(cut), "--resume"]) == 0
    assert "2 simulated (0 after a retry), 1 parts reused" in capsys.readouterr().out
    _same_dataset(local, cut)
    with pytest.raises(SystemExit, match="2"):  # an argparse error of the dataset command
        cli.main([*args, "--out", str(tmp_path / "x.h5"), "--workers", "2"])
    assert "workers=2 sizes the local process pool" in capsys.readouterr().err
    assert not (tmp_path / "x.h5").exists()


# -- leaderboard run ---------------------------------------------------------------------------
@pytest.mark.parametrize("policy", ["no_reaction", "random"])
def test_leaderboard_run_on_ray_equals_the_local_run(ray_instance, board, monkeypatch, policy):
    monkeypatch.setattr(leaderboard, "EPISODES_PER_TASK", 2)  # 3 episodes: chunks of 2 and 1
    local = leaderboard.run_entry("SlipHold-v0", "local", policy, root=board, episodes=3)
    remote = leaderboard.run_entry("SlipHold-v0", "ray", policy, root=board, episodes=3, backend="ray")
    assert local.is_file() and remote.is_file()
    assert _doc(board, "local") == _doc(board, "ray")
    assert not list(board.rglob("*.parts"))


def test_leaderboard_run_resumes_from_its_finished_chunks(board, monkeypatch):
    monkeypatch.setattr(leaderboard, "EPISODES_PER_TASK", 1)
    whole = leaderboard.run_entry("SlipHold-v0", "whole", "max_grip", root=board, episodes=3)
    real = leaderboard._run_chunk
    calls = []

    def crash_on_second(*args):
        calls.append(args[-1])
        if len(calls) == 2:
            raise KeyboardInterrupt  # the run is killed during its second chunk
        return real(*args)

    monkeypatch.setattr(leaderboard, "_run_chunk", crash_on_second)
    with pytest.raises(KeyboardInterrupt):
        leaderboard.run_entry("SlipHold-v0", "cut", "max_grip", root=board, episodes=3)
    parts = board / "results" / "SlipHold-v0" / ".cut.parts"
    assert [p.name for p in parts.iterdir()] == ["chunk-0000.json"]
    assert not (board / "results" / "SlipHold-v0" / "cut.json").exists()
    with pytest.raises(ValueError, match="pass --resume to continue it"):
        leaderboard.run_entry("SlipHold-v0", "cut", "max_grip", root=board, episodes=3)
    with pytest.raises(ValueError, match="belongs to another run"):  # another policy's chunks are not mixed in
        leaderboard.run_entry("SlipHold-v0", "cut", "no_reaction", root=board, episodes=3, resume=True)
    calls.clear()
    monkeypatch.setattr(leaderboard, "_run_chunk", lambda *args: calls.append(args[-1]) or real(*args))
    leaderboard.run_entry("SlipHold-v0", "cut", "max_grip", root=board, episodes=3, resume=True)
    assert len(calls) == 2  # only the unfinished chunks ran
    assert _doc(board, "cut") == _doc(board, "whole") and whole.is_file()
    assert not parts.exists()


def test_leaderboard_cli_takes_the_backend_and_refuses_bad_settings(board, capsys):
    base = ["leaderboard", "run", "--task", "SlipHold-v0", "--entry", "e", "--policy", "no_reaction",
            "--root", str(board), "--episodes", "1", "--no-progress"]
    assert cli.main([*base, "--backend", "ray", "--workers", "2"]) == 2
    assert "workers=2 sizes the local process pool" in capsys.readouterr().err
    assert cli.main([*base, "--address", "auto"]) == 2
    assert "address 'auto' is for backend 'ray'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main([*base, "--backend", "dask"])
    assert "invalid choice: 'dask'" in capsys.readouterr().err
    assert not (board / "results").exists()


# -- multi-seed training -----------------------------------------------------------------------
def _params(run: pathlib.Path) -> dict[str, np.ndarray]:
    import zipfile

    import torch

    with zipfile.ZipFile(run / "model.zip") as archive, archive.open("policy.pth") as f:
        state = torch.load(f, map_location="cpu", weights_only=True)
    return {key: value.numpy() for key, value in state.items()}


#: the cheapest resets (SlipHold-v0's scripted hand-over costs 0.35 s a reset), 16-step episodes
TRAIN_ENV = "softgrasp/GraspLift-v0"


def _train_argv(hp: pathlib.Path, out: pathlib.Path, *extra: str) -> list[str]:
    return ["train", "--algo", "ppo", "--env", TRAIN_ENV, "--timesteps", "64", "--hyperparams", str(hp),
            "--env-options", '{"max_episode_steps": 16}', "--eval-episodes", "1", "--no-progress",
            "--out", str(out), *extra]


@pytest.fixture
def tiny_hp(tmp_path):
    pytest.importorskip("stable_baselines3")
    hp = tmp_path / "hp.yml"
    hp.write_text(f"{TRAIN_ENV}: {{policy: MultiInputPolicy, n_envs: 1, imu_window: 2, n_steps: 32, "
                  "batch_size: 32, n_epochs: 1}\n")
    return hp


def test_multi_seed_train_on_ray_equals_local_and_resumes(ray_instance, tiny_hp, tmp_path, capsys):
    local, remote = tmp_path / "local", tmp_path / "ray"
    assert cli.main(_train_argv(tiny_hp, local, "--seeds", "3", "5")) == 0
    assert cli.main(_train_argv(tiny_hp, remote, "--seeds", "3", "5", "--backend", "ray")) == 0
    for seed in (3, 5):
        a, b = _params(local / f"seed-{seed}"), _params(remote / f"seed-{seed}")
        assert a.keys() == b.keys()
        for key in a:
            np.testing.assert_array_equal(a[key], b[key], err_msg=f"seed {seed} {key}")
        record = json.loads((remote / f"seed-{seed}" / "run.json").read_text())
        assert record["status"] == "done" and record["seed"] == seed
        assert record["command"] == json.loads((local / f"seed-{seed}" / "run.json").read_text())["command"]
    one, three = _params(local / "seed-3"), _params(local / "seed-5")
    assert any(not np.array_equal(one[k], three[k]) for k in one)  # the seeds differ

    # a killed run: seed 5 never finished; its directory is restarted, seed 3 kept
    (remote / "seed-5" / "model.zip").unlink()
    record = json.loads((remote / "seed-5" / "run.json").read_text())
    (remote / "seed-5" / "run.json").write_text(json.dumps({**record, "status": "training"}))
    kept = (remote / "seed-3" / "model.zip").stat().st_mtime_ns
    assert cli.main(_train_argv(tiny_hp, remote, "--seeds", "3", "5", "--backend", "ray")) == 2
    assert "pass --resume" in capsys.readouterr().err
    assert cli.main(_train_argv(tiny_hp, remote, "--seeds", "3", "5", "--backend", "ray", "--resume")) == 0
    assert "1 of 2 seeds already trained" in capsys.readouterr().out
    assert (remote / "seed-3" / "model.zip").stat().st_mtime_ns == kept
    redone = _params(remote / "seed-5")
    for key, value in _params(local / "seed-5").items():
        np.testing.assert_array_equal(redone[key], value)


def test_train_backend_options_need_seeds_and_valid_seeds(tiny_hp, tmp_path, capsys):
    out = tmp_path / "run"
    assert cli.main(_train_argv(tiny_hp, out, "--backend", "ray")) == 2
    assert "give --seeds" in capsys.readouterr().err
    assert cli.main(_train_argv(tiny_hp, out, "--seeds", "1", "1")) == 2
    assert "seeds must be distinct" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(_train_argv(tiny_hp, out, "--seeds", "1", "--seed", "2"))
    assert "not allowed with argument" in capsys.readouterr().err
    assert not out.exists() or not any(out.iterdir())


def test_local_workers_exit_when_their_parent_is_killed(tmp_path):
    """A SIGKILLed parent (no clean-up runs) leaves no worker computing on."""
    import os
    import signal
    import subprocess
    import sys
    import time

    script = tmp_path / "parent.py"
    script.write_text(
        "import sys, time\n"
        "from softgrasp_gym import parallel\n"
        f"sys.path.insert(0, {str(pathlib.Path(__file__).parent)!r})\n"
        "from test_ray_backend import sleep_and_record_pid\n"
        "if __name__ == '__main__':  # spawned workers import this file again\n"
        f"    list(parallel.run_tasks(sleep_and_record_pid, [({str(tmp_path)!r},)] * 2, workers=2, progress=False))\n"
    )
    parent = subprocess.Popen([sys.executable, str(script)])
    try:
        deadline = time.monotonic() + 120
        while len(list(tmp_path.glob("worker-*"))) < 2:
            assert time.monotonic() < deadline and parent.poll() is None, "the workers never started"
            time.sleep(0.2)
        pids = [int(p.name.split("-")[1]) for p in tmp_path.glob("worker-*")]
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait()
        deadline = time.monotonic() + 10 * parallel.PARENT_POLL + 5
        alive = pids
        while alive and time.monotonic() < deadline:
            time.sleep(0.2)
            alive = [pid for pid in pids if running(pid)]
        assert not alive, f"workers {alive} outlived their killed parent"
    finally:
        if parent.poll() is None:
            parent.kill()


def running(pid: int) -> bool:
    """Whether ``pid`` is a live process (not gone, not a zombie), from ``/proc``."""
    try:
        return pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def sleep_and_record_pid(folder: str) -> None:
    """A call that takes long: it marks its worker's pid, then sleeps a minute."""
    import os
    import time

    pathlib.Path(folder, f"worker-{os.getpid()}").touch()
    time.sleep(60)
