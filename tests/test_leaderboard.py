"""Leaderboard: spec validation, confidence intervals, results schema, atomic writes, rendering."""

from __future__ import annotations

import copy
import json
import pathlib
import shutil

import numpy as np
import pytest

from softgrasp_gym import leaderboard
from softgrasp_gym.leaderboard import bootstrap_mean, load_spec, render, validate_results, wilson

REPO = pathlib.Path(__file__).resolve().parents[1]
TASK = "SlipHold-v0"


@pytest.fixture
def root(tmp_path):
    shutil.copytree(REPO / "leaderboards" / "specs", tmp_path / "specs")
    return tmp_path


def results(spec, entry: str, success: float, group: str | None = None) -> dict:
    seeds = [1, 2, 3, 4]
    metrics = {m.name: {"value": 0.5, "ci95": [0.1, 0.9]} for m in spec.metrics}
    metrics["success_rate"] = {"value": success, "ci95": [0.0, 1.0]}
    return {
        "schema_version": 1, "task": spec.task, "spec_version": spec.spec_version, "env_id": spec.env_id,
        "entry": entry, "policy": entry, "group": group, "versions": {"softgrasp-gym": "0.1.0", "mujoco": "4.0.1"},
        "commit": "abc", "created": "2026-12-13T00:00:00+00:00", "root_seed": spec.root_seed, "seeds": seeds,
        "episodes": len(seeds), "metrics": metrics, "episodes_per_second": 1.0,
    }


def test_shipped_spec_is_valid_and_tied_to_the_env_version():
    spec = load_spec(TASK, REPO / "leaderboards")
    assert spec.env_id == "softgrasp/SlipHold-v0" and spec.env_version == 0 and spec.primary == "success_rate"
    assert {m.name: m.direction for m in spec.metrics}["crush_rate"] == "lower"
    assert spec.options["objects"] == spec.object_split["objects"]


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda s: s.replace("env_version: 0", "env_version: 1"), "is not version env_version=1"),
        (lambda s: s.replace("primary: success_rate", "primary: speed"), "primary metric 'speed'"),
        (lambda s: s.replace("direction: lower", "direction: down", 1), "direction"),
        (lambda s: s + "extra: 1\n", "expected exactly the keys"),
    ],
)
def test_bad_specs_are_clear_errors(root, edit, message):
    path = root / "specs" / f"{TASK}.yml"
    path.write_text(edit(path.read_text()))
    with pytest.raises(ValueError, match=message):
        load_spec(TASK, root)


def test_unknown_task_is_a_clear_error(root):
    with pytest.raises(ValueError, match="no benchmark spec for task 'Nope-v0'"):
        load_spec("Nope-v0", root)


def test_wilson_interval():
    low, high = wilson(5, 10)
    assert low == pytest.approx(0.2366, abs=1e-4) and high == pytest.approx(0.7634, abs=1e-4)
    assert 0.0 < wilson(0, 20)[1] < 0.2


def test_bootstrap_interval_is_seeded_and_covers_the_mean():
    values = np.random.default_rng(0).normal(3.0, 1.0, size=50)
    a, b = bootstrap_mean(values, seed=1), bootstrap_mean(values, seed=1)
    assert a == b and a[0] < values.mean() < a[1] and bootstrap_mean(values, seed=2) != a
    assert a[1] - a[0] == pytest.approx(2 * 1.96 * values.std() / np.sqrt(50), rel=0.2)


def test_the_shipped_schema_is_json_schema_and_every_shipped_result_passes_it():
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads(leaderboard.RESULTS_SCHEMA.read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    assert schema["properties"]["schema_version"]["const"] == leaderboard.SCHEMA_VERSION
    spec = load_spec(TASK, REPO / "leaderboards")
    files = sorted((REPO / "leaderboards" / "results" / TASK).glob("*.json"))
    assert len(files) >= 6
    for path in files:
        doc = json.loads(path.read_text())
        jsonschema.validate(doc, schema)  # what other tools see
        validate_results(doc, spec, str(path))


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d.pop("commit"), r"\$: 'commit' is a required property"),
        (lambda d: d.update(extra=1), r"\('extra' was unexpected\)"),
        (lambda d: d.update(episodes=True), r"\$.episodes: True is not of type 'integer'"),
        (lambda d: d.update(schema_version=2), r"\$.schema_version: 1 was expected"),
        (lambda d: d["metrics"]["success_rate"].update(ci95=[0.0, 0.5, 1.0]), r"ci95"),
        (lambda d: d.update(entry="../x"), r"\$.entry: '../x' does not match"),
        (lambda d: d.update(spec_version=99), "spec v99"),
        (lambda d: d["metrics"]["success_rate"].update(ci95=[0.7, 0.9]), "inside its"),
        (lambda d: d.update(seeds=[1, 2]), "4 integer episode seeds"),
        (lambda d: d["metrics"].pop("crush_rate"), "differ from the spec"),
        (lambda d: d["versions"].pop("mujoco"), "mujoco"),
    ],
)
def test_schema_rejects_bad_results(root, edit, message):
    spec = load_spec(TASK, root)
    doc = results(spec, "a", 0.5)
    validate_results(copy.deepcopy(doc), spec)
    edit(doc)
    with pytest.raises(ValueError, match=message):
        validate_results(doc, spec)


def test_render_ranks_entries_and_groups(root):
    spec = load_spec(TASK, root)
    folder = root / "results" / TASK
    folder.mkdir(parents=True)
    for entry, success, group in (("low", 0.2, None), ("ppo-1", 0.6, "ppo"), ("ppo-2", 0.8, "ppo")):
        (folder / f"{entry}.json").write_text(json.dumps(results(spec, entry, success, group)))
    text = render(root).read_text()
    rows = [line for line in text.splitlines() if line.startswith("| ") and line[2].isdigit()]
    assert [row.split(" | ")[1] for row in rows] == ["ppo-2", "ppo-1", "low"]
    assert "| ppo | 2 | 0.700 +- 0.141 |" in text


def test_a_bad_results_file_fails_render_and_leaves_the_table(root):
    spec = load_spec(TASK, root)
    folder = root / "results" / TASK
    folder.mkdir(parents=True)
    (folder / "ok.json").write_text(json.dumps(results(spec, "ok", 0.5)))
    render(root)
    before = (root / "README.md").read_text()
    bad = results(spec, "bad", 0.5)
    del bad["seeds"]
    (folder / "bad.json").write_text(json.dumps(bad))
    with pytest.raises(ValueError, match="bad.json"):
        render(root)
    assert (root / "README.md").read_text() == before


def test_the_committed_tables_and_site_are_rendered_from_the_committed_results(tmp_path):
    shutil.copytree(REPO / "leaderboards" / "specs", tmp_path / "specs")
    shutil.copytree(REPO / "leaderboards" / "results", tmp_path / "results")
    assert render(tmp_path).read_text() == (REPO / "leaderboards" / "README.md").read_text()
    render(tmp_path, html=tmp_path / "a")
    render(tmp_path, html=tmp_path / "b")
    pages = sorted(p.name for p in (tmp_path / "a").iterdir())
    assert pages == sorted(p.name for p in (REPO / "leaderboards" / "site").iterdir())
    assert all((tmp_path / "a" / p).read_bytes() == (tmp_path / "b" / p).read_bytes() for p in pages)  # reproducible


def test_a_missing_optional_dependency_names_the_extra(root, monkeypatch):
    real = leaderboard.importlib.import_module

    def without_jsonschema(name):
        if name == "jsonschema":
            raise ImportError("No module named 'jsonschema'")
        return real(name)

    monkeypatch.setattr(leaderboard.importlib, "import_module", without_jsonschema)
    with pytest.raises(ImportError, match=r"needs jsonschema: pip install 'softgrasp-gym\[leaderboard\]'"):
        validate_results({}, None)


def test_render_of_a_missing_root_is_a_clear_error_and_creates_nothing(tmp_path, capsys):
    from softgrasp_gym import cli

    missing = tmp_path / "nope"
    with pytest.raises(ValueError, match="no specs/ folder"):
        render(missing)
    assert cli.main(["leaderboard", "render", "--root", str(missing), "--html", str(tmp_path / "site")]) == 2
    assert f"leaderboard root {missing} has no specs/ folder" in capsys.readouterr().err
    assert sorted(tmp_path.iterdir()) == []


def test_a_failed_run_writes_no_results(root):
    with pytest.raises(ValueError, match="unknown policy"):
        leaderboard.run_entry(TASK, "x", "no_such_policy", root=root, episodes=1)
    with pytest.raises(ValueError, match="entry name"):
        leaderboard.run_entry(TASK, "../x", "no_reaction", root=root, episodes=1)
    assert not (root / "results").exists()


def test_privileged_references_are_listed_apart_and_not_ranked(root):
    spec = load_spec(TASK, root)
    folder = root / "results" / TASK
    folder.mkdir(parents=True)
    for entry, success, privileged in (("learner", 0.6, False), ("ceiling", 0.9, True), ("fixed", 0.5, False)):
        doc = results(spec, entry, success)
        doc["privileged"] = privileged
        (folder / f"{entry}.json").write_text(json.dumps(doc))
    text = render(root).read_text()
    rows = [line.split(" | ") for line in text.splitlines() if line.startswith("| ") and line[2:5] in ("1 |", "2 |", "ref")]
    assert [(row[0], row[1]) for row in rows] == [("| 1", "learner"), ("| 2", "fixed"), ("| ref", "ceiling")]
    assert "privileged references" in text
    table = next(t for t in leaderboard.load_tables(root) if t.spec.task == TASK)
    assert [d["entry"] for d in table.ranked] == ["learner", "fixed"] and [d["entry"] for d in table.references] == ["ceiling"]


def test_episode_records_are_written_beside_the_results_on_request(root):
    from softgrasp_gym import cli

    assert cli.main(["leaderboard", "run", "--root", str(root), "--task", TASK, "--entry", "fixed", "--policy",
                     "no_reaction", "--episodes", "2", "--episode-records", "--no-progress"]) == 0  # fmt: skip
    folder = root / "results" / TASK
    doc = json.loads((folder / "fixed.json").read_text())
    records = leaderboard.read_episode_records(folder, "fixed")
    assert [r["seed"] for r in records] == doc["seeds"]
    assert doc["metrics"]["success_rate"]["value"] == pytest.approx(np.mean([r["success"] for r in records]))
    leaderboard.run_entry(TASK, "plain", "no_reaction", root=root, episodes=1)
    assert not (folder / "plain.episodes.jsonl").exists()
    with pytest.raises(ValueError, match="plain.episodes.jsonl is missing"):
        leaderboard.read_episode_records(folder, "plain")
    (folder / "bad.episodes.jsonl").write_text('{"seed": 1}\n[1, 2]\n')
    with pytest.raises(ValueError, match=r"bad.episodes.jsonl, line 2: expected a JSON object"):
        leaderboard.read_episode_records(folder, "bad")
    (folder / "bad.episodes.jsonl").write_text('{"seed": 1\n')
    with pytest.raises(ValueError, match=r"bad.episodes.jsonl, line 1: not JSON"):
        leaderboard.read_episode_records(folder, "bad")
