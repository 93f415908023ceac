"""Velocity-strengthening friction of the rubber pads on a grasped object (physics v1).

MuJoCo's contact friction is Coulomb's law: one coefficient, whatever the sliding speed. A
held object that starts to slide then meets no more resistance than it did at rest and
accelerates freely, so every slip is all-or-nothing. Rubber does not behave so: its friction
on a hard surface rises with the sliding speed (viscoelastic losses; Grosch 1963 measured the
coefficient rising about five-fold over six decades of speed before its peak), so a load
slightly above what static friction holds makes the object creep at the speed where friction
balances it, and the creep speeds up as the grip weakens. This module gives the grasped
object that law:

    mu(v) = mu_s * (1 + beta * ln(1 + min(max(v - v_stick, 0), v_peak) / v_ref))

with ``mu_s`` the surface's friction coefficient (the episode's draw), ``beta`` the
strengthening (0.3 per e-fold, 0.69 per decade: Grosch's five-fold rise over six decades),
``v_stick`` the speed below which a contact sticks (2 mm/s, the slip vibration's: the soft
contact solver lets a held object creep at a fraction of a mm/s, which is not sliding),
``v_ref`` the speed at which strengthening sets in (2 mm/s), ``v_peak`` the speed of the
friction peak, beyond which it rises no more (0.1 m/s, between the peaks Grosch found near
1 cm/s on smooth tracks and two decades higher on rough ones; the coefficient is then 2.18
``mu_s``), and ``v`` the sliding speed of the hand-object
contacts: their tangential speeds weighted by their normal forces (``sim.contact_slip``),
low-passed over ``memory`` (20 ms: the contact's memory of its recent sliding, the state
variable of rate-and-state friction). Once per control period, before the substeps, the coefficient
is written into the object's geoms (they have contact priority, so their friction is that
of every hand contact). A slipping contact therefore stick-slips: sliding raises ``mu``
until the object sticks, sticking lowers it until it slides again, in micro-slips of a few
tens of milliseconds that shake the fingers (the glove feels them before the object goes).

While the object touches the table the static coefficient is kept: the object's geoms also
set the object-table friction, which must stay Coulomb's (and while the object rests on the
table the fingers closing over it are not a slip of the grasp).
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    from softgrasp_gym.sim import GraspSimulation


@dataclasses.dataclass(frozen=True)
class FrictionSpec:
    """Parameters of the velocity-strengthening friction (see the module docstring).

    Attributes:
        strengthening: ``beta``, the rise of ``mu / mu_s`` per e-fold of speed above ``v_ref``.
        stick_speed: ``v_stick`` (m/s), below which a contact sticks.
        reference_speed: ``v_ref`` (m/s).
        peak_speed: ``v_peak`` (m/s), the speed of the friction peak.
        memory: time constant (s) of the low-pass on the sliding speed.
    """

    strengthening: float = 0.3
    stick_speed: float = 0.002
    reference_speed: float = 0.002
    peak_speed: float = 0.1
    memory: float = 0.02

    def __post_init__(self) -> None:
        for name in ("strengthening", "stick_speed", "reference_speed", "peak_speed", "memory"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"FrictionSpec.{name} must be a positive finite number, got {value!r}")

    def coefficient(self, static: float, speed: float) -> float:
        """``mu(v)`` for a surface of static coefficient ``static`` sliding at ``speed`` m/s."""
        speed = min(max(speed - self.stick_speed, 0.0), self.peak_speed)
        return static * (1.0 + self.strengthening * math.log1p(speed / self.reference_speed))


class VelocityStrengtheningFriction:
    """Perturbation that sets the object's friction from its contacts' sliding speed.

    ``static`` is read from the model at the first :meth:`apply` of an episode (after the
    env's reset and any wrapper's randomisation). Diagnostics of the last period:
    ``speed`` (m/s, low-passed sliding speed) and ``coefficient`` (the friction written).
    """

    def __init__(self, spec: FrictionSpec | None = None) -> None:
        self.spec = spec or FrictionSpec()
        self.static: float | None = None
        self.speed = 0.0
        self.coefficient: float | None = None

    def apply(self, sim: GraspSimulation) -> None:
        if self.static is None:
            self.static = sim.object_friction()
        _, on_table = sim.touch()
        if on_table:
            self.speed = 0.0
        else:
            normal, sliding = sim.contact_slip()
            total = float(normal.sum())
            now = float(normal @ sliding) / total if total > 0.0 else 0.0
            self.speed += (now - self.speed) * -math.expm1(-sim.control_dt / self.spec.memory)
        self.coefficient = self.spec.coefficient(self.static, self.speed)
        sim.set_object_friction(self.coefficient)


__all__ = ["FrictionSpec", "VelocityStrengtheningFriction"]
