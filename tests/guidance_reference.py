"""A second, plain-numpy reading of the guidance rules (paper Sections 3 and 5, eqs 23-24),
written from the equations and docs/open-points.md for the guidance tests to compare with.

Nothing here calls hexavoid: the tangent circle comes from the right triangle apex - tangent
point - centre (tangent length L = sqrt(D^2 - r^2), so the circle lies L^2 / D from the apex
with radius L r / D), the prediction from eq 23 as a vector expression. The order of the
candidates is the one guidance/cone.py documents (index 0 the level point to the axis' right,
then turning towards axis x right, i.e. downwards for a level axis), which only matters where
a rule picks "the first".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

DOWN = np.array([0.0, 0.0, 1.0])


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def xhat_of(r: np.ndarray, v: np.ndarray, a: np.ndarray | None = None) -> np.ndarray:
    """Filter state in eq 19 order [x, x_dot, x_ddot, y, ...] from position, velocity, accel."""
    a = np.zeros(3) if a is None else a
    return np.array([r[0], v[0], a[0], r[1], v[1], a[1], r[2], v[2], a[2]], dtype=float)


@dataclass(frozen=True)
class Obstacle:
    """The estimate as eq 23 uses it: position, velocity, acceleration [NED]."""

    r: np.ndarray
    v: np.ndarray
    a: np.ndarray

    def at(self, t: float) -> np.ndarray:  # eq 23
        return self.a * t * t / 2.0 + self.v * t + self.r

    @property
    def xhat(self) -> np.ndarray:
        return xhat_of(self.r, self.v, self.a)


def threat_time(
    r: np.ndarray, v: np.ndarray, obs: Obstacle, r_s: float, horizon: float, step: float
) -> tuple[float, float]:
    """(t_a, margin): the first grid time with |eq 23 - eq 24| < r_s (-1 if none), and the
    smallest | |d| - r_s | over the points scanned, to leave out encounters rounding decides."""
    margin = math.inf
    for j in range(round(horizon / step) + 1):
        t = j * step
        d = float(np.linalg.norm(obs.at(t) - (r + v * t)))
        margin = min(margin, abs(d - r_s))
        if d < r_s:
            return t, margin
    return -1.0, margin


def circle(foot: np.ndarray, rho: float, axis: np.ndarray, n: int) -> np.ndarray:
    """n points of the circle of centre ``foot``, radius ``rho``, square to the unit ``axis``."""
    right = np.cross(axis, -DOWN)  # level and square to the axis: to its right
    if np.linalg.norm(right) < 1e-9:  # a vertical axis: any square direction will do
        right = np.cross(axis, [1.0, 0.0, 0.0])
    right = unit(right)
    other = np.cross(axis, right)
    ang = 2.0 * np.pi * np.arange(n) / n
    return foot + rho * (np.cos(ang)[:, None] * right + np.sin(ang)[:, None] * other)


def tangent_candidates(apex: np.ndarray, centre: np.ndarray, r: float, n: int) -> np.ndarray:
    """The cone from ``apex`` touches the sphere along a circle: n points of it."""
    D = float(np.linalg.norm(centre - apex))
    L = math.sqrt(D * D - r * r)  # tangent length
    u = (centre - apex) / D
    return circle(apex + (L * L / D) * u, L * r / D, u, n)


def closest_to(apex: np.ndarray, v: np.ndarray, cands: np.ndarray, keep: np.ndarray) -> int:
    """Index of the kept candidate at the smallest angle to ``v`` seen from ``apex``; asserts it
    wins by a margin far above rounding (no tie for rounding to break)."""
    d = cands - apex
    cos = d @ v / (np.linalg.norm(d, axis=1) * np.linalg.norm(v))
    cos = np.where(keep, cos, -np.inf)
    order = np.argsort(-cos)
    assert cos[order[0]] - cos[order[1]] > 1e-9, "a near tie: not a built encounter"
    return int(order[0])


def pruned(
    cands: np.ndarray, obs: Obstacle, t_a: float, r_s: float, n_p: int, dt_p: float
) -> tuple[np.ndarray, float]:
    """Which candidates lie inside a predicted sphere at t_a + j dt_p, j = 1..n_p (Figure 4c:
    the trace "starting from t_a"; the cone's own sphere at t_a holds the candidates on its
    surface), and the smallest | |d| - r_s | over those tests."""
    out, margin = np.zeros(len(cands), dtype=bool), math.inf
    for j in range(1, n_p + 1):
        d = np.linalg.norm(cands - obs.at(t_a + j * dt_p), axis=1)
        out |= d < r_s
        margin = min(margin, float(np.min(np.abs(d - r_s))))
    return out, margin
