"""The 100 Hz trace of a run, assembled from what the loop recorded."""

from __future__ import annotations

import math

import numpy as np

from hexavoid.frames import dcm, ned_from_body
from hexavoid.jit import njit
from hexavoid.sim.result import TRACE_COLUMNS
from hexavoid.world.obstacles import Obstacle

__all__ = ["assemble_trace", "FRAME_COLUMNS", "FRAME_CMD", "FRAME_EST", "FRAME_MEAS",
           "FRAME_MEAS_R", "FRAME_R_S", "FRAME_N_VISIBLE", "FRAME_MODE"]  # fmt: skip

# What the loop records once per LiDAR frame, repeated over the frame's 100 Hz steps, by the
# first column of each: cmd_x/y/z, cmd_psi (0:4), estimate (4:13), measured centre (13:16),
# measured radius, r_s, n_visible, mode.
FRAME_CMD, FRAME_EST, FRAME_MEAS, FRAME_MEAS_R, FRAME_R_S, FRAME_N_VISIBLE, FRAME_MODE = (
    0, 4, 13, 16, 17, 18, 19
)  # fmt: skip
FRAME_COLUMNS = 20
_N_COLUMNS = len(TRACE_COLUMNS)  # the rows of _trace_rows are these columns, in this order
# the first row of each block of columns
_STATE, _V_NED, _SPEED, _CMD, _WRENCH, _OBS_R, _OBS_V, _OBS_A, _FRAME, _SEP = (
    TRACE_COLUMNS.index(c) for c in (
        "x_ned_m", "vn_ned_mps", "speed_mps", "cmd_x_ned_m", "thrust_N", "obs_x_ned_m",
        "obs_vx_ned_mps", "obs_ax_ned_mps2", "est_x_ned_m", "separation_m",
    )
)  # fmt: skip


@njit
def _trace_rows(
    states: np.ndarray, wrenches: np.ndarray, frames: np.ndarray, spf: int, dt_s: float,
    obstacle: tuple,
) -> np.ndarray:  # fmt: skip
    """The trace as the rows of one array (len(TRACE_COLUMNS), n), in one pass over the steps.
    ``obstacle`` = (r (n, 3), v (n, 3), a (3,), radius, present); with none, its columns are
    NaN."""
    r_obs, v_obs, a, radius, present = obstacle
    n = states.shape[0]
    out = np.empty((_N_COLUMNS, n))
    for k in range(n):
        x, f = states[k], k // spf
        out[0, k] = k * dt_s
        for i in range(12):
            out[_STATE + i, k] = x[i]
        vn, ve, vd = ned_from_body(dcm(x[6], x[7], x[8]), x[3], x[4], x[5])  # eq 1
        out[_V_NED, k], out[_V_NED + 1, k], out[_V_NED + 2, k] = vn, ve, vd
        out[_SPEED, k] = math.sqrt(vn * vn + ve * ve + vd * vd)
        for i in range(4):
            out[_CMD + i, k] = frames[f, FRAME_CMD + i]
            out[_WRENCH + i, k] = wrenches[k, i]
        for i in range(FRAME_COLUMNS - FRAME_EST):  # estimate ... mode
            out[_FRAME + i, k] = frames[f, FRAME_EST + i]
        if not present:
            out[_OBS_R : _OBS_A + 3, k] = np.nan
            out[_SEP, k] = np.nan
            continue
        for i in range(3):
            out[_OBS_R + i, k] = r_obs[k, i]
            out[_OBS_V + i, k] = v_obs[k, i]
            out[_OBS_A + i, k] = a[i]
        dx, dy, dz = x[0] - r_obs[k, 0], x[1] - r_obs[k, 1], x[2] - r_obs[k, 2]
        gap = math.sqrt(dx * dx + dy * dy + dz * dz) - radius
        out[_SEP, k] = 0.0 if gap <= 0.0 else gap  # separation: 0 at contact (NaN stays)
    return out


def assemble_trace(
    obstacles: list[Obstacle], states: np.ndarray, wrenches: np.ndarray, frames: np.ndarray,
    steps_per_frame: int, dt_s: float,
) -> dict[str, np.ndarray]:  # fmt: skip
    """Columns named by :data:`TRACE_COLUMNS`, one row per 100 Hz step of ``states``; the
    obstacle's are those of the first obstacle."""
    if obstacles:
        ob, t_s = obstacles[0], (np.arange(states.shape[0]) * dt_s)[:, None]
        obstacle = (ob.position(t_s), ob.velocity(t_s), ob.a_ned, ob.radius_m, True)
    else:
        empty = np.empty((0, 3))
        obstacle = (empty, empty, np.zeros(3), 0.0, False)
    rows = _trace_rows(states, wrenches, frames, steps_per_frame, dt_s, obstacle)
    return dict(zip(TRACE_COLUMNS, rows, strict=True))
