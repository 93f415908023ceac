"""Dataset protocols: which trials a paper's acquisition campaign is made of.

Every trial is a :class:`TrialSpec` derived from one root seed: trial ``i`` gets the
``numpy.random.SeedSequence(root, spawn_key=(i,))`` child, whose first spawned stream draws
the protocol's choices (object, grasp, intent) and whose second seeds the env. The same
root seed therefore gives the same trials, whatever the number of workers or the order in
which they run.

| protocol | objects | grasps | layout | intended mix (labels come from the simulation) |
|---|---|---|---|---|
| ``arapi2020`` | 6 eigen-objects (rough/smooth) | by height | ``arapi16`` | 1/2 free (``none``), 1/2 tethered (``tether``) |
| ``averta2021`` | 4 handles, +200-700 g | by height (sphere top, cylinder lateral) | ``averta17`` | 1/3 ``none``, 2/3 ``weak_closure`` (central or lateral slips, as physics decides) |
| ``everyday`` | 12 household objects, 200-700 g | by height | ``averta17`` | 1/2 ``none``, 1/2 ``weak_closure`` |

Averta's slip directions are left to physics, not written as labels: every failure intent
takes a sagging grip (``weak_closure``), and gravity then pulls along the palm normal in a
top grasp and across the fingers in a lateral grasp, while the object's shape decides how
it actually leaves the hand (a lateral grasp of a smooth cylinder mostly slides out along
the fingers, a central slip). The paper's second-arm pull is not used: with a sagging grip
it ejects the object from the simulated hand (5 of 6 pull trials diverged when we tried),
and with a firm one it never makes anything slip (0 of 7).

The scripted arm lifts slowly (:data:`LIFT_SPEED`, 3 cm/s), as a careful demonstrator
does: a tethered object is then pulled out of the hand over seconds, not in one jerk, and
weak-closure slips develop within the trial (:data:`TRIAL_DURATIONS`).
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

#: Motor force fractions that make weak-closure trials slip rather than never lift.
SLIP_EFFORT = (0.12, 0.3)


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
    intent: str  # what the protocol aimed for: success or failure
    env_seed: int
    pull_angles: tuple[float, ...] | None = None
    weak_effort: tuple[float, float] | None = None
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
        objects = OBJECT_GROUPS["eigen"]
        obj = objects[index // 2 % len(objects)]
        tethered = index % 2 == 1
        return TrialSpec(
            protocol, index, hand, layout, obj, grasp_for(obj),
            "tether" if tethered else "none", "failure" if tethered else "success", env_seed,
        )  # fmt: skip
    if protocol == "averta2021":
        objects = OBJECT_GROUPS["handles"]
        obj = objects[int(rng.integers(len(objects)))]
        grasp = grasp_for(obj)  # tall handles lateral, short ones top (Averta 2021)
        intent = ("success", "failure", "failure")[index % 3]
        if intent == "success":
            return TrialSpec(protocol, index, hand, layout, obj, grasp, "none", intent, env_seed)
        return TrialSpec(
            protocol, index, hand, layout, obj, grasp, "weak_closure", intent, env_seed,
            weak_effort=SLIP_EFFORT,
        )  # fmt: skip
    objects = OBJECT_GROUPS[EVERYDAY_GROUP]
    obj = objects[int(rng.integers(len(objects)))]
    weak = index % 2 == 1
    return TrialSpec(
        protocol, index, hand, layout, obj, grasp_for(obj),
        "weak_closure" if weak else "none", "failure" if weak else "success", env_seed,
        weak_effort=SLIP_EFFORT if weak else None, mass_range=(0.2, 0.7),
    )  # fmt: skip
