"""Registry of simulated hands. Adding a hand: one module here plus one line in ``HANDS``."""

from __future__ import annotations

from softgrasp_gym.models.hands.base import Hand, HandBlueprint, HandHandles
from softgrasp_gym.models.hands.choi4 import Choi4Hand
from softgrasp_gym.models.hands.rbo import RBOHand, RBOHandSpec
from softgrasp_gym.models.hands.softhand import SoftHand, SoftHandSpec

HANDS: dict[str, type] = {
    "softhand": SoftHand,
    "rbo": RBOHand,
    "choi4": Choi4Hand,
}


def make_hand(value) -> Hand:
    """A hand builder from a registered name (default spec) or a hand spec instance
    (e.g. ``SoftHandSpec(max_tendon_force=80.0)``); ValueError for anything else."""
    if isinstance(value, str):
        if value not in HANDS:
            raise ValueError(f"unknown hand {value!r}; expected one of {sorted(HANDS)}")
        return HANDS[value]()
    for hand in HANDS.values():
        if isinstance(value, hand.spec_type):
            return hand(value)
    raise ValueError(
        f"hand must be one of {sorted(HANDS)} or a hand spec "
        f"({', '.join(h.spec_type.__name__ for h in HANDS.values())}), got {value!r}"
    )


__all__ = [
    "HANDS", "Hand", "HandBlueprint", "HandHandles", "RBOHand", "RBOHandSpec", "SoftHand", "SoftHandSpec", "make_hand",
]
