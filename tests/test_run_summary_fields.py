"""Every field of a run's ``summary.json`` against the run's trace, post-processed here with
plain numpy, for runs whose answers differ: Sim I and Sim II with each algorithm, a collision,
a run cut by its duration, a diverged run and a UAV that starts inside the obstacle."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.parquet as pq
import pytest

from hexavoid.guidance.command import AVOID
from hexavoid.sim.loop import simulate
from hexavoid.sim.output import write_run
from hexavoid.sim.scenario import Scenario, load_scenario

DIVERGED = ["controller.dt_s=0.2", "lidar.period_s=2.0", "duration_s=60"]
CASES: dict[str, tuple[str, list[str]]] = {
    "sim1": ("sim1", []),
    "sim1-baseline": ("sim1", ["guidance.algorithm=baseline"]),
    "sim1-none-collides": ("sim1", ["guidance.algorithm=none"]),
    "sim1-cut-at-5s": ("sim1", ["duration_s=5.0"]),
    "sim2": ("sim2", []),
    "sim2-baseline": ("sim2", ["guidance.algorithm=baseline"]),
    "sim2-none": ("sim2", ["guidance.algorithm=none"]),
    "sim2-diverged": ("sim2", DIVERGED),
}


def r6(x: float) -> float:
    return round(float(x), 6)


def from_trace(sc: Scenario, tr: Any, exit_status: str) -> dict[str, Any]:
    """The summary's events read off the trace's columns, independently of sim/result.py."""
    t, dt, g = tr["t_s"], sc.controller.dt_s, sc.guidance
    n = t.size
    assert np.array_equal(t, np.arange(n) * dt)
    r = np.column_stack([tr["x_ned_m"], tr["y_ned_m"], tr["z_ned_m"]])
    o = np.column_stack([tr["obs_x_ned_m"], tr["obs_y_ned_m"], tr["obs_z_ned_m"]])
    sep = np.maximum(0.0, np.linalg.norm(r - o, axis=1) - sc.obstacles[0].radius_m)
    np.testing.assert_allclose(tr["separation_m"], sep, atol=1e-9, equal_nan=True)
    speed = np.linalg.norm(np.column_stack([tr["vn_ned_mps"], tr["ve_ned_mps"],
                                            tr["vd_ned_mps"]]), axis=1)  # fmt: skip
    np.testing.assert_allclose(tr["speed_mps"], speed, rtol=1e-12, equal_nan=True)
    k_min = int(np.nanargmin(tr["separation_m"]))  # the first of equals
    min_sep = float(tr["separation_m"][k_min])
    seen = np.flatnonzero(tr["n_visible"] > 0)
    edges = np.diff(np.concatenate([[0], (tr["mode"] == AVOID).astype(int), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)  # [start, end)
    avoid = [[r6(a * dt), r6(b * dt)] for a, b in zip(starts, ends, strict=True)]
    after = avoid[-1][1] if avoid else 0.0
    at_rest = (np.linalg.norm(r - np.array(sc.uav.goal_ned_m), axis=1) <= g.goal_tolerance_m) & (
        speed < g.goal_speed_mps
    )
    goal = np.flatnonzero(at_rest & (t >= after - 1e-9))
    finite = speed[np.isfinite(speed)]
    return {
        "scenario": sc.name, "algorithm": g.algorithm, "profile": g.profile,
        "exit_status": exit_status,
        "min_separation_m": r6(min_sep), "min_separation_time_s": r6(t[k_min]),
        "collided": min_sep <= 0.0, "margin_violated": min_sep < g.safety_margin_m,
        "safety_margin_m": g.safety_margin_m,
        "first_detection_time_s": r6(t[seen[0]]) if seen.size else None,
        "avoidance_intervals_s": avoid,
        "goal_reached_time_s": r6(t[goal[0]]) if goal.size else None,
        "max_speed_mps": r6(finite.max()) if finite.size else None,
        "duration_s": r6(n * dt),
    }  # fmt: skip


def exit_status_of(sc: Scenario, tr: Any) -> str:
    """Which of the three ends the trace shows: the stop rule (at the goal, at rest, not
    avoiding, the obstacle's range opening) met at a frame's first step after the first
    frame, which must then be the last step; else a non-finite state; else the whole duration
    flown."""
    n, spf, g = tr["t_s"].size, sc.steps_per_frame, sc.guidance
    assert g.stop_rule == "goal_and_clear"
    r = np.column_stack([tr[f"{a}_ned_m"] for a in "xyz"])
    v = np.column_stack([tr[f"v{a}_ned_mps"] for a in "ned"])
    rel_r = np.column_stack([tr[f"obs_{a}_ned_m"] for a in "xyz"]) - r
    rel_v = np.column_stack([tr[f"obs_v{a}_ned_mps"] for a in "xyz"]) - v
    k = np.arange(spf, n, spf)
    stop = (
        (np.linalg.norm(r[k] - np.array(sc.uav.goal_ned_m), axis=1) <= g.goal_tolerance_m)
        & (np.linalg.norm(v[k], axis=1) < g.goal_speed_mps)
        & (tr["mode"][k] != AVOID)
        & (np.sum(rel_r[k] * rel_v[k], axis=1) > 0.0)
    )
    if stop.any():
        assert k[np.argmax(stop)] == n - 1  # the run ended where the rule first held
        return "goal_reached"
    states = np.column_stack([tr[c] for c in ("x_ned_m", "u_body_mps", "phi_rad",
                                              "p_body_radps")])  # fmt: skip
    if not np.isfinite(states).all():
        return "diverged"
    assert n == round(sc.duration_s / sc.controller.dt_s)
    return "time_limit"


@pytest.mark.parametrize("case", list(CASES))
def test_every_field_is_what_the_trace_shows(case: str, tmp_path: Path) -> None:
    name, sets = CASES[case]
    sc = load_scenario(name, sets)
    t0 = time.perf_counter()
    res = simulate(sc)
    elapsed = time.perf_counter() - t0
    tr, s = res.trace, res.summary
    want = from_trace(sc, tr, exit_status_of(sc, tr))
    n, spf = tr["t_s"].size, sc.steps_per_frame
    if want["exit_status"] == "diverged":
        t_end = n * sc.controller.dt_s
        first_bad = float(tr["t_s"][np.flatnonzero(~np.isfinite(tr["x_ned_m"]))[0]])
        assert t_end - sc.lidar.period_s < first_bad <= t_end  # in the last frame flown
        assert n % spf == 0
        want["message"] = (
            f"state diverged between t={t_end - sc.lidar.period_s:.2f} s and t={t_end:.2f} s"
        )
    else:
        want["message"] = ""
    assert set(s) == set(want) | {"wall_time_s"}
    assert {k: s[k] for k in want} == want
    assert s["wall_time_s"] == r6(res.wall_time_s) and 0.0 < s["wall_time_s"] <= elapsed + 1e-6
    write_run(res, tmp_path)
    on_disk = json.loads((tmp_path / "summary.json").read_text(encoding="utf-8"))
    # the same fields, strict JSON, and the one obstacle's own: the summary's, over all
    own = {k: want[k] for k in ("min_separation_m", "min_separation_time_s",
                                "first_detection_time_s")}  # fmt: skip
    tracking = res.tracking
    assert tracking is not None
    assert on_disk == json.loads(json.dumps({**s, "obstacles": [own], "tracking": tracking}))
    # one obstacle: it is a ground-truth object in each frame it returned points in
    frames_seen = int(np.count_nonzero(tr["n_visible"][::spf] > 0))
    assert tracking["ground_truth"] == frames_seen
    assert tracking["matches"] + tracking["misses"] == frames_seen
    assert tr.track_log is not None
    assert pq.read_table(tmp_path / "tracks.parquet").num_rows == tr.track_log.shape[0]


def test_the_cases_cover_each_kind_of_answer() -> None:
    """The runs above differ where a wrong rule would show: each exit status, a collision and
    a margin kept, no detection, no avoidance, and avoidance in several intervals."""
    got = {c: simulate(load_scenario(*CASES[c])).summary for c in CASES}
    assert {s["exit_status"] for s in got.values()} == {"goal_reached", "time_limit", "diverged"}
    assert got["sim1-none-collides"]["collided"] and not got["sim1"]["collided"]
    assert not got["sim1-cut-at-5s"]["margin_violated"] and got["sim1"]["margin_violated"]
    assert got["sim2-diverged"]["first_detection_time_s"] is None
    assert got["sim2-none"]["avoidance_intervals_s"] == []
    assert len(got["sim1"]["avoidance_intervals_s"]) > 2
    assert got["sim2-diverged"]["max_speed_mps"] is not None  # the finite steps before it


def test_a_uav_that_starts_inside_the_obstacle() -> None:
    base = load_scenario("sim1", ["duration_s=1.0", "guidance.algorithm=none"])
    ob = base.obstacles[0].model_copy(update={"position_ned_m": base.uav.position_ned_m})
    sc = base.model_copy(update={"obstacles": [ob]})
    res = simulate(sc)
    want = from_trace(sc, res.trace, exit_status_of(sc, res.trace))
    want["message"] = "the UAV starts inside obstacle 0: contact from t = 0"
    assert {k: res.summary[k] for k in want} == want
    assert res.summary["collided"] and res.summary["min_separation_time_s"] == 0.0
