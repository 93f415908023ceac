"""The interface every simulated hand implements.

A hand is described by a frozen spec dataclass and built into an ``mujoco.MjSpec`` under a
wrist body supplied by the scene. Building returns a :class:`HandBlueprint`: plain names of
everything the simulation core needs (IMU sites per glove layout, the closure tendon and
actuator, per-finger phalanx geoms, the palm frame). After compilation the core binds those
names to ids with :meth:`HandBlueprint.bind`. Tasks only ever see the blueprint and the
bound :class:`HandHandles`, so they never branch on the hand's name.

Hand-local frame convention (shared by all hands): origin at the wrist, ``+x`` points from
the wrist to the fingertips, ``-z`` is the palmar direction (palm normal, towards a grasped
object) and ``+y`` is the thumb side. The identity wrist orientation is therefore a top
grasp: palm facing down.
"""

from __future__ import annotations

import dataclasses
from typing import Protocol

import mujoco
import numpy as np


@dataclasses.dataclass(frozen=True)
class HandBlueprint:
    """Names of a built hand's elements, valid in the compiled model.

    Attributes:
        name: registry name of the hand (``"softhand"``, ``"rbo"``, ...).
        imu_sites: glove layout name -> ordered IMU site names (one IMU per site).
        closure_tendon: tendon whose length is the closure encoder.
        closure_actuator: the single synergy (or pressure) actuator driven by the task.
        closure_range: tendon lengths (open, fully closed) that map to closure 0 and 1.
        finger_geoms: finger name -> phalanx geom names, proximal to distal.
        palm_geoms: geoms of the palm.
        palm_body: the palm's body (the hand's root, child of the wrist).
        palm_site: site at the palm centre, axes as the hand-local frame.
        approach_offsets: grasp name -> (wrist position relative to the object's base
            centre in metres, wrist quaternion wxyz) at the start of an approach.
        joint_names: all compliant joints of the hand.
    """

    name: str
    imu_sites: dict[str, tuple[str, ...]]
    closure_tendon: str
    closure_actuator: str
    closure_range: tuple[float, float]
    finger_geoms: dict[str, tuple[str, ...]]
    palm_geoms: tuple[str, ...]
    palm_body: str
    palm_site: str
    approach_offsets: dict[str, tuple[tuple[float, float, float], tuple[float, float, float, float]]]
    joint_names: tuple[str, ...]

    def prefixed(self, prefix: str) -> HandBlueprint:
        """The same names as they read after ``MjSpec.attach(prefix=prefix)``."""

        def p(names):
            return tuple(prefix + n for n in names)

        return dataclasses.replace(
            self,
            imu_sites={layout: p(sites) for layout, sites in self.imu_sites.items()},
            closure_tendon=prefix + self.closure_tendon,
            closure_actuator=prefix + self.closure_actuator,
            finger_geoms={finger: p(geoms) for finger, geoms in self.finger_geoms.items()},
            palm_geoms=p(self.palm_geoms),
            palm_body=prefix + self.palm_body,
            palm_site=prefix + self.palm_site,
            joint_names=p(self.joint_names),
        )

    def layout_sites(self, layout: str) -> tuple[str, ...]:
        """IMU sites of one glove layout; a clear error if this hand has no such layout."""
        if layout not in self.imu_sites:
            raise ValueError(
                f"IMU layout {layout!r} is not available on hand {self.name!r}; "
                f"expected one of {sorted(self.imu_sites)}"
            )
        return self.imu_sites[layout]

    def bind(self, model: mujoco.MjModel) -> HandHandles:
        """Resolve names to ids in a compiled model."""
        tendon = model.tendon(self.closure_tendon).id
        actuator = model.actuator(self.closure_actuator).id
        geom_to_finger = np.full(model.ngeom, -1, dtype=np.int64)
        fingers = tuple(self.finger_geoms)
        for index, finger in enumerate(fingers):
            for geom in self.finger_geoms[finger]:
                geom_to_finger[model.geom(geom).id] = index
        palm_index = len(fingers)
        for geom in self.palm_geoms:
            geom_to_finger[model.geom(geom).id] = palm_index
        joint_ids = np.array([model.joint(j).id for j in self.joint_names], dtype=np.int64)
        return HandHandles(
            tendon_id=tendon,
            actuator_id=actuator,
            closure_range=self.closure_range,
            contact_parts=fingers + ("palm",),
            geom_to_part=geom_to_finger,
            palm_site_id=model.site(self.palm_site).id,
            qpos_adr=model.jnt_qposadr[joint_ids],
            dof_adr=model.jnt_dofadr[joint_ids],
        )


@dataclasses.dataclass(frozen=True)
class HandHandles:
    """Typed accessors of a built hand in one compiled model."""

    tendon_id: int
    actuator_id: int
    closure_range: tuple[float, float]
    contact_parts: tuple[str, ...]
    geom_to_part: np.ndarray
    palm_site_id: int
    qpos_adr: np.ndarray
    dof_adr: np.ndarray

    def closure(self, data: mujoco.MjData) -> float:
        """Closure encoder reading in [0, 1]: 0 open, 1 fully closed."""
        lo, hi = self.closure_range
        value = (data.ten_length[self.tendon_id] - lo) / (hi - lo)
        return float(min(max(value, 0.0), 1.0))  # np.clip's result, without its per-call cost

    def effort(self, data: mujoco.MjData) -> float:
        """Force (N) or pressure-equivalent the closure actuator currently applies."""
        return float(data.actuator_force[self.actuator_id])


def require_radians(model_spec: mujoco.MjSpec) -> None:
    """Hand specs give angles in radians; refuse a spec that would read them as degrees."""
    if model_spec.compiler.degree:
        raise ValueError("hand specs are in radians: set spec.compiler.degree = False first")


def add_palm(wrist: mujoco.MjsBody, spec, **geom_options) -> mujoco.MjsBody:
    """The palm body every hand shares: a box of ``spec.palm_half_size`` ahead of the wrist,
    its ``palm_center`` site (the grasp point, ``spec.grasp_centre_x`` along the palm, on
    its inner face) and the ``imu_palm_back`` site. ``geom_options`` are extra box attributes
    (e.g. collision bits)."""
    palm = wrist.add_body(name="palm")
    palm.add_geom(
        name="palm_geom",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=[spec.palm_half_size[0], 0.0, 0.0],
        size=list(spec.palm_half_size),
        mass=spec.palm_mass,
        friction=list(spec.pad_friction),
        rgba=[0.25, 0.25, 0.28, 1.0],
        **geom_options,
    )
    hz = spec.palm_half_size[2]
    palm.add_site(name="palm_center", pos=[spec.grasp_centre_x, 0.0, -hz])
    palm.add_site(name="imu_palm_back", pos=[0.05, 0.0, hz], size=[0.006, 0, 0])
    return palm


class Hand(Protocol):
    """What a hand module exposes to the registry: a ``name``, the type of its spec
    dataclass (``spec_type``) and a constructor taking an optional spec."""

    name: str
    spec_type: type

    def build(self, wrist: mujoco.MjsBody, spec: mujoco.MjSpec) -> HandBlueprint:
        """Add the hand's bodies, joints, sites, tendon and actuator under ``wrist``."""
        ...
