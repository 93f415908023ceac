"""``softgrasp/SlipHold-v0``/``-v1``/``-v2``/``-v3`` as Gymnasium envs (the task: :mod:`softgrasp_gym.tasks.slip_hold`)."""

from softgrasp_gym.envs.adapter import SoftGraspEnv
from softgrasp_gym.tasks.slip_hold import SlipHold
from softgrasp_gym.tasks.slip_hold_v2 import SlipHoldV2


class SlipHoldEnv(SoftGraspEnv):
    __doc__ = SlipHold.__doc__
    task_class = SlipHold


class SlipHoldV2Env(SoftGraspEnv):
    __doc__ = SlipHoldV2.__doc__
    task_class = SlipHoldV2
