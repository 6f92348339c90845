"""The measured obstacle of ``robust``: a least-squares sphere through the visible points.

Eq 17's centre, the midpoint of the farthest pair, lies inside the visible cap, so it is
biased toward the UAV by the cap's depth. ``robust`` fits a sphere to the points instead
(an algebraic fit: ``|p|^2 = 2 c.p + k`` with ``k = rho^2 - |c|^2``, linear in ``c`` and
``k``). About the points' mean ``m`` (``q = p - m``, ``sum q = 0``) the normal equations of
that least-squares problem split into

    (sum q q^T) (c - m) = 1/2 sum q |q|^2,        k' = mean |q|^2,    rho^2 = k' + |c - m|^2,

one 3x3 solve. Points exactly on a sphere give its exact centre and radius (up to rounding)
from any 4 points that are not coplanar. Fewer points, or a cap so flat that the 3x3 system
is ill-conditioned (relative determinant below :data:`MIN_RELATIVE_DET`), fall back to the
bounding sphere that encloses every point (:func:`~hexavoid.perception.bounding.bounding_sphere`
with ``ENCLOSE_ALL``).
"""

from __future__ import annotations

import math

import numpy as np

from hexavoid.jit import njit, njit_inline
from hexavoid.perception.bounding import ENCLOSE_ALL, bounding_sphere

__all__ = ["sphere_fit", "fit_sphere", "MIN_RELATIVE_DET", "ENCLOSE_SPHERE_FIT"]

ENCLOSE_SPHERE_FIT = 2  # the perception code of ``robust`` (beside bounding's ENCLOSE_*)
MIN_RELATIVE_DET = 1e-9  # det(S) / (trace(S) / 3)^3 below this: too flat to fit


@njit
def fit_sphere(P: np.ndarray) -> tuple[bool, float, float, float, float]:
    """``(ok, cx, cy, cz, rho)``: the algebraic least-squares sphere of ``P`` (n, 3) [m];
    ``ok`` is False for fewer than 4 points, a degenerate (flat) set, or a non-finite fit."""
    n = P.shape[0]
    if n < 4:
        return False, 0.0, 0.0, 0.0, 0.0
    mx = my = mz = 0.0
    for i in range(n):
        mx += P[i, 0]
        my += P[i, 1]
        mz += P[i, 2]
    mx, my, mz = mx / n, my / n, mz / n
    sxx = sxy = sxz = syy = syz = szz = 0.0
    bx = by = bz = sq = 0.0
    for i in range(n):
        qx, qy, qz = P[i, 0] - mx, P[i, 1] - my, P[i, 2] - mz
        q2 = qx * qx + qy * qy + qz * qz
        sxx += qx * qx
        sxy += qx * qy
        sxz += qx * qz
        syy += qy * qy
        syz += qy * qz
        szz += qz * qz
        bx += qx * q2
        by += qy * q2
        bz += qz * q2
        sq += q2
    bx, by, bz = 0.5 * bx, 0.5 * by, 0.5 * bz
    # the inverse of the symmetric S by its cofactors
    c00 = syy * szz - syz * syz
    c01 = sxz * syz - sxy * szz
    c02 = sxy * syz - sxz * syy
    c11 = sxx * szz - sxz * sxz
    c12 = sxy * sxz - sxx * syz
    c22 = sxx * syy - sxy * sxy
    det = sxx * c00 + sxy * c01 + sxz * c02
    scale = (sxx + syy + szz) / 3.0
    if not (scale > 0.0 and det > MIN_RELATIVE_DET * scale * scale * scale):
        return False, 0.0, 0.0, 0.0, 0.0
    ux = (c00 * bx + c01 * by + c02 * bz) / det
    uy = (c01 * bx + c11 * by + c12 * bz) / det
    uz = (c02 * bx + c12 * by + c22 * bz) / det
    rho2 = sq / n + ux * ux + uy * uy + uz * uz
    if not (rho2 > 0.0 and math.isfinite(rho2)):
        return False, 0.0, 0.0, 0.0, 0.0
    return True, mx + ux, my + uy, mz + uz, math.sqrt(rho2)


@njit_inline
def sphere_fit(P: np.ndarray, work: tuple) -> tuple[np.ndarray, float]:
    """Centre [m, NED] and radius [m] of the sphere fitted to ``P`` (n >= 1, 3), else (see the
    module doc) the bounding sphere enclosing every point; ``work`` as for
    :func:`~hexavoid.perception.bounding.bounding_sphere`."""
    ok, cx, cy, cz, rho = fit_sphere(P)
    if not ok:
        return bounding_sphere(P, ENCLOSE_ALL, work)
    centre = np.empty(3)
    centre[0], centre[1], centre[2] = cx, cy, cz
    return centre, rho
