"""Interval estimates for the studies' counts."""

from __future__ import annotations

import math

__all__ = ["Z95", "wilson_interval"]

#: the standard normal quantile of 0.975: two-sided 95%
Z95 = 1.959963984540054


def wilson_interval(successes: int, trials: int, *, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion ``successes / trials``.

    Chosen over the normal (Wald) interval because the studies' rates sit at or near 0
    (pcpg's 0/500), where Wald gives the empty interval [0, 0]; Wilson's stays inside
    [0, 1] and has close to nominal coverage for small counts. 0/500 gives
    [0, 0.0076]."""
    if trials < 1 or not 0 <= successes <= trials:
        raise ValueError(f"A proportion needs 0 <= successes <= trials and trials >= 1; "
                         f"got {successes}/{trials}.")
    p = successes / trials
    z2 = z * z
    denom = 1.0 + z2 / trials
    centre = (p + z2 / (2.0 * trials)) / denom
    half = z * math.sqrt(p * (1.0 - p) / trials + z2 / (4.0 * trials * trials)) / denom
    # at 0 and at trials the bound is exact: the rounding of centre - half is not
    lo = 0.0 if successes == 0 else max(0.0, centre - half)
    hi = 1.0 if successes == trials else min(1.0, centre + half)
    return lo, hi
