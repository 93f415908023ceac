"""Run one dataset trial: the scripted grasp under a scenario, recorded at 70 Hz."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np

from softgrasp_gym.controllers.scripted import ScriptedGrasp, ScriptedGraspConfig
from softgrasp_gym.datasets.protocols import DEFAULT_PHYSICS, PULL_STIFFNESS, TRIAL_ENVS, TrialSpec, trial_duration
from softgrasp_gym.envs.adapter import check_action
from softgrasp_gym.physics.labels import CLASSES_3, PHASES, TrialLabels, per_sample_labels
from softgrasp_gym.physics.scenarios import ScenarioSpec
from softgrasp_gym.physics.versions import PhysicsSpec


@dataclasses.dataclass
class TrialRecord:
    """One recorded trial. Arrays have one row per 70 Hz sample.

    Attributes:
        imu: ``(T, n_imu, 6)`` float32 glove readings (noise included) in SI units.
        y: ``(T,)`` uint8 per-sample failure label (Arapi 2020).
        phase: ``(T,)`` uint8 index into :data:`~softgrasp_gym.physics.labels.PHASES`.
        closure: ``(T,)`` float32 closure encoder.
        wrist_pose, object_pose: ``(T, 7)`` float32 position + quaternion (wxyz), world.
        time: ``(T,)`` float64 sample times (s).
        labels: the whole-trial labels.
        meta: trial metadata (spec fields, mass, friction, scenario parameters).
    """

    imu: np.ndarray
    y: np.ndarray
    phase: np.ndarray
    closure: np.ndarray
    wrist_pose: np.ndarray
    object_pose: np.ndarray
    time: np.ndarray
    labels: TrialLabels
    meta: dict


def make_trial_env(spec: TrialSpec, physics: str | PhysicsSpec = DEFAULT_PHYSICS) -> gym.Env:
    """The GraspLift env of ``physics`` (a version name, or a :class:`PhysicsSpec` to try one
    out) configured for a trial (unwrapped: the trial ignores termination)."""
    scenario_spec = ScenarioSpec(
        pull_angles=spec.pull_angles,
        **({"weak_effort": spec.weak_effort} if spec.weak_effort is not None else {}),
        **({"weak_ramp": spec.weak_ramp} if spec.weak_ramp is not None else {}),
        **({"pull_force": spec.pull_force, "pull_stiffness": PULL_STIFFNESS} if spec.pull_force is not None else {}),
        **({"pull_delay": spec.pull_delay} if spec.pull_delay is not None else {}),
    )
    env = gym.make(
        TRIAL_ENVS[physics if isinstance(physics, str) else DEFAULT_PHYSICS],
        physics=physics,
        hand=spec.hand,
        imu_layout=spec.imu_layout,
        objects=spec.object,
        grasp=spec.grasp,
        scenario=spec.scenario,
        scenario_spec=scenario_spec,
        mass_range=spec.mass_range,
        imu_window=1,
    )
    return env.unwrapped


def scripted_controller(grasp: str, lift_speed: float, control_dt: float) -> ScriptedGrasp:
    """The controller of a trial. It is feed-forward: its ``k``-th command depends only on
    these arguments and ``k``, so a stored trial's commands can be replayed exactly."""
    return ScriptedGrasp(grasp, control_dt, ScriptedGraspConfig(lift_speed=lift_speed))


def run_trial(spec: TrialSpec, duration: float | None = None,
              physics: str | PhysicsSpec = DEFAULT_PHYSICS) -> TrialRecord:  # fmt: skip
    """Run the scripted grasp on ``physics`` for ``duration`` seconds (default: the
    protocol's) and record it.

    Raises:
        PhysicsError: if the simulation diverged; the caller decides what to do.
    """
    env = make_trial_env(spec, physics)
    _, info = env.reset(seed=spec.env_seed)
    sim, task = env.sim, env.task
    policy = scripted_controller(spec.grasp, spec.lift_speed, env.control_dt)
    duration = trial_duration(spec.protocol) if duration is None else duration
    n = int(round(duration / env.control_dt))
    imu = np.empty((n, sim.glove.n_imu, 6), dtype=np.float32)
    phase = np.empty(n, dtype=np.uint8)
    closure = np.empty(n, dtype=np.float32)
    wrist = np.empty((n, 7), dtype=np.float32)
    obj = np.empty((n, 7), dtype=np.float32)
    time = np.empty(n)
    # the env's step without what a trial does not record (reward, observation window, info,
    # the primitive labeller): the same physics and labels, bit for bit, at 0.9 of the time
    for k in range(n):
        action = check_action(policy(None), env.action_space)  # feed-forward: no observation read
        sim.step(task.before_step(action))  # PhysicsError propagates: the caller retries
        task.after_step()
        imu[k] = sim.glove.reading
        phase[k] = PHASES.index(task.labels["phase"])
        closure[k] = sim.closure()
        wrist[k, :3], wrist[k, 3:] = sim.wrist_pose()
        obj[k, :3], obj[k, 3:] = sim.object_pose()
        time[k] = sim.time
    touched, on_table = sim.touch()
    labels = task.labeler.finish(held_at_end=touched and not on_table)
    env.close()
    meta = {
        **dataclasses.asdict(spec),
        "mass": info["mass"],
        "friction": info["friction"],
        "scenario_params": info["scenario_params"],
        "class3_index": CLASSES_3.index(labels.class3) if labels.class3 is not None else -1,
    }
    return TrialRecord(
        imu=imu,
        y=per_sample_labels(n, labels),
        phase=phase,
        closure=closure,
        wrist_pose=wrist,
        object_pose=obj,
        time=time,
        labels=labels,
        meta=meta,
    )
