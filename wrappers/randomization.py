"""Per-episode domain randomisation of the object's and the hand's physical parameters."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

_FACTORS = ("mass_scale", "friction_scale", "stiffness_scale", "damping_scale")


def _check_scale(name: str, value: Any) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair (lo, hi) of numbers, got {value!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo <= 0 or lo > hi:
        raise ValueError(f"{name} must satisfy 0 < lo <= hi (finite), got {value!r}")
    return lo, hi


class DomainRandomization(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Scale the object's mass and friction and the hand's joint stiffness and damping.

    After every reset of the wrapped env, four factors are drawn uniformly from their
    ranges and written into the episode's compiled model (``env.unwrapped.sim.model``):

    * ``mass_scale``: the object's ``body_mass`` and ``body_inertia`` (inertia scales with
      the mass, as the env itself does for its per-episode mass);
    * ``friction_scale``: the sliding friction (``geom_friction[:, 0]``) of the object's
      geoms;
    * ``stiffness_scale``: ``jnt_stiffness`` of every hand joint;
    * ``damping_scale``: ``dof_damping`` of every hand joint dof.

    The factors multiply *nominal* values, never the previous episode's: mass and friction
    are the ones the env wrote at its own reset (its ``mass_range`` / ``friction_range``
    draw), stiffness and damping are the compiled model's, recorded the first time each
    cached model is seen, so randomisation never accumulates and a ``(1, 1)`` range
    restores the nominal model. Defaults are all ``(1.0, 1.0)`` (no change).

    Before every reset the nominal stiffness and damping are written back
    (:meth:`restore_nominal`). Timing: the env settles the scene for 0.3 s and samples the
    glove inside its reset, with the nominal parameters; the scaled ones act from the
    first ``step`` (the env offers no hook before its settling phase). The
    ``info["mass"]`` / ``info["friction"]`` keys stay the env's unscaled draws; the scaled
    values are reported in ``info["randomization"]``, on reset and on every step::

        {"mass_scale", "friction_scale", "stiffness_scale", "damping_scale",  # factors
         "mass", "friction"}  # the object's resulting mass (kg) and sliding friction

    Observation and action spaces: unchanged.

    Seeding: the factors are drawn, in the order above, from the wrapped env's
    ``np_random`` right after its reset, so equal ``reset(seed=)`` give equal factors and
    bit-identical episodes. These four draws advance the env's generator (used later in
    the episode by the env's own IMU noise and slip vibration), so even with all ranges
    ``(1, 1)`` only the reset observation is bit-identical to the bare env's.

    Args:
        env: a softgrasp-gym task (its ``unwrapped`` must have a ``GraspSimulation`` ``sim``).
        mass_scale: ``(lo, hi)`` range of the object mass factor.
        friction_scale: ``(lo, hi)`` range of the object friction factor.
        stiffness_scale: ``(lo, hi)`` range of the hand joint stiffness factor.
        damping_scale: ``(lo, hi)`` range of the hand joint damping factor.

    Raises:
        ValueError: a range is not a pair of finite numbers with ``0 < lo <= hi``, or the
            env has no simulation.
    """

    def __init__(
        self,
        env: gym.Env,
        mass_scale: tuple[float, float] = (1.0, 1.0),
        friction_scale: tuple[float, float] = (1.0, 1.0),
        stiffness_scale: tuple[float, float] = (1.0, 1.0),
        damping_scale: tuple[float, float] = (1.0, 1.0),
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self,
            mass_scale=mass_scale,
            friction_scale=friction_scale,
            stiffness_scale=stiffness_scale,
            damping_scale=damping_scale,
        )
        gym.Wrapper.__init__(self, env)
        self.ranges = {
            "mass_scale": _check_scale("mass_scale", mass_scale),
            "friction_scale": _check_scale("friction_scale", friction_scale),
            "stiffness_scale": _check_scale("stiffness_scale", stiffness_scale),
            "damping_scale": _check_scale("damping_scale", damping_scale),
        }
        if not hasattr(env.unwrapped, "sim"):
            raise ValueError("DomainRandomization needs a softgrasp-gym env (no .unwrapped.sim)")
        # id(model) -> (model, joint ids, dof ids, nominal stiffness, nominal damping); the
        # model is kept so that its id is never reused by another object
        self._nominal: dict[int, tuple[Any, np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}
        self.randomization: dict[str, float] = {}

    def _hand_nominal(self, sim) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        model = sim.model
        key = id(model)
        if key not in self._nominal:
            dofs = sim.hand_dofs()
            joints = np.unique(model.dof_jntid[dofs])
            self._nominal[key] = (
                model,
                joints,
                dofs,
                model.jnt_stiffness[joints].copy(),
                model.dof_damping[dofs].copy(),
            )
        _, joints, dofs, stiffness, damping = self._nominal[key]
        return joints, dofs, stiffness, damping

    def restore_nominal(self) -> None:
        """Write the nominal hand stiffness and damping back into every model modified so far.

        Called before each reset, so that the env's settling phase and its first
        observation never depend on an earlier episode's draw. (Mass and friction are
        rewritten by the env itself at every reset.)
        """
        for model, joints, dofs, stiffness, damping in self._nominal.values():
            model.jnt_stiffness[joints] = stiffness
            model.dof_damping[dofs] = damping

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        self.restore_nominal()  # the env settles at reset with whatever the model holds
        obs, info = self.env.reset(seed=seed, options=options)
        rng = self.env.np_random
        factors = {name: float(rng.uniform(*self.ranges[name])) for name in _FACTORS}
        sim = self.env.unwrapped.sim
        model = sim.model
        joints, dofs, stiffness, damping = self._hand_nominal(sim)
        body, geoms = sim.object_body(), sim.object_geoms()
        # the env wrote this episode's nominal mass, inertia and friction at its reset
        model.body_mass[body] *= factors["mass_scale"]
        model.body_inertia[body] *= factors["mass_scale"]
        model.geom_friction[geoms, 0] *= factors["friction_scale"]
        model.jnt_stiffness[joints] = stiffness * factors["stiffness_scale"]
        model.dof_damping[dofs] = damping * factors["damping_scale"]
        self.randomization = {
            **factors,
            "mass": float(model.body_mass[body]),
            "friction": float(model.geom_friction[geoms[0], 0]),
        }
        return obs, {**info, "randomization": dict(self.randomization)}

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        info = {**info, "randomization": dict(self.randomization)}
        return obs, reward, terminated, truncated, info
