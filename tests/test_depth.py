"""The depth view: rays, both backends against the geometry and each other, hidden geoms, the
point cloud, table segmentation and the voxel grid's shape and alignment."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from softgrasp_gym.sensors.depth import (
    GRID_SIZE,
    VOXEL_SIZE,
    DepthCameraSpec,
    DepthView,
    fit_plane,
    point_cloud,
    segment_table,
    voxelize,
)

SPHERE = np.array([0.02, -0.01, 0.05])  # centre, radius 0.05: it rests on the plane z = 0
RADIUS = 0.05
CAMERA = DepthCameraSpec(pos=(-0.5, 0.1, 0.45), target=(0.0, 0.0, 0.05), width=96, height=72)


def scene():
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1])
    spec.worldbody.add_geom(name="ball", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[RADIUS, 0, 0], pos=SPHERE.tolist())
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def test_camera_rays_have_unit_forward_component_and_span_the_field_of_view():
    forward, right, up = CAMERA.frame()
    assert np.allclose([forward @ right, forward @ up, right @ up], 0.0) and up[2] > 0
    rays = CAMERA.pixel_rays()
    assert rays.shape == (72, 96, 3)
    np.testing.assert_allclose(rays @ forward, 1.0, atol=1e-12)
    centre = rays[35:37, 47:49].reshape(-1, 3).mean(axis=0)
    np.testing.assert_allclose(centre / np.linalg.norm(centre), forward, atol=1e-12)
    top = rays[0, 48] / np.linalg.norm(rays[0, 48])
    half = np.degrees(np.arctan2(top @ up, top @ forward))
    assert half == pytest.approx(np.degrees(np.arctan((1 - 1 / 72) * np.tan(np.radians(22.5)))), abs=1e-9)


def test_raycast_points_lie_on_the_geometry():
    model, data = scene()
    depth = DepthView(CAMERA, "raycast").render(model, data)
    points = point_cloud(depth, CAMERA)
    assert len(points) == np.isfinite(depth).sum() > 0.5 * depth.size
    on_sphere = np.abs(np.linalg.norm(points - SPHERE, axis=1) - RADIUS) < 1e-9
    on_floor = np.abs(points[:, 2]) < 1e-9
    assert (on_sphere | on_floor).all()
    assert on_sphere.sum() > 100
    # the sphere's near side only: every sphere point faces the camera
    normals = (points[on_sphere] - SPHERE) / RADIUS
    assert ((np.asarray(CAMERA.pos) - points[on_sphere]) * normals).sum(axis=1).min() > -1e-9


def test_gl_and_raycast_agree():
    model, data = scene()
    ray = DepthView(CAMERA, "raycast").render(model, data)
    gl_view = DepthView(CAMERA, "gl")
    try:
        gl = gl_view.render(model, data)
    finally:
        gl_view.close()
    assert (np.isfinite(gl) == np.isfinite(ray)).mean() > 0.995
    both = np.isfinite(gl) & np.isfinite(ray)
    error = np.abs(gl[both] - ray[both])
    assert np.median(error) < 2e-4 and np.percentile(error, 99) < 5e-3  # m


@pytest.mark.parametrize("backend", ["raycast", "gl"])
def test_hidden_geoms_leave_the_view_and_the_model_is_restored(backend):
    model, data = scene()
    hidden = np.zeros(model.ngeom, dtype=bool)
    hidden[model.geom("ball").id] = True
    groups = model.geom_group.copy()
    view = DepthView(CAMERA, backend)
    try:
        depth = view.render(model, data, hidden=hidden)
    finally:
        view.close()
    np.testing.assert_array_equal(model.geom_group, groups)
    points = point_cloud(depth, CAMERA)
    assert np.abs(points[:, 2]).max() < 2e-3  # only the floor is seen


def test_unknown_backend_and_bad_camera_are_errors():
    with pytest.raises(ValueError, match="'vulkan'"):
        DepthView(CAMERA, "vulkan")
    with pytest.raises(ValueError, match="width=0"):
        DepthCameraSpec(width=0)
    with pytest.raises(ValueError, match="straight up or down"):
        DepthCameraSpec(pos=(0.0, 0.0, 1.0), target=(0.0, 0.0, 0.0))


def test_plane_fit_and_table_segmentation():
    rng = np.random.default_rng(0)
    table = np.c_[rng.uniform(-0.3, 0.3, (2000, 2)), rng.normal(0.0, 0.0005, 2000)]
    box = rng.uniform([-0.02, -0.03, 0.0], [0.02, 0.03, 0.08], (300, 3))
    plane, inliers = fit_plane(np.r_[table, box], np.random.default_rng(1))
    np.testing.assert_allclose(plane.normal, [0, 0, 1], atol=1e-3)
    assert inliers[:2000].mean() > 0.99
    kept, _ = segment_table(np.r_[table, box], np.random.default_rng(1))
    assert kept[:, 2].min() > 0.003  # no table point is kept ...
    assert (box[:, 2] > 0.005).sum() <= len(kept) <= (box[:, 2] > 0.003).sum()  # ... and the box's are


def test_voxel_grid_shape_values_and_lower_centre_alignment():
    rng = np.random.default_rng(2)
    points = rng.uniform([0.10, -0.20, 0.03], [0.16, -0.16, 0.12], (5000, 3))
    vg = voxelize(points)
    assert vg.grid.shape == (GRID_SIZE,) * 3 and vg.grid.dtype == np.int8
    assert set(np.unique(vg.grid)) == {-1, 1}
    occupied = vg.occupied()
    assert occupied[:, 2].min() == 0  # the lowest point in the bottom layer
    for axis in (0, 1):  # the bounding box centred: as many free layers on both sides (+-1)
        lo, hi = occupied[:, axis].min(), occupied[:, axis].max()
        assert abs(lo - (GRID_SIZE - 1 - hi)) <= 1
    centres = vg.centre_of(np.floor((points - vg.origin) / VOXEL_SIZE).astype(int))
    assert np.abs(centres - points).max() <= 0.5 * VOXEL_SIZE + 1e-12
    assert vg.grid[tuple(np.floor((points[0] - vg.origin) / VOXEL_SIZE).astype(int))] == 1


def test_voxel_grid_drops_points_beyond_it_and_empty_clouds_are_free():
    tall = np.c_[np.zeros((100, 2)), np.linspace(0.0, 0.5, 100)]  # 0.5 m tall, the grid is 0.24 m
    vg = voxelize(tall)
    inside = tall[tall[:, 2] < GRID_SIZE * VOXEL_SIZE - 1e-12, 2]
    assert set(vg.occupied()[:, 2]) == set(np.floor(inside / VOXEL_SIZE).astype(int))
    empty = voxelize(np.zeros((0, 3)))
    assert (empty.grid == -1).all()
    with pytest.raises(ValueError, match="voxel_size"):
        voxelize(tall, voxel_size=0.0)
