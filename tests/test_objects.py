"""Tests of the graspable objects: geometry, mass, friction, resting behaviour, selection."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from softgrasp_gym.models.objects import (
    OBJECT_GROUPS,
    LATERAL_HEIGHT_FRACTION,
    OBJECTS,
    ROLLING_FRICTION,
    SURFACE_FRICTION,
    TORSIONAL_FRICTION,
    ObjectSpec,
    Part,
    build_object,
    resolve_objects,
)

ALL = sorted(OBJECTS)
EIGEN = [n for n in ALL if OBJECTS[n].family == "eigen"]
HANDLES = [n for n in ALL if OBJECTS[n].family == "handle"]
EVERYDAY = [n for n in ALL if OBJECTS[n].family == "everyday"]
GRASP_POSE = [n for n in ALL if OBJECTS[n].family == "grasp_pose"]
HOUSEHOLD = [n for n in ALL if OBJECTS[n].family == "household"]
SPHERES = [n for n in ALL if OBJECTS[n].shape == "sphere"]  # free to roll


def scene(*objects, **kwargs):
    """Model with a floor plane and the given (name, ObjectSpec, pos) objects."""
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(
        name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1], condim=4
    )
    blueprints = [
        build_object(spec, obj, name=name, pos=pos, **kwargs) for name, obj, pos in objects
    ]
    model = spec.compile()
    return model, mujoco.MjData(model), blueprints


def single(obj_name, **kwargs):
    model, data, (bp,) = scene(("object", OBJECTS[obj_name], (0.0, 0.0, 0.0)), **kwargs)
    return model, data, bp


def geom_id(model, name):
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)


def body_frame_vertices(model, gid):
    """Mesh vertices of geom ``gid`` in its body frame."""
    mid = model.geom_dataid[gid]
    start, count = model.mesh_vertadr[mid], model.mesh_vertnum[mid]
    verts = model.mesh_vert[start : start + count].astype(float)
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, model.geom_quat[gid])
    return verts @ rot.reshape(3, 3).T + model.geom_pos[gid]


def lowest_point(model, data, gids):
    """Lowest world z over the given geoms (box, cylinder, sphere, ellipsoid, capsule, mesh)."""
    low = np.inf
    for g in gids:
        kind, size = model.geom_type[g], model.geom_size[g]
        rot, centre = data.geom_xmat[g].reshape(3, 3), data.geom_xpos[g]
        if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
            low = min(low, centre[2] - size[0])
            continue
        if kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
            low = min(low, centre[2] - float(np.linalg.norm(rot[2] * size)))
            continue
        if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
            low = min(low, centre[2] - abs(rot[2, 2]) * size[1] - size[0])
            continue
        if kind == mujoco.mjtGeom.mjGEOM_MESH:
            mid = model.geom_dataid[g]
            start, count = model.mesh_vertadr[mid], model.mesh_vertnum[mid]
            local = model.mesh_vert[start : start + count].astype(float)
        elif kind == mujoco.mjtGeom.mjGEOM_BOX:
            signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
            local = signs * size
        elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
            angles = np.linspace(0, 2 * np.pi, 72, endpoint=False)
            rim = np.stack([size[0] * np.cos(angles), size[0] * np.sin(angles)], axis=1)
            local = np.concatenate(
                [np.hstack([rim, np.full((72, 1), z)]) for z in (-size[1], size[1])]
            )
        else:
            raise AssertionError(f"unexpected geom type {kind}")
        low = min(low, float((local @ rot.T + centre)[:, 2].min()))
    return low


def object_geoms(model, bp):
    return [geom_id(model, g) for g in bp.geoms]


# --- catalogue -------------------------------------------------------------------------------


def test_catalogue_and_groups():
    assert set(EIGEN + HANDLES) == {
        "cylinder_rough", "cylinder_smooth", "pyramid_rough", "pyramid_smooth",
        "lshape_rough", "lshape_smooth", "handle_sphere_rough", "handle_sphere_smooth",
        "handle_cylinder_rough", "handle_cylinder_smooth",
    }  # fmt: skip
    assert set(OBJECTS) == set(EIGEN + HANDLES + EVERYDAY + GRASP_POSE + HOUSEHOLD)
    assert len(OBJECT_GROUPS["eigen"]) == 6 and set(OBJECT_GROUPS["eigen"]) == set(EIGEN)
    assert len(OBJECT_GROUPS["handles"]) == 4 and set(OBJECT_GROUPS["handles"]) == set(HANDLES)
    assert len(OBJECT_GROUPS["everyday"]) == 12
    assert set(OBJECT_GROUPS["everyday"]) == set(EVERYDAY)
    # "all" is v0's catalogue, frozen: later families have their own groups
    assert set(OBJECT_GROUPS["all"]) == set(OBJECT_GROUPS["eigen"] + OBJECT_GROUPS["handles"] + OBJECT_GROUPS["everyday"])
    assert len(OBJECT_GROUPS["all"]) == 22
    # the existing groups keep their order at the head of "all"
    assert OBJECT_GROUPS["all"][:10] == OBJECT_GROUPS["eigen"] + OBJECT_GROUPS["handles"]
    for name, obj in OBJECTS.items():
        assert obj.name == name
        assert name.endswith(obj.surface)
    assert SURFACE_FRICTION == {"rough": 1.0, "smooth": 0.5}


def test_base_masses_are_plausible():
    for name in EIGEN:
        assert 0.1 <= OBJECTS[name].base_mass <= 0.2
    for name in HANDLES:
        assert 0.06 <= OBJECTS[name].base_mass <= 0.08
    for name in EVERYDAY:  # the real objects' masses; the protocol draws 0.2-0.7 kg
        assert 0.05 <= OBJECTS[name].base_mass <= 0.7


# --- geometry --------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ALL)
def test_compiles_alone_with_floor(name):
    model, _, bp = single(name)
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, bp.body) >= 0
    jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, bp.joint)
    assert model.jnt_type[jid] == mujoco.mjtJoint.mjJNT_FREE
    assert all(g >= 0 for g in object_geoms(model, bp))
    assert bp.height == pytest.approx(OBJECTS[name].height)


@pytest.mark.parametrize("name", ["cylinder_rough", "cylinder_smooth"])
def test_cylinder_dimensions(name):
    model, _, bp = single(name)
    (g,) = object_geoms(model, bp)
    assert model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CYLINDER
    np.testing.assert_allclose(model.geom_size[g][:2], [0.040, 0.095 / 2])
    np.testing.assert_allclose(model.geom_pos[g], [0, 0, 0.095 / 2], atol=1e-12)
    assert bp.height == pytest.approx(0.095)


@pytest.mark.parametrize("name", ["pyramid_rough", "pyramid_smooth"])
def test_pyramid_dimensions(name):
    model, _, bp = single(name)
    (g,) = object_geoms(model, bp)
    assert model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH
    verts = body_frame_vertices(model, g)
    assert len(verts) == 5
    np.testing.assert_allclose(verts.min(axis=0), [-0.040, -0.040, 0.0], atol=1e-6)
    np.testing.assert_allclose(verts.max(axis=0), [0.040, 0.040, 0.060], atol=1e-6)
    assert bp.height == pytest.approx(0.060)


@pytest.mark.parametrize("name", ["lshape_rough", "lshape_smooth"])
def test_lshape_dimensions(name):
    model, _, bp = single(name)
    gids = object_geoms(model, bp)
    assert len(gids) == 2
    lo, hi = [], []
    for g in gids:
        assert model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
        lo.append(model.geom_pos[g] - model.geom_size[g])
        hi.append(model.geom_pos[g] + model.geom_size[g])
    lo, hi = np.min(lo, axis=0), np.max(hi, axis=0)
    # Extents: foot L1 = 40 mm along x, upright L2 = 80 mm tall, 40 mm deep.
    np.testing.assert_allclose(hi - lo, [0.040, 0.040, 0.080], atol=1e-12)
    np.testing.assert_allclose(lo, [-0.020, -0.020, 0.0], atol=1e-12)
    heights = sorted(2 * model.geom_size[g][2] for g in gids)
    np.testing.assert_allclose(heights, [0.020, 0.080])  # foot thickness, upright height
    # The boxes meet without overlapping: an L, not a block.
    volume = sum(np.prod(2 * model.geom_size[g]) for g in gids)
    assert volume < np.prod(hi - lo) - 1e-9


@pytest.mark.parametrize("name", HANDLES)
def test_handle_dimensions(name):
    model, _, bp = single(name)
    (g,) = object_geoms(model, bp)
    if OBJECTS[name].shape == "sphere":
        assert model.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE
        assert model.geom_size[g][0] == pytest.approx(0.035)
        assert bp.height == pytest.approx(0.070)
    else:
        assert model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CYLINDER
        np.testing.assert_allclose(model.geom_size[g][:2], [0.030, 0.060])
        assert bp.height == pytest.approx(0.120)


@pytest.mark.parametrize("name", ALL)
def test_grasp_targets_lie_on_the_object(name):
    model, data, bp = single(name)
    mujoco.mj_forward(model, data)
    assert bp.grasp_point[2] == pytest.approx(bp.height)
    assert bp.lateral_point[2] == pytest.approx(LATERAL_HEIGHT_FRACTION * bp.height)
    assert bp.lateral_point[1] < 0
    # Both points lie on the surface: a ray towards the object from 5 cm out hits it after 5 cm.
    gids = object_geoms(model, bp)
    targets = ((bp.lateral_point, (0.0, 1.0, 0.0)), (bp.grasp_point, (0.0, 0.0, -1.0)))
    for point, direction in targets:
        start = np.array(point) - 0.05 * np.array(direction)
        hit = np.zeros(1, dtype=np.int32)
        dist = mujoco.mj_ray(model, data, start, np.array(direction), None, 1, -1, hit)
        assert int(hit[0]) in gids
        assert dist == pytest.approx(0.05, abs=1e-6)


PARTS = [
    Part("box", "box", (0.01, 0.02, 0.03), (0.02, 0.015, 0.03)),
    Part("cyl", "cylinder", (0.0, 0.01, 0.04), (0.02, 0.04)),
    Part("cyl_x", "cylinder", (0.01, 0.0, 0.02), (0.02, 0.03), axis="x"),
    Part("cap", "capsule", (0.0, 0.0, 0.05), (0.015, 0.035)),
    Part("cap_x", "capsule", (0.0, 0.0, 0.02), (0.02, 0.03), axis="x"),
    Part("ball", "sphere", (0.0, 0.0, 0.03), (0.03,)),
    Part("egg", "ellipsoid", (0.0, 0.0, 0.02), (0.05, 0.025, 0.02)),
    Part("pyr", "pyramid", (0.0, 0.0, 0.0), (0.04, 0.06)),
]


@pytest.mark.parametrize("part", PARTS, ids=lambda p: p.suffix)
def test_part_geometry_matches_mujoco(part):
    """The analytic top, extents, side profile and volume of each primitive kind agree with the
    compiled geom (ray casts, bounding box, MuJoCo's mass from a density)."""
    spec = mujoco.MjSpec()
    body = spec.worldbody.add_body(name="b")
    body.add_geom(name="g", density=1000.0, **part.geom_kwargs(spec, "g"))
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert model.body_mass[1] == pytest.approx(1000.0 * part.volume, rel=1e-6)
    centre, half = model.geom_aabb[0][:3], model.geom_aabb[0][3:]
    rot = data.geom_xmat[0].reshape(3, 3)
    np.testing.assert_allclose(np.abs(rot) @ half, part.half_extents, atol=1e-9)
    world_centre = rot @ centre + data.geom_xpos[0]
    assert world_centre[2] == pytest.approx(part.centre_z, abs=1e-9)
    hit = np.zeros(1, dtype=np.int32)
    x, y = part.pos[0], part.pos[1]
    down = mujoco.mj_ray(model, data, np.array([x, y, 1.0]), np.array([0.0, 0.0, -1.0]),
                         None, 1, -1, hit)  # fmt: skip
    assert 1.0 - down == pytest.approx(part.top, abs=1e-6)
    bottom, top = part.centre_z - part.half_extents[2], part.top
    for f in (0.05, 0.3, 0.5, 0.8, 0.97):
        z = bottom + f * (top - bottom)
        dist = mujoco.mj_ray(model, data, np.array([x, -1.0, z]), np.array([0.0, 1.0, 0.0]),
                             None, 1, -1, hit)  # fmt: skip
        assert -1.0 + dist == pytest.approx(y - part.half_depth(z), abs=1e-6), f
    assert part.half_depth(top + 1e-6) is None and part.half_depth(bottom - 1e-6) is None


# --- mass ------------------------------------------------------------------------------------


def body_mass(model, bp):
    return float(model.body_mass[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, bp.body)])


@pytest.mark.parametrize("name", ALL)
def test_default_mass_is_base_mass(name):
    model, _, bp = single(name)
    assert abs(body_mass(model, bp) - OBJECTS[name].base_mass) < 1e-9


@pytest.mark.parametrize("name", ALL)
@pytest.mark.parametrize("total", [0.2, 0.7, 0.35])
def test_requested_total_mass(name, total):
    model, _, bp = single(name, mass=total)
    assert abs(body_mass(model, bp) - total) < 1e-9


@pytest.mark.parametrize(
    "name",
    ["lshape_rough", "pyramid_smooth", "handle_cylinder_rough", *EVERYDAY],
)
def test_added_mass_keeps_centre_of_mass(name):
    model_a, _, bp = single(name)
    model_b, _, _ = single(name, mass=0.7)
    bid = mujoco.mj_name2id(model_a, mujoco.mjtObj.mjOBJ_BODY, bp.body)
    np.testing.assert_allclose(model_a.body_ipos[bid], model_b.body_ipos[bid], atol=1e-12)


def test_lshape_centre_of_mass_is_geometric():
    model, _, bp = single("lshape_rough")
    bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, bp.body)
    # Upright 20x40x80 mm at x = -10 mm, foot 20x40x20 mm at x = +10 mm (volume weights 4:1).
    np.testing.assert_allclose(model.body_ipos[bid], [-0.006, 0.0, 0.034], atol=1e-9)


@pytest.mark.parametrize("bad", [0.0, -0.1, float("nan")])
def test_bad_mass_and_friction_raise(bad):
    spec = mujoco.MjSpec()
    with pytest.raises(ValueError, match="mass="):
        build_object(spec, OBJECTS["cylinder_rough"], mass=bad)
    with pytest.raises(ValueError, match="friction="):
        build_object(spec, OBJECTS["cylinder_rough"], friction=bad)


# --- friction and contact --------------------------------------------------------------------


@pytest.mark.parametrize("name", ALL)
def test_friction_follows_surface(name):
    model, _, bp = single(name)
    expected = SURFACE_FRICTION[OBJECTS[name].surface]
    assert OBJECTS[name].friction == expected
    for g in object_geoms(model, bp):
        np.testing.assert_allclose(
            model.geom_friction[g], [expected, TORSIONAL_FRICTION, ROLLING_FRICTION]
        )
        assert model.geom_condim[g] == 6


def test_friction_override_and_colours():
    model, _, bp = single("cylinder_smooth", friction=0.8)
    (g,) = object_geoms(model, bp)
    assert model.geom_friction[g][0] == pytest.approx(0.8)
    rough, _, bp_r = single("cylinder_rough")
    smooth, _, bp_s = single("cylinder_smooth")
    rgba_r = rough.geom_rgba[geom_id(rough, bp_r.geoms[0])]
    rgba_s = smooth.geom_rgba[geom_id(smooth, bp_s.geoms[0])]
    assert rgba_r[:3].sum() < rgba_s[:3].sum()  # rough is darker


def test_two_objects_in_one_model():
    model, _, bps = scene(
        ("a", OBJECTS["pyramid_rough"], (-0.2, 0.0, 0.0)),
        ("b", OBJECTS["pyramid_smooth"], (0.2, 0.0, 0.0)),
        ("c", OBJECTS["lshape_rough"], (0.0, 0.2, 0.0)),
    )
    assert model.nmesh == 2
    assert len({g for bp in bps for g in bp.geoms}) == 4


# --- resting on the plane --------------------------------------------------------------------


@pytest.mark.parametrize(
    "name, mass", [(n, None) for n in ALL] + [(n, 0.7) for n in HANDLES + EVERYDAY]
)
def test_rests_on_plane(name, mass):
    model, data, bp = single(name, mass=mass)
    mujoco.mj_forward(model, data)
    assert abs(lowest_point(model, data, object_geoms(model, bp))) < 1e-9  # base at pos
    steps = int(round(1.0 / model.opt.timestep))
    for _ in range(steps):
        mujoco.mj_step(model, data)
    bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, bp.body)
    low = lowest_point(model, data, object_geoms(model, bp))
    assert abs(low) < 0.002, f"{name}: lowest point at {low * 1e3:.2f} mm"
    if name in SPHERES:
        # It may roll, but it stays on the plane.
        centre = data.geom_xpos[object_geoms(model, bp)[0]]
        assert abs(centre[2] - OBJECTS[name].size[0]) < 0.002
        assert np.linalg.norm(data.cvel[bid][3:5]) < 0.05
    else:
        up = data.xmat[bid].reshape(3, 3)[:, 2]
        assert up[2] > np.cos(np.radians(2.0)), f"{name} tipped: up axis {up}"
        np.testing.assert_allclose(data.xpos[bid][:2], [0.0, 0.0], atol=0.002)


# --- specs and selection ---------------------------------------------------------------------


def test_resolve_objects():
    assert resolve_objects("eigen") == OBJECT_GROUPS["eigen"]
    assert resolve_objects("handles") == OBJECT_GROUPS["handles"]
    assert resolve_objects("all") == OBJECT_GROUPS["all"]
    assert resolve_objects("everyday") == OBJECT_GROUPS["everyday"]
    assert set(OBJECT_GROUPS["everyday"]) <= set(resolve_objects("all"))
    assert resolve_objects("pyramid_rough") == ("pyramid_rough",)
    pair = ("lshape_smooth", "cylinder_rough")
    assert resolve_objects(list(pair)) == pair
    assert resolve_objects(("handle_sphere_rough",)) == ("handle_sphere_rough",)
    mixed = resolve_objects(["handles", "pyramid_rough"])
    assert mixed == (*OBJECT_GROUPS["handles"], "pyramid_rough")


@pytest.mark.parametrize("selection", ["banana", ["cylinder_rough", "banana"], [], ()])
def test_resolve_objects_rejects(selection):
    with pytest.raises(ValueError) as err:
        resolve_objects(selection)
    message = str(err.value)
    assert "cylinder_rough" in message and "handles" in message
    if selection:
        assert "banana" in message
    else:
        assert "empty" in message


def test_resolve_objects_rejects_empty_string():
    with pytest.raises(ValueError, match="cylinder_rough"):
        resolve_objects("")


BASE = OBJECTS["cylinder_rough"]


@pytest.mark.parametrize(
    "changes, fragment",
    [
        ({"shape": "cube"}, "'cube'"),
        ({"surface": "sticky"}, "'sticky'"),
        ({"family": "toy"}, "'toy'"),
        ({"size": (0.04, 0.0)}, "height=0.0"),
        ({"size": (-0.04, 0.095)}, "radius=-0.04"),
        ({"size": (0.04,)}, "2 values"),
        ({"base_mass": 0.0}, "base_mass=0.0"),
        ({"base_mass": -1.0}, "base_mass=-1.0"),
        ({"shape": "lshape", "size": (0.04, 0.08, 0.05, 0.04)}, "thickness=0.05"),
        ({"shape": "bottle", "size": (0.03, 0.15, 0.03, 0.03)}, "neck_radius=0.03 must be below"),
        ({"shape": "flat_bottle", "size": (0.08, 0.04, 0.15, 0.02, 0.03)}, "0.5 x depth=0.04"),
        ({"shape": "mug", "size": (0.04, 0.08, 0.005)}, "handle_reach=0.005"),
        ({"shape": "saucepan", "size": (0.05, 0.01, 0.08)}, "height=0.01"),
        ({"shape": "tube", "size": (0.18, 0.05)}, "3 values"),
        ({"shape": "ellipsoid", "size": (0.03, 0.03, float("inf"))}, "semi_z=inf"),
    ],
)
def test_invalid_specs_raise(changes, fragment):
    with pytest.raises(ValueError) as err:
        dataclasses.replace(BASE, **changes)
    assert fragment in str(err.value)


def test_invalid_spec_messages_list_expected_values():
    with pytest.raises(ValueError, match="'cylinder'.*'pyramid'.*'lshape'.*'sphere'.*'mug'"):
        ObjectSpec("x", "eigen", "cube", (1.0,), "rough", 0.1)
    with pytest.raises(ValueError, match="'rough'.*'smooth'"):
        ObjectSpec("x", "eigen", "sphere", (1.0,), "sticky", 0.1)
    with pytest.raises(ValueError, match="'eigen'.*'handle'.*'everyday'"):
        ObjectSpec("x", "toy", "sphere", (1.0,), "rough", 0.1)


def test_spec_is_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        BASE.base_mass = 1.0  # type: ignore[misc]
