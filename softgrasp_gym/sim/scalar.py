"""numpy's results on one number or one small vector, without numpy's per-call cost.

An env step makes dozens of ``np.clip`` calls on scalars and ``np.linalg.norm`` calls on
3-vectors, each a few microseconds of dispatch around one arithmetic operation. These helpers
return bit-identical values (same operations, same order, same rounding), so swapping them in
changes no trajectory.
"""

from __future__ import annotations

import math

import numpy as np


def clip(x: float, lo: float, hi: float) -> float:
    """``np.clip(x, lo, hi)`` of a float: numpy's rule, ties and signed zeros included (a bound
    replaces ``x`` only when ``x`` lies strictly beyond it, so ``clip(-0.0, 0.0, 1.0)`` is
    ``-0.0``; NaN stays NaN)."""
    if x < lo:
        return lo
    if x > hi:
        return hi
    return x


def norm(v: np.ndarray) -> float:
    """``float(np.linalg.norm(v))`` of a 1-D float array: numpy computes ``sqrt(v.dot(v))``."""
    return math.sqrt(v.dot(v))
