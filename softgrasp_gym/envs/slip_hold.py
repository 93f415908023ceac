"""``softgrasp/SlipHold-v0`` to ``-v4`` as Gymnasium envs (the task: :mod:`softgrasp_gym.tasks.slip_hold`)."""

from softgrasp_gym.envs.adapter import SoftGraspEnv
from softgrasp_gym.tasks.slip_hold import SlipHold
from softgrasp_gym.tasks.slip_hold_v2 import SlipHoldV2, SlipHoldV4


class SlipHoldEnv(SoftGraspEnv):
    __doc__ = SlipHold.__doc__
    task_class = SlipHold


class SlipHoldV2Env(SoftGraspEnv):
    __doc__ = SlipHoldV2.__doc__
    task_class = SlipHoldV2


class SlipHoldV4Env(SoftGraspEnv):
    __doc__ = SlipHoldV4.__doc__
    task_class = SlipHoldV4
