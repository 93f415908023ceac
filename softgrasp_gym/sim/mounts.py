"""Runtime side of the mounts: place a wrist at reset, follow a wrist-pose target.

Both mounts give tasks the same interface, a wrist-pose target (``set_target``) that the
physics follows as a Cartesian impedance:

* :class:`FloatingWrist`: the target is the mocap body the wrist is welded to; the weld's
  soft constraint does the rest inside ``mj_step``.
* :class:`ArmWrist`: a Cartesian impedance realised through the joint impedance. Once per
  control step (70 Hz) the wrist's pose error ``e`` becomes the wrench ``F = K_c e``
  (``ArmMount.cartesian_stiffness``) and the joint references ``q_ref = q + K_q^-1 J^T F``
  (plus a posture torque towards the home posture, projected to exert no wrench at the
  wrist), so that the joint springs ``K_q``
  push with exactly ``tau = J^T F``; the target's twist ``v`` becomes the velocity
  reference ``qdot_ref = qdot + D_q^-1 J^T D_c (v - J qdot)``, so that the joint dampers
  ``D_q`` push with ``J^T D_c (v - xdot)``: a Cartesian damper ``D_c``
  (``ArmMount.cartesian_damping``) about the moving target. Between two updates the joint
  springs and dampers act at their own (higher) gains, which keeps the loop stable.
  The defaults match the floating wrist's measured stiffness (2.1 kN/m, 42 N m/rad with
  the SoftHand), so the same actions press and comply alike on both mounts: with the
  joints' own stiffness instead (``J^+ e`` references, 4-18 kN/m) the thumb pressed the
  table with 150 N where the floating wrist presses 30 N, and top grasps failed in 5 of 10
  seeds.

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


class ArmWrist:
    """A wrist on an arm's flange, driven through differential IK and joint impedance."""

    def __init__(self, model: mujoco.MjModel, blueprint: MountBlueprint, settings: IKSettings | None = None) -> None:
        arm = blueprint.arm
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
        self.set_joint_reference(data, q, np.zeros_like(q))
        self._target = self._previous = (np.asarray(pos, dtype=float).copy(), np.asarray(quat, dtype=float).copy())

    # -- wrist-pose interface ---------------------------------------------------------------
    def target(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        return self._target[0].copy(), self._target[1].copy()

    def set_target(self, data: mujoco.MjData, pos: np.ndarray, quat: np.ndarray) -> None:
        self._target = (np.asarray(pos, dtype=float).copy(), np.asarray(quat, dtype=float).copy())

    def update(self, model: mujoco.MjModel, data: mujoco.MjData, dt: float) -> None:
        """Joint references for the current target; call once per control step, before stepping."""
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        q = data.qpos[self.qpos_adr]
        pos, quat = self._target
        jac = self.ik.jacobian(data)
        error = pose_error(data.xpos[self.body], data.xquat[self.body], pos, quat)
        pinv = self.ik.pseudo_inverse(jac)
        joint_stiffness = model.actuator_gainprm[self.position_actuators, 0]
        # posture torque projected so that it exerts no wrench at the wrist: (I - J^T J^+T)
        posture = NULL_STIFFNESS * (self.ik.home - q)
        posture -= jac.T @ (pinv.T @ posture)
        dq = self.ik.limit((jac.T @ (self.cartesian_stiffness * error) + posture) / joint_stiffness)
        twist = np.concatenate([(pos - self._previous[0]) / dt, quat_rate(quat, self._previous[1], dt)])
        self._previous = (pos, quat)
        qdot = data.qvel[self.dof_adr]
        # the joint dampers push with exactly J^T D_c (v - xdot) at the sampled state
        joint_damping = model.actuator_gainprm[self.velocity_actuators, 0]
        wrench = self.cartesian_damping * (twist - jac @ qdot)
        qdot_ref = qdot + (jac.T @ wrench) / np.maximum(joint_damping, 1e-9)
        excess = float(np.max(np.abs(qdot_ref) / self.max_velocity))
        if excess > 1.0:
            qdot_ref /= excess
        self.set_joint_reference(data, self.ik.clip(q + dq), qdot_ref)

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
