"""``tether`` (Arapi 2020): a wire ties the object's base to the table.

A wire of length 2-6 cm (``ScenarioSpec.tether_length``) is tied before the grasp: the lift
starts like a success, then the wire pulls the object out of the hand.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from softgrasp_gym.physics.scenarios.base import Scenario, ScenarioSpec


@dataclasses.dataclass(frozen=True)
class Tether(Scenario):
    name = "tether"
    tether_length: float  # m

    @classmethod
    def draw(cls, spec: ScenarioSpec, rng: np.random.Generator) -> Tether:
        return cls(tether_length=float(rng.uniform(*spec.tether_length)))

    def setup(self, sim) -> None:
        sim.set_tether(self.tether_length)
