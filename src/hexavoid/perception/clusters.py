"""Euclidean clustering of a LiDAR frame's cloud: the objects of issue 16, compiled.

Two points are connected when their distance is at most the tolerance ``tol_m``
(``dx*dx + dy*dy + dz*dz <= tol_m * tol_m`` in floating point: points exactly ``tol_m`` apart
connect); a cluster is a connected component of that graph, kept when it has at least
``min_points`` points, else its points are noise (label -1).

The search is near linear: every point goes into a voxel of side ``tol_m`` (a little more,
:data:`SIDE_MARGIN`, so that rounding of the voxel coordinates never puts two connected points
two voxels apart: exact for a cloud less than about 4e9 voxels across), voxels are found by an
open-addressing hash of their integer coordinates, and a union-find forest joins the points of
a voxel with those of itself and its 26 neighbours (13 offsets, each pair of voxels once),
checking a distance only between points not yet in one component. Its cost is O(n) for a
bounded number of points a voxel, as a LiDAR's surface returns are.

Everything of the cloud's size lives in a :class:`ClusterWork` made once
(:func:`cluster_work`); :func:`clusters_into` fills it in place and returns the number of
clusters. Clusters are numbered in the order of their first point; ``order`` lists each
cluster's points (ascending index) cluster after cluster, ``grouped`` holds those points, and
cluster ``c`` is ``grouped[starts[c]:starts[c + 1]]``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from hexavoid.jit import njit

__all__ = ["ClusterWork", "cluster_work", "clusters_into", "SIDE_MARGIN", "NOISE"]

SIDE_MARGIN = 1e-6  # the voxel side is tol_m * (1 + SIDE_MARGIN)
NOISE = -1  # the label of a point of a cluster smaller than min_points
_EMPTY = -1
_AXIS = (1 << 21) - 1
# the 13 voxel offsets after (0, 0, 0) in lexicographic order (each neighbouring pair once),
# faces first, then edges, then corners: most pairs of a surface's voxels are joined through
# their faces before their corners are met, and then cost one find each
_HALF = np.array(sorted(((a, b, c) for a in (-1, 0, 1) for b in (-1, 0, 1) for c in (-1, 0, 1)
                         if (a, b, c) > (0, 0, 0)), key=lambda o: (sum(map(abs, o)), o)),
                 dtype=np.int64)  # fmt: skip


class ClusterWork(NamedTuple):
    """The scratch and output arrays of :func:`clusters_into` for clouds of up to n points."""

    voxel_key: np.ndarray  # (n,) int64: a voxel's packed coordinates; then component sizes
    voxel_of: np.ndarray  # (n,) int64: a point's voxel; then its place in voxel order
    voxel_start: np.ndarray  # (n + 1,) int64: a voxel's range in voxel order
    table: np.ndarray  # (2^k >= 2n, 2) int64: hash rows [key, voxel] or -1; then clusters
    parent: np.ndarray  # (n,) int64: the union-find forest over places (a root: the least)
    whole: np.ndarray  # (n,) bool: a voxel's points are one component after its own pairs
    labels: np.ndarray  # output (n,) int64: a point's cluster, or NOISE
    order: np.ndarray  # output (n,) int64: clustered points, cluster after cluster
    starts: np.ndarray  # output (n + 1,) int64: cluster c is order[starts[c]:starts[c + 1]]
    grouped: np.ndarray  # output (n, 3) float: the points of order [m] (first voxel order)


def cluster_work(n_max: int) -> ClusterWork:
    """The arrays of :func:`clusters_into` for clouds of up to ``n_max`` points (made once)."""
    n = max(1, n_max)
    size = 1 << (2 * n - 1).bit_length()
    i64 = np.int64
    return ClusterWork(np.empty(n, i64), np.empty(n, i64), np.empty(n + 1, i64),
                       np.empty((size, 2), i64), np.empty(n, i64), np.empty(n, np.bool_),
                       np.empty(n, i64), np.empty(n, i64), np.empty(n + 1, i64),
                       np.empty((n, 3)))  # fmt: skip


@njit
def _key(kx: int, ky: int, kz: int) -> int:
    """A voxel's coordinates packed in 21 bits each: coordinates 2^21 apart share a key,
    which only adds candidate pairs (every pair is checked by its distance)."""
    return ((kx & _AXIS) << 42) | ((ky & _AXIS) << 21) | (kz & _AXIS)


@njit
def _lookup(table: np.ndarray, mask: int, key: int) -> int:
    """The slot of ``key`` in the open-addressing ``table`` (rows [key, voxel]), or of the
    empty row where it would go."""
    s = (((key >> 42) * 73856093) ^ (((key >> 21) & _AXIS) * 19349663)
         ^ ((key & _AXIS) * 83492791)) & mask  # fmt: skip
    while table[s, 0] != key and table[s, 1] != _EMPTY:
        s = (s + 1) & mask
    return s


@njit
def _find(parent: np.ndarray, i: int) -> int:
    while parent[i] != i:  # path halving
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@njit
def _link(Q: np.ndarray, parent: np.ndarray, p: int, q: int, tol2: float) -> None:
    """Join the components of points p and q when they are not joined and p, q connect."""
    rp, rq = _find(parent, p), _find(parent, q)
    if rp == rq:
        return
    dx, dy, dz = Q[p, 0] - Q[q, 0], Q[p, 1] - Q[q, 1], Q[p, 2] - Q[q, 2]
    if dx * dx + dy * dy + dz * dz <= tol2:
        parent[max(rp, rq)] = min(rp, rq)


@njit
def _voxelise(P: np.ndarray, side: float, w: ClusterWork, mask: int) -> int:
    """Put each point into its voxel (coordinates from the cloud's least corner), copy the
    points into ``w.grouped`` voxel after voxel (``w.voxel_of`` then holds a point's place
    there) and return the number of voxels."""
    n = P.shape[0]
    lo = np.empty(3)
    for a in range(3):
        lo[a] = P[0, a]
    for i in range(1, n):
        for a in range(3):
            lo[a] = min(lo[a], P[i, a])
    for s in range(mask + 1):
        w.table[s, 0], w.table[s, 1] = _EMPTY, _EMPTY
    nv = 0
    for i in range(n):
        key = _key(int(math.floor((P[i, 0] - lo[0]) / side)),
                   int(math.floor((P[i, 1] - lo[1]) / side)),
                   int(math.floor((P[i, 2] - lo[2]) / side)))  # fmt: skip
        s = _lookup(w.table, mask, key)
        if w.table[s, 1] == _EMPTY:
            w.table[s, 0], w.table[s, 1] = key, nv
            w.voxel_key[nv] = key
            nv += 1
        w.voxel_of[i] = w.table[s, 1]
    vs = w.voxel_start
    for v in range(nv + 1):
        vs[v] = 0
    for i in range(n):
        vs[w.voxel_of[i] + 1] += 1
    for v in range(nv):
        vs[v + 1] += vs[v]
    for i in range(n):  # vs[v] runs ahead while filling, then is shifted back
        v = w.voxel_of[i]
        k = vs[v]
        w.voxel_of[i] = k
        for a in range(3):
            w.grouped[k, a] = P[i, a]
        vs[v] = k + 1
    for v in range(nv, 0, -1):
        vs[v] = vs[v - 1]
    vs[0] = 0
    return nv


@njit
def _joined(Q: np.ndarray, tol2: float, parent: np.ndarray, s: int, e: int, t: int,
            u: int) -> None:  # fmt: skip
    """Join the components of the points ``Q[s:e]`` and ``Q[t:u]`` (each set within one
    component) at the first pair that connects, if one does."""
    for p in range(s, e):
        for q in range(t, u):
            dx, dy, dz = Q[p, 0] - Q[q, 0], Q[p, 1] - Q[q, 1], Q[p, 2] - Q[q, 2]
            if dx * dx + dy * dy + dz * dz <= tol2:
                rp, rq = _find(parent, p), _find(parent, q)
                parent[max(rp, rq)] = min(rp, rq)
                return


@njit
def _join(tol2: float, w: ClusterWork, mask: int, nv: int) -> None:
    """Union-find over the points of each voxel (in ``w.grouped``) against itself, then
    against its 13 later neighbours, one offset at a time (in ``_HALF``'s order). A voxel
    whose points are one component after the first pass (``whole``) meets a whole neighbour
    by one find each, and by a distance search only when their components differ."""
    Q, parent, vs, whole = w.grouped, w.parent, w.voxel_start, w.whole
    for k in range(vs[nv]):
        parent[k] = k
    for v in range(nv):
        s, e = vs[v], vs[v + 1]
        for a in range(s, e):
            for b in range(a + 1, e):
                _link(Q, parent, a, b, tol2)
        r = _find(parent, s)
        whole[v] = True
        for a in range(s + 1, e):
            if _find(parent, a) != r:
                whole[v] = False
                break
    for o in range(_HALF.shape[0]):
        for v in range(nv):
            s, e = vs[v], vs[v + 1]
            key = w.voxel_key[v]
            u = w.table[_lookup(w.table, mask, _key((key >> 42) + _HALF[o, 0],
                                                    ((key >> 21) & _AXIS) + _HALF[o, 1],
                                                    (key & _AXIS) + _HALF[o, 2])), 1]  # fmt: skip
            if u == _EMPTY:
                continue
            if whole[v] and whole[u]:
                if _find(parent, s) != _find(parent, vs[u]):
                    _joined(Q, tol2, parent, s, e, vs[u], vs[u + 1])
                continue
            for a in range(s, e):
                for b in range(vs[u], vs[u + 1]):
                    _link(Q, parent, a, b, tol2)


@njit
def _label(P: np.ndarray, min_points: int, w: ClusterWork) -> int:
    """Number the components of at least ``min_points`` points in the order of their first
    point, label every point and group the clustered ones; return the number of clusters."""
    n = P.shape[0]
    place, parent = w.voxel_of, w.parent
    size, cluster_of, fill = w.voxel_key, w.table[:, 0], w.voxel_start  # free now
    for k in range(n):  # roots precede their points: full compression in one pass
        parent[k] = parent[parent[k]]
        size[k], cluster_of[k] = 0, NOISE
    for k in range(n):
        size[parent[k]] += 1
    nc = 0
    w.starts[0] = 0
    for i in range(n):
        r = parent[place[i]]
        if size[r] >= min_points and cluster_of[r] == NOISE:
            cluster_of[r] = nc
            w.starts[nc + 1] = w.starts[nc] + size[r]
            fill[nc] = w.starts[nc]
            nc += 1
    for i in range(n):
        c = cluster_of[parent[place[i]]]
        w.labels[i] = c
        if c != NOISE:
            k = fill[c]
            w.order[k] = i
            for a in range(3):
                w.grouped[k, a] = P[i, a]
            fill[c] = k + 1
    return nc


@njit
def clusters_into(P: np.ndarray, tol_m: float, min_points: int, w: ClusterWork) -> int:
    """Cluster the finite points ``P`` (n, 3) [m] (n up to the size of ``w``, from
    :func:`cluster_work`) with the tolerance ``tol_m`` > 0 [m] and the least cluster size
    ``min_points``; fill ``w.labels[:n]``, ``w.order``, ``w.starts`` and ``w.grouped`` (module
    doc) and return the number of clusters."""
    n = P.shape[0]
    w.starts[0] = 0
    if n == 0:
        return 0
    mask = 1
    while mask < 2 * n:
        mask *= 2
    mask -= 1
    nv = _voxelise(P, tol_m * (1.0 + SIDE_MARGIN), w, mask)
    _join(tol_m * tol_m, w, mask, nv)
    return _label(P, min_points, w)
