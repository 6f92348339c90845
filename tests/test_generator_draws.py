"""The generator of Section 6.3 pinned by draws worked by hand (eqs 26-29).

A draw takes six uniforms u_0..u_5 of its stream, in this order, as ``low + (high - low) u``:
l_p (impact distance), v_o, a_o, theta_p [deg], varphi_p [deg], radius. Then
t_go = l_p / v_avg (eq 26), L_p = a_o t_go^2 / 2 + v_o t_go (eq 27), the unit vector
e = [sin th cos ph, sin th sin ph, cos th] and r_o = r_p + L_p e with r_p = start + l_p h,
h the unit vector start -> goal (eq 28: the third component +L_p cos th, in NED, where +z is
down), v_o = -v_o e and a_o = -a_o e (eq 29). Streams: ``default_rng(seed)``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from hexavoid.campaign.montecarlo import Encounter, draw_encounter
from hexavoid.campaign.spec import CampaignSpec, load_campaign_spec

ONE_DRAW = ["draw.count=drawn", "draw.fov_exclusion=none"]  # the stream's first draw, as it is


def by_hand(u: list[float], start: np.ndarray, goal: np.ndarray) -> dict[str, Any]:
    """eqs 26-29 of the six uniforms ``u`` with sim3's ranges and v_avg = 3.5 m/s."""
    l_p, v_o, a_o = 0.0 + 25.0 * u[0], 2.0 + 4.0 * u[1], 0.0 + 2.0 * u[2]
    th, ph = math.radians(0.0 + 180.0 * u[3]), math.radians(0.0 + 360.0 * u[4])
    t_go = l_p / 3.5
    L_p = 0.5 * a_o * t_go**2 + v_o * t_go
    e = np.array([math.sin(th) * math.cos(ph), math.sin(th) * math.sin(ph), math.cos(th)])
    r_p = start + l_p * (goal - start) / np.linalg.norm(goal - start)
    return {
        "l_p_m": l_p, "v_o_mps": v_o, "a_o_mps2": a_o, "theta_p_rad": th, "varphi_p_rad": ph,
        "radius_m": 1.0 + 2.0 * u[5], "t_go_s": t_go, "L_p": L_p, "r_p": r_p,
        "r0_ned": r_p + L_p * e, "v0_ned": -v_o * e, "a_ned": -a_o * e,
    }  # fmt: skip


def check(enc: Encounter, want: dict[str, Any]) -> None:
    for name in ("l_p_m", "v_o_mps", "a_o_mps2", "theta_p_rad", "varphi_p_rad", "radius_m",
                 "t_go_s"):  # fmt: skip
        assert getattr(enc, name) == pytest.approx(want[name], rel=1e-12, abs=1e-12), name
    for name in ("r0_ned", "v0_ned", "a_ned"):
        np.testing.assert_allclose(getattr(enc, name), want[name], rtol=1e-12, atol=1e-12,
                                   err_msg=name)  # fmt: skip


def spec_of(sets: list[str]) -> CampaignSpec:
    return load_campaign_spec("sim3", sets)


START, GOAL = np.array([0.0, 0.0, -3.0]), np.array([25.0, 0.0, -3.0])


def test_stream_5_worked_out_in_numbers() -> None:
    """theta_p = 51.4 deg: the obstacle starts 29.4 m below the impact point (NED z > 0) and
    climbs; a mirrored vertical component would start it 29.4 m above, at z = -32.4 m."""
    u = np.random.default_rng(5).random(6).tolist()
    assert u == pytest.approx([0.8050029237453802, 0.8079407897364937, 0.515325561042142,
                               0.2858013800881416, 0.053930702381656426,
                               0.38336888078551823], abs=1e-15)  # fmt: skip
    enc = draw_encounter(np.random.default_rng(5), spec_of(ONE_DRAW))
    assert enc.l_p_m == pytest.approx(20.125073093634505)  # 25 u_0
    assert enc.v_o_mps == pytest.approx(5.231763158945975)  # 2 + 4 u_1
    assert enc.a_o_mps2 == pytest.approx(1.030651122084284)  # 2 u_2
    assert math.degrees(enc.theta_p_rad) == pytest.approx(51.44424841585549)  # 180 u_3
    assert math.degrees(enc.varphi_p_rad) == pytest.approx(19.415052857396313)  # 360 u_4
    assert enc.radius_m == pytest.approx(1.7667377615710365)  # 1 + 2 u_5
    assert enc.t_go_s == pytest.approx(5.750020883895573)  # eq 26: 20.125 / 3.5
    L_p = 0.5 * 1.030651122084284 * 5.750020883895573**2 + 5.231763158945975 * 5.750020883895573
    assert L_p == pytest.approx(47.12082254877524)  # eq 27
    e = (0.737533783891565, 0.2599444611239055, 0.6232758576662445)  # sin cos, sin sin, cos
    np.testing.assert_allclose(enc.r0_ned, (54.878271648115685, 12.248796825156555,
                                            26.3692710880268), rtol=1e-12)  # fmt: skip
    np.testing.assert_allclose(enc.v0_ned, [-5.231763158945975 * c for c in e], rtol=1e-12)
    np.testing.assert_allclose(enc.a_ned, [-1.030651122084284 * c for c in e], rtol=1e-12)
    assert enc.r0_ned[2] > -3.0 + 29.0 and enc.v0_ned[2] < 0.0 and enc.a_ned[2] < 0.0
    assert not enc.excluded and enc.rejected_draws == 0


@pytest.mark.parametrize(
    ("seed", "sets", "goal", "z_side"),
    [
        (8, [], GOAL, -1.0),  # theta_p = 141.9 deg: starts above the impact point, descends
        (6, ["base.uav.goal_ned_m=[15.0, 20.0, -3.0]"], np.array([15.0, 20.0, -3.0]), 1.0),
    ],
)
def test_a_stream_against_the_equations(seed: int, sets: list[str], goal: np.ndarray,
                                        z_side: float) -> None:  # fmt: skip
    """The second stream's goal is off the x axis: the impact point lies along start -> goal
    (h = [0.6, 0.8, 0]), not along x."""
    u = np.random.default_rng(seed).random(6).tolist()
    want = by_hand(u, START, goal)
    enc = draw_encounter(np.random.default_rng(seed), spec_of(ONE_DRAW + sets))
    check(enc, want)
    r_p = np.asarray(want["r_p"])
    assert np.sign(enc.r0_ned[2] - r_p[2]) == z_side == -np.sign(enc.v0_ned[2])
    # eqs 27-29 meet: the obstacle is at the impact point at t_go
    t = enc.t_go_s
    at = np.add(enc.r0_ned, np.multiply(enc.v0_ned, t)) + 0.5 * np.multiply(enc.a_ned, t * t)
    np.testing.assert_allclose(at, r_p, atol=1e-9)


def test_an_excluded_draw_is_redrawn_from_the_next_six_uniforms() -> None:
    """Stream 3 first draws l_p = 2.14 m, t_go = 0.61 s <= 2 s (excluded, Section 6.3): in
    "kept" mode the scenario is the second draw, u_6..u_11, with one rejection counted; in
    "drawn" mode the first draw is the scenario, flagged excluded."""
    u = np.random.default_rng(3).random(12).tolist()
    first = by_hand(u[:6], START, GOAL)
    assert first["t_go_s"] == pytest.approx(0.6117797653116026)
    kept = draw_encounter(np.random.default_rng(3), spec_of(["draw.fov_exclusion=none"]))
    check(kept, by_hand(u[6:], START, GOAL))
    assert kept.rejected_draws == 1 and not kept.excluded
    drawn = draw_encounter(np.random.default_rng(3), spec_of(ONE_DRAW))
    check(drawn, first)
    assert drawn.excluded and drawn.rejected_draws == 1


def test_a_draw_takes_exactly_six_uniforms() -> None:
    """Consecutive draws of one stream: the k-th takes u_6k..u_6k+5."""
    rng, u = np.random.default_rng(9), np.random.default_rng(9).random(18).tolist()
    spec = spec_of(ONE_DRAW)
    for k in range(3):
        check(draw_encounter(rng, spec), by_hand(u[6 * k : 6 * k + 6], START, GOAL))
