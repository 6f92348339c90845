"""A run's tracks after the run: the long-format table (``tracks.parquet``) and their score
against the truth (``summary.json``'s ``tracking``).

Both read the trace's track log (:attr:`hexavoid.sim.trace.Trace.track_log`, each live slot's
row in each frame flown) and nothing is fed back. The score
(:func:`~hexavoid.estimation.scoring.score_tracks`) takes each obstacle's true centre at each
frame's time, counts an obstacle as present in a frame when the LiDAR returned any of its
points then (the loop's ``visible``), and takes the confirmed tracks' estimated centres as
its hypotheses.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from hexavoid.estimation.scoring import TrackingScore, score_tracks
from hexavoid.estimation.tracker import CONFIRMED
from hexavoid.sim.frame import (
    TL_CLUSTER,
    TL_EST,
    TL_FRAME,
    TL_ID,
    TL_RADIUS,
    TL_STATUS,
    TL_USED,
    TL_VAR,
)

if TYPE_CHECKING:
    from hexavoid.sim.trace import Trace

__all__ = ["TRACK_COLUMNS", "track_columns", "tracking_score", "MATCH_M"]

MATCH_M = 1.0  # [m] beyond an obstacle's radius, a track's centre no longer matches it

_STATE = ("x_ned_m", "vx_ned_mps", "ax_ned_mps2", "y_ned_m", "vy_ned_mps", "ay_ned_mps2",
          "z_ned_m", "vz_ned_mps", "az_ned_mps2")  # eq 19's order  # fmt: skip
_VARIANCE = ("x_ned_m2", "vx_ned_m2ps2", "ax_ned_m2ps4", "y_ned_m2", "vy_ned_m2ps2",
             "ay_ned_m2ps4", "z_ned_m2", "vz_ned_m2ps2", "az_ned_m2ps4")  # fmt: skip
# one row per live track a frame: when, which, its status (1 tentative, 2 confirmed), the
# cluster that fed it that frame (-1: none, it coasted), its running max radius, whether
# guidance used it, its estimate and its covariance's diagonal
TRACK_COLUMNS: tuple[str, ...] = (
    "t_s", "frame", "track_id", "status", "cluster", "radius_max_m", "used",
    *(f"est_{c}" for c in _STATE), *(f"var_{c}" for c in _VARIANCE),
)  # fmt: skip


def _log(trace: Trace) -> np.ndarray:
    log = trace.track_log
    if log is None:
        raise ValueError("this trace keeps no track log")
    return log


def track_columns(trace: Trace, frame_period_s: float) -> dict[str, np.ndarray]:
    """The columns :data:`TRACK_COLUMNS` of the run's tracks, one row per live track a frame,
    frame after frame, slot after slot."""
    rows = _log(trace)
    frame = rows[:, TL_FRAME].astype(np.int64)
    cols: dict[str, np.ndarray] = {"t_s": frame * frame_period_s, "frame": frame}
    for name, at in (("track_id", TL_ID), ("status", TL_STATUS), ("cluster", TL_CLUSTER)):
        cols[name] = rows[:, at].astype(np.int64)
    cols["radius_max_m"] = rows[:, TL_RADIUS]
    cols["used"] = rows[:, TL_USED] > 0.0
    for i, c in enumerate(_STATE):
        cols[f"est_{c}"] = rows[:, TL_EST + i]
    for i, c in enumerate(_VARIANCE):
        cols[f"var_{c}"] = rows[:, TL_VAR + i]
    return cols


def tracking_score(trace: Trace, frame_period_s: float, match_m: float = MATCH_M) -> TrackingScore:
    """The run's confirmed tracks scored against its obstacles (module doc)."""
    rows = _log(trace)
    n_frames = -(-trace["t_s"].size // trace.steps_per_frame)  # the one a stop rule ended in too
    t_f = np.arange(n_frames) * frame_period_s
    obstacles = trace.obstacles
    truth = np.empty((n_frames, len(obstacles), 3))
    for i, ob in enumerate(obstacles):
        truth[:, i] = ob.position_rows(t_f).T
    present = np.nan_to_num(trace.visible[:n_frames], nan=0.0) > 0
    return score_tracks(truth, present, np.array([ob.radius_m for ob in obstacles]),
                        rows[:, TL_FRAME].astype(np.int64), rows[:, TL_ID].astype(np.int64),
                        rows[:, TL_EST : TL_EST + 9 : 3], rows[:, TL_STATUS] == CONFIRMED,
                        match_m)  # fmt: skip
