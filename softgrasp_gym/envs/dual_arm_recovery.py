"""``softgrasp/DualArmRecovery-v0`` and ``-v1`` as a Gymnasium env, the helper arm the agent (the task:
:mod:`softgrasp_gym.tasks.dual_arm_recovery`; both arms as agents: :mod:`softgrasp_gym.multiagent`)."""

from softgrasp_gym.envs.adapter import SoftGraspEnv
from softgrasp_gym.tasks.dual_arm_recovery import DualArmRecovery


class DualArmRecoveryEnv(SoftGraspEnv):
    __doc__ = DualArmRecovery.__doc__
    task_class = DualArmRecovery
