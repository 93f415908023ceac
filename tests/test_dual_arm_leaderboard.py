"""DualArmRecovery-v0 and -v1's leaderboards: episode records with their no-recovery twins, conditional
metrics (n/a when no episode counts), results files and tables."""

from __future__ import annotations

import json
import pathlib
import shutil

import gymnasium as gym
import numpy as np
import pytest

from softgrasp_gym.agents.recovery import GRASP_SLIP, AlwaysSlipObservation, OracleSlipObservation
from softgrasp_gym.agents.recovery_evaluation import load_entry, play_episode, run_entry
from softgrasp_gym.leaderboard import (
    BenchmarkSpec,
    Metric,
    fmt_metric,
    load_spec,
    load_tables,
    metric_values,
    render_markdown,
    validate_results,
)
from softgrasp_gym.physics.labels import CLASSES_3

ROOT = pathlib.Path(__file__).resolve().parents[1] / "leaderboards"
SAGGING = {"scenario": "weak_closure", "objects": ["handle_cylinder_smooth"]}  # drops at ~7 s of seed 0


def test_the_specs_are_valid_and_measure_the_papers_figures():
    for task, env_id, objects in (("DualArmRecovery-v0", "softgrasp/DualArmRecovery-v0", 3),
                                  ("DualArmRecoveryEveryday-v0", "softgrasp/DualArmRecovery-v0", 9),
                                  ("DualArmRecovery-v1", "softgrasp/DualArmRecovery-v1", 3)):
        spec = load_spec(task, ROOT)
        assert spec.env_id == env_id and spec.episodes == 100
        assert len(spec.object_split["objects"]) == objects
        assert {m.name for m in spec.metrics} >= {"success_rate", "online_accuracy", "regrasp_correct_rate",
                                                  "regrasp_central_rate", "regrasp_lateral_rate", "trigger_to_contact_s"}


def fake_spec() -> BenchmarkSpec:
    return BenchmarkSpec("Fake-v0", 1, "softgrasp/DualArmRecovery-v0", 0, {}, 5, 4, {"name": "x", "objects": []},
                         (Metric("success_rate", "higher", "rate"), Metric("regrasp_lateral_rate", "higher", "rate"),
                          Metric("trigger_to_contact_s", "lower", "mean")), "success_rate")


def test_conditional_metrics_count_their_episodes_and_are_na_without_any():
    records = [{"success": s, "regrasp_lateral": None, "trigger_to_contact": t}
               for s, t in ((True, 1.5), (False, None), (True, 2.5), (True, None))]
    values = metric_values(fake_spec(), records)
    assert values["success_rate"]["value"] == 0.75 and values["success_rate"]["n"] == 4
    assert values["trigger_to_contact_s"]["value"] == 2.0 and values["trigger_to_contact_s"]["n"] == 2
    assert values["regrasp_lateral_rate"] == {"value": None, "ci95": None, "n": 0}
    assert fmt_metric(values["regrasp_lateral_rate"]) == "n/a"
    assert fmt_metric(values["trigger_to_contact_s"], episodes=4).endswith("(n=2)")
    assert "(n=" not in fmt_metric(values["success_rate"], episodes=4)
    doc = {"schema_version": 1, "task": "Fake-v0", "spec_version": 1, "env_id": "softgrasp/DualArmRecovery-v0",
           "entry": "e", "policy": "p", "group": None, "versions": {"softgrasp-gym": "0", "mujoco": "4"},
           "commit": "c", "created": "2026-01-01T00:00:00", "root_seed": 5, "seeds": [1, 2, 3, 4], "episodes": 4,
           "metrics": values, "episodes_per_second": 1.0}
    validate_results(doc, fake_spec())
    doc["metrics"]["regrasp_lateral_rate"] = {"value": None, "ci95": [0.0, 1.0], "n": 0}
    with pytest.raises(ValueError, match="n/a only with value and ci95 null"):
        validate_results(doc, fake_spec())


def test_the_twin_is_the_no_recovery_episode_of_the_seed():
    """The scripted entries fork their twin at the trigger: it ends as the no-recovery run does."""
    alone = play_episode(load_entry("no_recovery", SAGGING), SAGGING, 0)
    oracle = play_episode(load_entry("scripted_oracle", SAGGING), SAGGING, 0)
    assert alone["truth"] in ("central", "lateral") and alone["dropped"] and not alone["success"]
    assert (oracle["truth"], oracle["truth_drop"], oracle["truth_onset"]) == (alone["truth"], alone["truth_drop"],
                                                                           alone["truth_onset"])
    assert alone["decision"] == "success" and alone["correct"] is False and alone["regrasp_correct"] is None
    assert oracle["trigger_time"] == pytest.approx(alone["truth_onset"])  # the oracle fires at the labelled onset
    assert oracle["decision"] == alone["truth"] and oracle["correct"] is True
    assert oracle["regrasp_correct"] is oracle["regrasped"] and oracle["false_intervention"] is None


def test_the_always_on_trigger_sends_the_helper_out_at_once_with_the_grasps_catch():
    """scripted_always announces, from the reset on, the slip class of the holder's grasp."""
    entry = load_entry("scripted_always", {}, env_id="softgrasp/DualArmRecovery-v1")
    (helper,) = entry.policies.values()
    for grasp, objects in (("top", ["handle_sphere_rough"]), ("lateral", ["handle_cylinder_rough"])):
        env = AlwaysSlipObservation(gym.make("softgrasp/DualArmRecovery-v1", objects=objects))
        obs, info = env.reset(seed=0)
        assert info["grasp"] == grasp and obs["failure_trigger"][0] == 1.0 and obs["time_since_trigger"][0] == 0.0
        assert CLASSES_3[int(np.argmax(obs["failure_probs"]))] == GRASP_SLIP[grasp]
        start = obs["palm_pos"].copy()
        for step in range(20):
            batch = {key: np.asarray(value)[None] for key, value in obs.items()}
            action = helper.predict(batch, None, np.array([step == 0]))[0][0]
            obs, *_ = env.step(action)
        assert helper.primitives[0].phase != "wait" and np.linalg.norm(obs["palm_pos"] - start) > 0.02
        assert obs["time_since_trigger"][0] == pytest.approx(20 * env.unwrapped.dt)
    with pytest.raises(ValueError, match="one trigger source only"):
        OracleSlipObservation(env)


def test_an_entry_needs_a_dual_arm_env():
    with pytest.raises(ValueError, match="unknown env id 'softgrasp/SlipHold-v0'"):
        load_entry("no_recovery", {}, env_id="softgrasp/SlipHold-v0")
    assert load_entry("no_recovery", {}, env_id="softgrasp/DualArmRecovery-v1").env_id == "softgrasp/DualArmRecovery-v1"


@pytest.mark.parametrize("task", ["DualArmRecovery-v0", "DualArmRecovery-v1"])
def test_an_entry_is_written_validated_and_rendered(tmp_path, task):
    root = tmp_path / "leaderboards"
    (root / "specs").mkdir(parents=True)
    spec = (ROOT / "specs" / f"{task}.yml").read_text()
    spec = spec.replace("env_options: {}", 'env_options: {scenario: weak_closure}')
    (root / "specs" / f"{task}.yml").write_text(spec)
    path = run_entry(task, "no_recovery", "no_recovery", root=root, episodes=1, progress=False)
    doc = json.loads(path.read_text())
    records = [json.loads(line) for line in path.with_name("no_recovery.episodes.jsonl").read_text().splitlines()]
    assert len(records) == 1 and records[0]["seed"] == doc["seeds"][0]
    assert doc["metrics"]["trigger_to_contact_s"] == {"value": None, "ci95": None, "n": 0}
    (table,) = load_tables(root)
    assert "n/a" in render_markdown([table])
    with pytest.raises(ValueError, match="unknown entry 'nope'"):
        run_entry(task, "x", "nope", root=root, episodes=1, progress=False)
    shutil.rmtree(root)
