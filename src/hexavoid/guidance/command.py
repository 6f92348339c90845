"""From a decision to the autopilot's command: desired position and yaw (Section 5, eq 25).

One object per run keeps what the guidance must remember between frames: the aiming point
it holds (OPEN-POINTS 17) and the last yaw command. It sees the UAV's own state, the LiDAR
measurement and the filter track, never the true obstacle.
"""

from __future__ import annotations

import math

import numpy as np

from hexavoid.estimation.track import Track
from hexavoid.guidance.baseline import baseline_decision
from hexavoid.guidance.options import Algorithm, GuidanceParams, pack_guidance
from hexavoid.guidance.proposed import AVOID, GOAL, proposed_decision

__all__ = ["Guidance", "GOAL", "AVOID"]

_YAW_TO_GOAL_MIN_M = 0.5  # closer than this to the goal, the yaw command is held


class Guidance:
    """Runs once per LiDAR frame and returns ``(mode, r_cmd_ned, psi_cmd)``."""

    def __init__(self, gp: GuidanceParams, goal_ned: np.ndarray, psi0: float) -> None:
        self.params = gp
        self.opts = pack_guidance(gp)
        self.goal = np.asarray(goal_ned, dtype=float)
        self.psi_cmd = psi0
        self.aim = self.goal.copy()
        self.hold_until_s = -math.inf

    def _yaw_to_goal(self, r_uav: np.ndarray) -> float:
        d = self.goal[:2] - r_uav[:2]
        if math.hypot(d[0], d[1]) > _YAW_TO_GOAL_MIN_M:
            self.psi_cmd = math.atan2(d[1], d[0])  # +x_b toward the goal (Section 6.1)
        return self.psi_cmd

    def step(
        self,
        t_s: float,
        r_uav: np.ndarray,
        v_uav: np.ndarray,
        track: Track,
        centre_ned: np.ndarray | None,
        radius_m: float,
    ) -> tuple[int, np.ndarray, float]:
        gp = self.params
        mode, aim, facing = GOAL, self.goal, None
        if gp.algorithm is Algorithm.PROPOSED and track.ready:
            r_s = track.radius_max_m + gp.safety_margin_m  # eq 18 with the running maximum
            mode, aim, _ = proposed_decision(r_uav, v_uav, track.x, r_s, self.opts)
            facing = track.x[0::3]
        elif gp.algorithm is Algorithm.BASELINE and centre_ned is not None:
            r_s = radius_m + gp.safety_margin_m  # eq 18, this frame's sphere
            mode, aim = baseline_decision(r_uav, v_uav, centre_ned, r_s, self.opts)
            facing = centre_ned
        if mode == GOAL:
            aim = self.goal
        if mode == AVOID:
            self.aim = aim
            self.hold_until_s = t_s + gp.avoid_hold_s
        elif t_s < self.hold_until_s - 1e-9:  # OPEN-POINTS 17: keep avoiding a while
            mode, aim = AVOID, self.aim
        if mode == AVOID and facing is not None:
            # eq 25 with atan2 (OPEN-POINTS 3): the LiDAR faces the obstacle's centre
            self.psi_cmd = math.atan2(facing[1] - r_uav[1], facing[0] - r_uav[0])
            return mode, aim, self.psi_cmd
        return mode, aim, self._yaw_to_goal(r_uav) if mode == GOAL else self.psi_cmd
