"""The 100 Hz trace of a run, assembled from what the loop recorded."""

from __future__ import annotations

import numpy as np

from hexavoid.jit import njit
from hexavoid.sim.result import TRACE_COLUMNS
from hexavoid.vehicle.dynamics import velocity_ned_into
from hexavoid.world.obstacles import Obstacle

__all__ = ["assemble_trace", "FRAME_COLUMNS"]

# What the loop records once per LiDAR frame, repeated over the frame's 100 Hz steps:
# cmd_x/y/z, cmd_psi (0:4), estimate (4:13), measured centre (13:16), r_s, n_visible, mode.
FRAME_COLUMNS = 19


@njit
def _velocities_ned(states: np.ndarray) -> np.ndarray:
    out = np.empty((states.shape[0], 3))
    for k in range(states.shape[0]):
        velocity_ned_into(states[k], out[k])
    return out


def assemble_trace(
    obstacles: list[Obstacle], states: np.ndarray, wrenches: np.ndarray, frames: np.ndarray,
    steps_per_frame: int, dt_s: float,
) -> dict[str, np.ndarray]:  # fmt: skip
    """Columns named by :data:`TRACE_COLUMNS`, one row per 100 Hz step of ``states``."""
    n = states.shape[0]
    t = np.arange(n) * dt_s
    per_step = np.repeat(frames, steps_per_frame, axis=0)[:n]
    v_ned = _velocities_ned(states)
    if obstacles:
        ob = obstacles[0]
        r_obs, v_obs = ob.position(t[:, None]), ob.velocity(t[:, None])
        a_obs = np.tile(ob.a_ned, (n, 1))
        sep = np.maximum(0.0, np.linalg.norm(states[:, 0:3] - r_obs, axis=1) - ob.radius_m)
    else:
        r_obs = v_obs = a_obs = np.full((n, 3), np.nan)
        sep = np.full(n, np.nan)
    speed = np.linalg.norm(v_ned, axis=1)
    blocks = (t[:, None], states, v_ned, speed[:, None], per_step[:, 0:4], wrenches,
              r_obs, v_obs, a_obs, per_step[:, 4:19], sep[:, None])  # fmt: skip
    columns = [block[:, j] for block in blocks for j in range(block.shape[1])]
    return dict(zip(TRACE_COLUMNS, columns, strict=True))
