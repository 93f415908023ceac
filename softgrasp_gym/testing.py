"""Shipped checkers: run Gymnasium's and SB3's env checkers and a determinism check over the
registry (every task x every hand x every IMU layout the hand supports; an id that only
re-runs an earlier one on another physics, :data:`PHYSICS_ONLY_VERSIONS`: the papers' case).

    from softgrasp_gym.testing import behaviour_cases, registry_cases, check_registered_env, check_determinism

    for env_id, options in registry_cases():
        assert check_registered_env(env_id, **options) == []
    for env_id, options in behaviour_cases():  # every hand floating, the SoftHand on every arm
        check_determinism(env_id, seed=0, **options)

The PettingZoo envs (:data:`softgrasp_gym.multiagent.ENVS`) have their counterparts: every
PettingZoo test of ``pettingzoo.test`` over real episodes, for every env x hand x IMU layout x
mount (PettingZoo, the ``multiagent`` extra, is imported only by these):

    from softgrasp_gym.testing import pettingzoo_cases, check_pettingzoo_env, check_pettingzoo_determinism

    for name, options in pettingzoo_cases():
        assert check_pettingzoo_env(name, **options) == []
        check_pettingzoo_determinism(name, seed=0, **options)

:func:`scripted_grasp_run` is the creep test's procedure (``tests/test_physics.py``: how far an
object held by the scripted grasp moves in the hand), shared with the physics sweep of
``scripts/physics_v2_sweep.py``.

Stable-Baselines3 is optional: it is imported only by :func:`check_registered_env`.
"""

from __future__ import annotations

import copy
import functools
import warnings
from collections.abc import Iterable, Iterator, Mapping, Sequence
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

import softgrasp_gym  # noqa: F401  (registers the tasks)
from softgrasp_gym.controllers.scripted import ScriptedGrasp
from softgrasp_gym.envs import task_ids
from softgrasp_gym.models.arms import ARMS
from softgrasp_gym.models.hands import HANDS, make_hand
from softgrasp_gym.physics.versions import PhysicsSpec
from softgrasp_gym.tasks.grasp_lift import LIFT_TARGET

#: (substring of the warning message, why it is allowed). Anything else a checker warns
#: about is reported by :func:`check_registered_env`.
ALLOWED_WARNINGS: tuple[tuple[str, str], ...] = (
    # Gymnasium's heuristic on infinite Box bounds. IMU readings (and the privileged object
    # position) are physical quantities with no bound: with ``imu_noise=False`` or
    # saturation off nothing clips them, so any finite bound in the space would be a lie.
    (
        "A Box observation space minimum value is -infinity",
        "IMU readings are unbounded without saturation",
    ),
    (
        "A Box observation space maximum value is infinity",
        "IMU readings are unbounded without saturation",
    ),
    # SB3 guesses that every 3-D Box is an image. ``imu`` is a documented float32 time
    # series ``(window, n_imu, 6)``; SB3 only treats uint8 Boxes as images, so its
    # MultiInputPolicy flattens it and the CNN advice below does not apply.
    ("It seems that your observation imu is an image", "imu is a time series, not an image"),
    ("It seems that your observation space imu is an image", "imu is a time series, not an image"),
    ("The minimal resolution for an image is 36x36", "imu is a time series, not an image"),
    # Gymnasium's notice when a registered id has a newer version: old versions stay
    # registered, frozen, beside the new ones (GraspLift-v0 beside GraspLift-v1).
    ("You should consider upgrading to version", "old env versions stay registered and frozen"),
    # GraspPose-v0's ``voxels`` is the paper's (1, 32, 32, 32) occupancy grid, channel first
    # for a 3-D CNN; SB3's MultiInputPolicy flattens it, a custom extractor takes it as is.
    (
        "Your observation voxels has an unconventional shape",
        "voxels is a 3-D occupancy grid (channel, x, y, z) for 3-D CNNs",
    ),
)


@functools.lru_cache(maxsize=None)
def hand_layouts(hand: str) -> tuple[str, ...]:
    """IMU layouts a registered hand supports (the keys of its blueprint's ``imu_sites``)."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    wrist = spec.worldbody.add_body(name="wrist")
    return tuple(make_hand(hand).build(wrist, spec).imu_sites)


def mounts() -> tuple[str, ...]:
    """Every mount a task takes by name: the floating wrist and each registered arm."""
    return ("floating", *sorted(ARMS))


#: the papers' case: the SoftHand wearing Averta's glove on the Panda-like arm
PAPER_CASE = {"hand": "softhand", "imu_layout": "averta17", "mount": "panda"}
#: Registered envs (Gymnasium ids, PettingZoo names) that run an earlier one's task on another
#: physics and change nothing else (the same entry point and episode length; registered keyword
#: arguments that differ in ``physics`` alone, checked by ``tests/test_envs.py``; the tests of each
#: task step the new id bit for bit as the earlier one made with that physics) -> the earlier one.
#: The registry-wide checks cover them on :data:`PAPER_CASE` only: every other hand, layout and
#: mount runs the same task code through the earlier id, and each physics version through the
#: ids pinned to it that are checked on every case (v0: GraspLift-v0 and five more; v1: SlipHold-v2,
#: DualArmRecovery-v0; v2: GraspLift-v2, SlipHold-v4; v3: GraspLift-v3; ``tests/test_envs.py`` checks that each
#: version has one).
PHYSICS_ONLY_VERSIONS = {"softgrasp/GraspLift-v1": "softgrasp/GraspLift-v0",
                         "softgrasp/SlipHold-v1": "softgrasp/SlipHold-v0",
                         "softgrasp/SlipHold-v3": "softgrasp/SlipHold-v2",
                         "softgrasp/DualArmRecovery-v1": "softgrasp/DualArmRecovery-v0",
                         "softgrasp/PrimitiveSelect-v1": "softgrasp/PrimitiveSelect-v0",
                         "softgrasp/ReactiveAdapt-v1": "softgrasp/ReactiveAdapt-v0",
                         "softgrasp/ReactiveAdaptContinuous-v1": "softgrasp/ReactiveAdaptContinuous-v0",
                         "dual_arm_recovery_v1": "dual_arm_recovery_v0"}


def _cases(names: Iterable[str]) -> Iterator[tuple[str, dict[str, Any]]]:
    """``(name, options)`` for every name x hand x IMU layout of that hand x mount (the names
    of :data:`PHYSICS_ONLY_VERSIONS`: :data:`PAPER_CASE` only)."""
    for name in names:
        if name in PHYSICS_ONLY_VERSIONS:
            yield name, dict(PAPER_CASE)
            continue
        for hand in sorted(HANDS):
            for layout in hand_layouts(hand):
                for mount in mounts():
                    yield name, {"hand": hand, "imu_layout": layout, "mount": mount}


def registry_cases() -> Iterator[tuple[str, dict[str, Any]]]:
    """Yield ``(env_id, options)`` for every task x hand x IMU layout of that hand x mount
    (the ids of :data:`PHYSICS_ONLY_VERSIONS`: :data:`PAPER_CASE` only)."""
    return _cases(task_ids())


def scene_cases() -> Iterator[tuple[str, dict[str, Any]]]:
    """The cover of :func:`registry_cases` for the checkers and rendering: every task x hand x
    mount in the hand's first IMU layout (the ids of :data:`PHYSICS_ONLY_VERSIONS`: their one
    case). Another layout of a hand reads other sites of the same scene: it changes the IMU
    count, which the observation tests check on every case."""
    for env_id, options in registry_cases():
        if env_id in PHYSICS_ONLY_VERSIONS or options["imu_layout"] == hand_layouts(options["hand"])[0]:
            yield env_id, options


#: the hand that :func:`behaviour_cases` mounts on every arm (the papers' hand)
ARM_CASE_HAND = "softhand"


def behaviour_cases() -> Iterator[tuple[str, dict[str, Any]]]:
    """A smaller cover of :func:`registry_cases` for the costly behaviour checks (determinism,
    clones, divergence, reward sums, vector envs): every task x hand in its first IMU layout on
    the floating wrist, and every task x arm with the SoftHand (the ids of
    :data:`PHYSICS_ONLY_VERSIONS`: their one case). The other layouts change only which sites
    the glove reads (the checkers and observation tests still run every case)."""
    for env_id, options in scene_cases():
        if env_id in PHYSICS_ONLY_VERSIONS or options["mount"] == "floating" or options["hand"] == ARM_CASE_HAND:
            yield env_id, options


def case_id(env_id: str, options: Mapping[str, Any]) -> str:
    """Readable name of a case, e.g. ``GraspLift-v0-softhand-arapi16`` (for test ids)."""
    return "-".join([env_id.split("/")[-1], *(str(v) for v in options.values())])


def _is_allowed(message: str, allowed: Sequence[tuple[str, str]]) -> bool:
    return any(pattern in message for pattern, _ in allowed)


def check_registered_env(
    env_id: str,
    *,
    allowed: Sequence[tuple[str, str]] = ALLOWED_WARNINGS,
    check_render: bool = True,
    check_sb3: bool = True,
    **options: Any,
) -> list[warnings.WarningMessage]:
    """Run Gymnasium's and (with ``check_sb3``) SB3's ``check_env`` on ``gym.make(env_id, **options).unwrapped``.

    Also steps the wrapped env twice (Gymnasium's passive checker) and, with
    ``check_render``, checks the ``rgb_array`` render mode (needs an OpenGL backend: set
    ``MUJOCO_GL=egl`` before importing mujoco on a headless machine); ``human`` is never
    checked (it opens a window, and kills a headless process). A failing check raises.
    Returns the warnings recorded meanwhile that ``allowed`` does not cover (so a clean env
    returns ``[]``).
    """
    from gymnasium.utils.env_checker import check_env as gym_check_env
    from gymnasium.utils.passive_env_checker import env_render_passive_checker
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        env = gym.make(env_id, **options)
        try:
            env.reset(seed=0)
            for _ in range(2):  # the passive checker compares reset/step and step/step infos
                env.step(env.action_space.sample())
            gym_check_env(env.unwrapped, skip_render_check=True)
            if check_sb3:
                sb3_check_env(env.unwrapped, warn=True, skip_render_check=True)
        finally:
            env.close()
        if check_render:
            render_env = gym.make(env_id, render_mode="rgb_array", **options)
            try:
                render_env.reset(seed=0)
                env_render_passive_checker(render_env.unwrapped)
            finally:
                render_env.close()
    return [w for w in record if not _is_allowed(str(w.message), allowed)]


def assert_bit_identical(a: Any, b: Any, where: str = "") -> None:
    """Assert two (nested dict/sequence/array/scalar) values are bit for bit identical."""
    if isinstance(a, Mapping) or isinstance(b, Mapping):
        if not (isinstance(a, Mapping) and isinstance(b, Mapping)) or list(a) != list(b):
            raise AssertionError(f"{where}: keys differ: {list(a)} != {list(b)}")
        for key in a:
            assert_bit_identical(a[key], b[key], f"{where}[{key!r}]")
        return
    if isinstance(a, (str, bytes)) or a is None or isinstance(b, (str, bytes)) or b is None:
        if type(a) is not type(b) or a != b:
            raise AssertionError(f"{where}: {a!r} != {b!r}")
        return
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        if type(a) is not type(b) or len(a) != len(b):
            raise AssertionError(f"{where}: {a!r} != {b!r}")
        for i, (x, y) in enumerate(zip(a, b)):
            assert_bit_identical(x, y, f"{where}[{i}]")
        return
    x, y = np.asarray(a), np.asarray(b)
    same = type(a) is type(b) and x.dtype == y.dtype and x.shape == y.shape
    if not same or x.tobytes() != y.tobytes():
        raise AssertionError(f"{where}: {a!r} != {b!r}")


def rollout(env: gym.Env, seed: int, n_steps: int, max_resets: int | None = None) -> Iterator[tuple[Any, ...]]:
    """Reset ``env`` with ``seed`` and step it with actions from a copy of its action space
    seeded with ``seed``, resetting (unseeded) after an episode ends.

    Yields ``(obs, info)`` for the reset, then ``(obs, reward, terminated, truncated,
    info)`` per step. Unwrapped envs keep going past their time limit. With ``max_resets``
    the rollout ends at that many unseeded resets (their records yielded) even before
    ``n_steps``: random actions drop a held object within a few steps, and each reset's
    scripted hand-over costs a hundred physics steps.
    """
    space = copy.deepcopy(env.action_space)
    space.seed(seed)
    yield env.reset(seed=seed)
    resets = 0
    for _ in range(n_steps):
        result = env.step(space.sample())
        yield result
        if result[2] or result[3]:
            yield env.reset()
            resets += 1
            if resets == max_resets:
                return


def check_determinism(env_id: str, seed: int, n_steps: int = 200, max_resets: int | None = None,
                      **options: Any) -> None:
    """Two envs made with the same options and seed, stepped with the same seeded random
    actions (:func:`rollout`, ``n_steps`` and ``max_resets`` as there), must give bit-identical
    observations (IMU included), rewards, flags and infos (``reward_terms`` included). Raises
    AssertionError naming the first differing step/key.
    """
    envs = [gym.make(env_id, **options) for _ in range(2)]
    try:
        for step, (a, b) in enumerate(zip(*(rollout(env, seed, n_steps, max_resets) for env in envs))):
            assert_bit_identical(a, b, f"{env_id} {options} seed={seed} record {step} (0 = reset)")
    finally:
        for env in envs:
            env.close()


# -- PettingZoo ----------------------------------------------------------------------------
#: (substring of the warning message, why it is allowed) for :func:`check_pettingzoo_env`.
ALLOWED_PETTINGZOO_WARNINGS: tuple[tuple[str, str], ...] = (
    # PettingZoo's naming advice ("player_0"): the agents are the paper's two roles, holder
    # and helper, and their names say which arm is which.
    ("We recommend agents to be named in the format", "agents are named by their role (holder, helper)"),
    # The two roles observe and act differently by design (a glove and a grip; an arm).
    ("Agents have different observation space sizes", "the holder and the helper observe different things"),
    ("Agents have different action space sizes", "the holder and the helper act differently"),
)


def pettingzoo_envs() -> dict[str, Any]:
    """Every PettingZoo env of the suite: name -> module (``parallel_env``, ``env``, ``raw_env``)."""
    from softgrasp_gym.multiagent import ENVS

    return dict(ENVS)


def pettingzoo_cases() -> Iterator[tuple[str, dict[str, Any]]]:
    """Yield ``(name, options)`` for every PettingZoo env x hand x IMU layout of that hand x mount
    (the names of :data:`PHYSICS_ONLY_VERSIONS`: :data:`PAPER_CASE` only)."""
    return _cases(pettingzoo_envs())


class _SeededReset:
    """An env whose ``reset()`` without a seed resets with ``seed`` (everything else delegated):
    ``max_cycles_test`` resets unseeded, and an episode drawn at random may end early (a reset
    whose grasp never lifts, a physics error), which would make the check flaky."""

    def __init__(self, env: Any, seed: int) -> None:
        self._env, self._seed = env, seed

    def reset(self, seed: int | None = None, options: dict | None = None):
        return self._env.reset(seed=self._seed if seed is None else seed, options=options)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._env, name)


def _seeded(factory: Any, seed: int = 0) -> Any:
    return lambda *args, **kwargs: _SeededReset(factory(*args, **kwargs), seed)


def check_pettingzoo_env(
    name: str,
    *,
    num_cycles: int = 10,
    allowed: Sequence[tuple[str, str]] = ALLOWED_PETTINGZOO_WARNINGS,
    check_render: bool = True,
    **options: Any,
) -> list[warnings.WarningMessage]:
    """Run PettingZoo's checks on env ``name`` made with ``options``, over ``num_cycles`` cycles.

    ``parallel_api_test``, ``api_test`` (AEC), ``parallel_seed_test``, ``seed_test``,
    ``max_cycles_test`` (its unseeded resets seeded with 0) and, with ``check_render``, ``render_test`` (``rgb_array``; needs an
    OpenGL backend, ``MUJOCO_GL=egl`` on a headless machine; PettingZoo's test builds the env
    with ``render_mode="human"`` only to read its render modes, which these envs do not offer,
    so that build gets none). A failing check raises. Returns the warnings recorded meanwhile
    that ``allowed`` does not cover (a clean env returns ``[]``).
    """
    import functools
    import types

    from pettingzoo.test import api_test, max_cycles_test, parallel_api_test, parallel_seed_test, render_test, seed_test

    module = pettingzoo_envs()[name]
    parallel = functools.partial(module.parallel_env, **options)
    aec = functools.partial(module.env, **options)
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        for run in (lambda: parallel_api_test(parallel(), num_cycles=num_cycles),
                    lambda: api_test(aec(), num_cycles=num_cycles),
                    lambda: parallel_seed_test(parallel, num_cycles=num_cycles),
                    lambda: seed_test(aec, num_cycles=num_cycles),
                    lambda: max_cycles_test(types.SimpleNamespace(parallel_env=_seeded(parallel), env=_seeded(aec)))):
            run()
        if check_render:
            render_test(lambda render_mode=None: aec(render_mode=None if render_mode == "human" else render_mode))
    return [w for w in record if not _is_allowed(str(w.message), allowed)]


def check_pettingzoo_determinism(name: str, seed: int, n_steps: int = 100, **options: Any) -> None:
    """Two parallel envs made with the same options and seed, stepped with the same seeded
    random actions, must give bit-identical observations, rewards, flags and infos (resets
    after an episode ends included). Raises AssertionError naming the first differing step."""
    module = pettingzoo_envs()[name]
    envs = [module.parallel_env(**options) for _ in range(2)]
    spaces_ = [{agent: copy.deepcopy(env.action_space(agent)) for agent in env.possible_agents} for env in envs]
    try:
        records = []
        for env, action_spaces in zip(envs, spaces_):
            for i, space in enumerate(action_spaces.values()):
                space.seed(seed + i)
            run = [env.reset(seed=seed)]
            for _ in range(n_steps):
                if not env.agents:
                    run.append(env.reset())
                    continue
                run.append(env.step({agent: action_spaces[agent].sample() for agent in env.agents}))
            records.append(run)
        for step, (a, b) in enumerate(zip(*records)):
            assert_bit_identical(a, b, f"{name} {options} seed={seed} record {step} (0 = reset)")
    finally:
        for env in envs:
            env.close()


# -- the creep test's procedure ------------------------------------------------------------
CREEP_STEPS = 350  # 5 s at 70 Hz
SETTLE_STEPS = 70  # the grasp settles from the lift's deceleration for 1 s before creep counts


def scripted_grasp_run(obj: str, grasp: str, mass: float, seed: int, effort: float | None = None,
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
