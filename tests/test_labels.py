"""Ground-truth labels on trials whose outcome is known by construction."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import softgrasp_gym  # noqa: F401
from softgrasp_gym.agents import ScriptedGrasp
from softgrasp_gym.physics.labels import LabelSpec, per_sample_labels, slip_direction
from softgrasp_gym.physics.scenarios import SCENARIOS, ScenarioSpec, check_scenarios, draw_scenario


def run(scenario="none", seed=0, grasp="lateral", obj="cylinder_rough", steps=500, **options):
    env = gym.make(
        "softgrasp/GraspLift-v0", objects=obj, grasp=grasp, imu_noise=False, scenario=scenario,
        mass_range=(0.2, 0.2), **options,
    ).unwrapped  # fmt: skip
    obs, info = env.reset(seed=seed)
    policy = ScriptedGrasp(grasp, env.control_dt)
    phases = [info["labels"]["phase"]]
    for _ in range(steps):
        obs, _, _, _, info = env.step(policy(obs))
        assert "physics_error" not in info
        phases.append(info["labels"]["phase"])
        touching, on_table = env.sim.contacts()
        assert env.sim.touch() == (bool(touching.any()), on_table)  # what the labeller reads
    return env.task.labeler.finish(bool(touching.any()) and not on_table), phases, info


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_free_grasp_of_a_rough_cylinder_is_a_success_with_no_onset(seed):
    labels, phases, _ = run("none", seed)
    assert not labels.failed and labels.class2 == "success" and labels.class3 == "success"
    assert labels.onset_time is None and labels.drop_time is None
    assert per_sample_labels(len(phases), labels).sum() == 0
    assert labels.lift_time == pytest.approx(1.9, abs=0.05)  # 0.65 s approach + 1.2 s close + 5 mm
    # the phases follow the trial's course in order
    order = [p for i, p in enumerate(phases) if i == 0 or p != phases[i - 1]]
    # in a lateral grasp of a round object the opposed thumb rests on its side from the start
    assert order[0] in ("approach", "contact") and order[-1] == "holding"
    assert "closing" in order and "lifting" in order and "dropped" not in order


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_short_tether_makes_the_lift_fail_after_it_started(seed):
    spec = ScenarioSpec(tether_length=(0.02, 0.02))
    labels, phases, info = run("tether", seed, scenario_spec=spec)
    assert info["scenario_params"]["tether_length"] == pytest.approx(0.02)
    assert labels.failed and labels.class2 == "failure"
    # the wire only pulls once the object is 2 cm up: the trial starts like a success
    assert labels.onset_time > labels.lift_time
    y = per_sample_labels(len(phases) - 1, labels)
    assert y[0] == 0 and y[-1] == 1 and np.all(np.diff(y.astype(int)) >= 0)  # zeros, then ones
    assert int(np.argmax(y)) == labels.onset_index


def test_a_sagging_closure_drops_the_object_seconds_after_the_lift():
    spec = ScenarioSpec(weak_effort=(0.02, 0.02), weak_delay=(1.0, 1.0), weak_ramp=(1.0, 1.0))
    labels, phases, _ = run("weak_closure", 0, obj="cylinder_smooth", scenario_spec=spec)
    assert labels.failed and labels.drop_time is not None
    # the grasp holds for the delay, then the slip starts while the force sags
    assert labels.onset_time > labels.lift_time + 1.0
    assert labels.drop_time >= labels.onset_time
    assert phases[-1] == "dropped"


def test_the_second_arm_pulls_horizontally_along_its_direction_after_lift_off():
    spec = ScenarioSpec(pull_force=(30.0, 30.0), pull_delay=(0.3, 0.3), pull_angles=(np.pi / 2,))
    env = gym.make(
        "softgrasp/GraspLift-v0", objects="cylinder_rough", grasp="lateral", imu_noise=False,
        scenario="pull", scenario_spec=spec, mass_range=(0.2, 0.2), slip_vibration=False,
    ).unwrapped  # fmt: skip
    obs, _ = env.reset(seed=0)
    policy = ScriptedGrasp("lateral", env.control_dt)
    (pull,) = env.sim.perturbations
    forces = []
    for _ in range(400):
        obs, _, _, _, info = env.step(policy(obs))
        body = env.sim.object_body()
        forces.append(env.sim.data.xfrc_applied[body, :3].copy())
    forces = np.array(forces)
    assert pull.clock.lift_time is not None
    start = int(round((pull.clock.lift_time + 0.3) / env.control_dt))
    assert np.abs(forces[: start - 1]).max() == 0.0  # nothing before lift-off + delay
    active = forces[np.linalg.norm(forces, axis=1) > 0]
    assert len(active) > 0 and np.all(active[:, 2] == 0.0)  # perpendicular to gravity
    assert np.linalg.norm(active, axis=1).max() <= 30.0 + 1e-9  # capped
    assert active[:, 1].sum() > 0.0 and np.median(active[:, 1]) > 0.0  # pulling along +y


def test_direction_rule():
    assert slip_direction(np.array([0.0, 0.0, -0.01])) == "central"  # along the palm normal
    assert slip_direction(np.array([0.01, 0.002, 0.0])) == "central"  # along the fingers
    assert slip_direction(np.array([0.001, -0.01, 0.002])) == "lateral"  # across them


def test_bad_scenarios_and_specs():
    assert check_scenarios("tether") == ("tether",)
    with pytest.raises(ValueError, match="unknown scenario"):
        check_scenarios(["none", "explode"])
    with pytest.raises(ValueError, match="empty"):
        check_scenarios([])
    with pytest.raises(ValueError, match="added_mass"):
        ScenarioSpec(added_mass=(-0.1, 0.2))
    with pytest.raises(ValueError, match="weak_effort"):
        ScenarioSpec(weak_effort=(0.5, 1.5))
    with pytest.raises(ValueError, match="slip_distance"):
        LabelSpec(slip_distance=0.0)
    with pytest.raises(ValueError, match="unknown scenario"):
        gym.make("softgrasp/GraspLift-v0", scenario="nope")


def test_scenario_draws_are_seeded_and_in_range():
    spec = ScenarioSpec()
    for name in SCENARIOS:
        a = draw_scenario(name, spec, np.random.default_rng(3))
        b = draw_scenario(name, spec, np.random.default_rng(3))
        assert a == b and a.name == name
    mass = draw_scenario("mass", spec, np.random.default_rng(0)).added_mass
    assert spec.added_mass[0] <= mass <= spec.added_mass[1]
    pull = draw_scenario("pull", ScenarioSpec(pull_angles=(1.0,)), np.random.default_rng(0))
    assert pull.pull_angle == 1.0


def test_mass_scenario_adds_200_to_700_g():
    env = gym.make("softgrasp/GraspLift-v0", objects="handle_sphere_rough", scenario="mass")
    _, info = env.reset(seed=0)
    base = softgrasp_gym.models.objects.OBJECTS["handle_sphere_rough"].base_mass
    assert info["mass"] == pytest.approx(base + info["scenario_params"]["added_mass"])
    assert 0.2 <= info["mass"] - base <= 0.7
