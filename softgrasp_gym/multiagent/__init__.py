"""PettingZoo environments of the suite (the ``multiagent`` extra: ``pip install 'softgrasp-gym[multiagent]'``).

| module | agents | task |
|---|---|---|
| :mod:`~softgrasp_gym.multiagent.dual_arm_recovery_v0` | ``holder``, ``helper`` | a second arm catches an object slipping out of the first hand (Averta et al. 2021; :mod:`softgrasp_gym.tasks.dual_arm_recovery`) |
| :mod:`~softgrasp_gym.multiagent.dual_arm_recovery_v1` | ``holder``, ``helper`` | the same on physics v2, the compliant pads (``softgrasp/DualArmRecovery-v1``) |

Each module follows PettingZoo's layout: ``parallel_env(**options)`` (a ``ParallelEnv``),
``env(**options)`` (an ``AECEnv`` in PettingZoo's order-enforcing wrapper) and
``raw_env(**options)``. :data:`ENVS` lists them (name -> module): the registry that
:mod:`softgrasp_gym.testing` runs PettingZoo's checks over. Training both agents with
Stable-Baselines3: :mod:`softgrasp_gym.agents.multiagent_training`.
"""

try:
    import pettingzoo  # noqa: F401
except ImportError as error:  # pragma: no cover - depends on the install
    raise ImportError("softgrasp_gym.multiagent needs PettingZoo: pip install 'softgrasp-gym[multiagent]'") from error

from softgrasp_gym.multiagent import dual_arm_recovery_v0, dual_arm_recovery_v1

#: name -> module, every PettingZoo env of the suite
ENVS = {module.NAME: module for module in (dual_arm_recovery_v0, dual_arm_recovery_v1)}

__all__ = ["ENVS", "dual_arm_recovery_v0", "dual_arm_recovery_v1"]
