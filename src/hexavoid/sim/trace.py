"""The 100 Hz trace of a run, made from what the loop recorded: each column the first time it
is read, so that a campaign, which reads a few of its 51, does not write them all."""

from __future__ import annotations

from collections.abc import Iterator, Mapping

import numpy as np

from hexavoid.sim.result import TRACE_COLUMNS
from hexavoid.world.obstacles import Obstacle

__all__ = ["Trace", "FRAME_COLUMNS", "FRAME_CMD", "FRAME_EST", "FRAME_MEAS",
           "FRAME_MEAS_R", "FRAME_R_S", "FRAME_N_VISIBLE", "FRAME_MODE"]  # fmt: skip

# What the loop records once per LiDAR frame, repeated over the frame's 100 Hz steps, by the
# first column of each: cmd_x/y/z, cmd_psi (0:4), estimate (4:13), measured centre (13:16),
# measured radius, r_s, n_visible, mode.
FRAME_CMD, FRAME_EST, FRAME_MEAS, FRAME_MEAS_R, FRAME_R_S, FRAME_N_VISIBLE, FRAME_MODE = (
    0, 4, 13, 16, 17, 18, 19
)  # fmt: skip
FRAME_COLUMNS = 20


def _span(first: str, last: str) -> tuple[str, ...]:
    return TRACE_COLUMNS[TRACE_COLUMNS.index(first) : TRACE_COLUMNS.index(last) + 1]


# where each column comes from: a column of the states, of the NED velocities the flight
# recorded, of the wrenches or of the frames, or the obstacle's motion
_STATE = {name: i for i, name in enumerate(_span("x_ned_m", "r_body_radps"))}
_WRENCH = {name: i for i, name in enumerate(_span("thrust_N", "yaw_moment_Nm"))}
_FRAME = {name: FRAME_CMD + i for i, name in enumerate(_span("cmd_x_ned_m", "cmd_psi_rad"))}
_FRAME.update({name: FRAME_EST + i for i, name in enumerate(_span("est_x_ned_m", "mode"))})
_NED_VELOCITY = {name: i for i, name in enumerate(_span("vn_ned_mps", "vd_ned_mps"))}
_OBSTACLE = {  # the obstacle's position, velocity and acceleration by axis
    name: (law, i) for i, a in enumerate("xyz") for law, name in (
        ("r", f"obs_{a}_ned_m"), ("v", f"obs_v{a}_ned_mps"), ("a", f"obs_a{a}_ned_mps2"))
}  # fmt: skip


class Trace(Mapping[str, np.ndarray]):
    """The columns :data:`TRACE_COLUMNS` of a run, one row per 100 Hz step of ``states``: a
    read-only mapping whose columns are computed when first read, then kept. The obstacle's
    columns (``obs_*``) are those of the first of ``obstacles`` (NaN with none), one body
    throughout (the nearest would jump from one body to another); the separation is the
    least distance from the UAV to any obstacle's surface, 0 at contact
    (:meth:`separation_of`: one obstacle's).
    ``visible`` (frames, obstacles): each obstacle's count of returned points in each frame
    (the loop's; NaN where not sensed)."""

    def __init__(self, obstacles: list[Obstacle], states: np.ndarray, wrenches: np.ndarray,
                 velocities_ned: np.ndarray, frames: np.ndarray, steps_per_frame: int,
                 dt_s: float, visible: np.ndarray | None = None,
                 track_log: np.ndarray | None = None) -> None:  # fmt: skip
        self.obstacles = list(obstacles)
        self._obstacle = self.obstacles[0] if self.obstacles else None
        self._states, self._wrenches = states, wrenches
        self._track_log = track_log
        self._velocities_ned, self._frames = velocities_ned, frames
        self.steps_per_frame, self._dt_s = steps_per_frame, dt_s
        n_frames = frames.shape[0]
        self.visible = np.full((n_frames, len(self.obstacles)), np.nan) if visible is None \
            else visible  # fmt: skip
        self._columns: dict[str, np.ndarray] = {}

    def separation_of(self, i: int) -> np.ndarray:
        """The distance [m] from the UAV to obstacle ``i``'s surface at each step, 0 at
        contact (NaN where the state is): the truth, computed from the states and the
        obstacle's motion, never fed back."""
        ob = self.obstacles[i]
        if i == 0:  # the obs_* columns, kept
            c = [self[f"obs_{a}_ned_m"] for a in "xyz"]
        else:
            c = list(ob.position_rows(self["t_s"]))
        dx, dy, dz = (self[a + "_ned_m"] - ci for a, ci in zip("xyz", c, strict=True))
        gap = np.sqrt(dx * dx + dy * dy + dz * dz) - ob.radius_m
        return np.where(gap <= 0.0, 0.0, gap)  # 0 at contact; NaN stays NaN

    def __getitem__(self, name: str) -> np.ndarray:
        column = self._columns.get(name)
        if column is None:
            column = self._columns[name] = self._column(name)
        return column

    def __iter__(self) -> Iterator[str]:
        return iter(TRACE_COLUMNS)

    def __len__(self) -> int:
        return len(TRACE_COLUMNS)

    def __contains__(self, name: object) -> bool:
        return name in TRACE_COLUMNS

    @property
    def states(self) -> np.ndarray:
        """The UAV's state (steps, 12) at the start of each step, as the loop recorded it
        (a read-only view; the state columns are its columns)."""
        view = self._states.view()
        view.flags.writeable = False
        return view

    @property
    def track_log(self) -> np.ndarray | None:
        """A row for each live track in each frame flown, frame after frame (rows,
        ``sim.frame.TRACK_LOG_COLUMNS``: the frame, the track's id, status, the cluster that
        fed it or -1, running max radius, used by guidance, its estimate and its covariance
        diagonal), read only; None when the run kept none."""
        if self._track_log is None:
            return None
        view = self._track_log.view()
        view.flags.writeable = False
        return view

    def _column(self, name: str) -> np.ndarray:
        n = self._states.shape[0]
        if name in _STATE:
            return self._states[:, _STATE[name]].copy()
        if name in _WRENCH:
            return self._wrenches[:, _WRENCH[name]].copy()
        if name in _FRAME:  # each frame's value over its steps
            return np.repeat(self._frames[:, _FRAME[name]], self.steps_per_frame)[:n]
        if name in _NED_VELOCITY:
            return self._velocities_ned[:, _NED_VELOCITY[name]].copy()
        if name == "speed_mps":
            vn, ve, vd = (self[c] for c in _NED_VELOCITY)
            return np.sqrt(vn * vn + ve * ve + vd * vd)
        if name == "t_s":
            return np.arange(n) * self._dt_s
        ob = self._obstacle
        if name in _OBSTACLE:
            if ob is None:
                return np.full(n, np.nan)
            law, axis = _OBSTACLE[name]
            if law == "a":
                return np.full(n, ob.a_ned[axis])
            motion = (ob.position_rows if law == "r" else ob.velocity_rows)(self["t_s"])
            columns = [c for c, (of, _) in _OBSTACLE.items() if of == law]
            self._columns.update(zip(columns, motion, strict=True))
            return self._columns[name]
        if name == "separation_m":
            if ob is None:
                return np.full(n, np.nan)
            least = self.separation_of(0)
            for i in range(1, len(self.obstacles)):
                least = np.minimum(least, self.separation_of(i))  # NaN stays NaN
            return least
        raise KeyError(name)
