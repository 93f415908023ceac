"""Env contract tests, run over the whole registry (every task x hand x IMU layout x mount).

Parameterised by :func:`softgrasp_gym.testing.registry_cases` (the default observations and
their spaces), by its cover :func:`softgrasp_gym.testing.scene_cases`
(``@scenes``: every hand's first IMU layout; the env checkers, rendering) and, for the costly
behaviour checks (determinism, clones, bad and clipped actions, divergence, reward sums,
Gymnasium's sync vector env, privileged observations), by its smaller cover
:func:`softgrasp_gym.testing.behaviour_cases` (``@behaviour``: every hand on the floating
wrist, the SoftHand on every arm), so a task or hand registered later is covered without
touching this file. Sub-process vector envs (Gymnasium's async, SB3's ``SubprocVecEnv``) are
checked against in-process ones per task code in ``tests/test_vector_envs.py``.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering; must precede importing mujoco

import copy  # noqa: E402
import pickle  # noqa: E402
import warnings  # noqa: E402

import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from gymnasium.utils.passive_env_checker import env_render_passive_checker  # noqa: E402

from softgrasp_gym.envs import task_ids  # noqa: E402
from softgrasp_gym.envs.adapter import RENDER_SIZE  # noqa: E402
from softgrasp_gym.models.hands import HANDS  # noqa: E402
from softgrasp_gym.physics.versions import PHYSICS  # noqa: E402
from softgrasp_gym.sensors.imu import LAYOUTS  # noqa: E402
from softgrasp_gym.tasks.slip_hold_v2 import SlipHoldV2  # noqa: E402
from softgrasp_gym.testing import (  # noqa: E402
    PAPER_CASE,
    PHYSICS_ONLY_VERSIONS,
    assert_bit_identical,
    behaviour_cases,
    case_id,
    check_determinism,
    check_registered_env,
    hand_layouts,
    mounts,
    registry_cases,
    rollout,
    scene_cases,
)

CASES = list(registry_cases())
SCENE_CASES = list(scene_cases())
scenes = pytest.mark.parametrize(("env_id", "options"), SCENE_CASES, ids=[case_id(*case) for case in SCENE_CASES])
BEHAVIOUR_CASES = list(behaviour_cases())
behaviour = pytest.mark.parametrize(("env_id", "options"), BEHAVIOUR_CASES,
                                    ids=[case_id(*case) for case in BEHAVIOUR_CASES])


def make(env_id, options, **extra):
    return gym.make(env_id, **options, **extra)


def sim_snapshot(env) -> dict:
    """Everything a step would change: physics state, IMU window, RNG, episode counters."""
    u = env.unwrapped
    d = u.sim.data
    return {
        "time": u.sim.time,
        "data_time": d.time,
        "qpos": d.qpos.copy(),
        "qvel": d.qvel.copy(),
        "act": d.act.copy(),
        "ctrl": d.ctrl.copy(),
        "mocap_pos": d.mocap_pos.copy(),
        "mocap_quat": d.mocap_quat.copy(),
        "imu": u.sim.glove.observation(),
        "n_samples": u.sim.n_samples,
        "rng": repr(u.np_random.bit_generator.state),
    }


# -- registry ---------------------------------------------------------------------------
def test_behaviour_cases_cover_every_task_hand_and_mount():
    assert {(e, o["hand"]) for e, o in BEHAVIOUR_CASES} == {(e, o["hand"]) for e, o in CASES}
    assert {(e, o["mount"]) for e, o in BEHAVIOUR_CASES} == {(e, o["mount"]) for e, o in CASES}
    assert len(BEHAVIOUR_CASES) < len(CASES)


def test_scene_cases_cover_every_task_hand_and_mount():
    assert {(e, o["hand"], o["mount"]) for e, o in SCENE_CASES} == {(e, o["hand"], o["mount"]) for e, o in CASES}
    ids = {name: {case_id(*case) for case in cases}
           for name, cases in {"behaviour": BEHAVIOUR_CASES, "scene": SCENE_CASES, "registry": CASES}.items()}
    assert ids["behaviour"] <= ids["scene"] < ids["registry"]


def test_registry_cases_cover_every_task_hand_and_layout():
    assert {env_id for env_id, _ in CASES} == set(task_ids())
    assert {o["hand"] for _, o in CASES} == set(HANDS)
    expected = {(t, h, lay) for t in task_ids() if t not in PHYSICS_ONLY_VERSIONS for h in HANDS
                for lay in hand_layouts(h)}
    expected |= {(t, PAPER_CASE["hand"], PAPER_CASE["imu_layout"]) for t in task_ids() if t in PHYSICS_ONLY_VERSIONS}
    assert {(t, o["hand"], o["imu_layout"]) for t, o in CASES} == expected
    assert {o["mount"] for _, o in CASES} == set(mounts())
    assert set(hand_layouts("softhand")) == {"arapi16", "averta17"}


def test_physics_only_versions_differ_from_their_earlier_id_in_the_physics_alone():
    gymnasium_ids = [env_id for env_id in task_ids() if env_id in PHYSICS_ONLY_VERSIONS]
    assert gymnasium_ids == ["softgrasp/GraspLift-v1", "softgrasp/SlipHold-v1", "softgrasp/SlipHold-v3",
                             "softgrasp/DualArmRecovery-v1", "softgrasp/PrimitiveSelect-v1", "softgrasp/ReactiveAdapt-v1",
                             "softgrasp/ReactiveAdaptContinuous-v1"]  # the PettingZoo ones: tests/test_multiagent.py
    for env_id in gymnasium_ids:
        spec, base = gym.spec(env_id), gym.spec(PHYSICS_ONLY_VERSIONS[env_id])
        assert (spec.entry_point, spec.max_episode_steps) == (base.entry_point, base.max_episode_steps)
        assert spec.kwargs.keys() == base.kwargs.keys() == {"physics"} and spec.kwargs != base.kwargs
        assert spec.version > base.version


def test_every_physics_version_is_checked_on_every_case_through_some_id():
    """The papers'-case-only cover of PHYSICS_ONLY_VERSIONS loses no physics x hand x mount pair:
    each physics version is pinned by an id the registry-wide checks run on every case."""
    full_cover = {}
    for env_id in task_ids():
        if env_id not in PHYSICS_ONLY_VERSIONS:
            full_cover.setdefault(gym.spec(env_id).kwargs.get("physics", "v0"), []).append(env_id)
    assert set(full_cover) == set(PHYSICS)
    assert {"softgrasp/SlipHold-v2", "softgrasp/DualArmRecovery-v0"} <= set(full_cover["v1"])
    assert full_cover["v2"] == ["softgrasp/GraspLift-v2", "softgrasp/SlipHold-v4"]


# -- checkers ---------------------------------------------------------------------------
@scenes
def test_env_checkers_pass_without_unexpected_warnings(env_id, options):
    # The allow-list is softgrasp_gym.testing.ALLOWED_WARNINGS; each entry is justified
    # there: Gymnasium's infinite-bound heuristic (IMU readings are unbounded when not
    # saturated) and SB3's "3-D Box is an image" heuristic (imu is a float32 time series).
    # SB3's checker (its policies' space support, its own reset/step checks) on the behaviour
    # cases: another IMU layout of a hand changes the IMU count, not the kinds of spaces
    sb3 = (env_id, options) in BEHAVIOUR_CASES
    unexpected = check_registered_env(env_id, check_render=False, check_sb3=sb3, **options)  # render: test_rgb_array_render
    assert [f"{w.category.__name__}: {w.message}" for w in unexpected] == []


def test_check_registered_env_reports_warnings_outside_the_allow_list():
    env_id, options = CASES[0]
    unfiltered = check_registered_env(env_id, allowed=(), check_render=False, **options)
    reported = [str(w.message) for w in unfiltered]
    assert any("infinity" in m for m in reported)


# -- determinism, pickling --------------------------------------------------------------
@behaviour
def test_same_seed_is_bit_identical(env_id, options):
    check_determinism(env_id, seed=7, n_steps=100, max_resets=3, **options)


@behaviour
def test_different_seeds_differ(env_id, options):
    a = list(rollout(make(env_id, options), seed=1, n_steps=5))
    b = list(rollout(make(env_id, options), seed=2, n_steps=5))
    assert not np.array_equal(a[0][0]["imu"], b[0][0]["imu"])
    with pytest.raises(AssertionError):
        assert_bit_identical(a, b)


@behaviour
@pytest.mark.parametrize("clone", ["pickle", "deepcopy"])
def test_clone_continues_bit_identically(env_id, options, clone):
    env = make(env_id, options).unwrapped
    steps = rollout(env, seed=3, n_steps=30)
    for _ in range(11):  # reset + 10 steps
        next(steps)
    twin = pickle.loads(pickle.dumps(env)) if clone == "pickle" else copy.deepcopy(env)
    assert twin.sim.data is not env.sim.data
    space = copy.deepcopy(env.action_space)
    space.seed(4)
    for step in range(20):
        action = space.sample()
        assert_bit_identical(env.step(action), twin.step(action), f"{clone} step {step}")


# -- actions ----------------------------------------------------------------------------
BAD_ACTIONS = ("nan", "inf", "-inf", "short", "long", "batched", "scalar")
BAD_DISCRETE_ACTIONS = ("nan", "inf", "-inf", "fraction", "negative", "beyond", "vector")


def bad_action(kind: str, n: int) -> tuple[np.ndarray, str]:
    """A malformed action for an ``(n,)`` action space and the error it must raise."""
    bad = {
        "nan": (np.r_[np.zeros(n - 1), np.nan], "NaN or inf"),
        "inf": (np.r_[np.inf, np.zeros(n - 1)], "NaN or inf"),
        "-inf": (np.r_[np.zeros(n // 2), -np.inf, np.zeros(n - n // 2 - 1)], "NaN or inf"),
        "short": (np.zeros(n - 1), f"shape ({n - 1},)"),
        "long": (np.zeros(n + 1), f"shape ({n + 1},)"),
        "batched": (np.zeros((1, n)), f"shape (1, {n})"),
        "scalar": (0.0, "shape ()"),
    }
    return bad[kind]


def bad_discrete_action(kind: str, n: int) -> tuple[object, str]:
    """A malformed action for a ``Discrete(n)`` space and the error it must raise."""
    bad = {
        "nan": (np.nan, "NaN or inf"),
        "inf": (np.inf, "NaN or inf"),
        "-inf": (-np.inf, "NaN or inf"),
        "fraction": (0.5, "not an integer"),
        "negative": (-1, "not an integer"),
        "beyond": (n, "not an integer"),
        "vector": (np.zeros(2), "shape (2,)"),
    }
    return bad[kind]


def _bad_and_good(space, index: int) -> tuple[object, str, object]:
    """The ``index``-th bad action of the space's kind, its error and a valid action."""
    if isinstance(space, gym.spaces.Discrete):
        return (*bad_discrete_action(BAD_DISCRETE_ACTIONS[index], space.n), np.int64(space.n // 2))
    return (*bad_action(BAD_ACTIONS[index], space.shape[0]), np.full(space.shape, 0.3, dtype=np.float32))


@behaviour
def test_invalid_action_raises_and_steps_nothing(env_id, options):
    """Each malformed action in turn, on one episode: it raises, changes nothing, and the next
    valid step matches an env that never saw it."""
    env, twin = make(env_id, options), make(env_id, options)
    env.reset(seed=5), twin.reset(seed=5)
    for index in range(len(BAD_ACTIONS)):
        action, message, good = _bad_and_good(env.action_space, index)
        where = f"bad action {BAD_ACTIONS[index]}|{BAD_DISCRETE_ACTIONS[index]}"
        assert_bit_identical(env.step(good), twin.step(good), f"step before the {where}")
        before = sim_snapshot(env)
        with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
            env.step(action)
        assert_bit_identical(sim_snapshot(env), before, f"state after the rejected {where}")
    assert_bit_identical(env.step(good), twin.step(good), "step after the rejected actions")


@behaviour
def test_out_of_range_actions_are_clipped(env_id, options):
    wild, tame = make(env_id, options), make(env_id, options)
    wild.reset(seed=6), tame.reset(seed=6)
    space = copy.deepcopy(wild.action_space)
    space.seed(6)
    if isinstance(space, gym.spaces.Discrete):  # categories are not clipped: out of range is an error
        for value in (space.start - 1, space.start + space.n, 5 * space.n):
            with pytest.raises(ValueError, match=f"action {float(value)!r} is not an integer"):
                wild.step(value)
        for step in range(10):
            action = space.sample()
            assert_bit_identical(wild.step(action), tame.step(action), f"step {step}")
        return
    for step in range(10):
        action = np.full(space.shape, 5.0, dtype=np.float32) if step == 0 else 5.0 * space.sample()
        clipped = np.clip(action, -1.0, 1.0)
        assert_bit_identical(wild.step(action), tame.step(clipped), f"step {step}")


# -- options ----------------------------------------------------------------------------
BAD_OPTIONS = [
    ("foo", 1, "'foo'"),
    ("hand", "nope", "'nope'"),
    ("imu_layout", "x", "'x'"),
    ("objects", "nope", "'nope'"),
    ("grasp", "x", "'x'"),
    ("mass_range", (-1, 2), "(-1, 2)"),
    ("friction_range", (0, 1), "(0, 1)"),
    ("imu_window", 0, "got 0"),
]


@pytest.mark.parametrize("env_id", task_ids())
@pytest.mark.parametrize(("key", "value", "named"), BAD_OPTIONS, ids=[b[0] for b in BAD_OPTIONS])
def test_invalid_option_raises_naming_it(env_id, key, value, named):
    with pytest.raises(ValueError) as error:
        gym.make(env_id, **{key: value})
    assert named in str(error.value)
    assert key in str(error.value)


# -- physics errors ---------------------------------------------------------------------
@behaviour  # the flag is the physics version's scene setting: the IMU layout does not touch it
def test_mujoco_autoreset_is_disabled(env_id, options):
    env = make(env_id, options, objects="all").unwrapped
    env.reset(seed=0)
    for name in env.options.objects:
        model = env.sim.compiled(name).model
        assert model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_AUTORESET, name


def _blow_up_qvel(data):
    data.qvel[:] = 1e12


def _nan_qpos(data):
    data.qpos[:] = np.nan


@behaviour
@pytest.mark.parametrize("blow_up", [_blow_up_qvel, _nan_qpos], ids=["qvel", "qpos_nan"])
def test_divergence_truncates_and_next_reset_is_clean(
    env_id, options, blow_up, tmp_path, monkeypatch
):
    monkeypatch.chdir(tmp_path)  # MuJoCo appends its instability warnings to ./MUJOCO_LOG.TXT
    env = make(env_id, options)
    env.reset(seed=8)
    for _ in range(3):
        env.step(env.action_space.sample())
    blow_up(env.unwrapped.sim.data)
    zeros = np.zeros(env.action_space.shape, dtype=np.float32)
    obs, reward, terminated, truncated, info = env.step(zeros)
    assert truncated is True and terminated is False
    assert isinstance(info["physics_error"], str) and info["physics_error"]
    assert reward == 0.0 == sum(info["reward_terms"].values())
    assert env.observation_space.contains(obs)
    assert all(np.isfinite(v).all() for v in obs.values())
    with pytest.raises(RuntimeError):  # the episode is over: reset first
        env.step(zeros)
    fresh = make(env_id, options)
    for step, (a, b) in enumerate(zip(rollout(env, 9, 10), rollout(fresh, 9, 10))):
        assert all(np.isfinite(v).all() for v in a[0].values())
        assert_bit_identical(a, b, f"record {step} after the physics error")


# -- rewards and observations -----------------------------------------------------------
@behaviour
def test_reward_is_exactly_the_sum_of_its_terms(env_id, options):
    env = make(env_id, options)
    n = 0
    for record in rollout(env, seed=10, n_steps=100, max_resets=3):
        if len(record) == 2:
            continue
        _, reward, _, _, info = record
        terms = info["reward_terms"]
        assert tuple(terms) == env.unwrapped.reward_terms
        assert reward == sum(terms.values())
        n += 1
    assert n >= 3  # the rollout stopped at 100 steps or at its third reset


SIGNALS = {"arapi16": 16 * 6, "averta17": 17 * 6}  # IMU signals per sample, per layout


def _observation_cases():
    """Every registry case with the default observation; the behaviour cases (every task x
    hand x mount) also privileged with a 4-sample window."""
    default = [pytest.param(*case, {}, id=f"default-{case_id(*case)}") for case in CASES]
    privileged = [pytest.param(*case, {"privileged": True, "imu_window": 4}, id=f"privileged-{case_id(*case)}")
                  for case in BEHAVIOUR_CASES]
    return default + privileged


@pytest.mark.parametrize(("env_id", "options", "extra"), _observation_cases())
def test_observations_are_finite_and_in_space(env_id, options, extra):
    env = make(env_id, options, **extra)
    space = env.observation_space
    layout = options["imu_layout"]
    n_imu = LAYOUTS[layout]
    window = extra.get("imu_window", env.unwrapped.options.imu_window)  # the task's default, or the option
    one_second = issubclass(env.unwrapped.task_class, SlipHoldV2)  # SlipHold-v2 and its later versions
    assert window == extra.get("imu_window", 70 if one_second else 35)
    if layout in SIGNALS:
        assert n_imu * 6 == SIGNALS[layout]
    assert space["imu"].shape == (window, n_imu, 6)
    assert ("object_pos" in space.spaces) == bool(extra.get("privileged"))
    for step, record in enumerate(rollout(env, seed=11, n_steps=60, max_resets=3)):
        obs = record[0]
        if step == 0:
            assert len(env.unwrapped.sim.blueprint.imu_sites) == n_imu
        assert space.contains(obs), step
        assert all(np.isfinite(v).all() for v in obs.values()), step
        assert obs["imu"].shape == (window, n_imu, 6)
        assert record[-1]["imu_clean"].shape == (n_imu, 6)


# -- vector envs ------------------------------------------------------------------------
@behaviour
def test_gymnasium_vector_env_steps(env_id, options):
    envs = gym.make_vec(env_id, num_envs=2, vectorization_mode="sync", **options)
    try:
        envs.action_space.seed(0)
        obs, _ = envs.reset(seed=0)
        for _ in range(10):
            obs, reward, terminated, truncated, _ = envs.step(envs.action_space.sample())
            assert envs.observation_space.contains(obs)
            assert reward.shape == (2,) and np.isfinite(reward).all()
        assert not np.array_equal(obs["imu"][0], obs["imu"][1])  # sub-envs seeded apart
    finally:
        envs.close()


# -- rendering --------------------------------------------------------------------------
@scenes
def test_rgb_array_render(env_id, options):
    env = make(env_id, options, render_mode="rgb_array")
    try:
        env.reset(seed=0)
        for _ in range(3):
            env.step(env.action_space.sample())
        with warnings.catch_warnings(record=True) as record:  # Gymnasium's render checks, warning-free
            warnings.simplefilter("always")
            env_render_passive_checker(env.unwrapped)
        assert [str(w.message) for w in record] == []
        frame = env.render()
        assert frame.shape == (*RENDER_SIZE, 3) == (240, 320, 3)
        assert frame.dtype == np.uint8
        assert frame.std() > 5
        restored = pickle.loads(pickle.dumps(env.unwrapped))  # drops the GL renderer
        try:
            assert restored.render().shape == frame.shape
        finally:
            restored.close()
    finally:
        env.close()
