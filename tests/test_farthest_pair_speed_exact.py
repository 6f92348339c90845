"""The fast farthest pair is exact: the same squared distance as brute force, bit for bit.

The clouds are the ones that stress its shortcuts: whole spheres (every point has a
near-antipode), caps on either side of a hemisphere (where the centre choice matters), LiDAR
views, noise, exact ties and duplicates (where only the box test keeps it cheap), degenerate
shapes, and clouds far from the origin or tiny (where rounding margins matter).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hexavoid.params import LidarParams
from hexavoid.perception.bounding import farthest_pair, farthest_pair_brute
from hexavoid.sensing.lidar import pack_lidar, visible_points_of
from hexavoid.world.obstacles import sphere_surface_points


def _rng() -> np.random.Generator:
    return np.random.default_rng(2020)


def _rotation() -> np.ndarray:
    q, _ = np.linalg.qr(_rng().normal(size=(3, 3)))
    return q


def _sphere(n: int, radius: float = 1.0) -> np.ndarray:
    return sphere_surface_points(radius, float(np.sqrt(4.0 * np.pi * radius**2 / n)))


def _cap(n: int, height: float) -> np.ndarray:
    """The part of a unit sphere above z = height (height < 0: more than a hemisphere)."""
    s = _sphere(n)
    return s[s[:, 2] > height]


def _lidar_view(centre: tuple[float, float, float], yaw: float) -> np.ndarray:
    x = np.zeros(12)
    x[8] = yaw
    return visible_points_of(sphere_surface_points(2.2, 0.1), np.array(centre), x,
                             pack_lidar(LidarParams()))  # fmt: skip


def _circle(n: int) -> np.ndarray:
    a = 2.0 * np.pi * np.arange(n) / n
    return np.column_stack((np.cos(a), np.sin(a), np.zeros(n)))


CLOUDS = {
    "whole_sphere_3000": lambda: _sphere(3000),
    "whole_sphere_rotated_offset": lambda: _sphere(2500, 2.2) @ _rotation().T + [21.0, -10, -3],
    "whole_sphere_shuffled": lambda: _rng().permutation(_sphere(2000)),
    "cap_small": lambda: _cap(6000, 0.6),
    "cap_just_under_a_hemisphere": lambda: _cap(5000, 0.05),
    "cap_hemisphere": lambda: _cap(5000, 0.0),
    "cap_just_over_a_hemisphere": lambda: _cap(4000, -0.05),
    "cap_large": lambda: _cap(3000, -0.7),
    "band": lambda: (lambda s: s[np.abs(s[:, 2]) < 0.3])(_sphere(6000)),
    "lidar_near_clipped": lambda: _lidar_view((4.0, 0.5, 0.3), 0.1),
    "lidar_far_range_cut": lambda: _lidar_view((10.5, -1.0, 0.0), 0.0),
    "lidar_sideways": lambda: _lidar_view((3.0, 5.0, 0.0), 0.4),
    "noisy_sphere": lambda: _sphere(2500) + _rng().normal(scale=0.01, size=(2500, 3)),
    "ellipsoid": lambda: _sphere(2500) * [2.0, 1.0, 0.3],
    "gaussian": lambda: _rng().normal(size=(3000, 3)),
    "uniform_ball": lambda: (
        lambda v: (
            v / np.linalg.norm(v, axis=1)[:, None] * _rng().uniform(0, 1, (2000, 1)) ** (1 / 3)
        )
    )(_rng().normal(size=(2000, 3))),  # fmt: skip
    "uniform_cube": lambda: _rng().uniform(-1.0, 1.0, size=(3000, 3)),
    "circle_exact_antipodes": lambda: _circle(1000),
    "circle_odd": lambda: _circle(999) * 3.0 + [1.0, 2.0, 3.0],
    "flat_disc": lambda: np.column_stack((_rng().uniform(-1, 1, (1500, 2)), np.zeros(1500))),
    "collinear": lambda: np.outer(_rng().uniform(0.0, 1.0, 1000), [1.0, -2.0, 0.5]),
    "integer_lattice_ties": lambda: _rng().integers(-3, 4, size=(1500, 3)).astype(float),
    "grid_cube_ties": lambda: np.stack(np.meshgrid(*[np.arange(9.0)] * 3), -1).reshape(-1, 3),
    "duplicated_tetrahedron": lambda: np.repeat(
        np.array([[1.0, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]), 300, axis=0
    ),
    "duplicated_octahedron": lambda: np.repeat(np.vstack((np.eye(3), -np.eye(3))), 200, axis=0),
    "two_clusters": lambda: (
        np.repeat([[0.0, 0, 0], [1, 1, 1]], 500, axis=0) + _rng().normal(scale=1e-3, size=(1000, 3))
    ),
    "one_point_off_a_pile": lambda: np.vstack((np.zeros((999, 3)), [[1.0, 2.0, 3.0]])),
    "far_from_origin": lambda: _rng().normal(size=(2000, 3)) + 1e8,
    "sphere_far_from_origin": lambda: _sphere(2000) + [1e6, -2e6, 5e5],
    "tiny": lambda: _rng().normal(size=(1500, 3)) * 1e-150,
    # the rim of a campaign's LiDAR view (165 points): its windows span more cells than the
    # 4 it occupies, which once searched the window's first cells instead of the occupied ones
    "sparse_rim": lambda: np.load(Path(__file__).parent / "data" / "farthest_pair_sparse_rim.npy"),
}


@pytest.mark.parametrize("name", sorted(CLOUDS))
def test_farthest_pair_is_the_brute_force_maximum(name: str) -> None:
    P = np.ascontiguousarray(CLOUDS[name](), dtype=np.float64)
    assert len(P) > 96  # past the size below which every pair is checked anyway
    i, j, d2 = farthest_pair(P)
    assert d2 == farthest_pair_brute(P)[2]  # the same sums of squares: exactly equal
    assert 0 <= i < j < len(P)
    diff = P[i] - P[j]
    assert diff[0] * diff[0] + diff[1] * diff[1] + diff[2] * diff[2] == d2


def test_coincident_points_give_zero_and_two_distinct_indices() -> None:
    i, j, d2 = farthest_pair(np.full((500, 3), -7.25))
    assert (i, j, d2) == (0, 1, 0.0)


@pytest.mark.parametrize("seed", range(20))
def test_random_clouds_of_every_kind_agree_with_brute_force(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(97, 1500))
    shape = rng.integers(0, 4)
    if shape == 0:  # a sphere cap at a random height, turned and moved
        P = _sphere(n)
        P = P[P[:, 2] > rng.uniform(-0.9, 0.9)] @ _rotation().T * rng.uniform(0.5, 3.0)
    elif shape == 1:  # anisotropic gaussian
        P = rng.normal(size=(n, 3)) * rng.uniform(0.01, 5.0, size=3)
    elif shape == 2:  # coarse lattice: many exact ties
        P = rng.integers(-2, 3, size=(n, 3)).astype(float) * rng.uniform(0.1, 10.0)
    else:  # a noisy sphere
        P = _sphere(n) + rng.normal(scale=10.0 ** rng.uniform(-6, -1), size=(n, 3))
    P = np.ascontiguousarray(P + rng.normal(scale=100.0, size=3))
    if len(P) >= 2:
        assert farthest_pair(P)[2] == farthest_pair_brute(P)[2]
