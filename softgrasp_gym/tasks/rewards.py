"""Reward terms as pure functions of bounded quantities (dm_control ``utils/rewards`` style).

Each returns one term; a task's reward is exactly the sum of its terms, all reported in
``info["reward_terms"]``.
"""

from __future__ import annotations

import numpy as np

from softgrasp_gym.sim.scalar import clip


def reach(palm_to_object: float, scale: float = 0.05) -> float:
    """In (0, 0.1]: 0.1 with the palm on the object, decaying with distance (m)."""
    return 0.1 * float(1.0 - np.tanh(palm_to_object / scale))


def contact(n_parts_touching: int, n_parts: int) -> float:
    """In [0, 0.2]: the share of hand parts (fingers, palm) touching the object."""
    return 0.2 * n_parts_touching / n_parts


def lift(height_gain: float, target: float) -> float:
    """In [0, 1]: object height above its resting height, relative to the target."""
    return float(clip(height_gain / target, 0.0, 1.0))


def hold(held: bool) -> float:
    """1 for every step the object is held at the target height."""
    return 1.0 if held else 0.0


def success(done: bool, bonus: float = 50.0) -> float:
    """One-off bonus when the task is completed."""
    return bonus if done else 0.0


def drop(dropped: bool, penalty: float = 20.0) -> float:
    """One-off penalty when a lifted object falls."""
    return -penalty if dropped else 0.0


def control_cost(action: np.ndarray, weight: float = 0.01) -> float:
    """Quadratic penalty on the normalised action, in [-weight * dim, 0]."""
    return -weight * float(np.dot(action, action))


def effort_cost(effort: float, weight: float = 0.3) -> float:
    """Per-step cost of the grip: ``-weight`` x motor force as a fraction of nominal."""
    return -weight * float(effort)


def crush(crushed: bool, penalty: float = 100.0) -> float:
    """One-off penalty when a fragile object is squeezed beyond its force limit."""
    return -penalty if crushed else 0.0
