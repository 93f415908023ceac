"""``softgrasp/ReactiveAdapt-v0`` and ``ReactiveAdaptContinuous-v0``: adapt the wrist to the
contact the glove felt, before the soft hand closes."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from softgrasp_gym.controllers.covariation import BASIS, COVARIATION_PRIMITIVES, N_ADAPTATIONS
from softgrasp_gym.controllers.primitives import primitive
from softgrasp_gym.controllers.reactions import GraspTiming
from softgrasp_gym.models.household import KINDS, TEST_OBJECTS, TRAIN_OBJECTS, draw_configuration
from softgrasp_gym.sim import PhysicsError
from softgrasp_gym.tasks.chapter import ChapterTask, one_hot

def covariation_objects(split: str) -> tuple[str, ...]:
    """Household objects of a split whose kind's human labels react by covariation."""
    kinds = {k.name for k in KINDS if any(label in COVARIATION_PRIMITIVES for _, label in k.labels)}
    return tuple(o.spec.name for o in (TRAIN_OBJECTS if split == "train" else TEST_OBJECTS) if o.kind in kinds)


#: ReactiveAdapt's default objects: the training objects that react by covariation.
DEFAULT_OBJECTS = covariation_objects("train")
MAX_ADAPTATION = 0.04  # m per axis of the continuous adaptation (the basis' largest move)
MAX_DIVERGED_DRAWS = 10
FALLBACK_PRIMITIVE = "top"
PROFILE_SAMPLES = round(GraspTiming().profile_time * 70.0)


class ReactiveAdapt(ChapterTask):
    """Choose the wrist adaptation after the glove felt the contact; the hand then closes.

    The chapter's reactive grasp for Top-type and Lateral primitives: on contact, one of 13
    basis adaptation movements is executed (the covariation rule picks it from the
    fingertip profile, :mod:`softgrasp_gym.controllers.covariation`), then the hand closes,
    lifts the object 12 cm and must hold it 5 s. Here the agent picks it.

    Each episode draws an object (default: the household training objects of the kinds
    labelled Top, Top-left, Top-right or Lateral, :func:`covariation_objects`; the unseen
    ones: ``objects=covariation_objects("test")``) and a configuration (yaw, a localisation error
    up to 15 mm, the human label). The primitive is the human label when it reacts by
    covariation (Top, Top-left, Top-right, Lateral) and the mount reaches its start, else
    Top. In ``reset``, after the settle, the primitive approaches until the fingertip
    detector fires (or its approach runs out, ``info["detected"]`` False) and records the
    profile ``a(t)`` for 0.2 s; a pre-roll that diverges is redrawn (RuntimeError after 10
    in a row). The first action is the adaptation; the wrist moves across the approach by
    it while advancing to the aim point, then the hand closes, lifts and holds. Later
    actions are ignored.

    Action space:
        ``Discrete(13)`` (ReactiveAdapt-v0): the basis adaptation ``BASIS[i]`` (none, 20 mm in
        eight directions, 40 mm along the four axes, in the approach plane's basis: the
        fingers' direction across ``d``, then ``d`` x it). ``Box(-1, 1, (2,), float32)``
        (ReactiveAdaptContinuous-v0): the move itself, 1 = 40 mm per axis (clipped).

    Observation space (``Dict``):
        as GraspLift-v0, plus ``profile`` (``(14 * n_fingers,)`` float32: the fingertip
        profile ``(14, n_fingers)``, m/s^2, signed, flattened time-major), ``primitive`` (4, one-hot over Top, Top-left, Top-right, Lateral),
        ``detected`` (1 if the glove felt the contact) and ``decided``.

    Reward: ``success`` (1 once: lifted 12 cm and held 5 s).

    Termination:
        ``terminated`` on success, on a drop or when the object leaves the table;
        ``truncated`` at 1100 steps or on a physics error.

    Info: as PrimitiveSelect-v0 (``labels`` with ``action_primitive``, ``configuration``,
    ``primitive``, ``grasp_phase``,
    ``detected``, ``detection_step``, ``held_time``, ``dropped``, ``is_success``), plus
    ``adaptation`` (the move, m), ``draws`` and ``reset_steps``.

    Version history:
        v0: first release.
    """

    option_defaults = {"objects": DEFAULT_OBJECTS}
    continuous = False

    def action_space(self) -> spaces.Space:
        if self.continuous:
            return spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        return spaces.Discrete(N_ADAPTATIONS)

    def observation_space(self) -> spaces.Dict:
        entries = dict(super().observation_space().spaces)
        entries["profile"] = spaces.Box(-np.inf, np.inf, shape=(PROFILE_SAMPLES * self.n_tips,), dtype=np.float32)
        entries["primitive"] = spaces.Box(0.0, 1.0, shape=(len(COVARIATION_PRIMITIVES),), dtype=np.float32)
        entries["detected"] = spaces.Box(0.0, 1.0, shape=(1,), dtype=np.float32)
        return spaces.Dict(entries)

    def initialize_episode(self, rng: np.random.Generator) -> None:
        """Draw episodes until the pre-roll runs without a physics error."""
        for draws in range(1, MAX_DIVERGED_DRAWS + 1):
            super().initialize_episode(rng)
            if not self._preroll_error:
                self.episode["draws"] = draws
                return
        raise RuntimeError(f"the approach diverged in {MAX_DIVERGED_DRAWS} draws in a row: {self._preroll_error}")

    def initial_wrist(self, object_name: str, rng: np.random.Generator) -> dict[str, Any]:
        self.config = draw_configuration(object_name, rng)
        self._plan = None
        for name in (self.config.label, FALLBACK_PRIMITIVE):
            if name in COVARIATION_PRIMITIVES:
                pos, quat, travel = self.plan_start(primitive(name), object_name, self.config)
                if self.reachable(object_name, pos, quat):
                    self._plan = (primitive(name), pos, quat, travel)
                    break
        if self._plan is None:
            raise ValueError(f"the mount reaches no covariation primitive's start for {object_name!r}")
        return {"object_yaw": self.config.yaw, "wrist_pos": self._plan[1], "wrist_quat": self._plan[2]}

    def start(self, rng: np.random.Generator) -> None:
        super().start(rng)
        p, _, _, travel = self._plan
        self.episode["primitive"] = p.name
        self.begin_grasp(self.episode["object"], p, travel)
        self._reset_steps = 0
        self._preroll_error = ""
        while not self.grasp.needs_adaptation:
            self.grasp.command()
            try:
                self.sim.step(0.0)
            except PhysicsError as error:
                self._preroll_error = str(error)
                return
            self.after_step()
            self._reset_steps += 1

    @property
    def decided(self) -> bool:
        return self.grasp.adaptation is not None

    def before_step(self, action: np.ndarray) -> float:
        if not self.decided:
            move = np.asarray(action, dtype=float) * MAX_ADAPTATION if self.continuous else BASIS[int(action)]
            self.grasp.set_adaptation(move)
        return self.grasp_step()

    def task_info(self) -> dict[str, Any]:
        info = super().task_info()
        adaptation = self.grasp.adaptation if self.grasp is not None else None
        info["adaptation"] = None if adaptation is None else adaptation.tolist()
        info["draws"] = self.episode.get("draws", 1)
        info["reset_steps"] = self._reset_steps
        return info

    def observation(self) -> dict[str, np.ndarray]:
        obs = super().observation()
        obs["profile"] = self.grasp.profile.astype(np.float32).ravel()
        obs["primitive"] = one_hot(COVARIATION_PRIMITIVES.index(self.primitive.name), len(COVARIATION_PRIMITIVES))
        obs["detected"] = np.array([float(bool(self.grasp.detected))], dtype=np.float32)
        return obs


class ReactiveAdaptContinuous(ReactiveAdapt):
    __doc__ = ReactiveAdapt.__doc__
    continuous = True
