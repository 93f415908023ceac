"""The recognised primitive in the observation and the phase gate of the predictor's trigger
(wrappers/recognised_primitive.py, OnlinePredictor.push(allowed=), the gated entries)."""

import gymnasium as gym
import numpy as np
import pytest
import torch

import softgrasp_gym  # noqa: F401
from softgrasp_gym.agents.training import ObservationSetup
from softgrasp_gym.physics.primitive_labels import PRIMITIVES
from softgrasp_gym.predictor import load
from softgrasp_gym.predictor.online import OnlinePredictor
from softgrasp_gym.predictor.primitive_recogniser import PrimitiveLSTM, Standardiser, save_recogniser
from softgrasp_gym.wrappers import FailurePredictorObservation, PhaseGate, RecognisedPrimitive
from softgrasp_gym.wrappers.recognised_primitive import StreamingRecogniser, primitive_times

AVERTA17_GLOVE = 17 * 6
HIDDEN = (8, 8, 8)


def _recogniser(path, inputs="glove", n_inputs=AVERTA17_GLOVE, imu_layout="averta17", always=None, seed=0):
    """A tiny recogniser directory: random weights, or one that always reads ``always``."""
    torch.manual_seed(seed)
    model = PrimitiveLSTM(n_inputs, HIDDEN)
    if always is not None:
        with torch.no_grad():
            model.head.weight.zero_()
            model.head.bias.zero_()
            model.head.bias[PRIMITIVES.index(always)] = 20.0
    norm = Standardiser(np.zeros(n_inputs, np.float32), np.full(n_inputs, 5.0, np.float32))
    config = {"n_inputs": n_inputs, "hidden": list(HIDDEN), "inputs": inputs, "imu_layout": imu_layout}
    save_recogniser(path, model, norm, config)
    return str(path)


@pytest.fixture(scope="module")
def random_recogniser(tmp_path_factory):
    return _recogniser(tmp_path_factory.mktemp("rec") / "random")


@pytest.fixture(scope="module")
def closed_recogniser(tmp_path_factory):
    return _recogniser(tmp_path_factory.mktemp("rec") / "close", always="close")


@pytest.fixture(scope="module")
def approach_recogniser(tmp_path_factory):
    return _recogniser(tmp_path_factory.mktemp("rec") / "approach", always="approach")


def _slip_hold(**options):
    return gym.make("softgrasp/SlipHold-v0", objects="cylinder_rough", **options)


def _play(env, seed=0, steps=None):
    obs, info = env.reset(seed=seed)
    rows = [(obs, info)]
    while steps is None or len(rows) <= steps:
        obs, _, terminated, truncated, info = env.step(np.zeros(env.action_space.shape, np.float32))
        rows.append((obs, info))
        if terminated or truncated:
            break
    return rows


def test_streaming_steps_equal_the_whole_sequence(random_recogniser):
    x = np.random.default_rng(0).normal(size=(3, 40, AVERTA17_GLOVE)).astype(np.float32) * 5
    stream = StreamingRecogniser(random_recogniser, 3)
    stepped = np.stack([stream.step(x[:, t]) for t in range(x.shape[1])], axis=1)
    np.testing.assert_allclose(stepped, stream.sequences(x), atol=1e-5)
    stream.reset([1])
    np.testing.assert_allclose(stream.step(x[:, 0])[1], stream.sequences(x[1:2, :1])[0, 0], atol=1e-5)
    with pytest.raises(ValueError, match=r"\(3, 102\)"):
        stream.step(x[:2, 0])
    with pytest.raises(ValueError, match="finite"):
        stream.step(np.full((3, AVERTA17_GLOVE), np.nan, np.float32))


def test_wrapper_adds_probabilities_and_a_dwell_clock(random_recogniser):
    env = RecognisedPrimitive(_slip_hold(), random_recogniser)
    rows = _play(env, steps=60)
    dt = env.unwrapped.dt
    probs = np.stack([o["primitive_probs"] for o, _ in rows])
    times = np.array([o["primitive_time"][0] for o, _ in rows])
    for obs, info in rows:
        assert env.observation_space.contains(obs)
        assert info["primitive"] == PRIMITIVES[int(np.argmax(obs["primitive_probs"]))]
    np.testing.assert_allclose(probs.sum(axis=1), 1.0, atol=1e-5)
    np.testing.assert_allclose(times, primitive_times(probs[None], dt)[0], atol=1e-5)
    assert times[0] == 0.0
    # the streamed probabilities are the recogniser's on the whole recorded sequence
    glove = np.stack([o["imu"][-1].reshape(-1) for o, _ in rows])[None]
    np.testing.assert_allclose(probs, StreamingRecogniser(random_recogniser).sequences(glove)[0], atol=1e-5)
    again = _play(env, steps=60)  # a reset restarts the recogniser
    np.testing.assert_allclose(np.stack([o["primitive_probs"] for o, _ in again]), probs, atol=1e-6)


def test_wrapper_refuses_a_recogniser_the_env_cannot_feed(tmp_path, random_recogniser):
    arapi = _recogniser(tmp_path / "arapi", n_inputs=16 * 6, imu_layout="arapi16")
    with pytest.raises(ValueError, match="takes 96 inputs"):
        RecognisedPrimitive(_slip_hold(), arapi)
    proprio = _recogniser(tmp_path / "proprio", inputs="glove+proprio", n_inputs=AVERTA17_GLOVE + 9)
    with pytest.raises(ValueError, match="wrist_pos"):
        RecognisedPrimitive(_slip_hold(), proprio)
    with pytest.raises(ValueError, match="one RecognisedPrimitive"):
        RecognisedPrimitive(RecognisedPrimitive(_slip_hold(), random_recogniser), random_recogniser)
    with pytest.raises(ValueError, match="neither a recogniser directory nor a shipped name"):
        RecognisedPrimitive(_slip_hold(), str(tmp_path / "missing"))


def test_phase_gate_rules():
    gate = PhaseGate(("close", "edge"), dwell=0.5)
    probs = np.eye(len(PRIMITIVES), dtype=np.float32)[[PRIMITIVES.index(p) for p in ("close", "close", "edge", "rest")]]
    np.testing.assert_array_equal(gate.allowed(probs, np.array([[0.5], [0.4], [2.0], [3.0]])), [True, False, True, False])
    for bad in ({"primitives": ()}, {"primitives": ("grip",)}, {"dwell": -1.0}, {"dwell": float("nan")}, {"dwell": 11.0}):
        with pytest.raises(ValueError):
            PhaseGate(**bad)


def test_online_predictor_counts_only_allowed_decisions(slip_net):
    model, config = load(slip_net)
    samples = np.zeros((2, 17, 6), np.float32)
    online = OnlinePredictor(model, 2, config=config)
    hop = online.hop
    fired = []
    for step in range(1, 12 * hop + 1):
        allowed = np.array([True, step > 3 * hop])  # env 1: the first 3 decisions may not count
        d = online.push(samples, allowed)
        fired.append(d.trigger.copy())
    first = [int(np.flatnonzero(np.array(fired)[:, i])[0]) + 1 for i in range(2)]
    assert first == [5 * hop, 8 * hop]
    with pytest.raises(ValueError, match=r"\(2,\) bool"):
        online.push(samples, np.array([1, 0]))


def _first_trigger(env, seed=0):
    for step, (_, info) in enumerate(_play(env, seed)):
        if info["predictor"]["triggered"]:
            return step
    return None


def test_gate_holds_the_trigger_off_until_the_phase_has_lasted(slip_net, closed_recogniser, approach_recogniser):
    hop = 14
    ungated = _first_trigger(FailurePredictorObservation(_slip_hold(), slip_net))
    closed = _first_trigger(FailurePredictorObservation(RecognisedPrimitive(_slip_hold(), closed_recogniser), slip_net,
                                                        gate=PhaseGate(dwell=1.0)))  # fmt: skip
    never = _first_trigger(FailurePredictorObservation(RecognisedPrimitive(_slip_hold(), approach_recogniser), slip_net,
                                                       gate=PhaseGate()))  # fmt: skip
    assert ungated == 5 * hop  # five slip decisions at 5 Hz
    assert closed == 70 + 4 * hop  # decisions count from 1 s (step 70, itself a tick) on
    assert never is None


def test_gate_needs_the_recognised_primitive(slip_net, closed_recogniser):
    with pytest.raises(ValueError, match="RecognisedPrimitive first"):
        FailurePredictorObservation(_slip_hold(), slip_net, gate=PhaseGate())
    with pytest.raises(ValueError, match="PhaseGate or None"):
        FailurePredictorObservation(RecognisedPrimitive(_slip_hold(), closed_recogniser), slip_net, gate="close")


def test_observation_setup_builds_the_gated_predictor(slip_net, closed_recogniser):
    with pytest.raises(ValueError, match="needs a predictor"):
        ObservationSetup(phase_gate=closed_recogniser)
    setup = ObservationSetup(imu_window=3, predictor=str(slip_net), phase_gate=closed_recogniser)
    env = setup.wrap(_slip_hold())
    obs, _ = env.reset(seed=0)
    assert {"primitive_probs", "primitive_time", "failure_trigger"} <= set(obs) and obs["imu"].shape[0] == 3
    venv = setup.make_vec("softgrasp/SlipHold-v0", 2, 0, {"objects": "cylinder_rough"})
    assert set(venv.observation_space.spaces) == set(env.observation_space.spaces)
    venv.reset()
    for _ in range(70 + 4 * 14):
        obs, *_ = venv.step(np.zeros((2, 3), np.float32))
    assert obs["failure_trigger"].ravel().tolist() == [1.0, 1.0]


def test_offline_phase_gate_matches_the_online_gate_rule(slip_net, closed_recogniser, approach_recogniser):
    from softgrasp_gym.datasets.storage import load_dataset
    from softgrasp_gym.predictor.evaluate import PHASE_GATE_RULE, online_figures, phase_gate_mask

    dataset = load_dataset("tests/data/sample_averta2021.h5")
    trials = [dataset.trial(i) for i in range(len(dataset))]
    model, config = load(slip_net)
    closed = phase_gate_mask(StreamingRecogniser(closed_recogniser), trials, 70.0)
    assert not closed[:, :70].any() and closed[:, 70:].all()
    assert not phase_gate_mask(StreamingRecogniser(approach_recogniser), trials, 70.0).any()
    figures = online_figures(model, config, trials, recogniser=StreamingRecogniser(approach_recogniser))
    gated = figures["trigger_rules"][PHASE_GATE_RULE.format(recogniser="approach")]
    assert gated["successes_false_trigger_pct"] == 0.0 and gated["failures_triggered_before_drop_pct"] == 0.0
    assert figures["trigger_rules"]["argmax, k in a row (the paper's)"]["n_successes"] == gated["n_successes"]


def test_gated_recovery_entry_wraps_the_gate():
    from softgrasp_gym.agents.recovery_evaluation import BASELINES, load_entry
    from softgrasp_gym.wrappers import DEFAULT_RECOGNISER

    assert "scripted_gru_gated" in BASELINES
    entry = load_entry("scripted_gru_gated", {})
    setup = entry.setups["helper"]
    assert setup.phase_gate == DEFAULT_RECOGNISER and setup.predictor is not None


def test_predictor_evaluate_reports_the_gated_rule(tmp_path, slip_net, closed_recogniser, capsys):
    import json

    from softgrasp_gym.predictor.cli import main
    from softgrasp_gym.predictor.evaluate import PHASE_GATE_RULE

    arapi = _recogniser(tmp_path / "arapi", n_inputs=16 * 6, imu_layout="arapi16")
    args = ["evaluate", "--model", str(slip_net), "--data", "tests/data/sample_averta2021.h5"]
    with pytest.raises(SystemExit) as exit_info:
        main([*args, "--out", str(tmp_path / "bad"), "--phase-gate", arapi])
    assert exit_info.value.code == 2 and "'arapi16' glove" in capsys.readouterr().err
    assert main([*args, "--out", str(tmp_path / "out"), "--phase-gate", closed_recogniser]) == 0
    rules = json.loads((tmp_path / "out" / "evaluation.json").read_text())["online"]["trigger_rules"]
    assert PHASE_GATE_RULE.format(recogniser="close") in rules
    assert PHASE_GATE_RULE.format(recogniser="close") in (tmp_path / "out" / "comparison.md").read_text()


@pytest.mark.parametrize("env_id", ["softgrasp/SlipHold-v0", "softgrasp/SlipHold-v2", "softgrasp/DualArmRecovery-v0"])
def test_the_default_recogniser_reads_the_gated_tasks(env_id):
    from softgrasp_gym.wrappers import DEFAULT_RECOGNISER

    env = RecognisedPrimitive(gym.make(env_id), DEFAULT_RECOGNISER)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs) and info["primitive"] in PRIMITIVES
    assert env.recogniser.inputs == "glove"  # DualArmRecovery's closure is the helper's, not the holder's


def test_a_recorded_observation_setup_reads_back_with_its_gate():
    import dataclasses

    from softgrasp_gym.agents.evaluation import _setup

    for setup in (ObservationSetup(), ObservationSetup(imu_window=5, predictor="p", phase_gate="g")):
        assert _setup(dataclasses.asdict(setup), "run.json") == setup
    with pytest.raises(ValueError, match="'phase_gate': str or null"):
        _setup({"predictor": "p", "phase_gate": 3}, "run.json")
