"""Euclidean clustering of a LiDAR frame's cloud: the objects of issue 16, compiled.

Two points are connected when their distance is at most the tolerance ``tol_m``
(``dx*dx + dy*dy + dz*dz <= tol_m * tol_m`` in floating point: points exactly ``tol_m`` apart
connect); a cluster is a connected component of that graph, kept when it has at least
``min_points`` points, else its points are noise (label -1).

The search is near linear, without a hash. Every point gets the key of its voxel, a cube of
side ``tol_m`` (a little more, :data:`SIDE_MARGIN`, so that rounding never puts two connected
points two voxels apart; more still where the cloud is over 2^20 voxels across, so that keys
stay exact), numbering the voxels of the cloud's box x-major: a voxel's 13 later neighbours
lie at fixed key offsets. A radix sort (:mod:`hexavoid.perception.radix`, one pass for a box
of up to about 2n voxels) copies the points into ``grouped`` voxel after voxel, by ascending
key. A voxel is *whole* when its points are one component: when its first point, or else the
one nearest its box's centre, connects with every other (nearly every voxel of a LiDAR's
surface), else by all its pairs. A union-find forest (a root: the least node) holds a node per
whole voxel and one per point of the others. Each voxel meets the next of its column and the
three of each of its four later columns, found by sweeping a pointer over the ascending keys
(an offset can also name a voxel across the box's far face: one more candidate, decided by
distances like any other). Two whole voxels of one component pass with one find each; else
the voxels' boxes decide first (rounding is monotone: a pair's computed distance is at least
that of the gap between the boxes and at most that of their span), and two whole voxels stop
at their first connecting pair. Its cost is O(n) for a bounded number of points a voxel.

Everything of the cloud's size lives in a :class:`ClusterWork` made once
(:func:`cluster_work`); :func:`clusters_into` fills it in place and returns the number of
clusters. Clusters are numbered in the order of their first point; ``order`` lists each
cluster's points (ascending index) cluster after cluster, ``grouped`` holds those points, and
cluster ``c`` is ``grouped[starts[c]:starts[c + 1]]``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from hexavoid.jit import njit
from hexavoid.perception.radix import radix_sort

__all__ = ["ClusterWork", "cluster_work", "clusters_into", "SIDE_MARGIN", "NOISE"]

SIDE_MARGIN = 1e-6  # the voxel side is at least tol_m * (1 + SIDE_MARGIN)
NOISE = -1  # the label of a point of a cluster smaller than min_points
_CELLS = float(1 << 20)  # the most voxels across the cloud along an axis (and one more)
_LAST = 1 << 62  # a key after every voxel's
# the (x, y) offsets of a voxel's own column (its next voxel) and of the four later columns
_COLUMNS = np.array([(0, 0), (0, 1), (1, 0), (1, -1), (1, 1)], dtype=np.int64)


class ClusterWork(NamedTuple):
    """The scratch and output arrays of :func:`clusters_into` for clouds of up to n points."""

    key: np.ndarray  # (n,) int64: a point's voxel key (radix sort's keys)
    key2: np.ndarray  # (n,) int64: radix sort's other keys
    at: np.ndarray  # (n,) int64: radix sort's points; then a place's point
    at2: np.ndarray  # (n,) int64: radix sort's other points
    counts: np.ndarray  # (4n,) int64: radix sort's counts; then a root's cluster
    vkey: np.ndarray  # (n + 3,) int64: each voxel's key, ascending, then _LAST three times
    start: np.ndarray  # (n + 1,) int64: a voxel's places; then a cluster's next place
    box: np.ndarray  # (n, 6) float: a voxel's points' least and greatest x, y, z
    whole: np.ndarray  # (n,) bool: a voxel's points are one component (its node: the voxel)
    parent: np.ndarray  # (2n,) int64: the forest over voxels v and points of places k (nv + k)
    size: np.ndarray  # (2n,) int64: a root's number of points
    labels: np.ndarray  # output (n,) int64: a point's cluster, or NOISE
    order: np.ndarray  # output (n,) int64: clustered points, cluster after cluster
    starts: np.ndarray  # output (n + 1,) int64: cluster c is order[starts[c]:starts[c + 1]]
    grouped: np.ndarray  # output (n, 3) float: the points of order [m] (first voxel order)


def cluster_work(n_max: int) -> ClusterWork:
    """The arrays of :func:`clusters_into` for clouds of up to ``n_max`` points (made once)."""
    n = max(1, n_max)
    i64 = np.int64
    return ClusterWork(np.empty(n, i64), np.empty(n, i64), np.empty(n, i64), np.empty(n, i64),
                       np.empty(4 * n, i64), np.empty(n + 3, i64), np.empty(n + 1, i64),
                       np.empty((n, 6)), np.empty(n, np.bool_), np.empty(2 * n, i64),
                       np.empty(2 * n, i64), np.empty(n, i64), np.empty(n, i64),
                       np.empty(n + 1, i64), np.empty((n, 3)))  # fmt: skip


@njit
def _keys(P: np.ndarray, tol_m: float, key: np.ndarray) -> tuple[int, int, int]:
    """Each point's voxel key (module doc); returns the number of keys and the key strides
    of x and y."""
    n = P.shape[0]
    lx, ly, lz = P[0, 0], P[0, 1], P[0, 2]
    hx, hy, hz = lx, ly, lz
    for i in range(1, n):
        x, y, z = P[i, 0], P[i, 1], P[i, 2]
        lx, ly, lz = min(lx, x), min(ly, y), min(lz, z)
        hx, hy, hz = max(hx, x), max(hy, y), max(hz, z)
    side = tol_m * (1.0 + SIDE_MARGIN)
    ext = max(hx - lx, hy - ly, hz - lz)
    if ext > side * _CELLS:
        side = ext / _CELLS
    inv = 1.0 / side
    nx, ny, nz = int((hx - lx) * inv) + 1, int((hy - ly) * inv) + 1, int((hz - lz) * inv) + 1
    for i in range(n):
        key[i] = ((int((P[i, 0] - lx) * inv) * ny + int((P[i, 1] - ly) * inv)) * nz
                  + int((P[i, 2] - lz) * inv))  # fmt: skip
    return nx * ny * nz, ny * nz, nz


@njit
def _voxels(P: np.ndarray, tol2: float, sk: np.ndarray, si: np.ndarray, w: ClusterWork) -> int:
    """Copy the points into ``w.grouped`` in voxel order, find each voxel's places, box and
    in-voxel components; return the number of voxels."""
    n = P.shape[0]
    Q, vs, box = w.grouped, w.start, w.box
    nv = 0
    for k in range(n):
        i = si[k]
        Q[k, 0], Q[k, 1], Q[k, 2] = P[i, 0], P[i, 1], P[i, 2]
        w.at[k] = i
        if k == 0 or sk[k] != sk[k - 1]:
            w.vkey[nv], vs[nv] = sk[k], k
            nv += 1
    w.vkey[nv], w.vkey[nv + 1], w.vkey[nv + 2], vs[nv] = _LAST, _LAST, _LAST, n
    for v in range(nv):
        s, e = vs[v], vs[v + 1]
        lx, ly, lz = Q[s, 0], Q[s, 1], Q[s, 2]
        hx, hy, hz = lx, ly, lz
        star = True
        for k in range(s + 1, e):
            x, y, z = Q[k, 0], Q[k, 1], Q[k, 2]
            lx, ly, lz = min(lx, x), min(ly, y), min(lz, z)
            hx, hy, hz = max(hx, x), max(hy, y), max(hz, z)
            dx, dy, dz = x - Q[s, 0], y - Q[s, 1], z - Q[s, 2]
            star &= dx * dx + dy * dy + dz * dz <= tol2
        box[v, 0], box[v, 1], box[v, 2], box[v, 3], box[v, 4], box[v, 5] = lx, ly, lz, hx, hy, hz
        if not star:
            star = _star(Q, s, e, 0.5 * (lx + hx), 0.5 * (ly + hy), 0.5 * (lz + hz), tol2)
        if not star:
            star = _own_pairs(Q, w.parent, nv, s, e, tol2)
        w.whole[v] = star
    return nv


@njit
def _star(Q: np.ndarray, s: int, e: int, cx: float, cy: float, cz: float, tol2: float) -> bool:
    """Whether the point of ``Q[s:e]`` nearest (cx, cy, cz) connects with every other."""
    c, best = s, np.inf
    for k in range(s, e):
        dx, dy, dz = Q[k, 0] - cx, Q[k, 1] - cy, Q[k, 2] - cz
        d = dx * dx + dy * dy + dz * dz
        if d < best:
            c, best = k, d
    ok = True
    for k in range(s, e):
        dx, dy, dz = Q[k, 0] - Q[c, 0], Q[k, 1] - Q[c, 1], Q[k, 2] - Q[c, 2]
        ok &= dx * dx + dy * dy + dz * dz <= tol2
    return ok


@njit
def _own_pairs(Q: np.ndarray, parent: np.ndarray, nv: int, s: int, e: int, tol2: float) -> bool:
    """Join the points of ``Q[s:e]`` (nodes ``nv + s`` to ``nv + e - 1``) by all their pairs,
    each point's parent its component's root; return whether they are one component."""
    for k in range(nv + s, nv + e):
        parent[k] = k
    joins = 0
    for a in range(s, e):
        for b in range(a + 1, e):
            ra, rb = parent[nv + a], parent[nv + b]
            if ra != rb:
                dx, dy, dz = Q[a, 0] - Q[b, 0], Q[a, 1] - Q[b, 1], Q[a, 2] - Q[b, 2]
                if dx * dx + dy * dy + dz * dz <= tol2:
                    lo, hi = min(ra, rb), max(ra, rb)
                    for k in range(nv + s, nv + e):
                        if parent[k] == hi:
                            parent[k] = lo
                    joins += 1
    return joins == e - s - 1


@njit
def _find(parent: np.ndarray, i: int) -> int:
    while parent[i] != i:  # path halving
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@njit
def _meet_points(Q: np.ndarray, parent: np.ndarray, vs: np.ndarray, whole: np.ndarray,
                 tol2: float, nv: int, v: int, u: int) -> None:  # fmt: skip
    """Join the components of voxels v and u, one of them not whole, by all their pairs."""
    for a in range(vs[v], vs[v + 1]):
        na = v if whole[v] else nv + a
        for b in range(vs[u], vs[u + 1]):
            ra, rb = _find(parent, na), _find(parent, u if whole[u] else nv + b)
            if ra != rb:
                dx, dy, dz = Q[a, 0] - Q[b, 0], Q[a, 1] - Q[b, 1], Q[a, 2] - Q[b, 2]
                if dx * dx + dy * dy + dz * dz <= tol2:
                    parent[max(ra, rb)] = min(ra, rb)


@njit
def _join(tol2: float, w: ClusterWork, nv: int, nyz: int, nz: int) -> None:
    """Meet each voxel with its 13 later neighbours: the next in its column, then the three
    of each later column (``_COLUMNS``), found by sweeps over the ascending keys. Two whole
    voxels already of one component are passed by one find each; else boxes decide first:
    a pair's computed distance is at least that of the gap between its voxels' boxes and at
    most that of their span (rounding is monotone), and two whole voxels stop at their first
    connecting pair."""
    Q, parent, vs, box, whole, vkey = w.grouped, w.parent, w.start, w.box, w.whole, w.vkey
    for v in range(nv):
        parent[v] = v
    for c in range(_COLUMNS.shape[0]):
        off, width = _COLUMNS[c, 0] * nyz + _COLUMNS[c, 1] * nz - 1, 3
        if c == 0:
            off, width = 1, 1
        j = 0
        for v in range(nv):
            t = vkey[v] + off
            while vkey[j] < t:
                j += 1
            for u in range(j, j + width):
                if vkey[u] >= t + width:
                    break
                if not (whole[v] and whole[u]):
                    _meet_points(Q, parent, vs, whole, tol2, nv, v, u)
                    continue
                ra, rb = _find(parent, v), _find(parent, u)
                if ra == rb:
                    continue
                ulx, uly, ulz = box[u, 0], box[u, 1], box[u, 2]
                uhx, uhy, uhz = box[u, 3], box[u, 4], box[u, 5]
                dx = max(ulx - box[v, 3], box[v, 0] - uhx, 0.0)
                dy = max(uly - box[v, 4], box[v, 1] - uhy, 0.0)
                dz = max(ulz - box[v, 5], box[v, 2] - uhz, 0.0)
                if dx * dx + dy * dy + dz * dz > tol2:
                    continue
                dx = max(uhx - box[v, 0], box[v, 3] - ulx)
                dy = max(uhy - box[v, 1], box[v, 4] - uly)
                dz = max(uhz - box[v, 2], box[v, 5] - ulz)
                joined = dx * dx + dy * dy + dz * dz <= tol2
                for a in range(vs[v], vs[v + 1]):
                    if joined:
                        break
                    x, y, z = Q[a, 0], Q[a, 1], Q[a, 2]
                    dx, dy = max(ulx - x, x - uhx, 0.0), max(uly - y, y - uhy, 0.0)
                    dz = max(ulz - z, z - uhz, 0.0)
                    if dx * dx + dy * dy + dz * dz > tol2:
                        continue
                    for b in range(vs[u], vs[u + 1]):
                        dx, dy, dz = x - Q[b, 0], y - Q[b, 1], z - Q[b, 2]
                        if dx * dx + dy * dy + dz * dz <= tol2:
                            joined = True
                            break
                if joined:
                    parent[max(ra, rb)] = min(ra, rb)


@njit
def _label(P: np.ndarray, min_points: int, nv: int, w: ClusterWork) -> int:
    """Number the components of at least ``min_points`` points in the order of their first
    point, label every point and group the clustered ones; return the number of clusters."""
    n = P.shape[0]
    parent, vs, whole, at, size, cluster = w.parent, w.start, w.whole, w.at, w.size, w.counts
    for x in range(nv):  # roots precede their nodes: full compression in one pass
        r = parent[parent[x]]
        parent[x] = r
        if r == x:
            size[x], cluster[x] = 0, NOISE
        if whole[x]:
            size[r] += vs[x + 1] - vs[x]
    for v in range(nv):
        if not whole[v]:
            for x in range(nv + vs[v], nv + vs[v + 1]):
                r = parent[parent[x]]
                parent[x] = r
                if r == x:
                    size[x], cluster[x] = 0, NOISE
                size[r] += 1
    for v in range(nv):
        for k in range(vs[v], vs[v + 1]):
            w.labels[at[k]] = parent[v] if whole[v] else parent[nv + k]
    nc = 0
    fill = vs
    w.starts[0] = 0
    for i in range(n):
        r = w.labels[i]
        if size[r] < min_points:
            w.labels[i] = NOISE
            continue
        if cluster[r] == NOISE:
            cluster[r] = nc
            w.starts[nc + 1] = w.starts[nc] + size[r]
            fill[nc] = w.starts[nc]
            nc += 1
        c = cluster[r]
        w.labels[i] = c
        k = fill[c]
        w.order[k] = i
        w.grouped[k, 0], w.grouped[k, 1], w.grouped[k, 2] = P[i, 0], P[i, 1], P[i, 2]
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
    n_keys, nyz, nz = _keys(P, tol_m, w.key)
    sk, si = radix_sort(w.key, n, n_keys, w.key2, w.at, w.at2, w.counts)
    tol2 = tol_m * tol_m
    nv = _voxels(P, tol2, sk, si, w)
    _join(tol2, w, nv, nyz, nz)
    return _label(P, min_points, nv, w)
