"""Failure predictors: networks, checkpoints, online inference (tiny models, random data)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("safetensors")

from safetensors.torch import save as st_save  # noqa: E402

from softgrasp_gym.predictor import (  # noqa: E402
    ARCHITECTURES,
    Classifier,
    GRUPredictor,
    IMUNet,
    OnlinePredictor,
    Predictor,
    RecurrentNet,
    load,
    normalization_from_data,
    save,
)
from softgrasp_gym.predictor import checkpoint as ckpt  # noqa: E402
from softgrasp_gym.sensors.imu import LAYOUTS  # noqa: E402

LAYOUT_IDS = sorted(LAYOUTS)


@pytest.fixture(autouse=True, scope="module")
def _one_torch_thread():
    """Tiny models run fastest on one thread; on a loaded machine intra-op threads contend
    (seen: a 4 x 30-step LSTM taking 1.8 s with 2 threads vs 0.5 ms with 1)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def tiny(arch: str, n_imu: int, seed: int = 0, delta: int = 2) -> IMUNet:
    torch.manual_seed(seed)
    if arch == "classifier":
        model = Classifier(n_imu, conv_channels=(4, 6, 6), fc=16, time_bins=4)
    elif arch == "predictor":
        model = Predictor(n_imu, conv_channels=4, hidden=8)
    else:
        model = GRUPredictor(delta, n_imu, hidden=8)
    return model.eval()


def rand_x(batch: int, t: int, n_imu: int, seed: int = 0) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    return torch.randn(batch, t, n_imu, 6, generator=g)


# -- networks -----------------------------------------------------------------------------
def test_import_softgrasp_gym_does_not_import_torch():
    code = "import sys, softgrasp_gym; assert 'torch' not in sys.modules, 'torch imported'"
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize("layout", LAYOUT_IDS)
def test_paper_sized_shapes_follow_the_layout(layout):
    n_imu = LAYOUTS[layout]
    c = n_imu * 6
    torch.manual_seed(0)
    clf, pred = Classifier(n_imu).eval(), Predictor(n_imu).eval()
    for t in (1, 9, 140):
        x = rand_x(2, t, n_imu)
        assert clf(x).shape == (2, 2)
        assert pred(x).shape == (2, t, 2)
    assert clf.features[0].kernel_size == (11, 11) and clf.features[0].stride == (4, 4)
    assert [m.out_channels for m in clf.features if isinstance(m, torch.nn.Conv2d)] == [64, 96, 96]
    assert clf.rows == {78: 3, 96: 3, 102: 4}[c]  # the map height after the three pools
    assert clf.head[1].in_features == 96 * clf.rows * 8 and clf.head[3].out_features == 512
    assert pred.lstm.input_size == 64 * (c - 9) and pred.lstm.hidden_size == 128 and pred.lstm.num_layers == 2
    assert pred.drop.p == 0.5
    for delta, (layers, hidden, p) in {1: (2, 64, 0.3), 2: (1, 128, 0.5), 3: (2, 64, 0.3)}.items():
        gru = GRUPredictor(delta, n_imu).eval()
        assert (gru.gru.input_size, gru.gru.num_layers, gru.gru.hidden_size, gru.drop.p) == (c, layers, hidden, p)
        out = gru(rand_x(3, 20, n_imu))
        assert out.shape == (3, 20, 3)
        assert torch.equal(gru.sequence_logits(rand_x(3, 20, n_imu)), out[:, -1])
        assert gru.classes == ("success", "central", "lateral")


@pytest.mark.parametrize("arch", sorted(ARCHITECTURES))
def test_wrong_input_shape_raises(arch):
    model = tiny(arch, 16)
    with pytest.raises(ValueError, match=r"\(batch, T, 16, 6\)"):
        model(rand_x(2, 10, 17))
    with pytest.raises(ValueError, match="expected input"):
        model(torch.zeros(10, 16, 6))


def test_bad_hparams_raise():
    with pytest.raises(ValueError, match=r"delta must be one of \[1, 2, 3\]"):
        GRUPredictor(4, 17)
    with pytest.raises(ValueError, match="n_imu"):
        Predictor(0)
    with pytest.raises(ValueError, match="dropout"):
        Classifier(16, dropout=1.5)


@pytest.mark.parametrize("arch", ["predictor", "gru"])
@pytest.mark.parametrize("layout", LAYOUT_IDS)
def test_recurrent_networks_are_causal(arch, layout):
    n_imu = LAYOUTS[layout]
    model = tiny(arch, n_imu)
    x = rand_x(3, 40, n_imu, seed=1)
    ref = model(x)
    for t0 in (0, 1, 17, 39):
        y = x.clone()
        y[:, t0:] = torch.randn_like(y[:, t0:]) * 10
        out = model(y)
        assert torch.equal(out[:, :t0], ref[:, :t0])
        assert not torch.equal(out[:, t0:], ref[:, t0:])
    # carrying the state across calls equals one call on the whole sequence
    a, state = model.forward_stateful(x[:, :13])
    b, _ = model.forward_stateful(x[:, 13:], state)
    torch.testing.assert_close(torch.cat([a, b], 1), ref, rtol=1e-5, atol=1e-6)


def test_normalisation_buffers():
    model = tiny("gru", 17)
    x = rand_x(2, 12, 17) * 3 + 1
    mean, std = normalization_from_data(x.numpy())
    assert mean.shape == std.shape == (17, 6)
    z = (x - torch.as_tensor(mean, dtype=torch.float32)) / torch.as_tensor(std, dtype=torch.float32)
    ref = model(z)
    model.set_normalization(mean, std)
    torch.testing.assert_close(model(x), ref)
    assert set(model.state_dict()) >= {"norm_mean", "norm_std"}
    with pytest.raises(ValueError, match="> 0"):
        model.set_normalization(mean, np.zeros((17, 6)))
    with pytest.raises(ValueError, match="102 values"):
        model.set_normalization(np.zeros(96), np.ones(96))


# -- checkpoints --------------------------------------------------------------------------
def _with_norm(model: IMUNet, seed: int = 3) -> IMUNet:
    rng = np.random.default_rng(seed)
    model.set_normalization(rng.normal(size=model.sample_shape), rng.uniform(0.5, 2, size=model.sample_shape))
    return model


@pytest.mark.parametrize("arch", sorted(ARCHITECTURES))
@pytest.mark.parametrize("layout", LAYOUT_IDS)
def test_checkpoint_round_trip_is_bit_identical(tmp_path, arch, layout, monkeypatch):
    n_imu = LAYOUTS[layout]
    model = _with_norm(tiny(arch, n_imu, seed=5))
    extra = {"dataset_sha256": "ab" * 32, "metrics": {"val_acc": 0.5}, "window": 140}
    written = save(model, dict(extra, layout=layout), tmp_path)

    def no_pickle(*args, **kwargs):
        raise AssertionError("torch.load must never be used")

    monkeypatch.setattr(torch, "load", no_pickle)
    loaded, config = load(tmp_path)
    x = rand_x(2, 30, n_imu, seed=2)
    assert torch.equal(loaded(x), model(x))
    assert not loaded.training
    assert config == written == json.loads((tmp_path / "config.json").read_text())
    assert config["arch"] == arch and config["layout"] == layout and config["n_imu"] == n_imu
    assert config["sample_rate"] == 70.0 and config["classes"] == list(model.classes)
    assert config["delta"] == (2 if arch == "gru" else None)
    assert np.array_equal(np.float32(config["normalisation"]["std"]), model.norm_std.numpy())
    assert {k: config[k] for k in extra} == extra
    sha, name = (tmp_path / "model.safetensors.sha256").read_text().split()
    assert name == "model.safetensors" and len(sha) == 64


@pytest.fixture
def saved(tmp_path):
    model = tiny("gru", 17)
    save(model, {"layout": "averta17"}, tmp_path)
    return tmp_path, model


def _rewrite_weights(directory, tensors):
    data = st_save(tensors)
    (directory / "model.safetensors").write_bytes(data)
    (directory / "model.safetensors.sha256").write_text(f"{ckpt._sha256(data)}  model.safetensors\n")


def _edit_config(directory, **changes):
    path = directory / "config.json"
    config = json.loads(path.read_text())
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(config.get(key), dict):
            config[key].update(value)
        else:
            config[key] = value
    path.write_text(json.dumps(config))


def test_tampered_or_truncated_weights_raise(saved):
    directory, _ = saved
    path = directory / "model.safetensors"
    data = bytearray(path.read_bytes())
    data[-5] ^= 0x01
    path.write_bytes(bytes(data))
    with pytest.raises(ValueError, match="sha256 mismatch"):
        load(directory)
    path.write_bytes(bytes(data[: len(data) // 2]))
    with pytest.raises(ValueError, match="truncated or was modified"):
        load(directory)
    (directory / "model.safetensors.sha256").unlink()
    with pytest.raises(ValueError, match="missing model.safetensors.sha256"):
        load(directory)


def test_unknown_architecture_raises(saved):
    directory, _ = saved
    _edit_config(directory, arch="transformer")
    with pytest.raises(ValueError, match=r"unknown architecture 'transformer'; expected one of \['classifier', 'gru', 'predictor'\]"):
        load(directory)


def test_shape_mismatch_raises(saved):
    directory, _ = saved
    _edit_config(directory, hparams={"hidden": 16})
    with pytest.raises(ValueError, match=r"gru.weight_ih_l0: expected \(48, 102\)"):
        load(directory)


def test_missing_and_unexpected_keys_raise(saved):
    directory, model = saved
    tensors = {k: v.clone() for k, v in model.state_dict().items()}
    del tensors["head.bias"]
    tensors["extra.weight"] = torch.zeros(2)
    _rewrite_weights(directory, tensors)
    with pytest.raises(ValueError, match=r"missing \['head.bias'\], unexpected \['extra.weight'\]"):
        load(directory)


def test_inconsistent_configs_raise(saved, tmp_path_factory):
    directory, model = saved
    with pytest.raises(ValueError, match="layout 'arapi16' has 16 IMUs"):
        save(model, {"layout": "arapi16"}, tmp_path_factory.mktemp("x"))
    with pytest.raises(ValueError, match="contradicts the model"):
        save(model, {"arch": "predictor"}, tmp_path_factory.mktemp("y"))
    _edit_config(directory, normalisation={"mean": [[1.0] * 6] * 17})
    with pytest.raises(ValueError, match="normalisation"):
        load(directory)
    _edit_config(directory, layout="unknown_glove")
    with pytest.raises(ValueError, match="unknown layout"):
        load(directory)


# -- online inference ---------------------------------------------------------------------
class Scripted(RecurrentNet):
    """Decides, at each step, the class written in channel 0 of IMU 0 of that sample."""

    ARCH = "scripted"

    def __init__(self, n_imu=16, classes=("success", "central", "lateral")):
        super().__init__(n_imu, classes)

    def hparams(self):
        return {}

    def zero_state(self, batch):
        return (torch.zeros(1, batch, 1),)

    def forward_stateful(self, x, state=None):
        cls = self.normalize(x)[..., 0].round().long().clamp(0, self.n_classes - 1)
        state = self.zero_state(x.shape[0]) if state is None else state
        return torch.nn.functional.one_hot(cls, self.n_classes).float() * 10, state


def _samples(classes, n_imu=16):
    x = np.zeros((len(classes), n_imu, 6), dtype=np.float32)
    x[:, 0, 0] = classes
    return x


@pytest.mark.parametrize("mode", ["windowed", "streaming"])
def test_trigger_needs_k_same_slip_decisions_in_a_row(mode):
    online = OnlinePredictor(Scripted(), 1, mode=mode, window=28)
    assert online.hop == 14
    # decision classes at successive 5 Hz ticks: (central x4, lateral, central x5, success, ...)
    ticks = [1, 1, 1, 1, 2, 1, 1, 1, 1, 1, 1, 0, 2, 2, 2, 2, 2]
    log = []
    for c in ticks:
        for i in range(14):
            d = online.push(_samples([c if i == 13 else 0]))
            assert d.decided[0] == (i == 13)
        log.append((int(d.pred[0]), int(d.run[0]), bool(d.trigger[0]), int(d.trigger_class[0])))
    assert [r for _, r, _, _ in log] == [1, 2, 3, 4, 1, 1, 2, 3, 4, 5, 6, 0, 1, 2, 3, 4, 5]
    assert [i for i, (_, _, t, _) in enumerate(log) if t] == [9, 16]  # once per run, at the k-th
    assert log[-1][3] == 1  # latched class of the first trigger
    online.reset([0])
    d = online.push(_samples([1]))
    assert not d.triggered[0] and d.pred[0] == -1 and d.trigger_class[0] == -1


class Probabilities(Scripted):
    """Decides with the class probabilities written in channels 0-2 of IMU 0 of each sample."""

    def forward_stateful(self, x, state=None):
        state = self.zero_state(x.shape[0]) if state is None else state
        return torch.log(self.normalize(x)[..., :3]), state


def test_a_confidence_threshold_counts_only_confident_slip_decisions_as_the_offline_rule():
    from softgrasp_gym.predictor.evaluate import first_triggers

    n_envs, n_ticks, hop = 8, 30, 14
    decisions = np.random.default_rng(0).dirichlet([1.0, 1.0, 1.0], size=(n_ticks, n_envs)).astype(np.float32)
    firsts = {}
    for confidence in (0.0, 0.5):
        online = OnlinePredictor(Probabilities(), n_envs, window=hop, k=3, confidence=confidence)
        first, seen = np.full(n_envs, -1), []
        for tick in range(n_ticks):
            x = np.full((n_envs, 16, 6), 1.0 / 3.0, dtype=np.float32)
            x[:, 0, :3] = decisions[tick]
            for i in range(hop):
                d = online.push(x)
            seen.append(d.probs)
            first[d.trigger & (first < 0)] = tick * hop + hop - 1
        ticks = np.arange(n_ticks) * hop + hop - 1
        expected, _ = first_triggers(np.array(seen), ticks, success=0, k=3, confidence=confidence)
        assert first.tolist() == expected.tolist(), confidence
        firsts[confidence] = first
    assert (firsts[0.0] >= 0).sum() > (firsts[0.5] >= 0).sum() > 0  # the threshold holds some triggers back
    for bad in (1.0, -0.1, float("nan"), True):
        with pytest.raises(ValueError, match=r"confidence must be a number in \[0, 1\)"):
            OnlinePredictor(Scripted(), 1, window=14, confidence=bad)


def test_rate_and_k_are_configurable():
    online = OnlinePredictor(Scripted(), 1, window=10, inference_rate=10.0, k=2)
    assert online.hop == 7
    decided = [bool(online.push(_samples([2])).decided[0]) for _ in range(21)]
    assert [i for i, d in enumerate(decided) if d] == [6, 13, 20]
    assert online.push(_samples([2])).triggered[0]
    with pytest.raises(ValueError, match="whole number of samples"):
        OnlinePredictor(Scripted(), 1, window=10, inference_rate=3.0)


def test_online_bad_input_raises(tmp_path):
    online = OnlinePredictor(Scripted(16), 3, window=8)
    x = _samples([0, 0, 0])
    x[1, 2, 3] = np.nan
    with pytest.raises(ValueError, match=r"finite.*envs \[1\]"):
        online.push(x)
    x[1, 2, 3] = np.inf
    with pytest.raises(ValueError, match="finite"):
        online.push(x)
    with pytest.raises(ValueError, match=r"\(3, 16, 6\).*got \(3, 17, 6\)"):
        online.push(np.zeros((3, 17, 6)))
    with pytest.raises(ValueError, match=r"\(3, 16, 6\)"):
        online.push(np.zeros((2, 16, 6)))
    with pytest.raises(ValueError, match="env_indices"):
        online.reset([3])
    gru = tiny("gru", 17)
    save(gru, {"layout": "averta17", "window": 20, "sample_rate": 100}, tmp_path)
    with pytest.raises(ValueError, match="trained at sample_rate 100.0 Hz.*streams at 70 Hz"):
        OnlinePredictor.from_checkpoint(tmp_path, 2)
    online = OnlinePredictor.from_checkpoint(tmp_path, 2, sample_rate=100, inference_rate=10)
    assert online.window == 20 and online.hop == 10
    with pytest.raises(ValueError, match="streaming needs a recurrent network"):
        OnlinePredictor(tiny("classifier", 16), 1, mode="streaming")
    with pytest.raises(ValueError, match="window"):
        OnlinePredictor(gru, 1)


def _stream(seed, n_envs, t, n_imu):
    return np.random.default_rng(seed).normal(size=(t, n_envs, n_imu, 6)).astype(np.float32)


@pytest.mark.parametrize("mode", ["windowed", "streaming"])
@pytest.mark.parametrize("arch", ["gru", "predictor", "classifier"])
def test_batched_equals_per_env(arch, mode):
    if mode == "streaming" and arch == "classifier":
        pytest.skip("the classifier has no streaming mode")
    n_envs, n_imu, t = 4, 16, 90
    model = tiny(arch, n_imu)
    x = _stream(0, n_envs, t, n_imu)
    resets = {20: [1], 47: [2, 3]}  # env resets mid-stream shift their 5 Hz phase
    batched = OnlinePredictor(model, n_envs, mode=mode, window=30, k=2)
    singles = [OnlinePredictor(model, 1, mode=mode, window=30, k=2) for _ in range(n_envs)]
    n_decided = 0
    for step in range(t):
        for env in resets.get(step, []):
            singles[env].reset()
        if step in resets:
            batched.reset(resets[step])
        d = batched.push(x[step])
        for env, single in enumerate(singles):
            s = single.push(x[step, env : env + 1])
            assert d.decided[env] == s.decided[0]
            assert d.pred[env] == s.pred[0] and d.run[env] == s.run[0] and d.trigger[env] == s.trigger[0]
            np.testing.assert_allclose(d.probs[env], s.probs[0], rtol=1e-4, atol=1e-6)
        n_decided += int(d.decided.sum())
    assert n_decided == 4 * 6


@pytest.mark.parametrize("arch", ["gru", "predictor"])
def test_streaming_state_equals_the_whole_sequence(arch):
    model = tiny(arch, 17, delta=1)
    x = _stream(1, 3, 50, 17)
    online = OnlinePredictor(model, 3, mode="streaming", window=25, inference_rate=70.0)
    probs = np.stack([online.push(x[i]).probs for i in range(50)], 1)  # (env, t, K)
    padded = torch.cat([torch.zeros(3, 25, 17, 6), torch.as_tensor(x).transpose(0, 1)], 1)
    with torch.no_grad():
        ref = torch.softmax(model(padded)[:, 25:], -1).numpy()
    np.testing.assert_allclose(probs, ref, rtol=1e-5, atol=1e-6)


def _drifting(seed, n_envs, t, n_imu=17):
    """A slowly drifting posture plus vibration, so that decisions are not white noise."""
    rng = np.random.default_rng(seed)
    drift = np.cumsum(rng.normal(scale=0.3, size=(t, n_envs, n_imu, 6)), axis=0)
    return (drift + rng.normal(scale=0.5, size=drift.shape)).astype(np.float32)


def test_streaming_agrees_with_the_windowed_reference():
    """Random paper-sized GRU (Delta = 2 s, 1 x 128), window >= sequence: >= 99% agreement."""
    torch.manual_seed(7)
    model = GRUPredictor(2, 17).eval()
    n_envs, t, window = 8, 140, 160
    x = _drifting(3, n_envs, t)
    kw = dict(window=window, inference_rate=70.0)  # decide at every step
    windowed = OnlinePredictor(model, n_envs, mode="windowed", **kw)
    streaming = OnlinePredictor(model, n_envs, mode="streaming", **kw)
    agree = []
    for i in range(t):
        a, b = windowed.push(x[i]), streaming.push(x[i])
        agree.append(a.pred == b.pred)
    agreement = np.mean(agree)
    assert agreement >= 0.99, agreement


def test_the_window_forgets_and_the_stream_does_not():
    torch.manual_seed(7)
    model = GRUPredictor(2, 17).eval()
    x = _drifting(5, 4, 70)
    kw = dict(window=30, inference_rate=70.0)
    windowed = OnlinePredictor(model, 4, mode="windowed", **kw)
    streaming = OnlinePredictor(model, 4, mode="streaming", **kw)
    diff = np.array([np.abs(windowed.push(x[i]).probs - streaming.push(x[i]).probs).max() for i in range(70)])
    assert diff[:20].max() < 1e-4  # same inputs, the zero prefix long enough to be forgotten
    assert diff[40:].max() > 1e-3  # the window has dropped samples the stream still remembers


def test_push_accepts_tensors_and_masks():
    online = OnlinePredictor(Scripted(16), 3, window=8, inference_rate=70.0)
    d = online.push(torch.as_tensor(_samples([0, 1, 2])))
    assert d.pred.tolist() == [0, 1, 2] and d.run.tolist() == [0, 1, 1]
    online.reset(np.array([False, True, False]))
    d = online.push(_samples([0, 1, 2]))
    assert d.run.tolist() == [0, 1, 2]
    online.reset()
    assert np.isnan(online.push(_samples([0, 0, 0])).probs).sum() == 0
    with pytest.raises(ValueError, match="real numbers"):
        online.push(np.full((3, 16, 6), "a"))


def test_trigger_rules_from_recorded_decisions():
    from softgrasp_gym.predictor.evaluate import first_triggers

    # 2 trials, classes (success, central, lateral); 6 decision ticks 14 samples apart
    ticks = np.arange(1, 7) * 14 - 1
    probs = np.zeros((6, 2, 3))
    probs[:, 0] = [0.1, 0.8, 0.1]  # trial 0: central, confidently, from the first tick
    probs[:, 1] = [0.2, 0.3, 0.5]  # trial 1: lateral, unconfidently
    probs[2, 1] = [0.9, 0.05, 0.05]  # ... with a success decision at tick 2
    first, cls = first_triggers(probs, ticks, success=0, k=3)
    assert first.tolist() == [ticks[2], ticks[5]] and cls.tolist() == [1, 2]
    first, cls = first_triggers(probs, ticks, success=0, k=3, confidence=0.6)
    assert first.tolist() == [ticks[2], -1] and cls.tolist() == [1, -1]
    allowed = np.zeros((2, ticks[-1] + 1), dtype=bool)
    allowed[:, ticks[1] :] = True
    allowed[0, ticks[3]] = False  # a decision that may not count breaks the run
    first, _ = first_triggers(probs, ticks, success=0, k=3, allowed=allowed)
    assert first.tolist() == [-1, ticks[5]]


def test_the_calibrated_threshold_is_the_lowest_that_meets_the_target(monkeypatch):
    from types import SimpleNamespace

    from softgrasp_gym.predictor import evaluate as ev

    # 4 successes falsely seen as central slips with confidence 0.6 / 0.75 / 0.9 / 0.97 at
    # every decision, and a failure; classes (success, central, lateral), k = 5
    confidence = np.array([0.6, 0.75, 0.9, 0.97, 0.99])
    probs = np.zeros((8, 5, 3))
    probs[:, :, 1] = confidence
    probs[:, :, 0] = 1 - confidence
    trials = [SimpleNamespace(class2=c) for c in ("success",) * 4 + ("failure",)]
    recorded = ev.Replay(probs.argmax(-1), probs, np.arange(8) * 14 + 13, np.zeros(5), np.zeros(5), 490)
    monkeypatch.setattr(ev, "replay", lambda *args, **kwargs: recorded)
    model = SimpleNamespace(classes=("success", "central", "lateral"))

    def calibrate(target):
        return ev.calibrate_confidence(model, {}, trials, "validation", target_pct=target)

    one_in_four = calibrate(25.0)  # only the 0.97 success may trigger: the first threshold above 0.9
    assert one_in_four["threshold"] == 0.91 and one_in_four["false_trigger_pct"] == 25.0 and one_in_four["reached"]
    assert one_in_four["n_trials"] == 5 and one_in_four["n_successes"] == 4
    rates = one_in_four["false_trigger_pct_by_threshold"]
    assert rates[0.6] == 100.0 and rates[0.61] == 75.0 and rates[0.76] == 50.0 and rates[0.9] == 50.0
    assert list(rates)[-1] == 0.91  # stops at the first that meets it
    assert calibrate(0.0)["threshold"] == 0.98
    assert calibrate(100.0)["threshold"] == 0.5
    probs[:, :4, 1], probs[:, :4, 0] = 1.0, 0.0  # certain on every success: no threshold of the grid helps
    never = calibrate(10.0)
    assert never["threshold"] == ev.CALIBRATION_GRID[-1] and never["false_trigger_pct"] == 100.0 and not never["reached"]
    with pytest.raises(ValueError, match="no success"):
        ev.calibrate_confidence(model, {}, trials[4:], "validation", target_pct=10.0)
