"""``softgrasp/GraspPose-v0`` as a Gymnasium env (the task: :mod:`softgrasp_gym.tasks.grasp_pose`)."""

from softgrasp_gym.envs.adapter import SoftGraspEnv
from softgrasp_gym.tasks.grasp_pose import GraspPose


class GraspPoseEnv(SoftGraspEnv):
    __doc__ = GraspPose.__doc__
    task_class = GraspPose
