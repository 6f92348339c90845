"""What a run produces: the 100 Hz trace, its events, the exit status and the summary."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from hexavoid.jit import njit

if TYPE_CHECKING:  # the trace module imports this one; pyarrow only when it is asked for
    import pyarrow as pa
    from matplotlib.figure import Figure

    from hexavoid.sim.trace import Trace

__all__ = ["ExitStatus", "SimResult", "TRACE_COLUMNS"]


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


@njit
def _scan(
    sep: np.ndarray, n_visible: np.ndarray, mode: np.ndarray, speed: np.ndarray
) -> tuple[int, int, np.ndarray, float]:
    """One pass over a trace: the step of the least separation (the first of equals, NaN
    skipped; -1 when every one is NaN), the first step with points seen (-1: none), the step
    indices where avoidance (mode 1) starts and ends, in pairs [start, end), and the largest
    finite speed (NaN: none)."""
    n = sep.shape[0]
    i_min, i_seen, top_speed = -1, -1, math.nan
    edges = np.empty(n + 1, dtype=np.int64)
    n_edges, avoiding = 0, False
    for k in range(n):
        if sep[k] == sep[k] and (i_min < 0 or sep[k] < sep[i_min]):
            i_min = k
        if i_seen < 0 and n_visible[k] > 0:
            i_seen = k
        if (mode[k] == 1) != avoiding:
            edges[n_edges], n_edges, avoiding = k, n_edges + 1, not avoiding
        if math.isfinite(speed[k]) and not speed[k] <= top_speed:
            top_speed = speed[k]
    if avoiding:
        edges[n_edges], n_edges = n, n_edges + 1
    return i_min, i_seen, edges[:n_edges], top_speed


@njit
def _first_at_goal(
    t_s: np.ndarray, x: np.ndarray, y: np.ndarray, z: np.ndarray, speed: np.ndarray,
    goal: np.ndarray, tolerance_m: float, speed_mps: float, after_s: float,
) -> int:  # fmt: skip
    """The first step at or after ``after_s`` within ``tolerance_m`` of the goal and slower
    than ``speed_mps``; -1 when there is none."""
    for k in range(t_s.shape[0]):
        dx, dy, dz = x[k] - goal[0], y[k] - goal[1], z[k] - goal[2]
        near = math.sqrt(dx * dx + dy * dy + dz * dz) <= tolerance_m
        if near and speed[k] < speed_mps and t_s[k] >= after_s - 1e-9:
            return k
    return -1


@dataclass
class SimResult:
    """A finished run. ``trace`` maps each of :data:`TRACE_COLUMNS` to a 100 Hz array (a
    :class:`~hexavoid.sim.trace.Trace`, which computes a column when it is first read)."""

    scenario_name: str
    algorithm: str
    profile: str
    exit_status: ExitStatus
    trace: Trace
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

    @cached_property
    def obstacles(self) -> list[dict[str, Any]]:
        """Per obstacle, in the scenario's order: ``min_separation_m`` and
        ``min_separation_time_s`` (its own surface; None when every state is NaN) and
        ``first_detection_time_s`` (the first frame in which the LiDAR returned one of its
        points; None: never). The truth, computed after the run from the states and the
        obstacles' motion; ``summary.json`` holds it as ``obstacles`` (:meth:`summary_file`),
        the top-level fields being over all of them. Empty for a trace that is not a
        :class:`~hexavoid.sim.trace.Trace`."""
        tr = self.trace
        obstacles = getattr(tr, "obstacles", None)
        if not obstacles:
            return []
        t = tr["t_s"]
        spf, n = tr.steps_per_frame, t.size
        sensed = tr.visible[: -(-n // spf)]  # the frames flown, the one a stop rule ended in too
        out = []
        for i in range(len(obstacles)):
            sep = tr["separation_m"] if len(obstacles) == 1 else tr.separation_of(i)
            i_min, i_seen, _, _ = _scan(sep, np.zeros(n), np.zeros(n), np.zeros(n))
            seen = np.flatnonzero(sensed[:, i] > 0)
            out.append({
                "min_separation_m": round(float(sep[i_min]), 6) if i_min >= 0 else None,
                "min_separation_time_s": round(float(t[i_min]), 6) if i_min >= 0 else None,
                "first_detection_time_s": round(float(t[seen[0] * spf]), 6) if seen.size
                else None,
            })  # fmt: skip
        return out

    @cached_property
    def tracking(self) -> dict[str, Any] | None:
        """The run's confirmed tracks scored against its obstacles after the run (CLEAR-MOT:
        :func:`hexavoid.sim.track_table.tracking_score`): ``confirmed_tracks``,
        ``false_tracks``, ``id_switches``, ``fragmentations``, ``position_rmse_m``, ``mota``
        and the counts they come from (None where undefined: ``position_rmse_m`` without a
        match, ``mota`` when no obstacle was seen). None for a trace without a track log."""
        if getattr(self.trace, "track_log", None) is None:
            return None
        from hexavoid.sim.track_table import tracking_score  # the kernels' module, not needed
        # by the store and figures, which read results without the frame loop

        score = tracking_score(self.trace, self.frame_period_s).as_dict()
        return {k: None if isinstance(v, float) and math.isnan(v) else v for k, v in score.items()}

    def tracks_arrow(self) -> pa.Table:
        """The run's tracks as a pyarrow table (``tracks.parquet``), one row per live track a
        frame: :data:`hexavoid.sim.track_table.TRACK_COLUMNS`."""
        import pyarrow as pa

        from hexavoid.sim.track_table import track_columns

        return pa.table(track_columns(self.trace, self.frame_period_s))

    def summary_file(self) -> dict[str, Any]:
        """What ``summary.json`` holds: :attr:`summary`, per obstacle :attr:`obstacles`, and
        :attr:`tracking`."""
        return {**self.summary, "obstacles": self.obstacles, "tracking": self.tracking}

    def to_arrow(self) -> pa.Table:
        """The 100 Hz trace as a pyarrow table, one column per :data:`TRACE_COLUMNS` entry in
        its units (``t_s`` [s], ``x_ned_m`` [m, NED], ...); ``.to_pandas()`` makes it a frame."""
        import pyarrow as pa

        return pa.table(dict(self.trace))

    def plot(self, kind: str = "trajectory") -> Figure:
        """A matplotlib figure of the run, not saved (``fig.savefig(path)`` writes it):
        ``"trajectory"``, ``"states"`` or ``"estimates"`` (:func:`hexavoid.plots.run.run_figure`;
        ``hexavoid run`` writes all three). Imports matplotlib when first called."""
        from hexavoid.plots.run import run_figure  # the figures build on the result, not in it

        return run_figure(self, kind)

    def _summarise(self) -> dict[str, Any]:
        tr = self.trace
        t = tr["t_s"]
        sep = tr["separation_m"]
        i_min, i_seen, edges, max_speed = _scan(sep, tr["n_visible"], tr["mode"], tr["speed_mps"])
        has_obs = i_min >= 0
        min_sep = float(sep[i_min]) if has_obs else math.inf
        avoid = [[round(float(t[a]), 6), round(float(t[b - 1]) + self.step_s, 6)]
                 for a, b in zip(edges[0::2], edges[1::2], strict=True)]  # fmt: skip
        # goal reached: first time at rest (below goal_speed_mps) within the tolerance of the
        # goal after the last avoidance interval, as the stop rule judges it
        i_goal = _first_at_goal(t, tr["x_ned_m"], tr["y_ned_m"], tr["z_ned_m"], tr["speed_mps"],
                                np.array(self.goal_ned_m), self.goal_tolerance_m,
                                self.goal_speed_mps, avoid[-1][1] if avoid else 0.0)  # fmt: skip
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
            "first_detection_time_s": round(float(t[i_seen]), 6) if i_seen >= 0 else None,
            "avoidance_intervals_s": avoid,
            "goal_reached_time_s": round(float(t[i_goal]), 6) if i_goal >= 0 else None,
            "max_speed_mps": round(max_speed, 6) if math.isfinite(max_speed) else None,
            "duration_s": round(t.size * self.step_s, 6),  # simulated time
            "wall_time_s": round(self.wall_time_s, 6),
        }
