"""The proposed decision's threat test (eq 24), cone and inside-cone rules, on built encounters
whose answer is worked out here by hand (closed forms, or tests/guidance_reference.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from guidance_reference import Obstacle, circle, closest_to, pruned, unit
from hexavoid.guidance.options import GuidanceParams, pack_guidance
from hexavoid.guidance.proposed import AVOID, GOAL, proposed_decision, time_to_threat

GP = GuidanceParams()
HORIZON, STEP = GP.detect_horizon_s, GP.detect_step_s  # 30 s, 0.1 s
N_P = round(GP.prune_horizon_s / GP.prune_step_s)
ORIGIN, HOVER = np.zeros(3), np.zeros(3)
NORTH = np.array([1.0, 0.0, 0.0])


def _decide(
    r: np.ndarray, v: np.ndarray, obs: Obstacle, r_s: float, **settings: object
) -> tuple[int, np.ndarray, float]:
    return proposed_decision(r, v, obs.xhat, r_s, pack_guidance(GuidanceParams(**settings)))


def _first_grid_after(t_star: float, step: float) -> float:
    """The first grid time strictly after t_star (t_star not on the grid)."""
    j = math.floor(t_star / step) + 1
    assert abs(t_star / step - round(t_star / step)) > 1e-6
    return j * step


def test_head_on_threat_time_with_an_accelerating_obstacle() -> None:
    # UAV north at 1 m/s, obstacle 20 m ahead at -1 m/s, accelerating at -0.2 m/s^2 (eq 23):
    # gap = 20 - 2 t - 0.1 t^2 < 3  <=>  0.1 t^2 + 2 t - 17 > 0, t > (-2 + sqrt(10.8)) / 0.2
    obs = Obstacle(np.array([20.0, 0, -3]), np.array([-1.0, 0, 0]), np.array([-0.2, 0, 0]))
    r, v = np.array([0.0, 0, -3]), NORTH.copy()
    t_star = (-2.0 + math.sqrt(4.0 + 4 * 0.1 * 17.0)) / 0.2  # 6.43 s
    want = _first_grid_after(t_star, STEP)  # 6.5 s
    assert time_to_threat(r, v, obs.xhat, 3.0, HORIZON, STEP) == pytest.approx(want, abs=1e-12)
    mode, _, t_a = _decide(r, v, obs, 3.0)
    assert mode == AVOID and t_a == pytest.approx(want, abs=1e-12)


def test_a_distance_of_exactly_r_s_is_not_a_threat() -> None:
    # 8 m ahead closing at 1 m/s on a 0.5 s grid: at 5.0 s the distance is exactly 3 = r_s
    # (every number exact in binary); "smaller than r_s" (Section 5) first holds at 5.5 s
    obs = Obstacle(np.array([8.0, 0, 0]), np.array([-1.0, 0, 0]), np.zeros(3))
    assert time_to_threat(ORIGIN, HOVER, obs.xhat, 3.0, HORIZON, 0.5) == 5.5


@pytest.mark.parametrize(("start_m", "want"), [(32.75, 30.0), (33.25, -1.0)])
def test_the_detection_horizon_is_inclusive(start_m: float, want: float) -> None:
    # closing at 1 m/s, 0.5 s grid: distance 2.75 m (a threat) or 3.25 m (none) at 30 s, the
    # last point of the horizon
    obs = Obstacle(np.array([start_m, 0, 0]), np.array([-1.0, 0, 0]), np.zeros(3))
    assert time_to_threat(ORIGIN, HOVER, obs.xhat, 3.0, HORIZON, 0.5) == want


@pytest.mark.parametrize("axis", [1, 2])  # the miss east, or below
@pytest.mark.parametrize("miss", [2.99, 3.01])
def test_a_passing_obstacle_is_a_threat_only_if_it_passes_within_r_s(
    miss: float, axis: int
) -> None:
    # straight pass 10 m ahead at 1 m/s with closest approach `miss` at t = 10 s: inside the
    # r_s sphere on 10 -+ sqrt(r_s^2 - miss^2) s, first grid time after the entry
    r0 = np.array([10.0, 0.0, 0.0])
    r0[axis] = miss
    obs = Obstacle(r0, np.array([-1.0, 0, 0]), np.zeros(3))
    mode, _, t_a = _decide(ORIGIN, HOVER, obs, 3.0)
    if miss < 3.0:
        want = _first_grid_after(10.0 - math.sqrt(9.0 - miss * miss), STEP)  # 9.8 s
        assert mode == AVOID and t_a == pytest.approx(want, abs=1e-12)
    else:
        assert mode == GOAL and t_a == -1.0


def test_a_threat_already_within_r_s_is_avoided_now() -> None:
    """t_a = 0 is a threat (eq 24 holds at Delta t_d = 0): the UAV is inside the sphere now.
    UAV at (0, -1, 0) north at 1 m/s, obstacle at (1, 0, 0) east at 1 m/s, r_s = 3: the UAV
    is inside, so the escape circle (OPEN-POINTS 14): radius r_s about the track's point
    nearest the UAV, (1, -1, 0), square to the track (east). Its points are (1 - 3 cos a, -1,
    3 sin a); the one nearest the heading north is (4, -1, 0); the obstacle, moving east, puts
    none of them inside a later sphere (distance^2 = 9 + (1 + 0.1 j)^2)."""
    obs = Obstacle(np.array([1.0, 0, 0]), np.array([0.0, 1, 0]), np.zeros(3))
    r = np.array([0.0, -1.0, 0.0])
    mode, aim, t_a = _decide(r, NORTH, obs, 3.0)
    assert t_a == 0.0
    assert mode == AVOID
    np.testing.assert_allclose(aim, [4.0, -1.0, 0.0], atol=1e-12)


def _receding_encounter() -> tuple[np.ndarray, np.ndarray, Obstacle, float]:
    """UAV at the origin north at 2 m/s; obstacle 12 m away at bearing 0.1 rad, receding
    along that bearing at 0.5 m/s, r_s = 3."""
    u = np.array([math.cos(0.1), math.sin(0.1), 0.0])
    return ORIGIN, 2.0 * NORTH, Obstacle(12.0 * u, 0.5 * u, np.zeros(3)), 3.0


def test_threat_time_of_a_constant_velocity_encounter_is_the_quadratics_root() -> None:
    r, v, obs, r_s = _receding_encounter()
    # |d0 + w t| = r_s with d0 the offset now and w the relative velocity: the smaller root
    d0, w = obs.r - r, obs.v - v
    b, c = d0 @ w / (w @ w), (d0 @ d0 - r_s * r_s) / (w @ w)
    t_star = -b - math.sqrt(b * b - c)
    _, _, t_a = _decide(r, v, obs, r_s)
    assert t_a == pytest.approx(_first_grid_after(t_star, STEP), abs=1e-12)


def test_outside_the_cone_the_aim_is_the_tangent_point_nearest_the_velocity() -> None:
    """The cone from the UAV now to the sphere predicted at t_a (Figure 4c): the tangent
    point nearest the velocity lies in the level plane of the velocity and the line of sight,
    on the velocity's side: L (cos(beta - alpha), sin(beta - alpha), 0), L = sqrt(D^2 - r^2),
    alpha = asin(r / D). The obstacle recedes along the line of sight, so no later sphere
    covers a candidate, and that point is candidate 18 of 36 (the level point to the left)."""
    r, v, obs, r_s = _receding_encounter()
    mode, aim, t_a = _decide(r, v, obs, r_s)
    assert mode == AVOID and t_a > 0.0
    D = 12.0 + 0.5 * t_a
    alpha, L = math.asin(r_s / D), math.sqrt(D * D - r_s * r_s)
    want = L * np.array([math.cos(0.1 - alpha), math.sin(0.1 - alpha), 0.0])
    np.testing.assert_allclose(aim, want, atol=1e-9)


def test_horizontal_candidates_are_the_two_level_tangent_points() -> None:
    r, v, obs, r_s = _receding_encounter()
    mode, aim, t_a = _decide(r, v, obs, r_s, candidates="horizontal")
    D = 12.0 + 0.5 * t_a
    alpha, L = math.asin(r_s / D), math.sqrt(D * D - r_s * r_s)
    want = L * np.array([math.cos(0.1 - alpha), math.sin(0.1 - alpha), 0.0])
    assert mode == AVOID
    np.testing.assert_allclose(aim, want, atol=1e-9)


# Inside the sphere predicted at t_a (OPEN-POINTS 14), the t_a = 0 encounter above
R_IN = np.array([0.0, -1.0, 0.0])
OBS_IN = Obstacle(np.array([1.0, 0, 0]), np.array([0.0, 1, 0]), np.zeros(3))


def test_inside_great_circle_is_the_spheres_circle_square_to_the_line_of_sight() -> None:
    """``great_circle``: the sphere at t_a (centre (1, 0, 0), r_s = 3), its circle square to
    the line of sight from the UAV, pruned by the later spheres (the obstacle moves east, so
    the eastern points go) and the kept point nearest the velocity (north-east, a little up)."""
    v = np.array([0.6, 0.8, -0.1])
    mode, aim, t_a = _decide(R_IN, v, OBS_IN, 3.0, inside_cone="great_circle")
    assert mode == AVOID and t_a == 0.0
    c_a = OBS_IN.at(0.0)
    cands = circle(c_a, 3.0, unit(c_a - R_IN), 36)
    gone, margin = pruned(cands, OBS_IN, 0.0, 3.0, N_P, GP.prune_step_s)
    assert gone.any() and not gone.all() and margin > 1e-6
    best = closest_to(R_IN, v, cands, ~gone)
    assert closest_to(R_IN, v, cands, np.ones(36, dtype=bool)) != best  # the pruning bites
    np.testing.assert_allclose(aim, cands[best], atol=1e-12)


def test_inside_goal_does_not_avoid() -> None:
    mode, _, t_a = _decide(R_IN, NORTH, OBS_IN, 3.0, inside_cone="goal")
    assert mode == GOAL and t_a == 0.0


def test_inside_escape_of_a_still_obstacle_falls_back_to_the_great_circle() -> None:
    # no velocity estimate, so no track to escape: the sphere's circle square to the line of
    # sight (which of its points depends on rounding: every later sphere is the same sphere)
    obs = Obstacle(np.array([1.0, 0, 0]), np.zeros(3), np.zeros(3))
    mode, aim, t_a = _decide(R_IN, NORTH, obs, 3.0)
    assert mode == AVOID and t_a == 0.0
    assert np.linalg.norm(aim - obs.r) == pytest.approx(3.0, abs=1e-12)
    assert (aim - obs.r) @ unit(obs.r - R_IN) == pytest.approx(0.0, abs=1e-12)
