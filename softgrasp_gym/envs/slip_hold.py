"""``softgrasp/SlipHold-v0`` as a Gymnasium env (the task: :mod:`softgrasp_gym.tasks.slip_hold`)."""

from softgrasp_gym.envs.adapter import SoftGraspEnv
from softgrasp_gym.tasks.slip_hold import SlipHold


class SlipHoldEnv(SoftGraspEnv):
    __doc__ = SlipHold.__doc__
    task_class = SlipHold
