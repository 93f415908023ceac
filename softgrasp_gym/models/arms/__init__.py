"""Registry of simulated arms. Adding an arm: one module here plus one line in ``ARMS``."""

from __future__ import annotations

from softgrasp_gym.models.arms.base import Arm, ArmBlueprint, JointImpedance, set_impedance
from softgrasp_gym.models.arms.panda import IMPEDANCE_PRESETS, Panda, PandaSpec

ARMS: dict[str, type] = {
    "panda": Panda,
}

__all__ = ["ARMS", "IMPEDANCE_PRESETS", "Arm", "ArmBlueprint", "JointImpedance", "Panda", "PandaSpec", "set_impedance"]
