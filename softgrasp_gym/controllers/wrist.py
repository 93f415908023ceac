"""Wrist velocity commands -> a bounded-speed wrist-pose target (both mounts).

A task's wrist action is a velocity in world axes (fractions of the maximum linear and
angular speed). The target advances at that speed, is kept within the workspace, and never
leads the measured wrist by more than ``MAX_TARGET_LEAD``, so a blocked hand is pushed with
a bounded force by the mount's impedance rather than wound up.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

MAX_WRIST_SPEED = 0.25  # m/s at |action| = 1
MAX_WRIST_ROTATION_SPEED = 1.5  # rad/s at |action| = 1
MAX_TARGET_LEAD = 0.03  # m: the impedance target never runs further ahead of the wrist
WORKSPACE_LOW = np.array([-0.35, -0.35, 0.0])
WORKSPACE_HIGH = np.array([0.35, 0.35, 0.5])


def rotate_quat(quat: np.ndarray, rotvec: np.ndarray) -> np.ndarray:
    """Apply a world-frame rotation vector to a unit quaternion (wxyz)."""
    delta = np.empty(4)
    angle = math.sqrt(rotvec.dot(rotvec))  # np.linalg.norm's value, without its per-call cost
    if angle < 1e-12:
        return quat.copy()
    mujoco.mju_axisAngle2Quat(delta, rotvec / angle, angle)
    out = np.empty(4)
    mujoco.mju_mulQuat(out, delta, quat)
    mujoco.mju_normalize4(out)
    return out


def move_wrist(sim, velocity: np.ndarray, hand: str | None = None) -> None:
    """Advance a hand's wrist target by one control period of ``velocity`` (6, in [-1, 1])."""
    dt = sim.control_dt
    pos, quat = sim.wrist_target(hand)
    wrist, _ = sim.wrist_pose(hand)
    pos = pos + velocity[:3] * MAX_WRIST_SPEED * dt
    pos = pos.clip(wrist - MAX_TARGET_LEAD, wrist + MAX_TARGET_LEAD).clip(WORKSPACE_LOW, WORKSPACE_HIGH)
    quat = rotate_quat(quat, velocity[3:6] * MAX_WRIST_ROTATION_SPEED * dt)
    sim.set_wrist_target(pos, quat, hand)
