"""Obstacles: a rigid surface point cloud that moves with constant acceleration.

The paper's obstacle "consists of a point cloud that represents its external surface" (Sec 2.3);
its density is not given (OPEN-POINTS 8): the spacing is an option, 0.1 m by default.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from hexavoid.jit import njit

__all__ = ["sphere_surface_points", "Obstacle", "motion_ned"]


def sphere_surface_points(radius_m: float, spacing_m: float) -> np.ndarray:
    """Points (n, 3) [m] spread evenly over a sphere's surface, about its centre (a new array).

    A Fibonacci lattice with ``n = round(4 pi R^2 / spacing^2)`` points, so neighbours sit
    about ``spacing_m`` apart. Deterministic: the same arguments give the same cloud.
    """
    return _lattice(radius_m, spacing_m).copy()


@functools.lru_cache(maxsize=4)
def _lattice(radius_m: float, spacing_m: float) -> np.ndarray:
    """The lattice, built once for the runs of one encounter (a campaign flies each encounter
    with every algorithm)."""
    if radius_m <= 0 or spacing_m <= 0:
        raise ValueError(f"radius and spacing must be > 0, got {radius_m!r}, {spacing_m!r}")
    n = max(4, round(4.0 * math.pi * radius_m**2 / spacing_m**2))
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    rho = np.sqrt(1.0 - z * z)
    lon = math.pi * (3.0 - math.sqrt(5.0)) * i
    return radius_m * np.column_stack((rho * np.cos(lon), rho * np.sin(lon), z))


@njit
def motion_ned(r0: np.ndarray, v0: np.ndarray, a: np.ndarray, t_s: float) -> tuple[float, ...]:
    """Centre ``r0 + v0 t + a t^2 / 2`` and velocity ``v0 + a t`` [m, m/s, NED] at ``t_s`` [s]
    of a point moving with constant acceleration: (x, y, z, vx, vy, vz)."""
    return (
        r0[0] + v0[0] * t_s + 0.5 * a[0] * t_s * t_s,
        r0[1] + v0[1] * t_s + 0.5 * a[1] * t_s * t_s,
        r0[2] + v0[2] * t_s + 0.5 * a[2] * t_s * t_s,
        v0[0] + a[0] * t_s, v0[1] + a[1] * t_s, v0[2] + a[2] * t_s,
    )  # fmt: skip


@njit
def _motions_ned(r0: np.ndarray, v0: np.ndarray, a: np.ndarray, t_s: np.ndarray) -> np.ndarray:
    out = np.empty((t_s.shape[0], 6))
    for k in range(t_s.shape[0]):
        m = motion_ned(r0, v0, a, t_s[k])
        for i in range(6):
            out[k, i] = m[i]
    return out


@dataclass(frozen=True)
class Obstacle:
    """A sphere moving as ``r(t) = r0 + v0 t + a t^2 / 2`` in NED [m, m/s, m/s^2]."""

    radius_m: float
    r0_ned: np.ndarray
    v0_ned: np.ndarray
    a_ned: np.ndarray
    surface_body: np.ndarray  # (n, 3) surface points about the centre, fixed orientation

    def motion(self, t_s: np.ndarray) -> np.ndarray:
        """Centre and velocity [m, m/s, NED] at the times ``t_s`` (n,) [s], as rows
        (x, y, z, vx, vy, vz) (:func:`motion_ned`)."""
        return _motions_ned(self.r0_ned, self.v0_ned, self.a_ned, t_s)

    def surface_distance(self, r_ned: np.ndarray, t_s: float) -> float:
        """Distance [m] from ``r_ned`` to the surface, 0 at or inside it (OPEN-POINTS 9)."""
        centre = self.motion(np.array([t_s]))[0, 0:3]
        return max(0.0, float(np.linalg.norm(r_ned - centre)) - self.radius_m)
