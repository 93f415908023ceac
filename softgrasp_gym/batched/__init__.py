"""Batched physics on MuJoCo Warp (the ``warp`` extra): N copies of a task stepped as one batch.

``BatchedGraspLift(num_envs, object=..., device=...)`` is a ``gymnasium.vector.VectorEnv``
for ``softgrasp/GraspLift-v0`` (:mod:`softgrasp_gym.batched.grasp_lift` says what it
changes); :func:`~softgrasp_gym.batched.model.warp_model` puts any of the suite's compiled
models on MuJoCo Warp. Warp runs on an NVIDIA GPU or, slowly, on the CPU (``device="cpu"``:
what the tests use); kernels compile on first use (about 35 s per model on 2 CPU cores) and
are cached in ``~/.cache/warp``.

SlipHold-v0 has no batched variant: its reset runs the scripted hand-over and its
scenarios (hung mass, pull, weak closure) are Python forces and model edits per episode.
"""

from softgrasp_gym.batched.grasp_lift import BatchedGraspLift
from softgrasp_gym.batched.model import UnsupportedModelError, warp_model

__all__ = ["BatchedGraspLift", "UnsupportedModelError", "warp_model"]
