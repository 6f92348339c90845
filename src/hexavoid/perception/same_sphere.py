"""Clusters that lie on one sphere are one obstacle (issue 16).

The LiDAR has no occlusion (OPEN-POINTS 10): where the field-of-view pyramid pierces a sphere
wider than its cross-section, it returns a front and a back patch of that sphere, whose gap is
up to a diameter, so :func:`~hexavoid.perception.clusters.clusters_into` makes two clusters of
one obstacle. The obstacles are spheres, so two clusters are joined when the algebraic sphere
fitted to both together (:func:`~hexavoid.perception.sphere_fit.fit_sphere`) passes within
``tol_m`` of every one of their points. Two different spheres' points do not (unless the
spheres coincide), and neither do a sphere's and a plane's.

At least one of the two clusters must fit a sphere of its own, and the joint sphere must
agree (centre and radius within ``tol_m``) with each one that does: a cluster too small or
flat to fit (fewer than 4 points, or a sliver) may join a sphere another cluster shows, but
two such clusters are no evidence of one sphere, since with so little curvature seen a sphere
can pass within ``tol_m`` of almost any two patches. Clusters are visited in order; a cluster
joins the first earlier group it lies on a sphere with (the group's own sphere: its first
cluster's), and a group is tested as a whole. Afterwards the clusters are numbered again by
their first point, and each one's points listed in ascending order, as ``clusters_into``
leaves them: a sphere whose two patches are joined is the one cloud of before, point for
point.
"""

from __future__ import annotations

import math

import numpy as np

from hexavoid.jit import njit
from hexavoid.perception.clusters import NOISE, ClusterWork
from hexavoid.perception.sphere_fit import fit_sphere

__all__ = ["join_same_spheres"]


@njit
def _within(Q: np.ndarray, cx: float, cy: float, cz: float, rho: float, tol_m: float) -> bool:
    """Every point of ``Q`` within ``tol_m`` of the sphere (c, rho)."""
    for i in range(Q.shape[0]):
        dx, dy, dz = Q[i, 0] - cx, Q[i, 1] - cy, Q[i, 2] - cz
        if abs(math.sqrt(dx * dx + dy * dy + dz * dz) - rho) > tol_m:
            return False
    return True


@njit
def _agree(a: np.ndarray, b: np.ndarray, tol_m: float) -> bool:
    """Two spheres ``[ok, cx, cy, cz, rho]`` have centres and radii within ``tol_m``."""
    d = math.sqrt((a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2 + (a[3] - b[3]) ** 2)
    return d <= tol_m and abs(a[4] - b[4]) <= tol_m


@njit
def _on_one_sphere(Q: np.ndarray, own_a: np.ndarray, own_b: np.ndarray, tol_m: float) -> bool:
    """The sphere fitted to ``Q`` passes within ``tol_m`` of each of its points and agrees
    with each of the two clusters' own spheres that could be fitted."""
    ok, cx, cy, cz, rho = fit_sphere(Q)
    if not ok:
        return False
    joint = np.array([1.0, cx, cy, cz, rho])
    for own in (own_a, own_b):
        if own[0] and not _agree(joint, own, tol_m):
            return False
    return _within(Q, cx, cy, cz, rho, tol_m)


@njit
def _gather(w: ClusterWork, group: np.ndarray, g: int, last: int, union: np.ndarray) -> int:
    """Copy the points of the clusters of group ``g`` up to ``last`` (and ``last``) into
    ``union``; returns their number."""
    m = 0
    for c in range(g, last + 1):
        if c == last or group[c] == g:
            for k in range(w.starts[c], w.starts[c + 1]):
                for a in range(3):
                    union[m, a] = w.grouped[k, a]
                m += 1
    return m


@njit
def _renumber(P: np.ndarray, w: ClusterWork, group: np.ndarray) -> int:
    """Label each point by its cluster's group, numbered by first point, and list the groups'
    points in ascending order in ``w.order``, ``w.starts`` and ``w.grouped``."""
    n_old = group.shape[0]
    number = np.full(n_old, -1, np.int64)
    nc = 0
    for c in range(n_old):
        if group[c] == c:
            number[c] = nc
            nc += 1
    size = np.zeros(nc + 1, np.int64)
    for c in range(n_old):
        size[number[group[c]] + 1] += w.starts[c + 1] - w.starts[c]
    for c in range(nc):
        w.starts[c + 1] = w.starts[c] + size[c + 1]
        size[c] = w.starts[c]  # then the next place of cluster c
    for i in range(P.shape[0]):
        label = w.labels[i]
        if label == NOISE:
            continue
        c = number[group[label]]
        w.labels[i] = c
        k = size[c]
        w.order[k] = i
        for a in range(3):
            w.grouped[k, a] = P[i, a]
        size[c] = k + 1
    return nc


@njit
def join_same_spheres(P: np.ndarray, w: ClusterWork, n_clusters: int, tol_m: float,
                      union: np.ndarray) -> int:  # fmt: skip
    """Join the clusters of ``P`` in ``w`` (``n_clusters`` of them, from ``clusters_into``)
    that lie on one sphere within ``tol_m`` [m] (module doc) and return how many clusters are
    left; ``union`` has room for ``P``'s points. ``tol_m`` <= 0 joins none."""
    if n_clusters < 2 or not tol_m > 0.0:
        return n_clusters
    own = np.empty((n_clusters, 5))  # ok, cx, cy, cz, rho of each cluster alone
    for c in range(n_clusters):
        ok, cx, cy, cz, rho = fit_sphere(w.grouped[w.starts[c] : w.starts[c + 1]])
        own[c, 0], own[c, 1], own[c, 2], own[c, 3], own[c, 4] = ok, cx, cy, cz, rho
    group = np.arange(n_clusters)
    joined = False
    for g in range(n_clusters):
        if group[g] != g:
            continue
        for c in range(g + 1, n_clusters):
            if group[c] != c:
                continue
            if not (own[g, 0] or own[c, 0]):
                continue  # neither fits a sphere of its own: no evidence of one sphere
            if own[g, 0] and own[c, 0] and not _agree(own[g], own[c], tol_m):
                continue  # their own spheres differ
            if _on_one_sphere(union[: _gather(w, group, g, c, union)], own[g], own[c], tol_m):
                group[c] = g
                joined = True
    if not joined:
        return n_clusters
    return _renumber(P, w, group)
