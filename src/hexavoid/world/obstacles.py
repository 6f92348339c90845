"""Obstacles: a rigid surface point cloud that moves with constant acceleration.

The paper's obstacle "consists of a point cloud that represents its external surface" (Sec 2.3);
its density is not given (OPEN-POINTS 8): the spacing is an option, 0.1 m by default.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

__all__ = ["surface_point_count", "sphere_surface_points", "Obstacle"]


def surface_point_count(radius_m: float, spacing_m: float) -> float:
    """Points of :func:`sphere_surface_points`: ``max(4, round(4 pi R^2 / spacing^2))``, or
    inf when that is past the floats; never raises for positive arguments."""
    try:
        area = 4.0 * math.pi * radius_m**2 / spacing_m**2
    except (OverflowError, ZeroDivisionError):  # a square past or below the floats
        ratio = radius_m / spacing_m
        area = 4.0 * math.pi * ratio * ratio
    return max(4, round(area)) if math.isfinite(area) else math.inf


def sphere_surface_points(radius_m: float, spacing_m: float) -> np.ndarray:
    """Points (n, 3) [m] spread evenly over a sphere's surface, about its centre (a new array).

    A Fibonacci lattice of :func:`surface_point_count` points, so neighbours sit about
    ``spacing_m`` apart. Deterministic: the same arguments give the same cloud.
    """
    return _lattice(radius_m, spacing_m).copy()


@functools.lru_cache(maxsize=4)
def _lattice(radius_m: float, spacing_m: float) -> np.ndarray:
    """The lattice, built once for the runs of one encounter (a campaign flies each encounter
    with every algorithm)."""
    if radius_m <= 0 or spacing_m <= 0:
        raise ValueError(f"radius and spacing must be > 0, got {radius_m!r}, {spacing_m!r}")
    n = surface_point_count(radius_m, spacing_m)
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    rho = np.sqrt(1.0 - z * z)
    lon = math.pi * (3.0 - math.sqrt(5.0)) * i
    return radius_m * np.column_stack((rho * np.cos(lon), rho * np.sin(lon), z))


def _position(r0: np.ndarray, v0: np.ndarray, a: np.ndarray, t_s: float | np.ndarray) -> np.ndarray:
    return r0 + v0 * t_s + 0.5 * a * t_s * t_s


def _velocity(v0: np.ndarray, a: np.ndarray, t_s: float | np.ndarray) -> np.ndarray:
    return v0 + a * t_s


@dataclass(frozen=True)
class Obstacle:
    """A sphere moving as ``r(t) = r0 + v0 t + a t^2 / 2`` in NED [m, m/s, m/s^2]."""

    radius_m: float
    r0_ned: np.ndarray
    v0_ned: np.ndarray
    a_ned: np.ndarray
    surface_body: np.ndarray  # (n, 3) surface points about the centre, fixed orientation

    def position(self, t_s: float | np.ndarray) -> np.ndarray:
        """Centre [m, NED] at ``t_s`` [s]; ``t_s`` of shape (n, 1) gives (n, 3)."""
        return _position(self.r0_ned, self.v0_ned, self.a_ned, t_s)

    def velocity(self, t_s: float | np.ndarray) -> np.ndarray:
        """Velocity [m/s, NED] at ``t_s`` [s]."""
        return _velocity(self.v0_ned, self.a_ned, t_s)

    def position_rows(self, t_s: np.ndarray) -> np.ndarray:
        """:meth:`position` at the times ``t_s`` (n,) as rows x, y, z (3, n): the same
        numbers, in the layout numpy computes twice as fast as (n, 3)."""
        return _position(self.r0_ned[:, None], self.v0_ned[:, None], self.a_ned[:, None], t_s)

    def velocity_rows(self, t_s: np.ndarray) -> np.ndarray:
        """:meth:`velocity` at the times ``t_s`` (n,) as rows x, y, z (3, n)."""
        return _velocity(self.v0_ned[:, None], self.a_ned[:, None], t_s)

    def surface_distance(self, r_ned: np.ndarray, t_s: float) -> float:
        """Distance [m] from ``r_ned`` to the surface, 0 at or inside it (OPEN-POINTS 9)."""
        return max(0.0, float(np.linalg.norm(r_ned - self.position(t_s))) - self.radius_m)
