"""The Panda-like arm, the arm mount and the two-arm scene."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import softgrasp_gym  # noqa: F401
from softgrasp_gym.controllers import ScriptedGrasp
from softgrasp_gym.models.arms import IMPEDANCE_PRESETS, PandaSpec
from softgrasp_gym.models.arms.panda import PANDA_LINKS
from softgrasp_gym.models.hands import SoftHandSpec, make_hand
from softgrasp_gym.models.mounts import ArmMount, resolve_mount
from softgrasp_gym.models.scene import Manipulator, SceneSpec, build_scene, compose_scene
from softgrasp_gym.sim import GraspSimulation, ObjectPlacement
from softgrasp_gym.sim.ik import pose_error


def arm_scene(mount=ArmMount(base_pos=(0.0, 0.0, 0.0))):
    spec, bp = build_scene("softhand", "arapi16", "cylinder_rough", mount=mount)
    model = spec.compile()
    return model, mujoco.MjData(model), bp.manipulator().mount.arm


def flange_pose(model, data, arm, q):
    data.qpos[[model.joint(j).qposadr[0] for j in arm.joints]] = q
    mujoco.mj_kinematics(model, data)
    site = model.site(arm.flange_site).id
    return data.site_xpos[site].copy(), data.site_xmat[site].reshape(3, 3).copy()


def test_kinematics_follow_frankas_dh_table():
    model, data, arm = arm_scene()
    pos, rot = flange_pose(model, data, arm, np.zeros(7))
    # q = 0: the arm stands straight up, the flange a7 = 0.088 forward, facing down
    np.testing.assert_allclose(pos, [0.088, 0.0, 0.333 + 0.316 + 0.384 - 0.107], atol=1e-9)
    np.testing.assert_allclose(rot[:, 2], [0.0, 0.0, -1.0], atol=1e-9)
    # libfranka's "ready" posture puts the flange at (0.307, 0, 0.590), still facing down
    pos, rot = flange_pose(model, data, arm, [0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])
    np.testing.assert_allclose(pos, [0.3069, 0.0, 0.5903], atol=2e-4)
    np.testing.assert_allclose(rot[:, 2], [0.0, 0.0, -1.0], atol=1e-6)


def test_joint_limits_masses_and_torque_limits_are_frankas():
    model, _, arm = arm_scene()
    ranges = np.array([model.joint(j).range for j in arm.joints])
    np.testing.assert_allclose(ranges[3], [-3.0718, -0.0698])
    np.testing.assert_allclose(ranges[5], [-0.0175, 3.7525])
    torque = np.array([model.jnt_actfrcrange[model.joint(j).id, 1] for j in arm.joints])
    np.testing.assert_array_equal(torque, [87.0] * 4 + [12.0] * 3)
    assert all(model.jnt_actgravcomp[model.joint(j).id] for j in arm.joints)
    masses = [model.body(b).mass[0] for b in arm.links[1:]]
    np.testing.assert_allclose(masses, [link.mass for link in PANDA_LINKS])
    assert arm.max_velocity == (2.175,) * 4 + (2.61,) * 3


def test_impedance_presets_are_written_and_an_unknown_one_is_an_error():
    model, _, arm = arm_scene(ArmMount(arm=PandaSpec(impedance="chapter")))
    gains = [model.actuator(a).gainprm[0] for a in arm.position_actuators]
    damping = [model.actuator(a).gainprm[0] for a in arm.velocity_actuators]
    assert gains == [1e3] * 7 and damping == pytest.approx([0.7] * 7)
    assert IMPEDANCE_PRESETS["tracking"].stiffness[0] == 3000.0
    with pytest.raises(ValueError, match="unknown impedance preset 'stiff'"):
        PandaSpec(impedance="stiff")
    with pytest.raises(ValueError, match="outside joint4's range"):
        PandaSpec(home=(0.0,) * 7)
    with pytest.raises(ValueError, match="unknown mount 'ur5'"):
        resolve_mount("ur5")
    with pytest.raises(ValueError, match="unknown arm control 'torque'"):
        ArmMount(control="torque")


def test_unreachable_wrist_pose_is_a_clear_error():
    env = gym.make("softgrasp/GraspLift-v0", mount=ArmMount(base_pos=(-1.5, 0.0, 0.0)), objects="cylinder_rough")
    with pytest.raises(ValueError, match="out of the arm's reach"):
        env.reset(seed=0)


def _settle_at(env, pos):
    sim = env.unwrapped.sim
    quat = sim.wrist_target()[1]
    sim.arm().place(sim.model, sim.data, pos, quat)
    sim.set_wrist_target(pos, quat)
    mujoco.mj_forward(sim.model, sim.data)
    for _ in range(70):
        env.step(np.zeros(7))
    return sim


def test_cartesian_impedance_has_the_configured_stiffness():
    """A known force and torque on the palm, in free space: the wrist yields by F / K."""
    mount = ArmMount(cartesian_stiffness=(2000.0, 40.0))
    env = gym.make("softgrasp/GraspLift-v0", mount=mount, objects="cylinder_rough", imu_noise=False,
                   slip_vibration=False, max_episode_steps=None)  # fmt: skip
    env.reset(seed=0)
    sim = _settle_at(env, np.array([-0.05, 0.0, 0.3]))
    palm = sim.model.body(sim.blueprint.hand.palm_body).id
    pos0, quat0 = sim.wrist_pose()

    class Push:
        def apply(self, s):
            s.data.xfrc_applied[palm] += [0.0, 5.0, 0.0, 0.0, 0.0, 0.1]  # 5 N along y, 0.1 N m about z

    sim.perturbations.append(Push())
    for _ in range(210):
        env.step(np.zeros(7))
    pos1, quat1 = sim.wrist_pose()
    moved = pose_error(pos0, quat0, pos1, quat1)
    lever = sim.data.xipos[palm] - pos0  # the force acts at the palm's centre of mass
    torque_z = 0.1 + np.cross(lever, [0.0, 5.0, 0.0])[2]
    assert 5.0 / moved[1] == pytest.approx(2000.0, rel=0.05)
    assert torque_z / moved[5] == pytest.approx(40.0, rel=0.1)


def test_joint_torques_stay_within_their_limits_when_the_target_runs_away():
    env = gym.make("softgrasp/GraspLift-v0", mount="panda", objects="cylinder_rough", max_episode_steps=None)
    env.reset(seed=0)
    sim = env.unwrapped.sim
    arm = sim.arm()
    limits = sim.model.jnt_actfrcrange[sim.model.dof_jntid[arm.dof_adr], 1]
    peak = violation = 0.0
    for _ in range(140):  # push down into the table and twist at full speed
        env.step(np.array([0.0, 0.0, -1.0, 0.0, 0.0, 1.0, 1.0]))
        peak = max(peak, float(np.max(np.abs(sim.data.qfrc_actuator[arm.dof_adr]) / limits)))
        q, _ = arm.joint_state(sim.data)
        violation = max(violation, float(np.max(np.maximum(arm.ranges[:, 0] - q, q - arm.ranges[:, 1]))))
    assert 0.1 < peak <= 1.0 + 1e-9
    assert violation < 0.01  # rad: MuJoCo's limits are stiff constraints, not exact stops


@pytest.mark.parametrize("grasp", ["top", "lateral"])
def test_scripted_grasp_lifts_and_holds_the_rough_cylinder_with_the_arm(grasp):
    for seed in range(2):
        env = gym.make("softgrasp/GraspLift-v0", mount="panda", objects="cylinder_rough", grasp=grasp)
        obs, info = env.reset(seed=seed)
        policy = ScriptedGrasp(grasp, env.unwrapped.dt)
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy(obs))
            done = terminated or truncated
        assert info["is_success"] and "physics_error" not in info, (grasp, seed, info["lift_height"])


def test_hand_and_arm_specs_are_settable_from_gym_make():
    env = gym.make("softgrasp/GraspLift-v0", hand=SoftHandSpec(max_tendon_force=80.0),
                   mount=ArmMount(arm=PandaSpec(impedance="chapter"), control="joint"), objects="cylinder_rough")  # fmt: skip
    env.reset(seed=0)
    sim = env.unwrapped.sim
    assert sim.max_force() == 80.0
    assert env.unwrapped.model is sim.model and env.unwrapped.data is sim.data
    assert env.unwrapped.dt == pytest.approx(1 / 70)
    with pytest.raises(ValueError, match="hand must be one of"):
        gym.make("softgrasp/GraspLift-v0", hand=PandaSpec())


def two_arm_simulation() -> GraspSimulation:
    hand = make_hand("softhand")
    manipulators = [
        Manipulator("right", hand, ArmMount(base_pos=(-0.65, 0.0, 0.0))),
        Manipulator("left", hand, ArmMount(base_pos=(0.65, 0.0, 0.0), base_yaw=np.pi)),
    ]
    return GraspSimulation(manipulators, "averta17", SceneSpec(), noise=None, imu_window=10)


def test_two_arm_scene_compiles_with_prefixed_entities():
    spec, bp = compose_scene(two_arm_simulation().manipulators, {"object": "handle_cylinder_rough"}, "averta17")
    model = spec.compile()
    assert set(bp.manipulators) == {"right", "left"}
    for name in ("right", "left"):
        m = bp.manipulator(name)
        assert m.hand.palm_body == f"{name}/palm" and m.mount.arm.joints[0] == f"{name}/joint1"
        assert all(site.startswith(f"{name}/") for site in m.imu_sites) and len(m.imu_sites) == 17
        model.sensor(m.wrench_sensors[0])  # a wrist force sensor per hand
    assert model.nu == 2 * (14 + 1)
    with pytest.raises(ValueError, match="name one"):
        bp.manipulator()


def test_two_arm_scene_steps_stably_for_10_s_under_random_joint_targets():
    sim = two_arm_simulation()
    rng = np.random.default_rng(0)
    wrists = {
        "right": (np.array([-0.25, 0.0, 0.3]), np.array([1.0, 0.0, 0.0, 0.0])),
        "left": (np.array([0.25, 0.0, 0.3]), np.array([0.0, 0.0, 0.0, 1.0])),
    }
    sim.reset(rng, [ObjectPlacement("handle_cylinder_rough", 0.5, 1.0)], wrists)
    arms = {name: sim.arm(name) for name in sim.hand_names}
    for step in range(700):
        if step % 35 == 0:  # a new random joint target every 0.5 s
            for arm in arms.values():
                arm.command_joints(rng.uniform(arm.ranges[:, 0], arm.ranges[:, 1]))
        sim.step({"right": float(rng.random()), "left": float(rng.random())})
    assert np.isfinite(sim.data.qpos).all() and sim.time == pytest.approx(10.0 - sim.scene.timestep)
    for name in sim.hand_names:
        q, _ = arms[name].joint_state(sim.data)
        assert np.all(q >= arms[name].ranges[:, 0] - 0.01) and np.all(q <= arms[name].ranges[:, 1] + 0.01), q
        assert sim.gloves[name].observation().shape == (10, 17, 6)
        assert 0.0 <= sim.closure(name) <= 1.0 and sim.wrist_wrench(name).shape == (6,)
    with pytest.raises(ValueError, match="name one"):
        sim.closure()
