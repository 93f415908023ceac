"""argparse value types shared by the ``softgrasp`` commands: a bad value is a clear error.

Numbers are parsed strictly: ASCII digits with an optional sign (and, for floats, a
decimal point and exponent); no ``_`` separators, surrounding spaces, ``nan`` or ``inf``.
Every seed is an integer in ``[0, 2**32)`` (:data:`SEED_LIMIT`), the range that all the
seed consumers accept: NumPy's legacy seeding (SB3's ``set_random_seed``), the int64
attributes of the dataset files and JSON readers that hold integers as doubles.
"""

from __future__ import annotations

import argparse
import json
import math
import re
from collections.abc import Callable

#: seeds are integers ``0 <= seed < SEED_LIMIT``
SEED_LIMIT = 2**32

_INT = re.compile(r"[+-]?[0-9]+")
_FLOAT = re.compile(r"[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?")


def _int(text: str) -> int:
    if not _INT.fullmatch(text):
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}")
    return int(text)


def positive_int(text: str) -> int:
    value = _int(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {value}")
    return value


def non_negative_int(text: str) -> int:
    value = _int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be a non-negative integer, got {value}")
    return value


def seed(text: str) -> int:
    """A seed: an integer in ``[0, 2**32)``."""
    value = _int(text)
    if not 0 <= value < SEED_LIMIT:
        raise argparse.ArgumentTypeError(f"must be a seed, an integer in [0, 2**32), got {value}")
    return value


def _float(text: str) -> float:
    if not _FLOAT.fullmatch(text):
        raise argparse.ArgumentTypeError(f"not a number: {text!r}")
    value = float(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text}")
    return value


def finite_float(text: str) -> float:
    return _float(text)


def non_negative_float(text: str) -> float:
    value = _float(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text}")
    return value


def positive_float(text: str) -> float:
    value = _float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return value


def fraction(text: str) -> float:
    value = _float(text)
    if not 0.0 < value < 1.0:
        raise argparse.ArgumentTypeError(f"must be in (0, 1), got {text}")
    return value


def float_in(low: float, high: float, unit: str = "") -> Callable[[str], float]:
    """A type for a number in ``[low, high]`` (``unit`` is named in the error)."""
    unit = f" {unit}" if unit else ""

    def parse(text: str) -> float:
        value = _float(text)
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be in [{low:.4g}, {high:.4g}]{unit}, got {text}")
        return value

    return parse


def json_object(text: str) -> dict:
    """A JSON object (e.g. ``gym.make`` options or network constructor arguments)."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"not valid JSON ({exc.msg} at character {exc.pos}): {text!r}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"must be a JSON object ({{...}}), got {text!r}")
    return value
