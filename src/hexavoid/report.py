"""The paper-comparison report: every event of Sections 6.1-6.3, the paper's value beside ours.

Pure functions from results to Markdown; every number in the text is read off the traces
and summaries handed in, and each explanation states the measured evidence it rests on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hexavoid.estimation.kalman import (
    measurement_matrix,
    steady_state_error_poles,
    transition_matrix,
)
from hexavoid.sim.result import SimResult
from hexavoid.sim.scenario import Scenario

__all__ = [
    "filter_section",
    "TraceFacts",
    "facts",
    "sim1_section",
    "sim2_section",
    "sim3_section",
    "ablation_section",
    "report",
]


def _fmt(v: float | None, unit: str = "s", nd: int = 2) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "never"
    return f"{v:.{nd}f} {unit}".strip()


def _vec(v: np.ndarray, nd: int = 2) -> str:
    return "[" + " ".join(f"{x:.{nd}f}" for x in v) + "]"


@dataclass(frozen=True)
class TraceFacts:
    """Events and states read off one run's trace (times in s, NED in m)."""

    result: SimResult

    def row(self, t_s: float | None) -> int | None:
        if t_s is None:
            return None
        t = self.result.trace["t_s"]
        return int(min(np.searchsorted(t, t_s - 1e-9), t.size - 1))

    def vec(self, prefix: str, names: tuple[str, str, str], t_s: float | None) -> np.ndarray:
        k = self.row(t_s)
        if k is None:
            return np.full(3, np.nan)
        return np.array([self.result.trace[f"{prefix}{n}"][k] for n in names])

    def meas(self, t_s: float | None) -> np.ndarray:
        return self.vec("meas_", ("x_ned_m", "y_ned_m", "z_ned_m"), t_s)

    def true_pos(self, t_s: float | None) -> np.ndarray:
        return self.vec("obs_", ("x_ned_m", "y_ned_m", "z_ned_m"), t_s)

    def est_pos(self, t_s: float | None) -> np.ndarray:
        return self.vec("est_", ("x_ned_m", "y_ned_m", "z_ned_m"), t_s)

    def est_vel(self, t_s: float | None) -> np.ndarray:
        return self.vec("est_", ("vx_ned_mps", "vy_ned_mps", "vz_ned_mps"), t_s)

    def true_vel(self, t_s: float | None) -> np.ndarray:
        return self.vec("obs_", ("vx_ned_mps", "vy_ned_mps", "vz_ned_mps"), t_s)

    def uav_pos(self, t_s: float | None) -> np.ndarray:
        return self.vec("", ("x_ned_m", "y_ned_m", "z_ned_m"), t_s)

    @property
    def s(self) -> dict[str, Any]:
        return self.result.summary

    @property
    def avoid_start(self) -> float | None:
        iv = self.s["avoidance_intervals_s"]
        return iv[0][0] if iv else None

    @property
    def first_avoid_end(self) -> float | None:
        iv = self.s["avoidance_intervals_s"]
        return iv[0][1] if iv else None

    @property
    def last_avoid_end(self) -> float | None:
        iv = self.s["avoidance_intervals_s"]
        return iv[-1][1] if iv else None

    @property
    def last_seen(self) -> float | None:
        """End of the last frame in which the LiDAR returned points."""
        tr = self.result.trace
        seen = np.flatnonzero(tr["n_visible"] > 0)
        return float(tr["t_s"][seen[-1]]) + 0.01 if seen.size else None

    @property
    def first_contact(self) -> float | None:
        tr = self.result.trace
        hit = np.flatnonzero(tr["separation_m"] <= 0.0)
        return float(tr["t_s"][hit[0]]) if hit.size else None

    def frames_blind_in_range(self, range_m: float) -> tuple[int, float | None]:
        """LiDAR frames after the first detection in which no point came back although part
        of the obstacle was within range, and the first such time."""
        tr = self.result.trace
        t0 = self.s["first_detection_time_s"]
        if t0 is None:
            return 0, None
        frame = np.isclose(np.mod(tr["t_s"] + 1e-9, self.result.frame_period_s), 1e-9, atol=1e-6)
        blind = frame & (tr["t_s"] >= t0) & (tr["n_visible"] == 0) & (tr["separation_m"] < range_m)
        hits = np.flatnonzero(blind)
        return int(hits.size), (float(tr["t_s"][hits[0]]) if hits.size else None)


def facts(result: SimResult) -> TraceFacts:
    return TraceFacts(result)


def _table(rows: list[tuple[str, str, str, str]]) -> str:
    out = ["| event | paper | ours | why they differ |", "|---|---|---|---|"]
    out += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in rows]
    return "\n".join(out)


def _filter_error(f: TraceFacts, t_s: float | None) -> str:
    if t_s is None:
        return ""
    ev, tv = f.est_vel(t_s), f.true_vel(t_s)
    return (
        f"at {t_s:.2f} s the filter's velocity estimate is {_vec(ev)} m/s against the true "
        f"{_vec(tv)} m/s (error {np.linalg.norm(ev - tv):.2f} m/s)"
    )


def sim1_section(r: SimResult) -> str:
    f = facts(r)
    s = f.s
    a = s["first_detection_time_s"]
    ready = None if a is None else a + 0.5
    rows = [
        (
            "A: first detection",
            "2.4 s",
            _fmt(a),
            "same: the sphere's near surface enters the 10 m range at t = 7/3 s, seen at the next "
            "10 Hz frame"
            if a is not None and abs(a - 2.4) < 1e-6
            else "see trace",
        ),
        (
            "A: measured centre r_o,c",
            "[9.98 0 -3] (true [10.8 0 -3])",
            f"{_vec(f.meas(a))} (true {_vec(f.true_pos(a))})",
            "eq 17 on the cap in range: the farthest pair lies on the rim of the cap, so the "
            "centre is biased toward the UAV by about the cap's depth",
        ),
        (
            "A: estimate",
            "still zero",
            f"{_vec(f.est_pos(a))}",
            "the first detection only starts the filter (OPEN-POINTS 12)",
        ),
        (
            "B: filter used, converged",
            "2.9 s, converged",
            f"{_fmt(ready)}, " + _filter_error(f, ready),
            "x0 = 0 with P0 = 0 and R = 1e-8 m^2 (Table 1): the first updates move the position "
            "estimate from 0 to ~10 m and the filter explains that jump as velocity "
            "(OPEN-POINTS 18); five frames are not enough for it to settle",
        ),
        (
            "B: avoidance starts",
            "2.9 s",
            _fmt(f.avoid_start),
            "with the transient velocity estimate the predicted obstacle does not reach the UAV, "
            "so no threat is seen until the estimate has settled"
            if f.avoid_start is not None and f.avoid_start > 2.95
            else "as the paper",
        ),
        (
            "C: back to the goal",
            "4.4 s",
            f"first at {_fmt(f.first_avoid_end)}, last at "
            f"{_fmt(f.last_avoid_end)} ({len(s['avoidance_intervals_s'])} avoidance intervals)",
            "eq 24 extrapolates the UAV's own velocity: one frame of sideways motion clears the "
            "prediction, guidance returns to the goal, the threat reappears: the modes chatter "
            "(OPEN-POINTS 17)",
        ),
        (
            "D: minimum distance",
            "2.9353 m at 6.98 s",
            f"{_fmt(s['min_separation_m'], 'm', 4)} at {_fmt(s['min_separation_time_s'])}",
            "the UAV never builds up a sustained sideways offset: each avoidance frame is undone "
            "by the goal command of the next",
        ),
        (
            "E: goal reached again",
            "8.7 s",
            _fmt(s["goal_reached_time_s"]),
            "stop rule of OPEN-POINTS 23: within the goal tolerance after the last avoidance",
        ),
    ]
    return "## Simulation I: hovering (Section 6.1)\n\n" + _table(rows) + "\n"


def sim2_section(proposed: SimResult, baseline: SimResult, none: SimResult, range_m: float) -> str:
    fp, fb, fn = facts(proposed), facts(baseline), facts(none)
    blind = fp.frames_blind_in_range(range_m)
    sp, sb, sn = fp.s, fb.s, fn.s
    a = sp["first_detection_time_s"]
    t_a = None if a is None else 2.4
    speed_at_a = None if a is None else float(np.linalg.norm(fp.uav_pos(a) - fp.uav_pos(0.0)))
    rows = [
        (
            "A = A': first detection",
            "2.4 s",
            f"{_fmt(a)} (proposed), {_fmt(sb['first_detection_time_s'])} (baseline)",
            f"the literal controller has no speed limit (OPEN-POINTS 13): the UAV has flown "
            f"{_fmt(speed_at_a, 'm', 1)} by then and reaches "
            f"{_fmt(sp['max_speed_mps'], 'm/s', 1)}, "
            f"against the ~3.5 m/s the paper's timeline implies, so it meets the obstacle sooner",
        ),
        (
            "UAV position at 2.4 s",
            "(not given; ~3.5 m/s implies ~8 m)",
            f"{_vec(fp.uav_pos(t_a))}",
            "same cause",
        ),
        (
            "B: proposed avoids",
            "2.9 s",
            _fmt(fp.avoid_start),
            "5 frames after A, once the filter "
            "is used, when a predicted sphere reaches the predicted UAV",
        ),
        (
            "B': baseline avoids",
            "2.6 s",
            _fmt(fb.avoid_start),
            "as soon as the velocity lies in the cone of the measured sphere",
        ),
        (
            "C: proposed minimum distance",
            "2.0733 m at 4.01 s",
            f"{_fmt(sp['min_separation_m'], 'm', 4)} at {_fmt(sp['min_separation_time_s'])}",
            f"at ~{_fmt(sp['max_speed_mps'], 'm/s', 1)} the UAV has little time between the "
            f"threat's detection and the encounter; the LiDAR returned nothing in "
            f"{blind[0]} frame(s) (first at {_fmt(blind[1])}) while the obstacle was within "
            f"range, as the UAV's tilt turned the 30 deg vertical field of view away "
            f"(OPEN-POINTS 20); " + _filter_error(fp, fp.avoid_start),
        ),
        (
            "C': baseline collides",
            "0 m at 4.26 s",
            f"{_fmt(sb['min_separation_m'], 'm', 4)} at {_fmt(sb['min_separation_time_s'])}"
            + (f", contact from {_fmt(fb.first_contact)}" if fb.first_contact is not None else ""),
            "the baseline's outcome depends on the encounter geometry, which the faster UAV "
            "changes (see the speed-limit variant below)",
        ),
        (
            "D: proposed back to the goal",
            "4.1 s",
            _fmt(fp.last_avoid_end),
            f"{len(sp['avoidance_intervals_s'])} avoidance interval(s) (OPEN-POINTS 17)",
        ),
        (
            "E: obstacle leaves the LiDAR",
            "6.6 s",
            _fmt(fp.last_seen),
            "the fast UAV passes the obstacle earlier; afterwards eq 22's virtual measurement "
            "carries the estimate on its last acceleration",
        ),
        (
            "F: proposed reaches the goal",
            "9.08 s",
            _fmt(sp["goal_reached_time_s"]),
            "the unlimited PD overshoots the goal and returns (OPEN-POINTS 13)",
        ),
        (
            "no avoidance at all (`none`)",
            "(not in the paper)",
            f"minimum {_fmt(sn['min_separation_m'], 'm', 4)} at "
            f"{_fmt(sn['min_separation_time_s'])}",
            "the reference for what avoidance bought",
        ),
    ]
    return "## Simulation II: waypoint guidance (Section 6.2)\n\n" + _table(rows) + "\n"


def sim3_section(summary: dict[str, Any] | None, n_requested: int) -> str:
    head = "## Simulation III: Monte Carlo (Section 6.3)\n\n"
    if summary is None:
        return head + "Not run (the campaign was skipped).\n"
    out = [
        head,
        "| algorithm | cases | margin kept (>= d_sm) | 95 % CI | collision-free | "
        "95 % CI | min separation: min / p05 / median [m] | failed runs |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, a in summary.get("algorithms", {"": summary}).items():
        ms = a["min_separation_m"]
        out.append(
            f"| {name} | {a['n_scenarios']} | {a['margin_kept_rate']:.3f} | "
            f"[{a['margin_kept_rate_ci95'][0]:.3f}, {a['margin_kept_rate_ci95'][1]:.3f}] | "
            f"{a['collision_free_rate']:.3f} | [{a['collision_free_rate_ci95'][0]:.3f}, "
            f"{a['collision_free_rate_ci95'][1]:.3f}] | {ms['min']:.2f} / {ms['p05']:.2f} / "
            f"{ms['median']:.2f} | {a['n_failed']} |"
        )
    out.append(
        f"\nThe paper: 500 of 500 cases keep the minimum separation above d_sm = 2 m. Ours: "
        f"{summary['n_scenarios']} cases kept after exclusion ({summary['n_rejected_draws']} "
        f"draws rejected). OPEN-POINTS 24: with a 10 m range, obstacles at 2-6 m/s plus up to "
        f"2 m/s^2 and a tilt-limited lateral acceleration of g tan 20 deg = 3.57 m/s^2, part of "
        f"these encounters cannot be kept beyond 2 m by any manoeuvre started at first "
        f"detection, so the rate measures the method together with what physics allows; the "
        f"`none` row shows how many encounters were never dangerous.\n"
    )
    return "\n".join(out)


def ablation_section(rows: list[tuple[str, str, SimResult]]) -> str:
    """Single-choice variants of the paper profile, to show which open point causes what."""
    out = [
        "## What each open point costs (variants of the paper profile, one change each)\n",
        "| scenario | change | min separation [m] | at [s] | avoidance intervals | "
        "max speed [m/s] |",
        "|---|---|---|---|---|---|",
    ]
    for scen, change, r in rows:
        s = r.summary
        out.append(
            f"| {scen} | {change} | {_fmt(s['min_separation_m'], '', 3)} | "
            f"{_fmt(s['min_separation_time_s'], '')} | "
            f"{len(s['avoidance_intervals_s'])} | {_fmt(s['max_speed_mps'], '', 2)} |"
        )
    return "\n".join(out) + "\n"


def filter_section(sc: Scenario) -> str:
    """What Table 1's Q and R make of the filter, from its steady-state error poles."""
    ep, dt = sc.estimator, sc.lidar.period_s
    F = transition_matrix(dt, sc.guidance.exact_transition)
    poles = steady_state_error_poles(F, measurement_matrix(), np.diag(ep.q_diag),
                                     np.diag(ep.r_diag_m2))  # fmt: skip
    worst = poles[np.argmax(np.abs(poles))]
    frames_100 = math.log(100.0) / -math.log(abs(worst)) if 0 < abs(worst) < 1 else math.inf
    return (
        "## The filter of Table 1\n\n"
        f"With Table 1's Q and R the converged filter's error dynamics `(I - K H) F` have the "
        f"poles {', '.join(f'{p:.3f}' for p in np.unique(poles.real.round(3)))} (the same on "
        f"each axis, computed "
        f"from the discrete Riccati equation). The pole at {worst.real:.3f} makes an estimation "
        f"error flip sign every frame and shrink by only {100 * (1 - abs(worst)):.0f} % a frame: "
        f"an error takes {frames_100:.0f} frames ({frames_100 * dt:.1f} s) to fall a hundredfold. "
        f"With x0 = 0 the first measurement is an error of the obstacle's whole distance, "
        f"which the filter turns into velocity and acceleration errors far larger than the "
        f"obstacle's motion (the tables above give them at B); the "
        f"{ep.delay_steps}-frame delay before guidance uses the filter is far shorter than "
        f"their decay, so guidance reads an estimate that still swings from frame to frame, "
        f"and its decision (threat / no threat) swings with it.\n"
    )


def report(sections: list[str], figures: list[tuple[str, str]]) -> str:
    head = (
        "# hexavoid: Park & Cho (2020) reproduced with the `paper` profile\n\n"
        "Every value in the 'ours' columns is measured by `hexavoid paper` from the runs beside "
        "this file. The `paper` profile is the literal reading of the paper's equations "
        "(`docs/open-points.md` lists each choice); it is not tuned toward the paper's numbers. "
        "Where the two differ, the reason is given with the evidence from the trace.\n"
    )
    figs = "\n## Figures\n\n" + "\n".join(f"![{cap}]({path})\n\n{cap}\n" for cap, path in figures)
    return head + "\n" + "\n".join(sections) + figs
