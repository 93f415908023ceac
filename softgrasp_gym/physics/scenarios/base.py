"""What every failure scenario shares: the parameter ranges, the drawn-scenario base class,
the lift-off clock, and the registry that tasks draw from by name.

A scenario is one class (one file in this package) with a ``name``, a ``draw`` class
method that turns the ranges of a :class:`ScenarioSpec` and the episode's generator into a
drawn instance (a frozen dataclass of its parameters), and a ``setup`` method that prepares
a just-reset simulation (a tether, perturbations). ``added_mass`` is the payload (kg) a
scenario hangs on the object, or ``None``: tasks decide when it applies (GraspLift at
reset, SlipHold after the hand-over). Nothing outside a scenario's file branches on its
name. Register a new one with :func:`register_scenario` (a test module can, without
touching package files).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, ClassVar

import numpy as np


def _check_interval(name: str, value: tuple[float, float], low: float, high: float = math.inf) -> None:
    lo, hi = value
    if not (math.isfinite(lo) and low <= lo <= hi <= high):
        raise ValueError(f"{name}={value!r} must satisfy {low} <= lo <= hi <= {high}")


@dataclasses.dataclass(frozen=True)
class ScenarioSpec:
    """Ranges the built-in scenarios' parameters are drawn from (uniformly), SI units."""

    tether_length: tuple[float, float] = (0.02, 0.06)
    added_mass: tuple[float, float] = (0.2, 0.7)
    pull_delay: tuple[float, float] = (0.5, 2.0)  # after the object leaves the table
    pull_force: tuple[float, float] = (20.0, 80.0)  # grips hold 30-130 N of friction
    pull_ramp: float = 0.5
    pull_stiffness: float = 400.0  # N/m, the second arm's grip on the object (a damped spring)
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
        if not (math.isfinite(self.pull_stiffness) and self.pull_stiffness > 0):
            raise ValueError(f"pull_stiffness={self.pull_stiffness} must be positive and finite")
        if self.pull_angles is not None and (
            len(self.pull_angles) == 0 or not all(math.isfinite(a) for a in self.pull_angles)
        ):
            raise ValueError(f"pull_angles={self.pull_angles!r} must be a non-empty tuple of finite yaws")


@dataclasses.dataclass(frozen=True)
class Scenario:
    """A drawn scenario: subclasses are frozen dataclasses of their drawn parameters."""

    name: ClassVar[str] = ""

    @classmethod
    def draw(cls, spec: ScenarioSpec, rng: np.random.Generator) -> Scenario:
        """Draw the parameters from ``spec``'s ranges with the episode's generator."""
        return cls()

    @property
    def added_mass(self) -> float | None:
        """Payload (kg) the task adds to the object (at reset, or hung on later), or None."""
        return None

    def setup(self, sim) -> None:
        """Prepare a just-reset simulation (tether, perturbations); nothing by default."""

    def as_dict(self) -> dict[str, Any]:
        """``{"name": ..., **parameters}``: what ``info["scenario_params"]`` reports."""
        return {"name": self.name, **dataclasses.asdict(self)}


SCENARIOS: dict[str, type[Scenario]] = {}


def register_scenario(cls: type[Scenario]) -> type[Scenario]:
    """Add a scenario class to the registry under ``cls.name`` (usable as a decorator)."""
    if not (isinstance(cls, type) and issubclass(cls, Scenario)) or not cls.name:
        raise ValueError(f"{cls!r} must be a Scenario subclass with a non-empty name")
    if cls.name in SCENARIOS and SCENARIOS[cls.name] is not cls:
        raise ValueError(f"a scenario named {cls.name!r} is already registered ({SCENARIOS[cls.name].__name__})")
    SCENARIOS[cls.name] = cls
    return cls


def check_scenarios(names) -> tuple[str, ...]:
    """Validate a scenario name or a sequence of names."""
    if isinstance(names, str):
        names = (names,)
    elif isinstance(names, (list, tuple)):
        names = tuple(names)
    else:
        raise ValueError(f"scenario must be a name or a list of names from {sorted(SCENARIOS)}, got {names!r}")
    if not names:
        raise ValueError(f"scenario selection is empty; expected names from {sorted(SCENARIOS)}")
    unknown = [n for n in names if n not in SCENARIOS]
    if unknown:
        raise ValueError(f"unknown scenario(s) {unknown}; expected any of {sorted(SCENARIOS)}")
    return names


def draw_scenario(name: str, spec: ScenarioSpec, rng: np.random.Generator) -> Scenario:
    """Draw the parameters of scenario ``name`` from the ranges of ``spec``."""
    check_scenarios(name)
    return SCENARIOS[name].draw(spec, rng)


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
            touched, _ = sim.touch()
            if touched and height - self.rest_height > LIFT_OFF_HEIGHT:
                self.lift_time = sim.time
            return None
        return sim.time - self.lift_time

    def after(self, delay: float) -> float | None:
        """Sim time ``delay`` s after lift-off (None before lift-off)."""
        return None if self.lift_time is None else self.lift_time + delay
