"""One obstacle track: the Kalman filter of eqs 19-22 with its life cycle (Section 4, 6).

It starts at the first detection, runs every LiDAR frame (with the virtual measurement of
eq 22 when nothing is seen), keeps the running maximum of r_s (Section 5), and reports itself
ready for guidance ``delay_steps`` frames after the first detection (Section 6: 5 steps).
"""

from __future__ import annotations

import numpy as np

from hexavoid.estimation.kalman import (
    kf_predict,
    kf_update,
    measurement_matrix,
    transition_matrix,
    virtual_measurement,
)
from hexavoid.params import EstimatorParams

__all__ = ["Track"]


class Track:
    """Filter state of one obstacle, advanced once per LiDAR frame by :meth:`step`."""

    def __init__(self, ep: EstimatorParams, period_s: float, exact_transition: bool) -> None:
        self.params = ep
        self.period_s = period_s
        self.F = transition_matrix(period_s, exact_transition)
        self.H = measurement_matrix()
        self.Q = np.diag(ep.q_diag)
        self.R = np.diag(ep.r_diag_m2)
        self.x = np.array(ep.x0, dtype=float)
        self.P = np.diag(ep.p0_diag).astype(float)
        self.started = False
        self.frames_since_start = -1
        self.radius_max_m = 0.0  # running maximum of |r_o1 - r_o2| / 2
        self.last_nis = np.nan

    @property
    def ready(self) -> bool:
        """Whether guidance may use the estimate (the filter-transient delay has passed)."""
        return self.started and self.frames_since_start >= self.params.delay_steps

    def step(self, centre_ned: np.ndarray | None, radius_m: float) -> None:
        """Advance one frame with the measured centre (None when nothing is seen)."""
        if not self.started:
            if centre_ned is None:
                return
            self.started = True
            self.frames_since_start = 0
            self.radius_max_m = radius_m
            if self.params.init == "first_measurement":
                self.x[0::3] = centre_ned
            if not self.params.update_on_first_detection:
                return
        else:
            self.frames_since_start += 1
        if centre_ned is not None:
            self.radius_max_m = max(self.radius_max_m, radius_m)
            y = np.asarray(centre_ned, dtype=float)
        else:
            y = virtual_measurement(self.x, self.period_s)
        x_prior, P_prior = kf_predict(self.x, self.P, self.F, self.Q)
        self.x, self.P, self.last_nis = kf_update(x_prior, P_prior, y, self.H, self.R)
