"""``mass`` (Averta 2021): the object carries 200-700 g more (``ScenarioSpec.added_mass``).

The scenario only declares the payload; the task applies it (GraspLift adds it to the
object's mass at reset, SlipHold hangs it on after the hand-over).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from softgrasp_gym.physics.scenarios.base import Scenario, ScenarioSpec


@dataclasses.dataclass(frozen=True)
class AddedMass(Scenario):
    name = "mass"
    payload: float  # kg

    @classmethod
    def draw(cls, spec: ScenarioSpec, rng: np.random.Generator) -> AddedMass:
        return cls(payload=float(rng.uniform(*spec.added_mass)))

    @property
    def added_mass(self) -> float:
        return self.payload

    def as_dict(self) -> dict:
        return {"name": self.name, "added_mass": self.payload}
