"""Composes a grasping scene from entities: a table, mounted hands and objects.

Every hand and arm is built in its own child ``MjSpec`` and attached with ``MjSpec.attach``
under its entity prefix (``hand/``, or ``left/`` and ``right/`` in a two-arm scene), so two
of anything are told apart by their prefix, never by hard-coded names. Objects are free
bodies named after their entity (``object``). Each object has a wire from the table to its
base (a tendon, slack unless a failure scenario shortens it).

One accelerometer and one gyroscope are added per IMU site of the chosen glove layout, hand
after hand, in that order, so each hand's slice of ``sensordata`` reshapes to
``(n_imu, 6)``; then one force and one torque sensor per hand at its wrist (the interaction
between the palm and the mount, in the palm frame); then, for each hand built with
``palm_touch=True``, a touch sensor over its palmar face (``<name>/palm_touch``: the normal
force of the contacts on the palm's inner face, N).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

import mujoco

from softgrasp_gym.models.hands import make_hand
from softgrasp_gym.models.hands.base import Hand, HandBlueprint
from softgrasp_gym.models.mounts import FloatingMount, Mount, MountBlueprint, attach_mounted_hand, resolve_mount
from softgrasp_gym.models.objects import OBJECTS, ObjectBlueprint, build_object

IMU_RATE_HZ = 70.0
PALM_TOUCH_DEPTH = 0.005  # m either side of the palm's inner face that the palm touch sensor covers
SINGLE_HAND = "hand"  # entity name of the hand in single-hand scenes
SINGLE_OBJECT = "object"  # entity name of the object in single-object scenes
INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
}
#: MuJoCo's constraint Jacobian layouts: ``auto`` is dense below 60 degrees of freedom
JACOBIANS = {
    "auto": mujoco.mjtJacobian.mjJAC_AUTO,
    "dense": mujoco.mjtJacobian.mjJAC_DENSE,
    "sparse": mujoco.mjtJacobian.mjJAC_SPARSE,
}


@dataclasses.dataclass(frozen=True)
class SceneSpec:
    """Simulation-wide settings of a grasping scene."""

    n_substeps: int = 7  # physics steps per IMU sample; timestep = 1 / (70 * n_substeps)
    table_half_size: tuple[float, float, float] = (0.35, 0.35, 0.02)
    table_friction: float = 0.6
    wrist_timeconst: float = 0.01  # s, weld (impedance) time constant of a floating wrist
    impratio: float = 200.0  # frictional stiffness relative to normal: stops held objects creeping
    contact_timeconst: float = 0.02  # s, contact stiffness (MuJoCo solref); 0.01 ejects falling objects
    solver_iterations: int = 50
    solver_tolerance: float = 1e-8  # MuJoCo's: the solver stops once the cost improves less than this
    noslip_iterations: int = 20  # removes the residual creep of soft friction from held objects
    integrator: str = "implicitfast"  # MuJoCo's: "euler", "implicit" or "implicitfast"
    jacobian: str = "auto"  # MuJoCo's constraint Jacobian layout: "auto", "dense" or "sparse"

    def __post_init__(self) -> None:
        if self.integrator not in INTEGRATORS:
            raise ValueError(f"unknown integrator {self.integrator!r}; expected one of {sorted(INTEGRATORS)}")
        if self.jacobian not in JACOBIANS:
            raise ValueError(f"unknown jacobian {self.jacobian!r}; expected one of {sorted(JACOBIANS)}")
        tolerance = self.solver_tolerance
        if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float)) or not 0.0 < tolerance < 1.0:
            raise ValueError(f"solver_tolerance must be a number in (0, 1), got {tolerance!r}")
        if self.n_substeps < 1:
            raise ValueError(f"n_substeps must be >= 1, got {self.n_substeps}")
        if self.wrist_timeconst < 2.0 / (IMU_RATE_HZ * self.n_substeps):
            raise ValueError(
                f"wrist_timeconst={self.wrist_timeconst} s must be at least twice the "
                f"physics timestep {1.0 / (IMU_RATE_HZ * self.n_substeps):.5f} s"
            )

    @property
    def timestep(self) -> float:
        return 1.0 / (IMU_RATE_HZ * self.n_substeps)


@dataclasses.dataclass(frozen=True)
class Manipulator:
    """One entity that grasps: a hand (builder) on a mount, under ``name/``."""

    name: str
    hand: Hand
    mount: Mount = FloatingMount()
    palm_touch: bool = False  # add a touch sensor over the palm's inner face (``name/palm_touch``)


@dataclasses.dataclass(frozen=True)
class ManipulatorBlueprint:
    """Names of one mounted hand in a compiled scene (all prefixed)."""

    name: str
    hand: HandBlueprint
    mount: MountBlueprint
    imu_sites: tuple[str, ...]
    wrench_sensors: tuple[str, str]  # force, torque at the wrist
    touch_sensor: str | None = None  # the palm touch sensor, if the manipulator has one


@dataclasses.dataclass(frozen=True)
class SceneBlueprint:
    """Names of a compiled scene's entities.

    ``hand``, ``obj``, ``imu_sites`` and ``tether`` name the only hand / object of a
    single-hand scene (a ValueError in a scene with several).
    """

    manipulators: Mapping[str, ManipulatorBlueprint]
    objects: Mapping[str, ObjectBlueprint]
    object_types: Mapping[str, str]
    tethers: Mapping[str, str]
    table_geom: str = "table"

    def manipulator(self, name: str | None = None) -> ManipulatorBlueprint:
        return self.manipulators[_only(self.manipulators, name, "hand")]

    def object(self, name: str | None = None) -> ObjectBlueprint:
        return self.objects[_only(self.objects, name, "object")]

    @property
    def hand(self) -> HandBlueprint:
        return self.manipulator().hand

    @property
    def imu_sites(self) -> tuple[str, ...]:
        return self.manipulator().imu_sites

    @property
    def obj(self) -> ObjectBlueprint:
        return self.object()

    @property
    def tether(self) -> str:
        return self.tethers[_only(self.objects, None, "object")]


def _only(entities: Mapping, name: str | None, kind: str) -> str:
    """``name`` if it is an entity, the only entity when ``name`` is None, else ValueError."""
    if name is None:
        if len(entities) != 1:
            raise ValueError(f"the scene has {len(entities)} {kind}s {sorted(entities)}: name one")
        return next(iter(entities))
    if name not in entities:
        raise ValueError(f"unknown {kind} {name!r}; the scene has {sorted(entities)}")
    return name


def _configure(spec: mujoco.MjSpec, scene: SceneSpec) -> None:
    """Compiler settings and contact defaults every spec of a scene shares (parts too)."""
    spec.compiler.degree = False
    # Stiff, nearly hard contacts so that grasped objects sink < 1 mm into the fingers.
    spec.default.geom.solref = [scene.contact_timeconst, 1.0]
    spec.default.geom.solimp = [0.95, 0.99, 0.001, 0.5, 2.0]


def compose_scene(
    manipulators: Sequence[Manipulator],
    objects: Mapping[str, str],
    imu_layout: str,
    scene: SceneSpec | None = None,
) -> tuple[mujoco.MjSpec, SceneBlueprint]:
    """Build the MjSpec of mounted hands and objects on a table (not yet compiled).

    Args:
        manipulators: the mounted hands; their names are the entity prefixes.
        objects: entity name -> object type (a key of ``OBJECTS``).
        imu_layout: glove layout every hand wears.
        scene: simulation-wide settings.
    """
    scene = scene or SceneSpec()
    names = [m.name for m in manipulators]
    if not manipulators or len(set(names)) != len(names):
        raise ValueError(f"manipulator names must be unique and at least one, got {names}")
    if not objects:
        raise ValueError("a scene needs at least one object")
    unknown = [t for t in objects.values() if t not in OBJECTS]
    if unknown:
        raise ValueError(f"unknown object type(s) {unknown}; expected any of {sorted(OBJECTS)}")
    spec = mujoco.MjSpec()
    spec.modelname = "_".join([*(m.hand.name for m in manipulators), *objects.values()])
    _configure(spec, scene)
    spec.option.timestep = scene.timestep
    spec.option.integrator = INTEGRATORS[scene.integrator]
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.jacobian = JACOBIANS[scene.jacobian]
    spec.option.impratio = scene.impratio
    spec.option.iterations = scene.solver_iterations
    spec.option.tolerance = scene.solver_tolerance
    spec.option.noslip_iterations = scene.noslip_iterations
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
    spec.visual.global_.offwidth = 640
    spec.visual.global_.offheight = 480

    world = spec.worldbody
    world.add_light(pos=[0.3, -0.3, 1.2], dir=[-0.25, 0.25, -1.0], diffuse=[0.8, 0.8, 0.8])
    world.add_light(pos=[-0.3, 0.3, 1.0], dir=[0.3, -0.3, -1.0], diffuse=[0.4, 0.4, 0.4])
    th = scene.table_half_size
    world.add_geom(
        name="table",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=[0.0, 0.0, -th[2]],
        size=list(th),
        friction=[scene.table_friction, 0.005, 0.0001],
        rgba=[0.55, 0.45, 0.35, 1.0],
    )
    world.add_camera(
        name="front", pos=[0.32, 0.32, 0.30], xyaxes=[-0.7071, 0.7071, 0.0, -0.2225, -0.2225, 0.9492]
    )

    def new_part() -> mujoco.MjSpec:
        part = mujoco.MjSpec()
        _configure(part, scene)
        return part

    mounted = {}
    for m in manipulators:
        mounted[m.name] = attach_mounted_hand(spec, f"{m.name}/", m.hand, m.mount, new_part, scene.wrist_timeconst)

    object_blueprints, tethers = {}, {}
    for name, kind in objects.items():
        blueprint = build_object(spec, OBJECTS[kind], name=name)
        for geom in blueprint.geoms:
            # the object's surface, not the finger pads, sets the friction of its contacts
            spec.geom(geom).priority = 1
        object_blueprints[name] = blueprint
    for name, blueprint in object_blueprints.items():
        # A wire from the table to the object's base, slack unless a failure scenario shortens it.
        world.add_site(name=f"{name}_tether_anchor", pos=[0.0, 0.0, 0.0])
        spec.body(blueprint.body).add_site(name=f"{name}_tether_attach", pos=[0.0, 0.0, 0.0])
        tether = spec.add_tendon(
            name=f"{name}_tether", limited=True, range=[0.0, 10.0], width=0.001, rgba=[0.1, 0.1, 0.1, 0.0]
        )
        tether.solref_limit = [0.01, 2.0]  # a stiff, overdamped wire: pulls, stores little energy
        tether.wrap_site(f"{name}_tether_anchor")
        tether.wrap_site(f"{name}_tether_attach")
        tethers[name] = tether.name

    blueprints = {}
    for name, (hand, mount) in mounted.items():
        sites = hand.layout_sites(imu_layout)
        for site in sites:
            for kind, sensor_type in (
                ("acc", mujoco.mjtSensor.mjSENS_ACCELEROMETER),
                ("gyro", mujoco.mjtSensor.mjSENS_GYRO),
            ):
                spec.add_sensor(name=f"{site}_{kind}", type=sensor_type, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=site)
        blueprints[name] = (hand, mount, sites)
    manipulator_blueprints = {}
    by_name = {m.name: m for m in manipulators}
    for name, (hand, mount, sites) in blueprints.items():
        site = f"{name}/wrist_ft"
        for kind, sensor_type in (("force", mujoco.mjtSensor.mjSENS_FORCE), ("torque", mujoco.mjtSensor.mjSENS_TORQUE)):
            spec.add_sensor(name=f"{site}_{kind}", type=sensor_type, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=site)
        touch = _add_palm_touch(spec, name, hand) if by_name[name].palm_touch else None
        manipulator_blueprints[name] = ManipulatorBlueprint(
            name, hand, mount, sites, (f"{site}_force", f"{site}_torque"), touch
        )
    return spec, SceneBlueprint(
        manipulators=manipulator_blueprints,
        objects=object_blueprints,
        object_types=dict(objects),
        tethers=tethers,
    )


def _add_palm_touch(spec: mujoco.MjSpec, name: str, hand: HandBlueprint) -> str:
    """A touch sensor whose box site spans the inner (``-z``) faces of the palm's box geoms,
    ``PALM_TOUCH_DEPTH`` either side: it reads the normal force of the contacts there (N)."""
    palm = spec.body(hand.palm_body)
    boxes = [g for g in palm.geoms if g.name in hand.palm_geoms and g.type == mujoco.mjtGeom.mjGEOM_BOX]
    if not boxes:
        raise ValueError(f"hand {hand.name!r} has no box geom in its palm body {hand.palm_body!r} for a touch sensor")
    low = [min(g.pos[i] - g.size[i] for g in boxes) for i in range(2)]
    high = [max(g.pos[i] + g.size[i] for g in boxes) for i in range(2)]
    face = min(g.pos[2] - g.size[2] for g in boxes)
    site = palm.add_site(
        name=f"{name}/palm_touch",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=[(low[0] + high[0]) / 2, (low[1] + high[1]) / 2, face],
        size=[(high[0] - low[0]) / 2, (high[1] - low[1]) / 2, PALM_TOUCH_DEPTH],
        rgba=[0.0, 0.0, 0.0, 0.0],
    )
    spec.add_sensor(name=site.name, type=mujoco.mjtSensor.mjSENS_TOUCH, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=site.name)
    return site.name


def build_scene(
    hand, imu_layout: str, object_name: str, scene: SceneSpec | None = None, mount="floating"
) -> tuple[mujoco.MjSpec, SceneBlueprint]:
    """One mounted hand (``hand/``) and one object (``object``) on the table.

    ``hand`` is a registered name or a hand spec; ``mount`` is ``"floating"``, an arm name
    or a mount spec.
    """
    manipulator = Manipulator(SINGLE_HAND, make_hand(hand), resolve_mount(mount))
    return compose_scene([manipulator], {SINGLE_OBJECT: object_name}, imu_layout, scene)
