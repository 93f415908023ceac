"""Leaderboards: a versioned benchmark spec per task, schema-checked results, a rendered table.

Layout (``root``, default ``./leaderboards``)::

    specs/<Task>.yml           benchmark spec (see :class:`BenchmarkSpec`)
    results/<Task>/<entry>.json one file per entry, written atomically, schema-checked
    README.md                  rendered by :func:`render` from every results file
    site/                      the web pages, ``render(html=...)`` (:mod:`softgrasp_gym.leaderboard_site`)

Confidence intervals are 95 %: Wilson score intervals for rates, a seeded percentile
bootstrap (10 000 resamples) for means. Results record the spec version, the package and
MuJoCo versions, the episode seeds and the git commit; their JSON Schema is
:data:`RESULTS_SCHEMA` (``softgrasp_gym/leaderboard_schema.json``).

Entries are submitted as safe policy directories (``softgrasp export-policy``); an SB3
``.zip`` unpickles code and is loaded only with ``trust_pickle``.
"""

from __future__ import annotations

import dataclasses
import datetime
import functools
import importlib
import json
import pathlib
import subprocess
import time
from typing import Any

import numpy as np

from softgrasp_gym.io import atomic_write_text

SCHEMA_VERSION = 1
DIRECTIONS = ("higher", "lower")
KINDS = ("rate", "mean")
CONFIDENCE = 0.95
BOOTSTRAP_RESAMPLES = 10_000
#: metric name -> the per-episode record field it averages. A field may be ``None`` in a
#: record: that episode does not count for the metric (a conditional rate or mean, e.g. the
#: regrasps among correctly classified slips); the results give each metric's ``n``, and a
#: metric no episode counts for has ``value`` and ``ci95`` ``null`` (shown as n/a).
METRIC_FIELDS = {
    "success_rate": "success",
    "drop_rate": "dropped",
    "crush_rate": "crushed",
    "mean_effort": "mean_effort",
    "mean_return": "return",
    # DualArmRecovery-v0 (softgrasp_gym.agents.recovery_evaluation): Averta et al. 2021's figures
    "online_accuracy": "correct",
    "regrasp_rate": "regrasp_failure",
    "regrasp_correct_rate": "regrasp_correct",
    "regrasp_central_rate": "regrasp_central",
    "regrasp_lateral_rate": "regrasp_lateral",
    "false_intervention_rate": "false_intervention",
    "trigger_to_contact_s": "trigger_to_contact",
}


def _optional(module: str):
    """An optional dependency of the ``leaderboard`` extra, or an ImportError saying how to install it."""
    try:
        return importlib.import_module(module)
    except ImportError as error:
        raise ImportError(f"the leaderboard needs {module.split('.')[0]}: pip install 'softgrasp-gym[leaderboard]'") from error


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
    yaml = _optional("yaml")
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
def wilson(successes: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (``scipy.stats.binomtest``)."""
    ci = _optional("scipy.stats").binomtest(successes, n).proportion_ci(confidence_level=confidence, method="wilson")
    low = 0.0 if successes == 0 else float(ci.low)  # exact ends: no rounding residue
    high = 1.0 if successes == n else float(ci.high)
    return low, high


def bootstrap_mean(values: np.ndarray, seed: int, resamples: int = BOOTSTRAP_RESAMPLES,
                   confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Seeded percentile-bootstrap interval of a mean (``scipy.stats.bootstrap``).

    Percentile rather than scipy's default BCa: it is the method every published result
    was computed with (same resamples, equal to 1e-15). One value has no spread: its
    interval is the value itself.
    """
    bootstrap = _optional("scipy.stats").bootstrap
    values = np.asarray(values, dtype=np.float64)
    if len(values) == 1:
        return float(values[0]), float(values[0])
    ci = bootstrap((values,), np.mean, n_resamples=resamples, confidence_level=confidence,
                   method="percentile", rng=np.random.default_rng(seed)).confidence_interval
    return float(ci.low), float(ci.high)


def metric_values(spec: BenchmarkSpec, records: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Each metric's value, 95 % interval and ``n``, over the records whose field is not None."""
    out = {}
    for metric in spec.metrics:
        field = METRIC_FIELDS[metric.name]
        values = np.array([float(r[field]) for r in records if r[field] is not None])
        if len(values) == 0:
            out[metric.name] = {"value": None, "ci95": None, "n": 0}
            continue
        if metric.kind == "rate":
            low, high = wilson(int(values.sum()), len(values))
        else:
            low, high = bootstrap_mean(values, spec.root_seed)
        out[metric.name] = {"value": float(values.mean()), "ci95": [low, high], "n": len(values)}
    return out


# -- results schema -----------------------------------------------------------------------
#: JSON Schema (draft 2020-12) of a results file, shipped inside the package.
RESULTS_SCHEMA = pathlib.Path(__file__).with_name("leaderboard_schema.json")


@functools.lru_cache(maxsize=1)
def _results_validator():
    jsonschema = _optional("jsonschema")
    schema = json.loads(RESULTS_SCHEMA.read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def validate_results(doc: Any, spec: BenchmarkSpec | None = None, where: str = "results") -> None:
    """Check a results document against :data:`RESULTS_SCHEMA` (``jsonschema``), then what a
    schema cannot say: one seed per episode, each value inside its interval, and (given a
    spec) the task, spec version, env id and metric names of the spec."""
    jsonschema = _optional("jsonschema")
    error = jsonschema.exceptions.best_match(_results_validator().iter_errors(doc))
    if error is not None:
        raise ValueError(f"{where}: {error.json_path}: {error.message}")
    if len(doc["seeds"]) != doc["episodes"]:
        raise ValueError(f"{where}: 'seeds' must list {doc['episodes']} integer episode seeds, got {len(doc['seeds'])}")
    for name, entry in doc["metrics"].items():
        if entry["value"] is None or entry["ci95"] is None:
            if not (entry["value"] is None and entry["ci95"] is None and entry.get("n", 0) == 0):
                raise ValueError(f"{where}: metric {name!r} is n/a only with value and ci95 null and n 0, got {entry!r}")
            continue
        low, high = entry["ci95"]
        if not low <= entry["value"] <= high:
            raise ValueError(f"{where}: metric {name!r} needs a number inside its [low, high] ci95, got {entry!r}")
    if spec is not None:
        if (doc["task"], doc["spec_version"], doc["env_id"]) != (spec.task, spec.spec_version, spec.env_id):
            raise ValueError(
                f"{where}: written for {doc['task']} spec v{doc['spec_version']} ({doc['env_id']}), "
                f"but the spec is {spec.task} v{spec.spec_version} ({spec.env_id})"
            )
        if set(doc["metrics"]) != {m.name for m in spec.metrics}:
            raise ValueError(f"{where}: metrics {sorted(doc['metrics'])} differ from the spec's")


#: Folders of the results that the scripts write (and commit): a changed file there is an output
#: of the run, not a change to what produced it, so it does not make the tree "dirty".
OUTPUT_FOLDERS = ("leaderboards/results", "docs")


def git_commit() -> str:
    """The checkout's commit, ``-dirty`` if a tracked file outside :data:`OUTPUT_FOLDERS`
    differs from it (``unknown`` outside a git checkout)."""
    try:
        root = pathlib.Path(__file__).parent
        out = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True, cwd=root)
        outputs = [f":(top,exclude){folder}" for folder in OUTPUT_FOLDERS]
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", ":(top)", *outputs],
                               capture_output=True, text=True, cwd=root).stdout.strip()
        return out.stdout.strip() + ("-dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


#: episodes per task of a parallel run (each task loads the policy and builds the env once)
EPISODES_PER_TASK = 10
#: policies whose actions draw on one random stream across episodes: their episodes run in
#: one task, in order, so every backend gives the sequential run's numbers
SEQUENTIAL_POLICIES = ("random",)


def _run_chunk(policy: str, env_id: str, options: dict[str, Any], root_seed: int, predictor: str | None,
               trust_pickle: bool, seeds: list[int]) -> dict[str, Any]:
    """The records of ``seeds`` and the seconds they took (one task of :func:`run_entry`)."""
    import sys
    import warnings

    from softgrasp_gym.agents.evaluation import load_policy, run_episodes

    with warnings.catch_warnings():  # run_entry warned once about an unpickled zip
        warnings.filterwarnings("ignore", message="loading .* unpickles code", category=UserWarning)
        loaded = load_policy(policy, env_id, options, root_seed, predictor, trust_pickle=trust_pickle)
    if "torch" in sys.modules:  # one thread per task, in a worker or not: the same arithmetic
        sys.modules["torch"].set_num_threads(1)
    start = time.perf_counter()
    records = run_episodes(loaded, env_id, options, seeds)
    return {"records": records, "seconds": time.perf_counter() - start}


def _chunk_header(spec: BenchmarkSpec, policy: str, predictor: str | None, seeds: list[int]) -> dict[str, Any]:
    return {"task": spec.task, "spec_version": spec.spec_version, "env_id": spec.env_id,
            "policy": str(policy), "predictor": predictor, "seeds": seeds}


def _reused_chunks(parts: pathlib.Path, headers: list[dict[str, Any]], resume: bool) -> dict[int, dict[str, Any]]:
    """Records of the chunks a killed run finished (``resume``); a corrupt part is redone."""
    if not parts.exists():
        return {}
    if not resume:
        raise ValueError(f"{parts} holds the episodes of an unfinished run: pass --resume to continue it, "
                         "or delete it to start again")
    done = {}
    for i, header in enumerate(headers):
        path = parts / f"chunk-{i:04d}.json"
        try:
            part = json.loads(path.read_text())
            theirs, result = part["header"], {"records": list(part["records"]), "seconds": float(part["seconds"])}
        except FileNotFoundError:
            continue
        except (UnicodeDecodeError, ValueError, KeyError, TypeError):
            continue  # parts are written atomically: a damaged one was altered since; it is redone
        if theirs != header:
            raise ValueError(f"{path} belongs to another run ({theirs} != {header}); delete {parts} to start again")
        done[i] = result
    return done


def run_chunks(run_chunk, args: tuple, chunks: list[list[int]], headers: list[dict[str, Any]], path: pathlib.Path, *,
               resume: bool, backend: str, workers: int, address: str | None, progress: bool,
               desc: str) -> dict[int, dict[str, Any]]:
    """Run ``run_chunk(*args, seeds)`` for every chunk of episode seeds not already finished,
    writing each result atomically to ``.<entry>.parts/`` beside ``path`` as it finishes
    (``resume`` reuses the parts whose header matches); returns chunk index -> result
    (``{"records": [...], "seconds": ...}``)."""
    from softgrasp_gym.parallel import run_tasks

    parts = path.with_name(f".{path.stem}.parts")
    results = _reused_chunks(parts, headers, resume)
    todo = [i for i in range(len(chunks)) if i not in results]
    calls = [(*args, chunks[i]) for i in todo]
    for k, result in run_tasks(run_chunk, calls, backend=backend, workers=workers, address=address,
                                progress=progress, desc=desc, unit="episode", weights=[len(chunks[i]) for i in todo]):
        i = todo[k]
        atomic_write_text(parts / f"chunk-{i:04d}.json", json.dumps({"header": headers[i], **result}) + "\n")
        results[i] = result
    return results


def write_results(spec: BenchmarkSpec, policy: str, group: str | None, seeds: list[int],
                  results: dict[int, dict[str, Any]], path: pathlib.Path, *, episode_records: bool = False,
                  privileged: bool = False) -> None:
    """The results document of a finished run of ``policy`` (its name; the entry is ``path``'s
    stem; metrics over every chunk's records, in seed order), checked against the schema,
    then written to ``path`` (with ``episode_records``
    also every episode's record, one JSON line each, to ``<entry>.episodes.jsonl``); the
    run's parts are removed last. ``privileged`` marks a reference that reads the
    simulator's state (ranked apart from the policies that do not)."""
    import shutil
    from importlib.metadata import version

    records = [record for i in range(len(results)) for record in results[i]["records"]]
    doc = {
        "schema_version": SCHEMA_VERSION,
        "task": spec.task,
        "spec_version": spec.spec_version,
        "env_id": spec.env_id,
        "entry": path.stem,
        "policy": policy,
        "group": group,
        "privileged": privileged,
        "versions": {"softgrasp-gym": version("softgrasp-gym"), "mujoco": version("mujoco")},
        "commit": git_commit(),
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "root_seed": spec.root_seed,
        "seeds": seeds,
        "episodes": len(seeds),
        "metrics": metric_values(spec, records),
        "episodes_per_second": len(seeds) / sum(r["seconds"] for r in results.values()),  # of one process
    }
    validate_results(doc, spec)
    if episode_records:
        atomic_write_text(path.with_name(f"{path.stem}.episodes.jsonl"), "".join(json.dumps(r) + "\n" for r in records))
    atomic_write_text(path, json.dumps(doc, indent=2) + "\n")
    parts = path.with_name(f".{path.stem}.parts")
    if parts.exists():
        shutil.rmtree(parts)


def read_episode_records(folder: str | pathlib.Path, entry: str) -> list[dict[str, Any]]:
    """The records :func:`write_results` wrote to ``<folder>/<entry>.episodes.jsonl`` (a run with
    ``episode_records``), in seed order; a ``ValueError`` for a missing file or a line that is not
    a JSON object."""
    path = pathlib.Path(folder) / f"{entry}.episodes.jsonl"
    if not path.is_file():
        raise ValueError(f"{path} is missing: run the entry with `leaderboard run --episode-records`")
    records = []
    for number, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError as exc:
            raise ValueError(f"{path}, line {number}: not JSON ({exc})") from None
        if not isinstance(record, dict):
            raise ValueError(f"{path}, line {number}: expected a JSON object, got {record!r}")
        records.append(record)
    return records


def run_entry(task: str, entry: str, policy: str, *, root: str | pathlib.Path = "leaderboards",
              group: str | None = None, predictor: str | None = None, episodes: int | None = None,
              trust_pickle: bool = False, backend: str = "local", workers: int = 1, address: str | None = None,
              resume: bool = False, progress: bool = False, episode_records: bool = False) -> pathlib.Path:
    """Evaluate ``policy`` on the task's protocol and write ``results/<task>/<entry>.json``
    (with ``episode_records`` also ``<entry>.episodes.jsonl``, a record per episode).

    ``policy`` is a baseline name, a safe policy directory, or with ``trust_pickle`` an SB3
    zip (:func:`softgrasp_gym.agents.evaluation.load_policy`). ``episodes`` overrides the
    spec's count (smoke tests); such a file says so by its count. Nothing is written unless
    the evaluation finished and its document passed the schema.

    The episodes run in chunks of :data:`EPISODES_PER_TASK` on ``backend`` (``"local"``:
    ``workers`` processes; ``"ray"``: a Ray cluster at ``address``, see
    :mod:`softgrasp_gym.parallel`); the metrics are the same for every backend and worker
    count (``episodes_per_second`` is one process's speed). Each finished chunk is written atomically to ``results/<task>/.<entry>.parts/``
    (removed at the end); ``resume`` continues a killed run from them.
    """
    from softgrasp_gym.agents.evaluation import episode_seeds, load_policy
    from softgrasp_gym.parallel import check_backend

    if not entry or not all(c.isalnum() or c in "-_." for c in entry):
        raise ValueError(f"entry name {entry!r} must be non-empty letters, digits, '-', '_' or '.'")
    check_backend(backend, workers, address)
    spec = load_spec(task, root)
    n = spec.episodes if episodes is None else episodes
    seeds = episode_seeds(spec.root_seed, n)
    loaded = load_policy(policy, spec.env_id, spec.options, spec.root_seed, predictor, trust_pickle=trust_pickle)
    size = n if policy in SEQUENTIAL_POLICIES else EPISODES_PER_TASK
    chunks = [seeds[i : i + size] for i in range(0, n, size)]
    headers = [_chunk_header(spec, policy, predictor, chunk) for chunk in chunks]
    path = pathlib.Path(root) / "results" / spec.task / f"{entry}.json"
    results = run_chunks(_run_chunk, (policy, spec.env_id, spec.options, spec.root_seed, predictor, trust_pickle),
                         chunks, headers, path, resume=resume, backend=backend, workers=workers, address=address,
                         progress=progress, desc=f"{spec.task} {entry}")
    write_results(spec, loaded.name, group, seeds, results, path, privileged=loaded.privileged,
                  episode_records=episode_records)
    return path


def fmt_metric(entry: dict[str, Any], episodes: int | None = None) -> str:
    """``value [low, high]`` to 3 decimals (``n/a`` for a metric no episode counts for), and
    ``(n=...)`` when fewer than ``episodes`` episodes count for it."""
    if entry["value"] is None:
        return "n/a"
    low, high = entry["ci95"]
    n = entry.get("n")
    share = f" (n={n})" if episodes is not None and n is not None and n < episodes else ""
    return f"{entry['value']:.3f} [{low:.3f}, {high:.3f}]{share}"


@dataclasses.dataclass(frozen=True)
class Table:
    """A task's spec and its results documents, validated and ranked by the primary metric."""

    spec: BenchmarkSpec
    docs: tuple[dict[str, Any], ...]

    @property
    def ranked(self) -> tuple[dict[str, Any], ...]:
        """The entries that see only what a real hand senses, in rank order."""
        return tuple(d for d in self.docs if not d.get("privileged", False))

    @property
    def references(self) -> tuple[dict[str, Any], ...]:
        """The privileged references (they read the simulator's state), in order, not ranked."""
        return tuple(d for d in self.docs if d.get("privileged", False))

    def groups(self) -> dict[str, tuple[int, dict[str, tuple[float, float] | None]]]:
        """Group name -> (entries, metric -> (mean, sd) of the entries' values; sd 0 for one
        entry; ``None`` if the metric is n/a for every entry)."""
        members: dict[str, list[dict[str, Any]]] = {}
        for doc in self.docs:
            if doc["group"]:
                members.setdefault(doc["group"], []).append(doc)
        out = {}
        for name, docs in sorted(members.items()):
            stats = {}
            for metric in self.spec.metrics:
                values = np.array([d["metrics"][metric.name]["value"] for d in docs
                                   if d["metrics"][metric.name]["value"] is not None])
                stats[metric.name] = None if len(values) == 0 else (
                    float(values.mean()), float(values.std(ddof=1)) if len(values) > 1 else 0.0)
            out[name] = (len(docs), stats)
        return out


def load_tables(root: str | pathlib.Path = "leaderboards") -> list[Table]:
    """Every spec under ``root/specs`` with its results files, each validated against the spec.

    Raises:
        ValueError: ``root`` has no ``specs/`` folder, or a spec or results file is invalid
            (the message names the file).
    """
    root = pathlib.Path(root)
    if not (root / "specs").is_dir():
        raise ValueError(f"leaderboard root {root} has no specs/ folder (expected specs/<Task>.yml and results/<Task>/)")
    tables = []
    for spec_file in sorted((root / "specs").glob("*.yml")):
        spec = load_spec(spec_file.stem, root)
        docs = []
        for path in sorted((root / "results" / spec.task).glob("*.json")):
            try:
                doc = json.loads(path.read_text())
            except (UnicodeDecodeError, json.JSONDecodeError) as error:
                raise ValueError(f"{path}: not a JSON file: {error}") from error
            validate_results(doc, spec, str(path))
            docs.append(doc)
        sign = -1.0 if next(m for m in spec.metrics if m.name == spec.primary).direction == "higher" else 1.0
        docs.sort(key=lambda d: (d.get("privileged", False), np.inf if d["metrics"][spec.primary]["value"] is None
                                 else sign * d["metrics"][spec.primary]["value"], d["entry"]))
        tables.append(Table(spec, tuple(docs)))
    return tables


def render_markdown(tables: list[Table]) -> str:
    """The text of ``README.md``: one ranked table per task, then its groups."""
    lines = ["# Leaderboards", "", "Generated by `softgrasp leaderboard render` from `results/`; do not edit.",
             "Values are means over the spec's seeded episodes with 95 % confidence intervals (Wilson for",
             "rates, percentile bootstrap for means). Each results file follows the JSON Schema",
             "`softgrasp_gym/leaderboard_schema.json` shipped in the package. The same tables, sortable and",
             "with plots: `site/index.html` (`softgrasp leaderboard render --html leaderboards/site`).",
             "Submit a policy in the safe format (`softgrasp export-policy`): loading an SB3 `.zip` runs",
             "pickled code and needs `--trust-pickle`.", ""]
    for table in tables:
        spec, names = table.spec, [m.name for m in table.spec.metrics]
        arrows = {m.name: "↑" if m.direction == "higher" else "↓" for m in spec.metrics}
        lines += [f"## {spec.task} (spec v{spec.spec_version}, `{spec.env_id}`, {spec.episodes} episodes, "
                  f"objects `{spec.object_split['name']}`, ranked by {spec.primary})", ""]
        lines.append("| rank | entry | policy | " + " | ".join(f"{n} {arrows[n]}" for n in names) + " | episodes | commit |")
        lines.append("|" + "---|" * (len(names) + 5))
        for rank, doc in [*enumerate(table.ranked, 1), *(("ref", doc) for doc in table.references)]:
            cells = " | ".join(fmt_metric(doc["metrics"][n], doc["episodes"]) for n in names)
            lines.append(f"| {rank} | {doc['entry']} | `{doc['policy']}` | {cells} | {doc['episodes']} | {doc['commit'][:8]} |")
        if table.references:
            lines += ["", "Rows marked `ref` are privileged references: they read the simulator's state (the "
                      "disturbance's start, the labelled slip onset), so they are ceilings, not ranked with the "
                      "entries that sense only the glove."]
        groups = table.groups()
        if groups:
            lines += ["", "Groups (entries of one method over training seeds): mean +- sd of the entries' values.", "",
                      "| group | entries | " + " | ".join(names) + " |", "|" + "---|" * (len(names) + 2)]
            for name, (count, stats) in groups.items():
                cells = ["n/a" if stats[n] is None else f"{stats[n][0]:.3f} +- {stats[n][1]:.3f}" for n in names]
                lines.append(f"| {name} | {count} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def render(root: str | pathlib.Path = "leaderboards", html: str | pathlib.Path | None = None) -> pathlib.Path:
    """Rebuild ``root/README.md`` from every results file, and the web site in ``html`` if given.

    Every file is validated before anything is written. Returns the README's path.
    """
    from softgrasp_gym.io import check_writable

    root = pathlib.Path(root)
    if html is not None:
        check_writable(html, directory=True)
    tables = load_tables(root)
    if html is not None:
        from softgrasp_gym.leaderboard_site import write_site

        write_site(tables, html)
    path = root / "README.md"
    atomic_write_text(path, render_markdown(tables))
    return path
