"""``robust``: our avoidance decision (not the paper's; docs/robust.md), one frame at a time.

It sees what the UAV knows: its own position and velocity, the filter estimate of the
obstacle (started from the fitted spheres of perception/sphere_fit.py) and the running
maximum of the measured radius. Each frame it predicts the obstacle (eq 23) and the UAV's
own response to a command (a point mass with the velocity loop of eqs 8-9, the speed limit,
the tilt limit's acceleration ``g tan(tilt)``, less in a dive, and eq 7's vertical loop) over
the horizon:

- threat test: the command toward the goal is predicted to pass within ``r_s + buffer_m``
  (``r_s`` = radius + d_sm) of the obstacle's centre;
- escape: among the commands along ``n_headings`` level directions (the first toward the
  goal) and a stop, each holding the goal's altitude, climbing or diving (to
  ``min_height_m`` at most) at ``vertical_speed_mps``, the one that keeps ``r_s + buffer_m``
  with the most progress toward the goal (less ``vertical_penalty`` for a climb or dive),
  else the one with the largest predicted clearance;
- hold: once avoiding, it goes back to the goal only when the goal command is clear and its
  closest approach is behind (or it is clear by three buffers);
- cruise cap: where the sensing-range cap (robust_params.cruise_cap_mps) is below the speed
  limit, every command is a carrot at ``cap / K_p`` from the UAV, which the velocity loop
  flies at the cap.
Altitude commands are carrots at most ``2 zeta_v v_z / omega_v`` from the UAV's altitude,
so eq 7's loop (which has no thrust limit) never climbs or dives faster than
``vertical_speed_mps`` nor accelerates vertically beyond about ``2 zeta_v omega_v v_z``.
"""

from __future__ import annotations

import math

import numpy as np

from hexavoid.guidance.proposed import AVOID, GOAL, predict_obstacle
from hexavoid.guidance.robust_params import (
    R_AIM_D,
    R_AMAX,
    R_AZMAX,
    R_BUFFER,
    R_CRUISE,
    R_FLOOR,
    R_G,
    R_HORIZON,
    R_KP,
    R_KV,
    R_NHEAD,
    R_PRIOR,
    R_STEP,
    R_VMAX,
    R_VPEN,
    R_VZMAX,
    R_WV,
    R_ZV,
)
from hexavoid.jit import njit

__all__ = ["predicted_gap", "gap_over", "goal_command", "robust_decision", "robust_over",
           "first_frame_estimate",
           "M_AVOIDING", "M_CHOICE", "M_DECIDED"]  # fmt: skip

M_AVOIDING, M_CHOICE, M_DECIDED = (
    5,
    6,
    7,
)  # robust's entries of the guidance memory (command.new_memory)


LEVEL, UP, DOWN = 0, 1, 2  # a candidate's vertical part (candidate id = 3 heading + this)


@njit
def _capped(p: np.ndarray) -> bool:
    """Whether the cruise cap is below the speed limit (then commands are carrots)."""
    return p[R_VMAX] <= 0.0 or p[R_CRUISE] < p[R_VMAX]


@njit
def _target_z(vertical: int, goal_z: float, p: np.ndarray) -> float:
    """The altitude a candidate heads for [m, NED]: the goal's, up, or down to the floor."""
    if vertical == UP:
        return -1e9
    if vertical == DOWN:
        return p[R_FLOOR]
    return goal_z


@njit
def _aim_z(z: float, vz: float, target: float, p: np.ndarray) -> float:
    """The altitude command [m, NED] from altitude ``z`` and vertical speed ``vz`` toward
    ``target``: the target itself while eq 7's loop would then keep |a_z| <= R_AZMAX and
    |v_z| < R_VZMAX (and always when R_VZMAX is 0: level only); else the carrot at which the
    loop's acceleration is that of a vertical-speed loop like eqs 8-9's, limited to those."""
    vzmax, azmax, wv, zv = p[R_VZMAX], p[R_AZMAX], p[R_WV], p[R_ZV]
    damp = 2.0 * zv * wv
    if vzmax <= 0.0 or (abs(wv * wv * (target - z) - damp * vz) <= azmax and abs(vz) < vzmax):
        return target
    vz_cmd = min(max(wv / (2.0 * zv) * (target - z), -vzmax), vzmax)
    az = min(max(damp * (vz_cmd - vz), -azmax), azmax)
    return z + (az + damp * vz) / (wv * wv)


@njit
def _command(r_uav: np.ndarray, vz: float, far: np.ndarray, target_z: float,
             p: np.ndarray) -> np.ndarray:  # fmt: skip
    """The aiming point of this frame toward the far point ``far`` (its x, y) and the altitude
    ``target_z``: ``far`` itself, or its carrot at cap / K_p where the cruise cap binds."""
    aim = np.empty(3)
    dx, dy = far[0] - r_uav[0], far[1] - r_uav[1]
    d = math.hypot(dx, dy)
    reach = p[R_CRUISE] / p[R_KP]
    if _capped(p) and d > reach:
        aim[0], aim[1] = r_uav[0] + dx * reach / d, r_uav[1] + dy * reach / d
    else:
        aim[0], aim[1] = far[0], far[1]
    aim[2] = _aim_z(r_uav[2], vz, target_z, p)
    return aim


@njit
def goal_command(r_uav: np.ndarray, v_uav: np.ndarray, goal: np.ndarray,
                 p: np.ndarray) -> np.ndarray:  # fmt: skip
    """The command toward the goal: the goal itself, or its carrot (cruise cap, altitude)."""
    return _command(r_uav, v_uav[2], goal, goal[2], p)


@njit
def predicted_gap(r_uav: np.ndarray, v_uav: np.ndarray, far: np.ndarray, target_z: float,
                  xhat: np.ndarray, r_s: float, p: np.ndarray,
                  stop_below: float = -math.inf) -> tuple[float, float]:  # fmt: skip
    """``(gap, t)``: the least of |UAV(t) - obstacle(t)| - r_s [m] over the horizon's grid and
    when [s], the UAV flying :func:`_command` toward ``far`` and ``target_z`` (re-placed each
    step; the point mass of the module doc, semi-implicit Euler), the obstacle as eq 23
    predicts it. It stops at the first gap below ``stop_below``: then only that the least
    is below it is known."""
    n = int(round(p[R_HORIZON] / p[R_STEP]))
    dt, kp, kv, amax, wv, zv = p[R_STEP], p[R_KP], p[R_KV], p[R_AMAX], p[R_WV], p[R_ZV]
    g = p[R_G]
    vlim = p[R_CRUISE] if _capped(p) else p[R_VMAX]
    px, py, pz = r_uav[0], r_uav[1], r_uav[2]
    vx, vy, vz = v_uav[0], v_uav[1], v_uav[2]
    best, t_best = math.inf, 0.0
    for j in range(n + 1):
        t = j * dt
        o = predict_obstacle(xhat, t)
        gap = math.sqrt((px - o[0]) ** 2 + (py - o[1]) ** 2 + (pz - o[2]) ** 2) - r_s
        if gap < best:
            best, t_best = gap, t
            if best < stop_below:
                break
        cx, cy = kp * (far[0] - px), kp * (far[1] - py)  # eqs 8-9's velocity command
        s = math.hypot(cx, cy)
        if vlim > 0.0 and s > vlim:
            cx, cy = cx * vlim / s, cy * vlim / s
        ax, ay = kv * (cx - vx), kv * (cy - vy)
        a = math.hypot(ax, ay)
        if a > amax:
            ax, ay = ax * amax / a, ay * amax / a
        az = -2.0 * zv * wv * vz - wv * wv * (pz - _aim_z(pz, vz, target_z, p))  # eq 7's loop
        # eqs 11-12 tilt for ``a`` as if the thrust held the weight; eq 7's thrust is
        # m (g - az) / cos(tilt), so the tilt gives (g - az) / g of ``a``: less in a dive,
        # more in a climb
        lift = max(g - az, 0.0) / g
        ax, ay = ax * lift, ay * lift
        vx, vy, vz = vx + ax * dt, vy + ay * dt, vz + az * dt
        px, py, pz = px + vx * dt, py + vy * dt, pz + vz * dt
    return best, t_best


@njit
def _far_point(r_uav: np.ndarray, heading: int, psi_goal: float, p: np.ndarray) -> np.ndarray:
    """Candidate ``heading``'s far point: aim_distance_m along its direction (the
    ``n_headings``-th: the UAV's own position, a stop)."""
    far = r_uav.copy()
    n = int(p[R_NHEAD])
    if heading < n:
        ang = psi_goal + 2.0 * math.pi * heading / n
        far[0] += p[R_AIM_D] * math.cos(ang)
        far[1] += p[R_AIM_D] * math.sin(ang)
    return far


@njit
def first_frame_estimate(r_uav: np.ndarray, xhat: np.ndarray, speed: float) -> np.ndarray:
    """The estimate of a track's first frame (one centre, no velocity measured yet): the
    obstacle at its centre, heading straight at the UAV at ``speed`` [m/s], no acceleration."""
    out = np.zeros(9)
    d = math.sqrt((r_uav[0] - xhat[0]) ** 2 + (r_uav[1] - xhat[3]) ** 2
                  + (r_uav[2] - xhat[6]) ** 2)  # fmt: skip
    for k in range(3):
        out[3 * k] = xhat[3 * k]
        if d > 0.0:
            out[3 * k + 1] = speed * (r_uav[k] - xhat[3 * k]) / d
    return out


@njit
def _score(k: int, p: np.ndarray) -> float:
    """Candidate ``k``'s progress: the cosine of its heading to the goal (0 for the stop),
    less ``vertical_penalty`` for a climb or dive."""
    n, h = int(p[R_NHEAD]), k // 3
    return (math.cos(2.0 * math.pi * h / n) if h < n else 0.0) - (
        p[R_VPEN] if k % 3 != LEVEL else 0.0
    )


@njit
def gap_over(r_uav: np.ndarray, v_uav: np.ndarray, far: np.ndarray, target_z: float,
             X: np.ndarray, RS: np.ndarray, use: np.ndarray, p: np.ndarray,
             stop_below: float = -math.inf) -> tuple[float, float]:  # fmt: skip
    """:func:`predicted_gap` least over the tracks ``X`` (K, 9) that ``use`` marks, each with
    its r_s (``RS`` (K,)): ``(gap, t)`` of the first track of the least gap; it stops at the
    first gap below ``stop_below`` (then only that the least is below it is known)."""
    best, t_best = math.inf, 0.0
    for k in range(X.shape[0]):
        if use[k]:
            gap, t = predicted_gap(r_uav, v_uav, far, target_z, X[k], RS[k], p, stop_below)
            if gap < best:
                best, t_best = gap, t
                if best < stop_below:
                    break
    return best, t_best


@njit
def _candidate_gap(k: int, r_uav: np.ndarray, v_uav: np.ndarray, psi_goal: float,
                   goal_z: float, X: np.ndarray, RS: np.ndarray, use: np.ndarray,
                   p: np.ndarray, stop_below: float) -> float:  # fmt: skip
    """:func:`gap_over` of candidate ``k`` (``3 heading + vertical``)."""
    far = _far_point(r_uav, k // 3, psi_goal, p)
    return gap_over(r_uav, v_uav, far, _target_z(k % 3, goal_z, p), X, RS, use, p,
                    stop_below)[0]  # fmt: skip


@njit
def robust_decision(r_uav: np.ndarray, v_uav: np.ndarray, xhat: np.ndarray, r_s: float,
                    goal: np.ndarray, memory: np.ndarray,
                    p: np.ndarray) -> tuple[int, np.ndarray]:  # fmt: skip
    """:func:`robust_over` against one track (its first frame decided: ``memory``)."""
    X = np.empty((1, 9))
    for i in range(9):
        X[0, i] = xhat[i]
    meta = np.zeros((1, 3))
    return robust_over(r_uav, v_uav, X, np.array([r_s]), np.ones(1, dtype=np.bool_), meta, -1,
                       goal, memory, p)  # fmt: skip


@njit
def robust_over(r_uav: np.ndarray, v_uav: np.ndarray, X: np.ndarray, RS: np.ndarray,
                use: np.ndarray, meta: np.ndarray, delay: int, goal: np.ndarray,
                memory: np.ndarray, p: np.ndarray) -> tuple[int, np.ndarray]:  # fmt: skip
    """Mode (GOAL or AVOID) and aiming point [m, NED] keeping clear of every track of ``X``
    (K, 9) that ``use`` marks (r_s ``RS`` (K,); ``meta`` (K, 3) their track.py meta, ``delay``
    the frames before a track is ready): every predicted gap is the least over them
    (:func:`gap_over`). Updates ``memory``'s M_AVOIDING and M_CHOICE (the candidate held,
    ``3 heading + vertical``; heading ``n_headings``: stop) and M_DECIDED (frames decided).
    When R_PRIOR > 0, a track whose velocity is still its start's (zero) in the first frame
    decided, or in its own first frame ready (``meta``'s frames == ``delay``), is taken as
    :func:`first_frame_estimate`.

    The escape flown is the clear candidate (predicted gap >= buffer_m) of most progress
    (:func:`_score`; of equal scores the lowest ``k``), or the held one while it is clear and
    within 0.25 of that; when none is clear, the one of largest predicted gap. Candidates are
    predicted in order of score and only until the first clear one, each only until its gap
    falls below the buffer; all of them, whole, only when none is clear."""
    buffer = p[R_BUFFER]
    if p[R_PRIOR] > 0.0:
        copied = False
        for k in range(X.shape[0]):
            if use[k] and X[k, 1] == 0.0 and X[k, 4] == 0.0 and X[k, 7] == 0.0 and (
                    memory[M_DECIDED] == 0.0 or meta[k, 1] == delay):  # fmt: skip
                if not copied:
                    X, copied = X.copy(), True
                prior = first_frame_estimate(r_uav, X[k], p[R_PRIOR])
                for i in range(9):
                    X[k, i] = prior[i]
    memory[M_DECIDED] += 1.0
    g_gap, g_t = gap_over(r_uav, v_uav, goal, goal[2], X, RS, use, p, buffer)
    if memory[M_AVOIDING] > 0.0:
        if g_gap >= buffer and (g_t <= 0.0 or g_gap >= 3.0 * buffer):
            memory[M_AVOIDING] = 0.0
            return GOAL, goal_command(r_uav, v_uav, goal, p)
    elif g_gap >= buffer:
        return GOAL, goal_command(r_uav, v_uav, goal, p)
    n_vert = 3 if p[R_VZMAX] > 0.0 else 1
    ids = np.array([3 * h + v for h in range(int(p[R_NHEAD]) + 1) for v in range(n_vert)])
    scores = np.array([_score(k, p) for k in ids])
    order = ids[np.argsort(-scores, kind="mergesort")]  # by score, then k
    psi_goal = math.atan2(goal[1] - r_uav[1], goal[0] - r_uav[0])
    held = int(memory[M_CHOICE]) if memory[M_AVOIDING] > 0.0 else -1
    best = -1
    for k in order:
        if _candidate_gap(k, r_uav, v_uav, psi_goal, goal[2], X, RS, use, p, buffer) >= buffer:
            best = k
            break
    if best >= 0 and held >= 0 and held != best and _score(held, p) >= _score(best, p) - 0.25 \
            and _candidate_gap(held, r_uav, v_uav, psi_goal, goal[2], X, RS, use, p,
                               buffer) >= buffer:  # fmt: skip
        best = held  # hysteresis: keep a clear choice
    if best < 0:
        most_gap = -math.inf
        for k in ids:
            gap = _candidate_gap(k, r_uav, v_uav, psi_goal, goal[2], X, RS, use, p, -math.inf)
            if gap > most_gap:
                best, most_gap = k, gap
    memory[M_AVOIDING], memory[M_CHOICE] = 1.0, float(best)
    far = _far_point(r_uav, best // 3, psi_goal, p)
    return AVOID, _command(r_uav, v_uav[2], far, _target_z(best % 3, goal[2], p), p)
