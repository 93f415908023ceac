"""Tasks: observation, reward terms, termination and episode start, with no Gymnasium env
code (dm_control's ``Task``); :mod:`softgrasp_gym.envs` adapts them to Gymnasium."""

from softgrasp_gym.tasks.base import Task
from softgrasp_gym.tasks.grasp_lift import GraspLift
from softgrasp_gym.tasks.options import TaskOptions
from softgrasp_gym.tasks.slip_hold import SlipHold

__all__ = ["GraspLift", "SlipHold", "Task", "TaskOptions"]
