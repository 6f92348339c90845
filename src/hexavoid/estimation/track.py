"""One obstacle track: the Kalman filter of eqs 19-22 with its life cycle (Section 4, 6).

It starts at the first detection, runs every LiDAR frame (with the virtual measurement of
eq 22 when nothing is seen), keeps the running maximum of r_s (Section 5), and reports itself
ready for guidance ``delay_steps`` frames after the first detection (Section 6: 5 steps).

The state of a track is three arrays: the estimate ``x`` (9,), its covariance ``P`` (9, 9)
and ``meta`` (3,) = [started (0 or 1), frames since the start, running max of the radius].
:func:`track_step` advances them in place (compiled, for the loop); :class:`Track` holds them.
"""

from __future__ import annotations

import numpy as np

from hexavoid.estimation.kalman import (
    kf_predict,
    kf_update,
    transition_matrix,
    virtual_measurement,
)
from hexavoid.jit import njit
from hexavoid.params import EstimatorParams

__all__ = ["Track", "track_step", "track_ready", "new_meta", "M_STARTED", "M_FRAMES", "M_RADIUS"]

M_STARTED, M_FRAMES, M_RADIUS = 0, 1, 2


def new_meta() -> np.ndarray:
    """``meta`` of a track not started yet."""
    return np.array([0.0, -1.0, 0.0])


@njit
def track_step(
    x: np.ndarray, P: np.ndarray, meta: np.ndarray, centre_ned: np.ndarray, seen: bool,
    radius_m: float, F: np.ndarray, Q: np.ndarray, R: np.ndarray,
    period_s: float, init_at_first: bool, update_at_first: bool, coast_by_prediction: bool,
) -> None:  # fmt: skip
    """Advance the track one frame in place; ``centre_ned`` counts only when ``seen``. An
    unseen frame updates with eq 22's virtual measurement, or only predicts when
    ``coast_by_prediction`` (``estimator.unseen = "predict"``)."""
    if meta[M_STARTED] == 0.0:
        if not seen:
            return
        meta[M_STARTED], meta[M_FRAMES], meta[M_RADIUS] = 1.0, 0.0, radius_m
        if init_at_first:  # OPEN-POINTS 18
            for k in range(3):
                x[3 * k] = centre_ned[k]
        if not update_at_first:  # OPEN-POINTS 12
            return
    else:
        meta[M_FRAMES] += 1.0
    if seen:
        meta[M_RADIUS] = max(meta[M_RADIUS], radius_m)
        y = centre_ned
    elif coast_by_prediction:
        kf_predict(x, P, F, Q)
        return
    else:
        y = virtual_measurement(x, period_s)
    kf_predict(x, P, F, Q)
    kf_update(x, P, y, R)


@njit
def track_ready(meta: np.ndarray, delay_steps: int) -> bool:
    """Whether guidance may use the estimate (the filter-transient delay has passed)."""
    return meta[M_STARTED] > 0.0 and meta[M_FRAMES] >= delay_steps


class Track:
    """A track's arrays with the matrices of its filter, advanced by :meth:`step`."""

    def __init__(self, ep: EstimatorParams, period_s: float, exact_transition: bool) -> None:
        self.params = ep
        self.period_s = period_s
        self.F = transition_matrix(period_s, exact_transition)
        self.Q = np.diag(ep.q_diag)
        self.R = np.diag(ep.r_diag_m2)
        self.x = np.array(ep.x0, dtype=float)
        self.P = np.diag(ep.p0_diag).astype(float)
        self.meta = new_meta()

    @property
    def started(self) -> bool:
        return bool(self.meta[M_STARTED])

    @property
    def radius_max_m(self) -> float:
        """Running maximum of |r_o1 - r_o2| / 2 [m]."""
        return float(self.meta[M_RADIUS])

    @property
    def ready(self) -> bool:
        return bool(track_ready(self.meta, self.params.delay_steps))

    def step(self, centre_ned: np.ndarray | None, radius_m: float) -> None:
        """Advance one frame with the measured centre (None when nothing is seen)."""
        seen = centre_ned is not None
        c = np.asarray(centre_ned, dtype=float) if seen else np.zeros(3)
        track_step(self.x, self.P, self.meta, c, seen, radius_m, self.F, self.Q, self.R,
                   self.period_s, self.params.init == "first_measurement",
                   self.params.update_on_first_detection,
                   self.params.unseen == "predict")  # fmt: skip
