"""``softgrasp/GraspPose-v0``: choose one of 24 grasp orientations from a voxel grid (Choi 2018)."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces

from softgrasp_gym.controllers.wrist import MAX_WRIST_ROTATION_SPEED, MAX_WRIST_SPEED, move_wrist
from softgrasp_gym.grasp_pose import poses
from softgrasp_gym.sensors.depth import GRID_SIZE, DepthCameraSpec, DepthView, segment_table, point_cloud, voxelize
from softgrasp_gym.tasks import rewards
from softgrasp_gym.tasks.base import Task

HOME_HEIGHT = 0.40  # m: the palm centre above the table at the start, out of the sensor's view
STANDOFF = 0.14  # m from the grasp point to the palm at the pre-grasp (fingers 95 mm + clearance)
PRESS_DEPTH = 0.01  # m beyond the grasp point at most
APPROACH_SPEED = 0.15  # m/s
CONTACT_FORCE = 3.0  # N: a guarded approach stops when the wrist force changes this much
MOVE_TIME = 4.0  # s: a pre-grasp not reached by then (outside the workspace) is approached from where the hand is
SETTLE_TIME = 0.2  # s still at the pre-grasp before the approach (the force baseline)
REACHED = (0.01, 0.05)  # m, rad: the wrist counts as at its pre-grasp within these
CLOSE_TIME = 1.0  # s
LIFT_HEIGHT = 0.10  # m
LIFT_SPEED = 0.10  # m/s
LIFTED = 0.05  # m: the object counts as lifted this far above its rest height
HOLD_TIME = 3.0  # s
PHASES = ("move", "settle", "approach", "close", "lift", "hold", "done")
#: The torso depth sensor at 320 x 240 (3 mm pixels on the object: denser than the 7.5 mm voxels).
CAMERA = DepthCameraSpec(width=320, height=240)


def _rotation_to(quat_from: np.ndarray, quat_to: np.ndarray) -> np.ndarray:
    """World-frame rotation vector taking orientation ``quat_from`` to ``quat_to``."""
    inverse, delta, rotvec = np.empty(4), np.empty(4), np.empty(3)
    mujoco.mju_negQuat(inverse, quat_from)
    mujoco.mju_mulQuat(delta, quat_to, inverse)
    mujoco.mju_quat2Vel(rotvec, delta, 1.0)
    return rotvec


def _mat_to_quat(mat: np.ndarray) -> np.ndarray:
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(mat).reshape(9))
    return quat


class PoseExecutor:
    """The paper's two-state grasp of one pose, played through the wrist impedance.

    Move (at the wrist's top speeds, for ``MOVE_TIME`` at most) over the pre-grasp, down to
    it, settle, approach along
    the direction until the wrist force says the hand touched something (or ``PRESS_DEPTH``
    past the grasp point), close, lift, hold. Positions are the palm centre's.
    """

    def __init__(self, sim, palm_offset: np.ndarray, grasp: np.ndarray, direction: int, wrist: int) -> None:
        self.sim, self.dt = sim, sim.control_dt
        self.rotation = poses.hand_rotation(direction, wrist)
        self.quat = _mat_to_quat(self.rotation)
        self.approach = poses.APPROACH[direction]
        self.palm_offset = palm_offset  # palm centre in the wrist frame
        self.grasp = grasp
        pre = grasp - STANDOFF * self.approach
        self.waypoints = [np.array([pre[0], pre[1], max(pre[2], HOME_HEIGHT)]), pre]
        self.phase, self.clock, self.travel, self.baseline = "move", 0.0, 0.0, None
        self.reached: bool | None = None  # the wrist within REACHED of the pre-grasp when the settle ends

    def _palm_target(self) -> np.ndarray:
        pos, _ = self.sim.wrist_target()
        return pos + self.rotation @ self.palm_offset

    def _steer(self, palm_goal: np.ndarray) -> bool:
        """Move the wrist target towards the palm goal and the pose's orientation at the top
        speeds; True once both are reached."""
        _, quat = self.sim.wrist_target()
        linear = (palm_goal - self._palm_target()) / (MAX_WRIST_SPEED * self.dt)
        angular = _rotation_to(quat, self.quat) / (MAX_WRIST_ROTATION_SPEED * self.dt)
        velocity = np.concatenate([np.clip(linear, -1.0, 1.0), np.clip(angular, -1.0, 1.0)])
        move_wrist(self.sim, velocity)
        return bool(np.abs(linear).max() <= 1.0 and np.abs(angular).max() <= 1.0)

    def step(self) -> float:
        """Advance the wrist target by one control period; the closure command (0 or 1)."""
        self.clock += self.dt
        if self.phase == "move":
            if self._steer(self.waypoints[0]):
                self.waypoints.pop(0)
            if not self.waypoints or self.clock >= MOVE_TIME - 1e-9:
                self.phase, self.clock = "settle", 0.0
        elif self.phase == "settle":
            self._steer(self.grasp - STANDOFF * self.approach)
            if self.clock >= SETTLE_TIME - 1e-9:
                self.phase, self.baseline = "approach", self.sim.wrist_wrench()[:3]
                (pos, quat), (target, target_quat) = self.sim.wrist_pose(), self.sim.wrist_target()
                angle = np.linalg.norm(_rotation_to(quat, target_quat))
                self.reached = bool(np.linalg.norm(pos - target) < REACHED[0] and angle < REACHED[1])
        elif self.phase == "approach":
            force = self.sim.wrist_wrench()[:3]
            if np.linalg.norm(force - self.baseline) > CONTACT_FORCE or self.travel >= STANDOFF + PRESS_DEPTH:
                pos, _ = self.sim.wrist_pose()
                self.sim.set_wrist_target(pos, self.quat)  # stop where the hand is
                self.phase, self.clock = "close", 0.0
            else:
                step = min(APPROACH_SPEED * self.dt, STANDOFF + PRESS_DEPTH - self.travel)
                self.travel += step
                move_wrist(self.sim, np.r_[self.approach * step / (MAX_WRIST_SPEED * self.dt), np.zeros(3)])
        elif self.phase == "close":
            if self.clock >= CLOSE_TIME - 1e-9:
                self.phase, self.clock, self.travel = "lift", 0.0, 0.0
        elif self.phase == "lift":
            step = min(LIFT_SPEED * self.dt, LIFT_HEIGHT - self.travel)
            self.travel += step
            move_wrist(self.sim, np.array([0.0, 0.0, step / (MAX_WRIST_SPEED * self.dt), 0.0, 0.0, 0.0]))
            if self.travel >= LIFT_HEIGHT - 1e-9:
                self.phase, self.clock = "hold", 0.0
        elif self.phase == "hold" and self.clock >= HOLD_TIME - 1e-9:
            self.phase = "done"
        return 0.0 if self.phase in ("move", "settle", "approach") else 1.0


class GraspPose(Task):
    """Pick one of the 24 grasp orientations of Choi et al. 2018 from a partial view's voxel grid.

    At reset the object (default: the 10 training objects of the protocol, yaw uniform in
    ``[-pi, pi)``) settles on the table with the hand open high above it (palm centre at
    ``HOME_HEIGHT``, palm down); the torso depth sensor (:data:`CAMERA`, ray cast, the robot
    filtered out of the view) gives a partial point cloud, the table plane is segmented away
    (RANSAC, drawn from the episode's generator) and the object's points are voxelised into the
    paper's 32^3 grid (:mod:`softgrasp_gym.sensors.depth`). The first action chooses the grasp;
    the hand then plays it open-loop as the paper's two-state controller (:class:`PoseExecutor`):
    the palm goes to ``STANDOFF`` before the grasp point, which is the paper's translation (the
    first occupied voxel along the direction through the grid's centre,
    :func:`~softgrasp_gym.grasp_pose.poses.grasp_point`), approaches until the wrist force
    shows a touch, closes (pressure on), lifts 10 cm and holds 3 s. An episode lasts 6-9 s.

    Defaults: ``hand="choi4"``, ``imu_layout="arapi13"``, ``objects="grasp_pose_train"``
    (``"grasp_pose_test"``: the 10 unseen objects). Another hand needs its own layout
    (``hand="softhand", imu_layout="arapi16"``). ``grasp`` and ``scenario`` are not used.

    Action space:
        ``Discrete(24)``: ``4 * direction + wrist`` (directions top, left, left_front, front,
        right_front, right; wrist 0, 45, 90, 135 degrees; :mod:`~softgrasp_gym.grasp_pose.poses`).
        Only the first action of an episode is used; later ones are checked and ignored.
        A non-integer, an index outside ``[0, 24)`` or a wrong shape raises ``ValueError``.
        ``softgrasp_gym.grasp_pose.wrappers``: ``MultiDiscreteGraspPose`` (``MultiDiscrete([6, 4])``),
        ``GraspPoseBandit`` (one step per episode), ``DepthObservation`` (adds the depth image).

    Observation space (``Dict``):
        ``voxels`` ``(1, 32, 32, 32)`` int8, ``+1`` occupied, ``-1`` free, ``[x, y, z]`` world
        axes, fixed for the episode; ``imu``, ``closure``, ``effort``, ``wrist_pos``,
        ``wrist_quat`` (+ ``object_pos``, ``object_quat`` if ``privileged``) as in GraspLift-v0.

    Reward: ``success``, 1 once when the object has been held (``LIFTED`` above its rest, touched
    by the hand, off the table) for 3 s; 0 otherwise.

    Termination: ``terminated`` on success, when the lifted object is dropped, when the lift
    ends without the object lifted, when the hold ends, or when the object leaves the table;
    ``truncated`` at 840 steps (12 s) or on a physics error.

    Info: as GraspLift-v0 plus ``grasp_pose`` (``index``, ``direction``, ``wrist_deg``; ``None``
    before the first step), ``grasp_point`` (m, world), ``phase``, ``pregrasp_reached`` (the
    wrist within 1 cm and 0.05 rad of the pre-grasp when the approach starts; ``None`` before),
    ``lift_height``,
    ``held_time``, ``is_success``; at reset ``n_points`` (object points in the view).

    Version history:
        v0: first release.
    """

    reward_terms = ("success",)
    option_defaults = {"hand": "choi4", "imu_layout": "arapi13", "objects": "grasp_pose_train"}

    def __init__(self, options) -> None:
        super().__init__(options)
        self.view = DepthView(CAMERA, "raycast")
        self.grid = None
        self.depth = None

    def action_space(self) -> spaces.Discrete:
        return spaces.Discrete(poses.N_POSES)

    def observation_space(self) -> spaces.Dict:
        entries = dict(super().observation_space().spaces)
        entries["voxels"] = spaces.Box(-1, 1, shape=(1, GRID_SIZE, GRID_SIZE, GRID_SIZE), dtype=np.int8)
        return spaces.Dict(entries)

    def observation(self) -> dict[str, np.ndarray]:
        return {**super().observation(), "voxels": self.grid.grid[None].copy()}

    def initial_wrist(self, object_name: str, rng: np.random.Generator) -> dict[str, Any]:
        offset, quat = self.sim.compiled(object_name).blueprint.hand.approach_offsets["top"]
        return {
            "object_yaw": float(rng.uniform(-np.pi, np.pi)),
            "wrist_pos": np.array([0.0, 0.0, HOME_HEIGHT]) + np.asarray(offset),
            "wrist_quat": np.asarray(quat, dtype=float),
        }

    def start(self, rng: np.random.Generator) -> None:
        model = self.sim.model
        _, objects = self.sim.geom_masks()
        scenery = objects.copy()
        scenery[model.geom(self.sim.blueprint.table_geom).id] = True
        self.depth = self.view.render(model, self.sim.data, hidden=~scenery)  # the robot filtered out
        points, _ = segment_table(point_cloud(self.depth, CAMERA), rng)
        self.grid = voxelize(points)
        self.episode["n_points"] = len(points)
        self._rest_height = float(self.sim.object_pose()[0][2])
        self._executor: PoseExecutor | None = None
        self._pose: dict[str, Any] | None = None
        self._grasp_point: np.ndarray | None = None
        self._held_steps = 0
        self._lifted = self._success = False

    def before_step(self, action: np.ndarray) -> float:
        if self._executor is None:
            direction, wrist = poses.decode(int(action))
            try:
                self._grasp_point = poses.grasp_point(self.grid, direction)
            except ValueError:  # nothing seen: the table's centre, where objects are placed
                self._grasp_point = np.zeros(3)
            palm, rot = self.sim.palm_frame()
            wrist_pos, _ = self.sim.wrist_pose()
            self._executor = PoseExecutor(self.sim, rot.T @ (palm - wrist_pos), self._grasp_point, direction, wrist)
            self._pose = {"index": int(action), "direction": poses.DIRECTIONS[direction],
                          "wrist_deg": poses.WRIST_ANGLES[wrist]}  # fmt: skip
        return self._executor.step()

    def evaluate(self, action: np.ndarray) -> tuple[dict[str, float], bool, dict[str, Any]]:
        obj_pos, _ = self.sim.object_pose()
        touched, on_table = self.sim.touch()
        gain = float(obj_pos[2] - self._rest_height)
        held = touched and not on_table and gain >= LIFTED
        self._held_steps = self._held_steps + 1 if held else 0
        dropped = self._lifted and not held
        self._lifted = self._lifted or held
        newly = not self._success and self._held_steps * self.control_dt >= HOLD_TIME - 1e-9
        self._success = self._success or newly
        phase = self._executor.phase
        missed = phase in ("hold", "done") and not held
        done = self._success or dropped or missed or phase == "done" or obj_pos[2] < -0.05
        info = {
            "grasp_pose": dict(self._pose),
            "grasp_point": self._grasp_point.copy(),
            "phase": phase,
            "pregrasp_reached": self._executor.reached,
            "lift_height": gain,
            "held_time": self._held_steps * self.control_dt,
            "is_success": self._success,
        }
        return {"success": rewards.success(newly, bonus=1.0)}, bool(done), info

    def info(self, extra: dict[str, Any]) -> dict[str, Any]:
        return {"grasp_pose": None, **super().info(extra)}
