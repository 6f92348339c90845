"""The Simulation I and II sections and what Table 1's filter does (Sections 6.1, 6.2)."""

from __future__ import annotations

import math

import numpy as np

from hexavoid.estimation.kalman import (
    measurement_matrix,
    steady_state_error_poles,
    transition_matrix,
)
from hexavoid.report.facts import facts, filter_error, fmt, table, vec
from hexavoid.sim.result import SimResult
from hexavoid.sim.scenario import Scenario

__all__ = ["sim1_section", "sim2_section", "filter_section"]


def sim1_section(r: SimResult) -> str:
    f = facts(r)
    s = f.s
    a = s["first_detection_time_s"]
    ready = None if a is None else a + 0.5
    rows = [
        (
            "A: first detection",
            "2.4 s",
            fmt(a),
            "same: the sphere's near surface enters the 10 m range at t = 7/3 s, seen at the next "
            "10 Hz frame"
            if a is not None and abs(a - 2.4) < 1e-6
            else "see trace",
        ),
        (
            "A: measured centre r_o,c",
            "[9.98 0 -3] (true [10.8 0 -3])",
            f"{vec(f.meas(a))} (true {vec(f.true_pos(a))})",
            "eq 17 on the cap in range: the farthest pair lies on the rim of the cap, so the "
            "centre is biased toward the UAV by about the cap's depth",
        ),
        (
            "A: estimate",
            "still zero",
            f"{vec(f.est_pos(a))}",
            "the first detection only starts the filter (OPEN-POINTS 12)",
        ),
        (
            "B: filter used, converged",
            "2.9 s, converged",
            f"{fmt(ready)}, " + filter_error(f, ready),
            "x0 = 0 with P0 = 0 and R = 1e-8 m^2 (Table 1): the first updates move the position "
            "estimate from 0 to ~10 m and the filter explains that jump as velocity "
            "(OPEN-POINTS 18); five frames are not enough for it to settle",
        ),
        (
            "B: avoidance starts",
            "2.9 s",
            fmt(f.avoid_start),
            "with the transient velocity estimate the predicted obstacle does not reach the UAV, "
            "so no threat is seen until the estimate has settled"
            if f.avoid_start is not None and f.avoid_start > 2.95
            else "as the paper",
        ),
        (
            "C: back to the goal",
            "4.4 s",
            f"first at {fmt(f.first_avoid_end)}, last at "
            f"{fmt(f.last_avoid_end)} ({len(s['avoidance_intervals_s'])} avoidance intervals)",
            "eq 24 extrapolates the UAV's own velocity: one frame of sideways motion clears the "
            "prediction, guidance returns to the goal, the threat reappears: the modes chatter "
            "(OPEN-POINTS 17)",
        ),
        (
            "D: minimum distance",
            "2.9353 m at 6.98 s",
            f"{fmt(s['min_separation_m'], 'm', 4)} at {fmt(s['min_separation_time_s'])}",
            "the UAV never builds up a sustained sideways offset: each avoidance frame is undone "
            "by the goal command of the next; which frames avoid depends on rounding, so this "
            "minimum is one draw from a wide spread (see 'How precise is one run's number?')",
        ),
        (
            "E: goal reached again",
            "8.7 s",
            fmt(s["goal_reached_time_s"]),
            "stop rule of OPEN-POINTS 23: within the goal tolerance after the last avoidance",
        ),
    ]
    return "## Simulation I: hovering (Section 6.1)\n\n" + table(rows) + "\n"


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
            f"{fmt(a)} (proposed), {fmt(sb['first_detection_time_s'])} (baseline)",
            f"the literal controller has no speed limit (OPEN-POINTS 13): the UAV has flown "
            f"{fmt(speed_at_a, 'm', 1)} by then and reaches "
            f"{fmt(sp['max_speed_mps'], 'm/s', 1)}, "
            f"against the ~3.5 m/s the paper's timeline implies, so it meets the obstacle sooner",
        ),
        (
            "UAV position at 2.4 s",
            "(not given; ~3.5 m/s implies ~8 m)",
            f"{vec(fp.uav_pos(t_a))}",
            "same cause",
        ),
        (
            "B: proposed avoids",
            "2.9 s",
            fmt(fp.avoid_start),
            "5 frames after A, once the filter "
            "is used, when a predicted sphere reaches the predicted UAV",
        ),
        (
            "B': baseline avoids",
            "2.6 s",
            fmt(fb.avoid_start),
            "as soon as the velocity lies in the cone of the measured sphere",
        ),
        (
            "C: proposed minimum distance",
            "2.0733 m at 4.01 s",
            f"{fmt(sp['min_separation_m'], 'm', 4)} at {fmt(sp['min_separation_time_s'])}",
            f"at ~{fmt(sp['max_speed_mps'], 'm/s', 1)} the UAV has little time between the "
            f"threat's detection and the encounter; the LiDAR returned nothing in "
            f"{blind[0]} frame(s) (first at {fmt(blind[1])}) while the obstacle was within "
            f"range, as the UAV's tilt turned the 30 deg vertical field of view away "
            f"(OPEN-POINTS 20); " + filter_error(fp, fp.avoid_start),
        ),
        (
            "C': baseline collides",
            "0 m at 4.26 s",
            f"{fmt(sb['min_separation_m'], 'm', 4)} at {fmt(sb['min_separation_time_s'])}"
            + (f", contact from {fmt(fb.first_contact)}" if fb.first_contact is not None else ""),
            ("not reproduced: " if fb.first_contact is None else "reproduced: ")
            + "the baseline's outcome depends on the encounter geometry, which the faster UAV "
            "changes; the speed-limited variant below flies the paper's timeline",
        ),
        (
            "D: proposed back to the goal",
            "4.1 s",
            fmt(fp.last_avoid_end),
            f"{len(sp['avoidance_intervals_s'])} avoidance interval(s) (OPEN-POINTS 17)",
        ),
        (
            "E: obstacle leaves the LiDAR",
            "6.6 s",
            fmt(fp.last_seen),
            "the fast UAV meets the obstacle earlier and its tilt turns the field of view away "
            "during the manoeuvre (row C); from then on eq 22's virtual measurement carries the "
            "estimate on its last acceleration",
        ),
        (
            "F: proposed reaches the goal",
            "9.08 s",
            fmt(sp["goal_reached_time_s"]),
            "the unlimited PD overshoots the goal and returns (OPEN-POINTS 13)",
        ),
        (
            "no avoidance at all (`none`)",
            "(not in the paper)",
            f"minimum {fmt(sn['min_separation_m'], 'm', 4)} at {fmt(sn['min_separation_time_s'])}",
            "the reference for what avoidance bought",
        ),
    ]
    return "## Simulation II: waypoint guidance (Section 6.2)\n\n" + table(rows) + "\n"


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
