"""From a decision to the autopilot's command (guidance/command.py): which algorithm decides on
what, eq 25's yaw, the goal's yaw, and the hold of OPEN-POINTS 17, worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from guidance_reference import Obstacle
from hexavoid.guidance.command import (
    AVOID,
    GOAL,
    algorithm_code,
    guidance_step,
    new_memory,
)
from hexavoid.guidance.options import GuidanceParams, pack_guidance

OPTS = pack_guidance(GuidanceParams())
MARGIN = 2.0  # d_sm
GOAL_NED = np.array([20.0, 0.0, 0.0])
# The t_a = 0 encounter of test_guidance_rules.py: UAV at (0, -1, 0) north at 1 m/s inside
# r_s = 1 + 2 m of an obstacle at (1, 0, 0) moving east; the aim is (4, -1, 0)
R_UAV, V_UAV = np.array([0.0, -1.0, 0.0]), np.array([1.0, 0.0, 0.0])
THREAT = Obstacle(np.array([1.0, 0, 0]), np.array([0.0, 1, 0]), np.zeros(3))
AIM = np.array([4.0, -1.0, 0.0])
RECEDING = Obstacle(np.array([1.0, 30.0, 0]), np.array([0.0, 1, 0]), np.zeros(3))  # no threat
PSI_GOAL = math.atan2(0.0 - (-1.0), 20.0 - 0.0)  # +x_b towards the goal
PSI_THREAT = math.atan2(0.0 - (-1.0), 1.0 - 0.0)  # eq 25: facing the estimate, 45 deg


def _step(
    algorithm: str,
    t: float,
    memory: np.ndarray,
    obs: Obstacle = THREAT,
    ready: bool = True,
    radius_max: float = 1.0,
    seen: bool = True,
    centre: np.ndarray | None = None,
    radius: float = 1.0,
    hold_s: float = 0.0,
    r_uav: np.ndarray = R_UAV,
    v_uav: np.ndarray = V_UAV,
) -> tuple[int, np.ndarray, float]:
    """One frame of guidance_step; the baseline's sphere defaults to the obstacle's centre."""
    centre = obs.r if centre is None else centre
    return guidance_step(algorithm_code(algorithm), t, r_uav, v_uav, obs.xhat, ready,
                         radius_max, seen, centre, radius, MARGIN, hold_s, OPTS, GOAL_NED,
                         memory)  # fmt: skip


def test_no_avoidance_flies_to_the_goal_whatever_it_sees() -> None:
    memory = new_memory(0.3)
    mode, r_cmd, psi = _step("none", 0.0, memory)
    assert mode == GOAL and psi == pytest.approx(PSI_GOAL, abs=1e-15)
    np.testing.assert_array_equal(r_cmd, GOAL_NED)
    assert memory[1] == -np.inf  # nothing held


def test_the_proposed_method_waits_for_the_filter() -> None:
    mode, r_cmd, psi = _step("proposed", 0.0, new_memory(0.3), ready=False)
    assert mode == GOAL and psi == pytest.approx(PSI_GOAL, abs=1e-15)
    np.testing.assert_array_equal(r_cmd, GOAL_NED)


def test_the_proposed_method_aims_and_faces_the_estimate() -> None:
    memory = new_memory(0.3)
    mode, r_cmd, psi = _step("proposed", 2.0, memory, hold_s=0.7, seen=False)
    assert mode == AVOID
    np.testing.assert_allclose(r_cmd, AIM, atol=1e-12)
    assert psi == pytest.approx(PSI_THREAT, abs=1e-15)  # atan2 of eq 25 (OPEN-POINTS 3)
    np.testing.assert_allclose(memory[2:5], AIM, atol=1e-12)
    assert memory[1] == pytest.approx(2.7, abs=1e-15)  # held until t + avoid_hold_s


@pytest.mark.parametrize("quadrant", [(-1.0, -1.0), (-1.0, 1.0)])
def test_eq_25_uses_the_quadrant_of_atan2(quadrant: tuple[float, float]) -> None:
    # the estimate behind the UAV, to either side: arctan of eq 25 alone would face away
    dx, dy = quadrant
    obs = Obstacle(R_UAV + np.array([dx, dy, 0.0]), np.zeros(3), np.zeros(3))
    mode, _, psi = _step("proposed", 0.0, new_memory(0.0), obs=obs)
    assert mode == AVOID and psi == pytest.approx(math.atan2(dy, dx), abs=1e-15)
    assert abs(psi) > math.pi / 2


@pytest.mark.parametrize(("radius_max", "want"), [(1.0, GOAL), (1.6, AVOID)])
def test_the_proposed_r_s_is_the_largest_radius_seen_plus_the_margin(
    radius_max: float, want: int
) -> None:
    """A straight pass 3.5 m aside: a threat for r_s = 1.6 + 2 m, not for 1 + 2 m; this
    frame's radius (5 m) is the baseline's, not the proposed method's (eq 18, running max)."""
    obs = Obstacle(np.array([10.0, 3.5, 0.0]), np.array([-1.0, 0, 0]), np.zeros(3))
    mode, _, _ = _step("proposed", 0.0, new_memory(0.0), obs=obs, r_uav=np.zeros(3),
                       v_uav=np.zeros(3), radius_max=radius_max, radius=5.0)  # fmt: skip
    assert mode == want


def test_the_hold_keeps_the_aim_until_it_ends() -> None:
    """OPEN-POINTS 17: after an avoidance at t = 0 with a 1 s hold, the held aim is flown
    while t < 1 s though no threat is predicted any more; at t = 1 s the goal again."""
    memory = new_memory(0.0)
    assert _step("proposed", 0.0, memory, hold_s=1.0)[0] == AVOID
    mode, r_cmd, psi = _step("proposed", 0.9, memory, obs=RECEDING, hold_s=1.0)
    assert mode == AVOID
    np.testing.assert_allclose(r_cmd, AIM, atol=1e-12)
    assert psi == pytest.approx(math.atan2(31.0, 1.0), abs=1e-15)  # faces the new estimate
    assert memory[1] == 1.0  # the hold is not extended by a frame without a threat
    mode, r_cmd, psi = _step("proposed", 1.0, memory, obs=RECEDING, hold_s=1.0)
    assert mode == GOAL and psi == pytest.approx(PSI_GOAL, abs=1e-15)
    np.testing.assert_array_equal(r_cmd, GOAL_NED)


def test_without_a_hold_the_next_frame_without_a_threat_flies_to_the_goal() -> None:
    memory = new_memory(0.0)
    assert _step("proposed", 0.0, memory)[0] == AVOID
    assert _step("proposed", 0.1, memory, obs=RECEDING)[0] == GOAL


def test_a_held_aim_without_a_track_keeps_the_yaw() -> None:
    memory = new_memory(0.0)
    _step("proposed", 0.0, memory, hold_s=1.0)
    mode, r_cmd, psi = _step("proposed", 0.5, memory, ready=False, hold_s=1.0)
    assert mode == AVOID and psi == pytest.approx(PSI_THREAT, abs=1e-15)
    np.testing.assert_allclose(r_cmd, AIM, atol=1e-12)


@pytest.mark.parametrize(("east_m", "turns"), [(0.45, False), (0.55, True)])
def test_near_the_goal_the_yaw_command_is_held(east_m: float, turns: bool) -> None:
    # within 0.5 m (level distance) of the goal the yaw command stays what it was
    r = GOAL_NED + np.array([0.0, east_m, -4.0])
    mode, _, psi = _step("none", 0.0, new_memory(0.3), r_uav=r)
    assert mode == GOAL
    assert psi == pytest.approx(-math.pi / 2 if turns else 0.3, abs=1e-15)


@pytest.mark.parametrize(("radius", "want"), [(1.0, AVOID), (0.3, GOAL)])
def test_the_baseline_decides_on_this_frames_sphere(radius: float, want: int) -> None:
    """The baseline uses the sphere measured now, r_s = radius + d_sm (not the running max,
    5 m here, nor the filter): centre 10 m north, 2.5 m east, bearing asin(2.5 / D) from the
    velocity; inside the cone iff r_s / D > 2.5 / D, i.e. for 3 m, not for 2.3 m."""
    centre = np.array([10.0, 2.5, 0.0])
    memory = new_memory(0.0)
    mode, r_cmd, psi = _step("baseline", 0.0, memory, obs=RECEDING, centre=centre,
                             radius=radius, radius_max=5.0, r_uav=np.zeros(3),
                             v_uav=np.array([2.0, 0, 0]))  # fmt: skip
    assert mode == want
    if want == AVOID:
        assert psi == pytest.approx(math.atan2(2.5, 10.0), abs=1e-15)  # faces the centre
        D = math.hypot(10.0, 2.5)
        ang = math.atan2(2.5, 10.0) - math.asin(3.0 / D)  # the level tangent on v's side
        L = math.sqrt(D * D - 9.0)
        np.testing.assert_allclose(r_cmd, [L * math.cos(ang), L * math.sin(ang), 0], atol=1e-9)
    assert _step("baseline", 0.1, memory, seen=False, centre=centre)[0] == GOAL
