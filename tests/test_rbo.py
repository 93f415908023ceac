"""Tests of the continuum (RBO Hand 2-like) soft hand: structure, bending, closure, grasps, IMUs."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import softgrasp_gym  # noqa: F401  (registers the tasks)
from softgrasp_gym.controllers.scripted import ScriptedGrasp, grasp_for
from softgrasp_gym.models.hands import HANDS, make_hand
from softgrasp_gym.models.hands.rbo import CHAINS, RBOHand, RBOHandSpec
from softgrasp_gym.models.scene import SceneSpec

SPEC = RBOHandSpec()
CONTROL_DT = 1.0 / 70.0
SUBSTEPS = SceneSpec().n_substeps


def free_hand(spec: RBOHandSpec | None = None, quat=(1.0, 0.0, 0.0, 0.0)):
    """The hand alone on a fixed wrist 0.5 m above nothing, with the scene's integrator."""
    model_spec = mujoco.MjSpec()
    model_spec.compiler.degree = False
    model_spec.option.timestep = SceneSpec().timestep
    model_spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    wrist = model_spec.worldbody.add_body(name="wrist", pos=[0.0, 0.0, 0.5], quat=list(quat))
    blueprint = RBOHand(spec).build(wrist, model_spec)
    model = model_spec.compile()
    return model, mujoco.MjData(model), blueprint


def chain_angles(model, data, chain: str, n: int) -> np.ndarray:
    return np.array([data.qpos[model.joint(f"{chain}_bend{k}").qposadr[0]] for k in range(n)])


@pytest.fixture(scope="module")
def pressurised():
    """A free hand at full pressure for 3 s: closure trace, per-chain bend traces, final state."""
    model, data, blueprint = free_hand()
    handles = blueprint.bind(model)
    closure, bends = [], {c: [] for c in CHAINS}
    for _ in range(int(3.0 / CONTROL_DT)):
        data.ctrl[handles.actuator_id] = 1.0
        mujoco.mj_step(model, data, nstep=SUBSTEPS)
        closure.append(handles.closure(data))
        for chain in CHAINS:
            bends[chain].append(data.ten_length[model.tendon(f"{chain}_bend").id])
    return model, data, blueprint, np.array(closure), {c: np.array(v) for c, v in bends.items()}


# -- structure ---------------------------------------------------------------------------
def test_registered():
    assert HANDS["rbo"] is RBOHand
    assert make_hand("rbo").name == "rbo"


def test_structure_and_scale():
    model, data, blueprint = free_hand()
    assert blueprint.name == "rbo"
    assert tuple(blueprint.finger_geoms) == CHAINS
    for chain, geoms in blueprint.finger_geoms.items():
        assert len(geoms) == SPEC.n_segments >= 6
        for geom in geoms:
            g = model.geom(geom)
            assert g.type[0] == mujoco.mjtGeom.mjGEOM_CAPSULE
            assert g.friction[0] == pytest.approx(1.0)
    assert len(blueprint.joint_names) == 5 * SPEC.n_segments
    mass = model.body_subtreemass[model.body("palm").id]
    assert 0.3 <= mass <= 0.5
    palm = model.geom("palm_geom").size
    assert 2 * palm[0] == pytest.approx(0.090) and 2 * palm[1] == pytest.approx(0.085)
    for name, chain in SPEC.chains:
        assert 0.08 <= chain.length + SPEC.radius <= 0.10, name  # bending part + rounded tip


def test_stiffness_and_pressure_constants():
    """k = E I / l on every joint and the actuator applies p * A * d to every joint."""
    model, data, blueprint = free_hand()
    handles = blueprint.bind(model)
    ei = SPEC.silicone_modulus * SPEC.section_width * SPEC.section_height**3 / 12.0
    for name, chain in SPEC.chains:
        k = ei / (chain.length / SPEC.n_segments)
        for i in range(SPEC.n_segments):
            joint = model.joint(f"{name}_bend{i}")
            assert joint.stiffness[0] == pytest.approx(k)
            assert model.dof_damping[joint.dofadr[0]] == pytest.approx(k * SPEC.damping_time)
    data.act[:] = 1.0  # inflated: pressure = max_pressure
    mujoco.mj_forward(model, data)
    assert handles.effort(data) == pytest.approx(SPEC.max_pressure)
    moment = SPEC.max_pressure * 1e3 * SPEC.chamber_area * SPEC.chamber_arm
    dofs = [model.joint(j).dofadr[0] for j in blueprint.joint_names]
    np.testing.assert_allclose(data.qfrc_actuator[dofs], moment, rtol=1e-9)


def test_imu_sites_on_dorsal_segments():
    model, data, blueprint = free_hand()
    sites = blueprint.layout_sites("arapi16")
    assert len(sites) == 16 and len(set(sites)) == 16
    assert all(s.startswith("imu_") for s in sites)
    assert "averta17" not in blueprint.imu_sites
    n = SPEC.n_segments
    for chain in CHAINS:
        chain_sites = [s for s in sites if s.startswith(f"imu_{chain}_")]
        assert len(chain_sites) == 3
        bodies = [model.body(model.site(s).bodyid[0]).name for s in chain_sites]
        segments = [int(body.rsplit("seg", 1)[1]) for body in bodies]
        assert segments == [min(int(f * n), n - 1) for f in SPEC.imu_fractions]
        for site in chain_sites:
            assert model.site(site).pos[2] > 0  # dorsal side


def test_degrees_rejected_and_spec_validated():
    model_spec = mujoco.MjSpec()
    model_spec.compiler.degree = True
    with pytest.raises(ValueError, match="radians"):
        RBOHand().build(model_spec.worldbody.add_body(name="wrist"), model_spec)
    with pytest.raises(ValueError, match="n_segments"):
        RBOHandSpec(n_segments=4)
    with pytest.raises(ValueError, match="groups"):
        RBOHandSpec(groups=(("all", ("index",), 1.0),))


def test_two_input_mode_and_thumb_ratio():
    groups = (("fingers", CHAINS[1:], 1.0), ("thumb", ("thumb",), 0.5))
    spec = RBOHandSpec(single_input=False, groups=groups)
    model, data, blueprint = free_hand(spec)
    assert blueprint.closure_actuator == "fingers_pressure"
    assert model.actuator("thumb_pressure").id >= 0
    data.ctrl[:] = 1.0
    data.act[:] = 1.0
    mujoco.mj_forward(model, data)
    thumb = model.joint("thumb_bend0").dofadr[0]
    index = model.joint("index_bend0").dofadr[0]
    assert data.qfrc_actuator[thumb] == pytest.approx(0.5 * data.qfrc_actuator[index])


# -- continuum bending -------------------------------------------------------------------
def test_bending_is_smooth_along_each_finger(pressurised):
    model, data, _, _, _ = pressurised
    for chain in CHAINS:
        q = chain_angles(model, data, chain, SPEC.n_segments)
        assert (q > 0).all(), (chain, q)
        ratio = q.max() / q.mean()
        print(f"\n{chain}: segment angles {np.round(q, 3)} max/mean {ratio:.3f}", end="")
        assert ratio <= 3.0


def test_free_finger_closes_within_one_second(pressurised):
    _, _, _, closure, bends = pressurised
    assert closure[-1] >= 0.95  # the reading's 1 is the free bending at maximum pressure
    t95 = (np.argmax(closure >= 0.95 * closure[-1]) + 1) * CONTROL_DT
    print(f"\nclosure reading {closure[-1]:.3f}, 95% after {t95:.3f} s", end="")
    assert t95 < 1.0
    for chain, bend in bends.items():
        t_chain = (np.argmax(bend >= 0.95 * bend[-1]) + 1) * CONTROL_DT
        assert t_chain < 1.0, chain
    assert np.abs(np.diff(closure[-35:])).max() < 1e-3  # settled, no oscillation


def test_unpressurised_hand_reads_open():
    model, data, blueprint = free_hand(quat=(0.70710678, 0.70710678, 0.0, 0.0))
    handles = blueprint.bind(model)
    mujoco.mj_step(model, data, nstep=SUBSTEPS * 35)
    assert handles.closure(data) < 0.02
    assert handles.effort(data) == pytest.approx(0.0)


# -- tasks -------------------------------------------------------------------------------
def test_averta17_layout_is_rejected():
    with pytest.raises(ValueError, match="no phalanges"):
        gym.make("softgrasp/GraspLift-v0", hand="rbo", imu_layout="averta17")


@pytest.mark.parametrize("grasp", ["lateral", "top"])
def test_scripted_grasp_lifts_rough_cylinder(grasp):
    assert grasp_for("cylinder_rough") == "lateral"
    env = gym.make(
        "softgrasp/GraspLift-v0",
        hand="rbo",
        objects="cylinder_rough",
        grasp=grasp,
        imu_noise=False,
        mass_range=(0.2, 0.2),
    )
    agent = ScriptedGrasp(grasp, env.unwrapped.control_dt)
    successes = 0
    for seed in range(10):
        obs, _ = env.reset(seed=seed)
        agent.reset()
        while True:
            obs, _, terminated, truncated, info = env.step(agent(obs))
            assert "physics_error" not in info, info["physics_error"]
            if terminated or truncated:
                break
        successes += bool(info["is_success"])
    env.close()
    print(f"\n{grasp}: {successes}/10 lifted and held", end="")
    assert successes >= 6


@pytest.mark.parametrize("grasp", ["top", "lateral"])
def test_imus_read_gravity_at_rest(grasp):
    env = gym.make(
        "softgrasp/GraspLift-v0", hand="rbo", objects="cylinder_rough", grasp=grasp, imu_noise=False
    )
    env.reset(seed=0)
    action = np.zeros(7, dtype=np.float32)
    action[6] = -1.0  # unpressurised
    for _ in range(105):  # 1.5 s
        _, _, _, _, info = env.step(action)
    clean = info["imu_clean"]
    assert clean.shape == (16, 6)
    norms = np.linalg.norm(clean[:, :3], axis=1)
    print(f"\n{grasp}: |a| in [{norms.min():.4f}, {norms.max():.4f}] m/s^2", end="")
    np.testing.assert_allclose(norms, 9.81, atol=0.05)
    assert np.abs(clean[:, 3:]).max() < 0.05  # and no rotation
    env.close()
