"""Physics tests: IMU readings, adaptive synergy and scripted grasps, on measured quantities.

Hand/glove tests are parameterised over the hand registry (``HANDS``) and both glove
layouts, so a hand registered later is covered without editing this file. Scenes are built
with :func:`build_scene` and compiled here; the task-level tests go through ``gym.make``.
"""

from __future__ import annotations

import functools
import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import softgrasp_gym  # noqa: F401  (registers the tasks)
from softgrasp_gym.agents import grasp_for
from softgrasp_gym.testing import scripted_grasp_run
from softgrasp_gym.tasks.grasp_lift import LIFT_TARGET
from softgrasp_gym.models.hands import HANDS
from softgrasp_gym.models.scene import IMU_RATE_HZ, SceneSpec, build_scene
from softgrasp_gym.sensors.imu import LAYOUTS
from softgrasp_gym.sensors.noise import IMUNoiseSpec

HAND_NAMES = sorted(HANDS)
LAYOUT_NAMES = sorted(LAYOUTS)
G = 9.81  # the scene's gravity (MuJoCo default), m/s^2
FAR_OBJECT = "cylinder_rough"  # any object: it stays on the table, far below the hand
WRIST_HIGH = np.array([0.0, 0.0, 0.40])  # m: > 0.2 m above the object's top


# -- helpers ------------------------------------------------------------------------------
class Scene:
    """A compiled scene with the hand floating high above the table, fingers at rest."""

    def __init__(self, hand: str, layout: str, edit=None, scene: SceneSpec | None = None):
        spec, self.bp = build_scene(hand, layout, FAR_OBJECT, scene)
        if edit is not None:
            edit(spec, self.bp)
        self.m = spec.compile()
        self.d = mujoco.MjData(self.m)
        self.h = self.bp.hand.bind(self.m)
        m = self.m
        mount = self.bp.manipulator().mount
        self.wrist = m.body(mount.wrist_body).id
        self.wrist_qadr = m.jnt_qposadr[m.body_jntadr[self.wrist]]
        self.mocap = int(m.body_mocapid[m.body(mount.target_body).id])
        self.weld = [
            i
            for i in range(m.neq)
            if m.eq_type[i] == mujoco.mjtEq.mjEQ_WELD and self.wrist in (m.eq_obj1id[i], m.eq_obj2id[i])
        ]
        assert len(self.weld) == 1, "expected one weld between the wrist and its target"
        self.acc_adr = np.array([m.sensor(f"{s}_acc").adr[0] for s in self.bp.imu_sites])
        self.gyro_adr = np.array([m.sensor(f"{s}_gyro").adr[0] for s in self.bp.imu_sites])
        self.site_ids = np.array([m.site(s).id for s in self.bp.imu_sites])
        self.hand_geom = self.h.geom_to_part >= 0

    def place(self, quat=(1.0, 0.0, 0.0, 0.0), pos=WRIST_HIGH) -> None:
        m, d = self.m, self.d
        mujoco.mj_resetData(m, d)
        d.qpos[self.wrist_qadr : self.wrist_qadr + 3] = pos
        d.qpos[self.wrist_qadr + 3 : self.wrist_qadr + 7] = quat
        d.qpos[self.h.qpos_adr] = m.qpos_spring[self.h.qpos_adr]
        d.mocap_pos[self.mocap] = pos
        d.mocap_quat[self.mocap] = quat
        mujoco.mj_forward(m, d)

    def acc(self) -> np.ndarray:
        """(n_imu, 3) accelerometer readings of the sensors evaluated by the last mj_step."""
        return self.d.sensordata[self.acc_adr[:, None] + np.arange(3)].copy()

    def gyro(self) -> np.ndarray:
        return self.d.sensordata[self.gyro_adr[:, None] + np.arange(3)].copy()

    def gyro_world(self) -> np.ndarray:
        """Gyro readings in the world frame. After mj_step, site_xmat is still the kinematics
        of the state the sensors were evaluated at (the step integrates qpos afterwards)."""
        rot = self.d.site_xmat[self.site_ids].reshape(-1, 3, 3)
        return np.einsum("nij,nj->ni", rot, self.gyro())

    def hand_contacts(self) -> int:
        """Contacts between the hand and anything else (self-contacts are internal forces)."""
        geoms = self.d.contact.geom[: self.d.ncon]
        return int((self.hand_geom[geoms].sum(axis=1) == 1).sum())

    def steps(self, seconds: float) -> int:
        return int(round(seconds / self.m.opt.timestep))


def hand_layouts():
    return [pytest.param(h, lay, id=f"{h}-{lay}") for h in HAND_NAMES for lay in LAYOUT_NAMES]


def first_layout(hand: str) -> str:
    """The first glove layout (in name order) that this hand carries."""
    for layout in LAYOUT_NAMES:
        try:
            build_scene(hand, layout, FAR_OBJECT)
        except ValueError as error:
            if "layout" not in str(error):
                raise
        else:
            return layout
    raise AssertionError(f"hand {hand!r} carries none of the layouts {LAYOUT_NAMES}")


def make_scene(hand: str, layout: str, **kwargs) -> Scene:
    try:
        return Scene(hand, layout, **kwargs)
    except ValueError as error:  # a hand without this glove layout
        if "layout" in str(error):
            pytest.skip(str(error))
        raise


def make_env(**options):
    try:
        return gym.make("softgrasp/GraspLift-v0", **options)
    except ValueError as error:  # a hand without this glove layout
        if "layout" in str(error):
            pytest.skip(str(error))
        raise


def grasp_quats(hand: str, layout: str) -> dict[str, tuple]:
    spec, bp = build_scene(hand, layout, FAR_OBJECT)
    return {g: quat for g, (_, quat) in bp.hand.approach_offsets.items()}


# -- 1. IMU physics -----------------------------------------------------------------------
@pytest.mark.parametrize("hand, layout", hand_layouts())
def test_hand_at_rest_reads_gravity_and_no_rotation(hand, layout):
    s = make_scene(hand, layout)
    worst_acc, worst_gyro = 0.0, 0.0
    for grasp, quat in grasp_quats(hand, layout).items():
        s.place(quat)
        mujoco.mj_step(s.m, s.d, nstep=s.steps(3.0))  # wrist held by the weld, fingers settle
        assert s.hand_contacts() == 0
        acc_err = np.abs(np.linalg.norm(s.acc(), axis=1) - G)
        gyro = np.linalg.norm(s.gyro(), axis=1)
        worst_acc, worst_gyro = max(worst_acc, acc_err.max()), max(worst_gyro, gyro.max())
        assert acc_err.max() < 0.05, (grasp, dict(zip(s.bp.imu_sites, acc_err.round(4))))
        assert gyro.max() < 1e-3, (grasp, dict(zip(s.bp.imu_sites, gyro.round(6))))
    print(f"\n[{hand}/{layout}] rest: max ||a|-g| = {worst_acc:.2e} m/s^2, max |w| = {worst_gyro:.2e} rad/s")


@pytest.mark.parametrize("hand, layout", hand_layouts())
def test_glove_in_free_fall_reads_zero_acceleration(hand, layout):
    s = make_scene(hand, layout)
    s.place(grasp_quats(hand, layout)["lateral"])
    s.d.eq_active[s.weld] = 0  # release the wrist ...
    s.m.body_gravcomp[:] = 0.0  # ... and stop compensating the palm's weight
    z0 = s.d.xpos[s.wrist, 2]
    worst = 0.0
    for _ in range(s.steps(0.2)):  # falls ~0.2 m, still > 0.1 m above the object
        mujoco.mj_step(s.m, s.d)
        assert s.hand_contacts() == 0
        worst = max(worst, np.linalg.norm(s.acc(), axis=1).max())
    mujoco.mj_forward(s.m, s.d)  # kinematics at d.time (mj_step leaves the pre-step ones)
    drop = z0 - s.d.xpos[s.wrist, 2]
    t = s.d.time
    assert drop == pytest.approx(0.5 * G * t * t, rel=0.02)  # it really fell
    print(f"\n[{hand}/{layout}] free fall {drop * 1000:.0f} mm: max |a| = {worst:.2e} m/s^2")
    assert worst < 0.05


@pytest.mark.parametrize("hand, layout", hand_layouts())
def test_spinning_hand_gyros_read_the_spin_rate(hand, layout):
    """The wrist target turns at 2 rad/s about world z; after the fingers settle in the
    rotating frame the hand turns rigidly, and every gyro (rotated to world) reads 2 rad/s
    about z. The spin axis is vertical so that gravity is constant in the hand frame."""
    rate, axis = 2.0, np.array([0.0, 0.0, 1.0])
    s = make_scene(hand, layout)
    worst = 0.0
    for grasp, quat0 in grasp_quats(hand, layout).items():
        s.place(quat0)
        quat0 = np.asarray(quat0, dtype=float)
        spin, quat = np.empty(4), np.empty(4)
        readings = []
        n = s.steps(3.0)
        for k in range(n):
            mujoco.mju_axisAngle2Quat(spin, axis, rate * (k + 1) * s.m.opt.timestep)
            mujoco.mju_mulQuat(quat, spin, quat0)
            s.d.mocap_quat[s.mocap] = quat
            mujoco.mj_step(s.m, s.d)
            if k >= n - s.steps(0.5):
                readings.append(s.gyro_world())
        readings = np.array(readings)  # (T, n_imu, 3)
        assert s.hand_contacts() == 0
        err = np.linalg.norm(readings - rate * axis, axis=2) / rate
        worst = max(worst, err.max())
        assert err.max() < 0.01, (grasp, dict(zip(s.bp.imu_sites, err.max(axis=0).round(4))))
    print(f"\n[{hand}/{layout}] spin 2 rad/s: max relative gyro error = {worst:.2e}")


@pytest.mark.parametrize("n_substeps", [5, 7, 10])
def test_imu_timestamps_are_exact(n_substeps):
    env = gym.make(
        "softgrasp/GraspLift-v0", objects=FAR_OBJECT, imu_noise=False, scene=SceneSpec(n_substeps=n_substeps)
    )
    sim = env.unwrapped.sim
    _, info = env.reset(seed=0)
    ts = sim.model.opt.timestep
    assert ts == 1.0 / (IMU_RATE_HZ * n_substeps)
    assert sim.time == 0.0 and info["time"] == 0.0
    action = np.array([0.0, 0.0, 0.1, 0.0, 0.0, 0.3, 1.0], dtype=np.float32)  # rising, turning, closing
    worst = 0.0
    for k in range(1, 701):
        if k == 700:  # replay the last sample's substeps on a copy, stopping one short
            twin = mujoco.MjData(sim.model)
            mujoco.mj_copyData(twin, sim.model, sim.data)
        _, _, terminated, truncated, info = env.step(action)
        expected = k / IMU_RATE_HZ - ts
        worst = max(worst, abs(sim.time - expected))
        assert info["time"] == sim.time
        assert sim.time == pytest.approx(expected, rel=0, abs=1e-12)  # no drift, fp rounding only
        assert sim.data.time - ts == pytest.approx(expected, rel=0, abs=1e-9)
    # The sample describes the state at sim.time: one substep before the physics clock.
    twin.ctrl[:] = sim.data.ctrl
    twin.mocap_pos[:], twin.mocap_quat[:] = sim.data.mocap_pos, sim.data.mocap_quat
    mujoco.mj_step(sim.model, twin, nstep=n_substeps - 1)
    assert twin.time == pytest.approx(sim.time, rel=0, abs=1e-9)
    mujoco.mj_forward(sim.model, twin)
    n = sim.glove.n_imu
    start = sim.model.sensor(f"{sim.blueprint.imu_sites[0]}_acc").adr[0]
    replayed = twin.sensordata[start : start + 6 * n].reshape(n, 6)
    np.testing.assert_allclose(replayed, info["imu_clean"], rtol=0, atol=1e-9)
    print(f"\n[n_substeps={n_substeps}] max |time - (k/70 - dt)| over 700 steps = {worst:.1e} s")
    env.close()


def _still(closure: float = -1.0) -> np.ndarray:
    action = np.zeros(7, dtype=np.float32)
    action[6] = closure
    return action


@pytest.mark.parametrize("hand, layout", hand_layouts())
def test_white_noise_statistics_through_the_env(hand, layout):
    noise = IMUNoiseSpec.off().replace(white=True)
    env = make_env(hand=hand, imu_layout=layout, objects=FAR_OBJECT, imu_noise=noise)
    obs, info = env.reset(seed=3)
    diffs = [obs["imu"][-1] - info["imu_clean"]]
    for _ in range(300):
        obs, _, _, _, info = env.step(_still())
        diffs.append(obs["imu"][-1].astype(np.float64) - info["imu_clean"])
    diffs = np.array(diffs)  # (T, n_imu, 6)
    env.close()
    groups = (("accel", slice(0, 3), noise.accel_white_std), ("gyro", slice(3, 6), noise.gyro_white_std))
    for name, channels, std in groups:
        sample = diffs[:, :, channels].ravel()
        assert sample.size >= 10_000
        measured = sample.std()
        print(f"\n[{hand}/{layout}] {name} white std {measured:.4g} vs {std:.4g} ({sample.size} samples)")
        assert measured == pytest.approx(std, rel=0.05)
        assert abs(sample.mean()) < 5 * std / math.sqrt(sample.size)


@pytest.mark.parametrize("hand, layout", hand_layouts())
def test_noise_free_observation_equals_clean_readings(hand, layout):
    env = make_env(hand=hand, imu_layout=layout, objects=FAR_OBJECT, imu_noise=False)
    obs, info = env.reset(seed=1)
    history = [info["imu_clean"]]
    for _ in range(40):
        obs, _, _, _, info = env.step(_still(1.0))
        history.append(info["imu_clean"])
        np.testing.assert_array_equal(obs["imu"][-1], info["imu_clean"].astype(np.float32))
    window = len(obs["imu"])
    np.testing.assert_array_equal(obs["imu"], np.array(history[-window:], dtype=np.float32))
    assert np.abs(np.diff(np.array(history), axis=0)).max() > 0.1  # the readings did change
    env.close()


# -- 2. Adaptive synergy ------------------------------------------------------------------
def _finger_joints(model: mujoco.MjModel, bp, finger: str) -> list[int]:
    """Joints of a finger: the hand's joints on the bodies that carry the finger's geoms."""
    bodies = {int(model.geom_bodyid[model.geom(g).id]) for g in bp.finger_geoms[finger]}
    return [model.joint(j).id for j in bp.joint_names if model.jnt_bodyid[model.joint(j).id] in bodies]


def _blocked_finger(bp) -> str:
    fingers = list(bp.finger_geoms)
    return "index" if "index" in fingers else [f for f in fingers if f != "thumb"][0]


@functools.lru_cache(maxsize=None)
def synergy_runs(hand: str, command: float) -> dict:
    """Free and index-blocked closure of a hand held still, palm down, with one command.

    The index is blocked by locking each of its joints at its rest angle with a stiff joint
    equality (added to the spec, switched on for the blocked run only): a rigid block that
    works for any hand's geometry, where a box geom in the finger's path would have to be
    placed per hand. Per-finger closure is the sum of the finger's flexion joint angles
    (abduction joints excluded) relative to rest, after 2.5 s at the command.
    """
    layout = first_layout(hand)
    spec0, bp0 = build_scene(hand, layout, FAR_OBJECT)
    model0 = spec0.compile()
    blocked = _blocked_finger(bp0.hand)
    locked = [model0.joint(j).name for j in _finger_joints(model0, bp0.hand, blocked)]

    def lock(spec, bp):
        for name in locked:
            eq = spec.add_equality(
                name=f"lock_{name}", type=mujoco.mjtEq.mjEQ_JOINT, objtype=mujoco.mjtObj.mjOBJ_JOINT, name1=name
            )
            eq.data[:5] = [spec.joint(name).springref, 0, 0, 0, 0]
            eq.solref = [0.004, 1.0]
            eq.active = False

    s = make_scene(hand, layout, edit=lock)
    m, d = s.m, s.d
    locks = [m.equality(f"lock_{n}").id for n in locked]
    flex = {
        f: [j for j in _finger_joints(m, s.bp.hand, f) if "abduction" not in m.joint(j).name]
        for f in s.bp.hand.finger_geoms
    }
    lo, hi = s.h.closure_range
    out = {"blocked_finger": blocked, "biastype": int(m.actuator_biastype[s.h.actuator_id])}
    for run, block in (("free", False), ("blocked", True)):
        s.place()
        d.eq_active[locks] = int(block)
        mujoco.mj_step(m, d, nstep=s.steps(1.0))
        open_closure = s.h.closure(d)
        d.ctrl[s.h.actuator_id] = command
        tendon = []
        for _ in range(s.steps(2.5)):
            mujoco.mj_step(m, d)
            tendon.append(d.ten_length[s.h.tendon_id])
        assert s.hand_contacts() == 0
        out[run] = dict(
            open=open_closure,
            closure=s.h.closure(d),
            raw=(np.array(tendon) - lo) / (hi - lo),
            effort=s.h.effort(d),
            fingers={
                f: float(sum(d.qpos[m.jnt_qposadr[j]] - m.qpos_spring[m.jnt_qposadr[j]] for j in js))
                for f, js in flex.items()
            },
        )
    return out


@pytest.mark.parametrize("hand", HAND_NAMES)
def test_adaptive_synergy_other_fingers_close_around_a_blocked_index(hand):
    r = synergy_runs(hand, 1.0)
    free, blk = r["free"]["fingers"], r["blocked"]["fingers"]
    blocked = r["blocked_finger"]
    ratio = {f: blk[f] / free[f] for f in free}
    shares = ", ".join(f"{f} {100 * v:.1f}%" for f, v in ratio.items())
    print(f"\n[{hand}] {blocked} blocked, closure blocked/free: {shares}")
    for f in free:
        assert free[f] > 0.3, f"{f} barely closes when free ({free[f]:.3f} rad)"
        if f != blocked:
            assert ratio[f] >= 0.9, f"{f} reaches {100 * ratio[f]:.1f}% of its free closure"
    assert abs(blk[blocked]) < 0.1 * free[blocked], "the block does not hold the finger"


@pytest.mark.parametrize("hand", HAND_NAMES)
def test_closure_reading_open_and_fully_closed(hand):
    r = synergy_runs(hand, 1.0)
    free, blk = r["free"], r["blocked"]
    print(
        f"\n[{hand}] closure open {free['open']:.3f}, fully closed free {free['closure']:.3f},"
        f" blocked {blk['closure']:.3f}"
    )
    for run in (free, blk):
        assert 0.0 <= run["open"] <= 1.0 and 0.0 <= run["closure"] <= 1.0
        assert run["open"] < 0.05
    assert free["closure"] > 0.9
    assert blk["closure"] < free["closure"]
    # the encoder clips; the raw tendon reading it clips stays inside [0, 1] anyway
    assert free["raw"].max() <= 1.0 and min(free["raw"].min(), blk["raw"].min()) >= 0.0


EFFORT_XFAIL: dict = {}


@pytest.mark.parametrize(
    "hand, command",
    [
        pytest.param(
            h, u, id=f"{h}-u{u}",
            marks=[pytest.mark.xfail(strict=True, reason=EFFORT_XFAIL[h, u])] if (h, u) in EFFORT_XFAIL else [],
        )
        for h in HAND_NAMES
        for u in (1.0, 0.5)
    ],
)
def test_effort_is_higher_when_a_finger_is_blocked(hand, command):
    r = synergy_runs(hand, command)
    free, blk = r["free"]["effort"], r["blocked"]["effort"]
    print(f"\n[{hand}] command {command}: effort free {free:.2f}, blocked {blk:.2f}")
    if r["biastype"] == mujoco.mjtBias.mjBIAS_NONE:
        assert blk == pytest.approx(free)
        pytest.skip(f"{hand}: open-loop force/pressure actuator, effort = command ({free:.1f}) whatever the load")
    assert blk > free


# -- 3. Grasp sanity with the scripted controller -----------------------------------------
def scripted_run(obj: str, grasp: str, mass: float, seed: int, effort: float | None = None, version: str = "v0") -> dict:
    """:func:`softgrasp_gym.testing.scripted_grasp_run` on GraspLift-``version``, cached (on every
    argument passed by position, so a default and the same value given by name hit one entry)."""
    return _cached_run(obj, grasp, mass, seed, effort, version)


@functools.lru_cache(maxsize=None)
def _cached_run(obj: str, grasp: str, mass: float, seed: int, effort: float | None, version: str) -> dict:
    return scripted_grasp_run(obj, grasp, mass, seed, effort, physics=version)


SEEDS = range(10)
#: the tests that read the same cached runs (the rough cylinder's v0 grasps) share a pytest-xdist
#: worker (``--dist loadgroup``, pyproject.toml), so each run is simulated once
shares_v0_runs = pytest.mark.xdist_group("scripted_v0_runs")


@shares_v0_runs
def test_scripted_lateral_grasp_lifts_200g_rough_cylinder():
    grasp = grasp_for("cylinder_rough")
    assert grasp == "lateral"
    runs = [scripted_run("cylinder_rough", grasp, 0.2, seed) for seed in SEEDS]
    wins = sum(r["success"] for r in runs)
    marks = " ".join("+" if r["success"] else "-" for r in runs)
    print(f"\n[lateral, cylinder_rough 200 g] success {wins}/10 (seeds 0-9: {marks})")
    assert wins >= 7


@shares_v0_runs
def test_scripted_top_grasp_lifts_200g_rough_cylinder():
    runs = [scripted_run("cylinder_rough", "top", 0.2, seed) for seed in SEEDS]
    wins = sum(r["success"] for r in runs)
    marks = " ".join("+" if r["success"] else "-" for r in runs)
    print(f"\n[top, cylinder_rough 200 g] success {wins}/10 (seeds 0-9: {marks})")
    assert wins >= 5


def test_weak_closure_drops_700g_smooth_cylinder():
    grasp = grasp_for("cylinder_smooth")
    full = [scripted_run("cylinder_smooth", grasp, 0.7, seed) for seed in range(5)]
    weak = [scripted_run("cylinder_smooth", grasp, 0.7, seed, effort=0.10) for seed in range(5)]
    print(
        f"\n[{grasp}, cylinder_smooth 700 g] held at full effort: {sum(r['success'] for r in full)}/5; "
        "max lift per seed at 10% effort (mm): " + " ".join(f"{1000 * r['max_lift']:.1f}" for r in weak)
    )
    assert sum(r["success"] for r in full) >= 4  # the grasp itself holds the object
    for r in weak:
        assert not r["success"]
        assert r["lift"] < LIFT_TARGET  # not held at the target when the episode ends


@pytest.mark.parametrize("version", [pytest.param("v0", marks=shares_v0_runs), "v1", "v2", "v3"])
@pytest.mark.parametrize("grasp", ["lateral", "top"])
def test_stable_grasp_creeps_less_than_1mm_in_5s(grasp, version):
    runs = {seed: scripted_run("cylinder_rough", grasp, 0.2, seed, version=version) for seed in SEEDS}
    held = {seed: r["creep_mm"] for seed, r in runs.items() if r["success"]}
    figures = ", ".join(f"seed {k}: {v:.2f}" for k, v in held.items())
    print(f"\n[GraspLift-{version}, {grasp}, cylinder_rough 200 g] creep over 5 s of holding (mm): {figures}")
    assert len(held) >= 7, f"only {len(held)} of 10 grasps held"
    assert all(v is not None for v in held.values())
    assert max(held.values()) < 1.0
