"""``none``: nothing happens; a success trial if the grasp holds."""

from __future__ import annotations

import dataclasses

from softgrasp_gym.physics.scenarios.base import Scenario


@dataclasses.dataclass(frozen=True)
class NoScenario(Scenario):
    name = "none"
