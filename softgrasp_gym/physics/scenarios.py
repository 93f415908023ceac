"""Failure scenarios: the ways the papers made grasps fail, drawn per episode.

| scenario | what it does to the simulation | paper |
|---|---|---|
| ``none`` | nothing: a success trial if the grasp holds | |
| ``tether`` | a wire of length 2-6 cm ties the object's base to the table: the lift starts like a success, then the wire pulls | Arapi 2020 |
| ``mass`` | the object's total mass becomes its own plus 200-700 g | Averta 2021 |
| ``pull`` | 0.5-2 s after lift-off a second arm drags the object horizontally at 0.1 m/s through a damped spring, its force capped at 20-80 N: pulling perpendicular to gravity, it gives lateral or central slips depending on the grasp (the arm's wrist yields to pulls above about 70 N) | Averta 2021 |
| ``weak_closure`` | 0.5-2 s after lift-off the synergy motor's force limit sags, over 3-6 s, to 10-35% of nominal | Averta 2021 (everyday objects) |

The scenario only sets up the physics. Whether and how a trial fails is decided by the
simulation and read back by :mod:`softgrasp_gym.physics.labels`, never from the scenario.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

SCENARIOS = ("none", "tether", "mass", "pull", "weak_closure")


def _check_interval(name: str, value: tuple[float, float], low: float, high: float = math.inf) -> None:
    lo, hi = value
    if not (math.isfinite(lo) and low <= lo <= hi <= high):
        raise ValueError(f"{name}={value!r} must satisfy {low} <= lo <= hi <= {high}")


@dataclasses.dataclass(frozen=True)
class ScenarioSpec:
    """Ranges the scenario parameters are drawn from (uniformly), SI units."""

    tether_length: tuple[float, float] = (0.02, 0.06)
    added_mass: tuple[float, float] = (0.2, 0.7)
    pull_delay: tuple[float, float] = (0.5, 2.0)  # after the object leaves the table
    pull_force: tuple[float, float] = (20.0, 80.0)  # grips hold 30-130 N of friction
    pull_ramp: float = 0.5
    pull_angles: tuple[float, ...] | None = None  # world yaws to draw the pull from; None: any
    weak_effort: tuple[float, float] = (0.10, 0.35)  # fraction of the nominal motor force
    weak_delay: tuple[float, float] = (0.5, 2.0)  # after lift-off, before the force sags
    weak_ramp: tuple[float, float] = (3.0, 6.0)  # duration of the sag: slips develop over seconds

    def __post_init__(self) -> None:
        _check_interval("tether_length", self.tether_length, 1e-3)
        _check_interval("added_mass", self.added_mass, 0.0)
        _check_interval("pull_force", self.pull_force, 0.0)
        _check_interval("weak_delay", self.weak_delay, 0.0)
        _check_interval("weak_ramp", self.weak_ramp, 1e-3)
        _check_interval("pull_delay", self.pull_delay, 0.0)
        _check_interval("weak_effort", self.weak_effort, 1e-3, 1.0)
        if not self.pull_ramp > 0:
            raise ValueError(f"pull_ramp={self.pull_ramp} must be positive")
        if self.pull_angles is not None and (
            len(self.pull_angles) == 0 or not all(math.isfinite(a) for a in self.pull_angles)
        ):
            raise ValueError(f"pull_angles={self.pull_angles!r} must be a non-empty tuple of finite yaws")


@dataclasses.dataclass(frozen=True)
class Scenario:
    """One drawn scenario: its name and the parameters it applies (``None`` when unused)."""

    name: str
    tether_length: float | None = None
    added_mass: float | None = None
    pull_force: float | None = None
    pull_angle: float | None = None  # rad, world yaw of the pull direction
    pull_delay: float | None = None
    pull_ramp: float | None = None
    effort_fraction: float | None = None
    weak_delay: float | None = None
    weak_ramp: float | None = None

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def check_scenarios(names) -> tuple[str, ...]:
    """Validate a scenario name or a sequence of names."""
    names = (names,) if isinstance(names, str) else tuple(names)
    if not names:
        raise ValueError(f"scenario selection is empty; expected names from {SCENARIOS}")
    unknown = [n for n in names if n not in SCENARIOS]
    if unknown:
        raise ValueError(f"unknown scenario(s) {unknown}; expected any of {SCENARIOS}")
    return names


def draw_scenario(name: str, spec: ScenarioSpec, rng: np.random.Generator) -> Scenario:
    """Draw the parameters of scenario ``name`` from the ranges of ``spec``."""
    check_scenarios(name)
    if name == "tether":
        return Scenario(name, tether_length=float(rng.uniform(*spec.tether_length)))
    if name == "mass":
        return Scenario(name, added_mass=float(rng.uniform(*spec.added_mass)))
    if name == "pull":
        if spec.pull_angles is None:
            angle = float(rng.uniform(0.0, 2.0 * np.pi))
        else:
            angle = float(spec.pull_angles[int(rng.integers(len(spec.pull_angles)))])
        return Scenario(
            name,
            pull_force=float(rng.uniform(*spec.pull_force)),
            pull_angle=angle,
            pull_delay=float(rng.uniform(*spec.pull_delay)),
            pull_ramp=spec.pull_ramp,
        )
    if name == "weak_closure":
        return Scenario(
            name,
            effort_fraction=float(rng.uniform(*spec.weak_effort)),
            weak_delay=float(rng.uniform(*spec.weak_delay)),
            weak_ramp=float(rng.uniform(*spec.weak_ramp)),
        )
    return Scenario(name)


LIFT_OFF_HEIGHT = 0.01  # m the object must rise, in the hand, to count as lifted off


class LiftOffClock:
    """Time since the object rose ``LIFT_OFF_HEIGHT`` in the hand (None before)."""

    def __init__(self) -> None:
        self.rest_height: float | None = None
        self.lift_time: float | None = None

    def since_lift_off(self, sim) -> float | None:
        height = sim.object_com_height()
        if self.rest_height is None:
            self.rest_height = height
        if self.lift_time is None:
            touching, _ = sim.contacts()
            if touching.any() and height - self.rest_height > LIFT_OFF_HEIGHT:
                self.lift_time = sim.time
            return None
        return sim.time - self.lift_time


class ObjectPull:
    """The second arm: it takes the held object and drags it horizontally.

    From ``delay`` seconds after lift-off, an anchor starts at the object's centre of mass
    and moves along the pull direction at ``speed``, never more than ``force / stiffness``
    ahead of it; a critically damped spring (stiffness ``stiffness``) ties the object to
    it, its force capped at ``force`` and ramped in over ``ramp`` seconds. The arm lets go
    once the object has left the hand. Implements the simulation core's ``Perturbation`` protocol.
    """

    stiffness = 400.0  # N/m
    speed = 0.1  # m/s

    def __init__(self, force: float, angle: float, delay: float, ramp: float) -> None:
        self.force = force
        self.direction = np.array([np.cos(angle), np.sin(angle), 0.0])
        self.delay = delay
        self.ramp = ramp
        self.clock = LiftOffClock()
        self.anchor: np.ndarray | None = None
        self.applied = 0.0
        self.released = False

    def apply(self, sim) -> None:
        since = self.clock.since_lift_off(sim)
        if self.released or since is None or since < self.delay:
            return
        touching, _ = sim.contacts()
        if self.anchor is not None and not touching.any():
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
        magnitude = float(np.linalg.norm(force))
        if magnitude > limit:
            force *= limit / magnitude
        self.applied = min(magnitude, limit)
        sim.apply_object_force(force)


class ClosureDecay:
    """Weak closure: after lift-off the motor's force limit sags to ``fraction`` of nominal.

    The limit stays nominal for ``delay`` seconds after the object is lifted off, then
    falls linearly to ``fraction`` over ``ramp`` seconds (a motor that cannot hold).
    """

    def __init__(self, fraction: float, delay: float, ramp: float) -> None:
        self.fraction = fraction
        self.delay = delay
        self.ramp = ramp
        self.clock = LiftOffClock()

    def apply(self, sim) -> None:
        elapsed = self.clock.since_lift_off(sim)
        if elapsed is None:
            return
        progress = np.clip((elapsed - self.delay) / self.ramp, 0.0, 1.0)
        sim.set_effort_limit(1.0 - progress * (1.0 - self.fraction))


def apply_scenario(sim, scenario: Scenario) -> None:
    """Set the scenario up in a simulation that was just reset (mass is set by the task)."""
    if scenario.name == "tether":
        sim.set_tether(scenario.tether_length)
    elif scenario.name == "weak_closure":
        sim.perturbations.append(
            ClosureDecay(scenario.effort_fraction, scenario.weak_delay, scenario.weak_ramp)
        )
    elif scenario.name == "pull":
        sim.perturbations.append(
            ObjectPull(scenario.pull_force, scenario.pull_angle, scenario.pull_delay, scenario.pull_ramp)
        )
