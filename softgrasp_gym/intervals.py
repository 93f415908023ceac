"""The Wilson score interval in closed form, for the parts of the suite that run without SciPy
(dataset checks, grasp-pose evaluation). The leaderboard computes its intervals with SciPy
(``softgrasp_gym.leaderboard.wilson``), as every committed leaderboard result was."""

from __future__ import annotations

import math

Z95 = 1.959963984540054  # two-sided 95 % normal quantile


def wilson(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (``scipy.stats.binomtest``'s
    ``proportion_ci(method="wilson")``, in closed form); ``(nan, nan)`` for ``n = 0``. The
    interval contains the observed rate despite rounding."""
    if n == 0:
        return math.nan, math.nan
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return max(0.0, min(p, centre - half)), min(1.0, max(p, centre + half))
