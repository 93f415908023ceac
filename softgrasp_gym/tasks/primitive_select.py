"""``softgrasp/PrimitiveSelect-v0``: choose the chapter's approach primitive for an object."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from gymnasium import spaces

from softgrasp_gym.controllers.covariation import CovariationChooser, load_templates
from softgrasp_gym.controllers.primitives import PRIMITIVE_NAMES, PRIMITIVES
from softgrasp_gym.models.household import draw_configuration
from softgrasp_gym.models.objects import OBJECTS
from softgrasp_gym.physics.slip import SlipVibration
from softgrasp_gym.tasks.chapter import HOME, ChapterTask, one_hot

N_DESCRIPTOR = 8


def object_descriptor(object_name: str, yaw: float, mass: float, friction: float) -> np.ndarray:
    """What a vision system would tell of an object (float32, 8): its bounding box at rest
    (m: length and width of its footprint, longer first, and height), the direction of its
    footprint's longer side (cos 2a, sin 2a of its yaw ``a``; a box's 180 deg symmetry), the
    share of the box its volume fills, its mass (kg) and surface friction."""
    obj = OBJECTS[object_name]
    lo = np.min([np.array([p.pos[0], p.pos[1], p.centre_z]) - p.half_extents for p in obj.parts], axis=0)
    hi = np.max([np.array([p.pos[0], p.pos[1], p.centre_z]) + p.half_extents for p in obj.parts], axis=0)
    size = hi - lo
    along = yaw if size[0] >= size[1] else yaw + math.pi / 2
    fill = sum(p.volume for p in obj.parts) / float(np.prod(size))
    return np.array([max(size[0], size[1]), min(size[0], size[1]), size[2], math.cos(2 * along), math.sin(2 * along),
                     min(fill, 1.0), mass, friction], dtype=np.float32)


class PrimitiveSelect(ChapterTask):
    """Pick one of the chapter's nine approach primitives for an object; the primitive, its
    contact reaction and the soft hand's closure do the rest.

    The chapter's high level (Della Santina et al.): a classifier picks, from the object, the
    primitive a person would use (Top, Top-left, Top-right, Bottom, Pinch, Pinch-left,
    Pinch-right, Slide, Lateral); the medium level approaches along the primitive's ``d`` at
    its ``Q0`` until the fingertip IMUs feel the contact, reacts (covariation adaptation for
    Top-type and Lateral with the shipped recordings, the chapter's motions for Bottom and
    Slide, none for the pinches) and closes (:mod:`softgrasp_gym.controllers.primitives`,
    :mod:`~softgrasp_gym.controllers.reactions`; frames and quaternion convention there and
    in docs/primitives/CONVENTION.md).

    Each episode draws an object (default: the household training objects, ``objects=
    "household_test"`` for the 24 unseen ones) and a configuration: its yaw, a localisation
    error up to 15 mm (the start is planned where the object is believed to be) and the
    human label (``info["configuration"]``). The hand waits above the table's corner, out of
    the object's view. The first action chooses the primitive: the hand is placed at the
    primitive's start (the free-space transfer is not simulated: the scene settles again for
    0.3 s with the hand there) and the episode plays itself out at 70 Hz; later actions are
    ignored. A primitive whose start the mount cannot reach (``mount="panda"``: Lateral, whose
    dorsum faces away from the arm) is flagged in ``obs["available"]``; choosing it ends the
    episode at once, a failure (``info["unavailable"]``).

    Observation modes: the object ``descriptor`` is always observed (:func:`object_descriptor`);
    depth and RGB images of the object come from the ``ObjectView`` wrapper
    (``softgrasp_gym.wrappers.primitives``).

    Action space:
        ``Discrete(9)``: the primitive, in the chapter's order (``PRIMITIVE_NAMES``); a
        non-integer or out-of-range value raises ``ValueError``.

    Observation space (``Dict``):
        as GraspLift-v0 (``imu``, ``closure``, ``effort``, ``wrist_pos``, ``wrist_quat``),
        plus ``descriptor`` (8, float32), ``available`` (9, 0/1: reachable primitives),
        ``primitive`` (9, one-hot of the chosen primitive, zeros before) and ``decided``
        (0 before the choice, 1 after).

    Reward: ``success`` (1 once: the object lifted 12 cm and held 5 s).

    Termination:
        ``terminated`` on success, on a drop (once held: not touched, on the table or below
        6 cm), when the object leaves the table, or on an unavailable primitive.
        ``truncated`` at 1400 steps (20 s) or on a physics error.

    Info: ``object``, ``mass``, ``friction``, ``scenario``, ``scenario_params``, ``time``,
    ``imu_clean``, ``labels`` (as GraspLift-v0, ``action_primitive`` included: the
    DeepDynamicHand primitive the hand executes, not the chosen approach primitive),
    ``reward_terms``, ``configuration`` (yaw, error, label), ``primitive``, ``grasp_phase``, ``detected`` (whether the glove felt the contact),
    ``detection_step``, ``adaptation`` (index of the covariation choice, or None),
    ``held_time``, ``dropped``, ``unavailable``, ``is_success``.

    Version history:
        v0: first release.
    """

    option_defaults = {"objects": "household_train"}

    def __init__(self, options) -> None:
        super().__init__(options)
        hand = self.sim.compiled(options.objects[0]).blueprint.hand.name
        for p in PRIMITIVES:  # a clear error now, not at the first covariation primitive
            if p.reaction == "covariation":
                load_templates(hand, p.name)

    def action_space(self) -> spaces.Discrete:
        return spaces.Discrete(len(PRIMITIVES))

    def observation_space(self) -> spaces.Dict:
        entries = dict(super().observation_space().spaces)
        entries["descriptor"] = spaces.Box(-np.inf, np.inf, shape=(N_DESCRIPTOR,), dtype=np.float32)
        entries["available"] = spaces.Box(0.0, 1.0, shape=(len(PRIMITIVES),), dtype=np.float32)
        entries["primitive"] = spaces.Box(0.0, 1.0, shape=(len(PRIMITIVES),), dtype=np.float32)
        return spaces.Dict(entries)

    def initial_wrist(self, object_name: str, rng: np.random.Generator) -> dict[str, Any]:
        self.config = draw_configuration(object_name, rng)
        return {"object_yaw": self.config.yaw, "wrist_pos": HOME.copy(), "wrist_quat": np.array([1.0, 0.0, 0.0, 0.0])}

    def start(self, rng: np.random.Generator) -> None:
        super().start(rng)
        self._rng = rng
        name = self.episode["object"]
        self._starts = [self.plan_start(p, name, self.config) for p in PRIMITIVES]
        self.available = np.array([self.reachable(name, pos, quat) for pos, quat, _ in self._starts], dtype=np.float32)
        self.descriptor = object_descriptor(name, self.config.yaw, self.episode["mass"], self.episode["friction"])
        self._chooser: CovariationChooser | None = None

    @property
    def decided(self) -> bool:
        return self.primitive is not None or self._unavailable

    def before_step(self, action: np.ndarray) -> float:
        if not self.decided:
            self._choose(int(action))
        return self.grasp_step()

    def _choose(self, index: int) -> None:
        p = PRIMITIVES[index]
        if not self.available[index]:
            self._unavailable = True
            self.primitive = p
            return
        pos, quat, travel = self._starts[index]
        # the planner carries the hand to the start through free space; the scene settles again
        self.sim.reset(self._rng, [self.placement()], {self.sim.hand_names[0]: (pos, quat)})
        self.scenario.setup(self.sim)
        if self.options.slip_vibration is not False:
            spec = None if self.options.slip_vibration is True else self.options.slip_vibration
            vibration = SlipVibration(spec, randomize=True)
            vibration.reset(self._rng)
            self.sim.perturbations.append(vibration)
        self.labeler.reset()
        self.primitive_labeler.reset()
        self.labels = self.labeler.update(self.sim)
        if p.reaction == "covariation":
            self._chooser = CovariationChooser(self.sim.blueprint.hand.name, p.name, self.control_dt)
        self.begin_grasp(self.episode["object"], p, travel, self._chooser)

    def task_info(self) -> dict[str, Any]:
        info = super().task_info()
        info["adaptation"] = None if self._chooser is None else self._chooser.last
        return info

    def observation(self) -> dict[str, np.ndarray]:
        obs = super().observation()
        obs["descriptor"] = self.descriptor.copy()
        obs["available"] = self.available.copy()
        chosen = None if self.primitive is None else PRIMITIVE_NAMES.index(self.primitive.name)
        obs["primitive"] = one_hot(chosen, len(PRIMITIVES))
        return obs


