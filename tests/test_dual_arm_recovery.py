"""DualArmRecovery-v0 and -v1: the two-arm scene, the palm touch sensor, the regrasp controller, the
oracle trigger and the helper policies (the registry-wide env contract: tests/test_envs.py)."""

from __future__ import annotations

import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import softgrasp_gym  # noqa: F401
from softgrasp_gym.agents.recovery import NoRecovery, OracleSlipObservation, ScriptedRecovery
from softgrasp_gym.controllers.recovery import RecoveryConfig, RecoveryPrimitive, catch_orientation
from softgrasp_gym.models.hands import make_hand
from softgrasp_gym.models.scene import Manipulator, SceneSpec, build_scene
from softgrasp_gym.physics.labels import CLASSES_3
from softgrasp_gym.sim import GraspSimulation, ObjectPlacement
from softgrasp_gym.tasks.dual_arm_recovery import (
    DROP_PENALTY,
    HELPER,
    HELPER_HOME,
    HOLDER,
    HOME_PALM,
    PALM_UP,
)
from softgrasp_gym.testing import assert_bit_identical, rollout

ENV_ID = "softgrasp/DualArmRecovery-v0"


def rotation(quat) -> np.ndarray:
    out = np.empty(9)
    mujoco.mju_quat2Mat(out, np.asarray(quat, dtype=float))
    return out.reshape(3, 3)


# -- the palm touch sensor ------------------------------------------------------------------
def test_palm_touch_sensor_weighs_an_object_resting_on_the_palm():
    hand = make_hand("softhand")
    sim = GraspSimulation([Manipulator("helper", hand, palm_touch=True)], "averta17", SceneSpec(), None, 1)
    wrist = np.array([0.2, 0.0, 0.2])
    sim.reset(np.random.default_rng(0), [ObjectPlacement("everyday_box_rough", 0.3, 1.0)], {"helper": (wrist, PALM_UP)})
    palm, _ = sim.palm_frame("helper")
    adr = sim.object_body()
    qpos = sim.model.body_jntadr[adr]
    start = sim.model.jnt_qposadr[qpos]
    sim.data.qpos[start : start + 3] = palm + [0.0, 0.0, 0.001]  # the box's base on the palm
    sim.data.qvel[:] = 0.0
    mujoco.mj_forward(sim.model, sim.data)
    for _ in range(70):
        sim.step({"helper": 0.0})
    touch = sim.model.sensor(sim.blueprint.manipulator("helper").touch_sensor)
    reading = float(sim.data.sensordata[touch.adr[0]])
    assert reading == pytest.approx(0.3 * 9.81, rel=0.03)
    # the palm carries it all: the sensor reads the palm's share of the hand's normal force
    assert sim.hand_normal_force("helper") == pytest.approx(reading, rel=0.03)


def test_palm_touch_sensor_is_opt_in():
    _, blueprint = build_scene("softhand", "arapi16", "cylinder_rough")
    assert blueprint.manipulator().touch_sensor is None


# -- the task ----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def env():
    env = gym.make(ENV_ID)
    yield env
    env.close()


def test_episodes_start_from_a_lifted_grasp_with_the_helper_waiting_at_home(env):
    for seed in range(2):
        obs, info = env.reset(seed=seed)
        assert info["lifted_at_start"] and info["draws"] == 1, info
        assert env.observation_space.contains(obs)
        task = env.unwrapped.task
        touching, on_table = task.sim.contacts(HOLDER)
        assert touching.any() and not on_table
        # on physics v1 the helper's arm is still settling from its reset at the hand-over
        # (measured 1.7 cm off at seed 0, within 0.5 cm a second later)
        np.testing.assert_allclose(obs["palm_pos"], HOME_PALM, atol=0.025)
        assert obs["palm_force"][0] == 0.0
        assert obs["imu"].shape == (35, 17, 6)  # the holder's averta17 glove
        np.testing.assert_array_equal(obs["imu"], task.sim.gloves[HOLDER].observation())


def test_v1_is_v0_on_physics_v2():
    """DualArmRecovery-v1 changes only the physics: it steps as v0 made with physics v2, and unlike v0's default."""
    v1, v0_on_v2, v0 = gym.make("softgrasp/DualArmRecovery-v1"), gym.make(ENV_ID, physics="v2"), gym.make(ENV_ID)
    assert v1.unwrapped.options.physics.name == "v2" and v0.unwrapped.options.physics.name == "v1"
    assert v1.unwrapped.options == v0_on_v2.unwrapped.options and v1.spec.max_episode_steps == v0.spec.max_episode_steps
    v1_records = list(rollout(v1, seed=3, n_steps=40))
    assert_bit_identical(v1_records, list(rollout(v0_on_v2, seed=3, n_steps=40)), "v1 against v0 on physics v2")
    v0_records = list(rollout(v0, seed=3, n_steps=40))
    assert not np.array_equal(v1_records[-1][0]["imu"], v0_records[-1][0]["imu"])  # the pads change the physics


def test_accessors_given_no_hand_mean_the_holder(env):
    env.reset(seed=0)
    sim = env.unwrapped.sim
    for name in ("contacts", "touch", "palm_frame", "closure", "wrist_target", "object_in_palm"):
        a, b = getattr(sim, name)(), getattr(sim, name)(HOLDER)
        for x, y in zip(a if isinstance(a, tuple) else (a,), b if isinstance(b, tuple) else (b,)):
            np.testing.assert_array_equal(x, y)
    sim.set_effort_limit(0.5)
    assert sim.effort_limit(HOLDER) == 0.5 and sim.effort_limit(HELPER) == 1.0
    assert sim.glove is sim.gloves[HOLDER]
    assert sim.blueprint.imu_sites == sim.blueprint.manipulator(HOLDER).imu_sites
    assert all(site.startswith("holder/") for site in sim.blueprint.imu_sites)


def weak_closure_episode(seed: int, start_time: float | None, slip: str = "central"):
    """A weak-closure episode; the regrasp started at ``start_time`` (None: no recovery)."""
    env = OracleSlipObservation(gym.make(ENV_ID, scenario="weak_closure"))
    primitive = RecoveryPrimitive(env.unwrapped.dt)
    obs, info = env.reset(seed=seed)
    records, done = [], False
    while not done:
        if start_time is not None and primitive.phase == "wait" and info["time"] >= start_time:
            primitive.start(slip, obs)
        obs, reward, terminated, truncated, info = env.step(primitive(obs))
        records.append((obs, reward, info))
        done = terminated or truncated
    return records


def test_without_recovery_a_sagging_grasp_drops_and_the_oracle_flags_its_onset():
    records = weak_closure_episode(seed=0, start_time=None)
    obs, reward, info = records[-1]
    assert info["dropped"] and not info["is_success"] and info["held_by"] is None
    assert info["trial"]["failed"] and info["trial"]["class3"] in ("central", "lateral")
    assert sum(r[2]["reward_terms"]["drop"] for r in records) == -DROP_PENALTY
    onset = info["trial"]["onset_time"]
    for obs, _, info in records:  # the oracle: one-hot on success before the onset, on the direction after
        slipping = info["labels"]["slipping"]
        assert obs["failure_trigger"][0] == float(slipping)
        expected = info["labels"]["slip_direction"] if slipping else "success"
        assert obs["failure_probs"][CLASSES_3.index(expected)] == 1.0 and obs["failure_probs"].sum() == 1.0
    assert records[-1][0]["time_since_trigger"][0] == pytest.approx(records[-1][2]["time"] - onset)


def test_the_regrasp_started_before_the_drop_catches_a_sagging_grasp():
    """Started 3.5 s in (the sag of seed 0 drops the object at about 7 s without recovery, see
    the test above), the helper is under the object, touching it, when the holder lets go,
    and the object never reaches the table (the episode may still end on the contact
    solver's ejection of an object squeezed between two hands: a physics error, not a drop)."""
    records = weak_closure_episode(seed=0, start_time=3.5)
    infos = [info for _, _, info in records]
    contact = infos[-1]["helper_contact_time"]
    assert contact is not None and contact - 3.5 < 2.5  # trigger to contact
    let_go = [info for info in infos if info["labels"]["drop_time"] is not None]
    assert let_go and let_go[0]["held_by"] in ("helper", "both")
    assert not any(info["dropped"] for info in infos)
    away = [info["reward_terms"]["away"] for info in infos if "reward_terms" in info]
    # waiting at home is (nearly) free (v1: -0.04 on the first step, the arm still settling), helping has a price
    assert away[0] > -0.06 and min(away) < -0.3


# -- the regrasp controller ------------------------------------------------------------------
def test_catch_orientations_are_palm_up_and_tilted_45_degrees_towards_the_holder():
    fingers = rotation(PALM_UP)[:, 0]
    lateral_grasp = np.array([0.70710678, 0.70710678, 0.0, 0.0])  # the holder's palm faces +y
    up = rotation(catch_orientation("central", fingers, lateral_grasp, math.pi / 4))
    np.testing.assert_allclose(-up[:, 2], [0.0, 0.0, 1.0], atol=1e-9)  # palm normal up
    np.testing.assert_allclose(up[:, 0], [-1.0, 0.0, 0.0], atol=1e-9)  # fingers towards the holder
    tilted = rotation(catch_orientation("lateral", fingers, lateral_grasp, math.pi / 4))
    np.testing.assert_allclose(tilted[:, 0], up[:, 0], atol=1e-9)  # a rotation about the long fingers
    np.testing.assert_allclose(-tilted[:, 2], [0.0, -math.sqrt(0.5), math.sqrt(0.5)], atol=1e-9)
    with pytest.raises(ValueError, match="unknown slip class 'success'"):
        catch_orientation("success", fingers, lateral_grasp, math.pi / 4)


def helper_obs(palm, force=0.0):
    wrist = palm - rotation(PALM_UP) @ np.array([0.045, 0.0, -0.0125])
    return {"wrist_pos": wrist, "wrist_quat": PALM_UP, "palm_pos": palm, "palm_force": np.array([force]),
            "holder_ee_pos": np.array([0.0, 0.0, 0.36]), "holder_ee_quat": np.array([1.0, 0.0, 0.0, 0.0])}


def test_the_regrasp_runs_under_the_end_effector_then_up_and_closes_on_2_newtons():
    dt = 1 / 70
    primitive = RecoveryPrimitive(dt)
    palm = HOME_PALM.copy()
    assert primitive(helper_obs(palm))[6] == -1.0 and primitive.phase == "wait"
    primitive.start("central", helper_obs(palm))
    path = []
    while primitive.phase in ("transfer", "approach") and len(path) < 1000:
        action = primitive(helper_obs(palm))
        palm = palm + action[:3] * 0.25 * dt  # the wrist follows its target (palm up throughout)
        path.append((primitive.phase, palm.copy(), action))
    below = [p for phase, p, _ in path if phase == "transfer"][-1]
    np.testing.assert_allclose(below, [0.0, 0.0, 0.26], atol=0.005)  # catch_depth beneath the end effector
    speeds = [np.linalg.norm(a[:3]) * 0.25 for phase, _, a in path if phase == "transfer"]
    assert max(speeds) == pytest.approx(0.2, rel=0.01)
    assert primitive.phase == "close"
    np.testing.assert_allclose(palm, [0.0, 0.0, 0.36], atol=0.005)  # no contact: up to the end effector
    stopped = RecoveryPrimitive(dt)
    stopped.start("central", helper_obs(HOME_PALM))
    first = stopped(helper_obs(HOME_PALM))  # the target moves one step; the wrist (observed) does not
    action = stopped(helper_obs(HOME_PALM, force=2.5))  # the palm feels > 2 N
    assert stopped.phase == "close" and action[6] == 0.0  # half closure
    np.testing.assert_allclose(action[:3], -first[:3], atol=1e-6)  # the target back onto the wrist ...
    np.testing.assert_allclose(stopped(helper_obs(HOME_PALM))[:3], 0.0, atol=1e-6)  # ... and held there


def test_bad_regrasp_settings_are_named():
    for kwargs, message in [({"transfer_speed": 0.5}, "transfer_speed=0.5"), ({"stop_force": -1.0}, "stop_force=-1.0"),
                            ({"closure": 2.0}, "closure=2.0"), ({"lateral_tilt": 3.0}, "lateral_tilt=3.0")]:
        with pytest.raises(ValueError, match=message):
            RecoveryConfig(**kwargs)


def test_helper_policies_check_their_inputs(env):
    with pytest.raises(ValueError, match=r"Box\(-1, 1, \(7,\)\)"):
        NoRecovery(gym.spaces.Box(-1.0, 1.0, shape=(3,)))
    obs, _ = env.reset(seed=0)
    batch = {key: value[None] for key, value in obs.items()}
    actions, _ = NoRecovery(env.action_space).predict(batch)
    np.testing.assert_array_equal(actions, HELPER_HOME[None])
    with pytest.raises(ValueError, match="wrap the env with FailurePredictorObservation or OracleSlipObservation"):
        ScriptedRecovery(env.action_space).predict(batch, episode_start=np.array([True]))
