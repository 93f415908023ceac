"""``softgrasp/GraspLift-v0`` as a Gymnasium env (the task: :mod:`softgrasp_gym.tasks.grasp_lift`)."""

from softgrasp_gym.envs.adapter import SoftGraspEnv
from softgrasp_gym.tasks.grasp_lift import GraspLift


class GraspLiftEnv(SoftGraspEnv):
    __doc__ = GraspLift.__doc__
    task_class = GraspLift
