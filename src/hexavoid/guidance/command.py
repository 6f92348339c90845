"""From a decision to the autopilot's command: desired position and yaw (Section 5, eq 25).

Guidance remembers, between frames, the yaw command and the aiming point it holds
(OPEN-POINTS 17): ``memory`` (8,) = [psi_cmd, hold_until_s, aim_x, aim_y, aim_z, and
robust's avoiding flag, held candidate and frames decided (guidance/robust.py)]. It sees
the UAV's own state, the LiDAR measurement and the filter track, never the true obstacle.
"""

from __future__ import annotations

import math

import numpy as np

from hexavoid.guidance.baseline import baseline_decision
from hexavoid.guidance.options import G_ROBUST
from hexavoid.guidance.proposed import AVOID, GOAL, proposed_decision
from hexavoid.guidance.registry import A_BASELINE, A_PROPOSED, A_ROBUST, entry
from hexavoid.guidance.robust import goal_command, robust_decision
from hexavoid.jit import copy_into, njit

__all__ = ["guidance_step", "yaw_command", "new_memory", "algorithm_code", "GOAL", "AVOID"]

_YAW_TO_GOAL_MIN_M = 0.5  # closer than this to the goal, the yaw command is held


def algorithm_code(algorithm: str) -> int:
    """The branch of :func:`guidance_step` that flies ``algorithm`` (the registry's code)."""
    return entry(algorithm).code


def new_memory(psi0_rad: float) -> np.ndarray:
    """Guidance memory at the start: yaw command = the initial yaw, nothing held."""
    return np.array([psi0_rad, -np.inf, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0])


@njit
def guidance_step(
    algorithm: int, t_s: float, r_uav: np.ndarray, v_uav: np.ndarray, xhat: np.ndarray,
    ready: bool, radius_max_m: float, seen: bool, centre_ned: np.ndarray, radius_m: float,
    safety_margin_m: float, hold_s: float, opts: np.ndarray, goal_ned: np.ndarray,
    memory: np.ndarray,
) -> tuple[int, np.ndarray, float]:  # fmt: skip
    """One frame: ``(mode, r_cmd_ned, psi_cmd)``, updating ``memory`` in place."""
    mode, aim, to_goal = GOAL, goal_ned, goal_ned
    facing, fx, fy = False, 0.0, 0.0
    if algorithm == A_ROBUST:
        to_goal = goal_command(r_uav, v_uav, goal_ned, opts[G_ROBUST:])
        if ready:
            r_s = radius_max_m + safety_margin_m
            mode, aim = robust_decision(r_uav, v_uav, xhat, r_s, goal_ned, memory,
                                        opts[G_ROBUST:])  # fmt: skip
            facing, fx, fy = True, xhat[0], xhat[3]
    if algorithm == A_PROPOSED and ready:
        r_s = radius_max_m + safety_margin_m  # eq 18 with the running maximum
        mode, aim, _ = proposed_decision(r_uav, v_uav, xhat, r_s, opts)
        facing, fx, fy = True, xhat[0], xhat[3]
    elif algorithm == A_BASELINE and seen:
        r_s = radius_m + safety_margin_m  # eq 18, this frame's sphere
        mode, aim = baseline_decision(r_uav, v_uav, centre_ned, r_s, opts)
        facing, fx, fy = True, centre_ned[0], centre_ned[1]
    if mode == AVOID:
        copy_into(memory[2:5], aim)
        memory[1] = t_s + hold_s
    elif t_s < memory[1] - 1e-9:  # OPEN-POINTS 17: keep avoiding a while
        mode, aim = AVOID, memory[2:5].copy()
    else:
        aim = to_goal
    return mode, aim, yaw_command(mode, facing, fx, fy, r_uav, goal_ned, memory)


@njit
def yaw_command(mode: int, facing: bool, fx: float, fy: float, r_uav: np.ndarray,
                goal_ned: np.ndarray, memory: np.ndarray) -> float:  # fmt: skip
    """The yaw command [rad] (``memory[0]``, updated): while avoiding and ``facing``, the
    LiDAR faces the point (fx, fy) [m, NED] (the obstacle's centre); toward the goal
    otherwise, held within 0.5 m of it; else the one held."""
    if mode == AVOID:
        if facing:  # eq 25 with atan2 (OPEN-POINTS 3): the LiDAR faces the obstacle's centre
            memory[0] = math.atan2(fy - r_uav[1], fx - r_uav[0])
    else:
        dx, dy = goal_ned[0] - r_uav[0], goal_ned[1] - r_uav[1]
        if math.hypot(dx, dy) > _YAW_TO_GOAL_MIN_M:
            memory[0] = math.atan2(dy, dx)  # +x_b toward the goal (Section 6.1)
    return memory[0]
