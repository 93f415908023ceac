"""A Franka Emika Panda-like 7-DoF arm built from Franka's published kinematics.

Kinematics (modified DH, Franka's robot-and-interface specifications): ``a``, ``d``,
``alpha`` per joint and the 0.107 m flange; joint ranges, velocity limits (2.175 rad/s for
joints 1-4, 2.61 rad/s for 5-7) and torque limits (87 N m, 12 N m) as published. Link masses,
centres of mass and inertia tensors: the dynamic identification of Gaz et al. (IEEE RA-L
2019, "Dynamic identification of the Franka Emika Panda robot", the values the
``franka_description`` package ships), in the same DH link frames. Rotor inertia: a documented
estimate, 0.1 kg m^2 reflected at every joint (harmonic drives of about 100:1). Collision
geometry: one to two capsules per link, sized to enclose Franka's meshes (an estimate: the
meshes are not redistributed here); self-collision between the arm's own links is not
modelled, the arm collides with the table, objects, hands and other arms.

Joint impedance presets (:data:`IMPEDANCE_PRESETS`):

* ``chapter``: K = 1e3 N m/rad, D = 0.7 N m s/rad at every joint, the gains of the
  approach-primitives chapter (a KUKA LWR-IV). Nearly undamped on the proximal joints.
* ``tracking`` (the default): the stiffness of libfranka's default internal joint
  impedance (``Robot::setJointImpedance``: 3000, 3000, 3000, 2500, 2500, 2000, 2000) with
  damping about 0.7 of critical for the links' inertia (rotor inertia included) at the
  tasks' postures, so that wrist targets updated at 70 Hz are followed within millimetres
  (``benchmarks/arm_tracking.py``). libfranka's softer example gains (600 ... 50) let the
  thumb's brush with the table push the hand 16 mm off its approach line, and the top
  grasp then missed the cylinder.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco

from softgrasp_gym.models.arms.base import ArmBlueprint, JointImpedance, LinkSpec, build_serial_arm

PI = math.pi

#: Franka's published kinematics and limits with Gaz et al.'s identified inertials.
PANDA_LINKS: tuple[LinkSpec, ...] = (
    LinkSpec(0.0, 0.333, 0.0, (-2.8973, 2.8973), 2.175, 87.0, 4.970684,
             (3.875e-3, 2.081e-3, -4.762e-2), (0.70337, 0.70661, 9.117e-3, -1.39e-4, 6.772e-3, 1.9169e-2),
             (((0.0, 0.0, -0.19), (0.0, 0.0, -0.06), 0.065),)),
    LinkSpec(0.0, 0.0, -PI / 2, (-1.7628, 1.7628), 2.175, 87.0, 0.646926,
             (-3.141e-3, -2.872e-2, 3.495e-3), (7.962e-3, 2.811e-2, 2.5995e-2, -3.925e-3, 1.0254e-2, 7.04e-4),
             (((0.0, 0.0, -0.06), (0.0, 0.0, 0.06), 0.065), ((0.0, 0.0, 0.0), (0.0, -0.2, 0.0), 0.065))),
    LinkSpec(0.0, 0.316, PI / 2, (-2.8973, 2.8973), 2.175, 87.0, 3.228604,
             (2.7518e-2, 3.9252e-2, -6.6502e-2), (3.7242e-2, 3.6155e-2, 1.083e-2, -4.761e-3, -1.1396e-2, -1.2805e-2),
             (((0.0, 0.0, -0.12), (0.0, 0.0, -0.06), 0.06), ((0.0, 0.0, 0.0), (0.0825, 0.0, 0.0), 0.055))),
    LinkSpec(0.0825, 0.0, PI / 2, (-3.0718, -0.0698), 2.175, 87.0, 3.587895,
             (-5.317e-2, 1.04419e-1, 2.7454e-2), (2.5853e-2, 1.9552e-2, 2.8323e-2, 7.796e-3, -1.332e-3, 8.641e-3),
             (((0.0, 0.0, -0.06), (0.0, 0.0, 0.06), 0.06), ((-0.0825, 0.12, 0.0), (0.0, 0.0, 0.0), 0.055))),
    LinkSpec(-0.0825, 0.384, -PI / 2, (-2.8973, 2.8973), 2.61, 12.0, 1.225946,
             (-1.1953e-2, 4.1065e-2, -3.8437e-2), (3.5549e-2, 2.9474e-2, 8.627e-3, -2.117e-3, -4.037e-3, 2.29e-4),
             (((0.0, 0.0, -0.26), (0.0, 0.0, -0.09), 0.055), ((0.0, 0.08, -0.13), (0.0, 0.08, -0.03), 0.035))),
    LinkSpec(0.0, 0.0, PI / 2, (-0.0175, 3.7525), 2.61, 12.0, 1.666555,
             (6.0149e-2, -1.4117e-2, -1.0517e-2), (1.964e-3, 4.354e-3, 5.433e-3, 1.09e-4, -1.158e-3, 3.41e-4),
             (((0.0, 0.0, -0.02), (0.0, 0.0, 0.02), 0.055), ((0.0, 0.0, 0.0), (0.088, 0.0, 0.0), 0.05))),
    LinkSpec(0.088, 0.0, PI / 2, (-2.8973, 2.8973), 2.61, 12.0, 0.735522,
             (1.0517e-2, -4.252e-3, 6.1597e-2), (1.2516e-2, 1.0027e-2, 4.815e-3, -4.28e-4, -1.196e-3, -7.41e-4),
             (((0.0, 0.0, -0.03), (0.0, 0.0, 0.06), 0.045),)),
)  # fmt: skip
PANDA_BASE = (((0.0, 0.0, 0.0), (0.0, 0.0, 0.14), 0.09),)
FLANGE_OFFSET = 0.107  # m along the last link's z

IMPEDANCE_PRESETS: dict[str, JointImpedance] = {
    "chapter": JointImpedance(stiffness=(1e3,) * 7, damping=(0.7,) * 7),
    "tracking": JointImpedance(
        stiffness=(3000.0, 3000.0, 3000.0, 2500.0, 2500.0, 2000.0, 2000.0),
        damping=(100.0, 100.0, 60.0, 60.0, 25.0, 20.0, 20.0),
    ),
}


@dataclasses.dataclass(frozen=True)
class PandaSpec:
    """The arm's settable parameters (the kinematics are Franka's and fixed).

    Attributes:
        impedance: a preset name of :data:`IMPEDANCE_PRESETS` or a :class:`JointImpedance`.
        armature: reflected rotor inertia per joint (kg m^2).
        home: rest posture (rad), also the null-space attractor of the IK.
    """

    impedance: str | JointImpedance = "tracking"
    armature: float = 0.1
    home: tuple[float, ...] = (0.0, 0.65, 0.0, -2.0, 0.0, 2.6, 0.0)

    def __post_init__(self) -> None:
        if isinstance(self.impedance, str) and self.impedance not in IMPEDANCE_PRESETS:
            raise ValueError(
                f"unknown impedance preset {self.impedance!r}; expected one of "
                f"{sorted(IMPEDANCE_PRESETS)} or a JointImpedance"
            )
        if not isinstance(self.impedance, (str, JointImpedance)):
            raise ValueError(f"impedance must be a preset name or a JointImpedance, got {self.impedance!r}")
        if not (math.isfinite(self.armature) and self.armature >= 0):
            raise ValueError(f"armature={self.armature!r} must be finite and non-negative")
        if len(self.home) != len(PANDA_LINKS):
            raise ValueError(f"home needs {len(PANDA_LINKS)} joint angles, got {len(self.home)}")
        for i, (q, link) in enumerate(zip(self.home, PANDA_LINKS), start=1):
            lo, hi = link.joint_range
            if not lo <= q <= hi:
                raise ValueError(f"home[{i - 1}]={q} is outside joint{i}'s range [{lo}, {hi}]")

    @property
    def joint_impedance(self) -> JointImpedance:
        return IMPEDANCE_PRESETS[self.impedance] if isinstance(self.impedance, str) else self.impedance


class Panda:
    """Builder of the Panda-like arm into a child ``MjSpec``."""

    name = "panda"
    spec_type = PandaSpec

    def __init__(self, spec: PandaSpec | None = None) -> None:
        self.spec = spec or PandaSpec()

    def build(self, spec: mujoco.MjSpec) -> ArmBlueprint:
        return build_serial_arm(
            spec,
            self.name,
            PANDA_LINKS,
            PANDA_BASE,
            FLANGE_OFFSET,
            self.spec.home,
            self.spec.armature,
            self.spec.joint_impedance,
        )
