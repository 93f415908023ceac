"""Failure scenarios: the ways the papers made grasps fail, drawn per episode.

| scenario | what it does to the simulation | paper |
|---|---|---|
| ``none`` | nothing: a success trial if the grasp holds | |
| ``tether`` | a wire of length 2-6 cm ties the object's base to the table: the lift starts like a success, then the wire pulls | Arapi 2020 |
| ``mass`` | the object carries 200-700 g more (the task decides when: at reset or hung on later) | Averta 2021 |
| ``pull`` | 0.5-2 s after lift-off a second arm drags the object horizontally at 0.1 m/s through a damped spring, its force capped at 20-80 N | Averta 2021 |
| ``weak_closure`` | 0.5-2 s after lift-off the synergy motor's force limit sags, over 3-6 s, to 10-35% of nominal | Averta 2021 (everyday objects) |
| ``sag_pull`` | both: the grip sags as in ``weak_closure`` while the second arm pulls as in ``pull`` | Averta 2021 |

The scenario only sets up the physics. Whether and how a trial fails is decided by the
simulation and read back by :mod:`softgrasp_gym.physics.labels`, never from the scenario.
Adding one: a module here with a :class:`Scenario` subclass, plus one line below (or
:func:`register_scenario` from anywhere).
"""

from softgrasp_gym.physics.scenarios.base import (
    LIFT_OFF_HEIGHT,
    SCENARIOS,
    LiftOffClock,
    Scenario,
    ScenarioSpec,
    check_scenarios,
    draw_scenario,
    register_scenario,
)
from softgrasp_gym.physics.scenarios.mass import AddedMass
from softgrasp_gym.physics.scenarios.none import NoScenario
from softgrasp_gym.physics.scenarios.pull import ObjectPull, Pull
from softgrasp_gym.physics.scenarios.sag_pull import SagPull
from softgrasp_gym.physics.scenarios.tether import Tether
from softgrasp_gym.physics.scenarios.weak_closure import ClosureDecay, WeakClosure

for _scenario in (NoScenario, Tether, AddedMass, Pull, WeakClosure, SagPull):
    register_scenario(_scenario)

__all__ = [
    "LIFT_OFF_HEIGHT", "SCENARIOS", "AddedMass", "ClosureDecay", "LiftOffClock", "NoScenario", "ObjectPull", "Pull",
    "SagPull", "Scenario", "ScenarioSpec", "Tether", "WeakClosure", "check_scenarios", "draw_scenario", "register_scenario",
]  # fmt: skip
