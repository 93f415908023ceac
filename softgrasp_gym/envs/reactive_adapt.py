"""``softgrasp/ReactiveAdapt-v0`` and ``ReactiveAdaptContinuous-v0`` as Gymnasium envs (the
tasks: :mod:`softgrasp_gym.tasks.reactive_adapt`)."""

from softgrasp_gym.envs.adapter import SoftGraspEnv
from softgrasp_gym.tasks.reactive_adapt import ReactiveAdapt, ReactiveAdaptContinuous


class ReactiveAdaptEnv(SoftGraspEnv):
    __doc__ = ReactiveAdapt.__doc__
    task_class = ReactiveAdapt


class ReactiveAdaptContinuousEnv(SoftGraspEnv):
    __doc__ = ReactiveAdaptContinuous.__doc__
    task_class = ReactiveAdaptContinuous
