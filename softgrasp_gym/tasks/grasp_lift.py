"""``softgrasp/GraspLift-v0``: approach, grasp, lift and hold an object by feel."""

from __future__ import annotations

from typing import Any

import numpy as np

from softgrasp_gym.controllers.scripted import APPROACH_DIRECTIONS, APPROACH_HEIGHT
from softgrasp_gym.models.objects import OBJECTS
from softgrasp_gym.sim.scalar import norm
from softgrasp_gym.tasks import rewards
from softgrasp_gym.tasks.base import Task

LIFT_TARGET = 0.10  # m above the resting height
HOLD_DURATION = 3.0  # s at the target height
START_XY_NOISE = 0.002  # m, uniform, on the start position across the approach direction
START_YAW_NOISE = 0.15  # rad, uniform, on the object's yaw


class GraspLift(Task):
    """Grasp an object on a table with a soft hand, lift it 10 cm and hold it for 3 s.

    The hand starts 6 cm from the object in the chosen grasp orientation (``grasp="top"``:
    palm down; ``"lateral"``: palm vertical), offset by up to 2 mm across the approach (in a
    lateral grasp of a round object the opposed thumb already rests on its side); the
    object's yaw is drawn within +-0.15 rad. The simulation settles for 0.3 s before the
    first sample. A failure scenario (``scenario=``) and the slip vibration of sliding
    contacts apply per episode. The policy only feels the object through the IMU glove,
    the closure encoder and the motor effort unless ``privileged=True``. The wrist is
    carried by ``mount="floating"`` (a weld to a mocap target, the default) or an arm
    (``mount="panda"``: a 7-DoF Panda-like arm beside the table, joint impedance driven by
    differential IK); the same actions move the wrist on both.

    Action space:
        ``Box(-1, 1, (7,), float32)``: wrist linear velocity (3, world frame, 1 = 0.25 m/s),
        wrist angular velocity (3, world frame rotation vector rate, 1 = 1.5 rad/s), and the
        synergy closure reference (``-1`` open, ``+1`` fully closed). Values outside
        ``[-1, 1]`` are clipped; NaN, inf or a wrong shape raise ``ValueError``. The wrist
        follows an impedance target that moves at that bounded speed and never leads the
        wrist by more than 3 cm (on an arm: joint references from the IK at 70 Hz).

    Observation space (``Dict``):
        ``imu``: ``(imu_window, n_imu, 6)`` float32, the last samples of every IMU,
        ``[ax, ay, az]`` in m/s^2 (proper acceleration, sensor frame) and ``[gx, gy, gz]``
        in rad/s, oldest first, at 70 Hz; ``n_imu`` = 16 (``arapi16``) or 17 (``averta17``).
        ``closure``: encoder in [0, 1]. ``effort``: motor force / maximum, in [0, 1].
        ``wrist_pos`` (m, world) and ``wrist_quat`` (wxyz). With ``privileged=True`` also
        ``object_pos`` and ``object_quat``.

    Reward (sum of the terms in ``info["reward_terms"]``, see ``envs/rewards.py``):
        ``reach`` (<= 0.1, palm-to-object distance), ``contact`` (<= 0.2, share of hand parts
        touching), ``lift`` (<= 1, height gain / 10 cm), ``hold`` (1 per step held at the
        target), ``success`` (+50 once), ``drop`` (-20 once), ``control`` (-0.01 |a|^2).

    Termination:
        ``terminated`` on success (held >= 10 cm above rest, touched by the hand and
        off the table, for 3 s), on a drop (a lifted object back on the table or no longer
        touched) and when the object leaves the table. ``truncated`` at 700 steps (10 s,
        ``TimeLimit``) or on a physics error (``info["physics_error"]``).

    Info: ``object``, ``mass``, ``friction``, ``scenario`` and ``scenario_params``, ``time``
    (s, exact time of the latest IMU sample), ``imu_clean`` (noise-free ``(n_imu, 6)``
    sample), ``labels`` (ground truth from the simulation: ``phase``, ``slipping``,
    ``slip_onset``, ``drop_time``, ``slip_direction``, and ``action_primitive``, the
    DeepDynamicHand primitive: ``rest``, ``approach``, ``close``, ``slide``, ``flip`` or
    ``edge``, :mod:`softgrasp_gym.physics.primitive_labels`), ``reward_terms``, ``lift_height``
    (m), ``held_time`` (s), ``max_slip`` (mm of object motion in the palm frame since it
    was first lifted), ``dropped``, ``is_success``.

    Version history:
        v0: first release (MuJoCo 4.0, 70 Hz control, 7 substeps, 20 ms contacts; unreleased
            changes before 0.1.0 stay in v0). The ``mount`` option (arms) came later without
            changing ``mount="floating"`` trajectories (bit-identical), as did
            ``labels["action_primitive"]`` (every task's trajectories bit-identical).
        v1: physics v1 (``physics="v1"``, :mod:`softgrasp_gym.physics.versions`): the
            SoftHand's drive resists being backdriven, the pads' friction rises with the
            sliding speed, 4 substeps without a noslip pass, the implicit integrator.
            Failures develop over time instead of letting go at once; same spaces and rewards.
        v2: physics v2 (``physics="v2"``): v1 with compliant pads, contacts a third as stiff
            (a 35 ms contact time constant instead of 20 ms); a grasp that loses its hold lets
            go over a second or more; same spaces and rewards.
        v3: physics v3 (``physics="v3"``): v2's model solved with the sparse constraint
            Jacobian and a 1e-10 solver tolerance, about 1.5x faster; the same failures
            (README, "Physics v3"); same spaces and rewards. The datasets' default.
    """

    reward_terms = ("reach", "contact", "lift", "hold", "success", "drop", "control")

    def initial_wrist(self, object_name: str, rng: np.random.Generator) -> dict[str, Any]:
        blueprint = self.sim.compiled(object_name).blueprint
        grasp = self.options.grasp
        offset, quat = blueprint.hand.approach_offsets[grasp]
        point = np.asarray(blueprint.obj.grasp_point if grasp == "top" else blueprint.obj.lateral_point)
        yaw = float(rng.uniform(-START_YAW_NOISE, START_YAW_NOISE))
        away = APPROACH_HEIGHT * -APPROACH_DIRECTIONS[grasp]
        jitter = rng.uniform(-START_XY_NOISE, START_XY_NOISE, size=3)
        jitter -= APPROACH_DIRECTIONS[grasp] * (jitter @ APPROACH_DIRECTIONS[grasp])
        wrist = point + np.asarray(offset) + away + jitter
        return {
            "object_yaw": yaw,
            "wrist_pos": wrist,
            "wrist_quat": np.asarray(quat, dtype=float),
        }

    def start(self, rng: np.random.Generator) -> None:
        self._rest_height = float(self.sim.object_pose()[0][2])
        self._held_steps = 0
        self._lifted = False
        self._lift_reference: np.ndarray | None = None
        self._max_slip = 0.0
        self._success = False
        # palm-to-object distance: to the centre of the object's bounding height
        self._centre_offset = np.array([0.0, 0.0, 0.5 * OBJECTS[self.sim.object_name].height])

    def evaluate(self, action: np.ndarray) -> tuple[dict[str, float], bool, dict[str, Any]]:
        obj_pos = self.sim.object_position()
        palm_pos = self.sim.palm_position()
        touching, on_table = self.sim.contacts()
        touched = bool(touching.any())
        gain = float(obj_pos[2] - self._rest_height)
        grasped = touched and not on_table
        at_target = grasped and gain >= LIFT_TARGET
        self._held_steps = self._held_steps + 1 if at_target else 0
        if grasped and gain > 0.02:
            in_palm = self.sim.object_in_palm()
            if self._lift_reference is None:
                self._lift_reference = in_palm
            self._max_slip = max(self._max_slip, norm(in_palm - self._lift_reference))
        dropped = self._lifted and (on_table or not touched)
        self._lifted = self._lifted or at_target
        done = self._held_steps * self.control_dt >= HOLD_DURATION - 1e-9
        self._success = self._success or done
        left_table = obj_pos[2] < -0.05
        terms = {
            "reach": rewards.reach(norm(palm_pos - (obj_pos + self._centre_offset))),
            "contact": rewards.contact(int(touching.sum()), touching.size),
            "lift": rewards.lift(gain, LIFT_TARGET),
            "hold": rewards.hold(at_target),
            "success": rewards.success(done),
            "drop": rewards.drop(dropped),
            "control": rewards.control_cost(action),
        }
        info = {
            "lift_height": gain,
            "held_time": self._held_steps * self.control_dt,
            "max_slip": 1000.0 * self._max_slip,
            "is_success": self._success,
            "dropped": bool(dropped),
        }
        return terms, bool(done or dropped or left_table), info
