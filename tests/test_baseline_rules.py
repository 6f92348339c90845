"""The previous collision-cone method [37] (guidance/baseline.py, OPEN-POINTS 21) on built
encounters: velocity inside the cone of this frame's sphere -> the tangent point nearest the
velocity; v ~ 0 -> the goal. Answers worked out here by hand or with guidance_reference."""

from __future__ import annotations

import math

import numpy as np
import pytest

from guidance_reference import circle, closest_to, tangent_candidates, unit
from hexavoid.guidance.baseline import baseline_decision
from hexavoid.guidance.options import GuidanceParams, pack_guidance
from hexavoid.guidance.proposed import AVOID, GOAL

ORIGIN = np.zeros(3)
N_C = GuidanceParams().n_candidates
ALL = np.ones(N_C, dtype=bool)
R_S, D = 3.0, 10.0
ALPHA = math.asin(R_S / D)  # the cone's half angle at 10 m


def _decide(
    r: np.ndarray, v: np.ndarray, centre: np.ndarray, r_s: float, **settings: object
) -> tuple[int, np.ndarray]:
    return baseline_decision(r, v, centre, r_s, pack_guidance(GuidanceParams(**settings)))


def _at_bearing(beta: float, elevation: bool = False) -> np.ndarray:
    """The centre D ahead of a UAV flying north, turned by beta east (or down)."""
    side = np.array([0.0, 0.0, 1.0]) if elevation else np.array([0.0, 1.0, 0.0])
    return D * (math.cos(beta) * np.array([1.0, 0.0, 0.0]) + math.sin(beta) * side)


@pytest.mark.parametrize("speed", [0.0, 0.05, 0.0999])
def test_at_v_about_zero_it_cannot_decide_and_flies_to_the_goal(speed: float) -> None:
    """Section 1: the velocity-based cone "is difficult" to use in hover. Here the velocity,
    however small, points 0.1 rad off the centre of a sphere 10 m ahead: inside its cone
    (half angle asin 0.3 = 0.305 rad), which from 0.1 m/s up is an avoidance."""
    v = speed * np.array([1.0, 0.0, 0.0])
    assert _decide(ORIGIN, v, _at_bearing(0.1), R_S)[0] == GOAL
    assert _decide(ORIGIN, 0.1 * np.array([1.0, 0.0, 0.0]), _at_bearing(0.1), R_S)[0] == AVOID


def test_hovering_inside_the_sphere_still_flies_to_the_goal() -> None:
    # the UAV 1 m from the centre of a 3 m sphere, at rest: the cone test alone would say
    # "inside" (no cone from inside the sphere), but v ~ 0 decides first
    mode, _ = _decide(ORIGIN, np.zeros(3), np.array([1.0, 0.0, 0.0]), R_S)
    assert mode == GOAL


@pytest.mark.parametrize("elevation", [False, True])
@pytest.mark.parametrize(("beta", "want"), [(ALPHA - 1e-6, AVOID), (ALPHA + 1e-6, GOAL),
                                            (-ALPHA + 1e-6, AVOID), (-ALPHA - 1e-6, GOAL),
                                            (0.0, AVOID), (math.pi, GOAL)])  # fmt: skip
def test_avoids_exactly_when_the_velocity_is_inside_the_cone(
    beta: float, want: int, elevation: bool
) -> None:
    """The ray along v meets the sphere iff the bearing of its centre from v is within
    asin(r_s / D): just inside or outside the cone's edge, to either side, level or not;
    dead ahead; and a sphere behind the UAV (its cone does not hold the velocity)."""
    mode, _ = _decide(ORIGIN, np.array([2.0, 0.0, 0.0]), _at_bearing(beta, elevation), R_S)
    assert mode == want


@pytest.mark.parametrize("candidates", ["3d", "horizontal"])
def test_the_aim_is_the_tangent_point_nearest_the_velocity(candidates: str) -> None:
    """Sphere 10 m away at bearing 0.1 rad east of the level velocity north: the tangent
    point nearest the velocity is the level one on its side (west of the line of sight), at
    L = sqrt(D^2 - r^2) along the bearing 0.1 - asin(r / D); both candidate sets hold it."""
    mode, aim = _decide(ORIGIN, np.array([2.0, 0, 0]), _at_bearing(0.1), R_S,
                        candidates=candidates)  # fmt: skip
    L, ang = math.sqrt(D * D - R_S * R_S), 0.1 - ALPHA
    assert mode == AVOID
    np.testing.assert_allclose(aim, [L * math.cos(ang), L * math.sin(ang), 0.0], atol=1e-9)


def test_the_aim_in_three_dimensions() -> None:
    """A climbing UAV and a sphere ahead, right and below: the nearest of the 36 tangent
    candidates, none pruned (the baseline predicts nothing)."""
    r, v = np.array([1.0, -2.0, -3.0]), np.array([2.0, 0.3, -0.4])
    centre = r + np.array([9.0, 1.5, 1.0])
    mode, aim = _decide(r, v, centre, R_S)
    cands = tangent_candidates(r, centre, R_S, N_C)
    assert mode == AVOID
    np.testing.assert_allclose(aim, cands[closest_to(r, v, cands, ALL)], atol=1e-12)


@pytest.mark.parametrize("inside_cone", ["escape_circle", "great_circle"])
def test_inside_the_sphere_the_great_circle_square_to_the_line_of_sight(inside_cone: str) -> None:
    """No cone from inside the sphere: its circle square to the line of sight (the baseline
    has no track, so no escape circle whatever the setting), the point nearest v chosen."""
    centre, v = np.array([1.0, 0.5, 0.0]), np.array([0.3, 1.0, -0.2])
    mode, aim = _decide(ORIGIN, v, centre, R_S, inside_cone=inside_cone)
    cands = circle(centre, R_S, unit(centre), N_C)
    assert mode == AVOID
    np.testing.assert_allclose(aim, cands[closest_to(ORIGIN, v, cands, ALL)], atol=1e-12)


def test_inside_the_sphere_with_goal_flies_to_the_goal() -> None:
    mode, _ = _decide(ORIGIN, np.array([1.0, 0, 0]), np.array([1.0, 0.5, 0]), R_S,
                      inside_cone="goal")  # fmt: skip
    assert mode == GOAL
