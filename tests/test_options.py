"""Task options: a clear ValueError naming the value for anything out of range or mistyped,
and a clear error (never a NaN observation) when the scene diverges while settling."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import softgrasp_gym  # noqa: F401
from softgrasp_gym.sim import ObjectPlacement, PhysicsError


@pytest.mark.parametrize(
    "options, message",
    [
        ({"mass_range": (1e9, 1e9)}, r"mass_range=\(1000000000.0, 1000000000.0\) must lie within"),
        ({"mass_range": (0.0, 0.1)}, "must lie within"),
        ({"friction_range": (0.5, float("nan"))}, "finite"),
        ({"imu_window": 10**7}, "imu_window must be an int in"),
        ({"imu_window": True}, "imu_window must be an int"),
        ({"privileged": "no"}, "privileged must be True or False, got 'no'"),
        ({"objects": 5}, "objects must be a name or a list of names, got 5"),
        ({"scenario": 3}, "scenario must be a name or a list"),
        ({"mount": "ur5"}, "unknown mount 'ur5'"),
        ({"hand": "shadow"}, "unknown hand 'shadow'"),
        ({"colour": "red"}, r"unknown task option\(s\) \['colour'\]"),
    ],
)
def test_bad_options_are_value_errors_naming_the_value(options, message):
    with pytest.raises(ValueError, match=message):
        gym.make("softgrasp/GraspLift-v0", **options)


def test_the_heaviest_allowed_object_settles_to_a_finite_observation():
    env = gym.make("softgrasp/GraspLift-v0", objects="cylinder_rough", mass_range=(100.0, 100.0))
    obs, _ = env.reset(seed=0)
    assert all(np.isfinite(v).all() for v in obs.values()) and env.observation_space.contains(obs)


def test_divergence_while_settling_is_a_physics_error():
    env = gym.make("softgrasp/GraspLift-v0", objects="cylinder_rough")
    env.reset(seed=0)
    sim = env.unwrapped.sim
    wrist = (np.array([-0.05, 0.0, 0.17]), np.array([1.0, 0.0, 0.0, 0.0]))
    with pytest.raises(PhysicsError, match="diverged while the scene settled at reset"):
        sim.reset(np.random.default_rng(0), [ObjectPlacement("cylinder_rough", 1e9, 1.0)], {"hand": wrist})
