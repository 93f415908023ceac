"""Runtime side of the mounts: place a wrist at reset, follow a wrist-pose target.

Both mounts give tasks the same interface, a wrist-pose target (``set_target``) that the
physics follows as a Cartesian impedance:

* :class:`FloatingWrist`: the target is the mocap body the wrist is welded to; the weld's
  soft constraint does the rest inside ``mj_step``.
* :class:`ArmWrist` with ``control="cartesian"`` (the default): a Cartesian impedance run
  at the physics rate, as Franka's own 1 kHz torque loop runs. The 70 Hz target is
  interpolated over the control period; before every physics step the wrench
  ``F = K_c e + D_c (v - xdot)`` (``ArmMount.cartesian_stiffness`` / ``cartesian_damping``,
  ``e`` the wrist's pose error, ``v`` the target's twist) and a posture torque towards the
  home posture, projected to exert no wrench at the wrist, become joint references
  ``q_ref = q + K_q^-1 (J^T F + posture)``, so that the joint springs ``K_q`` push with
  exactly that torque; the joint impedance only acts within the step (which keeps the
  integration stable) and its torque limits bound the sum. The defaults match the floating
  wrist's measured stiffness (2.1 kN/m, 42 N m/rad with the SoftHand), so the same actions
  press and comply alike on both mounts.
* :class:`ArmWrist` with ``control="joint"``: the chapter's controller. Once per control
  step, damped-least-squares IK turns the target into joint references ``q_ref = q + J^+ e``
  and ``qdot_ref = J^+ v``, which the joint impedance (preset ``K``, ``D``) tracks with
  gravity compensation. Its stiffness is the joints' (4-18 kN/m with the ``tracking``
  preset): with it the SoftHand's thumb presses the table with 150 N where the floating
  wrist presses 30 N, and the scripted top grasp holds the cylinder in fewer seeds.
  Updating ``"cartesian"`` references only at 70 Hz would be as stiff between updates:
  measured, 4 of 10 top grasps.

The IK lives here, beside the floating weld, because it is the arm's Cartesian impedance:
labels, scenarios and tasks read one wrist target and one wrist pose whatever the mount.
"""

from __future__ import annotations

import mujoco
import numpy as np

from softgrasp_gym.models.mounts import MountBlueprint
from softgrasp_gym.sim.ik import DifferentialIK, IKSettings, pose_error, quat_rate

PLACE_TOLERANCE = (1e-4, 1e-3)  # m, rad: a placement the IK cannot reach closer is an error
PLACE_ITERATIONS = 300
NULL_STIFFNESS = 5.0  # N m/rad: the redundant joint motion is pulled towards the home posture


class FloatingWrist:
    """A free wrist welded to a mocap target."""

    def __init__(self, model: mujoco.MjModel, blueprint: MountBlueprint) -> None:
        body = model.body(blueprint.wrist_body)
        self.body = body.id
        self.qpos_adr = int(model.jnt_qposadr[body.jntadr[0]])
        self.mocap = int(model.body_mocapid[model.body(blueprint.target_body).id])

    def place(self, model: mujoco.MjModel, data: mujoco.MjData, pos: np.ndarray, quat: np.ndarray) -> None:
        """Put the wrist and its target at a pose (qpos only; the caller runs the physics)."""
        data.qpos[self.qpos_adr : self.qpos_adr + 3] = pos
        data.qpos[self.qpos_adr + 3 : self.qpos_adr + 7] = quat
        self.set_target(data, pos, quat)

    def target(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        return data.mocap_pos[self.mocap].copy(), data.mocap_quat[self.mocap].copy()

    def set_target(self, data: mujoco.MjData, pos: np.ndarray, quat: np.ndarray) -> None:
        data.mocap_pos[self.mocap] = pos
        data.mocap_quat[self.mocap] = quat

    def update(self, model: mujoco.MjModel, data: mujoco.MjData, dt: float) -> None:
        """Nothing to do: the weld follows the mocap target inside ``mj_step``."""

    def substep(self, model: mujoco.MjModel, data: mujoco.MjData, n_substeps: int) -> None:
        """Nothing to do (see :meth:`update`)."""


class ArmWrist:
    """A wrist on an arm's flange, driven through differential IK and joint impedance."""

    def __init__(self, model: mujoco.MjModel, blueprint: MountBlueprint, settings: IKSettings | None = None) -> None:
        arm = blueprint.arm
        self.control = blueprint.control
        self.cartesian_stiffness = np.repeat(np.asarray(blueprint.cartesian_stiffness, dtype=float), 3)
        self.cartesian_damping = np.repeat(np.asarray(blueprint.cartesian_damping, dtype=float), 3)
        joints = [model.joint(name) for name in arm.joints]
        self.qpos_adr = np.array([int(j.qposadr[0]) for j in joints])
        self.dof_adr = np.array([int(j.dofadr[0]) for j in joints])
        self.position_actuators = np.array([model.actuator(n).id for n in arm.position_actuators])
        self.velocity_actuators = np.array([model.actuator(n).id for n in arm.velocity_actuators])
        self.max_velocity = np.asarray(arm.max_velocity)
        self.ranges = np.array([j.range for j in joints], dtype=np.float64)
        self.body = model.body(blueprint.wrist_body).id
        self.ik = DifferentialIK(model, self.body, self.dof_adr, self.ranges, np.asarray(arm.home), settings)
        self._target = (np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]))
        self._previous = self._target
        self._joint_command: tuple[np.ndarray, np.ndarray] | None = None

    # -- reset ----------------------------------------------------------------------------
    def place(self, model: mujoco.MjModel, data: mujoco.MjData, pos: np.ndarray, quat: np.ndarray) -> None:
        """Solve the IK for a wrist pose from the home posture and hold it there.

        Raises:
            ValueError: if the pose is out of the arm's reach (closer than 0.1 mm / 1 mrad
                cannot be reached within the joint ranges).
        """
        q = self.ik.home.copy()
        error = np.full(6, np.inf)
        for _ in range(PLACE_ITERATIONS):
            data.qpos[self.qpos_adr] = q
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            error = pose_error(data.xpos[self.body], data.xquat[self.body], pos, quat)
            if np.linalg.norm(error[:3]) < PLACE_TOLERANCE[0] and np.linalg.norm(error[3:]) < PLACE_TOLERANCE[1]:
                break
            dq, _ = self.ik.step(q, self.ik.jacobian(data), error)
            q = self.ik.clip(q + dq)
        else:
            raise ValueError(
                f"wrist pose {np.round(pos, 4).tolist()} {np.round(quat, 4).tolist()} is out of the arm's "
                f"reach (IK error {np.linalg.norm(error[:3]) * 1000:.1f} mm, "
                f"{np.degrees(np.linalg.norm(error[3:])):.2f} deg)"
            )
        data.qpos[self.qpos_adr] = q
        data.qvel[self.dof_adr] = 0.0
        self._joint_command = None
        self.set_joint_reference(data, q, np.zeros_like(q))
        self._target = self._previous = (np.asarray(pos, dtype=float).copy(), np.asarray(quat, dtype=float).copy())

    # -- wrist-pose interface ---------------------------------------------------------------
    def target(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        return self._target[0].copy(), self._target[1].copy()

    def set_target(self, data: mujoco.MjData, pos: np.ndarray, quat: np.ndarray) -> None:
        """Follow a wrist pose (ends a :meth:`command_joints` hold)."""
        self._target = (np.asarray(pos, dtype=float).copy(), np.asarray(quat, dtype=float).copy())
        self._joint_command = None

    def command_joints(self, q: np.ndarray, qdot: np.ndarray | None = None) -> None:
        """Hold joint references (rad, rad/s; ``q`` clipped inside the ranges) instead of a
        wrist target, until the next :meth:`set_target` (e.g. a second arm at its home pose)."""
        q = self.ik.clip(np.asarray(q, dtype=float))
        self._joint_command = (q, np.zeros_like(q) if qdot is None else np.asarray(qdot, dtype=float))

    def update(self, model: mujoco.MjModel, data: mujoco.MjData, dt: float) -> None:
        """Start a control period towards the current target; call before its substeps.

        ``"joint"`` control sets this period's joint references here; ``"cartesian"``
        control only records the target's motion and the posture projector, and sets the
        references at every substep (:meth:`substep`).
        """
        if self._joint_command is not None:
            self.set_joint_reference(data, *self._joint_command)
            return
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        q = data.qpos[self.qpos_adr]
        pos, quat = self._target
        jac = self.ik.jacobian(data)
        self._start = self._previous
        self._twist = np.concatenate([(pos - self._previous[0]) / dt, quat_rate(quat, self._previous[1], dt)])
        self._previous = (pos, quat)
        if self.control == "joint":
            error = pose_error(data.xpos[self.body], data.xquat[self.body], pos, quat)
            dq, pinv = self.ik.step(q, jac, error)
            qdot = pinv @ self._twist
            excess = float(np.max(np.abs(qdot) / self.max_velocity))
            if excess > 1.0:
                qdot /= excess
            self.set_joint_reference(data, q + dq, qdot)
        else:
            # what stays fixed over the period's substeps: the Jacobian (fresh kinematics),
            # the posture torque projected by (I - J^T J^+T) so it exerts no wrench at the
            # wrist, the joint stiffness, and the target's rotation as an axis and an angle
            pinv = self.ik.pseudo_inverse(jac)
            posture = NULL_STIFFNESS * (self.ik.home - q)
            self._posture = posture - jac.T @ (pinv.T @ posture)
            self._jac = jac.copy()
            self._joint_stiffness = model.actuator_gainprm[self.position_actuators, 0].copy()
            rotvec = self._twist[3:] * dt
            angle = float(np.linalg.norm(rotvec))
            self._rotation = (rotvec / angle if angle > 1e-12 else np.array([1.0, 0.0, 0.0]), angle)
            self._substep = 0

    def substep(self, model: mujoco.MjModel, data: mujoco.MjData, n_substeps: int) -> None:
        """``"cartesian"`` control: the impedance law for the next physics step.

        The target moves linearly through the control period. The joint references are set
        so that the joint springs push with ``tau = J^T (K_c e + D_c (v - xdot)) + posture``
        at this state (wrist pose of the latest step, one substep old; the Jacobian and the
        posture torque of the period's start); the joint dampers only resist the change of
        speed within the substep.
        """
        if self.control != "cartesian" or self._joint_command is not None:
            return
        self._substep += 1
        fraction = self._substep / n_substeps
        (start_pos, start_quat), (pos, _) = self._start, self._previous
        axis, angle = self._rotation
        delta, target_quat = np.empty(4), np.empty(4)
        mujoco.mju_axisAngle2Quat(delta, axis, fraction * angle)
        mujoco.mju_mulQuat(target_quat, delta, start_quat)
        error = pose_error(data.xpos[self.body], data.xquat[self.body], start_pos + fraction * (pos - start_pos), target_quat)
        q = data.qpos[self.qpos_adr]
        qdot = data.qvel[self.dof_adr]
        jac = self._jac
        wrench = self.cartesian_stiffness * error + self.cartesian_damping * (self._twist - jac @ qdot)
        torque = jac.T @ wrench + self._posture
        data.ctrl[self.position_actuators] = self.ik.clip(q + torque / self._joint_stiffness)
        data.ctrl[self.velocity_actuators] = qdot

    # -- joint interface --------------------------------------------------------------------
    def joint_state(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """Joint angles (rad) and speeds (rad/s), base to tip."""
        return data.qpos[self.qpos_adr].copy(), data.qvel[self.dof_adr].copy()

    def set_joint_reference(self, data: mujoco.MjData, q: np.ndarray, qdot: np.ndarray) -> None:
        """Command the joint impedance directly (``q`` clipped inside the joint ranges)."""
        data.ctrl[self.position_actuators] = self.ik.clip(np.asarray(q, dtype=float))
        data.ctrl[self.velocity_actuators] = qdot

    def joint_reference(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        return data.ctrl[self.position_actuators].copy(), data.ctrl[self.velocity_actuators].copy()


def make_wrist(model: mujoco.MjModel, blueprint: MountBlueprint) -> FloatingWrist | ArmWrist:
    """The runtime controller of a built mount."""
    return FloatingWrist(model, blueprint) if blueprint.kind == "floating" else ArmWrist(model, blueprint)
