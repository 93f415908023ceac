"""Agents for softgrasp-gym tasks (installed as ``softgrasp_gym.agents``).

- :class:`ScriptedGrasp` (from :mod:`softgrasp_gym.controllers`): the papers' approach /
  close / lift controller, usable as a GraspLift policy.
- :mod:`~softgrasp_gym.agents.baselines`: SlipHold baselines with SB3's ``predict``
  interface (``NoReaction``, ``MaxGrip``, ``FragileFlagRule``, ``PredictorTrigger``,
  ``RandomPolicy``; privileged ceilings ``DisturbanceReaction``, ``SlipOnsetReaction``).
- :mod:`~softgrasp_gym.agents.hyperparams`, :mod:`~softgrasp_gym.agents.training`,
  :mod:`~softgrasp_gym.agents.evaluation`: SB3 training and evaluation (``softgrasp
  train`` / ``softgrasp evaluate``; need the ``train`` extra, imported on use).
"""

from softgrasp_gym.agents.baselines import (
    ConstantGrip,
    DisturbanceReaction,
    FragileFlagRule,
    MaxGrip,
    NoReaction,
    PredictorTrigger,
    RandomPolicy,
    SlipOnsetReaction,
)
from softgrasp_gym.controllers.scripted import ScriptedGrasp, ScriptedGraspConfig, grasp_for

__all__ = [
    "ConstantGrip",
    "DisturbanceReaction",
    "FragileFlagRule",
    "MaxGrip",
    "NoReaction",
    "PredictorTrigger",
    "RandomPolicy",
    "ScriptedGrasp",
    "ScriptedGraspConfig",
    "SlipOnsetReaction",
    "grasp_for",
]
