"""What a run produces: the 100 Hz trace, its events, the exit status and the summary."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np

__all__ = ["ExitStatus", "SimResult", "TRACE_COLUMNS", "intervals_of"]


class ExitStatus(StrEnum):
    GOAL_REACHED = "goal_reached"  # the stop rule fired (OPEN-POINTS 23)
    TIME_LIMIT = "time_limit"  # duration_s elapsed
    DIVERGED = "diverged"  # the state became NaN or left any sane bound


# Columns of the 100 Hz trace, in order. Frames and units in the names.
TRACE_COLUMNS: tuple[str, ...] = (
    "t_s",
    "x_ned_m", "y_ned_m", "z_ned_m",
    "u_body_mps", "v_body_mps", "w_body_mps",
    "phi_rad", "theta_rad", "psi_rad",
    "p_body_radps", "q_body_radps", "r_body_radps",
    "vn_ned_mps", "ve_ned_mps", "vd_ned_mps", "speed_mps",
    "cmd_x_ned_m", "cmd_y_ned_m", "cmd_z_ned_m", "cmd_psi_rad",
    "thrust_N", "roll_moment_Nm", "pitch_moment_Nm", "yaw_moment_Nm",
    "obs_x_ned_m", "obs_y_ned_m", "obs_z_ned_m",
    "obs_vx_ned_mps", "obs_vy_ned_mps", "obs_vz_ned_mps",
    "obs_ax_ned_mps2", "obs_ay_ned_mps2", "obs_az_ned_mps2",
    "est_x_ned_m", "est_vx_ned_mps", "est_ax_ned_mps2",
    "est_y_ned_m", "est_vy_ned_mps", "est_ay_ned_mps2",
    "est_z_ned_m", "est_vz_ned_mps", "est_az_ned_mps2",
    "meas_x_ned_m", "meas_y_ned_m", "meas_z_ned_m", "meas_r_m", "r_s_m", "n_visible",
    "mode", "separation_m",
)  # fmt: skip


def intervals_of(t_s: np.ndarray, flag: np.ndarray, step_s: float) -> list[list[float]]:
    """Closed-open ``[start, end]`` time intervals [s] over which ``flag`` holds."""
    out: list[list[float]] = []
    if flag.size == 0:
        return out
    f = np.concatenate(([False], flag.astype(bool), [False]))
    edges = np.flatnonzero(np.diff(f.astype(np.int8)))
    for a, b in zip(edges[0::2], edges[1::2], strict=True):
        out.append([round(float(t_s[a]), 6), round(float(t_s[b - 1]) + step_s, 6)])
    return out


@dataclass
class SimResult:
    """A finished run. ``trace`` maps each of :data:`TRACE_COLUMNS` to a 100 Hz array (a
    :class:`~hexavoid.sim.trace.Trace`, which computes a column when it is first read)."""

    scenario_name: str
    algorithm: str
    profile: str
    exit_status: ExitStatus
    trace: Mapping[str, np.ndarray]
    safety_margin_m: float
    goal_tolerance_m: float
    goal_speed_mps: float
    goal_ned_m: tuple[float, float, float]
    frame_period_s: float
    step_s: float
    obstacle_radius_m: float | None = None  # the (first) obstacle's true radius
    wall_time_s: float = 0.0
    message: str = ""
    summary: dict[str, Any] = field(init=False)

    def __post_init__(self) -> None:
        self.summary = self._summarise()

    def _summarise(self) -> dict[str, Any]:
        tr = self.trace
        t = tr["t_s"]
        sep = tr["separation_m"]
        finite = np.isfinite(sep)
        has_obs = bool(finite.any())
        i_min = int(np.nanargmin(sep)) if has_obs else 0
        min_sep = float(sep[i_min]) if has_obs else math.inf
        seen = np.flatnonzero(tr["n_visible"] > 0)
        avoid = intervals_of(t, tr["mode"] == 1, self.step_s)
        # goal reached: first time at rest (below goal_speed_mps) within the tolerance of the
        # goal after the last avoidance interval, as the stop rule judges it
        t_after = avoid[-1][1] if avoid else 0.0
        dx, dy, dz = (tr[f"{a}_ned_m"] - g for a, g in zip("xyz", self.goal_ned_m, strict=True))
        near = np.sqrt(dx * dx + dy * dy + dz * dz) <= self.goal_tolerance_m
        at_rest = tr["speed_mps"] < self.goal_speed_mps
        reached = np.flatnonzero(near & at_rest & (t >= t_after - 1e-9))
        speed = tr["speed_mps"][np.isfinite(tr["speed_mps"])]
        return {
            "scenario": self.scenario_name,
            "algorithm": self.algorithm,
            "profile": self.profile,
            "exit_status": self.exit_status.value,
            "message": self.message,
            "min_separation_m": round(min_sep, 6) if has_obs else None,
            "min_separation_time_s": round(float(t[i_min]), 6) if has_obs else None,
            "collided": bool(has_obs and min_sep <= 0.0),
            "margin_violated": bool(has_obs and min_sep < self.safety_margin_m),
            "safety_margin_m": self.safety_margin_m,
            "first_detection_time_s": round(float(t[seen[0]]), 6) if seen.size else None,
            "avoidance_intervals_s": avoid,
            "goal_reached_time_s": round(float(t[reached[0]]), 6) if reached.size else None,
            "max_speed_mps": round(float(speed.max()), 6) if speed.size else None,
            "duration_s": round(t.size * self.step_s, 6),  # simulated time
            "wall_time_s": round(self.wall_time_s, 6),
        }
