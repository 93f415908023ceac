"""The 24 grasp orientations of Choi et al. 2018 and their geometry on voxel grids.

A grasp orientation is a direction ``delta`` (6) and a wrist angle ``omega`` (4): action
``index = 4 * delta + omega``. Directions are named from the robot, whose base is on the
``-x`` side of the table facing ``+x`` (its left is ``+y``); each has an approach vector ``a``
(the way the hand moves onto the object) and a reference closing axis ``u0``:

| delta | name | a (world) | u0 |
|---|---|---|---|
| 0 | top | (0, 0, -1) | x |
| 1 | left | (0, -1, 0) | z |
| 2 | left_front | (1, -1, 0) / sqrt 2 | z |
| 3 | front | (1, 0, 0) | z |
| 4 | right_front | (1, 1, 0) / sqrt 2 | z |
| 5 | right | (0, 1, 0) | z |

The hand's palm normal (``-z`` of the hand frame) is ``a`` and its closing axis (hand ``x``,
from the opposing finger to the three) is ``u0`` turned by ``omega`` in {0, 45, 90, 135} degrees
about ``a``. Mirroring the world in ``y`` (the paper's augmentation) maps direction ``left``
<-> ``right``, ``left_front`` <-> ``right_front`` and ``omega`` to ``-omega`` (45 <-> 135
degrees: the hand is taken as symmetric under a half turn, as the paper's four angles do).

:func:`direction_grid` turns a grid so that a direction points down (the paper re-runs its
network on it for ``omega``); :func:`grasp_point` is the paper's translation: the first
occupied voxel met along ``a`` on the line through the grid's centre.
"""

from __future__ import annotations

import math

import numpy as np

from softgrasp_gym.sensors.depth import VoxelGrid, voxelize

DIRECTIONS = ("top", "left", "left_front", "front", "right_front", "right")
WRIST_ANGLES = (0.0, 45.0, 90.0, 135.0)  # degrees
N_POSES = len(DIRECTIONS) * len(WRIST_ANGLES)
_S = math.sqrt(0.5)
APPROACH = np.array([[0, 0, -1], [0, -1, 0], [_S, -_S, 0], [1, 0, 0], [_S, _S, 0], [0, 1, 0]], dtype=float)
REFERENCE = np.array([[1, 0, 0]] + [[0, 0, 1]] * 5, dtype=float)
#: index maps of the y-mirror: direction -> mirrored direction, wrist -> mirrored wrist
MIRROR_DIRECTION = (0, 5, 4, 3, 2, 1)
MIRROR_WRIST = (0, 3, 2, 1)


def decode(index: int) -> tuple[int, int]:
    """Action index -> (direction, wrist); ValueError outside [0, 24)."""
    index = int(index)
    if not 0 <= index < N_POSES:
        raise ValueError(f"grasp pose index {index} outside [0, {N_POSES})")
    return divmod(index, len(WRIST_ANGLES))


def encode(direction: int, wrist: int) -> int:
    """(direction, wrist) -> action index."""
    if not (0 <= direction < len(DIRECTIONS) and 0 <= wrist < len(WRIST_ANGLES)):
        raise ValueError(f"grasp pose (direction {direction}, wrist {wrist}) outside (6, 4)")
    return direction * len(WRIST_ANGLES) + wrist


def closing_axis(direction: int, wrist: int) -> np.ndarray:
    """The hand's closing axis (world) of a pose."""
    a, u0 = APPROACH[direction], REFERENCE[direction]
    w = math.radians(WRIST_ANGLES[wrist])
    return math.cos(w) * u0 + math.sin(w) * np.cross(a, u0)


def hand_rotation(direction: int, wrist: int) -> np.ndarray:
    """Rotation matrix of the hand frame in the world (columns: hand x, y, z)."""
    x = closing_axis(direction, wrist)
    z = -APPROACH[direction]
    return np.column_stack([x, np.cross(z, x), z])


def down_rotation(direction: int) -> np.ndarray:
    """The rotation taking ``a`` to ``-z`` and ``u0`` to ``x``: in its frame the direction is a
    top grasp and the wrist angles are the top grasp's."""
    a, u0 = APPROACH[direction], REFERENCE[direction]
    return np.stack([u0, -np.cross(a, u0), -a])


def direction_grid(grid: VoxelGrid, direction: int) -> VoxelGrid:
    """The grid turned so that ``direction`` points down, aligned to the lower centre again.

    Each occupied voxel is sampled at 8 points (a quarter voxel from its centre along each
    axis), turned and voxelised, so that a 45-degree turn leaves no holes. Its origin is in
    the turned frame.
    """
    if direction == 0:
        return grid
    offsets = np.array(np.meshgrid(*[[-0.25, 0.25]] * 3, indexing="ij")).reshape(3, -1).T
    points = (grid.occupied()[:, None, :] + 0.5 + offsets[None]).reshape(-1, 3) * grid.voxel_size
    return voxelize(points @ down_rotation(direction).T, grid.grid.shape[0], grid.voxel_size)


def grasp_point(grid: VoxelGrid, direction: int) -> np.ndarray:
    """Where the palm meets the object (grid frame): the first occupied voxel along ``a`` on
    the line through the grid's centre (top: the centre column; sides: at half the object's
    height), or the voxels nearest that line if it misses; the point is that voxel's face (the
    mean of the voxels tied for first, as when the line runs between voxels).

    Raises ValueError on an empty grid.
    """
    occupied = grid.occupied()
    if len(occupied) == 0:
        raise ValueError("the voxel grid is empty: no object to grasp")
    centres = grid.centre_of(occupied)
    size = grid.grid.shape[0] * grid.voxel_size
    height = (occupied[:, 2].max() + 1) * grid.voxel_size
    through = grid.origin + np.array([0.5 * size, 0.5 * size, 0.5 * height])
    a = APPROACH[direction]
    offset = centres - through
    distance = np.linalg.norm(offset - np.outer(offset @ a, a), axis=1)
    near = distance <= max(distance.min(), 0.5 * grid.voxel_size) + 1e-9
    along = offset @ a
    first = near & (along <= along[near].min() + 1e-9)  # the line may run between voxels: all of them
    return centres[first].mean(axis=0) - 0.5 * grid.voxel_size * a / np.abs(a).max()


def mirror_grid(grid: np.ndarray) -> np.ndarray:
    """A grid ``(..., x, y, z)`` mirrored in y (about the grid's centre plane)."""
    return grid[..., ::-1, :]


def shift_grid(grid: np.ndarray, shift: tuple[int, int, int]) -> np.ndarray:
    """A grid ``(..., x, y, z)`` translated by whole voxels, free voxels coming in."""
    out = np.full_like(grid, -1)
    src, dst = [], []
    for s, n in zip(shift, grid.shape[-3:]):
        src.append(slice(max(0, -s), n - max(0, s)))
        dst.append(slice(max(0, s), n - max(0, -s)))
    out[(..., *dst)] = grid[(..., *src)]
    return out
