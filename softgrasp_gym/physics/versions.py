"""Physics versions: the scene settings, hand parameters and contact models an env runs on.

A task's ``physics`` option names one (``"v0"`` to ``"v3"``) or is a :class:`PhysicsSpec`.
The registered envs pin theirs (``GraspLift-v0`` runs ``"v0"``, ``GraspLift-v1`` ``"v1"``,
``GraspLift-v2`` ``"v2"``, ``GraspLift-v3`` ``"v3"``),
so a physics change is a new version, never an edit of an old one. Explicit options win: a
``scene=SceneSpec(...)`` or a hand given as a spec instance (``hand=SoftHandSpec(...)``) is
used as given; a hand given by name takes the version's parameters for it.

| version | what it is |
|---|---|
| ``v0`` | the first release: 7 substeps (2.04 ms), ``impratio`` 200, 20 noslip iterations, Coulomb friction, a fully backdrivable synergy motor |
| ``v1`` | failures that develop: the SoftHand's drive resists being backdriven (:attr:`SoftHandSpec.backdrive_damping`), the pads' friction rises with sliding speed (:mod:`softgrasp_gym.physics.friction`), and cheaper contacts (see :data:`V1_SCENE`) |
| ``v2`` | v1 with compliant pads: contacts a third as stiff (see :data:`V2_SCENE`), so that a grasp that loses its hold lets go over a second instead of popping the object out |
| ``v3`` | v2's model solved faster and closer: MuJoCo's sparse constraint Jacobian and a solver tolerance of 1e-10 (see :data:`V3_SCENE`) |
"""

from __future__ import annotations

import dataclasses

from softgrasp_gym.models.hands.softhand import SoftHandSpec
from softgrasp_gym.models.scene import SceneSpec
from softgrasp_gym.physics.friction import FrictionSpec, VelocityStrengtheningFriction


@dataclasses.dataclass(frozen=True)
class PhysicsSpec:
    """One physics version.

    Attributes:
        name: the version's name (recorded in datasets and run files).
        scene: simulation settings used when a task is given no ``scene``.
        hands: ``(hand name, spec)`` pairs: the parameters a hand named in the options gets
            (a hand not listed keeps its defaults).
        friction: the velocity-strengthening friction, or ``None`` for Coulomb's.
    """

    name: str
    scene: SceneSpec = SceneSpec()
    hands: tuple[tuple[str, object], ...] = ()
    friction: FrictionSpec | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"PhysicsSpec.name must be a non-empty string, got {self.name!r}")
        if not isinstance(self.scene, SceneSpec):
            raise ValueError(f"PhysicsSpec.scene must be a SceneSpec, got {self.scene!r}")
        if self.friction is not None and not isinstance(self.friction, FrictionSpec):
            raise ValueError(f"PhysicsSpec.friction must be a FrictionSpec or None, got {self.friction!r}")

    def hand(self, value):
        """The hand option to build: a name's spec in this version, anything else as given."""
        return dict(self.hands).get(value, value) if isinstance(value, str) else value

    def perturbations(self) -> list:
        """Fresh per-episode contact models of this version (perturbations of the simulation)."""
        return [] if self.friction is None else [VelocityStrengtheningFriction(self.friction)]


#: v1's simulation settings (measured in the README's "Physics v1"): 4 substeps (3.57 ms)
#: and no noslip pass (the pass needs the full constraint matrix: most of a v0 step), with
#: a stiffer friction impedance instead (``impratio`` 1000), and the full implicit integrator:
#: ``implicitfast`` skips the velocity derivative of the gyroscopic forces, and a tumbling
#: object caught by the fingers gained tens of m/s in one substep (the "ejections").
V1_SCENE = SceneSpec(n_substeps=4, impratio=1000.0, noslip_iterations=0, integrator="implicit")

#: v2's simulation settings (measured in the README's "Physics v2"): v1's with a contact time
#: constant of 35 ms instead of 20 ms, a third of the contact stiffness (MuJoCo's reference
#: acceleration is about ``-(2 / tc) v - (1 / tc^2) r`` at unit damping ratio): compliant pads,
#: which a held object sinks about 3 times deeper into (median 2.7-3.7 mm instead of 0.9-1.3),
#: so that a grasp loses its hold over millimetres of travel. A sphere's top grasp then lets go
#: over seconds instead of popping out (onset to drop 1.54 s instead of 0.19 s, median over
#: the failures of 48 development trials). A 30 ms time constant let a stable top grasp creep
#: 1.03 mm in 5 s (35 ms: at most 0.58 mm); softening through the damping ratio instead (2 at
#: 20 ms) crept 1.5 mm; a solver tolerance of 1e-6 instead of 1e-8 crept 1.5-5.8 mm.
V2_SCENE = dataclasses.replace(V1_SCENE, contact_timeconst=0.035)

#: v3's simulation settings (measured in the README's "Physics v3"): v2's model (the same
#: bodies, contacts, friction law and drive), solved with the sparse constraint Jacobian, which
#: MuJoCo's ``auto`` leaves dense below 60 degrees of freedom (the SoftHand scene has 31): 1.88x
#: the bare ``mj_step`` rate on a held grasp (``benchmarks/solver_options.py``). The solver stops
#: at a cost improvement of 1e-10 instead of 1e-8, which costs no time (there it takes 4.5
#: iterations per step instead of 6.6) and halves a held object's creep (median 0.17 instead of
#: 0.32-0.37 mm in 5 s over 80 fresh grasps): that creep is partly the unconverged solve's, as
#: v2's sweep found when a looser 1e-6 let grasps creep millimetres.
V3_SCENE = dataclasses.replace(V2_SCENE, jacobian="sparse", solver_tolerance=1e-10)

PHYSICS: dict[str, PhysicsSpec] = {
    "v0": PhysicsSpec("v0"),
    "v1": PhysicsSpec(
        "v1",
        scene=V1_SCENE,
        hands=(("softhand", SoftHandSpec(backdrive_damping=1000.0)),),
        friction=FrictionSpec(),
    ),
    "v2": PhysicsSpec(
        "v2",
        scene=V2_SCENE,
        hands=(("softhand", SoftHandSpec(backdrive_damping=1000.0)),),
        friction=FrictionSpec(),
    ),
    "v3": PhysicsSpec(
        "v3",
        scene=V3_SCENE,
        hands=(("softhand", SoftHandSpec(backdrive_damping=1000.0)),),
        friction=FrictionSpec(),
    ),
}


def resolve_physics(value) -> PhysicsSpec:
    """A :class:`PhysicsSpec` from a version name or a spec; ValueError naming anything else."""
    if isinstance(value, PhysicsSpec):
        return value
    if isinstance(value, str) and value in PHYSICS:
        return PHYSICS[value]
    raise ValueError(f"physics must be one of {sorted(PHYSICS)} or a PhysicsSpec, got {value!r}")
