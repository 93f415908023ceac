"""``pull`` (Averta 2021): a second arm drags the held object horizontally.

0.5-2 s after lift-off (``pull_delay``) an anchor starts at the object's centre of mass and
moves along a horizontal direction (``pull_angles``, or any yaw) at 0.1 m/s, never more than
``force / stiffness`` ahead of it; a critically damped spring (``pull_stiffness``, 400 N/m:
the second arm's grip) ties the object to it, its force capped at 20-80 N (``pull_force``)
and ramped in over ``pull_ramp``. The spring stores ``force^2 / (2 stiffness)`` when the
object breaks free (8 J at 80 N and 400 N/m, enough to fling it at 5 m/s); a stiffer grip,
as an arm's Cartesian impedance (2 kN/m), stores a fifth of it. Pulling
perpendicular to gravity, it gives lateral or central slips depending on the grasp (the
wrist yields to pulls above about 70 N). The arm lets go once the object has left the hand.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from softgrasp_gym.physics.scenarios.base import LiftOffClock, Scenario, ScenarioSpec
from softgrasp_gym.sim.scalar import norm


@dataclasses.dataclass(frozen=True)
class Pull(Scenario):
    name = "pull"
    pull_force: float  # N, cap
    pull_angle: float  # rad, world yaw of the pull direction
    pull_delay: float  # s after lift-off
    pull_ramp: float  # s
    pull_stiffness: float = 400.0  # N/m

    @classmethod
    def draw(cls, spec: ScenarioSpec, rng: np.random.Generator) -> Pull:
        if spec.pull_angles is None:
            angle = float(rng.uniform(0.0, 2.0 * np.pi))
        else:
            angle = float(spec.pull_angles[int(rng.integers(len(spec.pull_angles)))])
        return cls(
            pull_force=float(rng.uniform(*spec.pull_force)),
            pull_angle=angle,
            pull_delay=float(rng.uniform(*spec.pull_delay)),
            pull_ramp=spec.pull_ramp,
            pull_stiffness=spec.pull_stiffness,
        )

    def setup(self, sim) -> None:
        sim.perturbations.append(
            ObjectPull(self.pull_force, self.pull_angle, self.pull_delay, self.pull_ramp, self.pull_stiffness)
        )


class ObjectPull:
    """The second arm's pull, a perturbation (see the module doc)."""

    speed = 0.1  # m/s

    def __init__(self, force: float, angle: float, delay: float, ramp: float, stiffness: float) -> None:
        self.force = force
        self.stiffness = stiffness
        self.direction = np.array([np.cos(angle), np.sin(angle), 0.0])
        self.delay = delay
        self.ramp = ramp
        self.clock = LiftOffClock()
        self.anchor: np.ndarray | None = None
        self.applied = 0.0
        self.released = False

    def start_time(self) -> float | None:
        """Sim time at which the pull begins (None until lift-off)."""
        return self.clock.after(self.delay)

    def apply(self, sim) -> None:
        since = self.clock.since_lift_off(sim)
        if self.released or since is None or since < self.delay:
            return
        touched, _ = sim.touch()
        if self.anchor is not None and not touched:
            self.released, self.applied = True, 0.0  # the object has left the hand
            return
        elapsed = since - self.delay
        com, velocity = sim.object_com_motion()
        if self.anchor is None:
            self.anchor = com.copy()
        # the arm's hand advances at ``speed`` but never leads the object by more than the
        # stretch of the capped spring, so an object that comes free is not flung
        self.anchor = self.anchor + self.direction * self.speed * sim.control_dt
        lead = float((self.anchor - com) @ self.direction)
        if lead > self.force / self.stiffness:
            self.anchor = self.anchor - self.direction * (lead - self.force / self.stiffness)
        damping = 2.0 * np.sqrt(self.stiffness * sim.object_mass())
        force = self.stiffness * (self.anchor - com) - damping * velocity
        force[2] = 0.0  # the arm pulls perpendicular to gravity
        limit = self.force * min(1.0, elapsed / self.ramp)
        magnitude = norm(force)
        if magnitude > limit:
            force *= limit / magnitude
        self.applied = min(magnitude, limit)
        sim.apply_object_force(force)
