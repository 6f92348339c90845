"""The LiDAR of paper eq 16: a rectangular pyramid along +x_body (OPEN-POINTS 10).

A point is returned when, in the body frame, ``0 < x_b <= d_a``, ``|y_b| <= x_b tan(H/2)`` and
``|z_b| <= x_b tan(V/2)``: range measured along the boresight, no occlusion.
"""

from __future__ import annotations

import math

import numpy as np

from hexavoid.frames import body_from_ned, dcm
from hexavoid.jit import njit
from hexavoid.params import LidarParams

__all__ = ["pack_lidar", "visible_points", "visible_points_of", "visible_points_into",
           "xyz_rows", "could_see_sphere"]  # fmt: skip

L_RANGE, L_TAN_H, L_TAN_V = 0, 1, 2


def pack_lidar(lp: LidarParams) -> np.ndarray:
    """Flat float array [range, tan(H/2), tan(V/2)]."""
    return np.array(
        [
            lp.range_m,
            math.tan(math.radians(lp.hfov_deg) / 2),
            math.tan(math.radians(lp.vfov_deg) / 2),
        ]
    )


@njit
def xyz_rows(cloud: np.ndarray) -> np.ndarray:
    """A cloud (n, 3) as the rows x, y, z (3, n) that :func:`visible_points_into` takes."""
    return np.ascontiguousarray(cloud.T)


@njit
def visible_points(points_ned: np.ndarray, x_uav: np.ndarray, lid: np.ndarray) -> np.ndarray:
    """The rows of ``points_ned`` (n, 3) inside the FoV pyramid of the UAV in state ``x_uav``."""
    return visible_points_of(points_ned, np.zeros(3), x_uav, lid)


@njit
def visible_points_of(
    cloud: np.ndarray, origin_ned: np.ndarray, x_uav: np.ndarray, lid: np.ndarray
) -> np.ndarray:
    """The points ``cloud + origin_ned`` [m, NED] inside the FoV pyramid (a new array)."""
    out, inside = np.empty(cloud.shape), np.empty(cloud.shape[0], dtype=np.bool_)
    return out[: visible_points_into(xyz_rows(cloud), origin_ned, x_uav, lid, out, inside)]


@njit
def visible_points_into(
    xyz: np.ndarray, origin_ned: np.ndarray, x_uav: np.ndarray, lid: np.ndarray,
    out: np.ndarray, inside: np.ndarray,
) -> int:  # fmt: skip
    """Write the points ``xyz + origin_ned`` [m, NED] inside the FoV pyramid to the first rows
    of ``out`` (n, 3), in order; returns their number. ``xyz`` (3, n) holds a cloud's x, y
    and z as rows (an obstacle's surface about its centre, and ``origin_ned`` the centre),
    so that the test of every point, a first pass into the booleans ``inside`` (n,), runs on
    SIMD lanes."""
    c = dcm(x_uav[6], x_uav[7], x_uav[8])
    rng, tan_h, tan_v = lid[L_RANGE], lid[L_TAN_H], lid[L_TAN_V]
    ox, oy, oz = origin_ned[0] - x_uav[0], origin_ned[1] - x_uav[1], origin_ned[2] - x_uav[2]
    X, Y, Z = xyz[0], xyz[1], xyz[2]
    for i in range(X.shape[0]):
        xb, yb, zb = body_from_ned(c, X[i] + ox, Y[i] + oy, Z[i] + oz)
        inside[i] = (xb > 0.0) & (xb <= rng) & (abs(yb) <= xb * tan_h) & (abs(zb) <= xb * tan_v)
    count = 0
    for i in range(X.shape[0]):
        if inside[i]:
            out[count, 0] = X[i] + origin_ned[0]
            out[count, 1] = Y[i] + origin_ned[1]
            out[count, 2] = Z[i] + origin_ned[2]
            count += 1
    return count


@njit
def could_see_sphere(c_ned: np.ndarray, radius: float, x_uav: np.ndarray, lid: np.ndarray) -> bool:
    """False only when no point of a sphere can be returned: it lies wholly beyond ``d_a``
    along the boresight, wholly behind the sensor, or wholly outside one of the pyramid's four
    side planes ``|y_b| = x_b tan(H/2)``, ``|z_b| = x_b tan(V/2)``. Exact-safe: the radius
    is taken a little larger than it is, far above rounding."""
    c = dcm(x_uav[6], x_uav[7], x_uav[8])
    dx, dy, dz = c_ned[0] - x_uav[0], c_ned[1] - x_uav[1], c_ned[2] - x_uav[2]
    xb, yb, zb = body_from_ned(c, dx, dy, dz)
    r = radius * (1.0 + 1e-9) + 1e-9
    if xb - r > lid[L_RANGE] or xb + r <= 0.0:
        return False
    for side, tan_half in ((yb, lid[L_TAN_H]), (zb, lid[L_TAN_V])):
        if abs(side) - tan_half * xb > r * math.sqrt(1.0 + tan_half * tan_half):
            return False  # the centre is farther than r outside that side plane
    return True
