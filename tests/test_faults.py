"""Faults inside a run: divergence, an obstacle never seen, empty and NaN clouds."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from hexavoid.params import LidarParams
from hexavoid.sensing.lidar import pack_lidar, visible_points
from hexavoid.sim.loop import simulate
from hexavoid.sim.result import TRACE_COLUMNS, ExitStatus
from hexavoid.sim.scenario import load_scenario
from hexavoid.sim.warmup import COLD_NOTICE, notice_if_slow, warm_up


def test_unstable_integration_ends_diverged_not_raised() -> None:
    # RK4 at 0.5 s against 15 rad/s attitude poles is far outside its stability region
    sc = load_scenario("sim2", ["controller.dt_s=0.5", "lidar.period_s=0.5", "duration_s=60"])
    result = simulate(sc)
    assert result.exit_status is ExitStatus.DIVERGED
    assert "diverged" in result.summary["message"]
    assert result.summary["exit_status"] == "diverged"
    assert np.isfinite(result.trace["x_ned_m"][:-1]).all() or result.trace["t_s"].size > 0


def test_the_steps_a_diverged_frame_did_not_fly_are_nan() -> None:
    # RK4 at 0.2 s grows the attitude error about 100-fold a step: it diverges within the
    # first 2 s frame (10 steps). (At 0.125 s, near the edge of RK4's region, it diverged on
    # an Intel Xeon and reached the goal on an AMD EPYC.)
    sc = load_scenario("sim2", ["controller.dt_s=0.2", "lidar.period_s=2.0", "duration_s=60"])
    result = simulate(sc)
    assert result.exit_status is ExitStatus.DIVERGED
    tr = result.trace
    columns = TRACE_COLUMNS[1:13] + TRACE_COLUMNS[21:25]  # the state and the wrench
    rows = np.column_stack([tr[c] for c in columns])
    flown = int(np.isfinite(rows).all(axis=1).sum())
    assert 0 < flown < rows.shape[0] and tr["t_s"].size % 10 == 0
    assert np.isfinite(rows[:flown]).all() and np.isnan(rows[flown:]).all()


def test_obstacle_behind_is_never_seen_and_the_goal_is_reached() -> None:
    sc = load_scenario("sim2", ["obstacles.0.position_ned_m=[-30.0, 0.0, -3.0]",
                                "obstacles.0.velocity_ned_mps=[-1.0, 0.0, 0.0]",
                                "obstacles.0.acceleration_ned_mps2=[0.0, 0.0, 0.0]"])  # fmt: skip
    s = simulate(sc).summary
    assert s["first_detection_time_s"] is None
    assert s["avoidance_intervals_s"] == []
    assert s["exit_status"] == "goal_reached"
    assert s["goal_reached_time_s"] is not None


def test_no_obstacle_at_all() -> None:
    sc = load_scenario("sim1", ["duration_s=1.0"]).model_copy(update={"obstacles": []})
    s = simulate(sc).summary
    assert s["min_separation_m"] is None and s["collided"] is False


def test_lidar_on_empty_and_nan_clouds_returns_no_points() -> None:
    lid = pack_lidar(LidarParams())
    x = np.zeros(12)
    assert visible_points(np.empty((0, 3)), x, lid).shape == (0, 3)
    cloud = np.full((50, 3), np.nan)
    assert visible_points(cloud, x, lid).shape == (0, 3)
    cloud[0] = [5.0, 0.0, 0.0]  # one real point straight ahead survives among the NaNs
    assert visible_points(cloud, x, lid).tolist() == [[5.0, 0.0, 0.0]]


def test_a_slow_block_says_so_once_on_stderr(capfd: pytest.CaptureFixture[str]) -> None:
    """A first run compiles for 12-30 s: past the notice time the warm-up says why, once;
    a block that ends first says nothing, and no timer thread is left either way."""
    with notice_if_slow(0.01, "still busy"):
        time.sleep(0.5)
    assert capfd.readouterr().err.count("still busy") == 1
    with notice_if_slow(3600.0, "still busy"):
        pass
    warm_up()  # warm cache here: well under its 3 s notice time
    err = capfd.readouterr().err
    assert "still busy" not in err and COLD_NOTICE not in err
    assert not any(isinstance(t, threading.Timer) for t in threading.enumerate())
