"""Gymnasium wrappers of ``softgrasp/GraspPose-v0``: other action forms, the depth image, one
step per grasp."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from softgrasp_gym.grasp_pose import poses
from softgrasp_gym.wrappers.primitives import OneDecision


class MultiDiscreteGraspPose(gym.ActionWrapper):
    """Actions as ``MultiDiscrete([6, 4])``: ``(direction, wrist)``, mapped to ``4 * direction + wrist``."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.action_space = spaces.MultiDiscrete([len(poses.DIRECTIONS), len(poses.WRIST_ANGLES)])

    def action(self, action) -> np.int64:
        array = np.asarray(action)
        if array.shape != (2,) or not np.issubdtype(array.dtype, np.integer):
            raise ValueError(f"action must be 2 integers (direction, wrist), got {action!r}")
        return np.int64(poses.encode(int(array[0]), int(array[1])))


class DepthObservation(gym.ObservationWrapper):
    """Adds ``depth``: the episode's depth image ``(240, 320)`` float32 (m along the optical axis;
    ``max_range`` where the sensor sees nothing), the view the voxel grid was made from."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        camera = env.unwrapped.task.view.camera
        self._max_range = float(camera.max_range)
        depth = spaces.Box(0.0, self._max_range, shape=(camera.height, camera.width), dtype=np.float32)
        self.observation_space = spaces.Dict({**env.observation_space.spaces, "depth": depth})

    def observation(self, observation: dict) -> dict:
        depth = self.env.unwrapped.task.depth
        return {**observation, "depth": np.minimum(depth, self._max_range).astype(np.float32)}


class GraspPoseBandit(OneDecision):
    """One step per grasp: ``step(pose)`` plays the whole episode with that pose and returns its
    last observation, the summed reward (1 for a success), ``terminated`` or ``truncated`` (always
    one of them) and the last info, so a policy sees only the reset's grid (a contextual bandit)."""
