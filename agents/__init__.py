"""Agents for softgrasp-gym tasks (installed as ``softgrasp_gym.agents``).

- :mod:`~softgrasp_gym.agents.scripted`: the papers' approach / close / lift controller.
- :mod:`~softgrasp_gym.agents.baselines`: SlipHold baselines with SB3's ``predict``
  interface (``NoReaction``, ``MaxGrip``, ``PredictorTrigger``, ``RandomPolicy``).
- :mod:`~softgrasp_gym.agents.hyperparams`, :mod:`~softgrasp_gym.agents.training`,
  :mod:`~softgrasp_gym.agents.evaluation`: SB3 training and evaluation (``softgrasp
  train`` / ``softgrasp evaluate``; need the ``train`` extra, imported on use).
"""

from softgrasp_gym.agents.baselines import ConstantGrip, MaxGrip, NoReaction, PredictorTrigger, RandomPolicy
from softgrasp_gym.agents.scripted import ScriptedGrasp, ScriptedGraspConfig, grasp_for

__all__ = [
    "ConstantGrip",
    "MaxGrip",
    "NoReaction",
    "PredictorTrigger",
    "RandomPolicy",
    "ScriptedGrasp",
    "ScriptedGraspConfig",
    "grasp_for",
]
