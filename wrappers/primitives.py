"""Wrappers of the primitive tasks (``PrimitiveSelect-v0``, ``ReactiveAdapt-v0``).

* :class:`ObjectView` ``(env, mode="rgb"|"depth", size=(96, 96))``: PrimitiveSelect's image
  observation modes. At reset, before the hand moves, it renders the object from
  :data:`VIEW` (a fixed camera above the table's front edge, looking down at its centre at
  45 deg) and adds ``obs["rgb"]`` (``uint8 (H, W, 3)``) or ``obs["depth"]`` (``float32 (H, W,
  1)``, metres from the camera); the image stays that of the reset for the episode (the
  choice is made on it). Rendering needs an OpenGL backend (``MUJOCO_GL=egl`` headless).
* :class:`ReactionFeatures` ``(env)``: ReactiveAdapt's observation reduced to what the
  chapter's reaction sees, one float32 vector: the fingertip profile, the primitive
  (one-hot) and whether the contact was detected.
* :class:`OneDecision` ``(env)``: one step per episode. Both tasks take their decision at
  the first step and ignore later actions; this wrapper plays the rest of the episode
  inside that step (repeating the action) and returns its final observation, the summed
  reward and the final flags and info: a contextual bandit for DQN or PPO.
"""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

MODES = ("rgb", "depth")
#: Free camera of the object views: look-at point (m), distance (m), azimuth and elevation (deg).
VIEW = ((0.0, 0.0, 0.04), 0.55, 90.0, -45.0)
DEPTH_RANGE = (0.0, 2.0)  # m: what the depth observation's space allows


class ObjectView(gym.ObservationWrapper):
    """Add an RGB or depth image of the object, rendered once per episode at reset."""

    def __init__(self, env: gym.Env, mode: str = "rgb", size: tuple[int, int] = (96, 96)) -> None:
        super().__init__(env)
        if mode not in MODES:
            raise ValueError(f"unknown view mode {mode!r}; expected one of {MODES}")
        if len(size) != 2 or not all(isinstance(v, int) and 16 <= v <= 480 for v in size):
            raise ValueError(f"size must be (height, width) integers in [16, 480], got {size!r}")
        self.mode, self.size = mode, tuple(size)
        shape = (*self.size, 3) if mode == "rgb" else (*self.size, 1)
        image = (spaces.Box(0, 255, shape=shape, dtype=np.uint8) if mode == "rgb"
                 else spaces.Box(*DEPTH_RANGE, shape=shape, dtype=np.float32))
        self.observation_space = spaces.Dict({**env.observation_space.spaces, mode: image})
        self._renderers: dict[int, mujoco.Renderer] = {}  # one per compiled scene (one per object type)
        self._image: np.ndarray | None = None

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._image = self.render_view()
        return self.observation(obs), info

    def render_view(self) -> np.ndarray:
        """The image of the current scene from :data:`VIEW`."""
        sim = self.env.unwrapped.sim
        renderer = self._renderers.get(id(sim.model))
        if renderer is None or renderer.model is not sim.model:
            renderer = self._renderers[id(sim.model)] = mujoco.Renderer(sim.model, *self.size)
            if self.mode == "depth":
                renderer.enable_depth_rendering()
        camera = mujoco.MjvCamera()
        lookat, camera.distance, camera.azimuth, camera.elevation = VIEW
        camera.lookat[:] = lookat
        renderer.update_scene(sim.data, camera=camera)
        frame = renderer.render()
        if self.mode == "rgb":
            return frame.copy()
        return np.clip(frame, *DEPTH_RANGE).astype(np.float32)[..., None]

    def observation(self, observation):
        return {**observation, self.mode: self._image.copy()}

    def close(self) -> None:
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers = {}
        super().close()

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_renderers"] = {}
        return state


REACTION_KEYS = ("profile", "primitive", "detected")


class ReactionFeatures(gym.ObservationWrapper):
    """ReactiveAdapt's ``profile``, ``primitive`` and ``detected``, concatenated (float32)."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        size = sum(int(np.prod(env.observation_space[k].shape)) for k in REACTION_KEYS)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float32)

    def observation(self, observation):
        return reaction_features(observation)


def reaction_features(observation: dict[str, np.ndarray]) -> np.ndarray:
    """:class:`ReactionFeatures` of one observation."""
    return np.concatenate([np.asarray(observation[k], dtype=np.float32).ravel() for k in REACTION_KEYS])


class OneDecision(gym.Wrapper):
    """One step per episode: the decision, then the episode played out inside it."""

    def step(self, action):
        total = 0.0
        while True:
            obs, reward, terminated, truncated, info = self.env.step(action)
            total += float(reward)
            if terminated or truncated:
                return obs, total, terminated, truncated, info
