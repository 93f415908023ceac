"""The simulation core: MjData, substeps, divergence detection, named accessors per entity.

Tasks never index ``MjData`` themselves; they ask this core for an entity's IMU window,
closure and effort, poses, contacts and wrist wrench. Entities are the scene's mounted
hands (``"hand"`` in single-hand scenes, ``"left"`` / ``"right"`` in two-arm ones) and its
objects (``"object"``); every accessor takes the one it means, and ``None`` names the only
one of its kind (a ValueError in a scene with several).

One compiled model is cached per set of object types, and per-episode physical properties
(object masses and frictions) are written into the cached model at every reset, so an
episode depends only on its reset arguments.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import NamedTuple, Protocol

import mujoco
import numpy as np

from softgrasp_gym.models.hands.base import HandHandles
from softgrasp_gym.models.scene import SINGLE_OBJECT, Manipulator, SceneBlueprint, SceneSpec, compose_scene
from softgrasp_gym.sensors.imu import IMUGlove
from softgrasp_gym.sensors.noise import IMUNoiseSpec
from softgrasp_gym.sim.mounts import ArmWrist, FloatingWrist, make_wrist
from softgrasp_gym.sim.scalar import norm


class PhysicsError(RuntimeError):
    """The simulation diverged (non-finite state or a MuJoCo instability warning)."""


class Perturbation(Protocol):
    """Something that pushes on the simulation every control period (slip vibration, pulls).

    ``apply`` is called before each control period's substeps, after the applied forces
    have been cleared, and adds to ``sim.data.xfrc_applied`` / ``sim.data.qfrc_applied``.
    """

    def apply(self, sim: GraspSimulation) -> None: ...


TETHER_SLACK_OFF = 10.0  # m: a tether this long never pulls
# No physical event in a hand-scale scene moves the object this fast (a 0.5 m fall reaches
# 3.1 m/s): beyond it the contact solver has ejected the object, a numerical failure.
MAX_OBJECT_SPEED = 5.0  # m/s
SETTLE_TIME = 0.3  # s of physics at reset, hands held still, before the episode starts
MAX_OBJECT_SPIN = 80.0  # rad/s


@dataclasses.dataclass(frozen=True)
class ObjectPlacement:
    """Where and what an object is at the start of an episode."""

    kind: str  # object type, a key of OBJECTS
    mass: float  # kg, total
    friction: float  # sliding friction of its surface
    xy: tuple[float, float] = (0.0, 0.0)  # m, base centre on the table
    yaw: float = 0.0  # rad


@dataclasses.dataclass
class _Hand:
    name: str
    handles: HandHandles
    wrist: FloatingWrist | ArmWrist
    max_force: float
    wrench_adr: int


@dataclasses.dataclass
class _Object:
    name: str
    kind: str
    body: int
    geoms: np.ndarray
    is_geom: np.ndarray
    base_mass: float
    base_inertia: np.ndarray
    dof: int
    qpos_adr: int
    tether: int


class _ContactScan(NamedTuple):
    """One hand's contacts with one object in one physics state."""

    touching: np.ndarray  # (parts,) bool: which of the hand's parts touch the object
    on_table: bool  # the object touches the table
    ids: list[int]  # indices into data.contact of the hand-object contacts, ascending
    efc_address: list[int]  # their first constraint rows (-1: excluded from the solver)


NOT_INVOLVED, OBJECT_ON_TABLE = -1, -2  # pair codes of contacts that are not the hand's
_BADQACC = int(mujoco.mjtWarning.mjWARN_BADQACC)


def _pair_codes(model: mujoco.MjModel, hand: _Hand, obj: _Object, table_geom: int) -> list[list[int]]:
    """``[geom1][geom2]``: the code of a contact between two geoms, the touching part of ``hand``
    (>= 0) for a hand-object contact, OBJECT_ON_TABLE for an object-table one, else
    NOT_INVOLVED."""
    part = hand.handles.geom_to_part
    other_code = np.where(part >= 0, part, NOT_INVOLVED)
    other_code[table_geom] = OBJECT_ON_TABLE
    codes = np.full((model.ngeom, model.ngeom), NOT_INVOLVED, dtype=np.int64)
    # the object's geom first or second in the pair: the code is the other geom's
    codes[obj.geoms, :] = other_code[None, :]
    second = ~obj.is_geom
    codes[np.ix_(second, obj.geoms)] = other_code[second][:, None]
    return codes.tolist()  # looked up per contact in Python: faster than numpy on a few contacts


@dataclasses.dataclass
class _Compiled:
    model: mujoco.MjModel
    data: mujoco.MjData
    blueprint: SceneBlueprint
    hands: dict[str, _Hand]
    objects: dict[str, _Object]
    table_geom: int
    is_hand_geom: np.ndarray  # geom of any hand
    is_object_geom: np.ndarray  # geom of any object
    arms: tuple[ArmWrist, ...]  # the hands' wrists that are on arms
    zero_qpos: np.ndarray  # zeros (nq,) and (nv,): the finiteness test's dot products
    zero_qvel: np.ndarray
    pair_codes: dict[tuple[str, str], list[list[int]]] = dataclasses.field(default_factory=dict)  # by hand, object


def _only(entities: Mapping, name: str | None, kind: str):
    if name is None:
        if len(entities) != 1:
            raise ValueError(f"the scene has {len(entities)} {kind}s {sorted(entities)}: name one")
        return next(iter(entities.values()))
    try:
        return entities[name]
    except KeyError:
        raise ValueError(f"unknown {kind} {name!r}; the scene has {sorted(entities)}") from None


def _compile(manipulators, object_types: tuple[str, ...], layout: str, scene: SceneSpec) -> _Compiled:
    names = [SINGLE_OBJECT] + [f"object{i}" for i in range(1, len(object_types))]
    spec, blueprint = compose_scene(manipulators, dict(zip(names, object_types)), layout, scene)
    model = spec.compile()
    data = mujoco.MjData(model)
    hands = {}
    for name, mb in blueprint.manipulators.items():
        handles = mb.hand.bind(model)
        hands[name] = _Hand(
            name=name,
            handles=handles,
            wrist=make_wrist(model, mb.mount),
            max_force=float(model.actuator_forcerange[handles.actuator_id, 1]),
            wrench_adr=int(model.sensor(mb.wrench_sensors[0]).adr[0]),
        )
    objects = {}
    for name, ob in blueprint.objects.items():
        body = model.body(ob.body).id
        geoms = np.array([model.geom(g).id for g in ob.geoms])
        objects[name] = _Object(
            name=name,
            kind=blueprint.object_types[name],
            body=body,
            geoms=geoms,
            is_geom=np.isin(np.arange(model.ngeom), geoms),
            base_mass=float(model.body_mass[body]),
            base_inertia=model.body_inertia[body].copy(),
            dof=int(model.jnt_dofadr[model.body_jntadr[body]]),
            qpos_adr=int(model.jnt_qposadr[model.body_jntadr[body]]),
            tether=model.tendon(blueprint.tethers[name]).id,
        )
    return _Compiled(
        model=model,
        data=data,
        blueprint=blueprint,
        hands=hands,
        objects=objects,
        table_geom=model.geom(blueprint.table_geom).id,
        is_hand_geom=np.logical_or.reduce([h.handles.geom_to_part >= 0 for h in hands.values()]),
        is_object_geom=np.logical_or.reduce([o.is_geom for o in objects.values()]),
        arms=tuple(h.wrist for h in hands.values() if isinstance(h.wrist, ArmWrist)),
        zero_qpos=np.zeros(model.nq),
        zero_qvel=np.zeros(model.nv),
    )


class GraspSimulation:
    """Mounted hands, a table and objects, each hand sampled by an IMU glove at 70 Hz.

    Args:
        manipulators: the scene's mounted hands (entity name, hand builder, mount).
        imu_layout: glove layout every hand wears.
        scene: simulation-wide settings.
        noise: IMU noise configuration, or ``None`` for noise-free readings.
        imu_window: samples kept in each glove's observation window.
    """

    def __init__(
        self,
        manipulators: Sequence[Manipulator],
        imu_layout: str,
        scene: SceneSpec,
        noise: IMUNoiseSpec | None,
        imu_window: int,
    ) -> None:
        self.manipulators = tuple(manipulators)
        self.imu_layout = imu_layout
        self.scene = scene
        self.noise = noise
        self.imu_window = imu_window
        self.control_dt = scene.timestep * scene.n_substeps
        self._cache: dict[tuple[str, ...], _Compiled] = {}
        self._current: _Compiled | None = None
        self.gloves: dict[str, IMUGlove] = {}
        self.n_samples = 0
        self.perturbations: list[Perturbation] = []
        self._contacts: dict[tuple[str | None, str | None], _ContactScan] = {}
        self._only_hand: _Hand | None = None  # the scene's hand, object and glove when it has one
        self._only_object: _Object | None = None
        self._only_glove: IMUGlove | None = None

    # -- episode management -------------------------------------------------------------
    def compiled(self, object_types: str | Sequence[str]) -> _Compiled:
        """The compiled scene holding these object types (one type: the single object)."""
        key = (object_types,) if isinstance(object_types, str) else tuple(object_types)
        if key not in self._cache:
            self._cache[key] = _compile(self.manipulators, key, self.imu_layout, self.scene)
        return self._cache[key]

    def reset(
        self,
        rng: np.random.Generator,
        objects: Sequence[ObjectPlacement],
        wrists: Mapping[str, tuple[np.ndarray, np.ndarray]],
    ) -> None:
        """Place the objects and the wrists, let everything settle, sample the gloves once.

        Args:
            rng: the episode's generator (glove noise).
            objects: one placement per object, in the scene's object order.
            wrists: hand name -> wrist (position, quaternion wxyz) in the world.
        """
        c = self.compiled([o.kind for o in objects])
        if set(wrists) != set(c.hands):
            raise ValueError(f"wrist poses given for {sorted(wrists)}, the scene's hands are {sorted(c.hands)}")
        self._current = c
        m, d = c.model, c.data
        for obj, placement in zip(c.objects.values(), objects):
            m.body_mass[obj.body] = placement.mass
            m.body_inertia[obj.body] = obj.base_inertia * (placement.mass / obj.base_mass)
            m.geom_friction[obj.geoms, 0] = placement.friction
            m.tendon_range[obj.tether] = [0.0, TETHER_SLACK_OFF]
            m.tendon_rgba[obj.tether, 3] = 0.0
        for hand in c.hands.values():
            m.actuator_forcerange[hand.handles.actuator_id, 1] = hand.max_force
        mujoco.mj_resetData(m, d)
        for obj, placement in zip(c.objects.values(), objects):
            adr, yaw = obj.qpos_adr, placement.yaw
            d.qpos[adr : adr + 3] = [placement.xy[0], placement.xy[1], 0.0]
            d.qpos[adr + 3 : adr + 7] = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
        for name, hand in c.hands.items():
            pos, quat = wrists[name]
            d.qpos[hand.handles.qpos_adr] = m.qpos_spring[hand.handles.qpos_adr]
            hand.wrist.place(m, d, np.asarray(pos, dtype=float), np.asarray(quat, dtype=float))
        # let the fingers and the objects settle under gravity before the first sample
        mujoco.mj_step(m, d, nstep=round(SETTLE_TIME / m.opt.timestep))
        self._check_finite(c, "while the scene settled at reset")
        d.time = 0.0
        mujoco.mj_forward(m, d)
        self._contacts = {}
        self.gloves = {}
        for name, mb in c.blueprint.manipulators.items():
            glove = IMUGlove(m, mb.imu_sites, self.noise, self.imu_window, self.control_dt)
            glove.reset(d, rng)
            self.gloves[name] = glove
        self._only_hand = next(iter(c.hands.values())) if len(c.hands) == 1 else None
        self._only_object = next(iter(c.objects.values())) if len(c.objects) == 1 else None
        self._only_glove = next(iter(self.gloves.values())) if len(self.gloves) == 1 else None
        self.n_samples = 0
        self.perturbations = []

    def step(self, closure_command: float | Mapping[str, float]) -> None:
        """Advance one control period (one IMU sample); raise PhysicsError on divergence.

        ``closure_command`` is the closure reference in [0, 1] of the only hand, or a
        mapping hand name -> reference.
        """
        c = self._require()
        m, d = c.model, c.data
        if isinstance(closure_command, Mapping):
            for name, value in closure_command.items():
                d.ctrl[self._hand(name).handles.actuator_id] = value
        else:
            d.ctrl[self._hand(None).handles.actuator_id] = closure_command
        d.xfrc_applied.fill(0.0)
        d.qfrc_applied.fill(0.0)
        for perturbation in self.perturbations:
            perturbation.apply(self)
        n = self.scene.n_substeps
        if c.arms:
            self._check_finite(c, "before t={time:.4f} s")  # the arm's IK needs a finite state
            for wrist in c.arms:
                wrist.update(m, d, self.control_dt)
            for _ in range(n):
                for wrist in c.arms:
                    wrist.substep(m, d, n)
                mujoco.mj_step(m, d)
        else:
            mujoco.mj_step(m, d, nstep=n)
        self._contacts = {}
        self._check_finite(c, "at t={time:.4f} s")
        for name, obj in c.objects.items():
            velocity = d.qvel[obj.dof : obj.dof + 6]
            speed, spin = norm(velocity[:3]), norm(velocity[3:])
            if speed > MAX_OBJECT_SPEED or spin > MAX_OBJECT_SPIN:
                raise PhysicsError(
                    f"{name} ejected at t={d.time:.4f} s ({speed:.1f} m/s, {spin:.0f} rad/s): "
                    "contact solver instability"
                )
        for glove in self.gloves.values():
            glove.sample(d)
        self.n_samples += 1

    @staticmethod
    def _check_finite(c: _Compiled, when: str) -> None:
        """PhysicsError on MuJoCo's bad-acceleration warning or a non-finite state; ``when``
        says when in the message, ``{time}`` in it standing for the simulation time."""
        d = c.data
        bad = d.warning.number[_BADQACC]
        # x @ 0 is exactly 0 unless an entry of x is inf or NaN (no overflow, unlike a sum)
        if bad or d.qpos.dot(c.zero_qpos) != 0.0 or d.qvel.dot(c.zero_qvel) != 0.0:
            raise PhysicsError(f"simulation diverged {when.format(time=d.time)} (bad qacc warnings: {bad})")

    def _require(self) -> _Compiled:
        if self._current is None:
            raise RuntimeError("call reset() before stepping the simulation")
        return self._current

    def _hand(self, name: str | None) -> _Hand:
        if name is None and self._only_hand is not None:
            return self._only_hand
        return _only(self._require().hands, name, "hand")

    def _object(self, name: str | None) -> _Object:
        if name is None and self._only_object is not None:
            return self._only_object
        return _only(self._require().objects, name, "object")

    # -- scene ----------------------------------------------------------------------------
    @property
    def model(self) -> mujoco.MjModel:
        return self._require().model

    @property
    def data(self) -> mujoco.MjData:
        return self._require().data

    @property
    def blueprint(self) -> SceneBlueprint:
        return self._require().blueprint

    @property
    def hand_names(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.manipulators)

    @property
    def object_name(self) -> str:
        """Type of the only object of the current episode (e.g. ``"cylinder_rough"``)."""
        return self._object(None).kind

    @property
    def object_names(self) -> tuple[str, ...]:
        """Entity names of the current episode's objects."""
        return tuple(self._require().objects)

    def object_type(self, obj: str | None = None) -> str:
        return self._object(obj).kind

    def object_body(self, obj: str | None = None) -> int:
        return self._object(obj).body

    def object_geoms(self, obj: str | None = None) -> np.ndarray:
        return self._object(obj).geoms.copy()

    @property
    def time(self) -> float:
        """Exact time of the latest IMU sample (s)."""
        return self.n_samples * self.control_dt - (self.scene.timestep if self.n_samples else 0.0)

    def geom_masks(self) -> tuple[np.ndarray, np.ndarray]:
        """Boolean masks over geoms: belongs to any hand, belongs to any object."""
        c = self._require()
        return c.is_hand_geom, c.is_object_geom

    # -- hands ----------------------------------------------------------------------------
    @property
    def glove(self) -> IMUGlove:
        """The only hand's glove (``gloves[name]`` in a scene with several)."""
        if self._only_glove is not None:
            return self._only_glove
        return _only(self.gloves, None, "hand")

    def closure(self, hand: str | None = None) -> float:
        return self._hand(hand).handles.closure(self.data)

    def effort(self, hand: str | None = None) -> float:
        return self._hand(hand).handles.effort(self.data)

    def hand_dofs(self, hand: str | None = None) -> np.ndarray:
        """Dof addresses of a hand's compliant joints."""
        return np.asarray(self._hand(hand).handles.dof_adr, dtype=np.int64).copy()

    def max_force(self, hand: str | None = None) -> float:
        """The closure actuator's nominal force limit (N or the pressure equivalent)."""
        return self._hand(hand).max_force

    def set_effort_limit(self, fraction: float, hand: str | None = None) -> None:
        """Scale the closure actuator's force limit for this episode (1 = nominal)."""
        h = self._hand(hand)
        self.model.actuator_forcerange[h.handles.actuator_id, 1] = h.max_force * fraction

    def effort_limit(self, hand: str | None = None) -> float:
        """The closure actuator's current force limit as a fraction of nominal."""
        h = self._hand(hand)
        return float(self.model.actuator_forcerange[h.handles.actuator_id, 1] / h.max_force)

    def closure_command(self, hand: str | None = None) -> float:
        """The closure reference currently sent to the hand, in [0, 1]."""
        return float(self.data.ctrl[self._hand(hand).handles.actuator_id])

    def wrist_target(self, hand: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        return self._hand(hand).wrist.target(self.data)

    def set_wrist_target(self, pos: np.ndarray, quat: np.ndarray, hand: str | None = None) -> None:
        self._hand(hand).wrist.set_target(self.data, pos, quat)

    def wrist_pose(self, hand: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        body = self._hand(hand).wrist.body
        return self.data.xpos[body].copy(), self.data.xquat[body].copy()

    def wrist_wrench(self, hand: str | None = None) -> np.ndarray:
        """Force (N) and torque (N m) the mount exerts on the hand, palm frame, ``(6,)``."""
        adr = self._hand(hand).wrench_adr
        return self.data.sensordata[adr : adr + 6].copy()

    def arm(self, hand: str | None = None) -> ArmWrist:
        """The arm carrying a hand, for joint-level access (ValueError on a floating wrist)."""
        wrist = self._hand(hand).wrist
        if not isinstance(wrist, ArmWrist):
            raise ValueError(f"hand {hand or self.hand_names[0]!r} is on a floating mount, not an arm")
        return wrist

    def wrist_height(self, hand: str | None = None) -> float:
        """Height of the wrist (m): ``wrist_pose()[0][2]``."""
        return float(self.data.xpos[self._hand(hand).wrist.body, 2])

    def palm_position(self, hand: str | None = None) -> np.ndarray:
        """Palm centre position in world: ``palm_frame()[0]``."""
        return self.data.site_xpos[self._hand(hand).handles.palm_site_id].copy()

    def palm_frame(self, hand: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Palm centre position and rotation matrix (columns: hand x, y, z) in world."""
        site = self._hand(hand).handles.palm_site_id
        return self.data.site_xpos[site].copy(), self.data.site_xmat[site].reshape(3, 3).copy()

    # -- objects --------------------------------------------------------------------------
    def object_pose(self, obj: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        body = self._object(obj).body
        return self.data.xpos[body].copy(), self.data.xquat[body].copy()

    def object_position(self, obj: str | None = None) -> np.ndarray:
        """The object's origin in world: ``object_pose()[0]``."""
        return self.data.xpos[self._object(obj).body].copy()

    def object_com(self, obj: str | None = None) -> np.ndarray:
        """The object's centre of mass in world: ``object_com_motion()[0]``."""
        return self.data.xipos[self._object(obj).body].copy()

    def object_com_height(self, obj: str | None = None) -> float:
        """Height of the object's centre of mass above the table top (m)."""
        return float(self.data.xipos[self._object(obj).body, 2])

    def object_com_motion(self, obj: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Object centre of mass position and linear velocity (world frame)."""
        body = self._object(obj).body
        velocity = np.empty(6)
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_BODY, body, velocity, 0)
        return self.data.xipos[body].copy(), velocity[3:]

    def object_mass(self, obj: str | None = None) -> float:
        return float(self.model.body_mass[self._object(obj).body])

    def object_friction(self, obj: str | None = None) -> float:
        """Sliding friction coefficient of the object's surface, as the model has it now."""
        return float(self.model.geom_friction[self._object(obj).geoms[0], 0])

    def set_object_friction(self, mu: float, obj: str | None = None) -> None:
        """Set the sliding friction of the object's geoms (they set it for all their contacts)."""
        self.model.geom_friction[self._object(obj).geoms, 0] = mu

    def apply_object_force(self, force: np.ndarray, obj: str | None = None) -> None:
        """Add a world-frame force (N) at the object's centre of mass for this period."""
        self.data.xfrc_applied[self._object(obj).body, :3] += force

    def set_tether(self, length: float | None, obj: str | None = None) -> None:
        """Tie the object's base to the table by a wire of ``length`` m (None: untied)."""
        tether = self._object(obj).tether
        self.model.tendon_range[tether, 1] = TETHER_SLACK_OFF if length is None else length
        self.model.tendon_rgba[tether, 3] = 0.0 if length is None else 1.0  # drawn only when tied

    # -- hand-object relations ------------------------------------------------------------
    def object_com_in_palm(self, hand: str | None = None, obj: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Object centre of mass (m) and orientation (rotation matrix) in the palm frame."""
        body = self._object(obj).body
        site = self._hand(hand).handles.palm_site_id
        d = self.data
        rot = d.site_xmat[site].reshape(3, 3)  # views: what palm_frame() copies
        return rot.T @ (d.xipos[body] - d.site_xpos[site]), rot.T @ d.xmat[body].reshape(3, 3)

    def object_in_palm(self, hand: str | None = None, obj: str | None = None) -> np.ndarray:
        """Object origin in the palm frame (m): the hand-relative position used for slips."""
        pos = self.object_position(obj)
        palm, rot = self.palm_frame(hand)
        return rot.T @ (pos - palm)

    def hand_normal_force(self, hand: str | None = None, obj: str | None = None) -> float:
        """Total normal force (N) of all contacts between a hand and an object: the sum of what
        ``mj_contactForce`` returns for each (the scene's cones are elliptic: a contact's
        first constraint row is its normal force), in contact order."""
        scan = self._scan(hand, obj)
        efc_force = self.data.efc_force
        total = 0.0
        for row in scan.efc_address:
            if row >= 0:
                total += float(efc_force[row])
        return total

    def contact_slip(self, hand: str | None = None, obj: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Normal force (N) and sliding speed (m/s) of each contact between a hand and an object.

        From the last physics substep's constraint rows (the scene's cones are elliptic: a
        contact's first row is its normal force, the next two its tangential velocities).
        """
        scan = self._scan(hand, obj)
        d = self.data
        dim = d.contact.dim.tolist() if scan.ids else []
        rows = np.array([row for i, row in zip(scan.ids, scan.efc_address) if row >= 0 and dim[i] >= 3], dtype=np.intp)
        speed = np.hypot(d.efc_vel[rows + 1], d.efc_vel[rows + 2])
        return np.maximum(d.efc_force[rows], 0.0), speed

    def contacts(self, hand: str | None = None, obj: str | None = None) -> tuple[np.ndarray, bool]:
        """Which parts of a hand (fingers..., palm) touch an object, and does it touch the table."""
        scan = self._scan(hand, obj)
        return scan.touching.copy(), scan.on_table

    def touch(self, hand: str | None = None, obj: str | None = None) -> tuple[bool, bool]:
        """Does any part of a hand touch an object, and does the object touch the table:
        ``contacts()`` reduced to ``touching.any()``, without building the array."""
        scan = self._scan(hand, obj)
        return bool(scan.ids), scan.on_table  # ids: the contacts with a touching part

    def _scan(self, hand: str | None, obj: str | None) -> _ContactScan:
        """A hand's contacts with an object, computed once per physics state and cached until
        the next step or reset."""
        key = (hand, obj)
        scan = self._contacts.get(key)
        if scan is None:
            scan = self._contacts[key] = self._compute_scan(self._hand(hand), self._object(obj))
        return scan

    def _compute_scan(self, hand: _Hand, obj: _Object) -> _ContactScan:
        c = self._require()
        d = c.data
        touching = [False] * len(hand.handles.contact_parts)
        on_table, ids = False, []
        if d.ncon:
            key = (hand.name, obj.name)
            codes = c.pair_codes.get(key)
            if codes is None:
                codes = c.pair_codes[key] = _pair_codes(c.model, hand, obj, c.table_geom)
            for i, (geom1, geom2) in enumerate(d.contact.geom.tolist()):
                code = codes[geom1][geom2]
                if code >= 0:
                    touching[code] = True
                    ids.append(i)
                elif code == OBJECT_ON_TABLE:
                    on_table = True
        efc_address = d.contact.efc_address.tolist() if ids else []
        return _ContactScan(np.array(touching), on_table, ids, [efc_address[i] for i in ids])
