"""The interface every simulated arm implements, and a builder for serial DH arms.

An arm is a frozen spec dataclass built into its own ``mujoco.MjSpec`` (a child spec that the
scene attaches under a prefix with ``MjSpec.attach``). Building returns an
:class:`ArmBlueprint`: the names of its joints, its two impedance actuators per joint and its
flange site, where a hand's wrist attaches. Tasks never see an arm directly: the mount
(:mod:`softgrasp_gym.models.mounts`) turns wrist-pose targets into joint references.

Kinematics are given as modified (Craig) Denavit-Hartenberg rows ``(a, d, alpha)``: the frame
of link ``i`` is its parent's frame rotated by ``alpha`` about x, moved by ``a`` along x, then
by ``d`` along the new z; joint ``i`` turns about that z. Link inertials are expressed in the
same link frames.

Joint impedance, computed inside ``mj_step`` (no Python per substep):
``tau = K (q_ref - q) + D (qdot_ref - qdot) + g(q)``, one position actuator (gain ``K``) and
one velocity actuator (gain ``D``) per joint; gravity compensation ``g(q)`` comes from
MuJoCo's ``gravcomp`` routed through the actuators (``actgravcomp``), so the joint torque
limit (``actfrcrange``) bounds the sum, as on the real robot.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Protocol

import mujoco


JOINT_LIMIT_TIMECONST = 0.005  # s


@dataclasses.dataclass(frozen=True)
class LinkSpec:
    """One link: DH row of the joint that moves it, limits, inertial and collision capsules.

    Lengths in m, angles in rad, mass in kg, inertia in kg m^2 (``ixx iyy izz ixy ixz iyz``
    about the centre of mass, link frame axes), velocity in rad/s, torque in N m.
    """

    a: float
    d: float
    alpha: float
    joint_range: tuple[float, float]
    max_velocity: float
    max_torque: float
    mass: float
    com: tuple[float, float, float]
    inertia: tuple[float, float, float, float, float, float]
    capsules: tuple[tuple[tuple[float, float, float], tuple[float, float, float], float], ...]


@dataclasses.dataclass(frozen=True)
class JointImpedance:
    """Per-joint stiffness ``K`` (N m/rad) and damping ``D`` (N m s/rad)."""

    stiffness: tuple[float, ...]
    damping: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.stiffness) != len(self.damping):
            raise ValueError(
                f"JointImpedance needs as many stiffness as damping values, got "
                f"{len(self.stiffness)} and {len(self.damping)}"
            )
        for name, values in (("stiffness", self.stiffness), ("damping", self.damping)):
            if not all(math.isfinite(v) and v >= 0 for v in values):
                raise ValueError(f"JointImpedance.{name}={values!r} must be finite and non-negative")


@dataclasses.dataclass(frozen=True)
class ArmBlueprint:
    """Names of a built arm's elements (before any attach prefix)."""

    name: str
    joints: tuple[str, ...]
    position_actuators: tuple[str, ...]
    velocity_actuators: tuple[str, ...]
    links: tuple[str, ...]
    flange_site: str
    home: tuple[float, ...]
    max_velocity: tuple[float, ...]

    def prefixed(self, prefix: str) -> ArmBlueprint:
        """The same names as they read after ``MjSpec.attach(prefix=prefix)``."""

        def p(names):
            return tuple(prefix + n for n in names)

        return dataclasses.replace(
            self,
            joints=p(self.joints),
            position_actuators=p(self.position_actuators),
            velocity_actuators=p(self.velocity_actuators),
            links=p(self.links),
            flange_site=prefix + self.flange_site,
        )


def dh_transform(a: float, d: float, alpha: float) -> tuple[list[float], list[float]]:
    """Position and quaternion (wxyz) of a modified-DH link frame in its parent's frame."""
    ca, sa = math.cos(alpha), math.sin(alpha)
    pos = [a, -sa * d, ca * d]  # TransX(a) then, after RotX(alpha), d along the new z
    quat = [math.cos(alpha / 2), math.sin(alpha / 2), 0.0, 0.0]
    return pos, quat


def build_serial_arm(
    spec: mujoco.MjSpec,
    name: str,
    links: tuple[LinkSpec, ...],
    base: tuple[tuple[tuple[float, float, float], tuple[float, float, float], float], ...],
    flange_offset: float,
    home: tuple[float, ...],
    armature: float,
    impedance: JointImpedance,
) -> ArmBlueprint:
    """Build a fixed-base serial arm under ``spec``'s worldbody (a child spec of the scene).

    Args:
        spec: the spec to build into; its geom defaults (contact softness) apply.
        name: registry name of the arm.
        links: one spec per joint, base to tip.
        base: capsules ``(from, to, radius)`` of the static base (link 0).
        flange_offset: distance (m) along the last link's z from its frame to the flange.
        home: joint angles (rad) of the rest posture, also the IK's null-space attractor.
        armature: reflected rotor inertia per joint (kg m^2).
        impedance: the joint impedance the actuators start with (tasks may change the gains).
    """
    if len(impedance.stiffness) != len(links) or len(home) != len(links):
        raise ValueError(
            f"arm {name!r} has {len(links)} joints: impedance and home need as many values, got "
            f"{len(impedance.stiffness)} and {len(home)}"
        )
    if spec.compiler.degree:
        raise ValueError("arm specs are in radians: set spec.compiler.degree = False first")
    grey = [0.92, 0.92, 0.94, 1.0]

    def add_capsules(body, capsules, prefix):
        for k, (start, end, radius) in enumerate(capsules):
            body.add_geom(
                name=f"{prefix}_geom{k}",
                type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                fromto=[*start, *end],
                size=[radius, 0, 0],
                mass=0.0,
                rgba=grey,
            )

    link0 = spec.worldbody.add_body(name="link0")
    add_capsules(link0, base, "link0")
    parent = link0
    joints, pos_act, vel_act, link_names = [], [], [], ["link0"]
    for i, link in enumerate(links, start=1):
        pos, quat = dh_transform(link.a, link.d, link.alpha)
        body = parent.add_body(name=f"link{i}", pos=pos, quat=quat, gravcomp=1.0)
        body.mass = link.mass
        body.ipos = list(link.com)
        body.fullinertia = list(link.inertia)
        body.explicitinertial = True
        joint = body.add_joint(
            name=f"joint{i}",
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=[0.0, 0.0, 1.0],
            range=list(link.joint_range),
            armature=armature,
            actfrcrange=[-link.max_torque, link.max_torque],
        )
        joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        # a hard stop, as the robot's brakes and end stops are: the fastest limit response
        # the integration allows (twice the timestep of 70 Hz x 7 substeps) and a stiff impedance
        joint.solref_limit = [JOINT_LIMIT_TIMECONST, 1.0]
        joint.solimp_limit = [0.99, 0.999, 0.001, 0.5, 2.0]
        joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_TRUE
        joint.actgravcomp = True
        add_capsules(body, link.capsules, f"link{i}")
        joints.append(f"joint{i}")
        link_names.append(f"link{i}")
        parent = body
    parent.add_site(name="flange", pos=[0.0, 0.0, flange_offset], size=[0.01, 0, 0])

    # every pair of the arm's own links: self-collision is not modelled (see the module doc)
    for i in range(len(link_names)):
        for j in range(i + 1, len(link_names)):
            spec.add_exclude(bodyname1=link_names[i], bodyname2=link_names[j])

    for i, joint in enumerate(joints):
        k, d = impedance.stiffness[i], impedance.damping[i]
        position = spec.add_actuator(name=f"{joint}_position", trntype=mujoco.mjtTrn.mjTRN_JOINT, target=joint)
        position.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        position.gainprm[0] = k
        position.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        position.biasprm[1] = -k
        velocity = spec.add_actuator(name=f"{joint}_velocity", trntype=mujoco.mjtTrn.mjTRN_JOINT, target=joint)
        velocity.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        velocity.gainprm[0] = d
        velocity.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        velocity.biasprm[2] = -d
        pos_act.append(position.name)
        vel_act.append(velocity.name)
    return ArmBlueprint(
        name=name,
        joints=tuple(joints),
        position_actuators=tuple(pos_act),
        velocity_actuators=tuple(vel_act),
        links=tuple(link_names),
        flange_site="flange",
        home=tuple(home),
        max_velocity=tuple(link.max_velocity for link in links),
    )


def set_impedance(model: mujoco.MjModel, blueprint: ArmBlueprint, impedance: JointImpedance) -> None:
    """Write joint impedance gains into a compiled model (blueprint names as compiled)."""
    if len(impedance.stiffness) != len(blueprint.joints):
        raise ValueError(
            f"impedance has {len(impedance.stiffness)} joints, the arm {len(blueprint.joints)}"
        )
    for name, k in zip(blueprint.position_actuators, impedance.stiffness):
        i = model.actuator(name).id
        model.actuator_gainprm[i, 0] = k
        model.actuator_biasprm[i, 1] = -k
    for name, d in zip(blueprint.velocity_actuators, impedance.damping):
        i = model.actuator(name).id
        model.actuator_gainprm[i, 0] = d
        model.actuator_biasprm[i, 2] = -d


class Arm(Protocol):
    """What an arm module exposes to the registry."""

    name: str
    spec: object

    def build(self, spec: mujoco.MjSpec) -> ArmBlueprint:
        """Build the arm under ``spec``'s worldbody, its flange site named ``flange``."""
        ...
