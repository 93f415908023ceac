"""The simulation core (below the tasks): stepping, mounts, named accessors per entity."""

from softgrasp_gym.sim.core import GraspSimulation, ObjectPlacement, Perturbation, PhysicsError

__all__ = ["GraspSimulation", "ObjectPlacement", "Perturbation", "PhysicsError"]
