"""Executing a primitive: approach until the glove feels the contact, react, close, lift, hold.

:class:`PrimitiveGrasp` plays the chapter's medium level on a :class:`~softgrasp_gym.sim.
GraspSimulation`, one control period per :meth:`~PrimitiveGrasp.command` /
:meth:`~PrimitiveGrasp.observe` pair. Phases:

1. ``approach``: ``x(t) = x0 + d v t`` at the start orientation, until the fingertip
   detector (:class:`~softgrasp_gym.sensors.contact.FingertipContactDetector`) fires, or
   until the palm centre is ``overshoot`` past its aim point (``detected`` False).
2. ``sense``: the wrist holds still for ``profile_time`` (the chapter's ``T``) while the
   fingertip profile ``a(t)`` is recorded.
3. ``decide``: the reaction is chosen. Covariation primitives need an adaptation: from the
   ``chooser`` given at construction, or from :meth:`~PrimitiveGrasp.set_adaptation` (an
   agent's choice); until then the wrist holds still.
4. ``react``: the primitive's reaction (the chapter's, all in the world frame):

   * top, top-left, top-right, lateral (``covariation``): the chosen adaptation, a move of
     the wrist across ``d`` while it advances along ``d`` to the aim point (where the
     object's localisation puts it) and ``press`` beyond, in ``adaptation_time``;
   * bottom: turn pi/3 about ``x`` (about the palm centre), then 300 mm along ``y``;
   * pinches (``none``): nothing;
   * slide: press 10 mm past the contact (the palm on the object's top, where its
     localisation puts it: the thumb of a soft hand touches the table first), slide along the fingers' horizontal
     direction until the palm centre is ``edge_margin`` from the table edge, release the
     10 mm, then 100 mm along ``x`` and 50 mm along ``z`` while turning pi/12 about ``y``.
5. ``close`` (closure command 1 for ``close_time``), ``lift`` (``lift_height`` at
   ``lift_speed``), ``hold`` (``hold_time``), then ``done``.

Wrist motions go through :func:`~softgrasp_gym.controllers.wrist.move_wrist` as per-step
displacements of a planned trajectory (feed-forward, like the scripted grasp): the mount's
impedance follows them, bounded in speed and in lead, whatever the mount.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import mujoco
import numpy as np

from softgrasp_gym.controllers.primitives import Primitive
from softgrasp_gym.controllers.wrist import MAX_WRIST_ROTATION_SPEED, MAX_WRIST_SPEED, move_wrist, rotate_quat
from softgrasp_gym.sensors.contact import ContactDetectorSpec, FingertipContactDetector, contact_profile

PHASES = ("approach", "sense", "decide", "react", "close", "lift", "hold", "done")
#: The chapter's reaction magnitudes (m, rad).
BOTTOM_TURN = math.pi / 3
BOTTOM_PUSH = 0.300
SLIDE_PRESS = 0.010
SLIDE_FINAL_SHIFT = (0.100, 0.0, 0.050)
SLIDE_FINAL_TURN = math.pi / 12


@dataclasses.dataclass(frozen=True)
class GraspTiming:
    """Speeds (m/s, rad/s), durations (s) and distances (m) of :class:`PrimitiveGrasp`."""

    approach_speed: float = 0.08
    overshoot: float = 0.05
    profile_time: float = 0.2
    adaptation_time: float = 0.5
    press: float = 0.005
    translation_speed: float = 0.10
    rotation_speed: float = 1.0
    edge_margin: float = 0.06
    close_time: float = 1.2
    lift_height: float = 0.12
    lift_speed: float = 0.10
    hold_time: float = 5.0
    detector: ContactDetectorSpec = ContactDetectorSpec()

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if field.name != "detector" and not (np.isfinite(value) and value >= 0):
                raise ValueError(f"GraspTiming.{field.name} must be finite and >= 0, got {value!r}")
        for name in ("approach_speed", "translation_speed", "rotation_speed", "lift_speed"):
            if getattr(self, name) <= 0:
                raise ValueError(f"GraspTiming.{name} must be > 0, got {getattr(self, name)!r}")


@dataclasses.dataclass(frozen=True)
class Segment:
    """A wrist motion: over ``duration`` s the wrist target moves by ``shift`` (world, m) and
    turns by ``turn`` (world rotation vector, rad) about ``pivot`` (``"wrist"`` or ``"palm"``)."""

    duration: float
    shift: tuple[float, float, float] = (0.0, 0.0, 0.0)
    turn: tuple[float, float, float] = (0.0, 0.0, 0.0)
    pivot: str = "wrist"
    closure: float = 0.0


def approach_basis(p: Primitive, hand_rot: np.ndarray) -> np.ndarray:
    """Orthonormal ``(2, 3)`` basis of the plane across ``d``: the fingers' direction projected
    on it, then ``d`` x that."""
    d = np.asarray(p.d, dtype=float)
    first = hand_rot[:, 0] - (hand_rot[:, 0] @ d) * d
    first /= np.linalg.norm(first)
    return np.stack([first, np.cross(d, first)])


class PrimitiveGrasp:
    """Run one primitive on a simulation (see the module doc).

    Args:
        sim: the simulation, reset with the wrist at the primitive's start pose.
        p: the primitive.
        tips: glove indices of the fingertip IMUs (:func:`~softgrasp_gym.sensors.contact.fingertip_imus`).
        palm_centre: the palm centre in the wrist frame (m).
        travel: distance (m) along ``d`` from the start to the aim point (:func:`~softgrasp_gym.
            controllers.primitives.start_pose`); the approach gives up ``overshoot`` beyond it.
        timing: speeds, durations and distances.
        chooser: for covariation primitives, ``profile (T, n_tips) -> adaptation`` (a move
            across ``d`` in the :func:`approach_basis`, m); ``None``: wait for
            :meth:`set_adaptation`.
    """

    def __init__(self, sim, p: Primitive, tips: tuple[int, ...], palm_centre: np.ndarray, travel: float,
                 timing: GraspTiming | None = None,
                 chooser: Callable[[np.ndarray], np.ndarray] | None = None) -> None:
        self.sim = sim
        self.primitive = p
        self.tips = np.asarray(tips)
        self.palm_centre = np.asarray(palm_centre, dtype=float)
        self.timing = timing or GraspTiming()
        self.chooser = chooser
        self.dt = sim.control_dt
        self.d = np.asarray(p.d, dtype=float)
        self.detector = FingertipContactDetector(len(tips), self.dt, self.timing.detector)
        _, quat = sim.wrist_target()
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, quat)
        self.basis = approach_basis(p, rot.reshape(3, 3))
        self.phase = "approach"
        self.steps = 0  # control periods since the start
        self.detected: bool | None = None
        self.detection_step: int | None = None
        self.adaptation: np.ndarray | None = None
        self.profile: np.ndarray | None = None
        self._samples: list[np.ndarray] = []
        self._plan: list[Segment] = []
        self._segment: Segment | None = None
        self._segment_step = 0
        self._start_pose: tuple[np.ndarray, np.ndarray] | None = None
        self._pivot = np.zeros(3)
        self.travel = float(travel)
        self._approach_steps = math.ceil((travel + self.timing.overshoot) / (self.timing.approach_speed * self.dt))

    @staticmethod
    def _rotation(quat: np.ndarray) -> np.ndarray:
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, quat)
        return rot.reshape(3, 3)

    # -- decisions ----------------------------------------------------------------------------
    @property
    def needs_adaptation(self) -> bool:
        """True while the grasp waits in ``decide`` for :meth:`set_adaptation`."""
        return self.phase == "decide" and self.primitive.reaction == "covariation" and self.adaptation is None

    def set_adaptation(self, move: np.ndarray) -> None:
        """The adaptation of a covariation primitive: a move across ``d`` (m, in :func:`approach_basis`)."""
        if self.primitive.reaction != "covariation":
            raise ValueError(f"primitive {self.primitive.name!r} reacts by {self.primitive.reaction!r}, not by an adaptation")
        move = np.asarray(move, dtype=float)
        if move.shape != (2,) or not np.isfinite(move).all():
            raise ValueError(f"an adaptation is a finite move (2,) across the approach, got {move!r}")
        self.adaptation = move
        if self.phase == "decide":
            self._start_reaction()

    # -- per control period -------------------------------------------------------------------
    def command(self) -> float:
        """Move the wrist target for the next control period; return the closure command."""
        if self.phase == "approach":
            velocity = np.zeros(6)
            velocity[:3] = self.d * self.timing.approach_speed / MAX_WRIST_SPEED
            move_wrist(self.sim, velocity)
            return 0.0
        if self.phase in ("sense", "decide") or self._segment is None:
            return 0.0 if self.phase != "done" else 1.0
        seg = self._segment
        n = max(1, round(seg.duration / self.dt))
        now, nxt = self._planned(seg, self._segment_step / n), self._planned(seg, (self._segment_step + 1) / n)
        velocity = np.zeros(6)
        velocity[:3] = (nxt[0] - now[0]) / (MAX_WRIST_SPEED * self.dt)
        conj, delta, omega = np.empty(4), np.empty(4), np.empty(3)
        mujoco.mju_negQuat(conj, now[1])
        mujoco.mju_mulQuat(delta, nxt[1], conj)
        mujoco.mju_quat2Vel(omega, delta, self.dt)
        velocity[3:] = omega / MAX_WRIST_ROTATION_SPEED
        move_wrist(self.sim, velocity)
        return seg.closure

    def _planned(self, seg: Segment, fraction: float) -> tuple[np.ndarray, np.ndarray]:
        pos, quat = self._start_pose
        turn = np.asarray(seg.turn, dtype=float) * min(fraction, 1.0)
        turned = rotate_quat(quat, turn)
        rot = np.empty(9)
        angle = float(np.linalg.norm(turn))
        if angle > 1e-12:
            q = np.empty(4)
            mujoco.mju_axisAngle2Quat(q, turn / angle, angle)
            mujoco.mju_quat2Mat(rot, q)
        else:
            rot = np.eye(3).ravel()
        rot = rot.reshape(3, 3)
        moved = self._pivot + rot @ (pos - self._pivot) + np.asarray(seg.shift) * min(fraction, 1.0)
        return moved, turned

    def observe(self) -> None:
        """Read the new glove sample and advance the phases (call after every ``sim.step``)."""
        self.steps += 1
        accel = self.sim.glove.reading[self.tips, :3]
        if self.phase == "approach":
            if self.detector.update(accel):
                self.detected = True
                self.detection_step = self.steps
                self.phase = "sense"
                self._samples = [accel.copy()]
            elif self.steps >= self._approach_steps:
                self.detected = False
                self.phase = "sense"
                self._samples = [accel.copy()]
            return
        if self.phase == "sense":
            self._samples.append(accel.copy())
            if len(self._samples) >= max(1, round(self.timing.profile_time / self.dt)):
                baseline = self.detector.mean if self.detector.mean is not None else self._samples[0]
                self.profile = contact_profile(np.stack(self._samples), baseline)
                self.phase = "decide"
                if self.primitive.reaction != "covariation":
                    self._start_reaction()
                elif self.adaptation is not None:
                    self._start_reaction()
                elif self.chooser is not None:
                    self.set_adaptation(self.chooser(self.profile))
            return
        if self.phase in ("react", "close", "lift", "hold"):
            self._segment_step += 1
            n = max(1, round(self._segment.duration / self.dt))
            if self._segment_step >= n:
                self._next_segment()

    # -- plans ----------------------------------------------------------------------------------
    def _start_reaction(self) -> None:
        t = self.timing
        self._plan = [*self.reaction_segments(), Segment(t.close_time, closure=1.0)]
        self._plan.append(Segment(t.lift_height / t.lift_speed, (0.0, 0.0, t.lift_height), closure=1.0))
        self._plan.append(Segment(t.hold_time, closure=1.0))
        self._phases = ["react"] * (len(self._plan) - 3) + ["close", "lift", "hold"]
        self._next_segment()

    def _next_segment(self) -> None:
        if not self._plan:
            self._segment, self.phase = None, "done"
            return
        seg = self._plan.pop(0)
        self.phase = self._phases.pop(0)
        if seg.duration <= 0:
            return self._next_segment()
        self._segment = seg
        self._segment_step = 0
        self._start_pose = self.sim.wrist_target()
        pos, quat = self._start_pose
        self._pivot = pos + self._rotation(quat) @ self.palm_centre if seg.pivot == "palm" else pos.copy()

    @property
    def remaining(self) -> float:
        """Distance (m) along ``d`` still to go when the approach stopped, to the aim point."""
        travelled = (self.detection_step or self._approach_steps) * self.timing.approach_speed * self.dt
        return max(0.0, self.travel - travelled)

    def reaction_segments(self) -> list[Segment]:
        """The primitive's reaction, planned at the end of ``sense``."""
        t, p, d = self.timing, self.primitive, self.d
        if p.reaction == "none":
            return []
        if p.reaction == "covariation":
            move = self.adaptation @ self.basis + (self.remaining + t.press) * d
            return [Segment(t.adaptation_time, tuple(move))]
        if p.reaction == "bottom":
            return [
                Segment(BOTTOM_TURN / t.rotation_speed, turn=(BOTTOM_TURN, 0.0, 0.0), pivot="palm"),
                Segment(BOTTOM_PUSH / t.translation_speed, (0.0, BOTTOM_PUSH, 0.0)),
            ]
        # slide
        pos, quat = self.sim.wrist_target()
        rot = self._rotation(quat)
        along = rot[:, 0] - rot[2, 0] * np.array([0.0, 0.0, 1.0])
        axis = int(np.argmax(np.abs(along[:2])))
        direction = np.zeros(3)
        direction[axis] = np.sign(along[axis])
        palm = pos + rot @ self.palm_centre
        edge = self.sim.scene.table_half_size[axis] - t.edge_margin
        distance = max(0.0, edge - direction[axis] * palm[axis])
        press = (self.remaining + SLIDE_PRESS) * d
        final = float(np.linalg.norm(SLIDE_FINAL_SHIFT))
        return [
            Segment(float(np.linalg.norm(press)) / t.translation_speed, tuple(press)),
            Segment(distance / t.translation_speed, tuple(distance * direction)),
            Segment(SLIDE_PRESS / t.translation_speed, tuple(-SLIDE_PRESS * d)),
            Segment(max(final / t.translation_speed, SLIDE_FINAL_TURN / t.rotation_speed), SLIDE_FINAL_SHIFT,
                    turn=(0.0, SLIDE_FINAL_TURN, 0.0)),
        ]
