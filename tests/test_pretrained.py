"""The shipped predictors: every name loads from the package, checked and strict."""

from __future__ import annotations

import json
import pathlib
import shutil

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("safetensors")

from softgrasp_gym.datasets.storage import load_dataset  # noqa: E402
from safetensors.torch import load_file, save_file  # noqa: E402

from softgrasp_gym.predictor import PRETRAINED, OnlinePredictor, load, load_pretrained, pretrained, pretrained_dir, save  # noqa: E402
from softgrasp_gym.predictor.checkpoint import SHA256, WEIGHTS, _sha256  # noqa: E402
from softgrasp_gym.predictor.evaluate import online_figures  # noqa: E402

DATA = pathlib.Path(__file__).parent / "data"
CARD = pathlib.Path(__file__).parents[1] / "softgrasp_gym" / "predictor" / "weights" / "MODEL_CARD.md"


@pytest.mark.parametrize("name", sorted(PRETRAINED))
def test_every_pretrained_model_loads_and_matches_its_name(name):
    model, config = load_pretrained(name)
    # softhand-averta17-gru1; softhand-averta17-v1-gru1 (physics v1); softhand-averta17-v3-stream-gru1 (whole streams)
    hand, layout, *physics, net = name.split("-")
    assert physics in ([], ["v1"], ["v2"], ["v3"], ["v3", "stream"]), name
    if net.startswith("gru"):
        assert config["split"]["segment_mode"] == ("stream" if "stream" in physics else "lead"), name
    assert config["layout"] == layout and config["sample_rate"] == 70.0 and not model.training
    assert config["arch"] == ("gru" if net.startswith("gru") else net)
    if net.startswith("gru"):
        assert config["delta"] == int(net[3:]) and model.classes == ("success", "central", "lateral")
        assert config["dataset"]["protocol"] == "averta2021"
    else:
        assert config["dataset"]["protocol"] == "arapi2020"
    assert (pretrained_dir(name) / WEIGHTS).stat().st_size < 8_000_000
    assert name in CARD.read_text()


def test_unknown_name_and_tampered_copy_raise(tmp_path):
    with pytest.raises(ValueError, match="unknown pretrained predictor 'softhand-nope'"):
        load_pretrained("softhand-nope")
    copy = tmp_path / "gru"
    shutil.copytree(pretrained_dir("softhand-averta17-gru1"), copy)
    data = bytearray((copy / WEIGHTS).read_bytes())
    data[-1] ^= 0xFF
    (copy / WEIGHTS).write_bytes(bytes(data))
    with pytest.raises(ValueError, match="sha256 mismatch"):
        load(copy)
    (copy / WEIGHTS).write_bytes(bytes(data[: len(data) // 2]))
    (copy / SHA256).write_text("0" * 64 + "  model.safetensors\n")
    with pytest.raises(ValueError, match="sha256 mismatch"):
        load(copy)


def test_shipped_hashes_are_recorded_in_the_code():
    assert set(pretrained.PRETRAINED_SHA256) == set(PRETRAINED)
    for name, digest in pretrained.PRETRAINED_SHA256.items():
        assert _sha256((pretrained_dir(name) / WEIGHTS).read_bytes()) == digest, name


def _rewrite(directory: pathlib.Path, edit) -> None:
    """Edit the weights of a checkpoint copy and regenerate its .sha256, as an attacker would."""
    tensors = load_file(directory / WEIGHTS)
    edit(tensors)
    save_file(tensors, directory / WEIGHTS, metadata={"format": "pt"})
    (directory / SHA256).write_text(f"{_sha256((directory / WEIGHTS).read_bytes())}  {WEIGHTS}\n")


def test_altered_weights_with_a_regenerated_sha256_are_refused_under_a_shipped_name(tmp_path, monkeypatch):
    name = "softhand-averta17-gru1"
    copy = tmp_path / name
    shutil.copytree(pretrained_dir(name), copy)
    load(copy)  # an exact copy loads under the shipped name

    def scale(tensors):
        tensors["head.weight"] = tensors["head.weight"] * 2

    _rewrite(copy, scale)
    with pytest.raises(ValueError, match=f"the shipped predictor '{name}' has {pretrained.PRETRAINED_SHA256[name]}"):
        load(copy)  # a directory named like the shipped predictor (e.g. --predictor-observation DIR)
    monkeypatch.setattr(pretrained, "pretrained_dir", lambda _: copy)  # a tampered installed package
    with pytest.raises(ValueError, match="expected " + pretrained.PRETRAINED_SHA256[name]):
        load_pretrained(name)
    monkeypatch.undo()
    renamed = tmp_path / "my-gru"
    copy.rename(renamed)
    model, _ = load(renamed)  # under its own name, a consistent checkpoint is the user's model
    assert torch.equal(model.head.weight, 2 * load_pretrained(name)[0].head.weight)


@pytest.mark.parametrize("value", [float("nan"), float("inf")])
def test_non_finite_weights_are_refused(tmp_path, value):
    copy = tmp_path / "my-gru"
    shutil.copytree(pretrained_dir("softhand-averta17-gru1"), copy)

    def poison(tensors):
        key = sorted(k for k in tensors if not k.startswith("norm"))[0]
        tensors[key] = tensors[key].clone()
        tensors[key].view(-1)[0] = value

    _rewrite(copy, poison)
    with pytest.raises(ValueError, match=r"non-finite \(NaN or infinite\) values in \['"):
        load(copy)
    model, config = load_pretrained("softhand-averta17-gru1")
    with torch.no_grad():
        next(model.parameters()).view(-1)[0] = value
    with pytest.raises(ValueError, match="non-finite"):
        save(model, config, tmp_path / "diverged")
    assert not (tmp_path / "diverged").exists()


def test_shipped_gru_streams_like_its_windowed_reference():
    """The >= 99 % agreement target, on the committed sample trials. The Delta = 3 s GRU
    misses it (95.6 % on the test file, see the model card): its state outlives the
    140-sample window, so it is not checked here."""
    dataset = load_dataset(DATA / "sample_averta2021.h5")
    for delta in (1, 2):
        model, config = load_pretrained(f"softhand-averta17-gru{delta}")
        figures = online_figures(model, config, list(dataset))
        assert figures["streaming_agreement_pct"] >= 99.0, figures


def test_shipped_gru_rejects_a_glove_with_another_layout():
    model, config = load_pretrained("softhand-averta17-gru1")
    online = OnlinePredictor(model, 2, config=config)
    with pytest.raises(ValueError, match="17 IMUs"):
        online.push(np.zeros((2, 16, 6), np.float32))
    with pytest.raises(ValueError, match="finite"):
        online.push(np.full((2, 17, 6), np.nan, np.float32))
    with pytest.raises(ValueError, match="sample_rate"):
        OnlinePredictor(model, 2, config=config, sample_rate=100.0)
    assert json.loads((pretrained_dir("softhand-averta17-gru1") / "config.json").read_text()) == config
