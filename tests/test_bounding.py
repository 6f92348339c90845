"""Farthest pair and the spherical bounding box of eqs 17-18 (OPEN-POINTS 19)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.distance import pdist

from hexavoid.params import LidarParams
from hexavoid.perception.bounding import (
    ENCLOSE_ALL,
    ENCLOSE_FARTHEST_PAIR,
    bounding_sphere,
    farthest_pair,
    farthest_pair_brute,
    farthest_pair_in,
    farthest_pair_work,
)
from hexavoid.sensing.lidar import pack_lidar, visible_points
from hexavoid.sim.loop import simulate
from hexavoid.sim.scenario import load_scenario
from hexavoid.world.obstacles import sphere_surface_points

BRUTE_MAX_N = 96  # farthest_pair checks every pair up to this size, then searches windows


def _check(P: np.ndarray) -> None:
    """farthest_pair agrees with scipy's pdist and with the brute force (ties may differ)."""
    i, j, d2 = farthest_pair(P)
    ref = float(np.max(pdist(P)) ** 2) if len(P) >= 2 else 0.0
    # pdist squares a rounded sqrt: agreement to a few ulp; 1e-12 relative is the stated bound
    assert d2 == pytest.approx(ref, rel=1e-12, abs=1e-300)
    assert farthest_pair_brute(P)[2] == d2  # the same sum of squares, so exactly equal
    assert 0 <= i <= j < max(len(P), 1)
    assert float(np.sum((P[i] - P[j]) ** 2)) == pytest.approx(d2, rel=1e-12, abs=1e-300)


def _rng() -> np.random.Generator:
    return np.random.default_rng(975)


def _lidar_view(radius: float, centre: np.ndarray) -> np.ndarray:
    """What the paper's LiDAR returns of a sphere from a level UAV at the origin facing north."""
    pts = sphere_surface_points(radius, 0.1) + centre
    return visible_points(pts, np.zeros(12), pack_lidar(LidarParams()))


CLOUDS = {
    "gaussian": lambda: _rng().normal(size=(1000, 3)),
    "uniform_cube": lambda: _rng().uniform(-5.0, 5.0, size=(2000, 3)),
    "flat_disc": lambda: _rng().normal(size=(800, 3)) * [10.0, 10.0, 1e-9],
    "sphere_surface": lambda: sphere_surface_points(2.2, 0.1),
    "sphere_cap": lambda: (lambda s: s[s[:, 0] < -1.0])(sphere_surface_points(2.2, 0.1)),
    "lidar_far_clipped": lambda: _lidar_view(2.2, np.array([11.0, 0.0, 0.0])),
    "lidar_near_whole": lambda: _lidar_view(1.0, np.array([6.0, 0.5, -0.2])),
    "collinear": lambda: np.outer(_rng().uniform(0, 1, 300), [1.0, -2.0, 0.5]),
    "all_equal": lambda: np.full((200, 3), 2.5),
    "two_points": lambda: np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 2.0]]),
    "one_point": lambda: np.array([[1.0, 2.0, 3.0]]),
    "n_97": lambda: _rng().normal(size=(BRUTE_MAX_N + 1, 3)),
    "n_98_lattice": lambda: _rng().integers(0, 3, size=(BRUTE_MAX_N + 2, 3)).astype(float),
    "n_96": lambda: _rng().normal(size=(BRUTE_MAX_N, 3)),
}


@pytest.mark.parametrize("name", sorted(CLOUDS))
def test_farthest_pair_equals_brute_force(name: str) -> None:
    P = CLOUDS[name]()
    assert len(P) >= 1
    _check(P)


def test_one_scratch_space_serves_a_sequence_of_clouds() -> None:
    """The loop reuses one farthest_pair_work for every frame: what a larger cloud left in it
    must not change a later, smaller one's answer."""
    clouds = {name: make() for name, make in CLOUDS.items()}
    work = farthest_pair_work(max(len(P) for P in clouds.values()))
    for name in [*sorted(clouds), *sorted(clouds, reverse=True)]:
        P = clouds[name]
        assert farthest_pair_in(P, work)[2] == farthest_pair_brute(P)[2], name


def test_farthest_pair_of_a_lidar_view_is_not_trivially_small() -> None:
    # the clipped view really is a several-hundred-point cloud, above the brute-force size
    assert len(_lidar_view(2.2, np.array([11.0, 0.0, 0.0]))) > BRUTE_MAX_N


@settings(max_examples=100, deadline=None)
@given(
    st.integers(2, 400).flatmap(
        lambda n: arrays(np.float64, (n, 3), elements=st.floats(-100.0, 100.0, width=64))
    )
)
def test_farthest_pair_property(P: np.ndarray) -> None:
    _check(P)


@settings(max_examples=50, deadline=None)
@given(
    st.integers(2, 400).flatmap(
        lambda n: arrays(np.float64, (n, 3), elements=st.integers(-3, 3).map(float))
    )
)
def test_farthest_pair_on_a_small_lattice_with_many_ties(P: np.ndarray) -> None:
    _check(P)


def test_farthest_pair_indices_are_distinct_for_coincident_points() -> None:
    i, j, d2 = farthest_pair(np.full((BRUTE_MAX_N + 1, 3), 2.5))
    assert d2 == 0.0
    assert i < j


def test_bounding_sphere_eqs_17_18_on_a_known_pair() -> None:
    P = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [1.0, 0.5, 0.0], [0.5, -0.2, 0.3]])
    for mode in (ENCLOSE_FARTHEST_PAIR, ENCLOSE_ALL):
        centre, radius = bounding_sphere(P, mode, farthest_pair_work(P.shape[0]))
        np.testing.assert_array_equal(centre, [1.0, 0.0, 0.0])  # eq 17: the midpoint
        assert radius == 1.0  # eq 18: half the distance; every other point is inside


def test_a_runs_measured_spheres_lie_inside_the_obstacle() -> None:
    """In the trace of Sim II, each frame's measured sphere (eqs 17-18 of the points returned)
    has the midpoint of two surface points as centre: inside the obstacle, its radius at most
    the obstacle's; a frame that returned no point has none."""
    sc = load_scenario("sim2")
    spf, r_obs = sc.steps_per_frame, sc.obstacles[0].radius_m
    tr = {name: column[::spf] for name, column in simulate(sc).trace.items()}  # frame starts
    seen = tr["n_visible"] > 0
    assert seen.sum() > 10 and np.isnan(tr["meas_r_m"][~seen]).all()
    offset = np.column_stack([tr[f"meas_{a}_ned_m"] - tr[f"obs_{a}_ned_m"] for a in "xyz"])[seen]
    radius = tr["meas_r_m"][seen]
    assert (radius > 0.0).all() and (radius <= r_obs * (1 + 1e-12)).all()
    assert (np.linalg.norm(offset, axis=1) <= r_obs * (1 + 1e-12)).all()


def test_farthest_pair_sphere_can_miss_points() -> None:
    """OPEN-POINTS 19: a near-equilateral triangle. The farthest pair is A-B (|AB| = 2 >
    |AC| = |BC| = sqrt(1 + 1.7^2) = 1.97), its sphere is the unit sphere about the origin,
    and C lies 1.7 from the centre, outside it. ENCLOSE_ALL grows the radius to 1.7."""
    P = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.7, 0.0]])
    centre, radius = bounding_sphere(P, ENCLOSE_FARTHEST_PAIR, farthest_pair_work(P.shape[0]))
    np.testing.assert_array_equal(centre, 0.0)
    assert radius == 1.0
    assert np.linalg.norm(P[2] - centre) > radius  # C is outside
    centre_all, radius_all = bounding_sphere(P, ENCLOSE_ALL, farthest_pair_work(P.shape[0]))
    np.testing.assert_array_equal(centre_all, centre)  # same centre, larger radius
    assert radius_all == pytest.approx(1.7, rel=1e-15)


@settings(max_examples=100, deadline=None)
@given(
    st.integers(1, 300).flatmap(
        lambda n: arrays(np.float64, (n, 3), elements=st.floats(-100.0, 100.0, width=64))
    )
)
def test_enclose_all_contains_every_point_within_the_jung_like_bound(P: np.ndarray) -> None:
    c_pair, r_pair = bounding_sphere(P, ENCLOSE_FARTHEST_PAIR, farthest_pair_work(P.shape[0]))
    c_all, r_all = bounding_sphere(P, ENCLOSE_ALL, farthest_pair_work(P.shape[0]))
    np.testing.assert_array_equal(c_all, c_pair)
    dist = np.linalg.norm(P - c_all, axis=1)
    assert np.all(dist <= r_all * (1 + 1e-12) + 1e-300)
    # every point is within d = 2 r_pair of both ends of the farthest pair, so (parallelogram
    # law) within sqrt(d^2 - d^2/4) = sqrt(3) r_pair of their midpoint
    assert r_pair <= r_all <= math.sqrt(3.0) * r_pair * (1 + 1e-12) + 1e-300
