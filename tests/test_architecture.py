"""The layering rules and the one-file extension points (scenarios) of the package."""

from __future__ import annotations

import ast
import dataclasses
import pathlib

import gymnasium as gym
import numpy as np
import pytest

import softgrasp_gym  # noqa: F401
from softgrasp_gym.physics.scenarios import SCENARIOS, Scenario, ScenarioSpec, register_scenario

PACKAGE = pathlib.Path(softgrasp_gym.__file__).parent
#: layer -> packages it must never import (below the tasks: no tasks, envs or agents)
FORBIDDEN = {
    "models": ("softgrasp_gym.sim", "softgrasp_gym.tasks", "softgrasp_gym.envs", "softgrasp_gym.agents"),
    "sim": ("softgrasp_gym.tasks", "softgrasp_gym.envs", "softgrasp_gym.agents", "softgrasp_gym.controllers"),
    "sensors": ("softgrasp_gym.tasks", "softgrasp_gym.envs", "softgrasp_gym.agents"),
    "physics": ("softgrasp_gym.tasks", "softgrasp_gym.envs", "softgrasp_gym.agents"),
    "controllers": ("softgrasp_gym.tasks", "softgrasp_gym.envs", "softgrasp_gym.agents"),
    "tasks": ("softgrasp_gym.envs", "softgrasp_gym.agents", "gymnasium.core", "gymnasium.Env"),
    "envs": ("softgrasp_gym.agents",),
    "batched": ("softgrasp_gym.agents",),
    "datasets": ("softgrasp_gym.agents",),
    "demo.py": ("softgrasp_gym.agents",),
}


def imports_of(path: pathlib.Path) -> set[str]:
    """Every module a file imports (absolute names), at any depth (lazy imports too)."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


@pytest.mark.parametrize("layer", sorted(FORBIDDEN))
def test_no_layer_imports_a_layer_above_it(layer):
    root = PACKAGE / layer
    files = [root] if root.suffix == ".py" else sorted(root.rglob("*.py"))
    assert files, layer
    offending = {
        f"{path.relative_to(PACKAGE)} imports {name}"
        for path in files
        for name in imports_of(path)
        if any(name == bad or name.startswith(bad + ".") for bad in FORBIDDEN[layer])
    }
    assert not offending, sorted(offending)


def test_tasks_have_no_gymnasium_env_code():
    for path in (PACKAGE / "tasks").rglob("*.py"):
        tree = ast.parse(path.read_text())
        bases = {ast.unparse(b) for node in ast.walk(tree) if isinstance(node, ast.ClassDef) for b in node.bases}
        assert not {b for b in bases if "Env" in b or "Wrapper" in b}, (path, bases)


@dataclasses.dataclass(frozen=True)
class Shove(Scenario):
    """A scenario defined outside the package: a sideways push on the object from the start."""

    name = "test_shove"
    force: float

    @classmethod
    def draw(cls, spec: ScenarioSpec, rng: np.random.Generator) -> Shove:
        return cls(force=float(rng.uniform(3.0, 4.0)))

    def setup(self, sim) -> None:
        sim.perturbations.append(ShoveForce(self.force))


class ShoveForce:
    def __init__(self, force: float) -> None:
        self.force = force

    def apply(self, sim) -> None:
        sim.apply_object_force(np.array([self.force, 0.0, 0.0]))


@pytest.fixture
def shove_registered():
    register_scenario(Shove)
    yield
    del SCENARIOS["test_shove"]


def test_a_scenario_registered_from_outside_the_package_runs(shove_registered):
    env = gym.make("softgrasp/GraspLift-v0", objects="cylinder_smooth", scenario=["test_shove"], imu_noise=False)
    _, info = env.reset(seed=0)
    assert info["scenario"] == "test_shove" and 3.0 <= info["scenario_params"]["force"] <= 4.0
    start = env.unwrapped.sim.object_pose()[0]
    for _ in range(35):
        env.step(np.zeros(7))
    moved = env.unwrapped.sim.object_pose()[0] - start
    assert moved[0] > 0.005 and abs(moved[1]) < 0.5 * moved[0]  # pushed along +x by it


def test_scenario_registry_refuses_bad_classes_and_names():
    with pytest.raises(ValueError, match="Scenario subclass"):
        register_scenario(dict)
    with pytest.raises(ValueError, match="already registered"):
        register_scenario(type("Impostor", (Scenario,), {"name": "tether"}))
    with pytest.raises(ValueError, match="unknown scenario"):
        gym.make("softgrasp/GraspLift-v0", scenario="earthquake")
