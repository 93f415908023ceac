"""Action-primitive recognisers (predictor/primitive_recogniser.py), their evaluation and the
shipped networks."""

from __future__ import annotations

import json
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
    SHIPPED_FRAMES,
    SHIPPED_GATE,
    FramePrimitiveLSTM,
    PrimitiveLSTM,
    Standardiser,
    bootstrap_accuracies,
    class_weights,
    episode_confusions,
    interval,
    load_recogniser,
    load_shipped,
    majority_class,
    normalised_accuracy,
    predict_frames,
    predict_lstm,
    predict_time_lookup,
    save_recogniser,
    time_lookup,
    train_frames,
    train_lstm,
    train_svm,
)


@pytest.fixture(autouse=True)
def one_thread():
    """Train as the script does, on one thread (two threads on a shared, loaded machine ran
    these tests ~50x slower)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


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


def test_the_shipped_phase_gate_reads_the_averta17_glove_and_closure():
    model, norm, config = load_shipped(name=SHIPPED_GATE)
    assert (config["inputs"], config["imu_layout"], config["n_inputs"]) == ("glove+closure", "averta17", 17 * 6 + 1)
    assert isinstance(model, PrimitiveLSTM) and len(model.layers) == 3 and model.head.out_features == len(PRIMITIVES)
    drawn = [draw_episode(s, "test") for s in np.random.SeedSequence(config["test_root_seed"]).spawn(12)]
    first = {e["script"]: e for e in reversed(drawn)}  # the first test episode of each script
    episodes = [run_episode(first[name], imu_layout="averta17") for name in sorted(first)]
    y = np.concatenate([e["label"] for e in episodes])
    predicted = np.concatenate(predict_lstm(model, norm, [features(e, "glove+closure") for e in episodes]))
    assert normalised_accuracy(y, predicted)[0] > 0.6  # 0.81 measured
    with pytest.raises(ValueError, match="unknown shipped"):
        load_shipped(name="softhand-rbo-primitive-lstm")


def test_the_shipped_frame_recogniser_reads_rendered_frames():
    model, norm, config = load_shipped(name=SHIPPED_FRAMES)
    assert isinstance(model, FramePrimitiveLSTM) and config["kind"] == "frames" and config["frame_size"] == [48, 48]
    assert norm.mean.shape == (48, 48, 3) and [layer.hidden_size for layer in model.lstm.layers] == [256, 256, 128]
    drawn = [draw_episode(s, "test") for s in np.random.SeedSequence(config["test_root_seed"]).spawn(12)]
    push = next(e for e in drawn if e["script"] == "push")  # the first test push
    episode = run_episode(push, frames=True, max_steps=300)  # rest, approach, slide
    (predicted,) = predict_frames(model, norm, [episode["frame"]], config["stride"])
    assert predicted.shape == episode["label"].shape
    assert np.mean(predicted == episode["label"]) > 0.8  # 0.90 measured (it misses the rest)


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


SMALL = (32, 32, 16)  # LSTM sizes of the quick frame tests


def toy_frames(seed: int, n: int = 3, length: int = 48, size: int = 16):
    """Frame sequences of 8-sample runs of each label: a bright square whose row is the label."""
    rng = np.random.default_rng(seed)
    frames, ys = [], []
    for _ in range(n):
        y = (np.arange(length) // 8 % len(PRIMITIVES)).astype(np.int64)
        f = rng.integers(0, 60, size=(length, size, size, 3), dtype=np.uint8)
        for t, label in enumerate(y):
            f[t, 2 * label : 2 * label + 3, 4:12] = 250
        frames.append(f)
        ys.append(y)
    return frames, ys


def test_the_frame_model_encodes_each_frame_under_the_papers_lstm():
    torch.manual_seed(0)
    model = FramePrimitiveLSTM((48, 48))
    assert [layer.hidden_size for layer in model.lstm.layers] == [256, 256, 128]
    assert model.encoder(torch.zeros(5, 3, 48, 48)).shape == (5, 128)
    x = torch.randn(2, 9, 48, 48, 3)
    later = x.clone()
    later[:, 6:] = torch.randn(2, 3, 48, 48, 3)
    with torch.no_grad():
        a, b = model(x), model(later)
    assert a.shape == (2, 9, len(PRIMITIVES))
    torch.testing.assert_close(a[:, :6], b[:, :6])  # causal
    assert not torch.allclose(a[:, 6:], b[:, 6:])
    with torch.no_grad():  # each sequence of the batch is its own
        torch.testing.assert_close(model(x[1:]), a[1:], atol=1e-5, rtol=0)


def test_frame_training_is_seeded_learns_and_round_trips_through_float16_safetensors(tmp_path):
    frames, ys = toy_frames(0)
    model, norm, history = train_frames(frames, ys, seed=1, stride=2, epochs=15, batch=1, lr=3e-3, hidden=SMALL)
    _, _, again = train_frames(frames, ys, seed=1, stride=2, epochs=2, batch=1, lr=3e-3, hidden=SMALL)
    assert again == history[:2] and history[-1] < 0.5 * history[0]
    assert norm.mean.shape == (16, 16, 3) and norm.std.min() >= 16.0  # a mean image, the floor
    predicted = predict_frames(model, norm, frames, stride=2)
    assert [len(p) for p in predicted] == [48, 48, 48]
    assert all(np.array_equal(p[0::2], p[1::2]) for p in predicted)  # held to the next frame
    assert normalised_accuracy(np.concatenate(ys), np.concatenate(predicted))[0] > 0.8
    digest = save_recogniser(tmp_path, model, norm, {"hidden": list(SMALL), "stride": 2, "inputs": "frames"})
    loaded, loaded_norm, config = load_recogniser(tmp_path)
    assert isinstance(loaded, FramePrimitiveLSTM) and config["sha256"] == digest
    assert config["kind"] == "frames" and config["frame_size"] == [16, 16] and config["stride"] == 2
    np.testing.assert_array_equal(loaded_norm.std, norm.std)
    x = torch.from_numpy(norm(frames[0][::2]))[None]
    with torch.no_grad():
        torch.testing.assert_close(loaded(x), model(x), atol=0.05, rtol=0.0)  # float16 weights
    loaded_predictions = predict_frames(loaded, loaded_norm, frames, stride=2)
    agree = np.mean(np.concatenate(loaded_predictions) == np.concatenate(predicted))
    assert agree > 0.97
    with pytest.raises(ValueError, match="uint8"):
        train_frames([f.astype(np.float32) for f in frames], ys, seed=0)
    with pytest.raises(ValueError, match="stride"):
        train_frames(frames, ys, seed=0, stride=0)


def test_the_config_records_inputs_and_layout_and_old_configs_read_as_the_defaults(tmp_path):
    model = PrimitiveLSTM(4, (8, 8, 8))
    norm = Standardiser(np.zeros(4, np.float32), np.ones(4, np.float32))
    save_recogniser(tmp_path, model, norm, {"n_inputs": 4, "hidden": [8, 8, 8], "inputs": "glove+closure",
                                            "imu_layout": "averta17"})  # fmt: skip
    config = json.loads((tmp_path / "config.json").read_text())
    assert (config["kind"], config["inputs"], config["imu_layout"]) == ("glove", "glove+closure", "averta17")
    old = {k: v for k, v in config.items() if k not in ("kind", "inputs", "imu_layout")}  # as shipped before
    (tmp_path / "config.json").write_text(json.dumps(old))
    loaded, _, config = load_recogniser(tmp_path)
    assert isinstance(loaded, PrimitiveLSTM) and (config["kind"], config["inputs"], config["imu_layout"]) == (
        "glove", "glove+proprio", "arapi16")
    (tmp_path / "config.json").write_text(json.dumps({**old, "kind": "video"}))
    with pytest.raises(ValueError, match="kind"):
        load_recogniser(tmp_path)


def test_episode_bootstrap_intervals():
    rng = np.random.default_rng(0)

    def episodes(n):
        ys = [rng.integers(0, 4, size=50) for _ in range(n)]
        return ys, [np.where(rng.random(50) < 0.7, y, rng.integers(0, 4, size=50)) for y in ys]

    ys, ps = episodes(40)
    counts = episode_confusions(ys, ps)
    assert counts.shape == (40, 6, 6) and counts.sum() == 40 * 50
    point = normalised_accuracy(np.concatenate(ys), np.concatenate(ps))[0]
    boots = bootstrap_accuracies({"a": counts, "b": counts, "perfect": episode_confusions(ys, ys)}, 500, seed=1)
    low, high = interval(boots["a"])
    assert low < point < high and high - low < 0.15
    assert np.array_equal(boots["a"], boots["b"]) and (boots["perfect"] == 1.0).all()  # paired resamples
    assert np.array_equal(boots["a"], bootstrap_accuracies({"a": counts}, 500, seed=1)["a"])
    assert not np.array_equal(boots["a"], bootstrap_accuracies({"a": counts}, 500, seed=2)["a"])
    same = episode_confusions([ys[0]] * 10, [ps[0]] * 10)  # identical episodes: no spread
    assert interval(bootstrap_accuracies({"s": same}, 200)["s"]) == pytest.approx(
        (normalised_accuracy(ys[0], ps[0])[0],) * 2)
    more = episode_confusions(*episodes(400))
    wide = np.subtract(*interval(boots["a"])[::-1])
    narrow = np.subtract(*interval(bootstrap_accuracies({"m": more}, 500)["m"])[::-1])
    assert narrow < 0.6 * wide  # ten times the episodes: about a third of the width
    with pytest.raises(ValueError):
        bootstrap_accuracies({"a": counts, "short": counts[:-1]})
    with pytest.raises(ValueError):
        episode_confusions(ys, ps[:-1])
    with pytest.raises(ValueError):
        interval(boots["a"], level=1.0)


def test_the_sensor_free_baselines():
    ys = [np.array([0, 1, 1, 2]), np.array([0, 1, 2]), np.array([0, 2, 2, 2, 3])]
    assert majority_class(ys) == 2
    table = time_lookup(ys)
    assert table.tolist() == [0, 1, 2, 2, 3]  # ties: the lowest index
    balanced = time_lookup(ys, balanced=True)
    assert balanced[1] == 1 and balanced[0] == 0  # 2 x approach outweighs 1 x close (6 close overall)
    predicted = predict_time_lookup(table, [2, 7])
    assert predicted[0].tolist() == [0, 1] and predicted[1].tolist() == [0, 1, 2, 2, 3, 3, 3]
    with pytest.raises(ValueError):
        time_lookup([])
