"""Dataset protocols: which trials a paper's acquisition campaign is made of.

Every trial is a :class:`TrialSpec` derived from one root seed: trial ``i`` gets the
``numpy.random.SeedSequence(root, spawn_key=(i,))`` child, whose first spawned stream draws
the protocol's choices (object, grasp) and whose second seeds the env. The same root seed
therefore gives the same trials, whatever the number of workers or the order in which they
run. Trials run on the GraspLift version of the chosen physics (:data:`TRIAL_ENVS`; the
default :data:`DEFAULT_PHYSICS`, ``v3``).

| protocol | objects and grasps | layout | scenarios (labels come from the simulation) |
|---|---|---|---|
| ``arapi2020`` | the 4 eigen-objects a grasp holds (:data:`ARAPI_OBJECTS`), lateral | ``arapi16`` | 1/2 free (``none``), 1/2 tethered (``tether``) |
| ``averta2021`` | the handles a grasp holds, top or lateral (:data:`AVERTA_GRASPS`), +200-700 g | ``averta17`` | every trial ``sag_pull``: the grip sags while the second arm pulls sideways |
| ``everyday`` | 12 household objects, 200-700 g, by height | ``averta17`` | 1/2 ``none``, 1/2 ``weak_closure`` |

Which grasp holds which object was measured on physics v1 (the scripted grasp at full
effort, free, two seeds each; the README's "Protocols" table, for both hands): the
pyramids are held by neither grasp (top: the thumb meets the table before the palm meets
the apex, and the fingertips squeeze the slanted faces out; lateral: the object pops out at
the lift) and the smooth handle sphere by neither (it slides out of the fingertips at the
lift), so no protocol uses them; the smooth cylinder and the L-shapes only laterally.

Averta's trials are all alike in what is drawn, and different in what happens: the motor's
force limit sags (over 5-8 s) to a depth drawn on both sides of where that grasp of that
object stops holding (measured), while the second arm pulls the object horizontally in any
direction with 0-40 N from a random moment of the hold (its grip a 2 kN/m spring, as an
arm's Cartesian impedance). Whether
the grasp holds, and whether the object leaves along the fingers (``central``) or across
them (``lateral``), follow from the sag depth, the pull's force and direction and the mass:
the class is left to the physics of each trial, and a lookup on what was drawn (object,
scenario, grasp, mass) must not predict it (:mod:`softgrasp_gym.datasets.checks`).

The scripted arm lifts slowly (:data:`LIFT_SPEED`, 3 cm/s), as a careful demonstrator
does: a tethered object is then pulled out of the hand over seconds, not in one jerk, and
sags develop within the trial (:data:`TRIAL_DURATIONS`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from softgrasp_gym.controllers.scripted import grasp_for
from softgrasp_gym.models.objects import OBJECT_GROUPS

PROTOCOLS = ("arapi2020", "averta2021", "everyday")
LAYOUT = {"arapi2020": "arapi16", "averta2021": "averta17", "everyday": "averta17"}
#: s recorded per trial (approach, close, lift, hold); Averta's sags need the longer hold.
TRIAL_DURATIONS = {"arapi2020": 7.0, "averta2021": 11.0, "everyday": 11.0}
#: s, the bounds of a requested trial duration: one 70 Hz sample to 10 minutes
DURATION_RANGE = (1 / 70, 600.0)
LIFT_SPEED = 0.03  # m/s, the scripted arm's lift in every protocol
EVERYDAY_GROUP = "everyday"
#: the env a protocol's trials run on, per physics version a dataset can be made on
TRIAL_ENVS = {"v1": "softgrasp/GraspLift-v1", "v2": "softgrasp/GraspLift-v2", "v3": "softgrasp/GraspLift-v3"}
DEFAULT_PHYSICS = "v3"

#: Motor force fractions that make the everyday protocol's weak-closure trials slip.
SLIP_EFFORT = (0.12, 0.3)
#: Arapi's eigen-objects that the lateral grasp holds at full effort (both hands; the
#: pyramids are held by no grasp)
ARAPI_OBJECTS = ("cylinder_rough", "cylinder_smooth", "lshape_rough", "lshape_smooth")
#: Averta's handles that each grasp holds at full effort, each with the range its sag depth
#: is drawn from: it straddles the depth at which that grasp of that handle stops holding.
AVERTA_GRASPS = {
    "top": (("handle_sphere_rough", (0.15, 0.4)), ("handle_cylinder_rough", (0.25, 0.5))),
    "lateral": (
        ("handle_sphere_rough", (0.1, 0.3)),
        ("handle_cylinder_rough", (0.03, 0.15)),
        ("handle_cylinder_smooth", (0.005, 0.04)),
    ),
}
#: s over which Averta's sag falls to its depth: slow, so that the grip crosses the depth at
#: which it stops holding gradually, as a tiring grip does
AVERTA_SAG_RAMP = (5.0, 8.0)
#: N, the second arm's pull (any horizontal direction; its grip a 2 kN/m spring, as an arm's
#: Cartesian impedance): from nothing to what a firm grasp still holds
AVERTA_PULL = (0.0, 40.0)
#: s after lift-off at which the second arm starts pulling: any time of the hold, so that
#: when a trial fails does not tell how
AVERTA_PULL_DELAY = (0.5, 6.0)
PULL_STIFFNESS = 2000.0


@dataclasses.dataclass(frozen=True)
class TrialSpec:
    """Everything that defines one trial; ``env_seed`` seeds the env's reset."""

    protocol: str
    index: int
    hand: str
    imu_layout: str
    object: str
    grasp: str
    scenario: str
    intent: str  # what the protocol aimed for: success, failure, or any (left to physics)
    env_seed: int
    pull_angles: tuple[float, ...] | None = None
    weak_effort: tuple[float, float] | None = None
    weak_ramp: tuple[float, float] | None = None
    pull_force: tuple[float, float] | None = None
    pull_delay: tuple[float, float] | None = None
    mass_range: tuple[float, float] | None = None
    lift_speed: float = LIFT_SPEED


def trial_duration(protocol: str) -> float:
    """Seconds recorded per trial of ``protocol``."""
    return TRIAL_DURATIONS[check_protocol(protocol)]


def check_duration(duration: float) -> float:
    """``duration`` (s) as a float if it lies in :data:`DURATION_RANGE`, else a ``ValueError``."""
    low, high = DURATION_RANGE
    number = isinstance(duration, (int, float, np.integer, np.floating)) and not isinstance(duration, bool)
    if not (number and low <= duration <= high):
        raise ValueError(f"duration must be a number of seconds in [{low:.4g}, {high:g}] "
                         f"(one 70 Hz sample to 10 minutes), got {duration!r}")
    return float(duration)


def check_physics(name: str) -> str:
    """``name`` if datasets can be made on that physics version, else a ValueError naming it."""
    if name not in TRIAL_ENVS:
        raise ValueError(f"datasets are made on physics {sorted(TRIAL_ENVS)}, got {name!r}")
    return name


def check_protocol(name: str) -> str:
    if name not in PROTOCOLS:
        raise ValueError(f"unknown protocol {name!r}; expected one of {PROTOCOLS}")
    return name


def trial_spec(protocol: str, index: int, root_seed: int, hand: str) -> TrialSpec:
    """The ``index``-th trial of ``protocol`` under ``root_seed`` (pure function)."""
    check_protocol(protocol)
    if index < 0:
        raise ValueError(f"trial index must be >= 0, got {index}")
    choice_seq, env_seq = np.random.SeedSequence(root_seed, spawn_key=(index,)).spawn(2)
    rng = np.random.default_rng(choice_seq)
    env_seed = int(env_seq.generate_state(1, dtype=np.uint32)[0])
    layout = LAYOUT[protocol]
    if protocol == "arapi2020":
        obj = ARAPI_OBJECTS[index // 2 % len(ARAPI_OBJECTS)]
        tethered = index % 2 == 1
        return TrialSpec(
            protocol, index, hand, layout, obj, "lateral",
            "tether" if tethered else "none", "failure" if tethered else "success", env_seed,
        )  # fmt: skip
    if protocol == "averta2021":
        grasp = ("top", "lateral")[int(rng.integers(2))]
        obj, sag = AVERTA_GRASPS[grasp][int(rng.integers(len(AVERTA_GRASPS[grasp])))]
        return TrialSpec(protocol, index, hand, layout, obj, grasp, "sag_pull", "any", env_seed, weak_effort=sag,
                         weak_ramp=AVERTA_SAG_RAMP, pull_force=AVERTA_PULL, pull_delay=AVERTA_PULL_DELAY)
    objects = OBJECT_GROUPS[EVERYDAY_GROUP]
    obj = objects[int(rng.integers(len(objects)))]
    weak = index % 2 == 1
    return TrialSpec(
        protocol, index, hand, layout, obj, grasp_for(obj),
        "weak_closure" if weak else "none", "failure" if weak else "success", env_seed,
        weak_effort=SLIP_EFFORT if weak else None, mass_range=(0.2, 0.7),
    )  # fmt: skip
