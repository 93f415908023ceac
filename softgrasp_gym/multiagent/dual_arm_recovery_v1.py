"""``dual_arm_recovery_v1``: :mod:`~softgrasp_gym.multiagent.dual_arm_recovery_v0` on physics v2
(the compliant pads), the PettingZoo counterpart of ``softgrasp/DualArmRecovery-v1``::

    from softgrasp_gym.multiagent import dual_arm_recovery_v1

    env = dual_arm_recovery_v1.parallel_env()   # ParallelEnv; env() / raw_env(): the AEC API

Agents, spaces, rewards, options and errors are v0's (its module doc); only the physics
default differs (:data:`DEFAULTS`, the Gymnasium id's registered keyword arguments), and an
explicit ``physics=`` option still wins. With the holder's action ``HOLDER_PROTOCOL`` the
episode is ``softgrasp/DualArmRecovery-v1``'s for the same seed, step for step.
"""

from __future__ import annotations

from typing import Any

from pettingzoo.utils import wrappers

from softgrasp_gym.envs import KWARGS
from softgrasp_gym.multiagent import dual_arm_recovery_v0

NAME = "dual_arm_recovery_v1"
METADATA = {**dual_arm_recovery_v0.METADATA, "name": NAME}
DEFAULTS = KWARGS["softgrasp/DualArmRecovery-v1"]  # the Gymnasium id's registered keyword arguments


class DualArmRecoveryParallelEnv(dual_arm_recovery_v0.DualArmRecoveryParallelEnv):
    """v0's parallel API on physics v2."""

    metadata = METADATA

    def __init__(self, render_mode: str | None = None, max_cycles: int | None = None, **options: Any) -> None:
        super().__init__(render_mode=render_mode, max_cycles=max_cycles, **{**DEFAULTS, **options})


class DualArmRecoveryAECEnv(dual_arm_recovery_v0.DualArmRecoveryAECEnv):
    """v0's AEC API on physics v2."""

    metadata = METADATA

    def __init__(self, render_mode: str | None = None, max_cycles: int | None = None, **options: Any) -> None:
        super().__init__(render_mode=render_mode, max_cycles=max_cycles, **{**DEFAULTS, **options})


def parallel_env(render_mode: str | None = None, max_cycles: int | None = None, **options: Any) -> DualArmRecoveryParallelEnv:
    """The parallel env (options: the Gymnasium env's ``gym.make`` keyword arguments)."""
    return DualArmRecoveryParallelEnv(render_mode=render_mode, max_cycles=max_cycles, **options)


def raw_env(render_mode: str | None = None, max_cycles: int | None = None, **options: Any) -> DualArmRecoveryAECEnv:
    """The AEC env without PettingZoo's order-enforcing wrapper."""
    return DualArmRecoveryAECEnv(render_mode=render_mode, max_cycles=max_cycles, **options)


def env(render_mode: str | None = None, max_cycles: int | None = None, **options: Any):
    """The AEC env, wrapped in PettingZoo's ``OrderEnforcingWrapper`` (reset before step)."""
    return wrappers.OrderEnforcingWrapper(raw_env(render_mode=render_mode, max_cycles=max_cycles, **options))
