"""Clusters on one sphere are one obstacle (perception/same_sphere.py): the front and back
patches where the field of view pierces a sphere are joined back into its one cloud, point
for point; patches of different spheres are not."""

from __future__ import annotations

import numpy as np
import pytest

from hexavoid.params import LidarParams
from hexavoid.perception.clusters import NOISE, cluster_work, clusters_into
from hexavoid.perception.same_sphere import join_same_spheres
from hexavoid.perception.sphere_fit import fit_sphere
from hexavoid.sensing.lidar import pack_lidar, visible_points_of
from hexavoid.world.obstacles import sphere_surface_points

TOL_M = 0.25
LID = pack_lidar(LidarParams(range_m=20.0, hfov_deg=30.0, vfov_deg=30.0))  # pierces them


def cloud(*centres_radii: tuple[tuple[float, float, float], float]) -> np.ndarray:
    """The returns of spheres (centre [m, NED], radius [m]) seen from the origin along +x."""
    x = np.zeros(12)
    return np.concatenate([visible_points_of(sphere_surface_points(r, 0.1), np.array(c), x, LID)
                           for c, r in centres_radii])  # fmt: skip


def clustered(P: np.ndarray, min_points: int = 1, same_m: float = 0.01) -> tuple:
    w = cluster_work(len(P))
    n = clusters_into(P, TOL_M, min_points, w)
    return n, join_same_spheres(P, w, n, same_m, np.empty_like(P)), w


def test_a_pierced_sphere_is_its_one_cloud_again() -> None:
    P = cloud(((4.0, 0.0, 0.0), 2.0))
    n, joined, w = clustered(P)
    assert n == 2  # the front and the back patch: the pyramid is narrower than the sphere
    assert joined == 1
    assert (w.labels[: len(P)] == 0).all() and w.starts[1] == len(P)
    assert np.array_equal(w.order[: len(P)], np.arange(len(P)))
    assert np.array_equal(w.grouped[: len(P)], P)  # bit for bit the cloud, in its order


def test_patches_of_two_spheres_stay_apart() -> None:
    """Two pierced spheres one behind the other (4 patches, 0.8 m between the first's back
    and the second's front) give 2 clusters, each one sphere's points; two unpierced spheres
    with surfaces 0.5 m apart stay 2."""
    near, far = ((3.0, 0.0, 0.0), 1.2), ((8.0, 0.0, 0.0), 3.0)
    P = cloud(near, far)
    n, joined, w = clustered(P)
    assert n == 4 and joined == 2
    k = len(cloud(near))
    assert (w.labels[:k] == 0).all() and (w.labels[k : len(P)] == 1).all()
    assert np.array_equal(w.grouped[: len(P)], P)
    Q = cloud(((6.0, -0.75, 0.0), 0.5), ((6.0, 0.75, 0.0), 0.5))
    assert clustered(Q)[:2] == (2, 2)


def test_noise_stays_noise_and_zero_tolerance_joins_none() -> None:
    P = cloud(((4.0, 0.0, 0.0), 2.0))
    P = np.concatenate([P, [[9.0, 0.0, 0.0]]])  # a lone return far from both patches
    n, joined, w = clustered(P, min_points=2)
    assert (n, joined) == (2, 1) and w.labels[len(P) - 1] == NOISE
    assert np.array_equal(w.order[: len(P) - 1], np.arange(len(P) - 1))
    assert clustered(P, min_points=2, same_m=0.0)[:2] == (2, 2)


@pytest.mark.parametrize("offset_m", [0.02, 0.1])
def test_a_patch_off_the_sphere_is_not_joined(offset_m: float) -> None:
    """The back patch moved off the front patch's sphere by more than the tolerance."""
    P = cloud(((4.0, 0.0, 0.0), 2.0))
    back = P[:, 0] > 4.0
    P[back, 0] += offset_m
    assert clustered(P)[:2] == (2, 2)


@pytest.mark.parametrize(("off_m", "joined"), [(0.0, True), (0.05, False)])
def test_a_cluster_too_small_to_fit_joins_only_the_sphere_the_other_shows(
        off_m: float, joined: bool) -> None:  # fmt: skip
    """Three returns on the back of a pierced sphere, too few to fit a sphere of their own,
    join its front patch when they lie on the front patch's own sphere. Moved 5 cm off it,
    a sphere still passes within 1 cm of both (measured: 1.3 mm; the small front patch shows
    little curvature), but its radius is 2.9 cm from the front patch's own: not joined."""
    centre = np.array([4.0, 0.0, 0.0])
    P = cloud((tuple(centre), 2.0))
    front, back = P[P[:, 0] < 4.0], P[P[:, 0] > 4.0]
    back = back[np.argsort(np.linalg.norm(back - back[0], axis=1))[:3]]  # three neighbours
    moved = centre + (back - centre) * (1.0 + off_m / 2.0)
    assert clustered(np.concatenate([front, moved]))[:2] == (2, 1 if joined else 2)


def test_two_clusters_too_small_to_fit_are_not_joined() -> None:
    """Three returns on each of two spheres 0.3 m apart (neither fits a sphere of its own)."""
    a = cloud(((4.0, -0.8, 0.0), 0.5))
    b = cloud(((4.0, 0.8, 0.0), 0.5))
    a = a[np.argsort(np.linalg.norm(a - a[0], axis=1))[:3]]
    b = b[np.argsort(np.linalg.norm(b - b[0], axis=1))[:3]]
    assert clustered(np.concatenate([a, b]))[:2] == (2, 2)


def test_two_triplets_of_one_sphere_are_no_evidence() -> None:
    """Two triplets of one sphere's back patch, 1 m apart: the joint fit alone passes within
    1 cm of all six (it is their sphere), but neither triplet fits a sphere of its own, so
    they are not joined: the rule, not the residual, keeps them apart."""
    P = cloud(((4.0, 0.0, 0.0), 2.0))
    back = P[P[:, 0] > 5.0]
    far = back[np.argmax(np.linalg.norm(back - back[0], axis=1) > 1.0)]
    triplets = [q[np.argsort(np.linalg.norm(q - q[0], axis=1))[:3]]
                for q in (back, back[np.argsort(np.linalg.norm(back - far, axis=1))])]  # fmt: skip
    Q = np.concatenate(triplets)
    ok, cx, cy, cz, rho = fit_sphere(Q)
    assert ok and np.abs(np.linalg.norm(Q - [cx, cy, cz], axis=1) - rho).max() < 0.01
    assert clustered(Q)[:2] == (2, 2)
