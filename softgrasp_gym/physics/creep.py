"""The creep test's procedure: how far an object held by the scripted grasp moves in the hand.

A stable grasp must not creep (``tests/test_physics.py`` bounds it at 1 mm in 5 s); the
physics sweep of ``scripts/physics_v2_sweep.py`` measures its variants the same way.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from softgrasp_gym.controllers.scripted import ScriptedGrasp
from softgrasp_gym.physics.versions import PhysicsSpec
from softgrasp_gym.tasks.grasp_lift import LIFT_TARGET

CREEP_STEPS = 350  # 5 s at 70 Hz
SETTLE_STEPS = 70  # the grasp settles from the lift's deceleration for 1 s before creep counts


def scripted_run(obj: str, grasp: str, mass: float, seed: int, effort: float | None = None,
                 physics: str | PhysicsSpec = "v0") -> dict:  # fmt: skip
    """One scripted episode of GraspLift on ``physics`` (a version name runs its registered
    id, a :class:`PhysicsSpec` runs on GraspLift-v1's) through gym.make, termination as the
    task decides; then, if the hand reached its holding phase with the object lifted, the
    unwrapped env keeps stepping (ignoring termination) until 1 + 5 s after the holding
    phase began, to measure the creep over the 5 s that follow a 1 s settling.

    Returns ``success``, ``steps``, ``lift`` (at the episode's end), ``max_lift`` and
    ``creep_mm`` (the largest displacement of the object in the palm frame over those 5 s;
    None if the object was not held that long).
    """
    env_id = f"softgrasp/GraspLift-{physics}" if isinstance(physics, str) else "softgrasp/GraspLift-v1"
    extra = {} if isinstance(physics, str) else {"physics": physics}
    env = gym.make(env_id, objects=obj, grasp=grasp, imu_noise=False, mass_range=(mass, mass),
                   max_episode_steps=1500, **extra)  # fmt: skip
    obs, info = env.reset(seed=seed)
    raw = env.unwrapped
    if effort is not None:
        raw.sim.set_effort_limit(effort)
    policy = ScriptedGrasp(grasp, raw.control_dt)
    out, max_lift, steps = None, 0.0, 0
    reference, creep = None, []
    while True:
        if out is None:
            obs, _, terminated, truncated, info = env.step(policy(obs))
        else:
            obs, _, _, _, info = raw.step(policy(obs))
        steps += 1
        max_lift = max(max_lift, info["lift_height"])
        if policy.phase == "holding" and (reference is not None or info["lift_height"] > 0.5 * LIFT_TARGET):
            here = raw.sim.object_in_palm()
            reference = here if reference is None else reference
            creep.append(here)
        if out is None and (terminated or truncated or steps >= 700):
            out = dict(success=bool(info["is_success"]), steps=steps, lift=info["lift_height"])
        if out is not None and (reference is None or len(creep) > SETTLE_STEPS + CREEP_STEPS):
            break
    env.close()
    out["max_lift"] = max_lift
    if len(creep) > SETTLE_STEPS + CREEP_STEPS:
        settled = np.asarray(creep[SETTLE_STEPS:])
        out["creep_mm"] = 1000.0 * float(np.linalg.norm(settled - settled[0], axis=1).max())
    else:
        out["creep_mm"] = None
    return out


__all__ = ["CREEP_STEPS", "SETTLE_STEPS", "scripted_run"]
