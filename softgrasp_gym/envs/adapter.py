"""The Gymnasium adapter: one ``gym.Env`` over any task of :mod:`softgrasp_gym.tasks`.

The adapter validates actions, seeds the task, turns a physics error into a truncation,
renders, and exposes Gymnasium's MujocoEnv names (``model``, ``data``, ``dt``). Everything
a task decides (spaces, episode start, reward, termination) lives in the task.
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from softgrasp_gym.sim import PhysicsError
from softgrasp_gym.sim.rendering import ModelRenderer
from softgrasp_gym.tasks.base import Task
from softgrasp_gym.tasks.options import TaskOptions

RENDER_SIZE = (240, 320)  # height, width


def check_action(action: Any, space: spaces.Box | spaces.Discrete) -> np.ndarray:
    """Validate an action before anything is stepped, then clip it into a Box space (a
    Discrete action outside the space is an error: categories are not clipped)."""
    if isinstance(space, spaces.Discrete):
        return _check_discrete(action, space)
    array = np.asarray(action, dtype=np.float64)
    if array.shape != space.shape:
        raise ValueError(f"action has shape {array.shape}, expected {space.shape}")
    if not np.isfinite(array).all():
        bad = np.flatnonzero(~np.isfinite(array)).tolist()
        raise ValueError(f"action contains NaN or inf at indices {bad}: {array.tolist()}")
    return array.clip(space.low, space.high)


def _check_discrete(action: Any, space: spaces.Discrete) -> np.ndarray:
    try:
        array = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"action {action!r} is not a number") from None
    if array.shape != ():
        raise ValueError(f"action has shape {array.shape}, expected () (one index of {space})")
    value = float(array)
    if not np.isfinite(value):
        raise ValueError(f"action contains NaN or inf: {value}")
    lo, hi = int(space.start), int(space.start + space.n)
    if value != int(value) or not lo <= value < hi:
        raise ValueError(f"action {value!r} is not an integer in [{lo}, {hi})")
    return np.array(int(value), dtype=np.int64)


class SoftGraspEnv(gym.Env):
    """Gymnasium env of one task class (``task_class``); see the task for the env's docs."""

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 70}
    task_class: ClassVar[type[Task]]

    def __init__(self, render_mode: str | None = None, **options: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"unknown render_mode {render_mode!r}; expected one of {self.metadata['render_modes']}"
            )
        self.render_mode = render_mode
        self.options = TaskOptions.from_kwargs({**self.task_class.option_defaults, **options})
        self.task = self.task_class(self.options)
        self.sim = self.task.sim
        self.control_dt = self.sim.control_dt
        self.action_space = self.task.action_space()
        self.observation_space = self.task.observation_space()
        self._renderer = ModelRenderer(*RENDER_SIZE)
        self._viewer = None
        self._last_obs: dict[str, np.ndarray] | None = None

    # -- Gymnasium MujocoEnv names -----------------------------------------------------------
    @property
    def dt(self) -> float:
        """Control period (s): one env step, one IMU sample, 1/70 s (Gymnasium MujocoEnv's name)."""
        return self.control_dt

    @property
    def reward_terms(self) -> tuple[str, ...]:
        """Names of the reward terms, as in ``info["reward_terms"]``."""
        return self.task.reward_terms

    @property
    def prime_predictors(self) -> bool:
        """Whether failure predictors over this env start from the reset observation's IMU
        window (samples of the scripted pre-roll) instead of zeros: the task's
        ``prime_predictors`` (SlipHold-v2), else False."""
        return bool(getattr(self.task, "prime_predictors", False))

    @property
    def model(self) -> mujoco.MjModel:
        """The current episode's compiled model (one is cached per object)."""
        return self.sim.model

    @property
    def data(self) -> mujoco.MjData:
        return self.sim.data

    # -- gymnasium API ------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if options:
            raise ValueError(f"reset options are not supported, got {sorted(options)}")
        self.task.initialize_episode(self.np_random)
        self._last_obs = self.task.observation()
        return self._last_obs, self.task.info({})

    def step(self, action):
        if self._last_obs is None:
            raise RuntimeError("call reset() before step() (and after a physics error)")
        action = check_action(action, self.action_space)
        closure = self.task.before_step(action)
        try:
            self.sim.step(closure)
        except PhysicsError as error:
            terms = {name: 0.0 for name in self.task.reward_terms}
            info = self.task.info({**self.task.failure_info(), "physics_error": str(error), "reward_terms": terms})
            last_good, self._last_obs = self._last_obs, None
            return last_good, 0.0, False, True, info
        self.task.after_step()
        terms, terminated, task_info = self.task.evaluate(action)
        reward = float(sum(terms.values()))
        self._last_obs = self.task.observation()
        if self.render_mode == "human":
            self.render()
        return self._last_obs, reward, terminated, False, self.task.info({"reward_terms": terms, **task_info})

    # -- rendering ----------------------------------------------------------------------
    def render(self):
        if self.render_mode == "rgb_array":
            renderer = self._renderer.get(self.sim.model)
            renderer.update_scene(self.sim.data, camera="front")
            return renderer.render()
        if self.render_mode == "human":
            from mujoco import viewer

            if self._viewer is None:
                self._viewer = viewer.launch_passive(self.sim.model, self.sim.data)
            self._viewer.sync()
        return None

    def close(self) -> None:
        self._renderer.close()
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_viewer"] = None
        return state
