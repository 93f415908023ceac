"""Action-primitive recognisers (predictor/primitive_recogniser.py) and the shipped LSTM."""

from __future__ import annotations

import pathlib
import shutil

import numpy as np
import pytest
import torch

import softgrasp_gym
from softgrasp_gym.datasets.primitive_episodes import draw_episode, features, run_episode
from softgrasp_gym.physics.primitive_labels import PRIMITIVES
from softgrasp_gym.predictor.primitive_recogniser import (
    SHIPPED,
    PrimitiveLSTM,
    class_weights,
    load_recogniser,
    load_shipped,
    normalised_accuracy,
    predict_lstm,
    save_recogniser,
    train_lstm,
    train_svm,
)


def toy(seed: int, n: int = 3, length: int = 48):
    """Sequences of 8-sample runs of each label; the first input is the label, the rest noise."""
    rng = np.random.default_rng(seed)
    xs, ys = [], []
    for _ in range(n):
        y = (np.arange(length) // 8 % len(PRIMITIVES)).astype(np.int64)
        x = 0.1 * rng.normal(size=(length, 5)).astype(np.float32)
        x[:, 0] = y
        xs.append(x)
        ys.append(y)
    return xs, ys


def test_the_lstm_is_causal_and_sized_as_the_paper():
    torch.manual_seed(0)
    model = PrimitiveLSTM(7)
    assert [layer.hidden_size for layer in model.layers] == [256, 256, 128]
    x = torch.randn(1, 20, 7)
    later = x.clone()
    later[0, 12:] = torch.randn(8, 7)
    with torch.no_grad():
        a, b = model(x), model(later)
    assert a.shape == (1, 20, len(PRIMITIVES))
    torch.testing.assert_close(a[0, :12], b[0, :12])  # the past is not changed by the future
    assert not torch.allclose(a[0, 12:], b[0, 12:])


def test_normalised_accuracy_is_the_mean_recall_over_present_classes():
    y = np.array([0, 0, 0, 1, 2, 2])
    p = np.array([0, 0, 1, 1, 2, 0])
    mean, recalls, confusion = normalised_accuracy(y, p)
    assert recalls == {"rest": pytest.approx(2 / 3), "approach": 1.0, "close": 0.5}
    assert mean == pytest.approx((2 / 3 + 1.0 + 0.5) / 3)
    assert confusion[0, 1] == pytest.approx(1 / 3) and not confusion[3:].any()
    with pytest.raises(ValueError):
        normalised_accuracy(y, p[:-1])
    with pytest.raises(ValueError):
        normalised_accuracy(np.array([]), np.array([]))


def test_class_weights_balance_the_classes():
    w = class_weights([np.array([0, 0, 0, 1]), np.array([1, 2])])
    assert w[3:].tolist() == [0.0, 0.0, 0.0]
    assert w[0] * 3 == pytest.approx(w[1] * 2) == pytest.approx(w[2] * 1)
    assert w[:3].mean() == pytest.approx(1.0)


def test_training_is_seeded_learns_and_round_trips_through_safetensors(tmp_path):
    # 40 epochs: at 20 the accuracy depended on torch's thread count (0.76 with 1 thread, 0.81 with 2)
    xs, ys = toy(0)
    model, norm, history = train_lstm(xs, ys, seed=3, epochs=40, batch=1, lr=1e-2)
    again, _, history_again = train_lstm(xs, ys, seed=3, epochs=40, batch=1, lr=1e-2)
    assert history == history_again and history[-1] < 0.5 * history[0]
    for a, b in zip(model.state_dict().values(), again.state_dict().values()):
        torch.testing.assert_close(a, b)
    predicted = np.concatenate(predict_lstm(model, norm, xs))
    assert normalised_accuracy(np.concatenate(ys), predicted)[0] > 0.8
    digest = save_recogniser(tmp_path, model, norm, {"n_inputs": 5, "hidden": [256, 256, 128]})
    loaded, loaded_norm, config = load_recogniser(tmp_path)
    assert config["sha256"] == digest
    np.testing.assert_array_equal(loaded_norm.mean, norm.mean)
    x = torch.from_numpy(norm(xs[0]))[None]
    with torch.no_grad():
        torch.testing.assert_close(loaded(x), model(x), atol=0.05, rtol=0.0)  # float16 weights
    data = bytearray((tmp_path / "recogniser.safetensors").read_bytes())
    data[-1] ^= 1
    (tmp_path / "recogniser.safetensors").write_bytes(bytes(data))
    with pytest.raises(ValueError, match="sha256"):
        load_recogniser(tmp_path)


def test_bad_training_input_is_a_value_error():
    xs, ys = toy(1)
    with pytest.raises(ValueError):
        train_lstm(xs, ys[:-1], seed=0)
    with pytest.raises(ValueError):
        train_lstm([], [], seed=0)
    with pytest.raises(ValueError):
        train_lstm(xs, ys, seed=0, epochs=0)


def test_the_svm_baseline_fits_per_frame():
    xs, ys = toy(2)
    xs = [x[:, :1] + 0.1 * x[:, 1:2] for x in xs]  # the label, slightly blurred
    svm = train_svm(xs, ys, seed=0, max_frames=100)  # of 144
    x, y = np.concatenate(xs), np.concatenate(ys)
    assert len(svm[-1].support_) <= 100
    assert normalised_accuracy(y, svm.predict(x))[0] > 0.95


def test_the_shipped_lstm_recognises_unseen_objects(tmp_path):
    model, norm, config = load_shipped()
    assert config["n_inputs"] == 16 * 6 + 9 and config["primitives"] == list(PRIMITIVES)
    drawn = [draw_episode(s, "test") for s in np.random.SeedSequence(config["test_root_seed"]).spawn(12)]
    first = {e["script"]: e for e in reversed(drawn)}  # the first test episode of each script
    episodes = [run_episode(first[name]) for name in sorted(first)]
    y = np.concatenate([e["label"] for e in episodes])
    predicted = np.concatenate(predict_lstm(model, norm, [features(e) for e in episodes]))
    assert normalised_accuracy(y, predicted)[0] > 0.6


def test_altered_shipped_weights_with_a_regenerated_config_are_refused(tmp_path):
    copy = tmp_path / SHIPPED
    shutil.copytree(pathlib.Path(softgrasp_gym.__file__).parent / "predictor" / "weights" / SHIPPED, copy)
    model, norm, config = load_recogniser(copy)
    with torch.no_grad():
        model.head.bias += 1.0
    save_recogniser(copy, model, norm, {k: v for k, v in config.items() if k != "sha256"})
    load_recogniser(copy)  # consistent with its own config
    with pytest.raises(ValueError, match="not the shipped"):
        load_shipped(copy)
