"""``weak_closure`` (Averta 2021, everyday objects): the synergy motor cannot hold.

0.5-2 s after lift-off (``weak_delay``) the motor's force limit falls linearly, over 3-6 s
(``weak_ramp``), to 10-35 % of nominal (``weak_effort``): slips develop over seconds.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from softgrasp_gym.physics.scenarios.base import LiftOffClock, Scenario, ScenarioSpec
from softgrasp_gym.sim.scalar import clip


@dataclasses.dataclass(frozen=True)
class WeakClosure(Scenario):
    name = "weak_closure"
    effort_fraction: float  # of the nominal force limit, at the end of the sag
    weak_delay: float  # s after lift-off
    weak_ramp: float  # s

    @classmethod
    def draw(cls, spec: ScenarioSpec, rng: np.random.Generator) -> WeakClosure:
        return cls(
            effort_fraction=float(rng.uniform(*spec.weak_effort)),
            weak_delay=float(rng.uniform(*spec.weak_delay)),
            weak_ramp=float(rng.uniform(*spec.weak_ramp)),
        )

    def setup(self, sim) -> None:
        sim.perturbations.append(ClosureDecay(self.effort_fraction, self.weak_delay, self.weak_ramp))


class ClosureDecay:
    """The sag as a perturbation: nominal for ``delay`` s after lift-off, then down to
    ``fraction`` of nominal over ``ramp`` s."""

    def __init__(self, fraction: float, delay: float, ramp: float) -> None:
        self.fraction = fraction
        self.delay = delay
        self.ramp = ramp
        self.clock = LiftOffClock()

    def start_time(self) -> float | None:
        """Sim time at which the sag begins (None until lift-off)."""
        return self.clock.after(self.delay)

    def apply(self, sim) -> None:
        elapsed = self.clock.since_lift_off(sim)
        if elapsed is None:
            return
        progress = clip((elapsed - self.delay) / self.ramp, 0.0, 1.0)
        sim.set_effort_limit(1.0 - progress * (1.0 - self.fraction))
