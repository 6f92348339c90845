"""The previous collision-cone method [37], as Section 3 describes it (OPEN-POINTS 21).

No estimator, no prediction, no pruning: when the UAV's velocity lies inside the cone of the
bounding sphere measured now, aim at the tangent-circle point closest to the velocity.
With the velocity ~0 (hover) it cannot decide and keeps flying to the goal, as the paper says.
"""

from __future__ import annotations

import numpy as np

from hexavoid.guidance.cone import (
    circle_points,
    closest_to_velocity,
    inside_cone,
    minus3,
    norm3,
    tangent_circle,
)
from hexavoid.guidance.options import G_HORIZONTAL, G_INSIDE_GOAL, G_NCAND, G_ZERO_V
from hexavoid.guidance.proposed import AVOID, GOAL
from hexavoid.jit import njit

__all__ = ["baseline_decision", "baseline_over"]


@njit
def baseline_decision(
    r_uav: np.ndarray, v_uav: np.ndarray, centre: np.ndarray, r_s: float, opts: np.ndarray
) -> tuple[int, np.ndarray]:
    """Mode (GOAL or AVOID) and aiming point [m, NED] from the sphere measured this frame."""
    aim = np.zeros(3)
    if norm3(v_uav) < opts[G_ZERO_V] or not inside_cone(r_uav, v_uav, centre, r_s):
        return GOAL, aim
    c, rho, axis, inside = tangent_circle(r_uav, centre, r_s, v_uav)
    if inside and opts[G_INSIDE_GOAL] > 0.5:
        return GOAL, aim
    cands = circle_points(c, rho, axis, int(opts[G_NCAND]), opts[G_HORIZONTAL] > 0.5)
    best = closest_to_velocity(cands, np.ones(cands.shape[0], dtype=np.bool_), r_uav, v_uav)
    return AVOID, cands[best].copy()


@njit
def baseline_over(r_uav: np.ndarray, v_uav: np.ndarray, spheres: np.ndarray, n: int,
                  d_sm: float, opts: np.ndarray) -> tuple[int, np.ndarray, int]:  # fmt: skip
    """Mode, aiming point and the sphere's row (-1: none) from the first ``n`` spheres
    measured this frame (``spheres`` rows [cx, cy, cz, r] [m, NED]), each of r_s = r +
    ``d_sm``: :func:`baseline_decision` on the nearest (least |centre - UAV| - r_s; the
    first of equals) whose cone holds the velocity."""
    best, near = -1, np.inf
    if norm3(v_uav) >= opts[G_ZERO_V]:
        for c in range(n):
            r_s = spheres[c, 3] + d_sm
            centre = spheres[c, 0:3]
            if inside_cone(r_uav, v_uav, centre, r_s):
                d = norm3(minus3(centre, r_uav)) - r_s
                if best < 0 or d < near:
                    best, near = c, d
    if best < 0:
        return GOAL, np.zeros(3), best
    mode, aim = baseline_decision(r_uav, v_uav, spheres[best, 0:3], spheres[best, 3] + d_sm,
                                  opts)  # fmt: skip
    return mode, aim, best
