"""Training and evaluation of the predictors (``softgrasp predictor train / evaluate``).

Tiny networks (``hparams`` overrides) for 1-2 epochs on the committed sample datasets; the
figures are meaningless, the tests check wiring, fields, ranges, determinism and errors.
"""

import json
import pathlib

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from softgrasp_gym.cli import main as cli_main  # noqa: E402
from softgrasp_gym.datasets.storage import load_dataset  # noqa: E402
from softgrasp_gym.predictor import checkpoint  # noqa: E402
from softgrasp_gym.predictor.evaluate import PAPER, evaluate  # noqa: E402
from softgrasp_gym.predictor.networks import normalization_from_data  # noqa: E402
from softgrasp_gym.predictor.train import data_view, file_sha256, train  # noqa: E402

DATA = pathlib.Path(__file__).parent / "data"
AVERTA = DATA / "sample_averta2021.h5"
ARAPI = DATA / "sample_arapi2020.h5"
TINY = {
    "classifier": {"conv_channels": [4, 4, 4], "fc": 16, "time_bins": 2},
    "predictor": {"conv_channels": 4, "hidden": 8, "layers": 1},
    "gru": {"hidden": 8, "layers": 1},
}


@pytest.fixture(autouse=True, scope="module")
def _one_torch_thread():
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def _train(arch, out, data=AVERTA, seed=0, epochs=2, **kw):
    delta = 1 if arch == "gru" else None
    return train(arch, data, out, delta=delta, epochs=epochs, seed=seed, hparams=TINY[arch], progress=False, **kw)


def _in_range(v, lo=0.0, hi=100.0):
    return v is None or (lo <= v <= hi)


@pytest.mark.parametrize("arch", ["classifier", "predictor", "gru"])
def test_train_reload_evaluate(tmp_path, arch):
    ck = tmp_path / "ck"
    written = _train(arch, ck)
    model, config = checkpoint.load(ck)
    assert config == written
    assert config["arch"] == arch and config["layout"] == "averta17" and config["sample_rate"] == 70.0
    assert config["delta"] == (1 if arch == "gru" else None)
    assert config["classes"] == (["success", "central", "lateral"] if arch == "gru" else ["success", "failure"])
    assert config["dataset"]["sha256"] == file_sha256(AVERTA) and config["dataset"]["path"] == str(AVERTA)
    assert config["seed"] == 0 and 1 <= config["epochs_run"] <= 2
    assert set(config["final_metrics"]) >= {"train_loss", "val_loss", "val_acc", "train_acc"}
    assert 0.0 <= config["final_metrics"]["val_acc"] <= 1.0

    # normalisation fit on the training split only
    view = data_view(load_dataset(AVERTA), arch, config["delta"], 0)
    assert config["window"] == view.x.shape[1]
    mean, std = normalization_from_data(view.x[view.positions["train"]])
    np.testing.assert_allclose(np.asarray(config["normalisation"]["mean"]), mean, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(np.asarray(config["normalisation"]["std"]), std, rtol=1e-5, atol=1e-6)
    assert not np.allclose(std, normalization_from_data(view.x)[1])  # not the whole-file statistics

    rows = [json.loads(line) for line in (ck / "metrics.jsonl").read_text().splitlines()]
    assert [r["epoch"] for r in rows] == list(range(1, config["epochs_run"] + 1))
    assert all(np.isfinite(r["train_loss"]) and np.isfinite(r["val_loss"]) for r in rows)

    ev = tmp_path / "ev"
    result = evaluate(ck, AVERTA, ev)
    assert json.loads((ev / "evaluation.json").read_text()) == json.loads(json.dumps(result))
    assert (ev / "confusion.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert result["subset"] == "test" and result["n_items"] == len(view.positions["test"])
    md = (ev / "comparison.md").read_text()
    if arch == "gru":
        seq = result["sequence"]
        assert np.array(seq["confusion"]).shape == (3, 3) and np.sum(seq["confusion"]) == result["n_items"]
        assert _in_range(seq["accuracy_pct"])
        assert "87% / 84% / 76%" in md
        assert result["paper_reference"] == PAPER["averta2021"]
    elif arch == "classifier":
        assert np.sum(result["trial"]["confusion"]) == result["n_items"]
        assert _in_range(result["trial"]["accuracy_pct"])
        assert "93% / 100% / 95%" in md
    else:
        step, fail, succ = result["step"], result["failures"], result["successes"]
        assert np.sum(step["confusion"]) == result["n_items"] * config["window"]
        assert _in_range(step["accuracy_pct"]) and _in_range(result["trial"]["accuracy_pct"])
        assert _in_range(fail["detected_before_drop_pct"]) and _in_range(succ["false_alarm_pct"])
        assert fail["n"] + succ["n"] == result["n_items"]
        assert len(fail["anticipation_s"]) <= fail["n"]
        if fail["anticipation_s"]:
            assert fail["mean_anticipation_s"] == pytest.approx(np.mean(fail["anticipation_s"]))
            duration = load_dataset(AVERTA).attrs["duration"]
            assert all(-duration <= a <= duration for a in fail["anticipation_s"])
        assert (ev / "anticipation.png").is_file()
        assert "85.8% / 94.2% / 90.6%" in md and "1.96 s" in md and "83.3%" in md
    if arch != "classifier":  # recurrent: whole test trials replayed through the online loop
        online = result["online"]
        assert online["n_trials"] == len(set(view.trial_index[view.positions["test"]].tolist()))
        assert online["window"] == config["window"] and online["k"] == 5 and online["inference_rate_hz"] == 5.0
        assert online["n_decisions"] == online["n_trials"] * (len(load_dataset(AVERTA)[0].time) // 14)
        assert _in_range(online["streaming_agreement_pct"]) and _in_range(online["online_trial_accuracy_pct"])
        assert "streaming / windowed decision agreement" in md
    else:
        assert "online" not in result


def _weights(directory):
    return checkpoint.load(directory)[0].state_dict()


def _same(a, b):
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_same_seed_gives_identical_weights(tmp_path):
    # compared tensor by tensor: the safetensors header's key order is not fixed
    for arch in ("gru", "predictor"):
        _train(arch, tmp_path / f"{arch}a", seed=3)
        _train(arch, tmp_path / f"{arch}b", seed=3)
        assert _same(_weights(tmp_path / f"{arch}a"), _weights(tmp_path / f"{arch}b"))
        rows = [(tmp_path / f"{arch}{s}" / "metrics.jsonl").read_text().splitlines() for s in "ab"]
        strip = [[{k: v for k, v in json.loads(r).items() if k != "seconds"} for r in rs] for rs in rows]
        assert strip[0] == strip[1]
    _train("gru", tmp_path / "c", seed=4)
    assert not _same(_weights(tmp_path / "c"), _weights(tmp_path / "grua"))


def test_arapi_layout_and_layout_mismatch(tmp_path):
    cfg = _train("classifier", tmp_path / "ck", data=ARAPI, epochs=1)
    assert cfg["layout"] == "arapi16" and cfg["n_imu"] == 16
    # the training file is recognised by its sha256 (not its path): the held-out test split
    other = tmp_path / "copy.h5"
    other.write_bytes(ARAPI.read_bytes())
    assert evaluate(tmp_path / "ck", other, tmp_path / "ev")["subset"] == "test"
    with pytest.raises(ValueError, match="layout"):
        evaluate(tmp_path / "ck", AVERTA, tmp_path / "ev2")


def _nothing_written(tmp_path, out):
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if ".tmp" in p.name]


def test_bad_input_raises_and_writes_nothing(tmp_path):
    out = tmp_path / "ck"
    with pytest.raises(ValueError, match="no such dataset"):
        _train("gru", out, data=tmp_path / "missing.h5")
    corrupt = tmp_path / "corrupt.h5"
    corrupt.write_bytes(AVERTA.read_bytes()[:5000])
    with pytest.raises(ValueError, match="corrupt"):
        _train("classifier", out, data=corrupt)
    successes = load_dataset(AVERTA)
    successes.trials = [t for t in successes if t.class2 == "success"]
    with pytest.raises(ValueError, match="3-class segments"):
        data_view(successes, "gru", 2, seed=0)
    with pytest.raises(ValueError, match="epochs"):
        _train("predictor", out, epochs=0)
    with pytest.raises(ValueError, match="delta"):
        train("classifier", AVERTA, out, delta=1, epochs=1, progress=False)
    with pytest.raises(ValueError):
        train("predictor", AVERTA, out, epochs=1, hparams={"no_such_arg": 1}, progress=False)
    with pytest.raises(ValueError, match="n_imu"):
        train("predictor", AVERTA, out, epochs=1, hparams={"n_imu": 3}, progress=False)
    _nothing_written(tmp_path, out)
    out.mkdir()
    (out / "keep").write_text("x")
    with pytest.raises(ValueError, match="already exists"):
        _train("gru", out)
    assert [p.name for p in out.iterdir()] == ["keep"]


def test_cli_train_and_evaluate(tmp_path, capsys):
    ck, ev = tmp_path / "ck", tmp_path / "ev"
    base = ["predictor", "train", "--arch", "gru", "--data", str(AVERTA), "--no-progress", "--epochs", "1"]
    assert cli_main([*base, "--out", str(ck), "--delta", "1", "--hparams", json.dumps(TINY["gru"])]) == 0
    assert cli_main(["predictor", "evaluate", "--model", str(ck), "--data", str(AVERTA), "--out", str(ev)]) == 0
    assert "87% / 84% / 76%" in capsys.readouterr().out
    assert json.loads((ev / "evaluation.json").read_text())["arch"] == "gru"
    bad = tmp_path / "bad"
    for extra in (["--epochs", "0"], ["--delta", "4"], ["--hparams", "[1]"], ["--data", str(tmp_path / "no.h5")]):
        with pytest.raises(SystemExit) as exc:
            cli_main([*base, "--out", str(bad), *extra])
        assert exc.value.code == 2
    with pytest.raises(SystemExit):
        cli_main(["predictor", "train", "--arch", "classifier", "--data", str(ARAPI), "--out", str(bad), "--delta", "3"])
    _nothing_written(tmp_path, bad)


def test_top_level_parser_does_not_import_torch():
    import subprocess
    import sys

    code = "import sys; from softgrasp_gym.cli import _parser; _parser(); assert 'torch' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_fine_tune_on_some_objects_and_evaluate_on_the_others(tmp_path):
    base, tuned = tmp_path / "base", tmp_path / "tuned"
    _train("gru", base)
    objects = sorted({t.meta["object"] for t in load_dataset(AVERTA)})
    assert len(objects) >= 2
    pick = objects[:-1]  # fine-tune on all but one object, evaluate on that one
    cfg = train("gru", AVERTA, tuned, delta=1, epochs=1, init=base, objects=pick, progress=False,
                weights_dtype="float16")  # fmt: skip
    assert cfg["objects"] == pick and cfg["init"]["path"] == str(base) and cfg["weights_dtype"] == "float16"
    assert cfg["normalisation"] == checkpoint.load(base)[1]["normalisation"]  # kept, not refit
    size = lambda d: (d / checkpoint.WEIGHTS).stat().st_size  # noqa: E731
    assert size(tuned) < 0.6 * size(base)
    rest = evaluate(tuned, AVERTA, tmp_path / "ev", exclude_objects=pick)
    assert rest["subset"] == "all" and rest["exclude_objects"] == pick
    n_rest = sum(t.meta["object"] not in pick for t in load_dataset(AVERTA))
    assert rest["online"]["n_trials"] <= n_rest
    with pytest.raises(ValueError, match="trained on objects"):
        evaluate(tuned, AVERTA, tmp_path / "ev2", objects=pick)
    with pytest.raises(ValueError, match="no trial .* uses object 'teapot'"):
        evaluate(tuned, AVERTA, tmp_path / "ev3", objects=["teapot"])
    with pytest.raises(ValueError, match="init checkpoint .* has arch"):
        train("predictor", AVERTA, tmp_path / "bad", epochs=1, init=base, progress=False)
    with pytest.raises(ValueError, match="hparams cannot be combined with init"):
        train("gru", AVERTA, tmp_path / "bad", delta=1, epochs=1, init=base, hparams=TINY["gru"], progress=False)
    _nothing_written(tmp_path, tmp_path / "bad")


def test_float16_weights_give_nearly_the_same_outputs(tmp_path):
    _train("gru", tmp_path / "a")
    model, config = checkpoint.load(tmp_path / "a")
    checkpoint.save(model, config, tmp_path / "b", weights_dtype="float16")
    half, half_config = checkpoint.load(tmp_path / "b")
    assert half_config["weights_dtype"] == "float16" and all(p.dtype == torch.float32 for p in half.parameters())
    x = torch.from_numpy(data_view(load_dataset(AVERTA), "gru", 1, 0).x[:4])
    with torch.no_grad():
        torch.testing.assert_close(half.sequence_logits(x), model.sequence_logits(x), atol=5e-3, rtol=1e-2)
    with pytest.raises(ValueError, match="weights_dtype"):
        checkpoint.save(model, config, tmp_path / "c", weights_dtype="int8")


def test_a_calibrated_trigger_is_set_on_the_validation_split(tmp_path, capsys):
    from softgrasp_gym.predictor.evaluate import CALIBRATION_GRID

    ck = tmp_path / "ck"
    config = _train("gru", ck)
    result = evaluate(ck, AVERTA, tmp_path / "ev", calibrate_on=AVERTA, max_false_triggers=20.0)
    cal = result["online"]["calibration"]
    view = data_view(load_dataset(AVERTA), "gru", 1, config["seed"])
    val_trials = set(view.trial_index[view.positions["val"]].tolist())
    assert cal["subset"] == "validation" and cal["n_trials"] == len(val_trials)
    assert not val_trials & set(view.trial_index[view.positions["test"]].tolist())  # never the evaluated trials
    assert cal["threshold"] in CALIBRATION_GRID and cal["target_false_trigger_pct"] == 20.0
    assert cal["data"]["sha256"] == file_sha256(AVERTA)
    rule = [name for name in result["online"]["trigger_rules"] if "calibrated" in name]
    assert len(rule) == 1 and f"{cal['threshold']:g}" in rule[0] and rule[0] in (tmp_path / "ev" / "comparison.md").read_text()

    with pytest.raises(ValueError, match="is the evaluated file"):
        one = sorted({t.meta["object"] for t in load_dataset(AVERTA)})[:1]
        evaluate(ck, AVERTA, tmp_path / "bad1", exclude_objects=one, calibrate_on=AVERTA)
    with pytest.raises(ValueError, match=r"\[0, 100\), got nan"):
        evaluate(ck, AVERTA, tmp_path / "bad2", calibrate_on=AVERTA, max_false_triggers=float("nan"))
    with pytest.raises(ValueError, match="layout"):
        evaluate(ck, AVERTA, tmp_path / "bad3", calibrate_on=ARAPI)
    classifier = tmp_path / "clf"
    _train("classifier", classifier, data=ARAPI)
    with pytest.raises(ValueError, match="recurrent network"):
        evaluate(classifier, ARAPI, tmp_path / "bad4", calibrate_on=ARAPI)
    with pytest.raises(SystemExit) as exc:
        cli_main(["predictor", "evaluate", "--model", str(ck), "--data", str(AVERTA), "--out", str(tmp_path / "bad5"),
                  "--calibrate-on", str(AVERTA), "--max-false-triggers", "100"])  # fmt: skip
    assert exc.value.code == 2 and "max_false_triggers" in capsys.readouterr().err
    _nothing_written(tmp_path, tmp_path / "bad5")


def test_stream_training_weighs_trials_as_lead_and_is_tested_on_lead_segments(tmp_path):
    config = _train("gru", tmp_path / "ck", segment_mode="stream")
    assert config["split"]["segment_mode"] == "stream"
    stream = data_view(load_dataset(AVERTA), "gru", 1, 0, segment_mode="stream")
    lead = data_view(load_dataset(AVERTA), "gru", 1, 0, segment_mode="lead")
    assert lead.weight is None and len(stream.x) > len(lead.x)
    for name in ("train", "val"):
        assert config["split"]["sizes"][name] == len(stream.positions[name])
        assert stream.weight[stream.positions[name]].sum() == pytest.approx(len(lead.positions[name]))
    result = evaluate(tmp_path / "ck", AVERTA, tmp_path / "ev")
    assert result["n_items"] == len(lead.positions["test"])  # lead's test segments, not the extra windows
