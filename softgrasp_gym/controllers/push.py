"""Scripted table pushes for GraspLift-style tasks: episodes that slide, or tip over, an object.

The chapter's Slide primitive drags nothing with the SoftHand (README, approach primitives),
so the slide, edge and flip action primitives (:mod:`softgrasp_gym.physics.primitive_labels`)
come from this push: from the lateral grasp's start (palm vertical, facing the object along
``+y``) the open hand waits ``wait`` s, moves ``height`` m up, pushes along the approach
direction at ``speed`` for ``duration`` s, waits again, then closes for ``close_time`` s and
lifts at ``lift_speed``. Low, wide objects slide ahead of the palm (to the table's edge when
the push is long enough); tall ones pushed above their centre of mass tip over.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from softgrasp_gym.controllers.scripted import APPROACH_DIRECTIONS
from softgrasp_gym.controllers.wrist import MAX_WRIST_SPEED

RISE_SPEED = 0.05  # m/s of the move up before the push


@dataclasses.dataclass(frozen=True)
class TablePush:
    """Feed-forward push-then-grasp script (s, m, m/s); :meth:`actions` plays it."""

    control_dt: float
    grasp: str = "lateral"
    wait: float = 0.2
    height: float = 0.0
    speed: float = 0.05
    duration: float = 8.0
    close_time: float = 1.2
    lift_speed: float = 0.05

    def __post_init__(self) -> None:
        if self.grasp not in APPROACH_DIRECTIONS:
            raise ValueError(f"unknown grasp {self.grasp!r}; expected one of {sorted(APPROACH_DIRECTIONS)}")
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if field.name != "grasp" and not (np.isfinite(value) and value >= 0):
                raise ValueError(f"TablePush.{field.name} must be finite and >= 0, got {value!r}")
        if self.control_dt <= 0 or self.speed > MAX_WRIST_SPEED or self.lift_speed > MAX_WRIST_SPEED:
            raise ValueError(f"TablePush needs control_dt > 0 and speeds <= {MAX_WRIST_SPEED} m/s")

    @property
    def segments(self) -> tuple[tuple[float, np.ndarray, float], ...]:
        """``(duration s, wrist velocity m/s, closure command)`` in order."""
        still, up = np.zeros(3), np.array([0.0, 0.0, 1.0])
        return (
            (self.wait, still, 0.0),
            (self.height / RISE_SPEED, up * RISE_SPEED, 0.0),
            (self.duration, APPROACH_DIRECTIONS[self.grasp] * self.speed, 0.0),
            (self.wait, still, 0.0),
            (self.close_time, still, 1.0),
            (np.inf, up * self.lift_speed, 1.0),
        )

    def actions(self, n_steps: int) -> np.ndarray:
        """The first ``n_steps`` actions (float32 ``(n_steps, 7)``, GraspLift's action space)."""
        out = np.zeros((n_steps, 7), dtype=np.float32)
        k = 0
        for duration, velocity, closure in self.segments:
            n = n_steps - k if duration == np.inf else min(n_steps - k, round(duration / self.control_dt))
            out[k : k + n, :3] = velocity / MAX_WRIST_SPEED
            out[k : k + n, 6] = 2.0 * closure - 1.0
            k += n
        return out
