"""Collision-cone geometry (Section 3) and the proposed decision (Section 5, eqs 23-24)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from hexavoid.guidance.cone import circle_points, closest_to_velocity, inside_cone, tangent_circle
from hexavoid.guidance.options import GuidanceParams, pack_guidance
from hexavoid.guidance.proposed import (
    AVOID,
    GOAL,
    predict_obstacle,
    proposed_decision,
    time_to_threat,
)

coord = st.floats(-50.0, 50.0)
vec3 = st.tuples(coord, coord, coord).map(np.array)
unit = (
    st.tuples(*(st.floats(-1.0, 1.0),) * 3)
    .filter(lambda v: math.hypot(*v) > 0.1)
    .map(lambda v: np.array(v) / math.hypot(*v))
)
NO_AXIS = np.zeros(3)


@settings(max_examples=100, deadline=None)
@given(vec3, unit, st.floats(0.1, 10.0), st.floats(1.001, 20.0), st.booleans())
def test_tangent_circle_points_are_tangent(apex, u, radius, d_over_r, horizontal) -> None:
    D = d_over_r * radius
    centre = apex + D * u
    c, rho, axis, inside = tangent_circle(apex, centre, radius, NO_AXIS)
    assert not inside
    np.testing.assert_allclose(axis, u, atol=1e-12)
    pts = circle_points(c, rho, axis, 24, horizontal)
    assert pts.shape == ((2, 3) if horizontal else (24, 3))
    # rounding on coordinates up to ~250 m is ~1e-13 m; 1e-9 scaled by the geometry is ample
    scale = max(1.0, D)
    for p in pts:
        assert abs(np.linalg.norm(p - centre) - radius) < 1e-9 * scale  # on the sphere
        # the line apex -> p is square to the radius at p: tangent
        assert abs((p - apex) @ (p - centre)) < 1e-9 * scale * radius
        assert abs(np.linalg.norm(p - apex) - math.sqrt(D * D - radius * radius)) < 1e-9 * scale
    if horizontal:
        np.testing.assert_allclose(pts[:, 2], c[2], atol=1e-9 * scale)  # level offsets


def test_horizontal_candidate_zero_is_to_the_right() -> None:
    # looking north at a sphere, the axis' right is east
    c, rho, axis, _ = tangent_circle(np.zeros(3), np.array([10.0, 0.0, 0.0]), 2.0, NO_AXIS)
    pts = circle_points(c, rho, axis, 2, True)
    assert pts[0, 1] > 0.0 and pts[1, 1] < 0.0
    np.testing.assert_allclose(pts[:, 0], c[0])


def test_tangent_circle_along_the_vertical() -> None:
    # sphere straight below the apex: the level helper direction degenerates, points still tangent
    apex, centre, radius = np.zeros(3), np.array([0.0, 0.0, 8.0]), 3.0
    c, rho, axis, inside = tangent_circle(apex, centre, radius, NO_AXIS)
    for p in circle_points(c, rho, axis, 12, False):
        assert abs(np.linalg.norm(p - centre) - radius) < 1e-12
        assert abs((p - apex) @ (p - centre)) < 1e-12


@settings(max_examples=100, deadline=None)
@given(vec3, unit, st.just(0.0) | st.floats(0.01, 0.999), st.floats(0.1, 10.0), unit)
def test_apex_inside_gives_the_great_circle(apex, u, d_over_r, radius, fallback) -> None:
    centre = apex + d_over_r * radius * u
    c, rho, axis, inside = tangent_circle(apex, centre, radius, fallback)
    assert inside
    np.testing.assert_array_equal(c, centre)
    assert rho == radius
    expected_axis = fallback if d_over_r == 0.0 else u  # apex at the centre: the fallback
    np.testing.assert_allclose(axis, expected_axis, atol=1e-9)
    for p in circle_points(c, rho, axis, 12, False):
        assert abs(np.linalg.norm(p - centre) - radius) < 1e-9  # great circle: radius r ...
        assert abs((p - centre) @ axis) < 1e-9  # ... square to the apex-centre line
    assert inside_cone(apex, u, centre, radius)


@settings(max_examples=200, deadline=None)
@given(vec3, unit, st.floats(0.1, 10.0), st.floats(1.001, 20.0), unit)
def test_inside_cone_is_ray_meets_sphere(apex, u, radius, d_over_r, v) -> None:
    D = d_over_r * radius
    d = D * u
    # the ray apex + s v, s >= 0, meets the sphere iff it points towards the centre and passes
    # within the radius; equivalently the angle to the centre is <= asin(radius / D)
    along = d @ v
    miss2 = D * D - along * along
    angle = math.acos(max(-1.0, min(1.0, along / D)))
    assume(abs(angle - math.asin(radius / D)) > 1e-9)  # not on the cone's surface
    meets = along > 0.0 and miss2 <= radius * radius
    assert inside_cone(apex, v, apex + d, radius) == meets
    assert inside_cone(apex, 3.7 * v, apex + d, radius) == meets  # speed does not matter


def test_inside_cone_at_rest_is_false_outside() -> None:
    assert not inside_cone(np.zeros(3), np.zeros(3), np.array([5.0, 0.0, 0.0]), 1.0)


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 30))
def test_closest_to_velocity_is_the_smallest_angle(seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    cands, apex, v = rng.normal(size=(n, 3)) * 10, rng.normal(size=3), rng.normal(size=3)
    keep = rng.random(n) < 0.6
    k = closest_to_velocity(cands, keep, apex, v)
    if not keep.any():
        assert k == -1
        return
    d = cands - apex
    cos = d @ v / (np.linalg.norm(d, axis=1) * np.linalg.norm(v))
    assert keep[k]
    assert cos[k] == pytest.approx(np.max(cos[keep]), abs=1e-12)


OPTS = pack_guidance(GuidanceParams())
HORIZON_S, STEP_S = GuidanceParams().detect_horizon_s, GuidanceParams().detect_step_s


def _xhat(r, v, a=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Filter state in eq 19 order from position, velocity and acceleration."""
    return np.column_stack((r, v, a)).ravel()


def test_predict_obstacle_is_constant_acceleration() -> None:
    xhat = _xhat((1.0, 2.0, 3.0), (0.5, -1.0, 0.0), (0.2, 0.0, -0.4))
    t = 2.5
    expected = np.array([1.0 + 0.5 * t + 0.1 * t * t, 2.0 - t, 3.0 - 0.2 * t * t])
    np.testing.assert_allclose(predict_obstacle(xhat, t), expected, rtol=1e-15)


@settings(max_examples=100, deadline=None)
@given(
    vec3,
    unit,
    unit,
    st.floats(5.0, 60.0),
    st.floats(0.0, 5.0),
    st.floats(0.0, 5.0),
    st.floats(1.0, 4.0),
    st.floats(0.0, 6.0),
)
def test_time_to_threat_constant_velocity(r_uav, u, n_raw, d0, v_obs, v_uav, r_s, miss) -> None:
    """UAV and obstacle close along u at v_obs + v_uav, the obstacle offset by ``miss`` square
    to u: the distance is sqrt(miss^2 + (d0 - vc t)^2). The answer is the first grid time at
    which it is below r_s, or -1 (also when a grazing pass lies between two grid times)."""
    n_perp = n_raw - (n_raw @ u) * u
    assume(np.linalg.norm(n_perp) > 0.1)
    n_perp /= np.linalg.norm(n_perp)
    assume(d0 > r_s + 0.5)
    vc = v_obs + v_uav
    xhat = _xhat(r_uav + d0 * u + miss * n_perp, -v_obs * u)
    t_a = time_to_threat(r_uav, v_uav * u, xhat, r_s, HORIZON_S, STEP_S)
    assume(abs(miss - r_s) > 1e-6)
    if miss >= r_s or vc < 1e-9:
        assert t_a == -1.0
        return
    half_chord = math.sqrt(r_s * r_s - miss * miss)
    t_star, t_exit = (d0 - half_chord) / vc, (d0 + half_chord) / vc  # inside the r_s sphere
    ratio = t_star / STEP_S
    assume(abs(ratio - round(ratio)) > 1e-6)  # not on a grid point (rounding decides those)
    j = math.floor(ratio) + 1
    assume(abs(j * STEP_S - t_exit) > 1e-6)
    if j * STEP_S > min(HORIZON_S + 1e-9, t_exit):  # past the horizon, or a grazing pass
        assert t_a == -1.0  # that falls between two grid points
    else:
        assert t_a == pytest.approx(j * STEP_S, abs=1e-12)


def _scanned_time_to_threat(r_uav, v_uav, xhat, r_s, horizon, step) -> float:
    """Every grid point in turn, with the same arithmetic: what the skipping must return."""
    for j in range(int(round(horizon / step)) + 1):
        dt = j * step
        o = predict_obstacle(xhat, dt)
        d2 = sum((o[k] - (r_uav[k] + v_uav[k] * dt)) ** 2 for k in range(3))
        if d2 < r_s * r_s:
            return dt
    return -1.0


@pytest.mark.parametrize("seed", range(8))
def test_time_to_threat_equals_the_step_by_step_scan(seed: int) -> None:
    """Accelerating obstacles, grazing and near-tangent passes, threats that come after a long
    quiet stretch, and none at all: the first grid point found is the scan's."""
    rng = np.random.default_rng(seed)
    hits = 0
    for _ in range(250):
        r_uav, v_uav = rng.normal(scale=5.0, size=3), rng.normal(scale=3.0, size=3)
        r_s = rng.uniform(0.5, 6.0)
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        # an obstacle 5-60 m away that meets the UAV's predicted track at t_meet with a miss
        # of about r_s, or one anywhere at random
        t_meet = rng.uniform(0.5, 25.0)
        aim = r_uav + v_uav * t_meet + rng.normal(size=3) * r_s * 0.7
        r_obs = aim + u * rng.uniform(5.0, 60.0)
        v_obs, a_obs = (aim - r_obs) / t_meet, rng.normal(scale=0.02, size=3)
        if rng.random() < 0.3:
            r_obs, v_obs = rng.normal(scale=30.0, size=3), rng.normal(scale=4.0, size=3)
            a_obs = rng.normal(scale=0.5, size=3)
        xhat = np.zeros(9)
        xhat[0::3], xhat[1::3], xhat[2::3] = r_obs, v_obs, a_obs
        t_a = time_to_threat(r_uav, v_uav, xhat, r_s, HORIZON_S, STEP_S)
        assert t_a == _scanned_time_to_threat(r_uav, v_uav, xhat, r_s, HORIZON_S, STEP_S)
        hits += t_a > 0.0
    assert hits > 20  # the cases include threats later than t = 0


def test_time_to_threat_is_zero_when_already_within_r_s() -> None:
    xhat = _xhat((2.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert time_to_threat(np.zeros(3), np.zeros(3), xhat, 3.0, HORIZON_S, STEP_S) == 0.0


def test_time_to_threat_head_on_sim1_like() -> None:
    # hovering UAV, sphere 18 m ahead closing at 3 m/s, r_s = 3.05 m: 18 - 3 t < 3.05 from
    # t > 4.983 s, so the first grid time is 5.0 s
    xhat = _xhat((18.0, 0.0, -3.0), (-3.0, 0.0, 0.0))
    r_uav = np.array([0.0, 0.0, -3.0])
    assert time_to_threat(r_uav, np.zeros(3), xhat, 3.05, HORIZON_S, STEP_S) == pytest.approx(5.0)


R_UAV = np.array([0.0, 0.0, -3.0])
V_UAV = np.array([2.0, 0.0, 0.0])  # flying north at 2 m/s


@pytest.mark.parametrize("candidates", ["3d", "horizontal"])
def test_crossing_obstacle_gives_an_aiming_point_on_the_tangent_circle(candidates: str) -> None:
    # an obstacle from the east crossing the UAV's path: both reach (10, 0, -3) at t = 5 s
    xhat = _xhat((10.0, 10.0, -3.0), (0.0, -2.0, 0.0))
    r_s = 3.0
    opts = pack_guidance(GuidanceParams(candidates=candidates))
    mode, aim, t_a = proposed_decision(R_UAV, V_UAV, xhat, r_s, opts)
    assert mode == AVOID
    assert t_a == time_to_threat(R_UAV, V_UAV, xhat, r_s, HORIZON_S, STEP_S)
    assert 0.0 < t_a < 5.0
    c_a = np.array(predict_obstacle(xhat, t_a))  # the predicted sphere at t_a (Figure 4c)
    assert np.linalg.norm(aim - c_a) == pytest.approx(r_s, abs=1e-9)
    assert abs((aim - R_UAV) @ (aim - c_a)) < 1e-9  # tangent from the UAV now
    if candidates == "horizontal":
        assert aim[2] == pytest.approx(R_UAV[2], abs=1e-12)


def test_receding_obstacle_keeps_the_goal() -> None:
    xhat = _xhat((10.0, 10.0, -3.0), (0.0, 2.0, 0.0))  # the same obstacle moving away east
    mode, _, t_a = proposed_decision(R_UAV, V_UAV, xhat, 3.0, OPTS)
    assert mode == GOAL and t_a == -1.0
