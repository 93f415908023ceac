"""The chapter's primitives: table, frame convention, start poses, contact detector,
covariation rule, household objects (fast: no full episode)."""

from __future__ import annotations

import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import softgrasp_gym  # noqa: F401
from softgrasp_gym.controllers.covariation import (
    BASIS,
    COVARIATION_PRIMITIVES,
    N_ADAPTATIONS,
    covariation,
    load_templates,
    recording_metadata,
    select,
)
from softgrasp_gym.controllers.primitives import (
    CHAPTER_SUCCESS,
    HAND_IN_CHAPTER_FRAME,
    PRIMITIVE_NAMES,
    PRIMITIVES,
    angle_between,
    hand_axes,
    hand_quat,
    object_box,
    palm_normal,
    primitive,
    start_pose,
)
from softgrasp_gym.controllers.reactions import BOTTOM_PUSH, BOTTOM_TURN, GraspTiming, PrimitiveGrasp, Segment
from softgrasp_gym.models.hands import HANDS
from softgrasp_gym.models.household import (
    KINDS,
    LOCALISATION_ERROR,
    PLACEMENT_YAWS,
    TEST_OBJECTS,
    TRAIN_OBJECTS,
    _generate,
    draw_configuration,
)
from softgrasp_gym.models.objects import OBJECT_GROUPS, OBJECTS
from softgrasp_gym.sensors.contact import ContactDetectorSpec, FingertipContactDetector, contact_profile, fingertip_imus
from softgrasp_gym.sim import ObjectPlacement
from softgrasp_gym.tasks.options import TaskOptions
from softgrasp_gym.tasks.reactive_adapt import ReactiveAdapt
from softgrasp_gym.testing import hand_layouts

#: The chapter's table (../shared/docs/SEED-DIGEST.md, section 3), typed in again here.
CHAPTER_TABLE = {
    "top": ([0.0, 0.711, 0.0, 0.703], [0, 0, -1]),
    "top_left": ([0.269, 0.6570, -0.2721, 0.6496], [0, 0, -1]),
    "top_right": ([0.269, -0.657, -0.272, -0.649], [0, 0, -1]),
    "bottom": ([0.145, -0.696, 0.701, 0.030], [0, 1, 0]),
    "pinch": ([0.084, 0.816, 0.17, 0.458], [0, 0, -1]),
    "pinch_left": ([0.116, 0.733, 0.483, 0.463], [0, 0, -1]),
    "pinch_right": ([0.186, 0.890, -0.110, 0.400], [0, 0, -1]),
    "slide": ([0.0, 0.711, 0.0, 0.703], [0, 0, -1]),
    "lateral": ([0, -1, 0, 0], [0, 1, 0]),
}


# --- the table and the convention ----------------------------------------------------------------


def test_table_is_the_chapters_verbatim():
    assert PRIMITIVE_NAMES == tuple(CHAPTER_TABLE)
    for p in PRIMITIVES:
        q0, d = CHAPTER_TABLE[p.name]
        assert list(p.q0) == q0 and list(p.d) == d, p.name
    assert set(CHAPTER_SUCCESS) == set(PRIMITIVE_NAMES)


def test_mounting_is_a_proper_rotation():
    np.testing.assert_allclose(HAND_IN_CHAPTER_FRAME @ HAND_IN_CHAPTER_FRAME.T, np.eye(3))
    assert np.linalg.det(HAND_IN_CHAPTER_FRAME) == pytest.approx(1.0)


def test_top_is_palm_down_along_minus_z():
    top = primitive("top")
    assert angle_between(palm_normal(top), np.array([0.0, 0.0, -1.0])) < math.radians(1.0)
    assert angle_between(hand_axes(top)[:, 0], np.array([1.0, 0.0, 0.0])) < math.radians(1.0)
    assert top.d == (0.0, 0.0, -1.0)
    # the suite's own top grasp (identity) to 0.6 degrees
    assert 2 * math.acos(abs(hand_quat(top)[0])) < math.radians(0.7)


def test_every_quaternion_is_unit_and_canonical():
    for p in PRIMITIVES:
        q = hand_quat(p)
        assert np.linalg.norm(q) == pytest.approx(1.0) and q[0] >= 0, p.name


@pytest.mark.parametrize("p", PRIMITIVES, ids=lambda p: p.name)
def test_palm_faces_the_approach_except_lateral(p):
    cos = float(palm_normal(p) @ np.asarray(p.d))
    if p.name == "lateral":
        assert abs(cos) < 1e-6  # the palm looks across d, fingers down, thumb side leading
        assert hand_axes(p)[2, 0] < -0.99 and hand_axes(p)[1, 1] > 0.99
    else:
        assert cos > 0.55


def test_left_and_right_mirror_each_other():
    # Top-left and Top-right are mirror images through the hand's x-z plane at Top
    fingers = {n: hand_axes(primitive(n))[:, 0] for n in ("top_left", "top_right")}
    assert fingers["top_left"][1] == pytest.approx(-fingers["top_right"][1], abs=1e-3)
    assert fingers["top_left"][0] == pytest.approx(fingers["top_right"][0], abs=1e-3)


def test_unknown_primitive_is_named():
    with pytest.raises(ValueError, match="'flip'"):
        primitive("flip")


# --- start poses -----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def task():
    return ReactiveAdapt(TaskOptions.from_kwargs({"objects": [o.spec.name for o in TRAIN_OBJECTS]}))


@pytest.mark.parametrize("p", PRIMITIVES, ids=lambda p: p.name)
def test_start_pose_is_clear_of_the_object_and_the_table(task, p):
    for obj in TRAIN_OBJECTS[:: len(TRAIN_OBJECTS) // 6]:
        envelope, _ = task.hand_geometry(obj.spec.name)
        low, high = object_box(obj.spec.parts, 0.3)
        wrist, quat, travel = start_pose(p, envelope, (low, high), lead=0.03)
        np.testing.assert_allclose(quat, hand_quat(p))
        points = wrist + envelope.points @ hand_axes(p).T
        assert points[:, 2].min() >= 0.02 - 1e-9
        d = np.asarray(p.d)
        face = float(((low + high) / 2 - d * (high - low) / 2) @ d)
        assert (points @ d).max() <= face - 0.05 + 1e-9, obj.spec.name  # clearance 0.02 + lead 0.03
        assert travel > 0.05


def test_start_offset_moves_across_the_approach_only(task):
    p, obj = primitive("top"), TRAIN_OBJECTS[0].spec
    envelope, _ = task.hand_geometry(obj.name)
    box = object_box(obj.parts, 0.0)
    base, _, _ = start_pose(p, envelope, box)
    moved, _, _ = start_pose(p, envelope, box, offset=np.array([0.01, -0.02, 0.5]))
    np.testing.assert_allclose(moved - base, [0.01, -0.02, 0.0], atol=1e-12)


def test_a_top_approach_descends_palm_down_along_minus_z(task):
    name = TRAIN_OBJECTS[0].spec.name
    p = primitive("top")
    envelope, tips = task.hand_geometry(name)
    wrist, quat, travel = start_pose(p, envelope, object_box(OBJECTS[name].parts, 0.0), lead=0.03)
    sim = task.sim
    sim.reset(np.random.default_rng(0), [ObjectPlacement(name, 0.1, 1.0)], {"hand": (wrist, quat)})
    grasp = PrimitiveGrasp(sim, p, tips, envelope.palm_centre, travel)
    start, _ = sim.wrist_pose()
    for _ in range(30):
        grasp.command()
        sim.step(0.0)
        grasp.observe()
    assert grasp.phase == "approach"
    pos, rot = sim.palm_frame()
    moved = sim.wrist_pose()[0] - start
    assert moved[2] < -0.015 and np.linalg.norm(moved[:2]) < 1e-3
    assert angle_between(-rot[:, 2], np.array([0.0, 0.0, -1.0])) < math.radians(2.0)


# --- reactions --------------------------------------------------------------------------------------


def _waiting_grasp(task, name: str, obj: str = "household_train_box0_smooth") -> PrimitiveGrasp:
    p = primitive(name)
    envelope, tips = task.hand_geometry(obj)
    wrist, quat, travel = start_pose(p, envelope, object_box(OBJECTS[obj].parts, 0.0), lead=0.03)
    task.sim.reset(np.random.default_rng(1), [ObjectPlacement(obj, 0.1, 1.0)], {"hand": (wrist, quat)})
    return PrimitiveGrasp(task.sim, p, tips, envelope.palm_centre, travel)


def test_bottom_reaction_turns_about_x_then_pushes_along_y(task):
    first, push = _waiting_grasp(task, "bottom").reaction_segments()
    assert first.turn == (BOTTOM_TURN, 0.0, 0.0) and first.pivot == "palm"
    assert push.shift == (0.0, BOTTOM_PUSH, 0.0) and push.turn == (0.0, 0.0, 0.0)


def test_slide_reaction_presses_slides_to_the_edge_releases_and_hooks(task):
    grasp = _waiting_grasp(task, "slide")
    press, slide, release, hook = grasp.reaction_segments()
    assert press.shift[2] < -0.01 + 1e-9 and release.shift == (0.0, 0.0, 0.01)
    pos, quat = task.sim.wrist_target()
    palm = pos + grasp._rotation(quat) @ grasp.palm_centre
    assert palm[0] + slide.shift[0] == pytest.approx(task.sim.scene.table_half_size[0] - grasp.timing.edge_margin)
    assert slide.shift[1:] == (0.0, 0.0)
    assert hook.shift == (0.1, 0.0, 0.05) and hook.turn == pytest.approx((0.0, math.pi / 12, 0.0))


def test_pinches_close_without_moving(task):
    assert _waiting_grasp(task, "pinch").reaction_segments() == []


def test_adaptations_need_a_covariation_primitive_and_a_finite_move(task):
    with pytest.raises(ValueError, match="'pinch'"):
        _waiting_grasp(task, "pinch").set_adaptation(np.zeros(2))
    with pytest.raises(ValueError, match="finite move"):
        _waiting_grasp(task, "top").set_adaptation(np.array([np.nan, 0.0]))


def test_timing_rejects_bad_values():
    with pytest.raises(ValueError, match="approach_speed"):
        GraspTiming(approach_speed=0.0)
    with pytest.raises(ValueError, match="hold_time"):
        GraspTiming(hold_time=-1.0)
    assert Segment(1.0).pivot == "wrist"


# --- contact detection ------------------------------------------------------------------------------


def _noise(rng, n, tips=5, sigma=0.02):
    return np.array([0.0, 0.0, 9.81]) + rng.normal(0.0, sigma, size=(n, tips, 3))


def test_detector_stays_quiet_in_free_motion_and_fires_on_a_jolt():
    rng = np.random.default_rng(0)
    det = FingertipContactDetector(5, 1 / 70)
    samples = _noise(rng, 400)
    assert not any(det.update(s) for s in samples)
    assert det.armed
    jolt = _noise(rng, 1)[0]
    jolt[3] += [0.0, 0.0, 1.0]
    assert det.update(jolt) and det.detected_at == 400
    np.testing.assert_allclose(det.mean, samples[-det.baseline_samples :].mean(axis=0))


def test_detector_ignores_the_guard_and_tracks_slow_drift():
    rng = np.random.default_rng(1)
    det = FingertipContactDetector(5, 1 / 70)
    samples = _noise(rng, 300)
    samples[: det.guard_samples] += 5.0  # the start transient
    samples += np.linspace(0.0, 1.0, 300)[:, None, None] * np.array([0.3, 0.0, 0.0])  # fingers settling
    assert not any(det.update(s) for s in samples)


def test_detector_floor_holds_for_noise_free_readings():
    det = FingertipContactDetector(2, 1 / 70, ContactDetectorSpec(floor=0.25))
    quiet = np.tile([0.0, 0.0, 9.81], (2, 1))
    for _ in range(det.guard_samples + det.baseline_samples + det.calibration_samples):
        det.update(quiet)
    np.testing.assert_allclose(det.threshold, 0.25)
    assert not det.update(quiet + [0.2, 0.0, 0.0])
    assert det.update(quiet + [0.3, 0.0, 0.0])


def test_detector_rejects_bad_input():
    with pytest.raises(ValueError, match=r"\(5, 3\)"):
        FingertipContactDetector(5, 1 / 70).update(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="calibration"):
        ContactDetectorSpec(calibration=0.0)
    with pytest.raises(ValueError, match="k_sigma"):
        ContactDetectorSpec(k_sigma=float("nan"))


def test_contact_profile_is_the_signed_sensor_z_deviation():
    window = np.zeros((4, 2, 3))
    window[:, :, 2] = [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0], [7.0, 8.0]]
    np.testing.assert_allclose(contact_profile(window, np.array([[0, 0, 1.0], [9, 9, 2.0]])),
                               [[0, 0], [2, 2], [4, 4], [6, 6]])


@pytest.mark.parametrize("hand", sorted(HANDS))
def test_fingertip_imus_are_each_fingers_most_distal(hand):
    from softgrasp_gym.models.scene import build_scene

    spec, blueprint = build_scene(hand, hand_layouts(hand)[0], "cylinder_rough")
    model = spec.compile()
    tips = fingertip_imus(model, blueprint.imu_sites, blueprint.hand.finger_geoms)
    assert len(tips) == len(blueprint.hand.finger_geoms)
    for tip, (finger, geoms) in zip(tips, blueprint.hand.finger_geoms.items()):
        body = model.site(blueprint.imu_sites[tip]).bodyid[0]
        bodies = [model.geom(g).bodyid[0] for g in geoms]
        assert body in bodies, finger
        later = bodies[bodies.index(body) + 1 :]
        carried = {model.site(s).bodyid[0] for s in blueprint.imu_sites}
        assert not set(later) & carried, finger


# --- covariation -------------------------------------------------------------------------------------


def test_basis_is_none_eight_directions_and_four_long_moves():
    assert BASIS.shape == (N_ADAPTATIONS, 2) == (13, 2)
    norms = np.linalg.norm(BASIS, axis=1)
    np.testing.assert_allclose(norms, [0.0] + [0.02] * 8 + [0.04] * 4, atol=1e-12)
    assert len({tuple(np.round(b, 9)) for b in BASIS}) == 13


def test_covariation_rule_is_the_integral_of_the_inner_product():
    rng = np.random.default_rng(2)
    templates = rng.normal(size=(13, 14, 5))
    profile = templates[7] + 0.01 * rng.normal(size=(14, 5))
    values = covariation(profile, templates, 0.5)
    np.testing.assert_allclose(values[3], 0.5 * float(np.sum(profile * templates[3])))
    assert select(profile, templates, 0.5) == 7
    with pytest.raises(ValueError, match="must be"):
        covariation(profile[:3], templates, 0.5)


@pytest.mark.parametrize("hand", sorted(HANDS))
def test_recordings_ship_for_every_hand_and_covariation_primitive(hand):
    for name in COVARIATION_PRIMITIVES:
        templates = load_templates(hand, name)
        assert templates.shape[:2] == (13, 14) and np.isfinite(templates).all()
    meta = recording_metadata()
    assert not meta["commit"].endswith("-dirty") and meta["commit"] != "unknown"
    assert set(meta["objects"]["top"]) <= {o.spec.name for o in TRAIN_OBJECTS}


def test_missing_recording_is_a_clear_error():
    with pytest.raises(ValueError, match="scripts/record_adaptations.py|recorded"):
        load_templates("nohand", "top")


# --- household objects --------------------------------------------------------------------------------


def test_household_sets():
    train, test = {o.spec.name for o in TRAIN_OBJECTS}, {o.spec.name for o in TEST_OBJECTS}
    assert len(test) >= 20 and len(train) == 3 * len(KINDS) and not train & test
    assert OBJECT_GROUPS["household_test"] == tuple(o.spec.name for o in TEST_OBJECTS)
    assert set(OBJECT_GROUPS["household"]) == train | test
    assert not set(OBJECT_GROUPS["all"]) & (train | test)  # "all" stays v0's catalogue
    for obj in (*TRAIN_OBJECTS, *TEST_OBJECTS):
        assert OBJECTS[obj.spec.name] is obj.spec and obj.spec.family == "household"
    # every label has test objects
    kinds = {k.name: k for k in KINDS}
    labels = {kinds[o.kind].label(math.radians(y)) for o in TEST_OBJECTS for y in PLACEMENT_YAWS[o.kind]}
    assert labels == set(PRIMITIVE_NAMES)


def test_household_generation_is_reproducible():
    train, test = _generate()
    assert [o.spec for o in train] == [o.spec for o in TRAIN_OBJECTS]
    assert [o.spec for o in test] == [o.spec for o in TEST_OBJECTS]


def test_configurations_draw_yaws_labels_and_errors():
    rng = np.random.default_rng(3)
    seen = set()
    for obj in TEST_OBJECTS:
        for _ in range(20):
            config = draw_configuration(obj.spec.name, rng)
            assert np.hypot(*config.error) <= LOCALISATION_ERROR
            assert config.label in PRIMITIVE_NAMES
            seen.add(config.label)
    assert seen == set(PRIMITIVE_NAMES)
    other = draw_configuration("cylinder_rough", rng)
    assert other.label == "" and -math.pi <= other.yaw <= math.pi


def test_household_object_names_a_bad_tray():
    from softgrasp_gym.models.objects import ObjectSpec

    with pytest.raises(ValueError, match="wall"):
        ObjectSpec("household_bad_rough", "household", "tray", (0.1, 0.05, 0.06, 0.03, 0.02), "rough", 0.1)


def test_objects_of_a_configuration_compile_in_the_scene():
    env = gym.make("softgrasp/PrimitiveSelect-v0", objects="household_test")
    try:
        obs, info = env.reset(seed=0)
        assert info["object"] in {o.spec.name for o in TEST_OBJECTS}
        assert isinstance(env.unwrapped.sim.model, mujoco.MjModel)
    finally:
        env.close()
