"""The nine approach primitives of the human-inspired grasping chapter (Della Santina et al.).

Each primitive approaches the object along a straight line at a constant wrist orientation,
``x(t) = x0 + d t``, ``Q(t) = Q0``, until the fingertip IMUs feel the contact; a reaction
follows (:mod:`softgrasp_gym.controllers.reactions`), then the soft hand closes.

``Q0`` and ``d`` are the chapter's table, verbatim (:data:`PRIMITIVES`). How they map onto
this suite's frames (docs/primitives/CONVENTION.md has the derivation):

* **World**: the chapter's base frame is the suite's world frame (``z`` up; ``d`` as given):
  the top-type primitives descend along ``-z``, Lateral and Bottom advance along ``+y``, as
  the suite's own lateral grasp does.
* **Quaternion order**: ``[w, x, y, z]`` (MuJoCo's). Read as ``[x, y, z, w]`` instead, no
  fixed hand mounting makes the palm face the approach of both Top and Bottom.
* **Hand frame**: the chapter's end-effector frame ``E`` carries the suite's hand frame ``H``
  (``+x`` fingers, ``+y`` thumb side, ``-z`` palmar) as ``x_H = z_E``, ``y_H = -y_E``,
  ``z_H = x_E``: the hand continues the flange axis ``z_E`` and its palm faces ``-x_E``.
  Of the 24 axis-aligned mountings, those with the palm on ``-x_E`` are the only ones in
  which the palm faces ``d`` for every top-type primitive and for Bottom (cosines
  0.57-1.0); Lateral's palm is perpendicular to its ``d`` in every mounting. Among the four,
  this one makes Top the suite's own top grasp (identity, 0.6 deg off: palm down, fingers
  ``+x``) and the chapter's reaction motions hand-aligned: Slide's 100 mm along ``x`` runs
  along the fingers and its pi/12 turn about ``y`` dips the fingertips over the table edge;
  Bottom's pi/3 turn about ``x`` (the thumb's axis) swings the hanging fingers forward,
  palm up, before its 300 mm push along ``y``. With the fingers on ``-y_E`` instead, both
  motions would run across the fingers; the price of this choice is Lateral, whose hand
  hangs fingers down, palm ``-x``, thumb side leading along ``+y``.

The hand's orientation of a primitive is ``Q_H = Q0 (x) Q_EH`` (:func:`hand_quat`), ``Q_EH``
the fixed rotation above and ``Q0`` normalised (Pinch's tabulated value has norm 0.955, the others are unit to 1.2e-3).
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

#: Reactions after the detected contact (see :mod:`~softgrasp_gym.controllers.reactions`).
REACTIONS = ("covariation", "bottom", "none", "slide")
AIMS = ("palm", "pinch")
#: The table's Q0 are unit to 1.2e-3 except Pinch's (norm 0.955); all are normalised before use.
Q0_NORM_TOLERANCE = 0.05


@dataclasses.dataclass(frozen=True)
class Primitive:
    """One approach primitive: the chapter's ``Q0`` (``[w, x, y, z]``, as tabulated), its
    approach direction ``d`` (world, unit), the reaction that follows the contact, and the
    point of the hand it aims at the object (:func:`start_pose`): ``"palm"`` (the palm
    centre at the object's face that meets ``d``) or ``"pinch"`` (the midpoint of the thumb
    and index tips at the object's centre)."""

    name: str
    q0: tuple[float, float, float, float]
    d: tuple[float, float, float]
    reaction: str
    aim: str = "palm"

    def __post_init__(self) -> None:
        if self.reaction not in REACTIONS:
            raise ValueError(f"unknown reaction {self.reaction!r}; expected one of {REACTIONS}")
        if self.aim not in AIMS:
            raise ValueError(f"unknown aim {self.aim!r}; expected one of {AIMS}")
        if abs(float(np.linalg.norm(self.q0)) - 1.0) > Q0_NORM_TOLERANCE:
            raise ValueError(f"q0={self.q0} of {self.name!r} is not a unit quaternion to {Q0_NORM_TOLERANCE}")
        if abs(float(np.linalg.norm(self.d)) - 1.0) > 1e-9:
            raise ValueError(f"d={self.d} of {self.name!r} is not a unit vector")


#: The chapter's table (Q0 and d verbatim), in its order; Flip is not executed with the SoftHand.
PRIMITIVES: tuple[Primitive, ...] = (
    Primitive("top", (0.0, 0.711, 0.0, 0.703), (0.0, 0.0, -1.0), "covariation"),
    Primitive("top_left", (0.269, 0.6570, -0.2721, 0.6496), (0.0, 0.0, -1.0), "covariation"),
    Primitive("top_right", (0.269, -0.657, -0.272, -0.649), (0.0, 0.0, -1.0), "covariation"),
    Primitive("bottom", (0.145, -0.696, 0.701, 0.030), (0.0, 1.0, 0.0), "bottom"),
    Primitive("pinch", (0.084, 0.816, 0.17, 0.458), (0.0, 0.0, -1.0), "none", "pinch"),
    Primitive("pinch_left", (0.116, 0.733, 0.483, 0.463), (0.0, 0.0, -1.0), "none", "pinch"),
    Primitive("pinch_right", (0.186, 0.890, -0.110, 0.400), (0.0, 0.0, -1.0), "none", "pinch"),
    Primitive("slide", (0.0, 0.711, 0.0, 0.703), (0.0, 0.0, -1.0), "slide"),
    Primitive("lateral", (0.0, -1.0, 0.0, 0.0), (0.0, 1.0, 0.0), "covariation"),
)
PRIMITIVE_NAMES: tuple[str, ...] = tuple(p.name for p in PRIMITIVES)
BY_NAME: dict[str, Primitive] = {p.name: p for p in PRIMITIVES}
#: The chapter's per-primitive success on its 20 unseen objects (111 configurations), percent.
CHAPTER_SUCCESS: dict[str, float] = {
    "top": 85.7, "top_left": 73.3, "top_right": 100.0, "bottom": 100.0, "pinch": 55.6,
    "pinch_left": 55.6, "pinch_right": 66.7, "slide": 83.3, "lateral": 86.7,
}  # fmt: skip
CHAPTER_OVERALL = 81.1  # percent, 90 of 111

#: Columns: the hand's x (fingers), y (thumb side), z (dorsal) axes in the chapter's E frame.
HAND_IN_CHAPTER_FRAME = np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])


def _mat2quat(matrix: np.ndarray) -> np.ndarray:
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(matrix, dtype=float).ravel())
    return quat


#: ``Q_EH``: the hand frame in the chapter's end-effector frame (wxyz).
HAND_IN_CHAPTER_QUAT = _mat2quat(HAND_IN_CHAPTER_FRAME)


def primitive(name: str) -> Primitive:
    """A primitive by name; ValueError listing the names for anything else."""
    if name not in BY_NAME:
        raise ValueError(f"unknown primitive {name!r}; expected one of {PRIMITIVE_NAMES}")
    return BY_NAME[name]


def hand_quat(p: Primitive) -> np.ndarray:
    """World orientation (wxyz, ``w >= 0``) of the suite's hand frame for primitive ``p``."""
    q0 = np.asarray(p.q0, dtype=float)
    q0 = q0 / np.linalg.norm(q0)
    out = np.empty(4)
    mujoco.mju_mulQuat(out, q0, HAND_IN_CHAPTER_QUAT)
    return out if out[0] >= 0 else -out


def hand_axes(p: Primitive) -> np.ndarray:
    """Rotation matrix of :func:`hand_quat`: columns fingers (x), thumb side (y), dorsal (z)."""
    matrix = np.empty(9)
    mujoco.mju_quat2Mat(matrix, hand_quat(p))
    return matrix.reshape(3, 3)


def palm_normal(p: Primitive) -> np.ndarray:
    """World direction the palm faces (the hand's ``-z``)."""
    return -hand_axes(p)[:, 2]


def angle_between(a: np.ndarray, b: np.ndarray) -> float:
    """Angle (rad) between two vectors."""
    cos = float(np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b)))
    return math.acos(max(-1.0, min(1.0, cos)))


# --- where an approach starts ------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class HandEnvelope:
    """The open hand's shape in its wrist frame (m): the corners of every hand geom's bounding
    box at the rest posture, the palm centre, the palmar depth of the long fingers (below the
    palm plane, hand ``-z``) and the pinch point (midpoint of the thumb tip and the first long
    finger's tip; a tip is the corner of a finger's last geom furthest from the wrist)."""

    points: np.ndarray  # (n, 3)
    palm_centre: np.ndarray  # (3,)
    finger_depth: float
    pinch_point: np.ndarray  # (3,)

    @classmethod
    def measure(cls, model: mujoco.MjModel, finger_geoms: dict[str, tuple[int, ...]], palm_geoms: tuple[int, ...],
                wrist_body: int, palm_site: int, joint_qpos: np.ndarray) -> HandEnvelope:
        """From a compiled scene (``finger_geoms``: finger -> geom ids, thumb first, proximal
        to distal): the hand's joints at their spring rest (no dynamics, so no gravity sag),
        read in the wrist frame of a scratch ``MjData``."""
        data = mujoco.MjData(model)
        data.qpos[joint_qpos] = model.qpos_spring[joint_qpos]
        mujoco.mj_kinematics(model, data)
        origin, rot = data.xpos[wrist_body], data.xmat[wrist_body].reshape(3, 3)
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
        corners = {}
        for g in (*palm_geoms, *(g for geoms in finger_geoms.values() for g in geoms)):
            centre, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
            local = centre + signs * half
            world = data.geom_xpos[g] + local @ data.geom_xmat[g].reshape(3, 3).T
            corners[int(g)] = (world - origin) @ rot
        palm = (data.site_xpos[palm_site] - origin) @ rot
        fingers = list(finger_geoms.values())
        long_points = np.concatenate([corners[g] for geoms in fingers[1:] for g in geoms])
        depth = float(palm[2] - long_points[:, 2].min())
        tips = [corners[geoms[-1]][np.argmax(np.linalg.norm(corners[geoms[-1]], axis=1))] for geoms in fingers[:2]]
        return cls(np.concatenate(list(corners.values())), palm, depth, (tips[0] + tips[1]) / 2)


def object_box(parts, yaw: float, xy=(0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """World bounding box ``(low, high)`` of an object's parts (:class:`~softgrasp_gym.models.
    objects.Part`) resting on the table, base centre at ``xy``, turned by ``yaw`` about z."""
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
    points = []
    for part in parts:
        centre = np.array([part.pos[0], part.pos[1], part.centre_z])
        points.append((centre + signs * np.asarray(part.half_extents)) @ rot.T)
    points = np.concatenate(points) + np.array([xy[0], xy[1], 0.0])
    return points.min(axis=0), points.max(axis=0)


#: Clearance (m) between the open hand and the object's bounding box at the start, and
#: between the lowest point of the hand and the table.
START_CLEARANCE = 0.02
#: Gap (m) left between the long fingers and the object when the palm faces across ``d``.
PALMAR_GAP = 0.005


def start_pose(p: Primitive, envelope: HandEnvelope, box: tuple[np.ndarray, np.ndarray],
               offset: np.ndarray | None = None, lead: float = 0.0) -> tuple[np.ndarray, np.ndarray, float]:
    """Wrist position and quaternion ``x0``, ``Q0`` at which primitive ``p`` starts, and the
    travel (m) along ``d`` that brings the hand's aim point to the object.

    ``aim="palm"``: the palm centre aims at the centre of the object box's face that meets
    ``d``; when the palm faces across ``d`` (Lateral) it is moved back along the palm normal
    until the long fingers clear the object's side by :data:`PALMAR_GAP`. ``aim="pinch"``:
    the pinch point aims at the box's centre. The wrist then backs off along ``-d`` until no
    point of the open hand is past the face that meets ``d`` (plus :data:`START_CLEARANCE`
    and ``lead``, the distance the approach needs before its detector is armed) and rises, if
    needed, until the hand clears the table by :data:`START_CLEARANCE`. ``offset`` (m, world,
    across ``d``) misplaces the start, as an imprecise object localisation would.
    """
    low, high = (np.asarray(v, dtype=float) for v in box)
    d = np.asarray(p.d, dtype=float)
    rot = hand_axes(p)
    mid, half = (low + high) / 2, (high - low) / 2
    face = mid - d * half  # centre of the face that meets d (d is axis-aligned)
    if p.aim == "pinch":
        wrist = mid - rot @ envelope.pinch_point
    else:
        aim = face
        normal = palm_normal(p)
        across = normal - (normal @ d) * d
        if np.linalg.norm(across) > 0.5:  # the palm faces across the approach
            across /= np.linalg.norm(across)
            aim = aim - across * (np.abs(across) @ half + envelope.finger_depth + PALMAR_GAP)
        wrist = aim - rot @ envelope.palm_centre
    points = wrist + envelope.points @ rot.T
    backoff = max(0.0, float(np.max((points - face) @ d))) + START_CLEARANCE + lead
    wrist = wrist - backoff * d
    if offset is not None:
        offset = np.asarray(offset, dtype=float)
        wrist = wrist + offset - (offset @ d) * d
    rise = max(0.0, START_CLEARANCE - float(np.min(wrist[2] + envelope.points @ rot[2])))
    wrist = wrist + np.array([0.0, 0.0, rise])
    return wrist, hand_quat(p), backoff - rise * d[2]
