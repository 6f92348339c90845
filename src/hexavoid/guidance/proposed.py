"""The proposed avoidance decision of paper Section 5 (Figures 4-5), one LiDAR frame at a time.

It sees only what the UAV knows: its own position and velocity, the filter estimate and the
running maximum of r_s. It never sees the true obstacle.
"""

from __future__ import annotations

import math

import numpy as np

from hexavoid.guidance.cone import (
    circle_points,
    closest_to_velocity,
    norm3,
    scaled3,
    tangent_circle,
)
from hexavoid.guidance.options import (
    G_DET_DT,
    G_DET_H,
    G_HORIZONTAL,
    G_INSIDE_ESCAPE,
    G_INSIDE_GOAL,
    G_NCAND,
    G_PRUNE_DT,
    G_PRUNE_H,
    G_PRUNED_GOAL,
    G_ZERO_V,
    G_ZV_FIRST,
)
from hexavoid.jit import njit

__all__ = [
    "predict_obstacle",
    "time_to_threat",
    "most_imminent",
    "proposed_decision",
    "proposed_over",
    "GOAL",
    "AVOID",
]

GOAL, AVOID = 0, 1  # guidance modes


@njit
def predict_obstacle(xhat: np.ndarray, dt: float) -> tuple[float, float, float]:
    """eq 23: r_e = a dt^2 / 2 + v dt + r [m, NED], from the estimate ``xhat`` (eq 19 order)."""
    return (
        0.5 * xhat[2] * dt * dt + xhat[1] * dt + xhat[0],
        0.5 * xhat[5] * dt * dt + xhat[4] * dt + xhat[3],
        0.5 * xhat[8] * dt * dt + xhat[7] * dt + xhat[6],
    )


@njit
def time_to_threat(
    r_uav: np.ndarray, v_uav: np.ndarray, xhat: np.ndarray, r_s: float, horizon: float, step: float
) -> float:
    """t_a: the first Delta t_d on the grid ``0, step, ..., horizon`` at which the predicted
    obstacle (eq 23) comes within r_s of the predicted UAV (eq 24: r + v dt); -1 if none.

    The grid points that the relative motion cannot bring within r_s are not evaluated: the
    offset d(t) = r + v t + a t^2 / 2 changes at most at |v| + |a| t, so from a point at
    distance |d| the gap |d| - r_s stays open for a time :func:`_open_steps` bounds (with a
    margin far above rounding), and the first point found is the scan's, step by step."""
    n = int(round(horizon / step))
    vx, vy, vz = xhat[1] - v_uav[0], xhat[4] - v_uav[1], xhat[7] - v_uav[2]
    v_rel = math.sqrt(vx * vx + vy * vy + vz * vz) * (1.0 + 1e-9)
    a_rel = math.sqrt(xhat[2] ** 2 + xhat[5] ** 2 + xhat[8] ** 2) * (1.0 + 1e-9)
    j = 0
    while j <= n:
        dt = j * step
        o = predict_obstacle(xhat, dt)
        d2 = 0.0
        for k in range(3):
            e = o[k] - (r_uav[k] + v_uav[k] * dt)
            d2 += e * e
        if d2 < r_s * r_s:
            return dt
        d = math.sqrt(d2)
        j += 1 + _open_steps(d - r_s - 1e-9 * (d + r_s), v_rel + a_rel * dt, a_rel, step, n)
    return -1.0


@njit
def _open_steps(gap: float, speed: float, accel: float, step: float, most: int) -> int:
    """How many grid steps after now a gap closing at most at ``speed + accel s`` (``s`` the
    time from now) certainly stays open: s < the root of ``accel s^2 + speed s = gap``."""
    if not gap > 0.0:
        return 0
    if accel > 0.0:
        s = 2.0 * gap / (speed + math.sqrt(speed * speed + 4.0 * accel * gap))
    elif speed > 0.0:
        s = gap / speed
    else:
        return most  # nothing moves: what is not within r_s now never is
    return int(min(s * (1.0 - 1e-9) / step, float(most)))


@njit
def _any(flags: np.ndarray) -> bool:
    for f in flags:
        if f:
            return True
    return False


@njit
def _first_best(keep: np.ndarray, score: np.ndarray) -> int:
    """Index of the kept entry of highest ``score``, the first of equals; 0 when none is kept."""
    best, top = 0, -np.inf
    for k in range(keep.shape[0]):
        if keep[k] and score[k] > top:
            best, top = k, score[k]
    return best


@njit
def most_imminent(r_uav: np.ndarray, v_uav: np.ndarray, X: np.ndarray, RS: np.ndarray,
                  use: np.ndarray, horizon: float, step: float) -> tuple[int, float]:  # fmt: skip
    """The threat ranking of issue 16: the track of ``X`` (K, 9) among those ``use`` marks
    whose predicted violation of its r_s (``RS`` (K,)) comes first (:func:`time_to_threat`;
    of equal times the first), and that t_a [s]; ``(-1, -1.0)`` when none threatens."""
    best, t_best = -1, -1.0
    for k in range(X.shape[0]):
        if use[k]:
            t = time_to_threat(r_uav, v_uav, X[k], RS[k], horizon, step)
            if t >= 0.0 and (best < 0 or t < t_best):
                best, t_best = k, t
    return best, t_best


@njit
def proposed_decision(
    r_uav: np.ndarray, v_uav: np.ndarray, xhat: np.ndarray, r_s: float, opts: np.ndarray
) -> tuple[int, np.ndarray, float]:
    """Mode (GOAL or AVOID), aiming point [m, NED] and t_a [s] (-1 when no threat), against
    one track (:func:`proposed_over` with it alone)."""
    X = np.empty((1, 9))
    for i in range(9):
        X[0, i] = xhat[i]
    mode, aim, t_a, _ = proposed_over(r_uav, v_uav, X, np.array([r_s]),
                                      np.ones(1, dtype=np.bool_), opts)  # fmt: skip
    return mode, aim, t_a


@njit
def proposed_over(
    r_uav: np.ndarray, v_uav: np.ndarray, X: np.ndarray, RS: np.ndarray, use: np.ndarray,
    opts: np.ndarray,
) -> tuple[int, np.ndarray, float, int]:  # fmt: skip
    """Mode (GOAL or AVOID), aiming point [m, NED], t_a [s] (-1 when no threat) and the
    threat's row (-1: none) against the tracks ``X`` (K, 9) that ``use`` marks, of radii
    ``RS`` (K,) [m]: the cone of the most imminent threat (:func:`most_imminent`), its
    aiming points pruned against every such track's predicted spheres (the threat's over
    (t_a, t_a + Delta t_p], any other's over [t_a, t_a + Delta t_p])."""
    aim = np.zeros(3)
    threat, t_a = most_imminent(r_uav, v_uav, X, RS, use, opts[G_DET_H], opts[G_DET_DT])
    if threat < 0:
        return GOAL, aim, t_a, threat
    xhat, r_s = X[threat], RS[threat]
    # the cone from the UAV now (t_0) to the predicted sphere at t_a (Figure 4c)
    c_a = np.array(predict_obstacle(xhat, t_a))
    v_obs = np.array([xhat[1], xhat[4], xhat[7]])
    away = scaled3(v_obs, -1.0, 1.0)  # -v_obs
    c, rho, axis, inside = tangent_circle(r_uav, c_a, r_s, away)
    if inside and opts[G_INSIDE_GOAL] > 0.5:
        return GOAL, aim, t_a, threat
    speed_obs = norm3(v_obs)
    if inside and opts[G_INSIDE_ESCAPE] > 0.5 and speed_obs > 1e-9:
        # OPEN-POINTS 14, ours: circle of radius r_s about the predicted track's point nearest
        # the UAV, square to the track: sideways out of the obstacle's path
        along = 0.0
        for i in range(3):
            axis[i] = v_obs[i] / speed_obs
            along += (r_uav[i] - c_a[i]) * axis[i]
        for i in range(3):
            c[i] = c_a[i] + along * axis[i]
        rho = r_s
    cands = circle_points(c, rho, axis, int(opts[G_NCAND]), opts[G_HORIZONTAL] > 0.5)
    # pruning: drop candidates inside any predicted sphere over (t_a, t_a + Delta t_p]
    n_p = int(round(opts[G_PRUNE_H] / opts[G_PRUNE_DT]))
    m = cands.shape[0]
    keep = np.ones(m, dtype=np.bool_)
    clearance = np.empty(m)  # min distance to the predicted tracks, for OPEN-POINTS 15
    for k in range(m):
        clearance[k] = np.inf
    for i in range(X.shape[0]):
        if not use[i]:
            continue
        first = 1 if i == threat else 0  # the threat's cone touches its sphere at t_a
        for j in range(n_p + 1):
            o = predict_obstacle(X[i], t_a + j * opts[G_PRUNE_DT])
            for k in range(m):
                d = math.sqrt(
                    (cands[k, 0] - o[0]) ** 2 + (cands[k, 1] - o[1]) ** 2
                    + (cands[k, 2] - o[2]) ** 2
                )  # fmt: skip
                clearance[k] = min(clearance[k], d)
                if j >= first and d < RS[i]:
                    keep[k] = False
    if not _any(keep):
        if opts[G_PRUNED_GOAL] > 0.5:  # OPEN-POINTS 16
            return GOAL, aim, t_a, threat
        for k in range(m):
            keep[k] = True
    speed = norm3(v_uav)
    if speed >= opts[G_ZERO_V]:
        best = closest_to_velocity(cands, keep, r_uav, v_uav)
    elif opts[G_ZV_FIRST] > 0.5:  # OPEN-POINTS 15: the first kept candidate
        best = _first_best(keep, np.zeros(m))
    else:  # OPEN-POINTS 15: the kept candidate farthest from the predicted track
        best = _first_best(keep, clearance)
    return AVOID, cands[best].copy(), t_a, threat
