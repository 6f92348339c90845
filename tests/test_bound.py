"""The avoidability bound against a brute-force scan written out here: every escape direction
at every delay flown in full by the 100 Hz loop, the separations computed with numpy."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hexavoid.campaign.bound import (
    DELAYS_S,
    bound_of,
    encounter_bound,
    escape_directions,
    obstacle_rows,
)
from hexavoid.sim.inner_loop import fly
from hexavoid.sim.inputs import flight_params
from hexavoid.sim.loop import simulate
from hexavoid.sim.scenario import Scenario, load_scenario


def _encounter(
    r0: list[float], v0: list[float], radius: float, more: tuple[str, ...] = ()
) -> Scenario:
    return load_scenario("sim2", ["guidance.algorithm=none", "duration_s=10",
                                  f"obstacles.0.position_ned_m={r0}",
                                  f"obstacles.0.velocity_ned_mps={v0}",
                                  "obstacles.0.acceleration_ned_mps2=[0.0, 0.0, 0.0]",
                                  f"obstacles.0.radius_m={radius}", *more])  # fmt: skip


def _inputs(sc: Scenario):  # type: ignore[no-untyped-def]
    result = simulate(sc)
    states = np.array(result.trace.states)
    dt = sc.controller.dt_s
    t_d = result.summary["first_detection_time_s"]
    k_d = None if t_d is None else round(t_d / dt)
    return states, k_d, obstacle_rows(sc), flight_params(sc), dt


def _by_hand(sc: Scenario) -> tuple[float, float, float]:
    """(the flight without avoidance's minimum separation, the bound, the slack), scanned."""
    states, k_d, obs, (veh, ctl, B, B_pinv), dt = _inputs(sc)
    r0, v0, a, radius = obs[0, 0:3], obs[0, 3:6], obs[0, 6:9], obs[0, 9]

    def separation(path: np.ndarray, t: np.ndarray) -> np.ndarray:
        centre = r0 + v0 * t[:, None] + 0.5 * a * t[:, None] ** 2
        return np.maximum(0.0, np.linalg.norm(path[:, 0:3] - centre, axis=1) - radius)

    nominal = separation(states, np.arange(len(states)) * dt)

    def flown(k: int, d: np.ndarray) -> float:
        m = sc.n_steps - k
        rows, wrenches, v_ned = np.empty((m, 12)), np.empty((m, 4)), np.empty((m, 3))
        x = states[k].copy()
        end, ok = fly(x, x[0:3] + sc.lidar.range_m * d, float(x[8]), ctl, veh, B, B_pinv, dt,
                      rows, wrenches, v_ned)  # fmt: skip
        if not ok:
            return 0.0
        path = np.vstack([rows, end[None, :]])
        escaped = separation(path, (k + np.arange(m + 1)) * dt).min()
        return float(min(nominal[:k].min(initial=math.inf), escaped))

    held = float(nominal.min())
    if k_d is None:
        return held, held, 2.0 if held > 0 else math.nan
    dirs = escape_directions()
    bound = max([held] + [flown(k_d, d) for d in dirs])
    if held > 0.0:
        return held, bound, 2.0
    slack = math.nan
    for delay in DELAYS_S:
        k = k_d + round(delay / dt)
        if k >= len(states) or not any(flown(k, d) > 0.0 for d in dirs):
            break
        slack = delay
    return held, bound, slack


def _bound(sc: Scenario):  # type: ignore[no-untyped-def]
    return encounter_bound(sc, simulate(sc))


def test_the_escape_directions_are_26_distinct_units_spread_evenly() -> None:
    dirs = escape_directions()
    assert dirs.shape == (26, 3) and np.allclose(np.linalg.norm(dirs, axis=1), 1.0)
    assert len({tuple(np.round(d, 9)) for d in dirs}) == 26
    assert np.allclose(dirs.sum(axis=0), 0.0)  # each one's opposite is there too
    assert {int(np.count_nonzero(d)) for d in dirs} == {1, 2, 3}  # faces, edges, corners


@pytest.mark.parametrize(
    ("case", "r0", "v0", "radius", "more"),
    [
        ("passing far away", [12.0, 14.0, -3.0], [0.0, 2.0, 0.0], 1.0, ()),
        # from behind, outside the 170 deg field of view, faster than the UAV: it touches
        # before any of its points can be seen
        ("first seen touching", [-6.0, 0.0, -3.0], [14.0, 0.0, 0.0], 1.0, ()),
        ("head on", [20.0, 0.0, -3.0], [-3.0, 0.0, 0.0], 1.5, ("guidance.speed_limit_mps=3.5",)),
    ],
)
def test_the_bound_and_slack_equal_the_scan(case, r0, v0, radius, more):  # type: ignore[no-untyped-def]
    sc = _encounter(r0, v0, radius, more)
    held, bound, slack = _by_hand(sc)
    got = _bound(sc)
    assert got.min_separation_m == pytest.approx(bound, abs=1e-9)
    assert got.min_separation_m >= held  # never below the flight without avoidance
    assert (math.isnan(got.slack_s) and math.isnan(slack)) or got.slack_s == slack
    if case == "passing far away":
        assert held > 0.0 and got.slack_s == 2.0
    elif case == "first seen touching":
        assert held == 0.0 and math.isnan(got.slack_s)
    else:
        assert held == 0.0 and 0.0 <= got.slack_s < 2.0 and got.min_separation_m > 0.0


def test_the_bound_is_never_below_the_flight_without_avoidance() -> None:
    from hexavoid.campaign.montecarlo import draw_encounter, encounter_scenario, scenario_rng
    from hexavoid.campaign.spec import load_campaign_spec

    spec = load_campaign_spec("sim3", ["base.duration_s=12", "base.guidance.speed_limit_mps=3.5"])
    for index in range(12):
        enc = draw_encounter(scenario_rng(3, index), spec)
        sc = encounter_scenario(spec, index, enc, "none")
        unavoided = simulate(sc)
        got = encounter_bound(sc, unavoided)
        assert got.min_separation_m >= unavoided.summary["min_separation_m"] - 1e-6


def test_the_flight_without_avoidance_is_one_of_the_family() -> None:
    """A vehicle whose controller has no gain cannot manoeuvre: every escape coasts (here, at
    rest, into an obstacle on a head-on course) while the recorded flight without avoidance
    moves aside at 5 m/s; the bound is that flight's separation, the slack 2 s."""
    from hexavoid.vehicle.control import C_TILT, C_VMAX

    sc = load_scenario("sim2", ["duration_s=4"])
    vehicle = flight_params(sc)
    ctl = vehicle.controller
    still = np.zeros_like(ctl)
    still[C_TILT], still[C_VMAX] = ctl[C_TILT], ctl[C_VMAX]
    dt, n = sc.controller.dt_s, sc.n_steps
    t = np.arange(n) * dt
    states = np.zeros((n, 12))
    states[:, 1] = np.where(t > 0.5, 5.0 * (t - 0.5), 0.0)  # aside, along +y, from 0.5 s
    obstacle = np.array([[6.0, 0.0, 0.0, -2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]])  # head on
    got = bound_of(states, 50, n, obstacle, vehicle._replace(controller=still), dt, 10.0)
    centre = obstacle[0, :3] + obstacle[0, 3:6] * t[:, None]
    held = float((np.linalg.norm(states[:, :3] - centre, axis=1) - 1.0).min())
    assert held > 0.5 and got.min_separation_m == pytest.approx(held, abs=1e-12)
    assert got.slack_s == 2.0
