"""Simulation core shared by all tasks: physics stepping and named, typed accessors.

Tasks never index ``MjData`` themselves; they ask this core for the IMU window, the hand's
closure and effort, poses, and hand-object contacts. One compiled model is cached per
object, and per-episode physical properties (object mass and friction) are written into the
cached model at every reset, so an episode depends only on its reset arguments.
"""

from __future__ import annotations

import dataclasses
from typing import Protocol

import mujoco
import numpy as np

from softgrasp_gym.models.scene import SceneBlueprint, SceneSpec, build_scene
from softgrasp_gym.sensors.imu import IMUGlove
from softgrasp_gym.sensors.noise import IMUNoiseSpec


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
SETTLE_TIME = 0.3  # s of physics at reset, hand held still, before the episode starts
MAX_OBJECT_SPIN = 80.0  # rad/s


@dataclasses.dataclass
class _Compiled:
    model: mujoco.MjModel
    data: mujoco.MjData
    blueprint: SceneBlueprint
    hand: object  # HandHandles
    object_body: int
    object_geoms: np.ndarray
    is_object_geom: np.ndarray
    base_mass: float
    base_inertia: np.ndarray
    table_geom: int
    wrist_mocap: int
    max_force: float
    tether: int
    object_dof: int


def _compile(hand: str, layout: str, object_name: str, scene: SceneSpec) -> _Compiled:
    spec, blueprint = build_scene(hand, layout, object_name, scene)
    model = spec.compile()
    data = mujoco.MjData(model)
    body = model.body(blueprint.obj.body).id
    object_geoms = np.array([model.geom(g).id for g in blueprint.obj.geoms])
    return _Compiled(
        model=model,
        data=data,
        blueprint=blueprint,
        hand=blueprint.hand.bind(model),
        object_body=body,
        object_geoms=object_geoms,
        is_object_geom=np.isin(np.arange(model.ngeom), object_geoms),
        base_mass=float(model.body_mass[body]),
        base_inertia=model.body_inertia[body].copy(),
        table_geom=model.geom(blueprint.table_geom).id,
        wrist_mocap=int(model.body_mocapid[model.body(blueprint.wrist_target).id]),
        max_force=float(model.actuator_forcerange[model.actuator(blueprint.hand.closure_actuator).id, 1]),
        tether=model.tendon(blueprint.tether).id,
        object_dof=int(model.jnt_dofadr[model.body_jntadr[body]]),
    )


class GraspSimulation:
    """One hand, one table and one object per episode, sampled by an IMU glove at 70 Hz.

    Args:
        hand: registered hand name.
        imu_layout: glove layout name.
        scene: simulation-wide settings.
        noise: IMU noise configuration, or ``None`` for noise-free readings.
        imu_window: samples kept in the observation window.
    """

    def __init__(
        self,
        hand: str,
        imu_layout: str,
        scene: SceneSpec,
        noise: IMUNoiseSpec | None,
        imu_window: int,
    ) -> None:
        self.hand_name = hand
        self.imu_layout = imu_layout
        self.scene = scene
        self.noise = noise
        self.imu_window = imu_window
        self.control_dt = scene.timestep * scene.n_substeps
        self._cache: dict[str, _Compiled] = {}
        self._current: _Compiled | None = None
        self.glove: IMUGlove | None = None
        self.object_name: str | None = None
        self.n_samples = 0
        self.perturbations: list[Perturbation] = []
        self._contacts: tuple[np.ndarray, bool] | None = None

    # -- episode management -------------------------------------------------------------
    def compiled(self, object_name: str) -> _Compiled:
        if object_name not in self._cache:
            self._cache[object_name] = _compile(self.hand_name, self.imu_layout, object_name, self.scene)
        return self._cache[object_name]

    def reset(
        self,
        rng: np.random.Generator,
        object_name: str,
        mass: float,
        friction: float,
        object_xy: np.ndarray,
        object_yaw: float,
        wrist_pos: np.ndarray,
        wrist_quat: np.ndarray,
    ) -> None:
        """Place the object and the hand, let them settle, sample the glove once."""
        c = self.compiled(object_name)
        self._current, self.object_name = c, object_name
        m, d = c.model, c.data
        m.body_mass[c.object_body] = mass
        m.body_inertia[c.object_body] = c.base_inertia * (mass / c.base_mass)
        m.geom_friction[c.object_geoms, 0] = friction
        m.actuator_forcerange[c.hand.actuator_id, 1] = c.max_force
        m.tendon_range[c.tether] = [0.0, TETHER_SLACK_OFF]
        m.tendon_rgba[c.tether, 3] = 0.0
        mujoco.mj_resetData(m, d)
        joint = m.body_jntadr[c.object_body]
        adr = m.jnt_qposadr[joint]
        d.qpos[adr : adr + 3] = [object_xy[0], object_xy[1], 0.0]
        d.qpos[adr + 3 : adr + 7] = [np.cos(object_yaw / 2), 0.0, 0.0, np.sin(object_yaw / 2)]
        wrist_adr = m.jnt_qposadr[m.body_jntadr[m.body(c.blueprint.wrist_body).id]]
        d.qpos[wrist_adr : wrist_adr + 3] = wrist_pos
        d.qpos[wrist_adr + 3 : wrist_adr + 7] = wrist_quat
        d.qpos[c.hand.qpos_adr] = m.qpos_spring[c.hand.qpos_adr]
        d.mocap_pos[c.wrist_mocap] = wrist_pos
        d.mocap_quat[c.wrist_mocap] = wrist_quat
        # let the fingers and the object settle under gravity before the first sample
        mujoco.mj_step(m, d, nstep=round(SETTLE_TIME / m.opt.timestep))
        d.time = 0.0
        mujoco.mj_forward(m, d)
        self._contacts = None
        self.glove = IMUGlove(m, c.blueprint.imu_sites, self.noise, self.imu_window, self.control_dt)
        self.glove.reset(d, rng)
        self.n_samples = 0
        self.perturbations = []

    def step(self, closure_command: float) -> None:
        """Advance one control period (one IMU sample); raise PhysicsError on divergence."""
        c = self._require()
        c.data.ctrl[c.hand.actuator_id] = closure_command
        c.data.xfrc_applied[:] = 0.0
        c.data.qfrc_applied[:] = 0.0
        for perturbation in self.perturbations:
            perturbation.apply(self)
        mujoco.mj_step(c.model, c.data, nstep=self.scene.n_substeps)
        self._contacts = None
        warnings = c.data.warning
        if (
            warnings[mujoco.mjtWarning.mjWARN_BADQACC].number
            or not np.isfinite(c.data.qpos).all()
            or not np.isfinite(c.data.qvel).all()
        ):
            raise PhysicsError(
                f"simulation diverged at t={c.data.time:.4f} s "
                f"(bad qacc warnings: {warnings[mujoco.mjtWarning.mjWARN_BADQACC].number})"
            )
        velocity = c.data.qvel[c.object_dof : c.object_dof + 6]
        speed, spin = float(np.linalg.norm(velocity[:3])), float(np.linalg.norm(velocity[3:]))
        if speed > MAX_OBJECT_SPEED or spin > MAX_OBJECT_SPIN:
            raise PhysicsError(
                f"object ejected at t={c.data.time:.4f} s ({speed:.1f} m/s, {spin:.0f} rad/s): "
                "contact solver instability"
            )
        self.glove.sample(c.data)
        self.n_samples += 1

    def _require(self) -> _Compiled:
        if self._current is None:
            raise RuntimeError("call reset() before stepping the simulation")
        return self._current

    # -- accessors ----------------------------------------------------------------------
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
    def time(self) -> float:
        """Exact time of the latest IMU sample (s)."""
        return self.n_samples * self.control_dt - (self.scene.timestep if self.n_samples else 0.0)

    def closure(self) -> float:
        c = self._require()
        return c.hand.closure(c.data)

    def effort(self) -> float:
        c = self._require()
        return c.hand.effort(c.data)

    def set_effort_limit(self, fraction: float) -> None:
        """Scale the closure actuator's force limit for this episode (1 = nominal)."""
        c = self._require()
        c.model.actuator_forcerange[c.hand.actuator_id, 1] = c.max_force * fraction

    def effort_limit(self) -> float:
        """The closure actuator's current force limit as a fraction of nominal."""
        c = self._require()
        return float(c.model.actuator_forcerange[c.hand.actuator_id, 1] / c.max_force)

    def hand_normal_force(self) -> float:
        """Total normal force (N) of all hand-object contacts (``mj_contactForce``)."""
        c = self._require()
        ncon = c.data.ncon
        if ncon == 0:
            return 0.0
        geoms = c.data.contact.geom[:ncon]
        is_obj = c.is_object_geom[geoms]
        part = c.hand.geom_to_part[geoms]
        other_part = np.where(is_obj[:, 0], part[:, 1], part[:, 0])
        wrench = np.empty(6)
        total = 0.0
        for i in np.flatnonzero(is_obj.any(axis=1) & (other_part >= 0)):
            mujoco.mj_contactForce(c.model, c.data, int(i), wrench)
            total += wrench[0]
        return float(total)

    def apply_object_force(self, force: np.ndarray) -> None:
        """Add a world-frame force (N) at the object's centre of mass for this period."""
        c = self._require()
        c.data.xfrc_applied[c.object_body, :3] += force

    def set_tether(self, length: float | None) -> None:
        """Tie the object's base to the table by a wire of ``length`` m (None: untied)."""
        c = self._require()
        c.model.tendon_range[c.tether, 1] = TETHER_SLACK_OFF if length is None else length
        c.model.tendon_rgba[c.tether, 3] = 0.0 if length is None else 1.0  # drawn only when tied

    def wrist_target(self) -> tuple[np.ndarray, np.ndarray]:
        c = self._require()
        return c.data.mocap_pos[c.wrist_mocap].copy(), c.data.mocap_quat[c.wrist_mocap].copy()

    def set_wrist_target(self, pos: np.ndarray, quat: np.ndarray) -> None:
        c = self._require()
        c.data.mocap_pos[c.wrist_mocap] = pos
        c.data.mocap_quat[c.wrist_mocap] = quat

    def wrist_pose(self) -> tuple[np.ndarray, np.ndarray]:
        c = self._require()
        body = c.model.body(c.blueprint.wrist_body).id
        return c.data.xpos[body].copy(), c.data.xquat[body].copy()

    def palm_frame(self) -> tuple[np.ndarray, np.ndarray]:
        """Palm centre position and rotation matrix (columns: hand x, y, z) in world."""
        c = self._require()
        site = c.hand.palm_site_id
        return c.data.site_xpos[site].copy(), c.data.site_xmat[site].reshape(3, 3).copy()

    def object_pose(self) -> tuple[np.ndarray, np.ndarray]:
        c = self._require()
        return c.data.xpos[c.object_body].copy(), c.data.xquat[c.object_body].copy()

    def object_com_in_palm(self) -> tuple[np.ndarray, np.ndarray]:
        """Object centre of mass (m) and orientation (rotation matrix) in the palm frame."""
        c = self._require()
        palm, rot = self.palm_frame()
        com = c.data.xipos[c.object_body]
        obj_rot = c.data.xmat[c.object_body].reshape(3, 3)
        return rot.T @ (com - palm), rot.T @ obj_rot

    def object_com_height(self) -> float:
        """Height of the object's centre of mass above the table top (m)."""
        c = self._require()
        return float(c.data.xipos[c.object_body, 2])

    def object_com_motion(self) -> tuple[np.ndarray, np.ndarray]:
        """Object centre of mass position and linear velocity (world frame)."""
        c = self._require()
        velocity = np.empty(6)
        mujoco.mj_objectVelocity(c.model, c.data, mujoco.mjtObj.mjOBJ_BODY, c.object_body, velocity, 0)
        return c.data.xipos[c.object_body].copy(), velocity[3:]

    def object_mass(self) -> float:
        c = self._require()
        return float(c.model.body_mass[c.object_body])

    def closure_command(self) -> float:
        """The closure reference currently sent to the hand, in [0, 1]."""
        c = self._require()
        return float(c.data.ctrl[c.hand.actuator_id])

    def object_in_palm(self) -> np.ndarray:
        """Object origin in the palm frame (m): the hand-relative position used for slips."""
        obj, _ = self.object_pose()
        palm, rot = self.palm_frame()
        return rot.T @ (obj - palm)

    def contacts(self) -> tuple[np.ndarray, bool]:
        """Which hand parts (fingers..., palm) touch the object, and does it touch the table.

        Computed once per physics state and cached until the next step or reset.
        """
        if self._contacts is None:
            self._contacts = self._compute_contacts()
        touching, on_table = self._contacts
        return touching.copy(), on_table

    def _compute_contacts(self) -> tuple[np.ndarray, bool]:
        c = self._require()
        hand = c.hand
        touching = np.zeros(len(hand.contact_parts), dtype=bool)
        ncon = c.data.ncon
        if ncon == 0:
            return touching, False
        geoms = c.data.contact.geom[:ncon]
        is_obj = c.is_object_geom[geoms]
        part = hand.geom_to_part[geoms]
        other = np.where(is_obj[:, 0], geoms[:, 1], geoms[:, 0])
        other_part = np.where(is_obj[:, 0], part[:, 1], part[:, 0])
        involved = is_obj.any(axis=1)
        touching[other_part[involved & (other_part >= 0)]] = True
        on_table = bool((involved & (other == c.table_geom)).any())
        return touching, on_table
