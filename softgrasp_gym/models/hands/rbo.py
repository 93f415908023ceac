"""Continuum soft hand in the style of the RBO Hand 2 (pneumatic PneuFlex fingers).

Four fingers and an opposable thumb, each a silicone PneuFlex actuator: an elastomer beam
with an air chamber on its dorsal side and an inextensible fabric layer on its palmar side.
Pressurising the chamber bends the whole actuator, so the hand has no phalanges.

Continuum model. Each actuator is a chain of ``n_segments`` short capsules joined by hinge
joints (a discrete Euler-Bernoulli beam). A segment of length ``l`` of a beam of bending
stiffness ``E I`` is a rotational spring of stiffness

    k = E I / l,    I = w h^3 / 12 (solid rectangular section w x h),

so the chain's free bending under a uniform moment is uniform and its total stiffness is
``E I / L``. Defaults: E = 0.6 MPa (Dragon Skin / Elastosil class silicone), w x h = 20 x 16 mm,
so E I = 4.1e-3 N m^2; 6 segments of 15 mm give k = 0.27 N m/rad on a 90 mm finger. Every
joint also gets the Kelvin-Voigt damping of the elastomer plus the air-flow losses of the
chamber, ``b = k * damping_time`` (0.08 s: about 0.7 of critical damping of a joint), and an
armature of 1e-3 kg m^2, far above a 4 g segment's own inertia, without which the light
segments ring and diverge in stiff contacts (a sphere squeezed against the table).

Pressure model. The pressure ``p`` acts on the chamber's end walls (area ``A``) at a distance
``d`` from the strain-limiting layer (the neutral axis), so it is a bending moment

    M = p * A * d    (N m, with p in Pa),

the same on every segment of the chain: the bending is distributed along the whole finger.
In MuJoCo this is a fixed tendon with the coefficient ``A d`` (N m per kPa = litres per rad)
on every joint of a chain, driven by a force actuator (``motor``) whose force is the pressure
in kPa: the tendon then applies ``p A d`` to each joint. By virtual work the tendon's length
``sum_i A d q_i`` is the linearised chamber volume change (litres) and its force the pressure.
A first-order filter (``inflation_timeconst``, 0.15 s) models the valve and tubing filling the
chamber: a free hand reaches 95% of its closure in about 0.5 s, and this gentler closing (rather
than 0.05 s) stops the fingers from knocking squeezed heavy handles out of the scene's solver.
Defaults: A = 140 mm^2, d = 8 mm, so A d = 1.12e-3 N m/kPa; at the maximum 200 kPa the moment is
0.224 N m and a free middle finger bends 0.82 rad per joint, 4.9 rad (280 degrees) in all, the
strong curl of a PneuFlex near its rated pressure (a free finger passes through the palm: hand
geoms do not collide with each other, see below).

Single input. Tasks give one closure command ``u`` in ``[0, 1]``; by default (``single_input``)
it drives every actuator group at once through one tendon over all five chains, each group's
coefficients scaled by its pressure ratio (the thumb may run at a different pressure than the
fingers, as from a fixed pressure divider): ``p_group = ratio * u * max_pressure``. The
blueprint's closure actuator is that motor, its effort the pressure (kPa). With
``single_input=False`` each group gets its own motor (``<group>_pressure``, the first one is
the closure actuator), for users who drive the groups separately.

Closure reading. The same all-chain tendon is the encoder: 0 at the unpressurised rest shape,
1 at the analytic free bending at maximum pressure (``q = ratio p_max A d / k`` per joint).

Why a chain and not a MuJoCo flex (not measured): a chain of rigid segments is fast and stable
at the scene's timestep, its joint stiffness maps one to one onto ``E I`` and, most
importantly, each segment is a rigid body that can carry an IMU site; a flex (2D/3D elastic
mesh) has no rigid body to hold a site, so the shared accelerometer/gyroscope code could not
be used on it. Hand geoms do not collide with each other (``contype`` 2 / ``conaffinity`` 1):
the overlapping capsules of a chain would otherwise touch permanently.

Geometry follows an adult hand: palm 90 x 85 x 25 mm (270 g), fingers 85-99 mm from the palm
edge including the rounded tip (21-25 g each), a 90 mm thumb (30 g); 0.39 kg in all. The thumb
leaves the thenar side of the palm pointing palmar (palmar abduction) and bends towards the
fingers, so thumb and fingers close on opposite sides of an object. The palm site (where
grasps put the object) is 55 mm from the wrist, midway between the thumb root (12 mm) and the
finger roots (90 mm), on the palmar face. IMU glove: only ``arapi16`` (back of the palm + 3
per finger, on the dorsal side of the segments at 1/6, 1/2 and 5/6 of each finger);
``averta17`` needs rigid phalanges and is not available.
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

LONG_FINGERS = ("index", "middle", "ring", "little")
CHAINS = ("thumb", *LONG_FINGERS)


def _finger(y: float, length: float, mass: float) -> ChainSpec:
    """A long finger on the palm's distal edge, pointing +x and bending palmar (-z)."""
    return ChainSpec((0.090, y, -0.002), (1.0, 0.0, 0.0), (0.0, 0.0, -1.0), length, mass)


@dataclasses.dataclass(frozen=True)
class RBOHandSpec(PneuFlexBeam):
    """Every physical parameter of the continuum soft hand.

    Lengths in m, masses in kg, modulus in Pa, pressures in kPa, times in s.
    """

    palm_half_size: tuple[float, float, float] = (0.045, 0.0425, 0.0125)
    palm_mass: float = 0.27
    grasp_centre_x: float = 0.055  # between thumb and finger roots: where grasps put the object
    n_segments: int = 6  # >= 6; 6 keeps the hand as fast as the softhand (8 costs ~1.5x)
    radius: float = 0.009  # capsule radius of the finger segments
    thumb_radius: float = 0.010
    chains: tuple[tuple[str, ChainSpec], ...] = (
        (
            "thumb",
            # palmar-abducted on the thenar side, bending towards the fingers (opposition)
            ChainSpec(
                base=(0.012, 0.025, -0.012),
                direction=(-0.1, 0.25, -1.0),
                curl=(1.0, 0.0, 0.0),
                length=0.080,
                mass=0.030,
            ),
        ),
        ("index", _finger(0.0315, 0.086, 0.024)),
        ("middle", _finger(0.0105, 0.090, 0.025)),
        ("ring", _finger(-0.0105, 0.086, 0.024)),
        ("little", _finger(-0.0315, 0.076, 0.021)),
    )
    # Silicone beam (Elastosil/Dragon Skin class elastomer) and its cross-section.
    silicone_modulus: float = 0.6e6  # Young's modulus E (Pa)
    section_width: float = 0.020  # w (m)
    section_height: float = 0.016  # h (m)
    # Chamber: end-wall area A (m^2) and its centroid's distance d to the fabric layer (m).
    chamber_area: float = 1.4e-4
    chamber_arm: float = 0.008
    max_pressure: float = 200.0  # kPa at closure command 1
    inflation_timeconst: float = 0.15  # s, first-order pressure build-up (valve and tubing)
    # Actuator groups: (name, chains, pressure ratio to the command's pressure).
    groups: tuple[tuple[str, tuple[str, ...], float], ...] = (
        ("fingers", LONG_FINGERS, 1.0),
        ("thumb", ("thumb",), 1.0),
    )
    single_input: bool = True
    damping_time: float = 0.08  # s, b = k * damping_time (~0.7 of critical with the armature)
    joint_armature: float = 1.0e-3  # kg m^2, keeps the light segments stable in stiff contacts
    hyperextension: float = 0.15  # rad per joint against the bending direction
    limit_margin: float = 1.5  # joint upper limit = margin * free bending at max pressure
    imu_fractions: tuple[float, float, float] = (1 / 6, 1 / 2, 5 / 6)
    pad_friction: tuple[float, float, float] = (1.0, 0.01, 0.0005)

    def __post_init__(self) -> None:
        self.check_beam()
        names = [name for name, _ in self.chains]
        if sorted(names) != sorted(CHAINS):
            raise ValueError(f"chains must be exactly {CHAINS}, got {tuple(names)}")
        grouped = [c for _, chains, _ in self.groups for c in chains]
        if sorted(grouped) != sorted(CHAINS):
            raise ValueError(f"groups must cover every chain of {CHAINS} once, got {grouped}")
        for name, _, ratio in self.groups:
            if not ratio > 0:
                raise ValueError(f"pressure ratio of group {name!r} must be positive, got {ratio}")

    def group_ratio(self, chain: str) -> float:
        """Pressure of ``chain``'s group relative to the commanded pressure."""
        for _, chains, ratio in self.groups:
            if chain in chains:
                return ratio
        raise KeyError(chain)

    def free_bend(self, name: str, chain: ChainSpec) -> float:
        """Per-joint bending angle (rad) of a free chain at maximum pressure, no gravity."""
        moment = self.group_ratio(name) * self.max_pressure * self.moment_per_kpa
        return moment / self.segment_stiffness(chain)

    def replace(self, **changes) -> RBOHandSpec:
        return dataclasses.replace(self, **changes)


class RBOHandBlueprint(HandBlueprint):
    """Blueprint of the continuum hand: explains why phalanx-based glove layouts are missing."""

    def layout_sites(self, layout: str) -> tuple[str, ...]:
        if layout == "averta17":
            raise ValueError(
                f"IMU layout 'averta17' is not available on hand {self.name!r}: the continuum "
                f"hand has no phalanges (averta17 puts IMUs on 4 thumb and 3 per finger "
                f"phalanges); expected one of {sorted(self.imu_sites)}"
            )
        return super().layout_sites(layout)


class RBOHand:
    """Builder of the continuum (RBO Hand 2-like) soft hand into an ``MjSpec``."""

    name = "rbo"

    spec_type = RBOHandSpec

    def __init__(self, spec: RBOHandSpec | None = None) -> None:
        self.spec = spec or RBOHandSpec()

    def build(self, wrist: mujoco.MjsBody, model_spec: mujoco.MjSpec) -> HandBlueprint:
        require_radians(model_spec)
        s = self.spec
        palm = add_palm(wrist, s, contype=HAND_CONTYPE, conaffinity=HAND_CONAFFINITY)
        hz = s.palm_half_size[2]

        closure = model_spec.add_tendon(name="pressure_volume")
        group_tendons = {}
        for group, _, _ in s.groups:
            group_tendons[group] = model_spec.add_tendon(name=f"{group}_volume")
        group_of = {c: g for g, chains, _ in s.groups for c in chains}

        joints: list[str] = []
        finger_geoms: dict[str, tuple[str, ...]] = {}
        imu: dict[str, list[str]] = {}
        closed_length = 0.0  # the rest shape is straight (springref 0): open length is 0
        chains = dict(s.chains)
        for name in CHAINS:
            chain = chains[name]
            bend = s.free_bend(name, chain)
            coef = s.group_ratio(name) * s.moment_per_kpa
            chain_tendon = model_spec.add_tendon(name=f"{name}_bend")  # total bend angle (rad)

            def wrap(joint: str, name=name, coef=coef, bend=bend, chain_tendon=chain_tendon) -> None:
                nonlocal closed_length
                closure.wrap_joint(joint, coef)
                group_tendons[group_of[name]].wrap_joint(joint, coef)
                chain_tendon.wrap_joint(joint, 1.0)
                closed_length += coef * bend

            radius = s.thumb_radius if name == "thumb" else s.radius
            geoms, sites, names = add_chain(palm, name, chain, chain.base, s, radius=radius, free_bend=bend, wrap=wrap)
            joints.extend(names)
            finger_geoms[name] = tuple(geoms)
            imu[name] = sites

        if s.single_input:
            closure_actuator = "pressure"
            add_pressure_motor(model_spec, closure_actuator, "pressure_volume", s)
        else:
            for group, _, _ in s.groups:
                add_pressure_motor(model_spec, f"{group}_pressure", f"{group}_volume", s)
            closure_actuator = f"{s.groups[0][0]}_pressure"

        imu_sites = {"arapi16": ("imu_palm_back", *(site for c in CHAINS for site in imu[c]))}
        return RBOHandBlueprint(
            name=self.name,
            imu_sites=imu_sites,
            closure_tendon="pressure_volume",
            closure_actuator=closure_actuator,
            closure_range=(0.0, closed_length),
            finger_geoms=finger_geoms,
            palm_geoms=("palm_geom",),
            palm_body=palm.name,
            palm_site="palm_center",
            approach_offsets=approach_offsets(np.array([s.grasp_centre_x, 0.0, -hz])),
            joint_names=tuple(joints),
        )
