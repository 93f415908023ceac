"""The soft gripper of Choi et al. 2018: four pneumatic soft fingers, one opposing three, on a
linear sliding wrist, run open or closed.

Layout (hand frame, see :mod:`~softgrasp_gym.models.hands.base`): a base plate ahead of the
wrist (125 x 80 x 25 mm, 250 g) whose palmar face (``-z``) carries the fingers, all pointing
palmar, i.e. along the approach. Three fingers stand in a row across the plate at its distal
end (``x`` = 115 mm, ``y`` = -30, 0, +30 mm) and curl towards ``-x``; the opposing finger stands
at the wrist end (``x`` = 0) on a carriage and curls towards ``+x``, so the hand closes along
its ``x`` axis (the closing axis of the grasp poses) with 115 mm between the finger axes when
open (97 mm between the fingers).

Fingers: the continuum chains of the RBO-like hand (:mod:`~softgrasp_gym.models.hands.rbo`),
the same silicone PneuFlex beam (E = 0.6 MPa, 20 x 16 mm section, ``k = E I / l`` per joint)
and chamber (``M = p A d``, a uniform bending moment), 95 mm long in 6 segments, 25 g each.

Linear sliding wrist: the carriage is a prismatic joint along ``+x`` pushed by a pneumatic
piston (``F = p A_piston``, 1.0 cm^2: 20 N at 200 kPa) against a return spring that balances it
at the full stroke (30 mm at 200 kPa, so 667 N/m): closing narrows the aperture by 30 mm,
less when the opposing finger meets the object first.

Two-state control, one input: the closure command drives one pressure line feeding the four
chambers and the piston (``u`` in ``[0, 1]``, 200 kPa at 1; tasks of the paper send only 0,
open, or 1, closed) through the RBO hand's valve lag (0.15 s). The paper's hand had 5 inputs
(4 fingers + wrist) driven together by its open/close policy; here they are one tendon whose
force is the pressure. The closure encoder is a second tendon, the sum of the bending angles
with the opposing finger counted three times (a tilt of the whole hand bends the three fingers
one way and the opposing one the other: so weighted, the hanging fingers of a tilted open hand
read alike) plus the carriage's stroke, from straight fingers and the carriage at rest to the
free fingers' full bending and the full stroke. Moulded fingers are not straight: they rest
curled by ``rest_curl`` (0.01 rad per joint, 3.4 degrees over a finger, the tips 3 mm in), so
an open hand reads about 0.01, and the bending beyond it is the pressure's.

IMU glove ``arapi13``: Arapi's rule (back of the palm + 3 per finger, at 1/6, 1/2 and 5/6 of
each finger on its dorsal side) on four fingers. Hand geoms do not collide with each other.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from softgrasp_gym.models.hands.base import HandBlueprint, add_palm, require_radians
from softgrasp_gym.models.hands.continuum import (
    HAND_CONAFFINITY,
    HAND_CONTYPE,
    ChainSpec,
    PneuFlexBeam,
    add_chain,
    add_pressure_motor,
)
from softgrasp_gym.models.hands.softhand import approach_offsets

FINGERS = ("opposing", "left", "middle", "right")
FINGER_LENGTH = 0.095
FINGER_MASS = 0.025
#: Closure-encoder weight of each finger (see the module doc), the carriage's stroke counts 1.
ENCODER_WEIGHT = {"opposing": 3.0, "left": 1.0, "middle": 1.0, "right": 1.0}
SLIDE_BACK = 0.2  # the carriage's stop behind its rest, as a fraction of the stroke (off at rest)


def _finger(x: float, y: float, curl_x: float) -> ChainSpec:
    """A finger on the palmar face pointing palmar (-z), curling along ``curl_x`` (+-1)."""
    return ChainSpec((x, y, 0.0), (0.0, 0.0, -1.0), (curl_x, 0.0, 0.0), FINGER_LENGTH, FINGER_MASS)


@dataclasses.dataclass(frozen=True)
class Choi4HandSpec(PneuFlexBeam):
    """Every physical parameter of the four-finger soft gripper.

    Lengths in m, masses in kg, modulus in Pa, pressures in kPa, times in s. Finger ``base``
    positions are on the palmar face; the opposing finger's is relative to its carriage.
    """

    palm_half_size: tuple[float, float, float] = (0.0625, 0.04, 0.0125)
    palm_mass: float = 0.25
    grasp_centre_x: float = 0.0575  # midway between the finger rows
    n_segments: int = 6
    radius: float = 0.009
    fingers: tuple[tuple[str, ChainSpec], ...] = (
        ("opposing", _finger(0.0, 0.0, 1.0)),
        ("left", _finger(0.115, 0.030, -1.0)),
        ("middle", _finger(0.115, 0.0, -1.0)),
        ("right", _finger(0.115, -0.030, -1.0)),
    )
    carriage_x: float = 0.0  # rest position of the opposing finger's carriage along x
    carriage_mass: float = 0.04
    slide_stroke: float = 0.030  # m, travel of the linear sliding wrist at maximum pressure
    slide_damping: float = 10.0  # N s/m (about 0.6 of critical for carriage + finger)
    piston_area: float = 1.0e-4  # m^2
    # PneuFlex beam and chamber, as the RBO-like hand's
    silicone_modulus: float = 0.6e6
    section_width: float = 0.020
    section_height: float = 0.016
    chamber_area: float = 1.4e-4
    chamber_arm: float = 0.008
    max_pressure: float = 200.0
    inflation_timeconst: float = 0.15
    damping_time: float = 0.08
    joint_armature: float = 1.0e-3
    rest_curl: float = 0.01  # rad per joint of the moulded, unpressurised finger
    hyperextension: float = 0.15
    limit_margin: float = 1.5
    imu_fractions: tuple[float, float, float] = (1 / 6, 1 / 2, 5 / 6)
    pad_friction: tuple[float, float, float] = (1.0, 0.01, 0.0005)

    def __post_init__(self) -> None:
        self.check_beam(extra_positive=("piston_area", "slide_stroke", "slide_damping"))
        names = [name for name, _ in self.fingers]
        if sorted(names) != sorted(FINGERS):
            raise ValueError(f"fingers must be exactly {FINGERS}, got {tuple(names)}")

    @property
    def slide_spring(self) -> float:
        """Return spring (N/m) that balances the piston at the full stroke."""
        return self.piston_area * self.max_pressure * 1.0e3 / self.slide_stroke

    def free_bend(self, chain: ChainSpec) -> float:
        """Per-joint bending (rad) of a free finger at maximum pressure, no gravity."""
        return self.max_pressure * self.moment_per_kpa / self.segment_stiffness(chain)

    def replace(self, **changes) -> Choi4HandSpec:
        return dataclasses.replace(self, **changes)


class Choi4Hand:
    """Builder of the four-finger soft gripper into an ``MjSpec``."""

    name = "choi4"

    spec_type = Choi4HandSpec

    def __init__(self, spec: Choi4HandSpec | None = None) -> None:
        self.spec = spec or Choi4HandSpec()

    def build(self, wrist: mujoco.MjsBody, model_spec: mujoco.MjSpec) -> HandBlueprint:
        require_radians(model_spec)
        s = self.spec
        palm = add_palm(wrist, s, contype=HAND_CONTYPE, conaffinity=HAND_CONAFFINITY)
        hz = s.palm_half_size[2]
        pressure = model_spec.add_tendon(name="pressure_volume")
        encoder = model_spec.add_tendon(name="closure_encoder")
        closed_length = 0.0

        carriage = palm.add_body(name="carriage", pos=[s.carriage_x, 0.0, -hz])
        slide_coef = s.piston_area * 1.0e3  # N per kPa; by virtual work the piston's volume (litres per m)
        carriage.add_joint(
            name="wrist_slide",
            type=mujoco.mjtJoint.mjJNT_SLIDE,
            axis=[1.0, 0.0, 0.0],
            range=[-SLIDE_BACK * s.slide_stroke, s.limit_margin * s.slide_stroke],
            stiffness=[s.slide_spring, 0.0, 0.0],
            springref=0.0,
            damping=s.slide_damping,
        )
        carriage.add_geom(
            name="carriage_geom",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=[0.0, 0.0, 0.004],
            size=[0.012, 0.015, 0.004],
            mass=s.carriage_mass,
            contype=HAND_CONTYPE,
            conaffinity=HAND_CONAFFINITY,
            rgba=[0.4, 0.4, 0.45, 1.0],
        )
        pressure.wrap_joint("wrist_slide", slide_coef)
        encoder.wrap_joint("wrist_slide", 1.0 / s.slide_stroke)
        closed_length += 1.0
        joints = ["wrist_slide"]

        finger_geoms: dict[str, tuple[str, ...]] = {}
        imu: dict[str, list[str]] = {}
        fingers = dict(s.fingers)
        for name in FINGERS:
            chain = fingers[name]
            parent = carriage if name == "opposing" else palm
            base = np.asarray(chain.base) + (0.0 if name == "opposing" else [0.0, 0.0, -hz])
            bend = s.free_bend(chain)
            weight = ENCODER_WEIGHT[name] / ((s.rest_curl + bend) * s.n_segments)  # 1 when free

            def wrap(joint: str, weight=weight) -> None:
                pressure.wrap_joint(joint, s.moment_per_kpa)
                encoder.wrap_joint(joint, weight)

            geoms, sites, names = add_chain(parent, name, chain, base, s, radius=s.radius, free_bend=bend,
                                            rest_curl=s.rest_curl, wrap=wrap)  # fmt: skip
            closed_length += ENCODER_WEIGHT[name]
            finger_geoms[name], imu[name] = tuple(geoms), sites
            joints.extend(names)

        add_pressure_motor(model_spec, "pressure", "pressure_volume", s)

        return HandBlueprint(
            name=self.name,
            imu_sites={"arapi13": ("imu_palm_back", *(site for f in FINGERS for site in imu[f]))},
            closure_tendon="closure_encoder",
            closure_actuator="pressure",
            closure_range=(0.0, closed_length),
            finger_geoms=finger_geoms,
            palm_geoms=("palm_geom", "carriage_geom"),
            palm_body=palm.name,
            palm_site="palm_center",
            approach_offsets=approach_offsets(np.array([s.grasp_centre_x, 0.0, -hz])),
            joint_names=tuple(joints),
        )
