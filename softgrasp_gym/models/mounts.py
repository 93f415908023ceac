"""Mounts: what carries a hand's wrist. A floating wrist (a weld to a mocap target) or an arm.

| mount | what holds the wrist | how a wrist-pose target is followed |
|---|---|---|
| ``"floating"`` (:class:`FloatingMount`) | a free body, gravity-compensated | a weld equality to a mocap body: a critically damped Cartesian spring inside ``mj_step`` (``SceneSpec.wrist_timeconst``) |
| ``"panda"`` or any arm in ``ARMS`` (:class:`ArmMount`) | the arm's flange, through a fixed adapter | damped-least-squares IK at 70 Hz to joint references, joint impedance with gravity compensation inside ``mj_step`` (:mod:`softgrasp_gym.sim.mounts`) |

The hand's wrist frame is the same on both: its origin at the wrist, ``+x`` towards the
fingertips, ``-z`` palmar. On an arm the hand sits on a 90-degree wrist bracket: the flange
axis is the palm normal (flange ``z`` = the hand's palmar ``-z``, flange ``x`` = the hand's
``x``), the dorsum faces the flange ``WRIST_BRACKET_DEPTH`` beyond it. A straight mount
(fingers along the flange axis) was measured first and rejected: a Panda on the table can
hold its flange horizontal, palm down, 0.4-0.6 m ahead of its base only 0.6-0.95 m above
the base, so neither the top nor the lateral grasp start of the tasks was reachable; with
the bracket both are, 0.4-1.0 rad inside every joint range.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import mujoco

from softgrasp_gym.models.arms import ARMS, ArmBlueprint
from softgrasp_gym.models.hands.base import Hand, HandBlueprint
from softgrasp_gym.models.registry import build_registered

#: The hand's wrist frame in the flange frame: x = flange x, y = -flange y, z = -flange z.
WRIST_BRACKET_QUAT = (0.0, 1.0, 0.0, 0.0)
WRIST_BRACKET_DEPTH = 0.025  # m from the flange to the wrist origin, along the flange axis
ARM_CONTROLS = ("cartesian", "joint")
START_HEIGHT = 0.3  # m: where a mounted wrist is built, before a reset places it


@dataclasses.dataclass(frozen=True)
class FloatingMount:
    """The wrist is a free body welded to a mocap target (a Cartesian impedance)."""

    kind = "floating"


@dataclasses.dataclass(frozen=True)
class ArmMount:
    """The wrist sits on an arm's flange.

    Attributes:
        arm: a registered arm name (``"panda"``) or its spec (e.g. ``PandaSpec(impedance="chapter")``).
        base_pos: position of the arm's base in the world (m); the table top is at z = 0 and
            its centre, where objects are placed, at the origin.
        base_yaw: rotation of the base about the world z (rad).
        cartesian_stiffness: (N/m, N m/rad) of the wrist about its target, realised through
            the joint impedance (see :mod:`softgrasp_gym.sim.mounts`); the defaults match
            the floating wrist's (2.1 kN/m, 42 N m/rad measured with the SoftHand).
        cartesian_damping: (N s/m, N m s/rad) about the moving target, about critical for
            the arm's effective mass (~3 kg) and the wrist joints' rotor inertia (0.1 kg m^2).
        control: ``"cartesian"`` (the impedance above, at the physics rate) or ``"joint"``
            (IK to joint references at 70 Hz, tracked by the arm's joint impedance preset,
            the chapter's controller); see :mod:`softgrasp_gym.sim.mounts`.
    """

    arm: str | object = "panda"
    base_pos: tuple[float, float, float] = (-0.65, 0.0, 0.0)
    base_yaw: float = 0.0
    cartesian_stiffness: tuple[float, float] = (2000.0, 40.0)
    cartesian_damping: tuple[float, float] = (150.0, 5.0)
    control: str = "cartesian"

    kind = "arm"

    def __post_init__(self) -> None:
        make_arm(self.arm)  # validates the name or spec
        if len(self.base_pos) != 3 or not all(math.isfinite(float(v)) for v in self.base_pos):
            raise ValueError(f"base_pos={self.base_pos!r} must be 3 finite numbers (m)")
        if not math.isfinite(float(self.base_yaw)):
            raise ValueError(f"base_yaw={self.base_yaw!r} must be finite (rad)")
        if self.control not in ARM_CONTROLS:
            raise ValueError(f"unknown arm control {self.control!r}; expected one of {ARM_CONTROLS}")
        for name in ("cartesian_stiffness", "cartesian_damping"):
            value = getattr(self, name)
            if len(value) != 2 or not all(math.isfinite(float(v)) and v > 0 for v in value):
                raise ValueError(f"{name}={value!r} must be 2 positive numbers")


Mount = FloatingMount | ArmMount


def make_arm(value):
    """An arm builder from a registered name or an arm spec instance."""
    return build_registered(value, ARMS, "arm")


def resolve_mount(value) -> Mount:
    """``"floating"``, an arm name or a mount instance -> a mount spec; ValueError otherwise."""
    if isinstance(value, (FloatingMount, ArmMount)):
        return value
    if value == "floating":
        return FloatingMount()
    if isinstance(value, str) and value in ARMS:
        return ArmMount(arm=value)
    raise ValueError(
        f"unknown mount {value!r}; expected 'floating', an arm name {sorted(ARMS)}, "
        "a FloatingMount or an ArmMount"
    )


@dataclasses.dataclass(frozen=True)
class MountBlueprint:
    """Names of a built mount, as compiled (prefixed).

    Attributes:
        kind: ``"floating"`` or ``"arm"``.
        wrist_body: the hand's root body, whose pose is the wrist pose tasks control.
        target_body: the mocap body the floating wrist is welded to (``None`` on an arm).
        arm: the arm's names (``None`` when floating).
        cartesian_stiffness: the arm mount's wrist stiffness (N/m, N m/rad).
        cartesian_damping: the arm mount's wrist damping (N s/m, N m s/rad).
        control: the arm mount's control mode.
    """

    kind: str
    wrist_body: str
    target_body: str | None = None
    arm: ArmBlueprint | None = None
    cartesian_stiffness: tuple[float, float] | None = None
    cartesian_damping: tuple[float, float] | None = None
    control: str = "cartesian"


def _build_hand(hand: Hand, new_spec: Callable[[], mujoco.MjSpec]) -> tuple[mujoco.MjSpec, HandBlueprint]:
    """The hand in its own child spec under a ``wrist`` root body, palm gravity-compensated."""
    child = new_spec()
    root = child.worldbody.add_body(name="wrist")
    blueprint = hand.build(root, child)
    child.body(blueprint.palm_body).gravcomp = 1.0
    child.body(blueprint.palm_body).add_site(name="wrist_ft", pos=[0.0, 0.0, 0.0], size=[0.004, 0, 0])
    return child, blueprint


def attach_mounted_hand(
    scene: mujoco.MjSpec,
    prefix: str,
    hand: Hand,
    mount: Mount,
    new_spec: Callable[[], mujoco.MjSpec],
    wrist_timeconst: float,
) -> tuple[HandBlueprint, MountBlueprint]:
    """Add one mount carrying one hand to ``scene``; every name gets ``prefix``.

    ``new_spec`` makes an empty child spec with the scene's compiler settings and contact
    defaults, so that parts built apart and attached behave as if built in place.
    """
    hand_spec, hand_blueprint = _build_hand(hand, new_spec)
    world = scene.worldbody
    if isinstance(mount, FloatingMount):
        target = world.add_body(name=f"{prefix}wrist_target", mocap=True, pos=[0.0, 0.0, START_HEIGHT])
        wrist = world.add_frame(pos=[0.0, 0.0, START_HEIGHT]).attach_body(hand_spec.body("wrist"), prefix, "")
        wrist.gravcomp = 1.0
        # The massless wrist's inertial frame sits where v0's builder left it, START_HEIGHT
        # above the body. It carries no mass; it only enters the solver's regularisation
        # (body_invweight0, dof_length), and keeping it keeps v0's trajectories bit-identical.
        wrist.ipos = [0.0, 0.0, START_HEIGHT]
        wrist.add_freejoint(name=f"{prefix}wrist_free")
        weld = scene.add_equality(
            name=f"{prefix}wrist_impedance",
            type=mujoco.mjtEq.mjEQ_WELD,
            objtype=mujoco.mjtObj.mjOBJ_BODY,
            name1=wrist.name,
            name2=target.name,
        )
        weld.data[:11] = [0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1]
        weld.solref = [wrist_timeconst, 1.0]
        mount_blueprint = MountBlueprint("floating", wrist.name, target_body=target.name)
    else:
        arm_spec = new_spec()
        arm_blueprint = make_arm(mount.arm).build(arm_spec).prefixed(prefix)
        yaw = float(mount.base_yaw)
        base = world.add_frame(pos=list(mount.base_pos), quat=[math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])
        base.attach_body(arm_spec.worldbody.first_body(), prefix, "")
        flange = scene.site(arm_blueprint.flange_site)
        last_link = scene.body(arm_blueprint.links[-1])
        bracket = last_link.add_frame(
            pos=[flange.pos[0], flange.pos[1], flange.pos[2] + WRIST_BRACKET_DEPTH], quat=list(WRIST_BRACKET_QUAT)
        )
        bracket.attach_body(hand_spec.body("wrist"), prefix, "")
        for link in arm_blueprint.links[-2:]:  # the bracket keeps the palm clear of the wrist links
            scene.add_exclude(bodyname1=link, bodyname2=hand_blueprint.prefixed(prefix).palm_body)
        mount_blueprint = MountBlueprint(
            "arm",
            f"{prefix}wrist",
            arm=arm_blueprint,
            cartesian_stiffness=tuple(mount.cartesian_stiffness),
            cartesian_damping=tuple(mount.cartesian_damping),
            control=mount.control,
        )
    return hand_blueprint.prefixed(prefix), mount_blueprint
