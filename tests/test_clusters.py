"""Euclidean clustering (perception/clusters.py) against brute-force connected components,
and one sphere per cluster (perception/cluster_spheres.py)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from hexavoid.params import LidarParams
from hexavoid.perception.bounding import ENCLOSE_FARTHEST_PAIR, bounding_sphere, farthest_pair_work
from hexavoid.perception.cluster_spheres import measure_clusters
from hexavoid.perception.clusters import NOISE, cluster_work, clusters_into
from hexavoid.perception.sphere_fit import ENCLOSE_SPHERE_FIT, sphere_fit
from hexavoid.sensing.lidar import pack_lidar, visible_points_of
from hexavoid.world.obstacles import sphere_surface_points


def brute_labels(P: np.ndarray, tol: float, min_points: int) -> np.ndarray:
    """Connected components of the pairwise graph (the same sum of squares), numbered by
    first point, small ones NOISE."""
    d = P[:, None, :] - P[None, :, :]
    d2 = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2]
    if len(P) == 0:
        return np.empty(0, np.int64)
    _, comp = connected_components(csr_matrix(d2 <= tol * tol), directed=False)
    sizes = np.bincount(comp)
    out, number = np.full(len(P), NOISE), {}
    for i, c in enumerate(comp):
        if sizes[c] >= min_points:
            out[i] = number.setdefault(c, len(number))
    return out


def check(P: np.ndarray, tol: float, min_points: int) -> None:
    w = cluster_work(max(len(P), 1))
    n_clusters = clusters_into(P, tol, min_points, w)
    ref = brute_labels(P, tol, min_points)
    assert n_clusters == (ref.max() + 1 if len(P) and ref.max() >= 0 else 0)
    assert np.array_equal(w.labels[: len(P)], ref)
    for c in range(n_clusters):  # each cluster's points, ascending, and their coordinates
        members = np.flatnonzero(ref == c)
        assert np.array_equal(w.order[w.starts[c] : w.starts[c + 1]], members)
        assert np.array_equal(w.grouped[w.starts[c] : w.starts[c + 1]], P[members])


@settings(max_examples=150, deadline=None)
@given(
    arrays(np.float64, st.tuples(st.integers(0, 120), st.just(3)),
           elements=st.floats(-3.0, 3.0, width=32)),
    st.floats(0.05, 2.0),
    st.integers(1, 5),
)  # fmt: skip
def test_random_clouds_equal_brute_force(P: np.ndarray, tol: float, min_points: int) -> None:
    check(P, tol, min_points)


@pytest.mark.parametrize("offset", [0.0, -1e3, 1e6, -3.7e7])
def test_lattices_at_ties_and_far_from_the_origin(offset: float) -> None:
    """A grid of spacing tol: neighbours exactly tol apart (as rounded) connect (<=)."""
    tol = 0.25
    g = np.arange(6) * tol
    P = np.stack(np.meshgrid(g, g, g[:2]), -1).reshape(-1, 3) + offset
    P = np.concatenate([P, P[:5], P[-1:] + [3 * tol, 0.0, 0.0]])  # duplicates, one apart
    check(P, tol, 1)
    check(P, tol, 3)
    check(P, np.nextafter(tol, 0.0), 1)


@pytest.mark.parametrize("tol", [0.25, 1e-9])
def test_clouds_over_2_20_voxels_across(tol: float) -> None:
    """Voxels grow past tol where the cloud spans more than 2^20 of them (keys stay exact):
    lattices exactly tol apart (and one ulp closer than tol) 1e6 m and -3e5 m apart."""
    g = np.arange(4) * tol
    lattice = np.stack(np.meshgrid(g, g, g[:2]), -1).reshape(-1, 3)
    P = np.concatenate([lattice, lattice + 1e6, lattice + [-3e5, 2e5, 0.0], lattice[:3]])
    check(P, tol, 1)
    check(P, np.nextafter(tol, 0.0), 2)


def test_voxels_not_one_component_and_far_faces() -> None:
    """A cube of side tol in one voxel (its edges connect; no point connects with all the
    others), one a little larger (eight points alone), two points of one voxel apart but for
    a third in the next, beside points that join them; and columns whose key offsets wrap
    past the box's far face in z."""
    tol = 1.0
    cube = np.stack(np.meshgrid([0.0, tol], [0.0, tol], [0.0, tol]), -1).reshape(-1, 3)
    wide = cube * (1.0 + 1e-5) + [5.0, 0.0, 0.0]
    apart = np.array([[20.1, 0.1, 0.1], [20.9, 0.9, 0.1], [20.5, 1.6, 0.1]])
    bridge = np.array([[0.5, 0.5, 1.9], [5.5, 0.5, 1.9], [5.0, 0.0, 1.8], [20.1, 0.1, 1.0]])
    column = np.array([[9.0, 0.0, 0.0], [9.0, 1.05, 7.9], [9.0, 2.1, 0.0], [10.05, 0.0, 7.9]])
    P = np.concatenate([cube, wide, apart, bridge, column])
    for min_points in (1, 2, 8):
        check(P, tol, min_points)
        check(P[::-1].copy(), tol, min_points)


def test_edge_cases() -> None:
    w = cluster_work(4)
    assert clusters_into(np.empty((0, 3)), 0.25, 1, w) == 0 and w.starts[0] == 0
    assert clusters_into(np.array([[1.0, -2.0, 3.0]]), 0.25, 1, w) == 1
    assert clusters_into(np.array([[1.0, -2.0, 3.0]]), 0.25, 2, w) == 0
    assert w.labels[0] == NOISE
    two = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.25], [0.0, 0.0, 0.25 + 1e-12]])
    assert clusters_into(two[:2], 0.25, 1, w) == 1  # exactly tol apart: connected
    assert clusters_into(two[[0, 2]], 0.25, 1, w) == 2
    dup = np.zeros((4, 3))
    assert clusters_into(dup, 1e-9, 4, w) == 1


def test_lidar_frame_of_five_spheres() -> None:
    """The LiDAR's points of five spheres 1 m apart: five clusters, in sensing order, each
    measured as the single-obstacle frame measures its cloud."""
    x = np.zeros(12)
    lid = pack_lidar(LidarParams(vfov_deg=60.0))
    surf = sphere_surface_points(0.6, 0.1)
    clouds = [visible_points_of(surf, np.array([6.0, 2.2 * k - 4.4, 0.0]), x, lid)
              for k in range(5)]  # fmt: skip
    P = np.concatenate(clouds)
    w, fp = cluster_work(len(P)), farthest_pair_work(len(P))
    assert clusters_into(P, 0.25, 3, w) == 5
    sizes = [len(c) for c in clouds]
    assert np.array_equal(np.diff(w.starts[:6]), sizes)
    out = np.empty((4, 4))
    assert measure_clusters(w, 5, ENCLOSE_FARTHEST_PAIR, fp, out) == 4  # capacity 4
    for c in range(4):
        centre, r = bounding_sphere(clouds[c], ENCLOSE_FARTHEST_PAIR, fp)
        assert np.array_equal(out[c], [*centre, r])
    measure_clusters(w, 5, ENCLOSE_SPHERE_FIT, fp, out)
    centre, r = sphere_fit(clouds[0], fp)
    assert np.array_equal(out[0], [*centre, r])
