"""Scripted grasp baseline: approach along the grasp direction, close, lift, hold.

The controller of the seed papers' protocols (approach x(t) = x0 + d t, close, lift): it
knows only the task geometry (the hand starts ``APPROACH_HEIGHT`` from the grasp point in
the approach direction of the chosen grasp) and plays a fixed wrist trajectory through
the impedance controller, so contacts, not the script, decide where the hand stops.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from softgrasp_gym.controllers.wrist import MAX_WRIST_SPEED
from softgrasp_gym.models.objects import OBJECTS

APPROACH_HEIGHT = 0.06  # m between the palm centre and the grasp point at the start
#: Direction in which the hand moves to reach the object, per grasp (world frame).
APPROACH_DIRECTIONS = {"top": np.array([0.0, 0.0, -1.0]), "lateral": np.array([0.0, 1.0, 0.0])}


@dataclasses.dataclass(frozen=True)
class ScriptedGraspConfig:
    """Timing and geometry of the scripted grasp (s, m, closure in [0, 1])."""

    press_depth: float = 0.005  # beyond the grasp point, to make contact
    approach_speed: float = 0.10
    close_duration: float = 1.2
    closure: float = 1.0
    lift_height: float = 0.14
    lift_speed: float = 0.10


class ScriptedGrasp:
    """Feed-forward grasp controller for GraspLift tasks (and SlipHold's pre-grasp).

    Args:
        grasp: ``"top"`` or ``"lateral"``, as the env's ``grasp`` option.
        control_dt: the env's control period (s).
        config: timing and geometry.
    """

    def __init__(self, grasp: str, control_dt: float, config: ScriptedGraspConfig | None = None):
        if grasp not in APPROACH_DIRECTIONS:
            raise ValueError(f"unknown grasp {grasp!r}; expected one of {sorted(APPROACH_DIRECTIONS)}")
        self.direction = APPROACH_DIRECTIONS[grasp]
        self.dt = control_dt
        self.config = config or ScriptedGraspConfig()
        self.reset()

    def reset(self) -> None:
        """Start a new episode."""
        self._step = 0
        self.phase = "approach"

    def goal(self, t: float) -> tuple[np.ndarray, float, str]:
        """Wrist goal offset from the start (m), closure in [0, 1] and phase at time ``t``."""
        c = self.config
        reach = APPROACH_HEIGHT + c.press_depth
        approach_time = reach / c.approach_speed
        if t < approach_time:
            return self.direction * c.approach_speed * t, 0.0, "approach"
        if t < approach_time + c.close_duration:
            return self.direction * reach, c.closure, "closing"
        height = min(c.lift_height, c.lift_speed * (t - approach_time - c.close_duration))
        phase = "lifting" if height < c.lift_height else "holding"
        return self.direction * reach + np.array([0.0, 0.0, height]), c.closure, phase

    def __call__(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        """Action for the next step: the goal's displacement over one step (feed-forward).

        The wrist's impedance target then follows the goal trajectory exactly, while the
        wrist itself may lag or be blocked by contacts.
        """
        t = self._step * self.dt
        self._step += 1
        now, _, _ = self.goal(t)
        nxt, closure, self.phase = self.goal(t + self.dt)
        action = np.zeros(7, dtype=np.float32)
        action[:3] = np.clip((nxt - now) / (MAX_WRIST_SPEED * self.dt), -1.0, 1.0)
        action[6] = 2.0 * closure - 1.0
        return action


#: Objects at least this tall take a lateral grasp, shorter ones a top grasp (Averta 2021).
TALL_OBJECT_HEIGHT = 0.075


def grasp_for(object_name: str) -> str:
    """The grasp the papers' protocol uses for an object: lateral if tall, else top."""
    return "lateral" if OBJECTS[object_name].height >= TALL_OBJECT_HEIGHT else "top"
