"""Events and states read off one run's trace, and the table helpers of the report."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hexavoid.sim.result import SimResult

__all__ = ["TraceFacts", "facts", "fmt", "vec", "table", "filter_error"]


def fmt(v: float | None, unit: str = "s", nd: int = 2) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "never"
    return f"{v:.{nd}f} {unit}".strip()


def vec(v: np.ndarray, nd: int = 2) -> str:
    return "[" + " ".join(f"{x:.{nd}f}" for x in v) + "]"


@dataclass(frozen=True)
class TraceFacts:
    """Events and states read off one run's trace (times in s, NED in m)."""

    result: SimResult

    def row(self, t_s: float | None) -> int | None:
        if t_s is None:
            return None
        t = self.result.trace["t_s"]
        return min(int(np.searchsorted(t, t_s - 1e-9)), t.size - 1)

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
        spf = round(self.result.frame_period_s / self.result.step_s)
        frame = np.arange(tr["t_s"].size) % spf == 0  # the first 100 Hz row of each frame
        blind = frame & (tr["t_s"] >= t0) & (tr["n_visible"] == 0) & (tr["separation_m"] < range_m)
        hits = np.flatnonzero(blind)
        return int(hits.size), (float(tr["t_s"][hits[0]]) if hits.size else None)


def facts(result: SimResult) -> TraceFacts:
    return TraceFacts(result)


def table(rows: list[tuple[str, str, str, str]]) -> str:
    out = ["| event | paper | ours | why they differ |", "|---|---|---|---|"]
    out += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in rows]
    return "\n".join(out)


def filter_error(f: TraceFacts, t_s: float | None) -> str:
    if t_s is None:
        return ""
    ev, tv = f.est_vel(t_s), f.true_vel(t_s)
    return (
        f"at {t_s:.2f} s the filter's velocity estimate is {vec(ev)} m/s against the true "
        f"{vec(tv)} m/s (error {np.linalg.norm(ev - tv):.2f} m/s)"
    )
