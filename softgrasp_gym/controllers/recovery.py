"""The second arm's regrasp of Averta et al. 2021, as a controller of the helper's wrist.

On a trigger (a slip class, ``"central"`` or ``"lateral"``), the helper's palm travels in
straight Cartesian lines towards the holder's end effector (the lines' ends follow it if it
still moves): first, at ``transfer_speed``, to ``catch_depth`` beneath it (so that the open
hand passes under the object, not into it),
turning on the way to its catching orientation: palm up for a central slip, rotated
``lateral_tilt`` (45 degrees) about the long-finger direction for a lateral one, towards the
holder's palm; then up, at ``approach_speed``, along the line to the holder's end effector,
until its palm's contact force exceeds ``stop_force`` (2 N), at any point of either line;
then it stops (its wrist's target brought back onto the wrist, so that it does not press on)
and closes to ``closure`` (half its range): its fingers curl round the object's bottom. A
full squeeze of an object the holder still grips ejects it in this simulation (the contact
solver's instability; measured: 3 of 4 early catches of sagging grasps ejected, none at half
closure). The holder's end effector is its palm centre moved ``grasp_depth``
along the horizontal part of its palm normal (the grasp's centre in a lateral grasp, the
palm centre itself in a top grasp).

The controller reads only what the helper observes (its wrist and palm pose, its palm
force, the holder's end-effector pose: the ``helper`` observation of
:mod:`softgrasp_gym.tasks.dual_arm_recovery`) and plays its lines feed-forward through the
wrist's velocity actions, as :class:`~softgrasp_gym.controllers.scripted.ScriptedGrasp` does.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from softgrasp_gym.controllers.wrist import MAX_WRIST_ROTATION_SPEED, MAX_WRIST_SPEED

SLIP_CLASSES = ("central", "lateral")
PHASES = ("wait", "transfer", "approach", "close")


@dataclasses.dataclass(frozen=True)
class RecoveryConfig:
    """Geometry, speeds and the stop force of the regrasp (m, m/s, N, rad)."""

    transfer_speed: float = 0.2
    approach_speed: float = 0.1
    catch_depth: float = 0.10  # below the holder's end effector: every grasped object's bottom is above it
    grasp_depth: float = 0.03
    stop_force: float = 2.0
    lateral_tilt: float = math.pi / 4
    closure: float = 0.5  # the closure reference it closes to: a cradle round the object's bottom

    def __post_init__(self) -> None:
        for name in ("transfer_speed", "approach_speed"):
            value = getattr(self, name)
            if not 0.0 < value <= MAX_WRIST_SPEED:
                raise ValueError(f"{name}={value!r} must be in (0, {MAX_WRIST_SPEED}] m/s (the wrist's top speed)")
        for name in ("catch_depth", "grasp_depth", "stop_force"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name}={value!r} must be a finite number >= 0")
        if not 0.0 <= self.closure <= 1.0:
            raise ValueError(f"closure={self.closure!r} must be in [0, 1]")
        if not 0.0 <= self.lateral_tilt <= math.pi / 2:
            raise ValueError(f"lateral_tilt={self.lateral_tilt!r} must be in [0, pi/2] rad")


def _matrix(quat: np.ndarray) -> np.ndarray:
    out = np.empty(9)
    mujoco.mju_quat2Mat(out, np.asarray(quat, dtype=float))
    return out.reshape(3, 3)


def _quat(matrix: np.ndarray) -> np.ndarray:
    out = np.empty(4)
    mujoco.mju_mat2Quat(out, np.ascontiguousarray(matrix, dtype=float).reshape(9))
    return out


def _rotvec(quat_to: np.ndarray, quat_from: np.ndarray) -> np.ndarray:
    """World-frame rotation vector that turns ``quat_from`` into ``quat_to``."""
    inverse, delta, out = np.empty(4), np.empty(4), np.empty(3)
    mujoco.mju_negQuat(inverse, quat_from)
    mujoco.mju_mulQuat(delta, quat_to, inverse)
    mujoco.mju_quat2Vel(out, delta, 1.0)
    return out


def _slerp(a: np.ndarray, b: np.ndarray, fraction: float) -> np.ndarray:
    rotvec = _rotvec(b, a) * fraction
    angle = float(np.linalg.norm(rotvec))
    if angle < 1e-12:
        return a.copy()
    delta, out = np.empty(4), np.empty(4)
    mujoco.mju_axisAngle2Quat(delta, rotvec / angle, angle)
    mujoco.mju_mulQuat(out, delta, a)
    return out


def catch_orientation(slip_class: str, finger_direction: np.ndarray, holder_quat: np.ndarray,
                      tilt: float) -> np.ndarray:
    """The helper's wrist orientation (wxyz) to catch a slip: fingers along the horizontal part
    of ``finger_direction``, palm up (central), or tilted by ``tilt`` about the fingers towards
    the holder's palm (lateral; towards +y when the holder's palm faces down)."""
    if slip_class not in SLIP_CLASSES:
        raise ValueError(f"unknown slip class {slip_class!r}; expected one of {SLIP_CLASSES}")
    x = np.array([finger_direction[0], finger_direction[1], 0.0])
    if np.linalg.norm(x) < 1e-9:
        raise ValueError(f"the helper's fingers point vertically ({finger_direction}): no palm-up orientation")
    x /= np.linalg.norm(x)
    palmar = np.array([0.0, 0.0, 1.0])
    if slip_class == "lateral":
        side = np.cross(x, palmar)  # horizontal, across the fingers
        holder_palmar = _matrix(holder_quat) @ np.array([0.0, 0.0, -1.0])
        towards = -float(holder_palmar @ side)  # the helper's palm tilts to face the holder's
        sign = 1.0 if towards >= 0.0 else -1.0
        palmar = math.cos(tilt) * palmar + sign * math.sin(tilt) * side
    z = -palmar  # the hand's +z is its dorsum
    return _quat(np.column_stack([x, np.cross(z, x), z]))


class RecoveryPrimitive:
    """The regrasp for one environment (see the module doc); ``phase`` is one of ``PHASES``.

    Args:
        control_dt: the env's control period (s).
        config: geometry, speeds and stop force.
    """

    def __init__(self, control_dt: float, config: RecoveryConfig | None = None) -> None:
        self.dt = float(control_dt)
        self.config = config or RecoveryConfig()
        self.reset()

    def reset(self) -> None:
        """Wait at home again (a new episode)."""
        self.phase = "wait"
        self.slip_class: str | None = None

    def _goals(self, obs: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """The holder's end effector and the point ``catch_depth`` beneath it, now."""
        holder_palmar = _matrix(obs["holder_ee_quat"]) @ np.array([0.0, 0.0, -1.0])
        effector = np.asarray(obs["holder_ee_pos"], dtype=float) + self.config.grasp_depth * np.array([*holder_palmar[:2], 0.0])
        return effector, effector - np.array([0.0, 0.0, self.config.catch_depth])

    def start(self, slip_class: str, obs: dict[str, np.ndarray]) -> None:
        """Start the regrasp from the helper's observation at the trigger (ignored once started)."""
        if self.phase != "wait":
            return
        wrist, quat, palm = (np.asarray(obs[k], dtype=float) for k in ("wrist_pos", "wrist_quat", "palm_pos"))
        self._offset = _matrix(quat).T @ (palm - wrist)  # the palm centre in the wrist frame
        self._goal_quat = catch_orientation(slip_class, _matrix(quat)[:, 0], obs["holder_ee_quat"], self.config.lateral_tilt)
        _, below = self._goals(obs)
        # the turn is spread over the transfer as planned at the trigger (at most the wrist's top rate)
        turn = float(np.linalg.norm(_rotvec(self._goal_quat, quat)))
        duration = float(np.linalg.norm(below - palm)) / self.config.transfer_speed
        self._turn_rate = min(MAX_WRIST_ROTATION_SPEED, turn / duration) if duration > 0 else MAX_WRIST_ROTATION_SPEED
        self._palm, self._quat = palm.copy(), quat.copy()  # the reference the wrist's target follows
        self._target = wrist.copy()  # where the velocity actions have put the wrist's target
        self.slip_class = slip_class
        self.phase = "transfer"

    def _advance(self, obs: dict[str, np.ndarray]) -> None:
        """Move the palm reference one step along its line towards this step's goal."""
        effector, below = self._goals(obs)
        goal, speed = (below, self.config.transfer_speed) if self.phase == "transfer" else (effector, self.config.approach_speed)
        gap = goal - self._palm
        distance = float(np.linalg.norm(gap))
        step = speed * self.dt
        self._palm = goal.copy() if distance <= step else self._palm + gap * (step / distance)
        rotvec = _rotvec(self._goal_quat, self._quat)
        angle = float(np.linalg.norm(rotvec))
        turn = self._turn_rate * self.dt
        self._quat = self._goal_quat.copy() if angle <= turn else _slerp(self._quat, self._goal_quat, turn / angle)
        if distance <= step and angle <= turn:
            self.phase = "approach" if self.phase == "transfer" else "close"

    def __call__(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        """The helper's action for the next step (``Box(-1, 1, (7,))``: wrist velocities, closure).

        The lines' ends follow the holder's end effector as it moves (the palm's reference
        pursues them at the phase's speed). On the stop the wrist's target is brought back onto
        the measured wrist (the hand stops where the contact holds it instead of pressing on),
        then held there while it closes.
        """
        action = np.zeros(7, dtype=np.float32)
        action[6] = -1.0
        if self.phase == "wait":
            return action
        if self.phase != "close" and float(np.asarray(obs["palm_force"]).reshape(-1)[0]) > self.config.stop_force:
            self.phase = "close"
            self._stop = np.asarray(obs["wrist_pos"], dtype=float).copy()
        if self.phase == "close":
            action[:3] = np.clip((self._stop - self._target) / (MAX_WRIST_SPEED * self.dt), -1.0, 1.0)
            self._target = self._target + action[:3] * MAX_WRIST_SPEED * self.dt
            action[6] = 2.0 * self.config.closure - 1.0
            return action
        before = self._palm - _matrix(self._quat) @ self._offset, self._quat.copy()
        self._advance(obs)
        after = self._palm - _matrix(self._quat) @ self._offset
        action[:3] = np.clip((after - before[0]) / (MAX_WRIST_SPEED * self.dt), -1.0, 1.0)
        action[3:6] = np.clip(_rotvec(self._quat, before[1]) / (MAX_WRIST_ROTATION_SPEED * self.dt), -1.0, 1.0)
        self._target = self._target + action[:3] * MAX_WRIST_SPEED * self.dt
        if self.phase == "close":  # the approach reached the end effector without a contact: stop there
            self._stop = self._target.copy()
            action[6] = 2.0 * self.config.closure - 1.0
        return action
