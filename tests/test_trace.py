"""The trace: every column, computed when first read, agrees with the run's states (eq 1) and
the obstacle's motion; the summary reads its events off the trace."""

from __future__ import annotations

import numpy as np
import pytest

from hexavoid.sim.loop import simulate
from hexavoid.sim.result import TRACE_COLUMNS, ExitStatus, SimResult
from hexavoid.sim.scenario import load_scenario
from hexavoid.vehicle.dynamics import velocity_ned
from hexavoid.world.obstacles import Obstacle


@pytest.fixture(scope="module")
def sim2():
    sc = load_scenario("sim2")
    return sc, simulate(sc).trace


def test_every_column_has_a_row_per_step(sim2) -> None:
    _, tr = sim2
    assert tuple(tr) == tuple(dict(tr)) == TRACE_COLUMNS and len(tr) == len(TRACE_COLUMNS)
    n = tr["t_s"].size
    assert n > 500 and all(tr[name].shape == (n,) for name in TRACE_COLUMNS)
    assert tr["x_ned_m"] is tr["x_ned_m"]  # computed once, then kept
    assert "nope" not in tr
    with pytest.raises(KeyError):
        tr["nope"]


def test_velocity_and_speed_are_eq_1_of_each_state(sim2) -> None:
    _, tr = sim2
    state_names = TRACE_COLUMNS[1:13]
    states = np.column_stack([tr[name] for name in state_names])
    v_ned = np.column_stack([tr[f"v{a}_ned_mps"] for a in "ned"])
    assert np.array_equal(v_ned, np.array([velocity_ned(x) for x in states]))
    assert np.allclose(tr["speed_mps"], np.linalg.norm(states[:, 3:6], axis=1), atol=1e-12)


def test_obstacle_columns_and_separation_follow_its_motion(sim2) -> None:
    sc, tr = sim2
    o = sc.obstacles[0]
    ob = Obstacle(o.radius_m, np.array(o.position_ned_m), np.array(o.velocity_ned_mps),
                  np.array(o.acceleration_ned_mps2), np.zeros((1, 3)))  # fmt: skip
    for k in range(0, tr["t_s"].size, 97):
        t, r_uav = tr["t_s"][k], np.array([tr[f"{a}_ned_m"][k] for a in "xyz"])
        assert np.allclose([tr[f"obs_{a}_ned_m"][k] for a in "xyz"], ob.position(t))
        assert np.allclose([tr[f"obs_v{a}_ned_mps"][k] for a in "xyz"], ob.velocity(t))
        assert [tr[f"obs_a{a}_ned_mps2"][k] for a in "xyz"] == list(o.acceleration_ned_mps2)
        assert tr["separation_m"][k] == pytest.approx(ob.surface_distance(r_uav, t), abs=1e-9)


def test_a_run_without_an_obstacle_has_none_in_its_trace() -> None:
    sc = load_scenario("sim1", ["duration_s=2.0"])
    tr = simulate(sc.model_copy(update={"obstacles": []})).trace
    for name in [n for n in TRACE_COLUMNS if n.startswith("obs_")] + ["separation_m"]:
        assert np.isnan(tr[name]).all(), name


def _result(**columns: np.ndarray) -> SimResult:
    """A run of 10 steps of 0.1 s whose trace is ``columns`` (the rest zero), goal at 0."""
    n = 10
    trace = {name: np.zeros(n) for name in TRACE_COLUMNS}
    trace.update({"t_s": np.arange(n) * 0.1, "speed_mps": np.full(n, 5.0), **columns})
    return SimResult(scenario_name="made", algorithm="proposed", profile="paper",
                     exit_status=ExitStatus.TIME_LIMIT, trace=trace, safety_margin_m=2.0,
                     goal_tolerance_m=0.5, goal_speed_mps=0.5, goal_ned_m=(0.0, 0.0, 0.0),
                     frame_period_s=0.1, step_s=0.1)  # fmt: skip


def test_the_summary_reads_its_events_off_the_trace() -> None:
    mode = np.array(
        [1, 1, 0, 0, 1, 0, 0, 1, 1, 1], dtype=float
    )  # avoids from the start and to the end
    sep = np.array([np.nan, 3.0, 2.5, 1.5, 1.5, 2.0, 0.0, 0.0, 4.0, np.nan])
    seen = np.array([0, 0, 0, 12, 0, 5, 0, 0, 0, 0], dtype=float)
    speed = np.array([5.0, 5.0, 0.1, 0.1, 9.0, 0.1, np.nan, 0.1, 0.2, np.inf])
    s = _result(mode=mode, separation_m=sep, n_visible=seen, speed_mps=speed).summary
    assert s["avoidance_intervals_s"] == [[0.0, 0.2], [0.4, 0.5], [0.7, 1.0]]
    assert (s["min_separation_m"], s["min_separation_time_s"]) == (0.0, 0.6)  # first of equals
    assert s["collided"] and s["margin_violated"] and s["first_detection_time_s"] == 0.3
    assert s["max_speed_mps"] == 9.0  # the finite ones
    assert s["goal_reached_time_s"] is None  # at rest only while avoiding, or before the last


def test_the_goal_is_reached_at_rest_after_the_last_avoidance() -> None:
    mode = np.array([0, 1, 1, 0, 0, 0, 0, 0, 0, 0], dtype=float)
    speed = np.array([0.1, 0.1, 0.1, 0.9, 0.4, 0.1, 0.1, 0.1, 0.1, 0.1])
    x = np.array([0.0, 0.0, 0.0, 0.0, 0.6, 0.3, 0.0, 0.0, 0.0, 0.0])
    s = _result(mode=mode, speed_mps=speed, x_ned_m=x, separation_m=np.full(10, np.nan)).summary
    assert s["goal_reached_time_s"] == 0.5  # 0.3 s: moving; 0.4 s: 0.6 m away
    assert s["min_separation_m"] is None and not s["collided"]
    assert s["first_detection_time_s"] is None and s["avoidance_intervals_s"] == [[0.1, 0.3]]


def test_the_obstacles_rows_are_its_law_to_the_bit() -> None:
    ob = Obstacle(1.5, np.array([10.0, -3.0, -2.0]), np.array([-2.1, 1.3, 0.1]),
                  np.array([-0.5, 0.2, 0.01]), np.zeros((1, 3)))  # fmt: skip
    t_s = np.arange(1234) * 0.01
    assert np.array_equal(ob.position_rows(t_s), ob.position(t_s[:, None]).T)
    assert np.array_equal(ob.velocity_rows(t_s), ob.velocity(t_s[:, None]).T)
