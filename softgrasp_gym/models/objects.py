"""Graspable objects: the eigen-objects of Arapi et al. 2020, the handles of Averta et al. 2021
and the everyday (household, YCB-like) objects of the ``everyday`` protocol.

Every object is a frozen :class:`ObjectSpec` built into an ``mujoco.MjSpec`` as one free body
whose frame origin is the centre of its base (``+z`` up), resting on the table at identity
orientation. Sizes are in metres, masses in kg.

Eigen-objects (3D-printed, PLA at partial infill): a cylinder (height 95 mm, radius 40 mm), a
square pyramid (height 60 mm, base side 80 mm; a convex mesh of its 5 vertices) and an
L-shaped polyhedron (L1 = 40 mm, L2 = 80 mm), each rough or smooth. The L is a prism whose
profile lies in the x-z plane: an upright leg L2 tall and a foot L1 long (both lengths are outer
dimensions), legs 20 mm thick, extruded 40 mm along y. Handles: a sphere (radius 35 mm) and an
upright cylinder (radius 30 mm, height 120 mm), rough (sandpaper) or smooth, carrying an added
mass that the task draws; the builder takes the total mass.

Everyday objects: the ten YCB-like household objects of Averta et al. 2021 and a rough and a
smooth L-shape (the eigen L under new names), built from MuJoCo primitives. The ``everyday``
protocol draws their total mass from 200-700 g; ``base_mass`` is the real object's, used when no
mass range is given. Extents are the object's bounding box at rest, x by y by z (mm); handles
and the tube's cap point along ``-x``, away from the fingers of both grasps. The grasp follows
the height (lateral from 75 mm, see ``agents/scripted.py``).

| object | after | shape | extents (mm) | base mass (g) | surface | grasp |
|---|---|---|---|---|---|---|
| ``everyday_sauce_bottle_smooth`` | YCB 006 mustard bottle | flat_bottle | 85 x 50 x 175 | 603 | smooth | lateral |
| ``everyday_apple_smooth`` | YCB 013 apple, wooden | ellipsoid | 75 x 75 x 70 | 120 | smooth | top |
| ``everyday_tennis_ball_rough`` | YCB 056 tennis ball, felt | sphere | 65.4 x 65.4 x 65.4 | 58 | rough | top |
| ``everyday_squeeze_tube_smooth`` | 75 ml toothpaste tube, lying | tube | 180 x 48 x 40 | 100 | smooth | top |
| ``everyday_mug_smooth`` | YCB 025 mug, glazed | mug | 113 x 80 x 82 | 118 | smooth | lateral |
| ``everyday_box_rough`` | small cardboard box (YCB 061 brick size) | box | 75 x 50 x 50 | 80 | rough | top |
| ``everyday_saucepan_smooth`` | small steel milk pan | saucepan | 195 x 110 x 70 | 450 | smooth | top |
| ``everyday_water_bottle_smooth`` | 500 ml PET water bottle | bottle | 65 x 65 x 195 | 520 | smooth | lateral |
| ``everyday_food_box_rough`` | YCB 004 sugar box (38 mm deep, here 40) | box | 89 x 40 x 175 | 514 | rough | lateral |
| ``everyday_shampoo_bottle_smooth`` | 250 ml shampoo bottle | flat_bottle | 70 x 45 x 185 | 280 | smooth | lateral |
| ``everyday_lshape_rough`` | eigen L-shape | lshape | 40 x 40 x 80 | 100 | rough | lateral |
| ``everyday_lshape_smooth`` | eigen L-shape | lshape | 40 x 40 x 80 | 100 | smooth | lateral |

Shapes (:data:`SHAPES`) turn the size parameters into primitive parts (:class:`Part`); the
height and the grasp targets follow from the parts, so a shape is defined in one place.
Bottles are a body (a cylinder, or a box for a flat bottle) with a cylindrical neck on top; the
mug is a cylinder with a C handle (two box arms and a capsule grip); the saucepan a short wide
cylinder with a flat box handle flush with the rim; the squeeze tube a flattened ellipsoid
lying along x with a screw cap (a cylinder) at one end and a crimped seal (a thin box) at the
other. Bodies are solid, overlaps of a few millimetres join the parts.

Sliding friction follows the surface (:data:`SURFACE_FRICTION`); mass is distributed over the
geoms in proportion to their volume, so scaling it never moves the centre of mass.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Mapping, Sequence

import mujoco
import numpy as np

from softgrasp_gym.models import grasp_pose_objects

SURFACE_FRICTION: dict[str, float] = {"rough": 1.0, "smooth": 0.5}
TORSIONAL_FRICTION = 0.03  # m: soft pads have wide contact patches
ROLLING_FRICTION = 0.005  # m: resists fingers rolling over the surface
CONDIM = 6  # sliding, torsional and rolling friction: no creep in a held grasp

FAMILIES = ("eigen", "handle", "everyday", grasp_pose_objects.FAMILY, "household")
# Rough surfaces are darker.
SURFACE_RGBA: dict[str, tuple[float, float, float, float]] = {
    "rough": (0.35, 0.22, 0.15, 1.0),
    "smooth": (0.85, 0.75, 0.55, 1.0),
}
LATERAL_HEIGHT_FRACTION = 0.45
JOINT_OVERLAP = 0.002  # m by which an attached part (handle arm, cap, seal) enters its body


def _choices(values) -> str:
    return ", ".join(repr(v) for v in values)


# --- primitive parts -------------------------------------------------------------------------

_GEOM_TYPES = {
    "box": mujoco.mjtGeom.mjGEOM_BOX,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
    "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
    "ellipsoid": mujoco.mjtGeom.mjGEOM_ELLIPSOID,
    "pyramid": mujoco.mjtGeom.mjGEOM_MESH,
}
# Orientation of a cylinder's or capsule's long axis: quaternion taking the geom's z onto it.
_AXIS_QUAT = {"z": (1.0, 0.0, 0.0, 0.0), "x": (math.sqrt(0.5), 0.0, math.sqrt(0.5), 0.0)}


@dataclasses.dataclass(frozen=True)
class Part:
    """One primitive geom of an object, in the body frame (m), before masses are assigned.

    ``size`` as MuJoCo's geom size: box half-extents ``(x, y, z)``; cylinder and capsule
    ``(radius, half_length)`` along ``axis``; sphere ``(radius,)``; ellipsoid semi-axes
    ``(x, y, z)``; pyramid (a square-based convex mesh, apex up) ``(half_base, height)``, whose
    ``pos`` is the centre of its base rather than of the geom.
    """

    suffix: str
    kind: str
    pos: tuple[float, float, float]
    size: tuple[float, ...]
    axis: str = "z"

    @property
    def half_extents(self) -> tuple[float, float, float]:
        """Half-size of the part's bounding box along x, y, z."""
        s = self.size
        if self.kind in ("box", "ellipsoid"):
            return s[0], s[1], s[2]
        if self.kind == "sphere":
            return s[0], s[0], s[0]
        if self.kind == "pyramid":
            return s[0], s[0], s[1] / 2
        # cylinder, capsule: radius across the axis, half-length (+ cap) along it
        along = s[1] + (s[0] if self.kind == "capsule" else 0.0)
        return (along, s[0], s[0]) if self.axis == "x" else (s[0], s[0], along)

    @property
    def centre_z(self) -> float:
        """Height of the bounding box's centre."""
        return self.pos[2] + (self.size[1] / 2 if self.kind == "pyramid" else 0.0)

    @property
    def top(self) -> float:
        return self.centre_z + self.half_extents[2]

    @property
    def volume(self) -> float:
        s = self.size
        if self.kind == "box":
            return 8.0 * s[0] * s[1] * s[2]
        if self.kind == "cylinder":
            return math.pi * s[0] * s[0] * (2.0 * s[1])
        if self.kind == "capsule":
            return math.pi * s[0] * s[0] * (2.0 * s[1]) + 4.0 / 3.0 * math.pi * s[0] ** 3
        if self.kind == "sphere":
            return 4.0 / 3.0 * math.pi * s[0] ** 3
        if self.kind == "ellipsoid":
            return 4.0 / 3.0 * math.pi * s[0] * s[1] * s[2]
        return (2.0 * s[0]) ** 2 * s[1] / 3  # pyramid

    def half_depth(self, z: float) -> float | None:
        """Half of the part's y-extent on the line ``x = pos.x`` at height ``z``, or None where
        that line misses the part."""
        s = self.size
        dz = z - self.centre_z
        if abs(dz) >= self.half_extents[2]:
            return None
        if self.kind == "box":
            return s[1]
        if self.kind in ("cylinder", "capsule") and self.axis == "z":
            beyond = abs(dz) - s[1]  # > 0 only in a capsule's hemispherical end
            return s[0] if beyond <= 0 else math.sqrt(s[0] * s[0] - beyond * beyond)
        if self.kind in ("sphere", "cylinder", "capsule"):  # a circle across y-z
            return math.sqrt(s[0] * s[0] - dz**2)
        if self.kind == "ellipsoid":
            return s[1] * math.sqrt(1.0 - (dz / s[2]) ** 2)
        return s[0] * (1.0 - (z - self.pos[2]) / s[1])  # pyramid: faces narrow linearly

    def geom_kwargs(self, spec: mujoco.MjSpec, geom: str) -> dict:
        """``add_geom`` arguments; a pyramid adds its mesh to ``spec``."""
        kwargs = dict(type=_GEOM_TYPES[self.kind], pos=list(self.pos))
        if self.kind == "pyramid":
            a, h = self.size
            mesh = f"{geom}_mesh"
            spec.add_mesh(
                name=mesh,
                uservert=[-a, -a, 0, a, -a, 0, a, a, 0, -a, a, 0, 0, 0, h],
                inertia=mujoco.mjtMeshInertia.mjMESH_INERTIA_CONVEX,
            )
            return dict(kwargs, meshname=mesh)
        kwargs["size"] = list(self.size) + [0.0] * (3 - len(self.size))
        if self.axis != "z":
            kwargs["quat"] = list(_AXIS_QUAT[self.axis])
        return kwargs


# --- shapes ----------------------------------------------------------------------------------


def _cylinder(radius, height):
    return (Part("geom", "cylinder", (0.0, 0.0, height / 2), (radius, height / 2)),)


def _sphere(radius):
    return (Part("geom", "sphere", (0.0, 0.0, radius), (radius,)),)


def _ellipsoid(semi_x, semi_y, semi_z):
    return (Part("geom", "ellipsoid", (0.0, 0.0, semi_z), (semi_x, semi_y, semi_z)),)


def _box(length, width, height):
    return (Part("geom", "box", (0.0, 0.0, height / 2), (length / 2, width / 2, height / 2)),)


def _pyramid(base_side, height):
    return (Part("geom", "pyramid", (0.0, 0.0, 0.0), (base_side / 2, height)),)


def _lshape(foot_length, upright_height, thickness, depth):
    # Upright leg over x in [-L1/2, -L1/2 + t], foot over the rest of [-L1/2, L1/2].
    x0, t = -foot_length / 2, thickness
    foot = foot_length - t
    return (
        Part("upright", "box", (x0 + t / 2, 0.0, upright_height / 2),
             (t / 2, depth / 2, upright_height / 2)),
        Part("foot", "box", (x0 + t + foot / 2, 0.0, t / 2), (foot / 2, depth / 2, t / 2)),
    )  # fmt: skip


def _neck(body_height, neck_radius, neck_height):
    return Part("neck", "cylinder", (0.0, 0.0, body_height + neck_height / 2),
                (neck_radius, neck_height / 2))  # fmt: skip


def _bottle(radius, body_height, neck_radius, neck_height):
    return (*_cylinder(radius, body_height), _neck(body_height, neck_radius, neck_height))


def _flat_bottle(width, depth, body_height, neck_radius, neck_height):
    return (*_box(width, depth, body_height), _neck(body_height, neck_radius, neck_height))


MUG_HANDLE = (0.010, 0.012)  # m: thickness of the arms and grip, width (along y)
MUG_HANDLE_SPAN = (0.20, 0.85)  # fractions of the height between which the handle runs


def _mug(radius, height, handle_reach):
    t, w = MUG_HANDLE
    z_lo, z_hi = (f * height for f in MUG_HANDLE_SPAN)
    x_grip = -(radius + handle_reach - t / 2)  # the grip's axis; arms run from the wall to it
    x_wall = -radius + JOINT_OVERLAP
    arm = ((x_wall + x_grip) / 2, (x_wall - x_grip) / 2)  # centre, half-length
    return (
        *_cylinder(radius, height),
        Part("handle_top", "box", (arm[0], 0.0, z_hi - t / 2), (arm[1], w / 2, t / 2)),
        Part("handle_bottom", "box", (arm[0], 0.0, z_lo + t / 2), (arm[1], w / 2, t / 2)),
        Part("handle_grip", "capsule", (x_grip, 0.0, (z_lo + z_hi) / 2),
             (t / 2, (z_hi - z_lo - t) / 2)),
    )  # fmt: skip


PAN_HANDLE = (0.012, 0.022)  # m: thickness, width (along y)


def _saucepan(radius, height, handle_length):
    t, w = PAN_HANDLE
    half = (handle_length + JOINT_OVERLAP) / 2
    return (
        *_cylinder(radius, height),
        Part("handle", "box", (-(radius + handle_length) + half, 0.0, height - t / 2),
             (half, w / 2, t / 2)),
    )  # fmt: skip


TUBE_BODY = 0.8  # share of the length taken by the body; cap and seal take a tenth each
TUBE_CAP_RADIUS = 0.35  # fraction of the height
TUBE_SEAL_THICKNESS = 0.075  # fraction of the height


def _tube(length, width, height):
    a = TUBE_BODY * length / 2  # body semi-axis along x
    end = (length / 2 - a + JOINT_OVERLAP) / 2  # half-length of the cap and of the seal
    mid = length / 2 - end
    z = height / 2
    return (
        Part("body", "ellipsoid", (0.0, 0.0, z), (a, width / 2, z)),
        Part("cap", "cylinder", (-mid, 0.0, z), (TUBE_CAP_RADIUS * height, end), axis="x"),
        Part("seal", "box", (mid, 0.0, z), (end, width / 2, TUBE_SEAL_THICKNESS * z)),
    )


SizeCheck = Callable[[Mapping[str, float]], "str | None"]


def _below(small: str, *large: str, scale: float = 1.0) -> SizeCheck:
    """Check that ``small < scale * large`` for every ``large``; returns the error or None."""

    def check(size: Mapping[str, float]) -> str | None:
        if all(size[small] < scale * size[q] for q in large):
            return None
        factor = "" if scale == 1.0 else f"{scale:g} x "
        bounds = " and ".join(f"{factor}{q}={size[q]}" for q in large)
        return f"{small}={size[small]} must be below {bounds}"

    return check


def _above(param: str, limit: float, what: str) -> SizeCheck:
    """Check that ``param`` exceeds ``limit``, a fixed dimension of the shape (``what``)."""

    def check(size: Mapping[str, float]) -> str | None:
        if size[param] > limit:
            return None
        return f"{param}={size[param]} must be above {what}, {limit} m"

    return check


@dataclasses.dataclass(frozen=True)
class Shape:
    """A shape: its size parameters (the order of ``ObjectSpec.size``), the builder of its parts
    (called with the size values) and the checks its sizes must pass beyond being positive."""

    parameters: tuple[str, ...]
    parts: Callable[..., tuple[Part, ...]]
    checks: tuple[SizeCheck, ...] = ()


SHAPES: dict[str, Shape] = {
    "cylinder": Shape(("radius", "height"), _cylinder),
    "pyramid": Shape(("base_side", "height"), _pyramid),
    "lshape": Shape(
        ("foot_length", "upright_height", "thickness", "depth"),
        _lshape,
        (_below("thickness", "foot_length", "upright_height"),),
    ),
    "sphere": Shape(("radius",), _sphere),
    "ellipsoid": Shape(("semi_x", "semi_y", "semi_z"), _ellipsoid),
    "box": Shape(("length", "width", "height"), _box),
    "bottle": Shape(
        ("radius", "body_height", "neck_radius", "neck_height"),
        _bottle,
        (_below("neck_radius", "radius"),),
    ),
    "flat_bottle": Shape(
        ("width", "depth", "body_height", "neck_radius", "neck_height"),
        _flat_bottle,
        (_below("neck_radius", "width", "depth", scale=0.5),),
    ),
    "mug": Shape(
        ("radius", "height", "handle_reach"),
        _mug,
        (_above("handle_reach", MUG_HANDLE[0], "the handle's thickness"),),
    ),
    "saucepan": Shape(
        ("radius", "height", "handle_length"),
        _saucepan,
        (_above("height", PAN_HANDLE[0], "the handle's thickness"),),
    ),
    "tube": Shape(("length", "width", "height"), _tube),
}
# Shape -> names of its size parameters, in the order of ``ObjectSpec.size``.
SHAPE_PARAMETERS: dict[str, tuple[str, ...]] = {k: s.parameters for k, s in SHAPES.items()}


@dataclasses.dataclass(frozen=True)
class ObjectSpec:
    """One graspable object.

    ``size`` per shape (m), in the order of :data:`SHAPE_PARAMETERS`: e.g. cylinder
    ``(radius, height)``; pyramid ``(base_side, height)``; lshape ``(foot_length L1,
    upright_height L2, thickness, depth)``; sphere ``(radius,)``; box ``(length, width,
    height)`` along x, y, z.
    """

    name: str
    family: str
    shape: str
    size: tuple[float, ...]
    surface: str
    base_mass: float

    def __post_init__(self) -> None:
        if self.family not in FAMILIES:
            raise ValueError(
                f"unknown family {self.family!r}; expected one of {_choices(FAMILIES)}"
            )
        if self.shape not in SHAPES:
            raise ValueError(
                f"unknown shape {self.shape!r}; expected one of {_choices(SHAPES)}"
            )
        if self.surface not in SURFACE_FRICTION:
            raise ValueError(
                f"unknown surface {self.surface!r}; expected one of {_choices(SURFACE_FRICTION)}"
            )
        shape = SHAPES[self.shape]
        params = shape.parameters
        size = tuple(float(v) for v in self.size)
        if len(size) != len(params):
            raise ValueError(
                f"{self.shape} size {self.size!r} must have {len(params)} values {params}"
            )
        for param, value in zip(params, size):
            if not value > 0 or not math.isfinite(value):
                raise ValueError(f"{self.shape} {param}={value} must be positive")
        named = dict(zip(params, size))
        for check in shape.checks:
            if (error := check(named)) is not None:
                raise ValueError(f"{self.shape} {error}")
        if not self.base_mass > 0 or not math.isfinite(self.base_mass):
            raise ValueError(f"base_mass={self.base_mass} must be positive")
        object.__setattr__(self, "size", size)

    @functools.cached_property
    def parts(self) -> tuple[Part, ...]:
        """The primitive geoms, in the body frame."""
        return SHAPES[self.shape].parts(*self.size)

    @property
    def height(self) -> float:
        """Resting height above the table (m)."""
        return max(p.top for p in self.parts)

    @property
    def friction(self) -> float:
        """Sliding friction coefficient of the surface."""
        return SURFACE_FRICTION[self.surface]

    @property
    def grasp_point(self) -> tuple[float, float, float]:
        """Top centre: the centre of the top of the highest part (the first of equals)."""
        part = max(self.parts, key=lambda p: p.top)
        return part.pos[0], part.pos[1], part.top

    @property
    def lateral_point(self) -> tuple[float, float, float]:
        """Point of the ``-y`` side at ``LATERAL_HEIGHT_FRACTION`` of the height: on the part
        reaching out furthest towards ``-y`` at that height, in line with its centre."""
        z = LATERAL_HEIGHT_FRACTION * self.height
        reach = [
            (p.pos[1] - d, k, p)
            for k, p in enumerate(self.parts)
            if (d := p.half_depth(z)) is not None
        ]
        y, _, part = min(reach)
        return part.pos[0], y, z


def _variants(
    family: str,
    stem: str,
    shape: str,
    size: tuple[float, ...],
    base_mass: float,
    surfaces: Sequence[str] = tuple(SURFACE_FRICTION),
) -> list[ObjectSpec]:
    """One object per surface, named ``{stem}_{surface}``."""
    return [
        ObjectSpec(f"{stem}_{surface}", family, shape, size, surface, base_mass)
        for surface in surfaces
    ]


def _everyday(item: str, shape: str, size: tuple[float, ...], base_mass: float, surface: str):
    return _variants("everyday", f"everyday_{item}", shape, size, base_mass, (surface,))


OBJECTS: dict[str, ObjectSpec] = {
    spec.name: spec
    for spec in (
        *_variants("eigen", "cylinder", "cylinder", (0.040, 0.095), 0.180),
        *_variants("eigen", "pyramid", "pyramid", (0.080, 0.060), 0.120),
        *_variants("eigen", "lshape", "lshape", (0.040, 0.080, 0.020, 0.040), 0.100),
        *_variants("handle", "handle_sphere", "sphere", (0.035,), 0.060),
        *_variants("handle", "handle_cylinder", "cylinder", (0.030, 0.120), 0.080),
        # everyday: sizes as in the module docstring's table
        *_everyday("sauce_bottle", "flat_bottle", (0.085, 0.050, 0.145, 0.012, 0.030), 0.603,
                   "smooth"),
        *_everyday("apple", "ellipsoid", (0.0375, 0.0375, 0.035), 0.120, "smooth"),
        *_everyday("tennis_ball", "sphere", (0.0327,), 0.058, "rough"),
        *_everyday("squeeze_tube", "tube", (0.180, 0.048, 0.040), 0.100, "smooth"),
        *_everyday("mug", "mug", (0.040, 0.082, 0.033), 0.118, "smooth"),
        *_everyday("box", "box", (0.075, 0.050, 0.050), 0.080, "rough"),
        *_everyday("saucepan", "saucepan", (0.055, 0.070, 0.085), 0.450, "smooth"),
        *_everyday("water_bottle", "bottle", (0.0325, 0.160, 0.014, 0.035), 0.520, "smooth"),
        *_everyday("food_box", "box", (0.089, 0.040, 0.175), 0.514, "rough"),
        *_everyday("shampoo_bottle", "flat_bottle", (0.070, 0.045, 0.160, 0.016, 0.025), 0.280,
                   "smooth"),
        *_variants("everyday", "everyday_lshape", "lshape", (0.040, 0.080, 0.020, 0.040), 0.100),
        *(ObjectSpec(*row) for row in grasp_pose_objects.ROWS),  # Choi 2018 protocol, see that module
    )  # fmt: skip
}

OBJECT_GROUPS: dict[str, tuple[str, ...]] = {
    "eigen": tuple(n for n, s in OBJECTS.items() if s.family == "eigen"),
    "handles": tuple(n for n, s in OBJECTS.items() if s.family == "handle"),
    "everyday": tuple(n for n, s in OBJECTS.items() if s.family == "everyday"),
    **grasp_pose_objects.GROUPS,
    # v0's catalogue; families added later (grasp-pose objects, ...) are selected by their own
    # groups, so that objects="all" keeps drawing what it drew for the same seed
    "all": tuple(n for n, s in OBJECTS.items() if s.family in ("eigen", "handle", "everyday")),
}


def resolve_objects(selection: str | Sequence[str]) -> tuple[str, ...]:
    """A group name, one object name or a sequence of names -> object names.

    Group names inside a sequence expand in place. Raises ValueError listing valid names for
    anything unknown or an empty selection.
    """
    valid = f"groups: {_choices(OBJECT_GROUPS)}; objects: {_choices(OBJECTS)}"
    if isinstance(selection, str):
        items = (selection,)
    elif isinstance(selection, (list, tuple)):
        items = tuple(selection)
    else:
        raise ValueError(f"objects must be a name or a list of names, got {selection!r}; valid {valid}")
    names: list[str] = []
    unknown = []
    for item in items:
        if isinstance(item, str) and item in OBJECT_GROUPS:
            names.extend(OBJECT_GROUPS[item])
        elif isinstance(item, str) and item in OBJECTS:
            names.append(item)
        else:
            unknown.append(item)
    if unknown:
        raise ValueError(f"unknown object(s) {_choices(unknown)}; valid {valid}")
    if not names:
        raise ValueError(f"empty object selection; valid {valid}")
    return tuple(names)


@dataclasses.dataclass(frozen=True)
class ObjectBlueprint:
    """Names of a built object's elements and its grasp targets in the body frame.

    Attributes:
        body: the free body.
        joint: its free joint.
        geoms: its collision geoms.
        height: resting height above the table (m).
        grasp_point: top-centre of the object, where a top grasp puts the palm centre.
        lateral_point: centre of the side facing ``-y`` at rest, at 45% of the height, where a
            lateral grasp puts the palm centre.
    """

    body: str
    joint: str
    geoms: tuple[str, ...]
    height: float
    grasp_point: tuple[float, float, float]
    lateral_point: tuple[float, float, float]


def build_object(
    spec: mujoco.MjSpec,
    obj: ObjectSpec,
    *,
    name: str = "object",
    pos=(0.0, 0.0, 0.0),
    mass: float | None = None,
    friction: float | None = None,
) -> ObjectBlueprint:
    """Add ``obj`` as a free body under the worldbody, base centre at ``pos``.

    ``mass`` is the total mass (default ``obj.base_mass``), spread over the geoms by volume so
    the centre of mass stays where the geometry puts it; ``friction`` is the sliding friction
    (default from the surface). Raises ValueError for a non-positive mass or friction.
    """
    mass = obj.base_mass if mass is None else float(mass)
    friction = obj.friction if friction is None else float(friction)
    if not mass > 0 or not math.isfinite(mass):
        raise ValueError(f"mass={mass} must be positive")
    if not friction > 0 or not math.isfinite(friction):
        raise ValueError(f"friction={friction} must be positive")
    pos = np.asarray(pos, dtype=float)
    if pos.shape != (3,):
        raise ValueError(f"pos={pos.tolist()} must have 3 values")

    body = spec.worldbody.add_body(name=name, pos=pos.tolist())
    joint = f"{name}_free"
    body.add_freejoint(name=joint)
    total_volume = sum(p.volume for p in obj.parts)
    geoms = []
    for part in obj.parts:
        geom = f"{name}_{part.suffix}"
        body.add_geom(
            name=geom,
            mass=mass * part.volume / total_volume,
            friction=[friction, TORSIONAL_FRICTION, ROLLING_FRICTION],
            condim=CONDIM,
            rgba=list(SURFACE_RGBA[obj.surface]),
            **part.geom_kwargs(spec, geom),
        )
        geoms.append(geom)
    return ObjectBlueprint(
        body=name,
        joint=joint,
        geoms=tuple(geoms),
        height=obj.height,
        grasp_point=obj.grasp_point,
        lateral_point=obj.lateral_point,
    )


# The household objects of the primitive tasks (models/household.py) register themselves here.
from softgrasp_gym.models import household as _household  # noqa: E402, F401  (needs the names above)
