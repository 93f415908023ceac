"""``sag_pull`` (Averta 2021): the grip sags while the second arm pulls the object sideways.

The two ways Averta's failures were made, together: the motor's force limit sags as in
``weak_closure`` (``weak_effort``, ``weak_delay``, ``weak_ramp``) and the second arm pulls as in
``pull`` (``pull_force``, ``pull_angles``, ``pull_delay``, ``pull_stiffness``). Whether the grasp
holds, and which way the object leaves, then follows from the sag depth, the pull's force and
direction and the object's mass in each trial: none of them is a label.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from softgrasp_gym.physics.scenarios.base import Scenario, ScenarioSpec
from softgrasp_gym.physics.scenarios.pull import Pull
from softgrasp_gym.physics.scenarios.weak_closure import WeakClosure


@dataclasses.dataclass(frozen=True)
class SagPull(Scenario):
    name = "sag_pull"
    sag: WeakClosure
    pull: Pull

    @classmethod
    def draw(cls, spec: ScenarioSpec, rng: np.random.Generator) -> SagPull:
        sag = WeakClosure.draw(spec, rng)
        return cls(sag=sag, pull=Pull.draw(spec, rng))

    def setup(self, sim) -> None:
        self.sag.setup(sim)
        self.pull.setup(sim)

    def as_dict(self) -> dict:
        return {**self.sag.as_dict(), **self.pull.as_dict(), "name": self.name}
