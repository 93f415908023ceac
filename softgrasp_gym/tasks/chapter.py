"""What the two tasks of the human-inspired grasping chapter share (no Gymnasium code).

:class:`ChapterTask` runs one :class:`~softgrasp_gym.controllers.reactions.PrimitiveGrasp`
per episode on a household configuration (:func:`~softgrasp_gym.models.household.
draw_configuration`) and scores it by the chapter's criterion: the closed hand lifts the
object ``lift_height`` and holds it for 5 s. The episode ends on success, on a drop (the
object, once the hold has begun, no longer touched by the hand, back on the table, or
below half the lift), when the object leaves the table, or when the chosen primitive cannot
be executed on the mount (its start pose out of the arm's reach).
"""

from __future__ import annotations

from typing import Any, ClassVar

import mujoco
import numpy as np
from gymnasium import spaces

from softgrasp_gym.controllers.primitives import HandEnvelope, Primitive, object_box, start_pose
from softgrasp_gym.controllers.reactions import GraspTiming, PrimitiveGrasp
from softgrasp_gym.models.household import Configuration
from softgrasp_gym.models.objects import OBJECTS
from softgrasp_gym.sensors.contact import fingertip_imus
from softgrasp_gym.sim import ObjectPlacement
from softgrasp_gym.sim.mounts import ArmWrist
from softgrasp_gym.tasks.base import Task

#: The hand waits here (wrist, m; identity orientation) before a primitive is chosen: above
#: the table's far corner, out of the object's view.
HOME = np.array([-0.30, -0.30, 0.45])
LEFT_TABLE = -0.05  # m: an object this far below the table top has fallen off


class ChapterTask(Task):
    """Base of PrimitiveSelect and ReactiveAdapt (see those classes for the docs)."""

    reward_terms: ClassVar[tuple[str, ...]] = ("success",)
    timing: ClassVar[GraspTiming] = GraspTiming()

    def __init__(self, options) -> None:
        super().__init__(options)
        self._hands: dict[str, tuple[HandEnvelope, tuple[int, ...]]] = {}
        self._reach: dict[str, ArmWrist] = {}
        self.n_tips = len(self.hand_geometry(options.objects[0])[1])  # one fingertip IMU per finger

    # -- hand geometry, per compiled model --------------------------------------------------
    def hand_geometry(self, object_name: str) -> tuple[HandEnvelope, tuple[int, ...]]:
        """The open hand's envelope and the glove's fingertip IMUs in the scene of an object."""
        if object_name not in self._hands:
            compiled = self.sim.compiled(object_name)
            model, blueprint = compiled.model, compiled.blueprint
            hand = blueprint.hand
            envelope = HandEnvelope.measure(
                model,
                {f: tuple(model.geom(g).id for g in geoms) for f, geoms in hand.finger_geoms.items()},
                tuple(model.geom(g).id for g in hand.palm_geoms),
                model.body(blueprint.manipulator().mount.wrist_body).id,
                model.site(hand.palm_site).id,
                np.array([model.joint(j).qposadr[0] for j in hand.joint_names]),
            )
            tips = fingertip_imus(model, blueprint.imu_sites, hand.finger_geoms)
            self._hands[object_name] = (envelope, tips)
        return self._hands[object_name]

    def plan_start(self, p: Primitive, object_name: str, config: Configuration) -> tuple[np.ndarray, np.ndarray, float]:
        """Start pose and travel of primitive ``p`` on a configuration (aimed with its error)."""
        envelope, _ = self.hand_geometry(object_name)
        box = object_box(OBJECTS[object_name].parts, config.yaw, config.error)
        lead = self.timing.approach_speed * self.timing.detector.arming_time
        return start_pose(p, envelope, box, lead=lead)

    def reachable(self, object_name: str, pos: np.ndarray, quat: np.ndarray) -> bool:
        """Whether the mount can hold the wrist at a pose (always, floating)."""
        blueprint = self.sim.compiled(object_name).blueprint.manipulator().mount
        if blueprint.kind == "floating":
            return True
        model = self.sim.compiled(object_name).model
        if object_name not in self._reach:
            self._reach[object_name] = ArmWrist(model, blueprint)  # a scratch solver: no side effects
        try:
            self._reach[object_name].place(model, mujoco.MjData(model), pos, quat)
        except ValueError:
            return False
        return True

    # -- episode ------------------------------------------------------------------------------
    def placement(self) -> ObjectPlacement:
        e = self.episode
        return ObjectPlacement(e["object"], e["mass"], e["friction"], yaw=self.config.yaw)

    def begin_grasp(self, object_name: str, p: Primitive, travel: float, chooser=None) -> None:
        """Start executing ``p`` on ``object_name`` from the current state (the wrist at its start)."""
        envelope, tips = self.hand_geometry(object_name)
        self.grasp = PrimitiveGrasp(self.sim, p, tips, envelope.palm_centre, travel, self.timing, chooser)
        self.primitive = p
        self._rest_height = float(self.sim.object_pose()[0][2])

    def start(self, rng: np.random.Generator) -> None:
        c = self.config
        self.episode["configuration"] = {"yaw": c.yaw, "error": list(c.error), "label": c.label}
        self.grasp: PrimitiveGrasp | None = None
        self.primitive: Primitive | None = None
        self._held_steps = 0
        self._success = self._dropped = self._unavailable = False

    # -- steps ------------------------------------------------------------------------------
    def grasp_step(self) -> float:
        """The grasp's wrist command for this step; its closure command."""
        return self.grasp.command() if self.grasp is not None else 0.0

    def after_step(self) -> None:
        if self.grasp is not None:
            self.grasp.observe()
        super().after_step()

    def evaluate(self, action: np.ndarray) -> tuple[dict[str, float], bool, dict[str, Any]]:
        obj_pos, _ = self.sim.object_pose()
        grasp = self.grasp
        if grasp is not None and grasp.phase in ("hold", "done"):
            touched, on_table = self.sim.touch()
            gain = float(obj_pos[2] - self._rest_height)
            if touched and not on_table and gain >= 0.5 * self.timing.lift_height:
                self._held_steps += 1
            else:
                self._dropped = True
        success = grasp is not None and grasp.phase == "done" and not self._dropped
        self._success = self._success or success
        done = success or self._dropped or self._unavailable or bool(obj_pos[2] < LEFT_TABLE)
        return {"success": 1.0 if success else 0.0}, done, self.task_info()

    def task_info(self) -> dict[str, Any]:
        grasp = self.grasp
        return {
            "primitive": "" if self.primitive is None else self.primitive.name,
            "grasp_phase": "" if grasp is None else grasp.phase,
            "detected": None if grasp is None else grasp.detected,
            "detection_step": None if grasp is None else grasp.detection_step,
            "held_time": self._held_steps * self.control_dt,
            "dropped": self._dropped,
            "unavailable": self._unavailable,
            "is_success": self._success,
        }

    def info(self, extra: dict[str, Any]) -> dict[str, Any]:
        info = super().info(extra)
        config = info["configuration"]
        info["configuration"] = {**config, "error": list(config["error"])}  # infos share nothing
        return info

    def failure_info(self) -> dict[str, Any]:
        return {**self.task_info(), "is_success": False}

    # -- readings -----------------------------------------------------------------------------
    def observation_space(self) -> spaces.Dict:
        entries = dict(super().observation_space().spaces)
        entries["decided"] = spaces.Box(0.0, 1.0, shape=(1,), dtype=np.float32)
        return spaces.Dict(entries)

    def observation(self) -> dict[str, np.ndarray]:
        obs = super().observation()
        obs["decided"] = np.array([float(self.decided)], dtype=np.float32)
        return obs

    @property
    def decided(self) -> bool:
        raise NotImplementedError


def one_hot(index: int | None, n: int) -> np.ndarray:
    """float32 ``(n,)`` with a 1 at ``index`` (all zeros for None)."""
    out = np.zeros(n, dtype=np.float32)
    if index is not None:
        out[index] = 1.0
    return out
