"""From a decision to the autopilot's command: desired position and yaw (Section 5, eq 25).

Guidance remembers, between frames, the yaw command and the aiming point it holds
(OPEN-POINTS 17): ``memory`` (8,) = [psi_cmd, hold_until_s, aim_x, aim_y, aim_z, and
robust's avoiding flag, held candidate and frames decided (guidance/robust.py)]. It sees
the UAV's own state, the LiDAR's measured spheres (one a cluster) and the tracks, never the
true obstacles. Each algorithm avoids every track (issue 16): ``proposed`` builds the cone of
the most imminent threat and prunes its aiming points against every track; ``baseline`` the
nearest measured sphere whose cone holds the velocity; ``robust`` the least predicted gap over
all tracks. With one track (one sphere) each is the single-obstacle rule, bit for bit.
"""

from __future__ import annotations

import math

import numpy as np

from hexavoid.estimation.track import M_RADIUS
from hexavoid.guidance.baseline import baseline_over
from hexavoid.guidance.options import G_ROBUST
from hexavoid.guidance.proposed import AVOID, GOAL, proposed_over
from hexavoid.guidance.registry import A_BASELINE, A_PROPOSED, A_ROBUST, entry
from hexavoid.guidance.robust import goal_command, robust_over
from hexavoid.jit import copy_into, njit

__all__ = [
    "guidance_step",
    "guidance_over",
    "yaw_command",
    "new_memory",
    "algorithm_code",
    "GOAL",
    "AVOID",
]

_YAW_TO_GOAL_MIN_M = 0.5  # closer than this to the goal, the yaw command is held


def algorithm_code(algorithm: str) -> int:
    """The branch of :func:`guidance_step` that flies ``algorithm`` (the registry's code)."""
    return entry(algorithm).code


def new_memory(psi0_rad: float) -> np.ndarray:
    """Guidance memory at the start: yaw command = the initial yaw, nothing held."""
    return np.array([psi0_rad, -np.inf, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0])


@njit
def _nearest(r_uav: np.ndarray, P: np.ndarray, n: int, use: np.ndarray, cols: tuple) -> int:
    """The row of ``P`` (the first ``n``, those ``use`` marks) whose point (columns ``cols``)
    is nearest ``r_uav``; the first of equals, -1 when none is marked."""
    best, near = -1, np.inf
    for k in range(n):
        if use[k]:
            d = ((P[k, cols[0]] - r_uav[0]) ** 2 + (P[k, cols[1]] - r_uav[1]) ** 2
                 + (P[k, cols[2]] - r_uav[2]) ** 2)  # fmt: skip
            if best < 0 or d < near:
                best, near = k, d
    return best


@njit
def guidance_step(
    algorithm: int, t_s: float, r_uav: np.ndarray, v_uav: np.ndarray, xhat: np.ndarray,
    ready: bool, radius_max_m: float, seen: bool, centre_ned: np.ndarray, radius_m: float,
    safety_margin_m: float, hold_s: float, opts: np.ndarray, goal_ned: np.ndarray,
    memory: np.ndarray,
) -> tuple[int, np.ndarray, float]:  # fmt: skip
    """One frame against one track (``xhat``, ``ready``, its running max radius) and this
    frame's one sphere (when ``seen``): :func:`guidance_over` with them alone."""
    X, meta, spheres = np.empty((1, 9)), np.zeros((1, 3)), np.zeros((1, 5))
    for i in range(9):
        X[0, i] = xhat[i]
    meta[0, M_RADIUS] = radius_max_m
    for i in range(3):
        spheres[0, i] = centre_ned[i]
    spheres[0, 3] = radius_m
    use = np.zeros(1, dtype=np.bool_)
    use[0] = ready
    return guidance_over(algorithm, t_s, r_uav, v_uav, X, meta, use, -1, spheres,
                         1 if seen else 0, safety_margin_m, hold_s, opts, goal_ned,
                         memory)  # fmt: skip


@njit
def guidance_over(
    algorithm: int, t_s: float, r_uav: np.ndarray, v_uav: np.ndarray, X: np.ndarray,
    meta: np.ndarray, use: np.ndarray, delay: int, spheres: np.ndarray, n_spheres: int,
    safety_margin_m: float, hold_s: float, opts: np.ndarray, goal_ned: np.ndarray,
    memory: np.ndarray,
) -> tuple[int, np.ndarray, float]:  # fmt: skip
    """One frame: ``(mode, r_cmd_ned, psi_cmd)``, updating ``memory`` in place, from the
    tracks ``X`` (K, 9) and their ``meta`` (K, 3) (track.py's; r_s = running max radius +
    d_sm) of which ``use`` (K,) marks those guidance may use (ready; ``delay`` their filters'
    delay), and the frame's measured spheres ``spheres[:n_spheres]`` (rows [cx, cy, cz, r])."""
    mode, aim, to_goal = GOAL, goal_ned, goal_ned
    facing, fx, fy = False, 0.0, 0.0
    K = X.shape[0]
    ready = False
    RS = np.empty(K)
    for k in range(K):
        RS[k] = meta[k, M_RADIUS] + safety_margin_m  # eq 18 with the running maximum
        ready = ready or use[k]
    if algorithm == A_ROBUST:
        to_goal = goal_command(r_uav, v_uav, goal_ned, opts[G_ROBUST:])
        if ready:
            mode, aim = robust_over(r_uav, v_uav, X, RS, use, meta, delay, goal_ned, memory,
                                    opts[G_ROBUST:])  # fmt: skip
            k = _nearest(r_uav, X, K, use, (0, 3, 6))
            facing, fx, fy = True, X[k, 0], X[k, 3]
    if algorithm == A_PROPOSED and ready:
        mode, aim, _, threat = proposed_over(r_uav, v_uav, X, RS, use, opts)
        k = threat if threat >= 0 else _nearest(r_uav, X, K, use, (0, 3, 6))
        facing, fx, fy = True, X[k, 0], X[k, 3]
    elif algorithm == A_BASELINE and n_spheres > 0:
        mode, aim, c = baseline_over(r_uav, v_uav, spheres, n_spheres, safety_margin_m, opts)
        if c < 0:
            c = _nearest(r_uav, spheres, n_spheres, np.ones(n_spheres, dtype=np.bool_),
                         (0, 1, 2))  # fmt: skip
        facing, fx, fy = True, spheres[c, 0], spheres[c, 1]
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
