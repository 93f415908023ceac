"""Scripted controllers that tasks, datasets and agents may use (no task logic here).

- :mod:`~softgrasp_gym.controllers.wrist`: wrist velocity -> bounded-speed wrist target.
- :mod:`~softgrasp_gym.controllers.scripted`: the papers' approach / close / lift grasp.
"""

from softgrasp_gym.controllers.scripted import (
    APPROACH_DIRECTIONS,
    APPROACH_HEIGHT,
    ScriptedGrasp,
    ScriptedGraspConfig,
    grasp_for,
)
from softgrasp_gym.controllers.wrist import MAX_WRIST_ROTATION_SPEED, MAX_WRIST_SPEED, move_wrist, rotate_quat

__all__ = [
    "APPROACH_DIRECTIONS", "APPROACH_HEIGHT", "MAX_WRIST_ROTATION_SPEED", "MAX_WRIST_SPEED", "ScriptedGrasp",
    "ScriptedGraspConfig", "grasp_for", "move_wrist", "rotate_quat",
]  # fmt: skip
