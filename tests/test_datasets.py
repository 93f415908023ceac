"""Labelled IMU datasets: generation (determinism, retries, crash safety), storage, views,
leakage control and the signal baseline.

Physics runs are kept few and short (``--duration 3``); the segmentation, leakage and
baseline tests use the committed samples in ``tests/data`` (see its README).
"""

from __future__ import annotations

import dataclasses
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

from softgrasp_gym.cli import main
from softgrasp_gym.datasets import trial as trial_module
from softgrasp_gym.datasets.baselines import leakage_baseline, slip_baseline
from softgrasp_gym.datasets.generate import (
    GenerationError,
    attempt_seed,
    check_buildable,
    generate,
    parts_dir_for,
)
from softgrasp_gym.datasets.protocols import trial_spec
from softgrasp_gym.datasets.segment import STREAM_TICK, STREAM_WINDOWS, segment, sequences, stratified_split
from softgrasp_gym.datasets.storage import (
    ARRAYS,
    CHANNELS,
    READABLE_SCHEMAS,
    SCHEMA_VERSION,
    TRIAL_ATTRS,
    load_dataset,
)
from softgrasp_gym.datasets.trial import TrialRecord
from softgrasp_gym.models.objects import OBJECT_GROUPS
from softgrasp_gym.physics.labels import CLASSES_3, PHASES, TrialLabels
from softgrasp_gym.physics.versions import PHYSICS
from softgrasp_gym.sim import PhysicsError

DATA = pathlib.Path(__file__).parent / "data"
SAMPLES = {name: DATA / f"sample_{name}.h5" for name in ("averta2021", "arapi2020")}
HAS_EVERYDAY = "everyday" in OBJECT_GROUPS


def _same_data(a, b) -> None:
    assert a.indices.tolist() == b.indices.tolist()
    assert a.skipped == b.skipped
    for ta, tb in zip(a, b):
        for name in ARRAYS:
            xa, xb = getattr(ta, name), getattr(tb, name)
            assert xa.dtype == xb.dtype and xa.shape == xb.shape
            assert xa.tobytes() == xb.tobytes(), f"trial {ta.index} {name} differs"
        assert ta.meta == tb.meta


# --------------------------------------------------------------------------- fake physics


def _fake_record(spec, duration, physics="v2"):
    """A synthetic trial whose data depend only on the spec (the env seed included); the
    signature of :func:`~softgrasp_gym.datasets.trial.run_trial`."""
    n = int(round(duration * 70))
    rng = np.random.default_rng(spec.env_seed)
    labels = TrialLabels(False, 1.0, None, None, None, "success", "success", None)
    meta = {**dataclasses.asdict(spec), "mass": 0.2, "friction": 1.0,
            "scenario_params": {"name": spec.scenario}, "class3_index": 0}  # fmt: skip
    return TrialRecord(
        imu=rng.standard_normal((n, 16, 6)).astype(np.float32),
        y=np.zeros(n, np.uint8),
        phase=np.zeros(n, np.uint8),
        closure=np.zeros(n, np.float32),
        wrist_pose=np.zeros((n, 7), np.float32),
        object_pose=np.zeros((n, 7), np.float32),
        time=np.arange(1, n + 1) / 70.0,
        labels=labels,
        meta=meta,
    )


def test_physics_errors_are_retried_with_derived_seeds_then_skipped(tmp_path, monkeypatch):
    seed0 = {i: trial_spec("arapi2020", i, 5, "softhand").env_seed for i in range(4)}

    def flaky(spec, duration, physics):
        if spec.index == 1 and spec.env_seed == seed0[1]:
            raise PhysicsError("diverged on the first attempt")
        if spec.index == 2:
            raise PhysicsError(f"always diverges (seed {spec.env_seed})")
        return _fake_record(spec, duration)

    monkeypatch.setattr(trial_module, "run_trial", flaky)
    out = tmp_path / "d.h5"
    report = generate("arapi2020", 4, 5, "softhand", out, progress=False, duration=1.0)
    assert (report.stored, report.retried) == (3, 1)
    data = load_dataset(out)
    assert data.indices.tolist() == [0, 1, 3]
    first, retried = data.trial(0), data.trial(1)
    assert first.meta["attempts"] == 1 and first.meta["env_seed"] == seed0[0]
    assert retried.meta["attempts"] == 2
    assert retried.meta["spec_env_seed"] == seed0[1]
    assert retried.meta["env_seed"] == attempt_seed(seed0[1], 1) != seed0[1]
    expected = _fake_record(dataclasses.replace(trial_spec("arapi2020", 1, 5, "softhand"),
                                                env_seed=attempt_seed(seed0[1], 1)), 1.0)  # fmt: skip
    assert np.array_equal(retried.imu, expected.imu)
    (skip,) = data.skipped
    assert skip["index"] == 2 and skip["attempts"] == 3 and len(skip["errors"]) == 3
    assert len({e["env_seed"] for e in skip["errors"]}) == 3  # three different seeds tried
    assert data.attrs["skipped_trials"] == data.skipped and data.attrs["n_trials"] == 4
    with pytest.raises(KeyError, match="skipped"):
        data.trial(2)
    assert not parts_dir_for(out).exists()


def test_generation_runs_and_records_the_chosen_physics(tmp_path, monkeypatch):
    ran = []

    def recording(spec, duration, physics):
        ran.append(physics)
        return _fake_record(spec, duration)

    monkeypatch.setattr(trial_module, "run_trial", recording)
    generate("arapi2020", 1, 1, "softhand", tmp_path / "new.h5", progress=False, duration=0.5)
    generate("arapi2020", 1, 1, "softhand", tmp_path / "old.h5", progress=False, duration=0.5, physics="v1")
    assert ran == ["v3", "v1"]  # the default is the newest physics
    for name, physics in (("new", "v3"), ("old", "v1")):
        attrs = load_dataset(tmp_path / f"{name}.h5").attrs
        assert (attrs["schema_version"], attrs["physics"]) == (SCHEMA_VERSION, physics) == (5, physics)
    with pytest.raises(GenerationError, match=r"datasets are made on physics \['v1', 'v2', 'v3'\], got 'v0'"):
        generate("arapi2020", 1, 1, "softhand", tmp_path / "v0.h5", progress=False, duration=0.5, physics="v0")
    assert not (tmp_path / "v0.h5").exists()
    with pytest.raises(GenerationError, match="physics='v3', this run has 'v1'"):  # resume checks the physics
        generate("arapi2020", 1, 1, "softhand", tmp_path / "new.h5", resume=True, progress=False, duration=0.5,
                 physics="v1")  # fmt: skip


def test_trial_env_runs_the_chosen_physics():
    spec = trial_spec("averta2021", 0, 0, "softhand")
    for physics in ("v1", "v2", "v3"):
        env = trial_module.make_trial_env(spec, physics)
        assert env.options.physics.name == physics
        assert env.options.scene == PHYSICS[physics].scene
        env.close()



@pytest.mark.parametrize("protocol, index", [("averta2021", 3), ("arapi2020", 1)])
def test_a_trial_records_what_the_env_steps_give(protocol, index):
    """``run_trial`` skips the env's reward, window and info, so its record must equal one made
    through ``env.step`` bit for bit (the gym path is what users replay a trial with)."""
    spec = trial_spec(protocol, index, 5, "softhand")
    record = trial_module.run_trial(spec, duration=3.0, physics="v3")
    env = trial_module.make_trial_env(spec, "v3")
    obs, _ = env.reset(seed=spec.env_seed)
    policy = trial_module.scripted_controller(spec.grasp, spec.lift_speed, env.control_dt)
    for k in range(len(record.time)):
        obs, _, _, _, info = env.step(policy(obs))
        assert "physics_error" not in info
        assert obs["imu"][-1].tobytes() == record.imu[k].tobytes()
        assert obs["closure"][0] == record.closure[k] and info["time"] == record.time[k]
        assert info["labels"]["phase"] == PHASES[record.phase[k]]
        pose = np.concatenate([*env.sim.wrist_pose(), *env.sim.object_pose()]).astype(np.float32)
        assert pose.tobytes() == np.concatenate([record.wrist_pose[k], record.object_pose[k]]).tobytes()
    touching, on_table = env.sim.contacts()
    assert env.task.labeler.finish(held_at_end=bool(touching.any()) and not on_table) == record.labels
    env.close()

def test_resume_of_a_complete_file_and_overwrite(tmp_path, monkeypatch):
    monkeypatch.setattr(trial_module, "run_trial", _fake_record)
    out = tmp_path / "d.h5"
    generate("arapi2020", 2, 1, "softhand", out, progress=False, duration=0.5)
    before = out.read_bytes()
    assert generate("arapi2020", 2, 1, "softhand", out, resume=True, progress=False, duration=0.5).already_complete
    assert out.read_bytes() == before
    with pytest.raises(GenerationError, match="other settings"):
        generate("arapi2020", 2, 2, "softhand", out, resume=True, progress=False, duration=0.5)
    generate("arapi2020", 3, 2, "softhand", out, overwrite=True, progress=False, duration=0.5)
    data = load_dataset(out)
    assert (data.attrs["root_seed"], len(data)) == (2, 3)


def test_parts_of_another_generation_are_not_mixed_in(tmp_path, monkeypatch):
    monkeypatch.setattr(trial_module, "run_trial", _fake_record)
    out = tmp_path / "d.h5"
    parts = parts_dir_for(out)
    generate("arapi2020", 2, 1, "softhand", tmp_path / "other.h5", progress=False, duration=0.5)
    from softgrasp_gym.datasets.generate import run_index

    parts.mkdir()
    run_index("arapi2020", 0, 9, "softhand", str(parts), 0.5)  # a part made with seed 9
    with pytest.raises(GenerationError, match="another generation"):
        generate("arapi2020", 2, 1, "softhand", out, resume=True, progress=False, duration=0.5)
    assert not out.exists()


# --------------------------------------------------------------------------- real physics


GEN_ARGS = ["--protocol", "arapi2020", "--n", "6", "--seed", "11", "--hand", "softhand",
            "--duration", "3", "--no-progress"]  # fmt: skip


def test_killed_generation_resumes_to_the_clean_result(tmp_path, capsys):
    clean = tmp_path / "clean.h5"
    assert main(["dataset", "generate", *GEN_ARGS, "--out", str(clean)]) == 0  # 1 worker
    out = tmp_path / "killed.h5"
    parts = parts_dir_for(out)
    cmd = [sys.executable, "-m", "softgrasp_gym.cli", "dataset", "generate", *GEN_ARGS, "--out", str(out),
           "--workers", "2"]  # fmt: skip
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    try:
        while len(list(parts.glob("0*.h5"))) < 2:
            assert proc.poll() is None, "the run ended before it could be killed"
            assert time.monotonic() < deadline, "no part appeared in time"
            time.sleep(0.02)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # the CLI and its workers
        except ProcessLookupError:
            pass
        proc.wait()
    done = sorted(parts.glob("0*.h5"))
    assert not out.exists() and 2 <= len(done) < 6
    # a part damaged after the kill and a stray temporary must not survive the resume
    damaged = done[0]
    damaged.write_bytes(damaged.read_bytes()[: damaged.stat().st_size // 2])
    (parts / ".00005.h5.tmp-99999").write_bytes(b"half a file")
    capsys.readouterr()
    assert main(["dataset", "generate", *GEN_ARGS, "--out", str(out), "--workers", "2", "--resume"]) == 0
    assert "1 corrupt parts regenerated" in capsys.readouterr().out
    assert not parts.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["clean.h5", "killed.h5"]
    a, b = load_dataset(clean), load_dataset(out)
    _same_data(a, b)  # bit-identical, whatever the workers and the interruption
    assert a.attrs["n_trials"] == 6 and len(a) + len(a.skipped) == 6
    assert {t.meta["imu_layout"] for t in a} == {"arapi16"} and a[0].imu.shape[1:] == (16, 6)


@pytest.mark.skipif(not HAS_EVERYDAY, reason="the 'everyday' object group is not in models/objects.py yet")
def test_everyday_generates_with_the_averta17_glove(tmp_path):
    out = tmp_path / "e.h5"
    generate("everyday", 2, 0, "softhand", out, progress=False, duration=2.0)
    data = load_dataset(out)
    assert data.attrs["imu_layout"] == "averta17"
    assert all(t.imu.shape[1] == 17 and t.meta["mass_range"] == [0.2, 0.7] for t in data)


# --------------------------------------------------------------------------- bad inputs


BASE = ["--protocol", "arapi2020", "--n", "2", "--seed", "0"]


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--protocol", "arapi2021", "--n", "2", "--seed", "0"], "invalid choice: 'arapi2021'"),
        ([*BASE, "--hand", "shadow"], "invalid choice: 'shadow'"),
        ([*BASE, "--physics", "v0"], "invalid choice: 'v0'"),
        (["--protocol", "arapi2020", "--n", "0", "--seed", "0"], "--n: must be a positive integer, got 0"),
        (["--protocol", "arapi2020", "--n", "-4", "--seed", "0"], "must be a positive integer, got -4"),
        (["--protocol", "arapi2020", "--n", "two", "--seed", "0"], "not an integer: 'two'"),
        (["--protocol", "arapi2020", "--n", "2", "--seed", "-1"], "--seed: must be a seed, an integer in [0, 2**32), got -1"),
        (["--protocol", "arapi2020", "--n", "2", "--seed", "99999999999999999999999"],
         "--seed: must be a seed, an integer in [0, 2**32), got 99999999999999999999999"),
        (["--protocol", "arapi2020", "--n", "100001", "--seed", "0"], "--n: must be at most 100000"),
        ([*BASE, "--workers", "0"], "--workers: must be a positive integer, got 0"),
        ([*BASE, "--resume", "--overwrite"], "not allowed with argument"),
        ([*BASE, "--duration", "0"], "--duration: must be in [0.01429, 600] s, got 0"),
        ([*BASE, "--duration", "1e-9"], "--duration: must be in [0.01429, 600] s, got 1e-9"),
        ([*BASE, "--duration", "nan"], "--duration: not a number: 'nan'"),
        (["--n", "2", "--seed", "0"], "the following arguments are required: --protocol"),
    ],
)
def test_bad_arguments_are_argparse_errors_and_write_nothing(tmp_path, capsys, argv, message):
    with pytest.raises(SystemExit) as exit_info:
        main(["dataset", "generate", *argv, "--out", str(tmp_path / "d.h5")])
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_existing_output_is_an_error_and_left_alone(tmp_path, capsys):
    out = tmp_path / "d.h5"
    out.write_bytes(b"precious")
    with pytest.raises(SystemExit) as exit_info:
        main(["dataset", "generate", *BASE, "--out", str(out)])
    assert exit_info.value.code == 2
    assert "already exists; pass --resume to continue it or --overwrite" in capsys.readouterr().err
    assert out.read_bytes() == b"precious" and list(tmp_path.iterdir()) == [out]
    out.unlink()
    parts_dir_for(out).mkdir()  # a killed run's leftovers also count
    with pytest.raises(SystemExit):
        main(["dataset", "generate", *BASE, "--out", str(out)])
    assert "already exists" in capsys.readouterr().err and not out.exists()


@pytest.mark.parametrize("protocol", ["averta2021", "everyday"])
def test_rbo_cannot_run_averta17_protocols(tmp_path, capsys, protocol):
    with pytest.raises(SystemExit) as exit_info:
        main(["dataset", "generate", "--protocol", protocol, "--n", "3", "--seed", "0", "--hand", "rbo",
              "--out", str(tmp_path / "d.h5")])  # fmt: skip
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    if protocol == "everyday" and not HAS_EVERYDAY:
        assert "needs the object group 'everyday'" in err
    else:
        assert "hand 'rbo' cannot run protocol" in err and "averta17" in err
    assert list(tmp_path.iterdir()) == []


def test_rbo_runs_arapi2020():
    check_buildable("arapi2020", "rbo")  # the arapi16 glove fits the continuum hand


def test_api_rejects_bad_settings(tmp_path):
    for kwargs, message in [
        ({"protocol": "x"}, "unknown protocol"),
        ({"n": 0}, "positive integer"),
        ({"root_seed": -2}, r"integer in \[0, 2\*\*32\)"),
        ({"root_seed": 2**70}, r"integer in \[0, 2\*\*32\)"),
        ({"root_seed": True}, "root seed"),
        ({"duration": 1e-9}, "duration must be a number of seconds in"),
        ({"duration": 601.0}, "duration must be a number of seconds in"),
        ({"workers": 0}, "workers must be >= 1"),
        ({"hand": "nope"}, "unknown hand"),
    ]:
        settings = {"protocol": "arapi2020", "n": 2, "root_seed": 0, "hand": "softhand", **kwargs}
        with pytest.raises(GenerationError, match=message):
            generate(out=tmp_path / "d.h5", progress=False, **settings)
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------- storage


@pytest.fixture(scope="module")
def samples():
    return {name: load_dataset(path) for name, path in SAMPLES.items()}


def test_sample_files_follow_the_schema(samples):
    for name, data in samples.items():
        a = data.attrs
        # the samples are physics v1 files of schema 3, which the reader of schema 5 still reads
        assert (a["schema_version"], a["physics"], a["protocol"]) == (3, "v1", name) and 3 in READABLE_SCHEMAS
        assert a["sample_rate"] == 70.0 and a["channels"] == CHANNELS == "ax ay az gx gy gz"
        assert a["hand"] == "softhand" and a["imu_layout"] == {"averta2021": "averta17", "arapi2020": "arapi16"}[name]
        assert len(data) + len(data.skipped) == a["n_trials"]
        n_imu = {"averta17": 17, "arapi16": 16}[a["imu_layout"]]
        for t in data:
            assert t.imu.dtype == np.float32 and t.imu.shape == (len(t.time), n_imu, 6)
            assert set(TRIAL_ATTRS) <= set(t.meta)
            assert np.all(np.diff(t.time) > 0) and np.isfinite(t.imu).all()
            assert isinstance(t.meta["scenario_params"], dict) and t.meta["attempts"] >= 1
            assert (t.meta["class2"] == "failure") == bool(t.y.any()) == t.meta["failed"]
            if t.meta["failed"]:
                onset = t.meta["onset_index"]
                assert t.y[onset:].all() and not t.y[:onset].any()
    assert sum(p.stat().st_size for p in SAMPLES.values()) < 5_000_000


def _copy(tmp_path, name="averta2021") -> pathlib.Path:
    path = tmp_path / "copy.h5"
    shutil.copy(SAMPLES[name], path)
    return path


def test_truncated_and_garbage_files_raise_value_error(tmp_path):
    path = _copy(tmp_path)
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(ValueError, match="truncated or corrupt"):
        load_dataset(path)
    path.write_bytes(b"not hdf5 at all" * 100)
    with pytest.raises(ValueError, match="not a readable HDF5 file"):
        load_dataset(path)
    with pytest.raises(ValueError, match="no such dataset file"):
        load_dataset(tmp_path / "missing.h5")


def test_corrupt_compressed_data_raises_value_error(tmp_path):
    path = _copy(tmp_path)
    with h5py.File(path, "r") as f:
        info = f["trials/00000/imu"].id.get_chunk_info(0)
    with open(path, "r+b") as fh:
        fh.seek(info.byte_offset + info.size // 2)
        fh.write(b"\x00\xff" * 64)
    with pytest.raises(ValueError, match=r"trials/00000/imu: data unreadable"):
        load_dataset(path)


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda f: f.attrs.__setitem__("schema_version", 99), "schema_version 99 is not supported"),
        (lambda f: f.attrs.__delitem__("schema_version"), "missing root attribute 'schema_version'"),
        (lambda f: f.attrs.__delitem__("protocol"), r"missing root attribute\(s\) \['protocol'\]"),
        (lambda f: f.attrs.__setitem__("physics", "v2"), r"physics 'v2', a schema 3 file is made on \('v1',\)"),
        (lambda f: f.attrs.__setitem__("physics", "v9"), r"physics 'v9', a schema 3 file is made on"),
        (lambda f: f.__delitem__("trials/00001/closure"), "trials/00001: missing dataset 'closure'"),
        (lambda f: f["trials/00003"].attrs.__delitem__("class3"), "trials/00003: missing attribute 'class3'"),
        (lambda f: f.__delitem__("trials/00002"), r"trials \[2\] missing"),
        (lambda f: f.__delitem__("trials"), "missing group 'trials'"),
        (lambda f: (f.__delitem__("trials/00000/y"), f.create_dataset("trials/00000/y", data=np.zeros(490))),
         "trials/00000/y: dtype float64, expected uint8"),
        (lambda f: (f.__delitem__("trials/00000/y"), f.create_dataset("trials/00000/y", data=np.zeros(9, np.uint8))),
         "trials/00000/y: 9 samples"),
    ],
)  # fmt: skip
def test_schema_violations_name_the_problem(tmp_path, edit, message):
    path = _copy(tmp_path)
    with h5py.File(path, "r+") as f:
        edit(f)
    with pytest.raises(ValueError, match=message):
        load_dataset(path)


# --------------------------------------------------------------------------- views


def test_paper1_sequences(samples):
    data = samples["arapi2020"]
    seq = sequences(data)
    n, T = len(data), len(data[0].time)
    assert seq.x.shape == (n, T, 16, 6) and seq.y.shape == (n, T)
    assert np.array_equal(seq.class2, [int(t.class2 == "failure") for t in data])
    assert np.array_equal(seq.class2, seq.y.any(axis=1))
    assert np.array_equal(seq.x[3], data[3].imu)


def _drop_index(trial) -> int:
    """The failure event of paper 2: the drop, or the slip onset of a failure never dropped."""
    drop = trial.sample_index(trial.meta["drop_time"])
    return drop if drop is not None else trial.meta["onset_index"]


@pytest.mark.parametrize("delta", [1.0, 2.0, 3.0])
@pytest.mark.parametrize("name", sorted(SAMPLES))
def test_paper_segmentation_follows_the_paper_rule(samples, name, delta):
    data = samples[name]
    segs = segment(data, delta, mode="paper")
    cut = int(round(70 * delta))
    assert len(segs) + sum(segs.excluded.values()) == len(data)
    L = segs.x.shape[1]
    assert segs.x.shape == (len(segs), L, data[0].imu.shape[1], 6) and L == segs.length.max()
    assert np.array_equal(segs.pad, L - segs.length)
    for k, index in enumerate(segs.trial_index):
        t = data.trial(int(index))
        lift = t.sample_index(t.meta["lift_time"])
        assert segs.start[k] == lift
        if t.class2 == "success":
            assert segs.end[k] == len(t.time) - cut  # a success ends at the trial end, minus delta
        else:
            assert segs.end[k] == _drop_index(t) - cut
        assert not segs.x[k, : segs.pad[k]].any()
        assert np.array_equal(segs.x[k, segs.pad[k] :], t.imu[segs.start[k] : segs.end[k]])
        assert CLASSES_3[segs.label[k]] == t.class3


@pytest.mark.parametrize("name, delta, offset", [("arapi2020", 0.5, 0.0), ("arapi2020", 1.0, -1.0),
                                                 ("averta2021", 0.0, 0.0), ("averta2021", 1.0, -1.5)])  # fmt: skip
def test_aligned_segments_have_equal_lengths_and_times(samples, name, delta, offset):
    data = samples[name]
    segs = segment(data, delta, offset=offset)
    cut, shift = int(round(70 * delta)), int(round(70 * offset))
    assert len(segs) + sum(segs.excluded.values()) == len(data)
    assert np.all(segs.length == segs.x.shape[1]) and not segs.pad.any()
    assert np.all(segs.start - segs.lift == shift)
    for k, index in enumerate(segs.trial_index):
        t = data.trial(int(index))
        assert np.array_equal(segs.x[k], t.imu[segs.start[k] : segs.end[k]])
        if t.class2 == "failure":  # the last delta seconds before the drop are never seen
            assert _drop_index(t) - segs.end[k] >= cut


def test_segmentation_arguments(samples):
    data = samples["arapi2020"]
    with pytest.raises(ValueError, match="unknown segmentation mode"):
        segment(data, 1.0, mode="magic")
    with pytest.raises(ValueError, match="delta must be"):
        segment(data, -1.0)
    with pytest.raises(ValueError, match="no failure drops more than delta=5.0 s"):
        segment(data, 5.0)  # arapi2020 trials last 7 s and lift from about 1.9 s
    assert segment(data, 0.5, length=0.2).x.shape[1] == 14


def test_stratified_split():
    labels = np.repeat([0, 1, 2], [50, 30, 20])
    split = stratified_split(labels, seed=3)
    all_ = np.concatenate(list(split.values()))
    assert sorted(all_.tolist()) == list(range(100))  # disjoint and complete
    for c, n in [(0, 50), (1, 30), (2, 20)]:
        counts = [int(np.sum(labels[split[k]] == c)) for k in ("train", "val", "test")]
        assert counts == [n - round(0.24 * n) - round(0.2 * n), round(0.24 * n), round(0.2 * n)]
    assert all(np.array_equal(split[k], stratified_split(labels, seed=3)[k]) for k in split)
    assert not np.array_equal(split["test"], stratified_split(labels, seed=4)["test"])
    with pytest.raises(ValueError):
        stratified_split(labels, (0.5, 0.5, 0.5))


# --------------------------------------------------------------------------- leakage and signal


LEAK_CASES = [("arapi2020", 0.5, 0.0), ("arapi2020", 1.0, -1.0), ("averta2021", 0.0, 0.0),
              ("averta2021", 1.0, -1.5)]  # fmt: skip


@pytest.mark.parametrize("name, delta, offset", LEAK_CASES)
def test_aligned_segments_leak_nothing_but_the_signal(samples, name, delta, offset):
    """Length, padding and time axis alone score exactly the majority-class rate."""
    segs = segment(samples[name], delta, offset=offset)
    assert len(set(segs.label.tolist())) >= 2
    result = leakage_baseline(segs, n_splits=10)
    assert abs(result.worst_excess) <= 0.03, result.summary()
    absolute = leakage_baseline(segs, n_splits=10, features=["start_abs", "end_abs"])
    assert absolute.worst_excess <= 0.1, absolute.summary()


@pytest.mark.parametrize("delta", [1.0, 2.0])
def test_lead_segments_end_delta_before_the_drop_and_leak_nothing(samples, delta):
    data = samples["averta2021"]
    segs = segment(data, delta, mode="lead")
    assert set(segs.length.tolist()) == {140} and not segs.pad.any()  # 2 s, no padding
    cut = int(round(delta * 70))
    for k, i in enumerate(segs.trial_index):
        t = data.trial(int(i))
        assert segs.end[k] > segs.lift[k]
        if t.class2 == "failure":
            assert segs.end[k] == _drop_index(t) - cut
    assert segs.excluded["drop_before_delta"] == sum(
        t.class2 == "failure" and _drop_index(t) - cut <= t.sample_index(t.meta["lift_time"]) for t in data
    )
    # a success ends where some failure ends (relative to the lift), so the end time does not
    # tell success from failure; the lengths and padding are equal, so they tell nothing
    success = segs.label == CLASSES_3.index("success")
    offsets = segs.end - segs.lift
    assert success.any() and (~success).any()
    assert set(offsets[success].tolist()) <= set(offsets[~success].tolist())
    result = leakage_baseline(segs, n_splits=10, features=("length", "pad"))
    assert result.worst_excess == 0.0, result.summary()
    assert np.array_equal(segment(data, delta, mode="lead").x, segs.x)  # success ends are seeded
    with pytest.raises(ValueError, match="offset applies to mode='aligned' only"):
        segment(data, delta, mode="lead", offset=-1.0)


def test_stream_segments_add_seeded_success_windows_over_the_whole_trial(samples):
    data = samples["averta2021"]
    lead, stream = segment(data, 1.0, mode="lead"), segment(data, 1.0, mode="stream")
    first = ~stream.extra
    assert np.array_equal(stream.x[first], lead.x) and np.array_equal(stream.label[first], lead.label)
    assert not lead.extra.any() and (lead.weight == 1.0).all()
    success = CLASSES_3.index("success")
    n_success = int(np.sum(lead.label == success))
    assert n_success and stream.extra.sum() == n_success * STREAM_WINDOWS
    assert (stream.label[stream.extra] == success).all()
    ends = stream.end[stream.extra]
    assert (ends % STREAM_TICK == 0).all() and (stream.length[stream.extra] + stream.pad[stream.extra] == 140).all()
    for i in np.unique(stream.trial_index):
        rows = stream.trial_index == i
        assert stream.weight[rows].sum() == pytest.approx(1.0)  # a trial weighs what it does in lead
        ends_i = stream.end[rows & stream.extra]
        assert len(set(ends_i.tolist())) == len(ends_i) and (ends_i <= len(data.trial(int(i)).time)).all()
    assert (ends - stream.lift[stream.extra] < 0).any()  # some windows come before the lift (approach, closing)
    assert np.array_equal(segment(data, 1.0, mode="stream").x, stream.x)  # the windows are seeded
    parts, lead_parts = stream.split(), lead.split()
    for name in parts:  # the trials split as lead's; every window follows its trial
        assert set(stream.trial_index[parts[name]].tolist()) == set(lead.trial_index[lead_parts[name]].tolist())
    assert sum(len(v) for v in parts.values()) == len(stream)


def test_the_paper_rule_leaks_the_label_through_the_length(samples):
    """Why ``aligned`` is the default: with the paper's rule the length alone predicts the class."""
    segs = segment(samples["arapi2020"], 0.0, mode="paper")
    assert len(set(segs.label.tolist())) >= 2
    assert leakage_baseline(segs, n_splits=10).worst_excess > 0.2


@pytest.mark.parametrize("name", sorted(SAMPLES))
def test_imu_features_separate_slipping_from_stable_windows(samples, name):
    result = slip_baseline(samples[name], test_fraction=0.3, seed=0, repeats=5)
    assert result.accuracy >= 0.80, result.summary()
    assert result.mean_accuracy >= 0.80, result.summary()
    # over 5 trial splits: one split of 5-8 test trials holds few slip windows (slips come
    # late, 8-21 % of the windows), so the majority rate is high: the balanced accuracy
    # (chance 0.5) says whether both kinds of window are recognised
    assert result.mean_accuracy > float(np.mean(result.split_majority_rates)) + 0.1, result.summary()
    assert result.balanced_accuracy >= 0.8, result.summary()
    assert 0.05 < result.slipping_fraction_test < 0.9


# --------------------------------------------------------------------------- CLI views


def test_plot_info_and_baseline_commands(tmp_path, capsys, samples):
    data = samples["averta2021"]
    failure = next(t.index for t in data if t.class2 == "failure")
    png = tmp_path / "fig" / "trial.png"
    assert main(["dataset", "plot", "--data", str(SAMPLES["averta2021"]), "--trial", str(failure),
                 "--out", str(png)]) == 0  # fmt: skip
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    missing = data.skipped[0]["index"] if data.skipped else 10_000
    with pytest.raises(SystemExit):
        main(["dataset", "plot", "--data", str(SAMPLES["averta2021"]), "--trial", str(missing), "--out", str(png)])
    assert f"trial {missing} is not in" in capsys.readouterr().err
    assert main(["dataset", "info", "--data", str(SAMPLES["arapi2020"])]) == 0
    assert "class3:" in capsys.readouterr().out
    assert main(["dataset", "baseline", "--data", str(SAMPLES["arapi2020"]), "--delta", "0.5"]) == 0
    out = capsys.readouterr().out
    assert "held-out accuracy" in out and "leakage" in out
    bad = tmp_path / "bad.h5"
    bad.write_bytes(b"x" * 100)
    with pytest.raises(SystemExit):
        main(["dataset", "info", "--data", str(bad)])
    assert "not a readable HDF5 file" in capsys.readouterr().err
