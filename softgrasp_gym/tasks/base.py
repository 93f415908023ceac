"""What every single-hand task shares, with no Gymnasium environment code in it.

A task (dm_control's ``Task``) owns its simulation, its labeller and the episode draw; the
Gymnasium adapter (:mod:`softgrasp_gym.envs.adapter`) only validates actions, calls the
methods below in this order and packs their results:

1. ``initialize_episode(rng)`` at reset: draw object, mass, friction and scenario, place the
   object and the wrist (``initial_wrist``), let them settle, set the scenario and the slip
   vibration up, then ``start(rng)`` (a task's own bookkeeping, e.g. SlipHold's pre-grasp);
2. per step: ``before_step(action)`` (wrist target, closure command), the physics,
   ``after_step()`` (labels), ``evaluate(action)`` (reward terms, termination, task info);
3. ``observation()`` and ``info(extra)`` after each of them.

Subclasses set ``reward_terms``, ``option_defaults`` (their ``gym.make`` defaults) and
``payload_at_reset`` (whether a scenario's added mass is part of the object from the
start), and implement ``initial_wrist``, ``start``, ``before_step`` and ``evaluate``;
``action_space``, ``observation_space`` and ``observation`` have shared defaults.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces

from softgrasp_gym.controllers.wrist import WORKSPACE_HIGH, WORKSPACE_LOW, move_wrist
from softgrasp_gym.models.objects import OBJECTS
from softgrasp_gym.models.scene import SINGLE_HAND, Manipulator
from softgrasp_gym.physics.labels import GraspLabeler
from softgrasp_gym.physics.primitive_labels import PrimitiveLabeler
from softgrasp_gym.physics.scenarios import draw_scenario
from softgrasp_gym.physics.slip import SlipVibration
from softgrasp_gym.sim import GraspSimulation, ObjectPlacement
from softgrasp_gym.sim.scalar import clip
from softgrasp_gym.tasks.options import TaskOptions

WRIST_POS_LOW = WORKSPACE_LOW - 0.1  # m: the bounds of the wrist_pos observation
WRIST_POS_HIGH = WORKSPACE_HIGH + 0.1


def draw_episode(options: TaskOptions, rng: np.random.Generator) -> tuple[str, float, float, Any]:
    """An episode's object (uniform over ``options.objects``), its mass and friction (uniform
    over the options' ranges, or the object's defaults) and its failure scenario (uniform over
    ``options.scenario``, parameters drawn from ``options.scenario_spec``), in this order from
    ``rng``."""
    object_name = options.objects[int(rng.integers(len(options.objects)))]
    obj = OBJECTS[object_name]
    lo, hi = options.mass_range or options.default_mass(object_name)
    mass = float(rng.uniform(lo, hi))
    flo, fhi = options.friction_range or (obj.friction, obj.friction)
    friction = float(rng.uniform(flo, fhi))
    scenarios = options.scenario
    scenario = draw_scenario(scenarios[int(rng.integers(len(scenarios)))], options.scenario_spec, rng)
    return object_name, mass, friction, scenario


def set_up_perturbations(sim: GraspSimulation, scenario, options: TaskOptions, rng: np.random.Generator) -> None:
    """An episode's forces beyond the controller's, after ``sim.reset``: the failure scenario,
    the physics version's contact model, and (unless ``slip_vibration=False``) the slip
    vibration with its per-episode draw from ``rng``."""
    scenario.setup(sim)
    sim.perturbations.extend(options.physics.perturbations())
    if options.slip_vibration is not False:
        spec = None if options.slip_vibration is True else options.slip_vibration
        vibration = SlipVibration(spec, randomize=True)
        vibration.reset(rng)
        sim.perturbations.append(vibration)


class Task:
    """Base of the single-hand soft grasping tasks (see the task classes for their docs)."""

    reward_terms: ClassVar[tuple[str, ...]] = ()
    option_defaults: ClassVar[Mapping[str, Any]] = {}
    payload_at_reset: ClassVar[bool] = True

    def __init__(self, options: TaskOptions) -> None:
        self.options = options
        self.sim = GraspSimulation(
            manipulators=[Manipulator(SINGLE_HAND, options.hand_builder(), options.mount)],
            imu_layout=options.imu_layout,
            scene=options.scene,
            noise=options.noise_spec,
            imu_window=options.imu_window,
        )
        self.control_dt = self.sim.control_dt
        self.n_imu = len(self.sim.compiled(options.objects[0]).blueprint.imu_sites)
        self.labeler = GraspLabeler(options.labels)
        self.primitive_labeler = PrimitiveLabeler()
        self.labels: dict[str, Any] = {}
        self.episode: dict[str, Any] = {}
        self.scenario = None

    # -- spaces -------------------------------------------------------------------------
    def action_space(self) -> spaces.Box:
        """Wrist linear (3) and angular (3) velocity as fractions of the maximum, closure."""
        return spaces.Box(-1.0, 1.0, shape=(7,), dtype=np.float32)

    def observation_space(self) -> spaces.Dict:
        window = self.options.imu_window
        entries = {
            "imu": spaces.Box(-np.inf, np.inf, shape=(window, self.n_imu, 6), dtype=np.float32),
            "closure": spaces.Box(0.0, 1.0, shape=(1,), dtype=np.float32),
            "effort": spaces.Box(0.0, 1.0, shape=(1,), dtype=np.float32),
            "wrist_pos": spaces.Box(
                WRIST_POS_LOW.astype(np.float32), WRIST_POS_HIGH.astype(np.float32), dtype=np.float32
            ),
            "wrist_quat": spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32),
        }
        if self.options.privileged:
            entries["object_pos"] = spaces.Box(-np.inf, np.inf, shape=(3,), dtype=np.float32)
            entries["object_quat"] = spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
        return spaces.Dict(entries)

    # -- episode ------------------------------------------------------------------------
    def initialize_episode(self, rng: np.random.Generator) -> None:
        """Draw and place a new episode, then ``start`` it (see the module doc)."""
        options = self.options
        object_name, mass, friction, scenario = draw_episode(options, rng)
        obj = OBJECTS[object_name]
        if self.payload_at_reset and scenario.added_mass is not None:
            mass = obj.base_mass + scenario.added_mass
        wrist = self.initial_wrist(object_name, rng)
        placement = ObjectPlacement(object_name, mass, friction, yaw=wrist.pop("object_yaw"))
        self.sim.reset(rng, [placement], {SINGLE_HAND: (wrist["wrist_pos"], wrist["wrist_quat"])})
        set_up_perturbations(self.sim, scenario, options, rng)
        self.labeler.reset()
        self.primitive_labeler.reset()
        self.labels = self.labeler.update(self.sim)
        self.scenario = scenario
        self.episode = {
            "object": object_name,
            "mass": mass,
            "friction": friction,
            "scenario": scenario.name,
            "scenario_params": scenario.as_dict(),
        }
        self.start(rng)

    def initial_wrist(self, object_name: str, rng: np.random.Generator) -> dict[str, Any]:
        """``wrist_pos``, ``wrist_quat`` and the object's ``object_yaw`` for a new episode."""
        raise NotImplementedError

    def start(self, rng: np.random.Generator) -> None:
        """The task's own episode start, once the scene is placed and settled."""

    # -- steps --------------------------------------------------------------------------
    def before_step(self, action: np.ndarray) -> float:
        """Act on the wrist target; return the closure command in [0, 1] for this step."""
        move_wrist(self.sim, action[:6])
        return 0.5 * (action[6] + 1.0)

    def after_step(self) -> None:
        """Label the new sample."""
        self.labels = self.labeler.update(self.sim)

    def evaluate(self, action: np.ndarray) -> tuple[dict[str, float], bool, dict[str, Any]]:
        """Reward terms, termination and task info after a step."""
        raise NotImplementedError

    def failure_info(self) -> dict[str, Any]:
        """Task info to report when an episode ends on a physics error."""
        return {"is_success": False}

    # -- readings -----------------------------------------------------------------------
    def observation(self) -> dict[str, np.ndarray]:
        sim = self.sim
        obs = self.hand_observation(sim.effort() / sim.max_force())
        wrist_pos, wrist_quat = sim.wrist_pose()
        obs["wrist_pos"] = wrist_pos.clip(WRIST_POS_LOW, WRIST_POS_HIGH).astype(np.float32)
        obs["wrist_quat"] = wrist_quat.astype(np.float32)
        self.add_object_observation(obs)
        return obs

    def hand_observation(self, effort: float) -> dict[str, np.ndarray]:
        """``imu``, ``closure`` and ``effort`` (the motor's force as a fraction, clipped to [0, 1])."""
        sim = self.sim
        return {
            "imu": sim.glove.observation(),
            "closure": np.array([sim.closure()], dtype=np.float32),
            "effort": np.array([clip(effort, 0.0, 1.0)], dtype=np.float32),
        }

    def add_object_observation(self, obs: dict[str, np.ndarray]) -> None:
        """With ``privileged=True``: add ``object_pos`` and ``object_quat`` to ``obs``."""
        if self.options.privileged:
            obj_pos, obj_quat = self.sim.object_pose()
            obs["object_pos"] = obj_pos.astype(np.float32)
            obs["object_quat"] = obj_quat.astype(np.float32)

    def info(self, extra: dict[str, Any]) -> dict[str, Any]:
        return {
            **self.episode,
            "scenario_params": dict(self.episode["scenario_params"]),  # infos share nothing
            "time": self.sim.time,
            "imu_clean": self.sim.glove.clean.copy(),
            "labels": {**self.labels, "action_primitive": self.primitive_labeler.update(self.sim)},
            **extra,
        }
