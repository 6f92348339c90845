"""The Monte Carlo generator of Section 6.3 (eqs 26-29), its exclusions and its streams."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from hexavoid.campaign.montecarlo import draw_encounter, encounter_scenario, scenario_rng
from hexavoid.campaign.spec import load_campaign_spec

SEED = 7
HALF_H, HALF_V = math.radians(85.0), math.radians(15.0)  # Table 1: 170 x 30 deg


def _inside_pyramid(d: np.ndarray) -> bool:
    """Direction d (NED) inside the FoV of a level UAV heading +x, written out longhand."""
    return (
        d[0] > 0 and abs(d[1]) <= d[0] * math.tan(HALF_H) and abs(d[2]) <= d[0] * math.tan(HALF_V)
    )


def test_stream_is_the_spawned_child():
    children = np.random.SeedSequence(SEED).spawn(5)
    for i in (0, 4):
        expected = np.random.default_rng(children[i]).uniform(size=3)
        assert np.array_equal(scenario_rng(SEED, i).uniform(size=3), expected)


def test_a_draw_is_six_calls_of_uniform_in_order():
    """What the generator draws is Generator.uniform's numbers, bit for bit (it takes them as
    low + (high - low) random(), which is what uniform computes)."""
    spec = load_campaign_spec("sim3", ["draw.count=drawn"])
    d = spec.draw
    ranges = (d.impact_distance_m, d.speed_mps, d.accel_mps2, d.theta_deg, d.varphi_deg,
              d.radius_m)  # fmt: skip
    for i in range(200):
        e = draw_encounter(scenario_rng(SEED, i), spec)
        rng = scenario_rng(SEED, i)
        l_p, v_o, a_o, theta, varphi, radius = (float(rng.uniform(u.low, u.high)) for u in ranges)
        assert (e.l_p_m, e.v_o_mps, e.a_o_mps2, e.radius_m) == (l_p, v_o, a_o, radius)
        assert (e.theta_p_rad, e.varphi_p_rad) == (math.radians(theta), math.radians(varphi))


def test_obstacle_reaches_the_impact_point_at_t_go():
    spec = load_campaign_spec("sim3")
    for i in range(30):
        e = draw_encounter(scenario_rng(SEED, i), spec)
        r_p = np.array([e.l_p_m, 0.0, -3.0])  # on the line start -> goal (Figure 12)
        assert e.t_go_s == pytest.approx(e.l_p_m / 3.5)  # eq 26
        t = e.t_go_s
        r_t = np.array(e.r0_ned) + np.array(e.v0_ned) * t + 0.5 * np.array(e.a_ned) * t * t
        np.testing.assert_allclose(r_t, r_p, atol=1e-9)  # eqs 27-29 meet at r_p at t_go
        assert np.linalg.norm(e.v0_ned) == pytest.approx(e.v_o_mps)
        assert np.linalg.norm(e.a_ned) == pytest.approx(e.a_o_mps2)
        assert 2.0 <= e.v_o_mps <= 6.0 and 0.0 <= e.a_o_mps2 <= 2.0 and 1.0 <= e.radius_m <= 3.0


@pytest.mark.parametrize("reading", ["approach", "start_bearing"])
def test_kept_draws_pass_both_exclusions(reading):
    spec = load_campaign_spec("sim3", [f"draw.fov_exclusion={reading}"])
    for i in range(40):
        e = draw_encounter(scenario_rng(SEED, i), spec)
        view = np.array([e.l_p_m, 0.0, -3.0]) if reading == "approach" else np.array([0, 0, -3.0])
        assert e.t_go_s > 2.0
        assert _inside_pyramid(np.array(e.r0_ned) - view)
        assert not e.excluded


def test_kept_draw_is_the_first_surviving_draw_of_its_stream():
    kept = load_campaign_spec("sim3")
    drawn = load_campaign_spec("sim3", ["draw.count=drawn"])
    for i in range(5):
        rng = scenario_rng(SEED, i)
        singles = [draw_encounter(rng, drawn) for _ in range(1500)]  # P(none kept) ~ 1e-24
        first = next(k for k, e in enumerate(singles) if not e.excluded)
        e = draw_encounter(scenario_rng(SEED, i), kept)
        assert e.rejected_draws == first
        assert e.r0_ned == singles[first].r0_ned
        assert all(s.rejected_draws == 1 for s in singles[:first])


def test_acceptance_matches_the_geometry():
    """P(kept) = P(t_go > 2 s) * P(approach inside the pyramid) for theta, varphi uniform."""

    def p_vertical(phi: float) -> float:  # |cot theta| <= cos(phi) tan(15 deg), theta ~ U[0, pi]
        return 2.0 * math.atan(math.cos(phi) * math.tan(HALF_V)) / math.pi

    p_fov = quad(p_vertical, -HALF_H, HALF_H)[0] / (2.0 * math.pi)
    p = (25.0 - 2.0 * 3.5) / 25.0 * p_fov
    spec = load_campaign_spec("sim3", ["draw.count=drawn"])
    n = 6000
    kept = sum(not draw_encounter(scenario_rng(SEED, i), spec).excluded for i in range(n))
    assert abs(kept - n * p) < 4.5 * math.sqrt(n * p * (1 - p)), (kept, n * p)


def test_scenario_holds_the_drawn_obstacle_and_algorithm():
    spec = load_campaign_spec("sim3")
    e = draw_encounter(scenario_rng(SEED, 3), spec)
    sc = encounter_scenario(spec, 3, e, "baseline")
    assert sc.guidance.algorithm == "baseline"
    assert sc.obstacles[0].position_ned_m == e.r0_ned
    assert sc.obstacles[0].radius_m == e.radius_m
    assert sc.uav.goal_ned_m == (25.0, 0.0, -3.0) and sc.duration_s == spec.base.duration_s
