"""A worked example of a guidance plugin (docs/plugins.md): climb over a threat.

    hexavoid campaign sim3 --n 200 --plugin climb:ClimbWhenThreatened   # docs/examples on PYTHONPATH

Each frame it predicts the obstacle's straight-line motion from the track (constant
velocity, from the estimate's position and velocity) against the UAV's, finds the time of
closest approach within ``horizon_s`` and, when the predicted miss distance is inside r_s
(the running-max radius + d_sm) plus ``extra_m``, aims over the obstacle: the goal's x, y,
and the altitude of the obstacle's top at that time less ``extra_m``. Else it flies to the
goal at its own altitude.
"""

from __future__ import annotations

import math

import numpy as np

from hexavoid.guidance.contract import Decision, Mode, View


class ClimbWhenThreatened:
    name = "climb"
    horizon_s = 6.0  # how far ahead a threat is looked for [s]
    extra_m = 1.0  # clearance beyond r_s [m]

    def decide(self, view: View) -> Decision:
        track = view.tracks[0]
        if not track.ready:
            return Decision(Mode.GOAL, view.goal_ned)
        est = track.estimate  # eq 19's order: x, vx, ax, y, vy, ay, z, vz, az
        d = est[[0, 3, 6]] - view.r_ned  # obstacle relative to the UAV [m, NED]
        w = est[[1, 4, 7]] - view.v_ned  # its relative velocity [m/s]
        ww = float(w @ w)
        t_ca = 0.0 if ww == 0.0 else min(max(-float(d @ w) / ww, 0.0), self.horizon_s)
        miss = float(np.linalg.norm(d + w * t_ca))
        if miss >= track.r_s_m + self.extra_m or (t_ca == self.horizon_s and miss > 0.0):
            return Decision(Mode.GOAL, view.goal_ned)
        top_z = est[6] + est[7] * t_ca - track.r_s_m - self.extra_m  # NED: up is negative
        aim_z = min(view.r_ned[2], top_z)
        if not math.isfinite(aim_z):
            return Decision(Mode.GOAL, view.goal_ned)
        return Decision(Mode.AVOID, (view.goal_ned[0], view.goal_ned[1], aim_z))
