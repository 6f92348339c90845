"""Collision-cone geometry (paper Section 3, Figure 3): tangent circle and aiming candidates.

The cone from an apex (the UAV) to a sphere touches it along a circle. Aiming-point candidates
are points of that circle. When the apex is inside the sphere there is no cone
(OPEN-POINTS 14); :func:`tangent_circle` then returns the sphere's great circle square to the
line from the apex to the centre, flagged ``inside``.
"""

from __future__ import annotations

import math

import numpy as np

from hexavoid.jit import njit

__all__ = ["tangent_circle", "circle_points", "inside_cone", "closest_to_velocity", "norm3",
           "minus3", "scaled3"]  # fmt: skip


@njit
def norm3(v: np.ndarray) -> float:
    """Euclidean norm of a 3-vector."""
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


@njit
def tangent_circle(
    apex: np.ndarray, centre: np.ndarray, radius: float, fallback_axis: np.ndarray
) -> tuple[np.ndarray, float, np.ndarray, bool]:
    """Centre, radius and unit axis of the tangent circle, and whether the apex is inside.

    Outside (D = |centre - apex| > radius): the circle lies at ``D - radius^2/D`` from the apex
    along the axis, with radius ``radius sqrt(D^2 - radius^2) / D``. ``fallback_axis`` is used
    only when apex and centre coincide.
    """
    d = minus3(centre, apex)
    D = norm3(d)
    if D > 1e-9:
        axis = scaled3(d, 1.0, D)
    else:
        n = norm3(fallback_axis)
        axis = scaled3(fallback_axis, 1.0, n) if n > 1e-9 else np.array([1.0, 0.0, 0.0])
    if D <= radius:
        return centre.copy(), radius, axis, True
    along = D - radius * radius / D
    rho = radius * math.sqrt(D * D - radius * radius) / D
    c = np.empty(3)
    for i in range(3):
        c[i] = apex[i] + along * axis[i]
    return c, rho, axis, False


@njit
def minus3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a - b`` of two 3-vectors (scalar code: numba compiles an array expression slowly)."""
    return np.array([a[0] - b[0], a[1] - b[1], a[2] - b[2]])


@njit
def scaled3(v: np.ndarray, times: float, over: float) -> np.ndarray:
    """``v * times / over`` of a 3-vector, element by element as numpy computes it."""
    return np.array([v[0] * times / over, v[1] * times / over, v[2] * times / over])


@njit
def _cross(a: np.ndarray, b: np.ndarray | tuple) -> tuple[float, float, float]:
    """``a x b`` of two 3-vectors."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit
def circle_points(
    c: np.ndarray, rho: float, axis: np.ndarray, n: int, horizontal: bool
) -> np.ndarray:
    """``n`` points (n, 3) evenly spaced on a circle; ``horizontal`` keeps only the two whose
    offset from ``c`` is level (OPEN-POINTS 20). Index 0 is the level point to the axis' right.
    """
    e1 = np.array(_cross(axis, (0.0, 0.0, -1.0)))  # level, square to the axis
    if norm3(e1) < 1e-9:
        e1 = np.array(_cross(axis, (1.0, 0.0, 0.0)))
    e1 = scaled3(e1, 1.0, norm3(e1))
    e2 = _cross(axis, e1)
    m = 2 if horizontal else n
    out = np.empty((m, 3))
    for k in range(m):
        ang = 2.0 * math.pi * k / m
        cos_a, sin_a = math.cos(ang), math.sin(ang)
        for i in range(3):
            out[k, i] = c[i] + rho * (cos_a * e1[i] + sin_a * e2[i])
    return out


@njit
def inside_cone(apex: np.ndarray, v: np.ndarray, centre: np.ndarray, radius: float) -> bool:
    """True when the ray from ``apex`` along ``v`` meets the sphere's cone (apex inside: True)."""
    d = minus3(centre, apex)
    D = norm3(d)
    if D <= radius:
        return True
    speed = norm3(v)
    if speed == 0.0:
        return False
    cos_angle = (v[0] * d[0] + v[1] * d[1] + v[2] * d[2]) / (speed * D)
    return cos_angle >= math.sqrt(D * D - radius * radius) / D  # angle <= asin(radius / D)


@njit
def closest_to_velocity(
    cands: np.ndarray, keep: np.ndarray, apex: np.ndarray, v: np.ndarray
) -> int:
    """Index of the kept candidate whose direction from the apex is nearest to ``v``
    (Section 3: "the point closest to the velocity vector"); -1 when none is kept."""
    best, best_cos = -1, -2.0
    speed = norm3(v)
    for k in range(cands.shape[0]):
        if keep[k]:
            d = minus3(cands[k], apex)
            c = (d[0] * v[0] + d[1] * v[1] + d[2] * v[2]) / max(norm3(d) * speed, 1e-300)
            if c > best_cos:
                best, best_cos = k, c
    return best
