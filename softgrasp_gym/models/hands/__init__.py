"""Registry of simulated hands. Adding a hand: one module here plus one line in ``HANDS``."""

from __future__ import annotations

from softgrasp_gym.models.hands.base import Hand, HandBlueprint, HandHandles
from softgrasp_gym.models.hands.choi4 import Choi4Hand
from softgrasp_gym.models.hands.rbo import RBOHand, RBOHandSpec
from softgrasp_gym.models.hands.softhand import SoftHand, SoftHandSpec
from softgrasp_gym.models.registry import build_registered

HANDS: dict[str, type] = {
    "softhand": SoftHand,
    "rbo": RBOHand,
    "choi4": Choi4Hand,
}


def make_hand(value) -> Hand:
    """A hand builder from a registered name (default spec) or a hand spec instance
    (e.g. ``SoftHandSpec(max_tendon_force=80.0)``); ValueError for anything else."""
    return build_registered(value, HANDS, "hand")


__all__ = [
    "HANDS", "Hand", "HandBlueprint", "HandHandles", "RBOHand", "RBOHandSpec", "SoftHand", "SoftHandSpec", "make_hand",
]
