"""Household objects of the human-inspired grasping tasks, generated from primitives, and the
table configurations they are grasped in.

The chapter tests on 20 unseen household objects in 111 configurations. Here eleven kinds of
household shape (:data:`KINDS`) draw their sizes, surface and density from seeded ranges;
the package generates a **training** set (:data:`TRAIN_OBJECTS`, used to develop, to train
the classifier and to find the oracle) and a **test** set (:data:`TEST_OBJECTS`, 24
objects in :data:`TEST_COUNTS`, never used in development) from two independent
``SeedSequence`` children of :data:`HOUSEHOLD_SEED`. Every object is registered in
``models.objects.OBJECTS`` (family ``household``, groups ``household_train``,
``household_test``, ``household``).

A configuration (:func:`draw_configuration`, drawn by the tasks per episode; the
leaderboards' 111 seeded test episodes are the 111 test configurations) is the object's yaw
on the table, the error of its localisation (the robot aims at where it believes the
object is, up to 15 mm off) and the primitive a person would use on it, the **human label**
of its kind at that yaw (the chapter's premise: people choose the primitive by the object's
shape and pose). Long objects lying on the table take Top when
they lie across the fingers of Top (along ``y``), Top-left or Top-right when they lie at 45
deg either way (across those primitives' fingers); small compact ones a Pinch; thin sticks a
Pinch-left / Pinch-right across those primitives' fingers; flat ones a Slide; footed trays
Bottom; tall ones Lateral.

| kind | shape | sizes (mm) | human label |
|---|---|---|---|
| ``box`` | box, long side along ``y`` | 50-80 x 60-100 x 40-80 | top |
| ``ball`` | sphere | radius 30-45 | top |
| ``fruit`` | ellipsoid | semi-axes 30-45 x 28-40 x 28-40 | top |
| ``bar`` | box lying | 140-200 x 35-50 x 35-50 | top_left / top_right by yaw |
| ``roll`` | cylinder lying (along its ``x``) | length 140-200, radius 20-30 | top_left / top_right by yaw |
| ``cube`` | small box | 15-30 x 15-30 x 20-40 | pinch |
| ``stick`` | thin cylinder lying | length 80-120, radius 8-12 | pinch_left / pinch_right by yaw |
| ``flat`` | thin box | 140-220 x 100-160 x 12-25 | slide |
| ``tray`` | square tray on a foot | side 140-200, walls 40-60 high on a 25-30 mm foot | bottom |
| ``bottle`` | bottle: cylinder and neck | radius 30-40, height 200-260 | lateral |
| ``carton`` | tall box standing | 60-90 x 40-60 x 200-260 | lateral |
"""

from __future__ import annotations

import dataclasses
import math
import numpy as np

from softgrasp_gym.models.objects import OBJECT_GROUPS, OBJECTS, SHAPES, SHAPE_PARAMETERS, ObjectSpec, Part, Shape

HOUSEHOLD_SEED = 20260613
N_TRAIN_PER_KIND = 3
N_TEST_CONFIGURATIONS = 111  # the test episodes of the leaderboards
LOCALISATION_ERROR = 0.015  # m, radius of the uniform disk of aiming errors
YAW_JITTER = math.radians(10.0)


# --- shapes the household objects need beyond models.objects ---------------------------------


def _lying_cylinder(radius, length):
    return (Part("geom", "cylinder", (0.0, 0.0, radius), (radius, length / 2), axis="x"),)


def _tray(side, wall_height, wall, foot_radius, foot_height):
    a, t = side / 2, wall
    floor_top = foot_height + t
    z = floor_top + wall_height / 2
    return (
        Part("foot", "cylinder", (0.0, 0.0, foot_height / 2), (foot_radius, foot_height / 2)),
        Part("floor", "box", (0.0, 0.0, foot_height + t / 2), (a, a, t / 2)),
        Part("wall_near", "box", (0.0, -(a - t / 2), z), (a, t / 2, wall_height / 2)),
        Part("wall_far", "box", (0.0, a - t / 2, z), (a, t / 2, wall_height / 2)),
        Part("wall_left", "box", (-(a - t / 2), 0.0, z), (t / 2, a - t, wall_height / 2)),
        Part("wall_right", "box", (a - t / 2, 0.0, z), (t / 2, a - t, wall_height / 2)),
    )


def _tray_checks(size):
    if 2 * size["wall"] >= size["side"]:
        return f"wall={size['wall']} must be below half of side={size['side']}"
    if size["foot_radius"] >= size["side"] / 2:
        return f"foot_radius={size['foot_radius']} must be below half of side={size['side']}"
    return None


HOUSEHOLD_SHAPES: dict[str, Shape] = {
    "lying_cylinder": Shape(("radius", "length"), _lying_cylinder),
    "tray": Shape(("side", "wall_height", "wall", "foot_radius", "foot_height"), _tray, (_tray_checks,)),
}


# --- kinds -----------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Kind:
    """A household kind: its shape, the ranges of its size parameters (m, in the shape's
    order), its yaw on the table and the human label for a yaw (``labels``: yaw in degrees ->
    primitive, the nearest one applies)."""

    name: str
    shape: str
    ranges: tuple[tuple[float, float], ...]
    labels: tuple[tuple[float, str], ...]
    density: tuple[float, float] = (250.0, 700.0)  # kg/m^3 of the solid volume

    def label(self, yaw: float) -> str:
        """The human label at ``yaw`` (rad); the labels' yaws are modulo 180 deg."""
        deg = math.degrees(yaw) % 180.0
        return min(self.labels, key=lambda item: min(abs(deg - item[0]), 180.0 - abs(deg - item[0])))[1]


#: Long objects lie across Top's fingers (+x) at yaw 90 deg; Top-left's fingers point at -45
#: deg, so a long object across them lies at 45 deg, Top-right's at 135 deg. Pinch-left's
#: fingers point at 19.5 deg (sticks across them at 109.5), Pinch-right's at -32 (58 deg).
KINDS: tuple[Kind, ...] = (
    Kind("box", "box", ((0.05, 0.08), (0.06, 0.10), (0.04, 0.08)), ((0.0, "top"),)),  # long side along y
    Kind("ball", "sphere", ((0.030, 0.045),), ((0.0, "top"),)),
    Kind("fruit", "ellipsoid", ((0.030, 0.045), (0.028, 0.040), (0.028, 0.040)), ((0.0, "top"),)),
    Kind("bar", "box", ((0.14, 0.20), (0.035, 0.05), (0.035, 0.05)),
         ((90.0, "top"), (45.0, "top_left"), (135.0, "top_right"))),
    Kind("roll", "lying_cylinder", ((0.020, 0.030), (0.14, 0.20)),
         ((90.0, "top"), (45.0, "top_left"), (135.0, "top_right"))),
    Kind("cube", "box", ((0.015, 0.030), (0.015, 0.030), (0.020, 0.040)), ((0.0, "pinch"),)),
    Kind("stick", "lying_cylinder", ((0.008, 0.012), (0.08, 0.12)),
         ((109.5, "pinch_left"), (58.0, "pinch_right"))),
    Kind("flat", "box", ((0.14, 0.22), (0.10, 0.16), (0.012, 0.025)), ((0.0, "slide"),)),
    Kind("tray", "tray", ((0.14, 0.20), (0.04, 0.06), (0.006, 0.010), (0.030, 0.040), (0.025, 0.030)),
         ((0.0, "bottom"),)),
    Kind("bottle", "bottle", ((0.030, 0.040), (0.17, 0.22), (0.012, 0.016), (0.03, 0.04)), ((0.0, "lateral"),)),
    Kind("carton", "box", ((0.06, 0.09), (0.04, 0.06), (0.20, 0.26)), ((0.0, "lateral"),)),
)  # fmt: skip
KIND_BY_NAME: dict[str, Kind] = {k.name: k for k in KINDS}
#: Yaws (deg) at which a kind is placed: each label's yaw (the kinds with one label: any yaw
#: a person would meet, 0 or 90 for boxes, whose footprint is not square).
PLACEMENT_YAWS: dict[str, tuple[float, ...]] = {
    "box": (0.0,), "ball": (0.0,), "fruit": (0.0, 90.0), "bar": (45.0, 135.0), "roll": (45.0, 135.0),
    "cube": (0.0, 45.0), "stick": (109.5, 58.0), "flat": (0.0,), "tray": (0.0,), "bottle": (0.0,),
    "carton": (0.0, 90.0),
}  # fmt: skip
#: Test objects per kind: every label gets 2-3 objects (bars, rolls and sticks carry two labels).
TEST_COUNTS: dict[str, int] = {
    "box": 1, "ball": 1, "fruit": 1, "bar": 3, "roll": 2, "cube": 3, "stick": 4, "flat": 3, "tray": 3,
    "bottle": 2, "carton": 1,
}  # fmt: skip


@dataclasses.dataclass(frozen=True)
class HouseholdObject:
    """A generated object and the kind it was drawn from."""

    spec: ObjectSpec
    kind: str
    split: str


def _draw(kind: Kind, split: str, index: int, rng: np.random.Generator) -> HouseholdObject:
    size = tuple(float(rng.uniform(lo, hi)) for lo, hi in kind.ranges)
    surface = ("rough", "smooth")[int(rng.integers(2))]
    density = float(rng.uniform(*kind.density))
    shape = HOUSEHOLD_SHAPES.get(kind.shape) or SHAPES[kind.shape]
    volume = sum(p.volume for p in shape.parts(*size))
    mass = float(np.clip(density * volume, 0.03, 0.8))
    name = f"household_{split}_{kind.name}{index}_{surface}"
    return HouseholdObject(ObjectSpec(name, "household", kind.shape, size, surface, round(mass, 4)), kind.name, split)


def _generate() -> tuple[tuple[HouseholdObject, ...], tuple[HouseholdObject, ...]]:
    train_seq, test_seq = np.random.SeedSequence(HOUSEHOLD_SEED).spawn(2)
    rng = np.random.default_rng(train_seq)
    train = tuple(_draw(k, "train", i, rng) for k in KINDS for i in range(N_TRAIN_PER_KIND))
    rng = np.random.default_rng(test_seq)
    test = tuple(_draw(k, "test", i, rng) for k in KINDS for i in range(TEST_COUNTS[k.name]))
    return train, test


def _register(shapes: dict[str, Shape]) -> tuple[tuple[HouseholdObject, ...], tuple[HouseholdObject, ...]]:
    for name, shape in shapes.items():
        SHAPES.setdefault(name, shape)
        SHAPE_PARAMETERS.setdefault(name, shape.parameters)
    train, test = _generate()
    for obj in (*train, *test):
        OBJECTS[obj.spec.name] = obj.spec
    OBJECT_GROUPS["household_train"] = tuple(o.spec.name for o in train)
    OBJECT_GROUPS["household_test"] = tuple(o.spec.name for o in test)
    OBJECT_GROUPS["household"] = OBJECT_GROUPS["household_train"] + OBJECT_GROUPS["household_test"]
    return train, test


TRAIN_OBJECTS, TEST_OBJECTS = _register(HOUSEHOLD_SHAPES)
HOUSEHOLD: dict[str, HouseholdObject] = {o.spec.name: o for o in (*TRAIN_OBJECTS, *TEST_OBJECTS)}


# --- configurations --------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Configuration:
    """An object on the table as a trial meets it.

    Attributes:
        yaw: the object's yaw on the table (rad).
        error: localisation error (m, world x, y): the robot aims at the object's position
            plus this.
        label: the human label (a primitive name; ``""`` for an object of another family).
    """

    yaw: float
    error: tuple[float, float]
    label: str


def draw_configuration(name: str, rng: np.random.Generator) -> Configuration:
    """A configuration of object ``name``: one of its kind's placement yaws (uniformly) with a
    jitter of +-10 deg, and a localisation error uniform in a 15 mm disk; an object of
    another family gets a uniform yaw and no label."""
    if name in HOUSEHOLD:
        kind = KIND_BY_NAME[HOUSEHOLD[name].kind]
        yaws = PLACEMENT_YAWS[kind.name]
        base = math.radians(yaws[int(rng.integers(len(yaws)))])
        yaw, label = base + float(rng.uniform(-YAW_JITTER, YAW_JITTER)), kind.label(base)
    else:
        yaw, label = float(rng.uniform(-math.pi, math.pi)), ""
    radius = LOCALISATION_ERROR * math.sqrt(float(rng.random()))
    angle = float(rng.uniform(0.0, 2.0 * math.pi))
    return Configuration(yaw, (radius * math.cos(angle), radius * math.sin(angle)), label)
