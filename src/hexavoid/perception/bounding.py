"""The spherical bounding box of the visible points (paper eqs 17-18).

:func:`farthest_pair` is exact (tested equal to brute force) and far below quadratic on real
clouds: a good lower bound from extreme points and two double-normal sweeps, then a grid of
cells whose box-to-box upper bounds rule out almost every pair of cells unseen.
"""

from __future__ import annotations

import math

import numpy as np

from hexavoid.jit import njit

__all__ = ["farthest_pair", "farthest_pair_brute", "bounding_sphere", "ENCLOSE_FARTHEST_PAIR",
           "ENCLOSE_ALL"]

ENCLOSE_FARTHEST_PAIR = 0  # eq 18 as written: radius d/2 about the midpoint
ENCLOSE_ALL = 1  # OPEN-POINTS 19: grow the radius until every visible point is inside

_DIRS = np.array(
    [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [1, -1, 0], [1, 0, 1], [1, 0, -1], [0, 1, 1],
     [0, 1, -1], [1, 1, 1], [1, 1, -1], [1, -1, 1], [1, -1, -1]], dtype=np.float64
)  # fmt: skip


@njit
def _d2(P: np.ndarray, i: int, j: int) -> float:
    a = P[i, 0] - P[j, 0]
    b = P[i, 1] - P[j, 1]
    c = P[i, 2] - P[j, 2]
    return a * a + b * b + c * c


@njit
def farthest_pair_brute(P: np.ndarray) -> tuple[int, int, float]:
    """Indices and squared distance of the farthest pair, by checking every pair."""
    n = P.shape[0]
    bi, bj, best = 0, 0, -1.0
    for i in range(n):
        for j in range(i + 1, n):
            d = _d2(P, i, j)
            if d > best:
                bi, bj, best = i, j, d
    return bi, bj, max(best, 0.0)


@njit
def _farthest_from(P: np.ndarray, i: int) -> int:
    bj, best = i, -1.0
    for j in range(P.shape[0]):
        d = _d2(P, i, j)
        if d > best:
            bj, best = j, d
    return bj


@njit
def farthest_pair(P: np.ndarray) -> tuple[int, int, float]:
    """Exact farthest pair of the points ``P`` (n, 3): indices ``i < j`` and squared distance.

    Same answer as :func:`farthest_pair_brute` (ties may pick another pair of equal length).
    """
    n = P.shape[0]
    if n < 2:
        return 0, 0, 0.0
    if n <= 96:
        return farthest_pair_brute(P)
    # 1. lower bound: extremes along 13 directions, then double-normal sweeps
    ext = np.empty(2 * _DIRS.shape[0], dtype=np.int64)
    for k in range(_DIRS.shape[0]):
        proj = P @ _DIRS[k]
        ext[2 * k] = np.argmin(proj)
        ext[2 * k + 1] = np.argmax(proj)
    bi, bj, best = 0, 0, -1.0
    for a in range(ext.shape[0]):
        for b in range(a + 1, ext.shape[0]):
            d = _d2(P, ext[a], ext[b])
            if d > best:
                bi, bj, best = ext[a], ext[b], d
    for _ in range(2):
        k = _farthest_from(P, bi)
        d = _d2(P, bi, k)
        if d > best:
            bj, best = k, d
        k = _farthest_from(P, bj)
        d = _d2(P, bj, k)
        if d > best:
            bi, best = k, d
    # 2. grid of cells, about n**0.25 per axis (about sqrt(n) occupied cells on a surface)
    g = max(2, int(round(n**0.25)))
    lo = np.empty(3)
    span = np.empty(3)
    for ax in range(3):
        lo[ax] = P[:, ax].min()
        span[ax] = max(P[:, ax].max() - lo[ax], 1e-12)
    cell = np.empty(n, dtype=np.int64)
    for i in range(n):
        c = 0
        for ax in range(3):
            k = min(int((P[i, ax] - lo[ax]) / span[ax] * g), g - 1)
            c = c * g + k
        cell[i] = c
    order = np.argsort(cell, kind="mergesort")
    ids = cell[order]
    # occupied cells: start offsets into `order` and tight boxes
    starts = [0]
    for i in range(1, n):
        if ids[i] != ids[i - 1]:
            starts.append(i)
    starts.append(n)
    m = len(starts) - 1
    bmin = np.full((m, 3), np.inf)
    bmax = np.full((m, 3), -np.inf)
    for c in range(m):
        for t in range(starts[c], starts[c + 1]):
            for ax in range(3):
                v = P[order[t], ax]
                bmin[c, ax] = min(bmin[c, ax], v)
                bmax[c, ax] = max(bmax[c, ax], v)
    # 3. cell pairs whose largest possible distance beats the bound, largest first
    pa = []
    pb = []
    ub = []
    for a in range(m):
        for b in range(a, m):
            s = 0.0
            for ax in range(3):
                e = max(bmax[b, ax] - bmin[a, ax], bmax[a, ax] - bmin[b, ax])
                s += e * e
            if s > best:
                pa.append(a)
                pb.append(b)
                ub.append(s)
    ub_arr = np.array(ub)
    for q in np.argsort(-ub_arr):
        if ub_arr[q] <= best:
            break
        a, b = pa[q], pb[q]
        for s in range(starts[a], starts[a + 1]):
            i = order[s]
            t0 = s + 1 if a == b else starts[b]
            for t in range(t0, starts[b + 1]):
                j = order[t]
                d = _d2(P, i, j)
                if d > best:
                    bi, bj, best = i, j, d
    if bi > bj:
        bi, bj = bj, bi
    return bi, bj, best


@njit
def bounding_sphere(P: np.ndarray, mode: int) -> tuple[np.ndarray, float]:
    """Centre [m] and radius [m] of the bounding sphere of ``P`` (n >= 1, 3), before d_sm.

    eq 17: centre = (r_o1 + r_o2) / 2;  eq 18: radius = |r_o1 - r_o2| / 2 (``ENCLOSE_FARTHEST_PAIR``).
    ``ENCLOSE_ALL`` keeps the centre and grows the radius to reach every point (OPEN-POINTS 19).
    """
    i, j, d2 = farthest_pair(P)
    centre = 0.5 * (P[i] + P[j])
    radius = 0.5 * math.sqrt(d2)
    if mode == ENCLOSE_ALL:
        for k in range(P.shape[0]):
            dx = P[k] - centre
            radius = max(radius, math.sqrt(dx[0] ** 2 + dx[1] ** 2 + dx[2] ** 2))
    return centre, radius
