"""A depth view of the scene and the grasp-pose pipeline of Choi et al. 2018: depth image ->
partial point cloud -> planar table segmentation -> 32^3 voxel grid.

**Depth image.** :class:`DepthCameraSpec` is a pinhole depth sensor (a position and a point it
looks at, a vertical field of view, a resolution), the Kinect-like sensor on the robot's torso
by default: 0.55 m behind the table centre (on the side of the arm's base, ``-x``) and 0.6 m
above it, looking at the object. Two interchangeable backends give the same image, each pixel
the depth along the optical axis (m, ``inf`` where nothing is hit):

- ``"raycast"``: one ray per pixel centre through ``mujoco.mj_multiRay``; needs no OpenGL and
  is exact for MuJoCo's primitives (the default of the tasks: bit-identical wherever MuJoCo is);
- ``"gl"``: MuJoCo's OpenGL depth buffer (``mujoco.Renderer``, a free camera with the same pose
  and field of view), converted to metric depth by the renderer.

Geoms in ``hidden`` (a boolean mask over geoms: the robot) are left out of the view, as a
robot's self-filter does, by moving them for the duration of the view to a geom group the
view does not draw (:data:`HIDDEN_GROUP`); the model is restored afterwards.

**Point cloud** (:func:`point_cloud`): every finite pixel back-projected into world
coordinates. **Segmentation** (:func:`segment_table`): the dominant plane is found by RANSAC
and every point within ``plane_tolerance`` of it or below it is dropped; what remains is the
object's partial cloud (the side the sensor sees). **Voxels** (:func:`voxelize`): the paper's
32 x 32 x 32 occupancy grid, ``+1`` occupied and ``-1`` free, axes along the world's (so the
grasp directions keep their meaning), cubic voxels of ``voxel_size`` (7.5 mm: 24 cm of
object fit), the cloud aligned to the lower centre: its bounding box centred in ``x`` and
``y``, its lowest point in the bottom layer. :class:`VoxelGrid` keeps the grid's origin so a
voxel maps back to the world.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
from collections.abc import Iterator

import mujoco
import numpy as np

from softgrasp_gym.sim.rendering import ModelRenderer

BACKENDS = ("raycast", "gl")
GRID_SIZE = 32
VOXEL_SIZE = 0.0075  # m
HIDDEN_GROUP = 5  # geom group no view draws: the view's hidden geoms sit there meanwhile
VISIBLE_GROUPS = np.array([1, 1, 1, 1, 1, 0], dtype=np.uint8)


@dataclasses.dataclass(frozen=True)
class DepthCameraSpec:
    """A pinhole depth sensor in the world frame (m, degrees, pixels).

    The image's ``up`` is the world ``+z`` projected on the image plane (no roll).
    """

    pos: tuple[float, float, float] = (-0.55, 0.0, 0.60)
    target: tuple[float, float, float] = (0.0, 0.0, 0.05)
    fovy: float = 45.0
    width: int = 160
    height: int = 120
    max_range: float = 3.0  # m: hits beyond are no return

    def __post_init__(self) -> None:
        if not 1.0 <= self.fovy <= 170.0:
            raise ValueError(f"fovy={self.fovy} must lie in [1, 170] degrees")
        for name in ("width", "height"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 2048:
                raise ValueError(f"{name}={value!r} must be an int in [1, 2048] pixels")
        forward = np.subtract(self.target, self.pos)
        if not np.isfinite(forward).all() or np.linalg.norm(forward) < 1e-6:
            raise ValueError(f"target {self.target} must differ from pos {self.pos}")
        if np.linalg.norm(np.cross(forward / np.linalg.norm(forward), [0.0, 0.0, 1.0])) < 1e-6:
            raise ValueError("the camera must not look straight up or down (its image's up is the world's z)")
        if not self.max_range > 0:
            raise ValueError(f"max_range={self.max_range} must be positive")

    def frame(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Unit ``forward``, ``right`` and ``up`` axes of the camera in the world."""
        forward = np.subtract(self.target, self.pos).astype(float)
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        return forward, right, np.cross(right, forward)

    def pixel_rays(self) -> np.ndarray:
        """``(height, width, 3)`` world directions through the pixel centres, scaled so that
        their component along ``forward`` is 1 (a depth times a ray is the point's offset)."""
        forward, right, up = self.frame()
        t = math.tan(math.radians(self.fovy) / 2.0)
        x = (2.0 * (np.arange(self.width) + 0.5) / self.width - 1.0) * t * self.width / self.height
        y = (1.0 - 2.0 * (np.arange(self.height) + 0.5) / self.height) * t
        return forward + x[None, :, None] * right + y[:, None, None] * up


@contextlib.contextmanager
def _hidden(model: mujoco.MjModel, hidden: np.ndarray | None) -> Iterator[None]:
    """Move the ``hidden`` geoms to :data:`HIDDEN_GROUP` for the duration of the block."""
    if hidden is None or not hidden.any():
        yield
        return
    saved = model.geom_group[hidden].copy()
    model.geom_group[hidden] = HIDDEN_GROUP
    try:
        yield
    finally:
        model.geom_group[hidden] = saved


class DepthView:
    """Renders depth images of one camera with one backend.

    Args:
        camera: the sensor.
        backend: ``"raycast"`` or ``"gl"`` (an OpenGL context, e.g. ``MUJOCO_GL=egl``).
    """

    def __init__(self, camera: DepthCameraSpec | None = None, backend: str = "raycast") -> None:
        if backend not in BACKENDS:
            raise ValueError(f"unknown depth backend {backend!r}; expected one of {BACKENDS}")
        self.camera = camera or DepthCameraSpec()
        self.backend = backend
        rays = self.camera.pixel_rays().reshape(-1, 3)
        self._norm = np.linalg.norm(rays, axis=1)
        self._unit = np.ascontiguousarray(rays / self._norm[:, None]).reshape(-1)
        self._renderer = ModelRenderer(self.camera.height, self.camera.width, depth=True)

    def render(self, model: mujoco.MjModel, data: mujoco.MjData, hidden: np.ndarray | None = None) -> np.ndarray:
        """``(height, width)`` float64 depth image (m along the optical axis, ``inf``: no return).

        ``data`` must hold the current kinematics (after ``mj_step`` or ``mj_forward``).
        """
        with _hidden(model, hidden):
            depth = self._raycast(model, data) if self.backend == "raycast" else self._gl(model, data)
        depth[~(depth <= self.camera.max_range)] = np.inf
        return depth

    def _raycast(self, model, data) -> np.ndarray:
        c = self.camera
        n = c.width * c.height
        geomid = np.empty(n, dtype=np.int32)
        dist = np.empty(n, dtype=np.float64)
        mujoco.mj_multiRay(model, data, np.asarray(c.pos, dtype=float), self._unit, VISIBLE_GROUPS, True, -1,
                           geomid, dist, None, n, c.max_range)  # fmt: skip
        depth = np.where(geomid >= 0, dist / self._norm, np.inf)
        return depth.reshape(c.height, c.width)

    def _gl(self, model, data) -> np.ndarray:
        c = self.camera
        renderer = self._renderer.get(model)
        forward, _, _ = self.camera.frame()
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        distance = float(np.linalg.norm(np.subtract(c.target, c.pos)))
        cam.lookat[:] = c.target
        cam.distance = distance
        cam.azimuth = math.degrees(math.atan2(forward[1], forward[0]))
        cam.elevation = math.degrees(math.asin(forward[2]))
        option = mujoco.MjvOption()
        option.geomgroup[:] = VISIBLE_GROUPS
        saved_fovy = model.vis.global_.fovy
        model.vis.global_.fovy = c.fovy
        try:
            renderer.update_scene(data, camera=cam, scene_option=option)
            depth = renderer.render().astype(np.float64)
        finally:
            model.vis.global_.fovy = saved_fovy
        far = model.vis.map.zfar * model.stat.extent
        depth[depth >= 0.999 * far] = np.inf
        return depth

    def close(self) -> None:
        self._renderer.close()


def point_cloud(depth: np.ndarray, camera: DepthCameraSpec) -> np.ndarray:
    """``(n, 3)`` world points of the finite pixels of a depth image of ``camera``."""
    if depth.shape != (camera.height, camera.width):
        raise ValueError(f"depth image has shape {depth.shape}, camera is {(camera.height, camera.width)}")
    valid = np.isfinite(depth)
    return np.asarray(camera.pos) + depth[valid][:, None] * camera.pixel_rays()[valid]


@dataclasses.dataclass(frozen=True)
class Plane:
    """A plane ``normal . p + offset = 0`` (unit normal pointing up, towards the sensor side)."""

    normal: np.ndarray
    offset: float

    def height(self, points: np.ndarray) -> np.ndarray:
        """Signed distance of points above the plane (m)."""
        return points @ self.normal + self.offset


def fit_plane(points: np.ndarray, rng: np.random.Generator, tolerance: float = 0.004,
              iterations: int = 100) -> tuple[Plane, np.ndarray]:  # fmt: skip
    """RANSAC: the plane through three random points with the most inliers (within
    ``tolerance``), refined by least squares on them. Returns the plane (normal up) and the
    inlier mask. ``rng`` draws the hypotheses."""
    if len(points) < 3:
        raise ValueError(f"a plane needs at least 3 points, got {len(points)}")
    best = np.zeros(len(points), dtype=bool)
    for _ in range(iterations):
        a, b, c = points[rng.choice(len(points), 3, replace=False)]
        normal = np.cross(b - a, c - a)
        norm = np.linalg.norm(normal)
        if norm < 1e-12:
            continue
        normal /= norm
        inliers = np.abs((points - a) @ normal) < tolerance
        if inliers.sum() > best.sum():
            best = inliers
    if best.sum() < 3:
        raise ValueError("no plane found in the point cloud")
    centre = points[best].mean(axis=0)
    normal = np.linalg.svd(points[best] - centre, full_matrices=False)[2][-1]
    if normal[2] < 0:
        normal = -normal
    plane = Plane(normal, float(-normal @ centre))
    return plane, np.abs(plane.height(points)) < tolerance


def segment_table(points: np.ndarray, rng: np.random.Generator, tolerance: float = 0.004) -> tuple[np.ndarray, Plane]:
    """The points standing on the dominant plane (the table): those more than ``tolerance``
    above it. Returns them and the plane."""
    plane, _ = fit_plane(points, rng, tolerance)
    return points[plane.height(points) > tolerance], plane


@dataclasses.dataclass(frozen=True)
class VoxelGrid:
    """An occupancy grid (``int8``, ``+1`` occupied, ``-1`` free), ``grid[ix, iy, iz]``, whose
    voxel ``(0, 0, 0)`` has its lower corner at ``origin`` (in the frame of the points)."""

    grid: np.ndarray
    origin: np.ndarray
    voxel_size: float

    def centre_of(self, index) -> np.ndarray:
        """Centre of voxel ``index`` (an ``(..., 3)`` integer array) in the points' frame."""
        return self.origin + (np.asarray(index, dtype=float) + 0.5) * self.voxel_size

    def occupied(self) -> np.ndarray:
        """``(n, 3)`` indices of the occupied voxels."""
        return np.argwhere(self.grid > 0)


def voxelize(points: np.ndarray, size: int = GRID_SIZE, voxel_size: float = VOXEL_SIZE) -> VoxelGrid:
    """The paper's occupancy grid of a cloud, aligned to the lower centre (see the module doc).

    Points outside the grid are dropped. An empty cloud gives an all-free grid at the origin.
    """
    if not voxel_size > 0:
        raise ValueError(f"voxel_size={voxel_size} must be positive")
    if isinstance(size, bool) or not isinstance(size, int) or size < 1:
        raise ValueError(f"size={size!r} must be a positive int")
    grid = np.full((size, size, size), -1, dtype=np.int8)
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(points) == 0:
        return VoxelGrid(grid, np.zeros(3), voxel_size)
    lo, hi = points.min(axis=0), points.max(axis=0)
    half = 0.5 * size * voxel_size
    origin = np.array([0.5 * (lo[0] + hi[0]) - half, 0.5 * (lo[1] + hi[1]) - half, lo[2]])
    index = np.floor((points - origin) / voxel_size).astype(np.int64)
    inside = ((index >= 0) & (index < size)).all(axis=1)
    index = index[inside]
    grid[index[:, 0], index[:, 1], index[:, 2]] = 1
    return VoxelGrid(grid, origin, voxel_size)


__all__ = [
    "BACKENDS", "DepthCameraSpec", "DepthView", "GRID_SIZE", "Plane", "VOXEL_SIZE", "VoxelGrid", "fit_plane",
    "point_cloud", "segment_table", "voxelize",
]  # fmt: skip
