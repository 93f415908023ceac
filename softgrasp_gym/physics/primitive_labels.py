"""Ground-truth action primitives (DeepDynamicHand's rest, approach, close, slide, flip, edge)
of one hand, per sample, from the simulation state.

DeepDynamicHand (Arapi et al. 2018) labels every video frame of a human grasp with the
primitive being executed. :class:`PrimitiveLabeler` labels each sample from the hand-object
and object-table contacts, the object's pose and centre of mass, the wrist's motion and the
closure command (thresholds: :class:`PrimitiveLabelSpec`, defaults in parentheses). A pushed
object hops and stick-slips, so its contacts flicker from one sample to the next: a
hand-object or object-table contact counts as present for ``hold`` (0.1 s) after the last
sample that had it, and the object *slides* when its centre of mass moved horizontally by more
than ``slide_speed * slide_window`` (0.02 m/s x 0.2 s = 4 mm) over the last ``slide_window``.
The wrist *moves* when its pose target (the mocap target, or the arm's Cartesian reference)
moved faster than ``rest_speed`` (0.01 m/s) or turned faster than ``rest_rotation`` (0.1
rad/s) since the previous sample: an arm that sways about a still target (up to 0.13 m/s,
measured on DualArmRecovery's helper) is at rest. The fingers *close* when the closure
encoder rose faster than ``close_speed`` (0.5 closure/s) since the previous sample. That
history is the labeller's only memory (cleared by :meth:`PrimitiveLabeler.reset`). The first
rule that holds wins:

1. ``flip``: the hand touches the object, the object touches the table and its body ``z``
   axis (up at rest: every object is placed upright) is tilted by more than ``flip_tilt``
   (30 deg) from the vertical: the object is being turned over against the table.
2. ``slide``: the hand touches the object, the object touches the table and slides, and the
   closure command is below ``closing_command`` (0.05): the open hand drags or pushes the object
   along the table.
3. ``edge``: the hand touches the object, the object touches the table and its centre of mass
   is within ``edge_distance`` (8 cm) of the table's edge (horizontally): the object is handled, or
   grasped, where it overhangs or nearly overhangs the edge.
4. ``close``: the closure command is at least ``closing_command`` and the hand touches the
   object or its fingers close: the hand closes (on the object, or still short of it), or
   holds the object closed (lifting, holding).
5. ``approach``: the hand touches the object without closing on it, or touches nothing and its
   wrist moves.
6. ``rest``: the hand touches nothing and its wrist does not move.

A dropped object, once the hand no longer touches it, is ``rest`` or ``approach`` by the
wrist's motion: the six primitives have no "release".
"""

from __future__ import annotations

import collections
import dataclasses
import math

import numpy as np

from softgrasp_gym.sim.scalar import norm

PRIMITIVES = ("rest", "approach", "close", "slide", "flip", "edge")


@dataclasses.dataclass(frozen=True)
class PrimitiveLabelSpec:
    """Thresholds of :class:`PrimitiveLabeler` (s, m/s, rad/s, rad, m, closure command in [0, 1])."""

    hold: float = 0.1
    slide_window: float = 0.2
    slide_speed: float = 0.02
    rest_speed: float = 0.01
    rest_rotation: float = 0.1
    close_speed: float = 0.5
    flip_tilt: float = math.radians(30.0)
    edge_distance: float = 0.08
    closing_command: float = 0.05  # as physics.labels.LabelSpec's

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"PrimitiveLabelSpec.{field.name}={value!r} must be finite and positive")


def object_tilt(quat: np.ndarray) -> float:
    """Angle (rad) between an object's body ``z`` axis and the world vertical (quat wxyz)."""
    x, y = float(quat[1]), float(quat[2])
    up = 1.0 - 2.0 * (x * x + y * y)  # world z component of the body z axis
    return math.acos(max(-1.0, min(1.0, up)))


class PrimitiveLabeler:
    """Labels the samples of one hand (default: the scene's only hand) and the scene's object.

    :meth:`update` is idempotent per sample (a second call at the same ``sim.time`` returns
    the same label), so it may be called wherever an ``info`` is assembled; call
    :meth:`reset` after every ``sim.reset``.
    """

    def __init__(self, spec: PrimitiveLabelSpec | None = None, hand: str | None = None) -> None:
        self.spec = spec or PrimitiveLabelSpec()
        self.hand = hand
        self.reset()

    def reset(self) -> None:
        """Forget the held contacts and the object's track (a new episode, or a new scene)."""
        self._time: float | None = None
        self._touched = self._on_table = -math.inf
        self._track: collections.deque[tuple[float, np.ndarray]] = collections.deque()
        self._target: tuple[np.ndarray, np.ndarray] | None = None
        self._closure: float | None = None
        self.label = "rest"

    def update(self, sim) -> str:
        """The primitive of the latest sample of ``sim``, one of :data:`PRIMITIVES`."""
        t, s = sim.time, self.spec
        if t == self._time:
            return self.label
        elapsed, self._time = (0.0 if self._time is None else t - self._time), t
        touching, on_table = sim.touch(self.hand)
        if touching:
            self._touched = t
        if on_table:
            self._on_table = t
        com = sim.object_com()
        self._track.append((t, com[:2].copy()))
        while self._track[0][0] < t - s.slide_window - 1e-9:
            self._track.popleft()
        sliding = norm(com[:2] - self._track[0][1]) > s.slide_speed * s.slide_window
        touched, held_on_table = t - self._touched <= s.hold + 1e-9, t - self._on_table <= s.hold + 1e-9
        pos, quat = sim.wrist_target(self.hand)
        closure = sim.closure(self.hand)
        moving = fingers_closing = False
        if self._target is not None:
            turn = 2.0 * math.acos(min(1.0, abs(float(quat.dot(self._target[1])))))
            shift = norm(pos - self._target[0])
            moving = shift > s.rest_speed * elapsed or turn > s.rest_rotation * elapsed
            fingers_closing = closure - self._closure > s.close_speed * elapsed
        self._target, self._closure = (pos.copy(), quat.copy()), closure
        self.label = self._rule(sim, com, touched, held_on_table, sliding, moving, fingers_closing)
        return self.label

    def _rule(self, sim, com: np.ndarray, touched: bool, on_table: bool, sliding: bool, moving: bool,
              fingers_closing: bool) -> str:
        s = self.spec
        closing = sim.closure_command(self.hand) >= s.closing_command
        if closing and fingers_closing and not touched:
            return "close"
        if touched:
            if on_table:
                if object_tilt(sim.object_pose()[1]) > s.flip_tilt:
                    return "flip"
                if sliding and not closing:
                    return "slide"
                half = sim.scene.table_half_size
                if min(half[0] - abs(float(com[0])), half[1] - abs(float(com[1]))) < s.edge_distance:
                    return "edge"
            return "close" if closing else "approach"
        return "approach" if moving else "rest"
