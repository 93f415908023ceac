"""Leaderboard entries of ``softgrasp/DualArmRecovery-v0`` and ``-v1``: Averta et al. 2021's figures.

An entry is one of:

* ``no_recovery``: the helper waits at home (:class:`~softgrasp_gym.agents.recovery.NoRecovery`);
  it announces no slip, so every episode's decision is ``success``.
* ``scripted_gru``: the paper's controller (:class:`~softgrasp_gym.agents.recovery.ScriptedRecovery`)
  on the shipped GRU's online trigger (:class:`~softgrasp_gym.wrappers.FailurePredictorObservation`,
  ``predictor``, default ``softhand-averta17-gru1``: 5 Hz FIFO, the same slip class 5 times in a row).
* ``scripted_gru_gated``: ``scripted_gru`` with its trigger gated by the recognised phase
  (:class:`~softgrasp_gym.wrappers.PhaseGate` on :data:`~softgrasp_gym.wrappers.DEFAULT_RECOGNISER`,
  which reads the holder's glove): the GRU's decisions count only once the holder's hand has
  been recognised closed on the object for 1 s.
* ``scripted_oracle``: the same controller on the true onset and direction
  (:class:`~softgrasp_gym.agents.recovery.OracleSlipObservation`).
* ``scripted_always``: the same controller triggered at once in every episode, its catch the
  one the holder's grasp predicts (:class:`~softgrasp_gym.agents.recovery.AlwaysSlipObservation`):
  the baseline a trigger's warning must beat.
* a safe policy directory (``softgrasp export-policy``) of a helper trained on the env; its
  observation wrappers are rebuilt as it was trained (a predictor's trigger, if it observed one,
  is its announced slip).
* a two-agent directory of :mod:`softgrasp_gym.agents.multiagent_training` (``team.json``, a safe
  policy per agent), played on the task's PettingZoo env (:data:`ENV_IDS`).

Every episode is also played without recovery, its *twin*: the holder at the protocol's grip,
the helper at home. The twin is a copy of the env taken before the first step on which the
entry's actions leave the protocol's (for the scripted entries: at the trigger; for learners:
at the first step), stepped on with the protocol's actions, so it is exactly the no-recovery
episode of that seed; its end gives the episode's true class (the holder's whole-trial label:
``success``, ``central`` or ``lateral``; ``None`` on a physics error) and drop time.

Per episode the record holds (``None``: the episode does not count for that metric):
``success`` (held, off the table, never touched it, at the end), ``correct`` (the decision, the
class of the first trigger before the twin's drop or ``success`` without one, equals the true
class), ``regrasp_failure`` (regrasped, among true failures), ``regrasp_correct`` /
``regrasp_central`` / ``regrasp_lateral`` (regrasped, among correctly classified failures, all
and per class: the paper's 87 %, 80 %, 94 %), ``false_intervention`` (the helper left home,
among true successes) and ``trigger_to_contact`` (s from the trigger to the helper's first
touch of the object; the paper's 1.5 s).
"""

from __future__ import annotations

import copy
import dataclasses
import json
import pathlib
import time
from typing import Any

import gymnasium as gym
import numpy as np

from softgrasp_gym.agents.multiagent_training import AgentFeatures
from softgrasp_gym.agents.recovery import AlwaysSlipObservation, NoRecovery, OracleSlipObservation, ScriptedRecovery
from softgrasp_gym.agents.training import ObservationSetup
from softgrasp_gym.physics.labels import CLASSES_3
from softgrasp_gym.tasks.dual_arm_recovery import HELPER, HELPER_HOME, HOLDER, HOLDER_PROTOCOL

#: Gymnasium id -> the PettingZoo env of the same task (:data:`softgrasp_gym.multiagent.ENVS`)
ENV_IDS = {"softgrasp/DualArmRecovery-v0": "dual_arm_recovery_v0",
           "softgrasp/DualArmRecovery-v1": "dual_arm_recovery_v1"}
ENV_ID = "softgrasp/DualArmRecovery-v0"
BASELINES = ("no_recovery", "scripted_gru", "scripted_gru_gated", "scripted_oracle", "scripted_always")
#: the ground-truth and fixed triggers of the scripted entries (setups that are not observation setups)
TRIGGER_WRAPPERS = {"oracle": OracleSlipObservation, "always": AlwaysSlipObservation}
TEAM_FILE = "team.json"
FAILURES = ("central", "lateral")


@dataclasses.dataclass
class Entry:
    """What plays the episodes: ``policies`` maps an agent to an object with SB3's
    ``predict``; ``setups`` to the observation wrappers it needs (``"oracle"`` for the oracle
    trigger, ``"always"`` for the always-on one); ``team`` plays ``env_id``'s PettingZoo env
    (:data:`ENV_IDS`) with both agents, else the helper the Gymnasium env ``env_id``."""

    name: str
    policies: dict[str, Any]
    setups: dict[str, ObservationSetup | str]
    team: bool = False
    env_id: str = ENV_ID


def load_entry(spec: str, env_options: dict[str, Any], predictor: str | None = None, env_id: str = ENV_ID) -> Entry:
    """An entry of ``env_id`` (one of :data:`ENV_IDS`) from a baseline name, a helper's safe
    policy directory or a two-agent directory.

    Raises:
        ValueError: an unknown env id or name, a directory that is neither, a helper trained on
            another env, or a policy whose spaces are not the env's.
    """
    from softgrasp_gym.agents import safe_policy
    from softgrasp_gym.wrappers import DEFAULT_RECOGNISER
    from softgrasp_gym.wrappers.predictor import DEFAULT_PREDICTOR

    if env_id not in ENV_IDS:
        raise ValueError(f"unknown env id {env_id!r}; expected one of {tuple(ENV_IDS)}")
    probe = gym.make(env_id, **env_options)
    space, dt = probe.action_space, probe.unwrapped.dt
    probe.close()
    if spec == "no_recovery":
        return Entry(spec, {HELPER: NoRecovery(space)}, {HELPER: ObservationSetup()}, env_id=env_id)
    if spec == "scripted_gru":
        name = predictor or DEFAULT_PREDICTOR
        return Entry(f"{spec} ({name})", {HELPER: ScriptedRecovery(space, control_dt=dt)},
                     {HELPER: ObservationSetup(predictor=name)}, env_id=env_id)
    if spec == "scripted_gru_gated":
        name = predictor or DEFAULT_PREDICTOR
        return Entry(f"{spec} ({name}, {DEFAULT_RECOGNISER})", {HELPER: ScriptedRecovery(space, control_dt=dt)},
                     {HELPER: ObservationSetup(predictor=name, phase_gate=DEFAULT_RECOGNISER)}, env_id=env_id)
    if spec == "scripted_oracle":
        return Entry(spec, {HELPER: ScriptedRecovery(space, control_dt=dt)}, {HELPER: "oracle"}, env_id=env_id)
    if spec == "scripted_always":
        return Entry(spec, {HELPER: ScriptedRecovery(space, control_dt=dt)}, {HELPER: "always"}, env_id=env_id)
    path = pathlib.Path(spec)
    if (path / TEAM_FILE).is_file():
        team = json.loads((path / TEAM_FILE).read_text())
        policies, setups = {}, {}
        for agent in (HOLDER, HELPER):
            policy, config = safe_policy.load_safe_policy(path / team["agents"][agent])
            policies[agent], setups[agent] = policy, ObservationSetup(**config["observation"])
        return Entry(team.get("name", path.name), policies, setups, team=True, env_id=env_id)
    if safe_policy.is_safe_policy(path):
        policy, config = safe_policy.load_safe_policy(path)
        if config["env_id"] != env_id:
            raise ValueError(f"{spec} was trained on {config['env_id']!r}, not on {env_id!r}")
        setup = ObservationSetup(**config["observation"])
        env = setup.wrap(gym.make(env_id, **env_options))
        try:
            if policy.observation_space != env.observation_space or policy.action_space != env.action_space:
                raise ValueError(f"{spec} observes {policy.observation_space} and acts in {policy.action_space}; "
                                 f"the env gives {env.observation_space} and expects {env.action_space}")
        finally:
            env.close()
        suffix = f" (+ predictor {setup.predictor})" if setup.predictor else ""
        return Entry(config["name"] + suffix, {HELPER: policy}, {HELPER: setup}, env_id=env_id)
    raise ValueError(f"unknown entry {spec!r}; expected one of {BASELINES}, a helper's safe policy directory "
                     f"or a two-agent directory with {TEAM_FILE}")


def _trigger(obs: dict[str, np.ndarray]) -> str | None:
    """The slip class a trigger announces in this observation, or None."""
    if "failure_trigger" not in obs or float(obs["failure_trigger"][0]) <= 0.5:
        return None
    return CLASSES_3[int(np.argmax(obs["failure_probs"]))]


def _finish_twin(twin, team: bool) -> dict[str, Any]:
    """Step a copy of the env with the protocol's actions to its end; its last info."""
    while True:
        if team:
            _, _, terminations, truncations, infos = twin.step({HOLDER: HOLDER_PROTOCOL, HELPER: HELPER_HOME})
            info, done = infos[HELPER], any(terminations.values()) or any(truncations.values())
        else:
            _, _, terminated, truncated, info = twin.step(HELPER_HOME)
            done = terminated or truncated
        if done:
            return info


def play_episode(entry: Entry, env_options: dict[str, Any], seed: int) -> dict[str, Any]:
    """One seeded episode of ``entry`` and its twin; the record (see the module doc)."""
    if entry.team:
        from softgrasp_gym.multiagent import ENVS

        base = ENVS[ENV_IDS[entry.env_id]].parallel_env(**env_options)
        window = base.observation_space(HELPER)["imu"].shape[0]
        features = {agent: AgentFeatures(entry.setups[agent], window) for agent in (HOLDER, HELPER)}
        raw, infos = base.reset(seed=seed)
        obs = {agent: features[agent].reset(raw[agent]) for agent in raw}
        info = infos[HELPER]
    else:
        setup = entry.setups[HELPER]
        inner = gym.make(entry.env_id, **env_options)
        env = TRIGGER_WRAPPERS[setup](inner) if isinstance(setup, str) else setup.wrap(inner)
        base = env.unwrapped
        helper_obs, info = env.reset(seed=seed)
        obs = {HELPER: helper_obs}
    home = {HOLDER: HOLDER_PROTOCOL, HELPER: HELPER_HOME}
    twin, start, done, steps = None, True, False, 0
    trigger_time = trigger_class = None
    while not done:
        actions = {}
        for agent, policy in entry.policies.items():
            batch = {key: np.asarray(value)[None] for key, value in obs[agent].items()}
            actions[agent] = np.asarray(policy.predict(batch, None, np.array([start]), deterministic=True)[0][0])
        if twin is None and any(not np.array_equal(actions[a], home[a]) for a in actions):
            twin = copy.deepcopy(base)  # the no-recovery episode from here on
        if entry.team:
            raw, _, terminations, truncations, infos = base.step(actions)
            obs = {agent: features[agent].step(raw[agent]) for agent in raw}
            info, done = infos[HELPER], any(terminations.values()) or any(truncations.values())
        else:
            helper_obs, _, terminated, truncated, info = env.step(actions[HELPER])
            obs, done = {HELPER: helper_obs}, terminated or truncated
        start, steps = False, steps + 1
        announced = _trigger(obs[HELPER])
        if trigger_time is None and announced is not None:
            trigger_time, trigger_class = float(info["time"]), announced
    truth_info = info if twin is None else _finish_twin(twin, entry.team)
    base.close()
    trial = truth_info.get("trial")
    truth = None if trial is None else trial["class3"]
    truth_drop = None if trial is None else trial["drop_time"]
    in_time = trigger_time is not None and (truth_drop is None or trigger_time <= truth_drop)
    decision = trigger_class if in_time else "success"
    correct = None if truth is None else decision == truth
    failure = truth in FAILURES
    regrasped = bool(info["regrasped"])
    contact = info["helper_contact_time"]
    return {
        "seed": seed,
        "object": info["object"],
        "scenario": info["scenario"],
        "steps": steps,
        "success": bool(info["is_success"]),
        "dropped": bool(info["dropped"]),
        "regrasped": regrasped,
        "held_by": info["held_by"],
        "intervened": bool(info["intervened"]),
        "physics_error": info.get("physics_error"),
        "truth": truth,
        "truth_onset": None if trial is None else trial["onset_time"],
        "truth_drop": truth_drop,
        "twin_physics_error": truth_info.get("physics_error"),
        "trigger_time": trigger_time,
        "trigger_class": trigger_class,
        "decision": decision,
        "contact_time": contact,
        "correct": correct,
        "regrasp_failure": regrasped if failure else None,
        "regrasp_correct": regrasped if failure and correct else None,
        "regrasp_central": regrasped if truth == "central" and correct else None,
        "regrasp_lateral": regrasped if truth == "lateral" and correct else None,
        "false_intervention": bool(info["intervened"]) if truth == "success" else None,
        "trigger_to_contact": (contact - trigger_time) if trigger_time is not None and contact is not None
                              and contact >= trigger_time else None,
    }


def _run_chunk(spec: str, options: dict[str, Any], predictor: str | None, env_id: str,
               seeds: list[int]) -> dict[str, Any]:
    """The records of ``seeds`` and the seconds they took (one task of :func:`run_entry`)."""
    import torch

    torch.set_num_threads(1)
    entry = load_entry(spec, options, predictor, env_id)
    start = time.perf_counter()
    records = [play_episode(entry, options, seed) for seed in seeds]
    return {"records": records, "seconds": time.perf_counter() - start}


def run_entry(task: str, entry: str, policy: str, *, root: str | pathlib.Path = "leaderboards",
              group: str | None = None, predictor: str | None = None, episodes: int | None = None,
              workers: int = 1, resume: bool = False, progress: bool = True) -> pathlib.Path:
    """Evaluate ``policy`` on the spec ``task`` (a spec of one of :data:`ENV_IDS`) and write
    ``results/<task>/<entry>.json`` and the episodes' records beside it
    (``<entry>.episodes.jsonl``). Chunks of 10 episodes run on ``workers`` local processes,
    each written atomically to ``results/<task>/.<entry>.parts/`` (``resume`` continues a
    killed run); nothing else is written unless the evaluation finished and its document
    passed the schema.
    """
    from softgrasp_gym.agents.evaluation import episode_seeds
    from softgrasp_gym.leaderboard import EPISODES_PER_TASK, load_spec, run_chunks, write_results
    from softgrasp_gym.parallel import check_backend

    if not entry or not all(c.isalnum() or c in "-_." for c in entry):
        raise ValueError(f"entry name {entry!r} must be non-empty letters, digits, '-', '_' or '.'")
    check_backend("local", workers, None)
    spec = load_spec(task, root)
    if spec.env_id not in ENV_IDS:
        raise ValueError(f"spec {task} is for {spec.env_id}, not one of {tuple(ENV_IDS)}")
    n = spec.episodes if episodes is None else episodes
    seeds = episode_seeds(spec.root_seed, n)
    loaded = load_entry(policy, spec.options, predictor, spec.env_id)  # a bad policy fails before any episode
    chunks = [seeds[i : i + EPISODES_PER_TASK] for i in range(0, n, EPISODES_PER_TASK)]
    headers = [{"task": spec.task, "spec_version": spec.spec_version, "env_id": spec.env_id, "policy": str(policy),
                "predictor": predictor, "seeds": chunk} for chunk in chunks]
    path = pathlib.Path(root) / "results" / spec.task / f"{entry}.json"
    results = run_chunks(_run_chunk, (policy, spec.options, predictor, spec.env_id), chunks, headers, path,
                         resume=resume, backend="local", workers=workers, address=None, progress=progress, desc=f"{spec.task} {entry}")
    write_results(spec, loaded.name, group, seeds, results, path, episode_records=True)
    return path
