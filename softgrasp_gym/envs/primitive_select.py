"""``softgrasp/PrimitiveSelect-v0`` as a Gymnasium env (the task: :mod:`softgrasp_gym.tasks.primitive_select`)."""

from softgrasp_gym.envs.adapter import SoftGraspEnv
from softgrasp_gym.tasks.primitive_select import PrimitiveSelect


class PrimitiveSelectEnv(SoftGraspEnv):
    __doc__ = PrimitiveSelect.__doc__
    task_class = PrimitiveSelect
