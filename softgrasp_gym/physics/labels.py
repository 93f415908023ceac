"""Ground-truth grasp labels computed from the simulation state (never from a scenario).

Per sample (70 Hz):

- ``phase``: ``approach`` (object untouched), ``contact`` (touched, hand not closing),
  ``closing`` (touched, closure command on, object on the table), ``lifting`` (off the
  table, in the hand, wrist rising), ``holding`` (off the table, in the hand, wrist not
  rising), ``dropped`` (after the drop; sticky).
- lift start (paper 2's trial start): the first sample at which the arm's wrist target is
  ``lift_rise`` above its lowest point while the closing hand touched the object.
- slip onset: the first sample after the lift start at which the object's pose in the palm
  frame departs from its pose at the lift start by more than ``slip_distance`` (centre of
  mass) or ``slip_rotation``, or at which the object in the hand holds the wrist
  ``held_back_lag`` below the arm's target (object and hand held back together).
- drop: paper 2's rule, the hand-object distance (palm centre to object centre of mass)
  grows by ``drop_step`` over its previous sample (and is by then ``2 drop_step`` beyond
  its value at the lift start, so a quick settling jolt is not a drop); also when the object, off the table, is
  no longer touched and has moved ``drop_step`` away from the hand, or when it is back on
  the table after rising ``lifted_height``. A drop without an earlier onset sets the onset
  at the drop.
- direction at onset: ``central`` when the displacement lies mostly in the long fingers'
  flexion plane (palm x-z), ``lateral`` when it is mostly across them (palm y).

Per trial (non-causal, :meth:`GraspLabeler.finish`): a trial fails when the object was
dropped, is no longer held at the end, ends ``lost_distance`` away from where the grasp
held it at the lift start, rose less than half as much as the arm, or still holds the wrist
``held_back_lag`` below the arm's target at the end (held back, e.g. by a tether that the
grasp does not let go of: the arm stalls with the object in the hand); ``Y`` is 0 before the onset and 1 from the onset
on for failures, all zeros for successes (Arapi 2020); the 3-class label is success,
central or lateral slip (Averta 2021), or ``None`` for a failure with no detected slip
(e.g. the object was never lifted), which the 3-class protocols leave out.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from softgrasp_gym.sim.scalar import clip, norm

PHASES = ("approach", "contact", "closing", "lifting", "holding", "dropped")
DIRECTIONS = ("central", "lateral")
CLASSES_2 = ("success", "failure")
CLASSES_3 = ("success", "central", "lateral")


@dataclasses.dataclass(frozen=True)
class LabelSpec:
    """Thresholds of the labeller (m, rad, m/s, closure command in [0, 1])."""

    slip_distance: float = 0.005
    slip_rotation: float = 0.08
    drop_step: float = 0.005
    rising_speed: float = 0.01
    closing_command: float = 0.05
    lift_rise: float = 0.005  # arm's wrist target above its lowest point in contact = lift start
    lifted_height: float = 0.02  # object rise above rest after which "back on the table" is a drop
    lost_distance: float = 0.02  # displacement in the palm frame at the end that is a failure
    held_back_lag: float = 0.015  # wrist this far below its rising target: the object holds it

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if not value > 0:
                raise ValueError(f"LabelSpec.{field.name}={value} must be positive")


def slip_direction(displacement: np.ndarray) -> str:
    """``central`` if a palm-frame displacement lies mostly in the x-z plane, else ``lateral``."""
    across = abs(float(displacement[1]))
    along = float(np.hypot(displacement[0], displacement[2]))
    return "central" if along >= across else "lateral"


@dataclasses.dataclass(frozen=True)
class TrialLabels:
    """Whole-trial labels."""

    failed: bool
    lift_time: float | None
    onset_time: float | None
    drop_time: float | None
    direction: str | None
    class2: str
    class3: str | None
    onset_index: int | None  # sample index of the onset (failures only)


class GraspLabeler:
    """Tracks one episode and labels every sample from the simulation state."""

    def __init__(self, spec: LabelSpec | None = None) -> None:
        self.spec = spec or LabelSpec()
        self.reset()

    def reset(self) -> None:
        self.phase = "approach"
        self.lift_time: float | None = None
        self._lift_index: int | None = None
        self.onset_time: float | None = None
        self.onset_index: int | None = None
        self.drop_time: float | None = None
        self.direction: str | None = None
        self._reference: tuple[np.ndarray, np.ndarray] | None = None
        self._previous_distance: float | None = None
        self._previous_height: float | None = None
        self._index = -1
        self._lowest_target = np.inf
        self._rest_height: float | None = None
        self._lifted = False
        self._final_displacement = 0.0
        self._heights_at_lift: tuple[float, float] | None = None
        self._rise = (0.0, 0.0)  # arm target and object rise since the lift start
        self._held_back = False  # the latest sample: in the hand, holding the wrist back

    def update(self, sim) -> dict:
        """Label the latest sample of ``sim``; returns the per-sample labels."""
        s = self.spec
        self._index += 1
        t = sim.time
        touched, on_table = sim.touch()
        com, rotation = sim.object_com_in_palm()
        distance = norm(com)
        wrist_height = sim.wrist_height()
        rising = (
            self._previous_height is not None
            and (wrist_height - self._previous_height) / sim.control_dt > s.rising_speed
        )
        closing = sim.closure_command() >= s.closing_command
        in_hand = touched and not on_table
        target_height = float(sim.wrist_target()[0][2])
        if touched and closing:
            self._lowest_target = min(self._lowest_target, target_height)
        object_height = sim.object_com_height()
        if self.lift_time is None and target_height - self._lowest_target > s.lift_rise:
            self.lift_time, self._lift_index = t, self._index
            self._reference = (com, rotation)
            self._heights_at_lift = (target_height, object_height)
        if self._heights_at_lift is not None:
            self._rise = (
                target_height - self._heights_at_lift[0],
                object_height - self._heights_at_lift[1],
            )
        self._rest_height = object_height if self._rest_height is None else self._rest_height
        self._lifted = self._lifted or object_height - self._rest_height > s.lifted_height
        if self._reference is not None and self.drop_time is None:
            self._track_reference(sim, t, com, rotation, distance, touched, on_table, wrist_height, target_height)
        self._previous_distance, self._previous_height = distance, wrist_height
        if self.drop_time is not None:
            self.phase = "dropped"
        elif in_hand:
            self.phase = "lifting" if rising else "holding"
        elif touched:
            self.phase = "closing" if closing else "contact"
        else:
            self.phase = "approach"
        return {
            "phase": self.phase,
            "slipping": self.onset_time is not None,
            "slip_onset": self.onset_time,
            "drop_time": self.drop_time,
            "slip_direction": self.direction,
        }

    def _track_reference(self, sim, t: float, com: np.ndarray, rotation: np.ndarray, distance: float,
                         touched: bool, on_table: bool, wrist_height: float, target_height: float) -> None:
        """After the lift start, until the drop: the slip onset and the drop."""
        s = self.spec
        ref_com, ref_rot = self._reference
        displacement = com - ref_com
        self._final_displacement = norm(displacement)
        angle = _rotation_angle(ref_rot.T @ rotation)
        held_back = target_height - wrist_height > s.held_back_lag
        self._held_back = held_back and touched
        if self.onset_time is None and (self._final_displacement > s.slip_distance or angle > s.slip_rotation):
            self._set_onset(t, displacement)
        elif self.onset_time is None and held_back and touched:
            # the object holds the hand back (e.g. a taut tether): the failure has begun,
            # the object pulling the hand down relative to the arm
            palm_rotation = sim.palm_frame()[1]
            self._set_onset(t, palm_rotation.T @ np.array([0.0, 0.0, -1.0]))
        grown = (
            self._previous_distance is not None
            and distance - self._previous_distance >= s.drop_step
            and distance - norm(ref_com) >= 2.0 * s.drop_step
        )
        lost = not touched and not self._near(com, ref_com)
        if grown or lost or (on_table and self._lifted):
            self.drop_time = t
            if self.onset_time is None:
                self._set_onset(t, displacement)

    def _near(self, com: np.ndarray, reference: np.ndarray) -> bool:
        return norm(com - reference) < self.spec.drop_step

    def _set_onset(self, t: float, displacement: np.ndarray) -> None:
        self.onset_time, self.onset_index = t, self._index
        self.direction = slip_direction(displacement)

    def finish(self, held_at_end: bool) -> TrialLabels:
        """Whole-trial labels once the trial is over; ``held_at_end``: in the hand, off the table."""
        displaced = self._final_displacement > self.spec.lost_distance
        arm_rise, object_rise = self._rise
        left_behind = arm_rise > 2.0 * self.spec.lifted_height and object_rise < 0.5 * arm_rise
        failed = self.drop_time is not None or not held_at_end or displaced or left_behind or self._held_back
        if failed and self.onset_time is None:
            # held to the end of the record but not off the table, or never lifted at all
            # not held at the end without a detected slip (e.g. never lifted): the failure
            # is known from the lift start (or the first sample), its direction is not
            self.onset_time = self.lift_time if self.lift_time is not None else 0.0
            self.onset_index = self._lift_index if self._lift_index is not None else 0
        return TrialLabels(
            failed=failed,
            lift_time=self.lift_time,
            onset_time=self.onset_time if failed else None,
            drop_time=self.drop_time,
            direction=self.direction if failed else None,
            class2="failure" if failed else "success",
            class3=(self.direction if failed else "success"),  # None: failure of unknown direction
            onset_index=self.onset_index if failed else None,
        )


def _rotation_angle(rotation: np.ndarray) -> float:
    cos = (rotation.trace() - 1.0) / 2.0
    return float(np.arccos(clip(cos, -1.0, 1.0)))


def per_sample_labels(n_samples: int, labels: TrialLabels) -> np.ndarray:
    """Arapi's Y: zeros, then ones from the onset on for a failure (uint8, length n)."""
    y = np.zeros(n_samples, dtype=np.uint8)
    if labels.failed and labels.onset_index is not None:
        y[labels.onset_index :] = 1
    return y
