"""Physics versions (v0 pinned, v1-v3 new) and v1's contact models: the one-way backdrive brake of
the synergy drive and the velocity-strengthening friction, on measured quantities."""

from __future__ import annotations

import dataclasses
import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import softgrasp_gym  # noqa: F401  (registers the tasks)
from softgrasp_gym.controllers import ScriptedGrasp
from softgrasp_gym.models.hands import SoftHandSpec
from softgrasp_gym.models.scene import SceneSpec, build_scene
from softgrasp_gym.physics.friction import FrictionSpec, VelocityStrengtheningFriction
from softgrasp_gym.physics.versions import PHYSICS, V1_SCENE, V2_SCENE, V3_SCENE, PhysicsSpec, resolve_physics
from softgrasp_gym.tasks.options import TaskOptions


# -- versions -----------------------------------------------------------------------------
def test_registered_ids_pin_their_physics():
    for version in ("v0", "v1"):
        for task in ("GraspLift", "SlipHold"):
            env = gym.make(f"softgrasp/{task}-{version}")
            options = env.unwrapped.options
            assert options.physics is PHYSICS[version]
            assert options.scene == PHYSICS[version].scene
            env.close()
    for version, scene in (("v2", V2_SCENE), ("v3", V3_SCENE)):
        env = gym.make(f"softgrasp/GraspLift-{version}")
        assert env.unwrapped.options.physics is PHYSICS[version] and env.unwrapped.options.scene == scene
        env.close()
    assert PHYSICS["v0"].scene == SceneSpec() and PHYSICS["v0"].friction is None and PHYSICS["v0"].hands == ()
    assert V1_SCENE.n_substeps == 4 and V1_SCENE.noslip_iterations == 0 and V1_SCENE.integrator == "implicit"
    # v2 is v1 with contacts a third as stiff, nothing else
    assert V2_SCENE == dataclasses.replace(V1_SCENE, contact_timeconst=0.035)
    assert (PHYSICS["v2"].hands, PHYSICS["v2"].friction) == (PHYSICS["v1"].hands, PHYSICS["v1"].friction)
    # v3 is v2's model with another solve: the sparse Jacobian and a tighter tolerance, nothing else
    assert V3_SCENE == dataclasses.replace(V2_SCENE, jacobian="sparse", solver_tolerance=1e-10)
    assert (PHYSICS["v3"].hands, PHYSICS["v3"].friction) == (PHYSICS["v2"].hands, PHYSICS["v2"].friction)


def test_scene_solver_settings_reach_the_model():
    for version, layout, tolerance in (("v2", mujoco.mjtJacobian.mjJAC_AUTO, 1e-8),
                                       ("v3", mujoco.mjtJacobian.mjJAC_SPARSE, 1e-10)):  # fmt: skip
        spec, _ = build_scene("softhand", "averta17", "cylinder_rough", scene=PHYSICS[version].scene)
        model = spec.compile()
        assert (model.opt.jacobian, model.opt.tolerance) == (layout, tolerance)


@pytest.mark.parametrize("field, bad", [("jacobian", "csr"), ("jacobian", None), ("solver_tolerance", 0.0),
                                        ("solver_tolerance", float("nan")), ("solver_tolerance", 1.0),
                                        ("solver_tolerance", "1e-8"), ("solver_tolerance", True)])
def test_scene_spec_rejects_bad_solver_settings(field, bad):
    with pytest.raises(ValueError, match=field):
        SceneSpec(**{field: bad})


def test_explicit_options_win_over_the_version():
    spec = SoftHandSpec(max_tendon_force=80.0)
    scene = SceneSpec(n_substeps=5)
    options = TaskOptions(hand=spec, scene=scene, physics="v1")
    assert options.scene is scene
    assert options.hand_builder().spec is spec  # a spec instance is used as given
    named = TaskOptions(hand="softhand", physics="v1").hand_builder().spec
    assert named.backdrive_damping == 1000.0
    assert TaskOptions(hand="softhand").hand_builder().spec == SoftHandSpec()
    assert TaskOptions(hand="rbo", physics="v1").hand_builder().name == "rbo"


@pytest.mark.parametrize("bad", ["v4", "", None, 1, SceneSpec()])
def test_unknown_physics_is_an_error_naming_it(bad):
    with pytest.raises(ValueError, match="physics"):
        resolve_physics(bad)
    with pytest.raises(ValueError, match="physics"):
        gym.make("softgrasp/GraspLift-v1", physics=bad)


def test_physics_spec_checks_its_fields():
    with pytest.raises(ValueError, match="name"):
        PhysicsSpec("")
    with pytest.raises(ValueError, match="scene"):
        PhysicsSpec("x", scene="v1")
    with pytest.raises(ValueError, match="friction"):
        PhysicsSpec("x", friction=0.3)


# -- the backdrive brake ------------------------------------------------------------------
def _tendon_scene(damping: float):
    spec, bp = build_scene(SoftHandSpec(backdrive_damping=damping), "averta17", "cylinder_rough")
    model = spec.compile()
    return model, mujoco.MjData(model), bp.hand.bind(model)


def test_backdrive_brake_resists_opening_only():
    model, data, handles = _tendon_scene(1000.0)
    brake = model.actuator("hand/synergy_backdrive").id
    joints = handles.dof_adr
    moment = np.empty(len(joints))  # dL/dq of each hand joint, probed (ten_J is stored sparse)
    for i, dof in enumerate(joints):
        data.qvel[:] = 0.0
        data.qvel[dof] = 1.0
        mujoco.mj_forward(model, data)
        moment[i] = data.ten_velocity[handles.tendon_id]
    assert (moment > 0).all()  # closing any joint lengthens the synergy tendon (closure = length)
    forces = {}
    for sign in (-1.0, 1.0):  # opening (L falls) and closing (L rises)
        data.qvel[:] = 0.0
        data.qvel[joints] = sign * 0.1 * moment / np.linalg.norm(moment) ** 2  # dL/dt = 0.1 sign m/s
        mujoco.mj_forward(model, data)
        assert data.ten_velocity[handles.tendon_id] == pytest.approx(0.1 * sign)
        forces[sign] = float(data.actuator_force[brake])
    assert forces[-1.0] == pytest.approx(100.0)  # c |dL/dt| resists the opening
    assert forces[1.0] == 0.0  # closing runs free
    model0, _, _ = _tendon_scene(0.0)
    assert "hand/synergy_backdrive" not in [model0.actuator(i).name for i in range(model0.nu)]


# -- velocity-strengthening friction ------------------------------------------------------
def test_friction_law():
    spec = FrictionSpec()
    assert spec.coefficient(0.8, 0.0) == 0.8
    speeds = np.linspace(0.0, 0.3, 61)
    mu = [spec.coefficient(1.0, v) for v in speeds]
    assert all(b >= a for a, b in zip(mu, mu[1:]))  # rises with speed, never falls
    peak = 1.0 + spec.strengthening * math.log1p(spec.peak_speed / spec.reference_speed)
    assert spec.coefficient(1.0, 5.0) == pytest.approx(peak)  # flat beyond the peak
    slow = spec.stick_speed + spec.reference_speed
    assert spec.coefficient(1.0, slow) == pytest.approx(1.0 + spec.strengthening * math.log(2))
    assert spec.coefficient(1.0, spec.stick_speed) == 1.0  # a sticking contact keeps mu_s
    assert spec.coefficient(1.0, -1.0) == 1.0


@pytest.mark.parametrize("field", ["strengthening", "stick_speed", "reference_speed", "peak_speed", "memory"])
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf, "1"])
def test_friction_spec_rejects_bad_values(field, value):
    with pytest.raises(ValueError, match=field):
        FrictionSpec(**{field: value})


def _friction(env) -> VelocityStrengtheningFriction:
    found = [p for p in env.unwrapped.sim.perturbations if isinstance(p, VelocityStrengtheningFriction)]
    assert len(found) == 1
    return found[0]


def test_v0_has_coulomb_friction():
    env = gym.make("softgrasp/GraspLift-v0", objects="cylinder_rough")
    env.reset(seed=0)
    assert not any(isinstance(p, VelocityStrengtheningFriction) for p in env.unwrapped.sim.perturbations)
    env.close()


def test_friction_follows_sliding_in_a_held_grasp_and_a_sag():
    """Held, the object's coefficient stays near its static value (nothing slides); when the
    motor sags to 3 % the object slides out and the coefficient rises with the slip, always
    the one the model wrote into the object's geoms; on the table it is the static one."""
    env = gym.make("softgrasp/GraspLift-v1", objects="cylinder_rough", grasp="lateral", imu_noise=False,
                   mass_range=(0.5, 0.5), max_episode_steps=None)  # fmt: skip
    obs, _ = env.reset(seed=0)
    sim = env.unwrapped.sim
    friction = _friction(env)
    policy = ScriptedGrasp("lateral", env.unwrapped.dt)
    held, sag = [], []
    _, on_table = sim.contacts()
    for k in range(560):
        if k == 400:
            sim.set_effort_limit(0.03)
        was_on_table = on_table  # what the model saw before this step's substeps
        obs, _, _, _, info = env.step(policy(obs))
        touching, on_table = sim.contacts()
        assert sim.object_friction() == friction.coefficient
        if was_on_table:
            assert friction.coefficient == friction.static == 1.0
        if 330 <= k < 400:
            held.append(friction.coefficient)
        elif k >= 400 and touching.any() and not on_table:
            sag.append(friction.coefficient)
    print(f"\n[v1 friction] held: max mu {max(held):.3f}; sag: max mu {max(sag):.3f} (static 1.0)")
    assert max(held) < 1.1
    assert max(sag) > 1.3
    assert info["labels"]["drop_time"] is not None
    env.close()
