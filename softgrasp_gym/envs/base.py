"""Mechanics shared by the single-hand tasks: options, actions, observations, rendering.

A task subclasses :class:`SoftGraspEnv` once and supplies its initial state and its reward
and termination (``_initial_state`` and ``_evaluate``). Everything else (action checks, the
wrist's bounded-speed impedance target, the IMU observation window, physics-error handling,
rendering) lives here so that every task behaves the same.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from softgrasp_gym.envs.core import GraspSimulation, PhysicsError
from softgrasp_gym.envs.options import TaskOptions
from softgrasp_gym.models.objects import OBJECTS
from softgrasp_gym.physics.labels import GraspLabeler
from softgrasp_gym.physics.scenarios import apply_scenario, draw_scenario
from softgrasp_gym.physics.slip import SlipVibration

MAX_WRIST_SPEED = 0.25  # m/s at |action| = 1
MAX_WRIST_ROTATION_SPEED = 1.5  # rad/s at |action| = 1
MAX_TARGET_LEAD = 0.03  # m: the impedance target never runs further ahead of the wrist
WORKSPACE_LOW = np.array([-0.35, -0.35, 0.0])
WORKSPACE_HIGH = np.array([0.35, 0.35, 0.5])
RENDER_SIZE = (240, 320)  # height, width


def check_action(action: Any, space: spaces.Box) -> np.ndarray:
    """Validate an action before anything is stepped, then clip it into the space."""
    array = np.asarray(action, dtype=np.float64)
    if array.shape != space.shape:
        raise ValueError(f"action has shape {array.shape}, expected {space.shape}")
    if not np.isfinite(array).all():
        bad = np.flatnonzero(~np.isfinite(array)).tolist()
        raise ValueError(f"action contains NaN or inf at indices {bad}: {array.tolist()}")
    return np.clip(array, space.low, space.high)


def rotate_quat(quat: np.ndarray, rotvec: np.ndarray) -> np.ndarray:
    """Apply a world-frame rotation vector to a unit quaternion (wxyz)."""
    delta = np.empty(4)
    angle = float(np.linalg.norm(rotvec))
    if angle < 1e-12:
        return quat.copy()
    mujoco.mju_axisAngle2Quat(delta, rotvec / angle, angle)
    out = np.empty(4)
    mujoco.mju_mulQuat(out, delta, quat)
    mujoco.mju_normalize4(out)
    return out


class SoftGraspEnv(gym.Env):
    """Base of the single-hand soft grasping tasks (see the task classes for their docs)."""

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 70}

    def __init__(self, render_mode: str | None = None, **options: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"unknown render_mode {render_mode!r}; expected one of {self.metadata['render_modes']}"
            )
        self.render_mode = render_mode
        self.options = TaskOptions.from_kwargs(options)
        self.sim = GraspSimulation(
            hand=self.options.hand,
            imu_layout=self.options.imu_layout,
            scene=self.options.scene,
            noise=self.options.noise_spec,
            imu_window=self.options.imu_window,
        )
        self.control_dt = self.sim.control_dt
        self.n_imu = len(self.sim.compiled(self.options.objects[0]).blueprint.imu_sites)
        self.action_space = self._make_action_space()
        self.observation_space = self._make_observation_space()
        self.labeler = GraspLabeler(self.options.labels)
        self._labels: dict[str, Any] = {}
        self._renderer: mujoco.Renderer | None = None
        self._viewer = None
        self._last_obs: dict[str, np.ndarray] | None = None

    @property
    def dt(self) -> float:
        """Control period (s): one env step, one IMU sample, 1/70 s (Gymnasium MujocoEnv's name)."""
        return self.control_dt

    # -- spaces -------------------------------------------------------------------------
    def _make_action_space(self) -> spaces.Box:
        """Wrist linear (3) and angular (3) velocity as fractions of the maximum, closure."""
        return spaces.Box(-1.0, 1.0, shape=(7,), dtype=np.float32)

    def _make_observation_space(self) -> spaces.Dict:
        window = self.options.imu_window
        entries = {
            "imu": spaces.Box(-np.inf, np.inf, shape=(window, self.n_imu, 6), dtype=np.float32),
            "closure": spaces.Box(0.0, 1.0, shape=(1,), dtype=np.float32),
            "effort": spaces.Box(0.0, 1.0, shape=(1,), dtype=np.float32),
            "wrist_pos": spaces.Box(
                (WORKSPACE_LOW - 0.1).astype(np.float32),
                (WORKSPACE_HIGH + 0.1).astype(np.float32),
                dtype=np.float32,
            ),
            "wrist_quat": spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32),
        }
        if self.options.privileged:
            entries["object_pos"] = spaces.Box(-np.inf, np.inf, shape=(3,), dtype=np.float32)
            entries["object_quat"] = spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
        return spaces.Dict(entries)

    # -- hooks for tasks ----------------------------------------------------------------
    def _initial_state(self, object_name: str) -> dict[str, Any]:
        """Per-episode initial conditions drawn from ``self.np_random``."""
        raise NotImplementedError

    def _evaluate(self, action: np.ndarray) -> tuple[dict[str, float], bool, dict[str, Any]]:
        """Reward terms, termination and task info after a step."""
        raise NotImplementedError

    def _on_reset(self) -> None:
        """Reset task bookkeeping after the simulation is placed."""

    def _mass_range(self, object_name: str) -> tuple[float, float]:
        """Range of the object's total mass (kg) this episode is drawn from."""
        return self.options.mass_range or self.options.default_mass(object_name)

    def _scenario_mass(self, object_name: str, mass: float, scenario) -> float:
        """The object's mass once the scenario is applied (``mass`` adds to the base mass)."""
        if scenario.added_mass is not None:
            return OBJECTS[object_name].base_mass + scenario.added_mass
        return mass

    def _apply_action(self, action: np.ndarray) -> float:
        """Act on the wrist target; return the closure command in [0, 1] for this step."""
        self._move_wrist(action[:6])
        return 0.5 * (action[6] + 1.0)

    def _failure_info(self) -> dict[str, Any]:
        """Task info to report when an episode ends on a physics error."""
        return {"is_success": False}

    # -- gymnasium API ------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if options:
            raise ValueError(f"reset options are not supported, got {sorted(options)}")
        rng = self.np_random
        object_name = self.options.objects[int(rng.integers(len(self.options.objects)))]
        obj = OBJECTS[object_name]
        lo, hi = self._mass_range(object_name)
        mass = float(rng.uniform(lo, hi))
        flo, fhi = self.options.friction_range or (obj.friction, obj.friction)
        friction = float(rng.uniform(flo, fhi))
        scenarios = self.options.scenario
        scenario = draw_scenario(scenarios[int(rng.integers(len(scenarios)))], self.options.scenario_spec, rng)
        mass = self._scenario_mass(object_name, mass, scenario)
        state = self._initial_state(object_name)
        self.sim.reset(rng, object_name, mass, friction, **state)
        apply_scenario(self.sim, scenario)
        if self.options.slip_vibration is not False:
            spec = None if self.options.slip_vibration is True else self.options.slip_vibration
            vibration = SlipVibration(spec, randomize=True)
            vibration.reset(rng)
            self.sim.perturbations.append(vibration)
        self.labeler.reset()
        self._labels = self.labeler.update(self.sim)
        self._episode = {
            "object": object_name,
            "mass": mass,
            "friction": friction,
            "scenario": scenario.name,
            "scenario_params": scenario.as_dict(),
        }
        self._on_reset()
        self._last_obs = self._observation()
        return self._last_obs, self._info({})

    def step(self, action):
        if self._last_obs is None:
            raise RuntimeError("call reset() before step() (and after a physics error)")
        action = check_action(action, self.action_space)
        closure = self._apply_action(action)
        try:
            self.sim.step(closure)
        except PhysicsError as error:
            terms = {name: 0.0 for name in self.reward_terms}
            info = self._info({**self._failure_info(), "physics_error": str(error), "reward_terms": terms})
            last_good, self._last_obs = self._last_obs, None
            return last_good, 0.0, False, True, info
        self._labels = self.labeler.update(self.sim)
        terms, terminated, task_info = self._evaluate(action)
        reward = float(sum(terms.values()))
        self._last_obs = self._observation()
        if self.render_mode == "human":
            self.render()
        return self._last_obs, reward, terminated, False, self._info({"reward_terms": terms, **task_info})

    def _move_wrist(self, velocity: np.ndarray) -> None:
        """Advance the impedance target with bounded speed, never far ahead of the wrist."""
        pos, quat = self.sim.wrist_target()
        wrist, _ = self.sim.wrist_pose()
        pos = pos + velocity[:3] * MAX_WRIST_SPEED * self.control_dt
        pos = np.clip(pos, wrist - MAX_TARGET_LEAD, wrist + MAX_TARGET_LEAD)
        pos = np.clip(pos, WORKSPACE_LOW, WORKSPACE_HIGH)
        quat = rotate_quat(quat, velocity[3:6] * MAX_WRIST_ROTATION_SPEED * self.control_dt)
        self.sim.set_wrist_target(pos, quat)

    def _observation(self) -> dict[str, np.ndarray]:
        wrist_pos, wrist_quat = self.sim.wrist_pose()
        effort = self.sim.effort() / self.sim.compiled(self.sim.object_name).max_force
        obs = {
            "imu": self.sim.glove.observation(),
            "closure": np.array([self.sim.closure()], dtype=np.float32),
            "effort": np.array([np.clip(effort, 0.0, 1.0)], dtype=np.float32),
            "wrist_pos": np.clip(wrist_pos, WORKSPACE_LOW - 0.1, WORKSPACE_HIGH + 0.1).astype(np.float32),
            "wrist_quat": wrist_quat.astype(np.float32),
        }
        if self.options.privileged:
            obj_pos, obj_quat = self.sim.object_pose()
            obs["object_pos"] = obj_pos.astype(np.float32)
            obs["object_quat"] = obj_quat.astype(np.float32)
        return obs

    def _info(self, extra: dict[str, Any]) -> dict[str, Any]:
        return {
            **self._episode,
            "scenario_params": dict(self._episode["scenario_params"]),  # infos share nothing
            "time": self.sim.time,
            "imu_clean": self.sim.glove.clean.copy(),
            "labels": dict(self._labels),
            **extra,
        }

    # -- rendering ----------------------------------------------------------------------
    def render(self):
        if self.render_mode == "rgb_array":
            model = self.sim.model
            if self._renderer is None or self._renderer.model is not model:
                if self._renderer is not None:
                    self._renderer.close()
                self._renderer = mujoco.Renderer(model, *RENDER_SIZE)
            self._renderer.update_scene(self.sim.data, camera="front")
            return self._renderer.render()
        if self.render_mode == "human":
            from mujoco import viewer

            if self._viewer is None:
                self._viewer = viewer.launch_passive(self.sim.model, self.sim.data)
            self._viewer.sync()
        return None

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_renderer"] = None
        state["_viewer"] = None
        return state
