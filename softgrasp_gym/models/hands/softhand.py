"""Articulated soft hand in the style of the Pisa/IIT SoftHand.

19 compliant joints (thumb 3, each long finger 4: abduction + 3 flexion) with elastic
ligaments modelled as joint stiffness around a slightly flexed rest posture, and a single
degree of actuation: one fixed tendon couples every joint (the adaptive synergy) and one
position servo with a bounded force winds it. Because the tendon length is a weighted *sum*
of joint angles and only the sum is servoed, a finger blocked by the object leaves the others
free to keep closing, which is what makes the hand adapt to shapes.

Geometry follows an adult hand (palm 95 x 85 mm, fingers 65-100 mm, about 0.5 kg).
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from softgrasp_gym.models.hands.base import HandBlueprint, add_palm, require_radians

LONG_FINGERS = ("index", "middle", "ring", "little")
PHALANGES = ("proximal", "middle", "distal")


@dataclasses.dataclass(frozen=True)
class FingerSpec:
    """One long finger: base position on the palm and phalanx lengths (m)."""

    base_y: float
    lengths: tuple[float, float, float]
    abduction_axis_sign: float  # sign that makes closing converge towards the middle finger


@dataclasses.dataclass(frozen=True)
class SoftHandSpec:
    """Every physical parameter of the articulated soft hand.

    Stiffness in N m/rad, damping in N m s/rad, lengths in m, masses in kg, forces in N.
    """

    palm_half_size: tuple[float, float, float] = (0.0475, 0.0425, 0.0125)
    palm_mass: float = 0.34
    phalanx_radius: float = 0.0095
    phalanx_mass: tuple[float, float, float] = (0.014, 0.009, 0.007)
    fingers: tuple[tuple[str, FingerSpec], ...] = (
        ("index", FingerSpec(0.030, (0.046, 0.026, 0.022), -1.0)),
        ("middle", FingerSpec(0.010, (0.049, 0.029, 0.023), 1.0)),
        ("ring", FingerSpec(-0.010, (0.046, 0.027, 0.022), 1.0)),
        ("little", FingerSpec(-0.030, (0.037, 0.021, 0.019), 1.0)),
    )
    thumb_base: tuple[float, float, float] = (-0.004, 0.030, -0.012)
    thumb_direction: tuple[float, float, float] = (0.15, 0.99, 0.0)
    thumb_lengths: tuple[float, float, float] = (0.042, 0.034, 0.029)
    thumb_radius: float = 0.0105
    grasp_centre_x: float = 0.045  # palm point between thumb and fingers (the palm site)
    # Flexion joints: rest angle, upper limit, tendon moment arm (m).
    flexion_rest: tuple[float, float, float] = (0.15, 0.20, 0.10)
    flexion_limit: tuple[float, float, float] = (1.60, 1.90, 1.40)
    flexion_moment_arm: tuple[float, float, float] = (0.012, 0.010, 0.008)
    abduction_rest: float = 0.10
    abduction_limit: float = 0.25
    abduction_moment_arm: float = 0.002
    thumb_rest: tuple[float, float, float] = (1.35, 0.10, 0.10)  # thumb permanently opposed
    thumb_limit: tuple[float, float, float] = (1.60, 1.00, 1.10)
    thumb_moment_arm: tuple[float, float, float] = (0.035, 0.025, 0.020)
    # Tendon force at which a free hand reaches full closure; the motor can give more.
    free_closure_force: float = 20.0
    max_tendon_force: float = 60.0
    servo_stiffness: float = 2.0e4  # N per m of tendon length error
    servo_damping: float = 60.0  # N s/m
    motor_time_constant: float = 0.15  # s, lag of the motor behind the closure command
    # N s/m resisting the tendon being pulled open, never its closing: the drive's backdrive
    # friction (a self-braking gear train), which the motor's force limit does not remove
    backdrive_damping: float = 0.0
    joint_damping: float = 0.05
    joint_armature: float = 1.0e-3
    pad_friction: tuple[float, float, float] = (1.2, 0.01, 0.0005)

    def __post_init__(self) -> None:
        if self.max_tendon_force <= self.free_closure_force:
            raise ValueError(
                f"max_tendon_force={self.max_tendon_force} must exceed "
                f"free_closure_force={self.free_closure_force}"
            )


GRASP_ORIENTATIONS = {
    "top": (1.0, 0.0, 0.0, 0.0),  # palm facing down
    "lateral": (0.70710678, 0.70710678, 0.0, 0.0),  # palm facing +y, thumb up
}


def approach_offsets(palm_point: np.ndarray) -> dict:
    """Wrist offset from the grasp point for each grasp so that ``palm_point`` lands on it."""
    offsets = {}
    for grasp, quat in GRASP_ORIENTATIONS.items():
        rotation = np.zeros(9)
        mujoco.mju_quat2Mat(rotation, np.asarray(quat))
        offset = -rotation.reshape(3, 3) @ palm_point
        offsets[grasp] = (tuple(float(v) for v in offset), quat)
    return offsets


class SoftHand:
    """Builder of the articulated soft hand into an ``MjSpec``."""

    name = "softhand"

    spec_type = SoftHandSpec

    def __init__(self, spec: SoftHandSpec | None = None) -> None:
        self.spec = spec or SoftHandSpec()

    def build(self, wrist: mujoco.MjsBody, model_spec: mujoco.MjSpec) -> HandBlueprint:
        require_radians(model_spec)
        s = self.spec
        palm = add_palm(wrist, s)
        hz = s.palm_half_size[2]
        palm.add_site(name="imu_dorsum", pos=[0.015, 0.0, hz], size=[0.006, 0, 0])
        palm.add_site(name="imu_thenar", pos=[0.020, 0.030, hz], size=[0.006, 0, 0])

        tendon = model_spec.add_tendon(name="synergy")
        closed_length = 0.0
        open_length = 0.0
        joints: list[str] = []
        finger_geoms: dict[str, tuple[str, ...]] = {}
        long_sites: dict[str, list[str]] = {}

        def add_joint(body, name, axis, rest, limit, arm, lower=-0.1):
            nonlocal closed_length, open_length
            stiffness = arm * s.free_closure_force / (limit - rest)
            body.add_joint(
                name=name,
                type=mujoco.mjtJoint.mjJNT_HINGE,
                axis=list(axis),
                range=[lower, limit],
                stiffness=[stiffness, 0.0, 0.0],
                springref=rest,
                damping=s.joint_damping,
                armature=s.joint_armature,
            )
            tendon.wrap_joint(name, arm)
            closed_length += arm * limit
            open_length += arm * rest
            joints.append(name)

        x_base = 2 * s.palm_half_size[0]
        for finger, fspec in s.fingers:
            parent = palm
            pos = [x_base, fspec.base_y, 0.0]
            geoms, sites = [], []
            for k, (phalanx, length) in enumerate(zip(PHALANGES, fspec.lengths)):
                body = parent.add_body(name=f"{finger}_{phalanx}", pos=pos)
                if k == 0:
                    add_joint(
                        body,
                        f"{finger}_abduction",
                        (0.0, 0.0, fspec.abduction_axis_sign),
                        0.0,
                        s.abduction_limit,
                        s.abduction_moment_arm,
                        lower=-s.abduction_limit,
                    )
                add_joint(
                    body,
                    f"{finger}_{phalanx}_flexion",
                    (0.0, 1.0, 0.0),
                    s.flexion_rest[k],
                    s.flexion_limit[k],
                    s.flexion_moment_arm[k],
                )
                geom = f"{finger}_{phalanx}_geom"
                body.add_geom(
                    name=geom,
                    type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                    fromto=[0, 0, 0, length, 0, 0],
                    size=[s.phalanx_radius, 0, 0],
                    mass=s.phalanx_mass[k],
                    friction=list(s.pad_friction),
                    rgba=[0.85, 0.55, 0.35, 1.0],
                )
                site = f"imu_{finger}_{phalanx}"
                body.add_site(name=site, pos=[length / 2, 0.0, s.phalanx_radius], size=[0.005, 0, 0])
                geoms.append(geom)
                sites.append(site)
                parent, pos = body, [length, 0.0, 0.0]
            finger_geoms[finger] = tuple(geoms)
            long_sites[finger] = sites

        direction = np.asarray(s.thumb_direction, dtype=float)
        direction /= np.linalg.norm(direction)
        thumb_names = ("metacarpal", "proximal", "distal")
        thumb_axes = ((-1.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, 0.0, -1.0))
        parent, pos = palm, list(s.thumb_base)
        geoms, thumb_sites = [], []
        for k, (segment, length) in enumerate(zip(thumb_names, s.thumb_lengths)):
            body = parent.add_body(name=f"thumb_{segment}", pos=pos)
            add_joint(
                body,
                f"thumb_{segment}_joint",
                thumb_axes[k],
                s.thumb_rest[k],
                s.thumb_limit[k],
                s.thumb_moment_arm[k],
            )
            tip = direction * length
            geom = f"thumb_{segment}_geom"
            body.add_geom(
                name=geom,
                type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                fromto=[0, 0, 0, *tip],
                size=[s.thumb_radius, 0, 0],
                mass=s.phalanx_mass[min(k, 2)],
                friction=list(s.pad_friction),
                rgba=[0.85, 0.55, 0.35, 1.0],
            )
            site = f"imu_thumb_{segment}"
            body.add_site(name=site, pos=list(tip / 2 + [0.0, 0.0, s.thumb_radius]), size=[0.005, 0, 0])
            geoms.append(geom)
            thumb_sites.append(site)
            parent, pos = body, list(tip)
        finger_geoms = {"thumb": tuple(geoms), **finger_geoms}

        actuator = model_spec.add_actuator(
            name="synergy_motor",
            trntype=mujoco.mjtTrn.mjTRN_TENDON,
            target="synergy",
        )
        # force = kp * (open + a (closed - open) - L) - kv * dL/dt, a = the lagged command.
        span = closed_length - open_length
        actuator.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        actuator.gainprm[0] = s.servo_stiffness * span
        actuator.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        actuator.biasprm[0] = s.servo_stiffness * open_length
        actuator.biasprm[1] = -s.servo_stiffness
        actuator.biasprm[2] = -s.servo_damping
        # the motor follows the command through a first-order lag, as a real servo does
        actuator.dyntype = mujoco.mjtDyn.mjDYN_FILTEREXACT
        actuator.dynprm[0] = s.motor_time_constant
        actuator.ctrllimited = True
        actuator.ctrlrange = [0.0, 1.0]
        actuator.forcelimited = True
        actuator.forcerange = [0.0, s.max_tendon_force]
        if s.backdrive_damping > 0:
            # a one-way damper: force = -c dL/dt, clamped to >= 0, so it only acts while the
            # object pulls the tendon open (dL/dt < 0); closing runs at the motor's own speed
            brake = model_spec.add_actuator(name="synergy_backdrive", trntype=mujoco.mjtTrn.mjTRN_TENDON, target="synergy")
            brake.gaintype = mujoco.mjtGain.mjGAIN_FIXED
            brake.gainprm[0] = 0.0
            brake.biastype = mujoco.mjtBias.mjBIAS_AFFINE
            brake.biasprm[2] = -s.backdrive_damping
            brake.forcelimited = True
            brake.forcerange = [0.0, s.max_tendon_force * 10.0]

        # An empty fist may fold into itself: fingertips into the palm, a finger's distal
        # phalanx onto its proximal one, the thumb over the index. Excluding those self-contacts lets the free hand reach full closure, so
        # the encoder's full scale is reachable and effort rises only against an object.
        for finger in LONG_FINGERS:
            for phalanx in PHALANGES[1:]:
                model_spec.add_exclude(bodyname1="palm", bodyname2=f"{finger}_{phalanx}")
            model_spec.add_exclude(bodyname1=f"{finger}_proximal", bodyname2=f"{finger}_distal")
        for segment in thumb_names:
            for phalanx in PHALANGES:
                model_spec.add_exclude(bodyname1=f"thumb_{segment}", bodyname2=f"index_{phalanx}")

        long_imus = tuple(site for f in LONG_FINGERS for site in long_sites[f])
        imu_sites = {
            "arapi16": ("imu_palm_back", *thumb_sites, *long_imus),
            "averta17": ("imu_dorsum", "imu_thenar", *thumb_sites, *long_imus),
        }
        return HandBlueprint(
            name=self.name,
            imu_sites=imu_sites,
            closure_tendon="synergy",
            closure_actuator="synergy_motor",
            closure_range=(open_length, closed_length),
            finger_geoms=finger_geoms,
            palm_geoms=("palm_geom",),
            palm_body=palm.name,
            palm_site="palm_center",
            approach_offsets=approach_offsets(np.array([s.grasp_centre_x, 0.0, -hz])),
            joint_names=tuple(joints),
        )
