"""Task registry: one explicit list, one entry per versioned id (old versions stay frozen)."""

from __future__ import annotations

import gymnasium as gym

#: (id, entry point, max_episode_steps)
TASKS: tuple[tuple[str, str, int], ...] = (
    ("softgrasp/GraspLift-v0", "softgrasp_gym.envs.grasp_lift:GraspLiftEnv", 700),
    ("softgrasp/SlipHold-v0", "softgrasp_gym.envs.slip_hold:SlipHoldEnv", 400),
    ("softgrasp/GraspLift-v1", "softgrasp_gym.envs.grasp_lift:GraspLiftEnv", 700),
    ("softgrasp/SlipHold-v1", "softgrasp_gym.envs.slip_hold:SlipHoldEnv", 400),
    ("softgrasp/SlipHold-v2", "softgrasp_gym.envs.slip_hold:SlipHoldV2Env", 600),
    ("softgrasp/GraspLift-v2", "softgrasp_gym.envs.grasp_lift:GraspLiftEnv", 700),
    ("softgrasp/SlipHold-v3", "softgrasp_gym.envs.slip_hold:SlipHoldV2Env", 600),
    ("softgrasp/DualArmRecovery-v0", "softgrasp_gym.envs.dual_arm_recovery:DualArmRecoveryEnv", 800),
    ("softgrasp/DualArmRecovery-v1", "softgrasp_gym.envs.dual_arm_recovery:DualArmRecoveryEnv", 800),
    ("softgrasp/GraspPose-v0", "softgrasp_gym.envs.grasp_pose:GraspPoseEnv", 840),
    ("softgrasp/PrimitiveSelect-v0", "softgrasp_gym.envs.primitive_select:PrimitiveSelectEnv", 1400),
    ("softgrasp/ReactiveAdapt-v0", "softgrasp_gym.envs.reactive_adapt:ReactiveAdaptEnv", 1100),
    ("softgrasp/ReactiveAdaptContinuous-v0", "softgrasp_gym.envs.reactive_adapt:ReactiveAdaptContinuousEnv", 1100),
    ("softgrasp/PrimitiveSelect-v1", "softgrasp_gym.envs.primitive_select:PrimitiveSelectEnv", 1400),
    ("softgrasp/ReactiveAdapt-v1", "softgrasp_gym.envs.reactive_adapt:ReactiveAdaptEnv", 1100),
    ("softgrasp/ReactiveAdaptContinuous-v1", "softgrasp_gym.envs.reactive_adapt:ReactiveAdaptContinuousEnv", 1100),
    ("softgrasp/GraspLift-v3", "softgrasp_gym.envs.grasp_lift:GraspLiftEnv", 700),
    ("softgrasp/SlipHold-v4", "softgrasp_gym.envs.slip_hold:SlipHoldV4Env", 600),
)

#: Registration keyword arguments: the physics version each id is pinned to
#: (:mod:`softgrasp_gym.physics.versions`); ids not listed run the options' default, ``"v0"``.
KWARGS: dict[str, dict] = {
    "softgrasp/GraspLift-v0": {"physics": "v0"},
    "softgrasp/SlipHold-v0": {"physics": "v0"},
    "softgrasp/GraspLift-v1": {"physics": "v1"},
    "softgrasp/SlipHold-v1": {"physics": "v1"},
    "softgrasp/SlipHold-v2": {"physics": "v1"},
    "softgrasp/GraspLift-v2": {"physics": "v2"},
    "softgrasp/SlipHold-v3": {"physics": "v2"},  # SlipHold-v2's task on the compliant pads
    "softgrasp/DualArmRecovery-v0": {"physics": "v1"},
    "softgrasp/DualArmRecovery-v1": {"physics": "v2"},  # DualArmRecovery-v0's task on the compliant pads
    "softgrasp/PrimitiveSelect-v0": {"physics": "v0"},
    "softgrasp/PrimitiveSelect-v1": {"physics": "v2"},  # the v0 tasks on the compliant pads
    "softgrasp/ReactiveAdapt-v0": {"physics": "v0"},
    "softgrasp/ReactiveAdapt-v1": {"physics": "v2"},
    "softgrasp/ReactiveAdaptContinuous-v0": {"physics": "v0"},
    "softgrasp/ReactiveAdaptContinuous-v1": {"physics": "v2"},
    "softgrasp/GraspLift-v3": {"physics": "v3"},  # GraspLift-v2's model, solved faster (the datasets' physics v3)
    "softgrasp/SlipHold-v4": {"physics": "v2"},  # SlipHold-v3 with disturbances some grip holds through
}


def register() -> None:
    """Register every task with Gymnasium (idempotent)."""
    for env_id, entry_point, steps in TASKS:
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry_point, max_episode_steps=steps, kwargs=KWARGS.get(env_id, {}))


def task_ids() -> tuple[str, ...]:
    return tuple(env_id for env_id, _, _ in TASKS)
