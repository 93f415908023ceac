"""Continuum pneumatic fingers (PneuFlex actuators) shared by the RBO-like hand and choi4.

A finger is a chain of ``n_segments`` capsules joined by hinges, a discrete Euler-Bernoulli
beam of stiffness ``k = E I / l`` per joint, bent by the chamber pressure as a moment
``p A d`` on every joint through a fixed tendon (the model is explained in
:mod:`~softgrasp_gym.models.hands.rbo`). This module holds what both hands build the same
way: the chain geometry (:class:`ChainSpec`), the beam and chamber figures
(:class:`PneuFlexBeam`), one chain's bodies, joints, geoms and IMU sites (:func:`add_chain`)
and the filtered pressure motor (:func:`add_pressure_motor`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import mujoco
import numpy as np

HAND_CONTYPE = 2  # hand geoms collide with the world (contype 1) but not with each other
HAND_CONAFFINITY = 1
#: the beam and chamber fields every PneuFlex spec has, each a positive figure
BEAM_FIELDS = ("silicone_modulus", "max_pressure", "chamber_area", "chamber_arm")


@dataclasses.dataclass(frozen=True)
class ChainSpec:
    """One continuum actuator (finger or thumb), in the hand frame.

    Attributes:
        base: position of the chain's root on the palm (m).
        direction: unit-ish vector along the unbent actuator, root to tip.
        curl: direction in which the tip starts to move when the actuator bends (the
            palmar side of the actuator); made orthogonal to ``direction``.
        length: length of the bending part (m); the rounded tip adds ``radius``.
        mass: total mass (kg), spread evenly over the segments.
    """

    base: tuple[float, float, float]
    direction: tuple[float, float, float]
    curl: tuple[float, float, float]
    length: float
    mass: float

    def frame(self) -> np.ndarray:
        """Rotation matrix (columns: chain x = direction, y = bending axis, z = dorsal)."""
        x = np.asarray(self.direction, dtype=float)
        x /= np.linalg.norm(x)
        c = np.asarray(self.curl, dtype=float)
        c = c - (c @ x) * x
        norm = np.linalg.norm(c)
        if norm < 1e-6:
            raise ValueError(f"curl {self.curl} is parallel to the direction {self.direction}")
        c /= norm
        z = -c  # dorsal side; bending about +y moves +x towards -z (the curl)
        y = np.cross(z, x)
        return np.column_stack([x, y, z])


class PneuFlexBeam:
    """Beam and chamber figures of a hand spec dataclass with PneuFlex fingers.

    The spec has the fields ``silicone_modulus`` (Pa), ``section_width``, ``section_height``
    (m), ``chamber_area`` (m^2), ``chamber_arm`` (m), ``max_pressure`` (kPa), ``n_segments``,
    ``imu_fractions`` and ``limit_margin``.
    """

    def check_beam(self, extra_positive: tuple[str, ...] = ()) -> None:
        """ValueError for a chain too coarse to bend, a non-positive figure, misplaced IMUs or
        joint limits that would stop a free finger's bending."""
        if self.n_segments < 6:
            raise ValueError(f"n_segments={self.n_segments} must be >= 6 for a continuum finger")
        for field in (*BEAM_FIELDS, *extra_positive):
            if not getattr(self, field) > 0:
                raise ValueError(f"{field}={getattr(self, field)} must be positive")
        if len(self.imu_fractions) != 3 or not all(0 <= f < 1 for f in self.imu_fractions):
            raise ValueError(f"imu_fractions={self.imu_fractions} must be 3 values in [0, 1)")
        if self.limit_margin <= 1.0:
            raise ValueError(f"limit_margin={self.limit_margin} must exceed 1 (free bending fits)")

    @property
    def bending_stiffness(self) -> float:
        """E I of a finger (N m^2)."""
        return self.silicone_modulus * self.section_width * self.section_height**3 / 12.0

    @property
    def moment_per_kpa(self) -> float:
        """Bending moment per kPa of pressure, A d * 1000 (N m / kPa = litres / rad)."""
        return self.chamber_area * self.chamber_arm * 1.0e3

    def segment_stiffness(self, chain: ChainSpec) -> float:
        """k = E I / l of one joint of ``chain`` (N m / rad)."""
        return self.bending_stiffness / (chain.length / self.n_segments)


def mat_to_quat(mat: np.ndarray) -> list[float]:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(mat).reshape(9))
    return quat.tolist()


def add_chain(
    parent: mujoco.MjsBody,
    name: str,
    chain: ChainSpec,
    base,
    spec,
    *,
    radius: float,
    free_bend: float,
    rest_curl: float = 0.0,
    wrap: Callable[[str], None],
) -> tuple[list[str], list[str], list[str]]:
    """One continuum finger under ``parent``: ``spec.n_segments`` bodies, each with a hinge
    (stiffness ``E I / l``, rest angle ``rest_curl``, upper limit ``rest_curl + limit_margin *
    free_bend``), a capsule pad and the IMU sites at ``spec.imu_fractions`` of its length.
    ``wrap(joint)`` is called for each hinge, right after it is added, to wrap it into the
    hand's tendons. Returns the chain's geoms, IMU sites and joints."""
    s = spec
    n = s.n_segments
    seg = chain.length / n
    stiffness = s.segment_stiffness(chain)
    sites_at: dict[int, list[float]] = {}
    for fraction in s.imu_fractions:
        k = min(int(fraction * n), n - 1)
        sites_at.setdefault(k, []).append(fraction * chain.length - k * seg)
    geoms, sites, joints = [], [], []
    for k in range(n):
        if k == 0:
            body = parent.add_body(name=f"{name}_seg0", pos=list(base), quat=mat_to_quat(chain.frame()))
        else:
            body = parent.add_body(name=f"{name}_seg{k}", pos=[seg, 0.0, 0.0])
        joint = f"{name}_bend{k}"
        body.add_joint(
            name=joint,
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=[0.0, 1.0, 0.0],
            range=[-s.hyperextension, rest_curl + s.limit_margin * free_bend],
            stiffness=[stiffness, 0.0, 0.0],
            springref=rest_curl,
            damping=stiffness * s.damping_time,
            armature=s.joint_armature,
        )
        wrap(joint)
        joints.append(joint)
        geom = f"{name}_seg{k}_geom"
        body.add_geom(
            name=geom,
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=[0, 0, 0, seg, 0, 0],
            size=[radius, 0, 0],
            mass=chain.mass / n,
            friction=list(s.pad_friction),
            contype=HAND_CONTYPE,
            conaffinity=HAND_CONAFFINITY,
            rgba=[0.92, 0.92, 0.88, 1.0],
        )
        geoms.append(geom)
        for x in sites_at.get(k, ()):
            site = f"imu_{name}_{len(sites) + 1}"
            body.add_site(name=site, pos=[x, 0.0, radius], size=[0.005, 0, 0])
            sites.append(site)
        parent = body
    return geoms, sites, joints


def add_pressure_motor(model_spec: mujoco.MjSpec, name: str, tendon: str, spec) -> None:
    """A force actuator on ``tendon`` whose force is the chamber pressure in kPa:
    ``max_pressure`` times the command in [0, 1], filtered over ``inflation_timeconst``
    (the valve and tubing filling the chamber); the tendon turns it into moments."""
    actuator = model_spec.add_actuator(name=name, trntype=mujoco.mjtTrn.mjTRN_TENDON, target=tendon)
    actuator.dyntype = mujoco.mjtDyn.mjDYN_FILTEREXACT
    actuator.dynprm[0] = spec.inflation_timeconst
    actuator.gaintype = mujoco.mjtGain.mjGAIN_FIXED
    actuator.gainprm[0] = spec.max_pressure
    actuator.biastype = mujoco.mjtBias.mjBIAS_NONE
    actuator.ctrllimited = True
    actuator.ctrlrange = [0.0, 1.0]
    actuator.forcelimited = True
    actuator.forcerange = [0.0, spec.max_pressure]
