"""SlipHold-v2: the slewed grip, damage crush, ramped disturbances and the privileged references."""

from __future__ import annotations

import dataclasses
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import softgrasp_gym  # noqa: E402, F401
from softgrasp_gym.agents import baselines  # noqa: E402
from softgrasp_gym.agents.evaluation import load_policy, run_episodes  # noqa: E402
from softgrasp_gym.tasks import slip_hold, slip_hold_v2  # noqa: E402
from softgrasp_gym.testing import assert_bit_identical, rollout  # noqa: E402

ENV_ID = "softgrasp/SlipHold-v2"


class LimitProbe:
    """The part of a simulation a grip perturbation touches."""

    control_dt = 1.0 / 70.0

    def __init__(self) -> None:
        self.limit = 1.0

    def effort_limit(self) -> float:
        return self.limit

    def set_effort_limit(self, value: float) -> None:
        self.limit = value


def test_defaults_and_spaces():
    env = gym.make(ENV_ID)
    options = env.unwrapped.options
    assert options.physics.name == "v1" and options.imu_window == 70
    assert options.scenario == slip_hold_v2.V2_SCENARIOS and options.scenario_spec == slip_hold_v2.V2_SCENARIO_SPEC
    assert env.observation_space["imu"].shape == (70, 17, 6)
    assert "disturbance" not in env.observation_space.spaces
    privileged = gym.make(ENV_ID, privileged=True)
    assert privileged.observation_space["disturbance"].shape == (2,)
    assert privileged.observation_space["slipping"].shape == (1,)
    assert env.spec.max_episode_steps > slip_hold_v2.EPISODE_STEPS_V2


def test_v3_is_v2_on_physics_v2():
    """SlipHold-v3 changes only the physics: it steps as SlipHold-v2 made with physics v2, and unlike v2's default."""
    v3, v2_on_v2, v2 = gym.make("softgrasp/SlipHold-v3"), gym.make(ENV_ID, physics="v2"), gym.make(ENV_ID)
    assert v3.unwrapped.options.physics.name == "v2" and v3.spec.max_episode_steps == v2.spec.max_episode_steps
    assert v3.unwrapped.options == v2_on_v2.unwrapped.options
    v3_records = list(rollout(v3, seed=3, n_steps=120))
    assert_bit_identical(v3_records, list(rollout(v2_on_v2, seed=3, n_steps=120)), "v3 against v2 on physics v2")
    v2_records = list(rollout(v2, seed=3, n_steps=120))
    assert not np.array_equal(v3_records[-1][0]["imu"], v2_records[-1][0]["imu"])  # the pads change the physics


def test_v4_is_v3_with_the_v4_ranges():
    """SlipHold-v4 changes only the pull and sag ranges: it steps as SlipHold-v3 made with them."""
    v4 = gym.make("softgrasp/SlipHold-v4")
    v3_with_v4_ranges = gym.make("softgrasp/SlipHold-v3", scenario_spec=slip_hold_v2.V4_SCENARIO_SPEC)
    assert v4.unwrapped.options == v3_with_v4_ranges.unwrapped.options
    assert v4.spec.max_episode_steps == gym.spec("softgrasp/SlipHold-v3").max_episode_steps
    v4_spec, v3_spec = slip_hold_v2.V4_SCENARIO_SPEC, slip_hold_v2.V2_SCENARIO_SPEC
    changed = {f.name for f in dataclasses.fields(v4_spec) if getattr(v4_spec, f.name) != getattr(v3_spec, f.name)}
    assert changed == {"pull_force", "weak_effort"}
    assert v4_spec.pull_force[1] < v3_spec.pull_force[1] and v4_spec.weak_effort[0] > v3_spec.weak_effort[0]
    assert_bit_identical(list(rollout(v4, seed=3, n_steps=120)), list(rollout(v3_with_v4_ranges, seed=3, n_steps=120)),
                         "v4 against v3 with the v4 ranges")


def test_the_grip_slews_to_its_command():
    grip, sim = slip_hold_v2.SlewedGrip(slip_hold_v2.GRIP_SLEW), LimitProbe()
    grip.command(1.4)
    fractions = []
    for _ in range(30):
        sim.limit = 1.0
        grip.apply(sim)
        fractions.append(sim.limit)
    per_step = slip_hold_v2.GRIP_SLEW * sim.control_dt
    expected = np.minimum(slip_hold.GRIP_NOMINAL + per_step * np.arange(1, 31), 1.4)
    np.testing.assert_allclose(fractions, expected)
    grip.command(0.2)
    sim.limit = 1.0
    grip.apply(sim)
    assert sim.limit == pytest.approx(1.4 - per_step)


def test_crush_is_damage_accumulated_above_the_threshold():
    env = gym.make(ENV_ID)
    env.reset(seed=0)  # the pre-roll takes no damage: it starts at 0
    task = env.unwrapped.task
    assert task._damage == 0.0
    dt = task.control_dt
    over = slip_hold.CRUSH_FORCE + 10.0
    damage, steps_to_break = 0.0, 0
    while damage <= slip_hold_v2.CRUSH_DAMAGE:  # the task's own arithmetic: 10 N over, per step
        damage, steps_to_break = damage + (over - slip_hold.CRUSH_FORCE) * dt, steps_to_break + 1
    assert steps_to_break == pytest.approx(slip_hold_v2.CRUSH_DAMAGE / (10.0 * dt), abs=1.01)
    assert not any(task.crushes(slip_hold.CRUSH_FORCE - 1.0) for _ in range(500))  # below: never
    assert not any(task.crushes(over) for _ in range(steps_to_break - 1))
    assert task.crushes(over)


def test_a_load_starts_after_the_quiet_hold_and_the_privileged_clock_reads_it():
    env = gym.make(ENV_ID, privileged=True, scenario="mass")
    obs, info = env.reset(seed=3)
    delay = info["scenario_params"]["load_delay"]
    assert slip_hold_v2.DISTURBANCE_DELAY[0] <= delay <= slip_hold_v2.DISTURBANCE_DELAY[1]
    handover = info["time"]
    started_at = None
    for _ in range(int((delay + 0.5) * 70)):
        obs, _, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
        if started_at is None and obs["disturbance"][0] > 0.5:
            started_at = info["time"]
        if terminated or truncated:
            break
    assert started_at is not None
    assert started_at - handover == pytest.approx(delay, abs=1.5 / 70)
    assert 0.0 < obs["disturbance"][1] <= 0.5 + 1.0 / 70


def test_privileged_reactions_need_the_privileged_observation():
    env = gym.make(ENV_ID)
    obs, _ = env.reset(seed=0)
    policy = baselines.DisturbanceReaction(env.action_space)
    with pytest.raises(ValueError, match="privileged=True"):
        policy.predict({k: v[None] for k, v in obs.items()}, None, np.array([True]))
    with pytest.raises(ValueError, match="lag"):
        baselines.DisturbanceReaction(env.action_space, lag=-1.0)


def test_the_disturbance_reaction_squeezes_once_the_disturbance_starts():
    env = gym.make(ENV_ID, privileged=True, scenario="weak_closure")
    policy = baselines.DisturbanceReaction(env.action_space, lag=0.2)
    obs, info = env.reset(seed=5)
    start, grips, clocks = True, [], []
    for _ in range(300):
        action, _ = policy.predict({k: v[None] for k, v in obs.items()}, None, np.array([start]))
        grips.append(float(action[0, 0]))
        clocks.append(tuple(obs["disturbance"]))
        obs, _, terminated, truncated, info = env.step(action[0])
        start = False
        if terminated or truncated:
            break
    squeeze = baselines.FRAGILE_SQUEEZE if info["fragile"] else 1.0
    first = next(i for i, g in enumerate(grips) if g != 0.0)
    assert clocks[first][0] == 1.0 and clocks[first][1] >= 0.2 - 1e-6 and clocks[first - 1][1] < 0.2
    np.testing.assert_allclose(grips[first:], squeeze, rtol=1e-6)


def test_privileged_baselines_run_their_env_privileged():
    loaded = load_policy("privileged_slip_onset", ENV_ID, {})
    assert loaded.privileged and loaded.env_options({}) == {"privileged": True}
    assert not load_policy("fragile_flag", ENV_ID, {}).privileged
    (record,) = run_episodes(loaded, ENV_ID, {}, [11])
    assert record["length"] >= 1 and record["object"] in slip_hold.DEFAULT_OBJECTS
    with pytest.raises(ValueError, match=r"does not have \(SlipHold-v2 to -v4 do\)"):
        load_policy("privileged_disturbance", "softgrasp/SlipHold-v0", {})
