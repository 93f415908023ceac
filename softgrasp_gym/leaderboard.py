"""Leaderboards: a versioned benchmark spec per task, schema-checked results, a rendered table.

Layout (``root``, default ``./leaderboards``)::

    specs/<Task>.yml           benchmark spec (see :class:`BenchmarkSpec`)
    results/<Task>/<entry>.json one file per entry, written atomically, schema-checked
    README.md                  rendered by :func:`render` from every results file

Confidence intervals are 95 %: Wilson score intervals for rates, a seeded percentile
bootstrap (10 000 resamples) for means. Results record the spec version, the package and
MuJoCo versions, the episode seeds and the git commit.

Loading an SB3 ``.zip`` policy unpickles code: run only entries whose files you trust.
"""

from __future__ import annotations

import dataclasses
import datetime
import json
import math
import os
import pathlib
import subprocess
import tempfile
import time
from typing import Any

import numpy as np

SCHEMA_VERSION = 1
DIRECTIONS = ("higher", "lower")
KINDS = ("rate", "mean")
Z95 = 1.959963984540054
BOOTSTRAP_RESAMPLES = 10_000
#: metric name -> the per-episode record field it averages
METRIC_FIELDS = {
    "success_rate": "success",
    "drop_rate": "dropped",
    "crush_rate": "crushed",
    "mean_effort": "mean_effort",
    "mean_return": "return",
}


@dataclasses.dataclass(frozen=True)
class Metric:
    name: str
    direction: str
    kind: str


@dataclasses.dataclass(frozen=True)
class BenchmarkSpec:
    """A task's fixed evaluation protocol.

    Attributes:
        task: the file's name, e.g. ``SlipHold-v0``.
        spec_version: bumped whenever the protocol changes.
        env_id: registered id; its ``-vN`` suffix must equal ``env_version``.
        env_version: the env version the spec is tied to.
        env_options: ``gym.make`` keyword arguments (the object split is added to them).
        root_seed: the episode seeds are spawned from it.
        episodes: number of evaluation episodes.
        object_split: name and objects of the evaluation split.
        metrics: metric name, direction (``higher``/``lower`` is better), kind (``rate``/``mean``).
        primary: metric the table is ranked by.
    """

    task: str
    spec_version: int
    env_id: str
    env_version: int
    env_options: dict[str, Any]
    root_seed: int
    episodes: int
    object_split: dict[str, Any]
    metrics: tuple[Metric, ...]
    primary: str

    @property
    def options(self) -> dict[str, Any]:
        return {**self.env_options, "objects": list(self.object_split["objects"])}


_SPEC_KEYS = {f.name for f in dataclasses.fields(BenchmarkSpec)} - {"task"}


def load_spec(task: str, root: str | pathlib.Path = "leaderboards") -> BenchmarkSpec:
    """Read and validate ``specs/<task>.yml``; a clear ``ValueError`` for anything wrong."""
    import yaml

    path = pathlib.Path(root) / "specs" / f"{task}.yml"
    if not path.is_file():
        known = sorted(p.stem for p in (pathlib.Path(root) / "specs").glob("*.yml"))
        raise ValueError(f"no benchmark spec for task {task!r} ({path}); known tasks: {known}")
    raw = yaml.safe_load(path.read_text())
    if not isinstance(raw, dict) or set(raw) != _SPEC_KEYS:
        got = sorted(raw) if isinstance(raw, dict) else raw
        raise ValueError(f"{path}: expected exactly the keys {sorted(_SPEC_KEYS)}, got {got}")
    metrics = []
    for name, entry in raw["metrics"].items():
        if name not in METRIC_FIELDS:
            raise ValueError(f"{path}: unknown metric {name!r}; expected any of {sorted(METRIC_FIELDS)}")
        if not isinstance(entry, dict) or entry.get("direction") not in DIRECTIONS or entry.get("kind") not in KINDS:
            raise ValueError(f"{path}: metric {name!r} needs direction in {DIRECTIONS} and kind in {KINDS}, got {entry!r}")
        metrics.append(Metric(name, entry["direction"], entry["kind"]))
    spec = BenchmarkSpec(task=task, **{**raw, "metrics": tuple(metrics)})
    if not spec.env_id.endswith(f"-v{spec.env_version}"):
        raise ValueError(f"{path}: env_id {spec.env_id!r} is not version env_version={spec.env_version}")
    if spec.primary not in {m.name for m in spec.metrics}:
        raise ValueError(f"{path}: primary metric {spec.primary!r} is not among the metrics")
    for key in ("episodes", "root_seed", "spec_version"):
        if not isinstance(getattr(spec, key), int) or getattr(spec, key) < (1 if key == "episodes" else 0):
            raise ValueError(f"{path}: {key} must be a non-negative integer (episodes >= 1), got {getattr(spec, key)!r}")
    if not isinstance(spec.object_split, dict) or set(spec.object_split) != {"name", "objects"}:
        raise ValueError(f"{path}: object_split needs exactly 'name' and 'objects', got {spec.object_split!r}")
    return spec


# -- statistics ---------------------------------------------------------------------------
def wilson(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion."""
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    low = 0.0 if successes == 0 else max(0.0, centre - half)  # exact ends: no rounding residue
    high = 1.0 if successes == n else min(1.0, centre + half)
    return low, high


def bootstrap_mean(values: np.ndarray, seed: int, resamples: int = BOOTSTRAP_RESAMPLES) -> tuple[float, float]:
    """Seeded percentile-bootstrap 95 % interval of a mean."""
    values = np.asarray(values, dtype=np.float64)
    rng = np.random.default_rng(seed)
    means = values[rng.integers(0, len(values), size=(resamples, len(values)))].mean(axis=1)
    low, high = np.percentile(means, [2.5, 97.5])
    return float(low), float(high)


def metric_values(spec: BenchmarkSpec, records: list[dict[str, Any]]) -> dict[str, dict[str, float]]:
    out = {}
    for metric in spec.metrics:
        values = np.array([float(r[METRIC_FIELDS[metric.name]]) for r in records])
        if metric.kind == "rate":
            low, high = wilson(int(values.sum()), len(values))
        else:
            low, high = bootstrap_mean(values, spec.root_seed)
        out[metric.name] = {"value": float(values.mean()), "ci95": [low, high]}
    return out


# -- results schema -----------------------------------------------------------------------
def _require(doc: dict[str, Any], key: str, kind: Any, where: str) -> Any:
    if key not in doc:
        raise ValueError(f"{where}: missing key {key!r}")
    value = doc[key]
    if not isinstance(value, kind) or (isinstance(value, bool) and kind is not bool):
        raise ValueError(f"{where}: {key!r} must be {kind}, got {value!r}")
    return value


def validate_results(doc: Any, spec: BenchmarkSpec | None = None, where: str = "results") -> None:
    """Check a results document against the schema (and the spec, if given)."""
    if not isinstance(doc, dict):
        raise ValueError(f"{where}: expected a JSON object, got {type(doc).__name__}")
    expected = {"schema_version", "task", "spec_version", "env_id", "entry", "policy", "group", "versions",
                "commit", "created", "root_seed", "seeds", "episodes", "metrics", "episodes_per_second"}
    if set(doc) != expected:
        raise ValueError(f"{where}: expected exactly the keys {sorted(expected)}, got {sorted(doc)}")
    if _require(doc, "schema_version", int, where) != SCHEMA_VERSION:
        raise ValueError(f"{where}: schema_version {doc['schema_version']} is not {SCHEMA_VERSION}")
    for key in ("task", "env_id", "entry", "policy", "commit", "created"):
        _require(doc, key, str, where)
    if doc["group"] is not None and not isinstance(doc["group"], str):
        raise ValueError(f"{where}: 'group' must be a string or null, got {doc['group']!r}")
    for key in ("spec_version", "root_seed", "episodes"):
        _require(doc, key, int, where)
    _require(doc, "episodes_per_second", (int, float), where)
    versions = _require(doc, "versions", dict, where)
    for key in ("softgrasp-gym", "mujoco"):
        _require(versions, key, str, f"{where} versions")
    seeds = _require(doc, "seeds", list, where)
    if len(seeds) != doc["episodes"] or not all(isinstance(s, int) and not isinstance(s, bool) for s in seeds):
        raise ValueError(f"{where}: 'seeds' must list {doc['episodes']} integer episode seeds")
    metrics = _require(doc, "metrics", dict, where)
    for name, entry in metrics.items():
        if not isinstance(entry, dict) or set(entry) != {"value", "ci95"}:
            raise ValueError(f"{where}: metric {name!r} needs exactly 'value' and 'ci95'")
        value, ci = entry["value"], entry["ci95"]
        if not (isinstance(value, (int, float)) and isinstance(ci, list) and len(ci) == 2
                and all(isinstance(c, (int, float)) for c in ci) and ci[0] <= value <= ci[1]):
            raise ValueError(f"{where}: metric {name!r} needs a number inside its [low, high] ci95, got {entry!r}")
    if spec is not None:
        if (doc["task"], doc["spec_version"], doc["env_id"]) != (spec.task, spec.spec_version, spec.env_id):
            raise ValueError(
                f"{where}: written for {doc['task']} spec v{doc['spec_version']} ({doc['env_id']}), "
                f"but the spec is {spec.task} v{spec.spec_version} ({spec.env_id})"
            )
        if set(metrics) != {m.name for m in spec.metrics}:
            raise ValueError(f"{where}: metrics {sorted(metrics)} differ from the spec's")


def write_atomic(path: pathlib.Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder and a rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as handle:
            handle.write(text)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def git_commit() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True,
                             cwd=pathlib.Path(__file__).parent)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True,
                               text=True, cwd=pathlib.Path(__file__).parent).stdout.strip()
        return out.stdout.strip() + ("-dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def run_entry(task: str, entry: str, policy: str, *, root: str | pathlib.Path = "leaderboards",
              group: str | None = None, predictor: str | None = None, episodes: int | None = None) -> pathlib.Path:
    """Evaluate ``policy`` on the task's protocol and write ``results/<task>/<entry>.json``.

    ``episodes`` overrides the spec's count (smoke tests); such a file says so by its count.
    Nothing is written unless the evaluation finished and its document passed the schema.
    """
    from importlib.metadata import version

    from softgrasp_gym.agents.evaluation import episode_seeds, load_policy, run_episodes

    if not entry or not all(c.isalnum() or c in "-_." for c in entry):
        raise ValueError(f"entry name {entry!r} must be non-empty letters, digits, '-', '_' or '.'")
    spec = load_spec(task, root)
    n = spec.episodes if episodes is None else episodes
    seeds = episode_seeds(spec.root_seed, n)
    loaded = load_policy(policy, spec.env_id, spec.options, spec.root_seed, predictor)
    start = time.perf_counter()
    records = run_episodes(loaded, spec.env_id, spec.options, seeds)
    seconds = time.perf_counter() - start
    doc = {
        "schema_version": SCHEMA_VERSION,
        "task": spec.task,
        "spec_version": spec.spec_version,
        "env_id": spec.env_id,
        "entry": entry,
        "policy": loaded.name,
        "group": group,
        "versions": {"softgrasp-gym": version("softgrasp-gym"), "mujoco": version("mujoco")},
        "commit": git_commit(),
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "root_seed": spec.root_seed,
        "seeds": seeds,
        "episodes": n,
        "metrics": metric_values(spec, records),
        "episodes_per_second": n / seconds,
    }
    validate_results(doc, spec)
    path = pathlib.Path(root) / "results" / spec.task / f"{entry}.json"
    write_atomic(path, json.dumps(doc, indent=2) + "\n")
    return path


def _fmt(entry: dict[str, float]) -> str:
    low, high = entry["ci95"]
    return f"{entry['value']:.3f} [{low:.3f}, {high:.3f}]"


def render(root: str | pathlib.Path = "leaderboards") -> pathlib.Path:
    """Rebuild ``README.md`` from every results file (each validated against its spec)."""
    root = pathlib.Path(root)
    lines = ["# Leaderboards", "", "Generated by `softgrasp leaderboard render` from `results/`; do not edit.",
             "Values are means over the spec's seeded episodes with 95 % confidence intervals (Wilson for",
             "rates, bootstrap for means). Loading an SB3 `.zip` runs pickled code: evaluate only trusted files.", ""]
    for spec_file in sorted((root / "specs").glob("*.yml")):
        spec = load_spec(spec_file.stem, root)
        docs = []
        for path in sorted((root / "results" / spec.task).glob("*.json")):
            doc = json.loads(path.read_text())
            validate_results(doc, spec, str(path))
            docs.append(doc)
        sign = -1.0 if next(m for m in spec.metrics if m.name == spec.primary).direction == "higher" else 1.0
        docs.sort(key=lambda d: (sign * d["metrics"][spec.primary]["value"], d["entry"]))
        names = [m.name for m in spec.metrics]
        arrows = {m.name: "↑" if m.direction == "higher" else "↓" for m in spec.metrics}
        lines += [f"## {spec.task} (spec v{spec.spec_version}, `{spec.env_id}`, {spec.episodes} episodes, "
                  f"objects `{spec.object_split['name']}`, ranked by {spec.primary})", ""]
        lines.append("| rank | entry | policy | " + " | ".join(f"{n} {arrows[n]}" for n in names) + " | episodes | commit |")
        lines.append("|" + "---|" * (len(names) + 5))
        for rank, doc in enumerate(docs, 1):
            cells = " | ".join(_fmt(doc["metrics"][n]) for n in names)
            lines.append(f"| {rank} | {doc['entry']} | `{doc['policy']}` | {cells} | {doc['episodes']} | {doc['commit'][:8]} |")
        groups: dict[str, list[dict[str, Any]]] = {}
        for doc in docs:
            if doc["group"]:
                groups.setdefault(doc["group"], []).append(doc)
        if groups:
            lines += ["", "Groups (entries of one method over training seeds): mean +- sd of the entries' values.", "",
                      "| group | entries | " + " | ".join(names) + " |", "|" + "---|" * (len(names) + 2)]
            for name, members in sorted(groups.items()):
                cells = []
                for n in names:
                    values = np.array([d["metrics"][n]["value"] for d in members])
                    cells.append(f"{values.mean():.3f} +- {values.std(ddof=1) if len(values) > 1 else 0.0:.3f}")
                lines.append(f"| {name} | {len(members)} | " + " | ".join(cells) + " |")
        lines.append("")
    path = root / "README.md"
    write_atomic(path, "\n".join(lines))
    return path
