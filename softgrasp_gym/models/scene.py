"""Composes table, hand (with its floating wrist) and one object into a MuJoCo model.

The wrist is a free body pulled towards a mocap target by a weld equality whose soft
constraint acts as a critically damped Cartesian impedance (stiffness set by
``SceneSpec.wrist_timeconst``). Tasks move the target with bounded speed; the physics does
the rest inside ``mj_step``, so the controller costs no Python per substep. The palm is
gravity-compensated, as an arm's controller would do; the fingers are not.

One accelerometer and one gyroscope are added per IMU site of the chosen glove layout, in
that order, so ``sensordata`` reshapes to ``(n_imu, 6)`` directly.
"""

from __future__ import annotations

import dataclasses

import mujoco

from softgrasp_gym.models.hands import make_hand
from softgrasp_gym.models.hands.base import HandBlueprint
from softgrasp_gym.models.objects import OBJECTS, ObjectBlueprint, build_object

IMU_RATE_HZ = 70.0


@dataclasses.dataclass(frozen=True)
class SceneSpec:
    """Simulation-wide settings of a grasping scene."""

    n_substeps: int = 7  # physics steps per IMU sample; timestep = 1 / (70 * n_substeps)
    table_half_size: tuple[float, float, float] = (0.35, 0.35, 0.02)
    table_friction: float = 0.6
    wrist_timeconst: float = 0.01  # s, weld (impedance) time constant
    impratio: float = 200.0  # frictional stiffness relative to normal: stops held objects creeping
    contact_timeconst: float = 0.02  # s, contact stiffness (MuJoCo solref); 0.01 ejects falling objects
    solver_iterations: int = 50
    noslip_iterations: int = 20  # removes the residual creep of soft friction from held objects

    def __post_init__(self) -> None:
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
class SceneBlueprint:
    """Names of a compiled scene's parts."""

    hand: HandBlueprint
    obj: ObjectBlueprint
    imu_sites: tuple[str, ...]
    wrist_body: str = "wrist"
    wrist_target: str = "wrist_target"
    table_geom: str = "table"
    tether: str = "tether"


def build_scene(
    hand: str, imu_layout: str, object_name: str, scene: SceneSpec | None = None
) -> tuple[mujoco.MjSpec, SceneBlueprint]:
    """Build the MjSpec of one hand grasping one object on a table (not yet compiled)."""
    scene = scene or SceneSpec()
    spec = mujoco.MjSpec()
    spec.modelname = f"{hand}_{object_name}"
    spec.compiler.degree = False
    spec.option.timestep = scene.timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = scene.impratio
    spec.option.iterations = scene.solver_iterations
    spec.option.noslip_iterations = scene.noslip_iterations
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
    spec.visual.global_.offwidth = 640
    spec.visual.global_.offheight = 480

    # Stiff, nearly hard contacts so that grasped objects sink < 1 mm into the fingers.
    spec.default.geom.solref = [scene.contact_timeconst, 1.0]
    spec.default.geom.solimp = [0.95, 0.99, 0.001, 0.5, 2.0]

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

    target = world.add_body(name="wrist_target", mocap=True, pos=[0.0, 0.0, 0.3])
    wrist = world.add_body(name="wrist", pos=[0.0, 0.0, 0.3], gravcomp=1.0)
    wrist.add_freejoint(name="wrist_free")
    hand_blueprint = make_hand(hand).build(wrist, spec)
    spec.body("palm").gravcomp = 1.0
    del target

    weld = spec.add_equality(
        name="wrist_impedance",
        type=mujoco.mjtEq.mjEQ_WELD,
        objtype=mujoco.mjtObj.mjOBJ_BODY,
        name1="wrist",
        name2="wrist_target",
    )
    weld.data[:11] = [0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1]
    weld.solref = [scene.wrist_timeconst, 1.0]

    obj_blueprint = build_object(spec, OBJECTS[object_name], name="object")
    for geom in obj_blueprint.geoms:
        # the object's surface, not the finger pads, sets the friction of its contacts
        spec.geom(geom).priority = 1

    # A wire from the table to the object's base, slack unless a failure scenario shortens it.
    world.add_site(name="tether_anchor", pos=[0.0, 0.0, 0.0])
    spec.body(obj_blueprint.body).add_site(name="tether_attach", pos=[0.0, 0.0, 0.0])
    tether = spec.add_tendon(
        name="tether", limited=True, range=[0.0, 10.0], width=0.001, rgba=[0.1, 0.1, 0.1, 0.0]
    )
    tether.solref_limit = [0.01, 2.0]  # a stiff, overdamped wire: pulls, stores little energy
    tether.wrap_site("tether_anchor")
    tether.wrap_site("tether_attach")

    sites = hand_blueprint.layout_sites(imu_layout)
    for site in sites:
        for kind, sensor_type in (
            ("acc", mujoco.mjtSensor.mjSENS_ACCELEROMETER),
            ("gyro", mujoco.mjtSensor.mjSENS_GYRO),
        ):
            spec.add_sensor(
                name=f"{site}_{kind}",
                type=sensor_type,
                objtype=mujoco.mjtObj.mjOBJ_SITE,
                objname=site,
            )
    return spec, SceneBlueprint(hand=hand_blueprint, obj=obj_blueprint, imu_sites=sites)
