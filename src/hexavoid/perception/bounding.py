"""The spherical bounding box of the visible points (paper eqs 17-18).

Its input is the farthest pair of the points, found exactly by
:func:`hexavoid.perception.farthest_pair.farthest_pair` (re-exported here).
"""

from __future__ import annotations

import math

import numpy as np

from hexavoid.jit import njit_inline
from hexavoid.perception.farthest_pair import (
    farthest_pair,
    farthest_pair_brute,
    farthest_pair_in,
    farthest_pair_work,
)

__all__ = ["farthest_pair", "farthest_pair_brute", "farthest_pair_in", "farthest_pair_work",
           "bounding_sphere", "ENCLOSE_FARTHEST_PAIR", "ENCLOSE_ALL"]  # fmt: skip

ENCLOSE_FARTHEST_PAIR = 0  # eq 18 as written: radius d/2 about the midpoint
ENCLOSE_ALL = 1  # OPEN-POINTS 19: grow the radius until every visible point is inside


@njit_inline
def bounding_sphere(P: np.ndarray, mode: int, work: tuple) -> tuple[np.ndarray, float]:
    """Centre [m] and radius [m] of the bounding sphere of ``P`` (n >= 1, 3), before d_sm;
    ``work`` is :func:`farthest_pair_work` of at least n points.

    eq 17: centre = (r_o1 + r_o2) / 2;  eq 18: radius = |r_o1 - r_o2| / 2
    (``ENCLOSE_FARTHEST_PAIR``). ``ENCLOSE_ALL`` keeps the centre and grows the radius to reach
    every point (OPEN-POINTS 19).
    """
    i, j, d2 = farthest_pair_in(P, work)
    centre = np.empty(3)
    for a in range(3):  # scalar code: numba compiles an array expression slowly
        centre[a] = 0.5 * (P[i, a] + P[j, a])
    radius = 0.5 * math.sqrt(d2)
    if mode == ENCLOSE_ALL:
        for k in range(P.shape[0]):
            dx, dy, dz = P[k, 0] - centre[0], P[k, 1] - centre[1], P[k, 2] - centre[2]
            radius = max(radius, math.sqrt(dx**2 + dy**2 + dz**2))
    return centre, radius
