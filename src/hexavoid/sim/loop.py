"""``simulate(scenario) -> SimResult``: the one place where the rates meet.

Dynamics and control run at 1/dt (100 Hz); LiDAR, filter and guidance once per LiDAR period
(10 Hz). Time is the integer step count ``k``; ``t = k * dt`` is derived, never accumulated.
Data flows one way each frame: world -> sensing -> perception -> estimation -> guidance ->
control -> vehicle. The frames run in one compiled function, :func:`run_frames`.
"""

from __future__ import annotations

import math
import time
from typing import NamedTuple

import numpy as np

from hexavoid.estimation.track import M_RADIUS, M_STARTED, Track, track_ready, track_step
from hexavoid.guidance.command import AVOID, algorithm_code, guidance_step, new_memory
from hexavoid.guidance.options import GuidanceParams, pack_guidance
from hexavoid.jit import copy_into, njit
from hexavoid.params import EstimatorParams
from hexavoid.perception.bounding import (
    ENCLOSE_ALL,
    ENCLOSE_FARTHEST_PAIR,
    bounding_sphere,
    farthest_pair_work,
)
from hexavoid.sensing.lidar import could_see_sphere, pack_lidar, visible_points_into
from hexavoid.sim.inner_loop import fly
from hexavoid.sim.result import ExitStatus, SimResult
from hexavoid.sim.scenario import Scenario
from hexavoid.sim.trace import FRAME_COLUMNS, assemble_trace
from hexavoid.vehicle.control import pack_controller
from hexavoid.vehicle.dynamics import N_STATE, pack_vehicle, velocity_ned
from hexavoid.vehicle.mixer import allocation_matrix, allocation_pinv
from hexavoid.world.obstacles import Obstacle, sphere_surface_points

__all__ = [
    "simulate",
    "build_obstacles",
    "loop_inputs",
    "LoopInputs",
    "run_frames",
    "sense",
    "frame_step",
    "frame_work",
    "track_state",
    "guidance_state",
]

RUN_TIME_LIMIT, RUN_GOAL_REACHED, RUN_DIVERGED = 0, 1, 2


def build_obstacles(sc: Scenario) -> list[Obstacle]:
    return [
        Obstacle(
            radius_m=o.radius_m,
            r0_ned=np.array(o.position_ned_m),
            v0_ned=np.array(o.velocity_ned_mps),
            a_ned=np.array(o.acceleration_ned_mps2),
            surface_body=sphere_surface_points(o.radius_m, o.point_spacing_m),
        )
        for o in sc.obstacles
    ]


def frame_work(surfaces: tuple) -> tuple:
    """The scratch space of a frame, allocated once a run: room for every surface point at once
    (:func:`sense`), and the farthest-pair search's arrays for as many (:func:`frame_step`)."""
    n = max(1, sum(s.shape[0] for s in surfaces))
    return np.empty((n, 3)), farthest_pair_work(n)


@njit
def sense(x: np.ndarray, f: int, surfaces: tuple, centres: np.ndarray, radii: np.ndarray,
          lid: np.ndarray, buf: np.ndarray) -> np.ndarray:  # fmt: skip
    """All points the LiDAR returns in frame ``f`` (n, 3), a view of ``buf``; spheres out of
    reach are skipped."""
    total = 0
    for i in range(radii.shape[0]):
        if could_see_sphere(centres[i, f], radii[i], x, lid):
            total += visible_points_into(surfaces[i], centres[i, f], x, lid, buf[total:])
    return buf[:total]


@njit
def _clear(x: np.ndarray, v_ned: np.ndarray, f: int, centres: np.ndarray,
           velocities: np.ndarray) -> bool:  # fmt: skip
    """True when every obstacle is moving away from the UAV (its range is opening)."""
    for i in range(centres.shape[0]):
        rate = 0.0
        for k in range(3):
            rate += (centres[i, f, k] - x[k]) * (velocities[i, f, k] - v_ned[k])
        if rate <= 0.0:
            return False
    return True


@njit
def frame_step(
    pts: np.ndarray, x: np.ndarray, v_ned: np.ndarray, t_s: float, enclose: int, track: tuple,
    guidance: tuple, fp_work: tuple,
) -> tuple[bool, np.ndarray, int, np.ndarray, float]:  # fmt: skip
    """One LiDAR frame after sensing: bound the points ``pts`` (n, 3) the LiDAR returned,
    estimate, decide. Returns whether any point was seen, the measured centre, the guidance
    mode, r_cmd_ned and psi_cmd. ``fp_work`` is :func:`farthest_pair_work` of enough points."""
    xh, P, meta, F, Q, R, period_s, init_first, update_first, delay = track
    algorithm, opts, goal, d_sm, hold_s, memory = guidance
    seen = pts.shape[0] > 0
    centre, radius = np.zeros(3), 0.0
    if seen:
        centre, radius = bounding_sphere(pts, enclose, fp_work)
    track_step(xh, P, meta, centre, seen, radius, F, Q, R, period_s, init_first,
               update_first)  # fmt: skip
    mode, r_cmd, psi_cmd = guidance_step(
        algorithm, t_s, x[0:3], v_ned, xh, track_ready(meta, delay), meta[M_RADIUS],
        seen, centre, radius, d_sm, hold_s, opts, goal, memory,
    )  # fmt: skip
    return seen, centre, mode, r_cmd, psi_cmd


@njit
def run_frames(
    x: np.ndarray, spf: int, dt: float, vehicle: tuple, lid: np.ndarray, surfaces: tuple,
    centres: np.ndarray, velocities: np.ndarray, radii: np.ndarray, enclose: int,
    track: tuple, guidance: tuple, stop: tuple,
    states: np.ndarray, wrenches: np.ndarray, frames: np.ndarray, work: tuple,
) -> tuple[int, int]:  # fmt: skip
    """Fly every frame; returns (RUN_* status, number of 100 Hz steps recorded).

    ``vehicle`` = (veh, ctl, B, B_pinv); ``track`` = (x, P, meta, F, Q, R, period_s,
    init_at_first, update_at_first, delay_steps); ``guidance`` = (algorithm, opts, goal,
    safety_margin_m, hold_s, memory); ``stop`` = (stop_at_goal, tolerance_m, speed_mps).
    """
    veh, ctl, B, B_pinv = vehicle
    xh, meta, d_sm, goal = track[0], track[2], guidance[3], guidance[2]
    stop_at_goal, tol_m, speed_mps = stop
    for f in range(frames.shape[0]):
        k0 = f * spf
        t_s = k0 * dt
        v_ned = velocity_ned(x)
        pts = sense(x, f, surfaces, centres, radii, lid, work[0])
        seen, centre, mode, r_cmd, psi_cmd = frame_step(
            pts, x, v_ned, t_s, enclose, track, guidance, work[1]
        )
        row = frames[f]
        copy_into(row[0:3], r_cmd)
        row[3] = psi_cmd
        if meta[M_STARTED] > 0.0:
            copy_into(row[4:13], xh)
            row[16] = meta[M_RADIUS] + d_sm
        if seen:
            copy_into(row[13:16], centre)
        row[17], row[18] = pts.shape[0], mode
        if (
            stop_at_goal and mode != AVOID and f > 0
            and math.sqrt(np.sum((x[0:3] - goal) ** 2)) <= tol_m
            and math.sqrt(np.sum(v_ned**2)) < speed_mps
            and _clear(x, v_ned, f, centres, velocities)
        ):  # fmt: skip
            copy_into(states[k0], x)
            return RUN_GOAL_REACHED, k0 + 1
        x, ok = fly(x, r_cmd, psi_cmd, ctl, veh, B, B_pinv, dt, states[k0 : k0 + spf],
                    wrenches[k0 : k0 + spf])  # fmt: skip
        if not ok:
            return RUN_DIVERGED, k0 + spf
    return RUN_TIME_LIMIT, frames.shape[0] * spf


def track_state(ep: EstimatorParams, period_s: float, exact_transition: bool) -> tuple:
    """The ``track`` tuple of :func:`frame_step`: a fresh filter of Table 1's settings."""
    tr = Track(ep, period_s, exact_transition)
    init_at_first = ep.init == "first_measurement"
    return (tr.x, tr.P, tr.meta, tr.F, tr.Q, tr.R, period_s, init_at_first,
            ep.update_on_first_detection, ep.delay_steps)  # fmt: skip


def guidance_state(gp: GuidanceParams, goal_ned: np.ndarray, psi0_rad: float) -> tuple:
    """The ``guidance`` tuple of :func:`frame_step`."""
    return (algorithm_code(gp.algorithm), pack_guidance(gp), goal_ned, gp.safety_margin_m,
            gp.avoid_hold_s, new_memory(psi0_rad))  # fmt: skip


class LoopInputs(NamedTuple):
    """The arguments of :func:`run_frames`, in order (``run_frames(*inputs)``)."""

    x: np.ndarray  # the UAV's state at t = 0, overwritten by the run
    spf: int
    dt: float
    vehicle: tuple
    lid: np.ndarray
    surfaces: tuple
    centres: np.ndarray
    velocities: np.ndarray
    radii: np.ndarray
    enclose: int
    track: tuple
    guidance: tuple
    stop: tuple
    states: np.ndarray
    wrenches: np.ndarray
    frames: np.ndarray
    work: tuple


def loop_inputs(sc: Scenario, obstacles: list[Obstacle]) -> LoopInputs:
    """The arguments of :func:`run_frames` for ``sc``: the UAV at rest at its start, the packed
    parameters, the obstacles' centres and velocities at every frame, and the output arrays,
    filled with NaN."""
    gp = sc.guidance
    dt, spf, n_total = sc.controller.dt_s, sc.steps_per_frame, sc.n_steps
    n_frames = n_total // spf
    x = np.zeros(N_STATE)
    x[0:3] = sc.uav.position_ned_m
    x[8] = math.radians(sc.uav.yaw_deg)
    t_frames_s = (np.arange(n_frames) * spf * dt)[:, None]
    centres = np.array([ob.position(t_frames_s) for ob in obstacles]).reshape(-1, n_frames, 3)
    velocities = np.array([ob.velocity(t_frames_s) for ob in obstacles]).reshape(-1, n_frames, 3)
    surfaces = tuple(ob.surface_body for ob in obstacles) or (np.empty((0, 3)),)
    return LoopInputs(
        x, spf, dt,
        (pack_vehicle(sc.vehicle), pack_controller(sc.controller, gp.speed_limit_mps),
         allocation_matrix(sc.vehicle), allocation_pinv(sc.vehicle)),
        pack_lidar(sc.lidar), surfaces,
        centres, velocities, np.array([ob.radius_m for ob in obstacles]),
        ENCLOSE_ALL if gp.bounding == "enclose_all" else ENCLOSE_FARTHEST_PAIR,
        track_state(sc.estimator, sc.lidar.period_s, gp.exact_transition),
        guidance_state(gp, np.array(sc.uav.goal_ned_m), x[8]),
        (gp.stop_rule == "goal_and_clear", gp.goal_tolerance_m, gp.goal_speed_mps),
        np.full((n_total, N_STATE), np.nan), np.full((n_total, 4), np.nan),
        np.full((n_frames, FRAME_COLUMNS), np.nan), frame_work(surfaces),
    )  # fmt: skip


def simulate(sc: Scenario) -> SimResult:
    """Run one scenario to its stop rule, its duration, or divergence."""
    wall0 = time.perf_counter()
    gp, dt, spf = sc.guidance, sc.controller.dt_s, sc.steps_per_frame
    obstacles = build_obstacles(sc)
    inputs = loop_inputs(sc, obstacles)
    # a UAV that starts inside an obstacle is a valid scenario: contact from t = 0
    notes = [
        f"the UAV starts inside obstacle {i}: contact from t = 0"
        for i, ob in enumerate(obstacles)
        if ob.surface_distance(inputs.x[0:3], 0.0) == 0.0
    ]
    status, k_end = run_frames(*inputs)
    exit_status = (ExitStatus.TIME_LIMIT, ExitStatus.GOAL_REACHED, ExitStatus.DIVERGED)[status]
    if exit_status is ExitStatus.DIVERGED:
        t_div = (k_end - spf) * dt
        notes.append(f"state diverged between t={t_div:.2f} s and t={k_end * dt:.2f} s")
    trace = assemble_trace(obstacles, inputs.states[:k_end], inputs.wrenches[:k_end],
                           inputs.frames, spf, dt)  # fmt: skip
    return SimResult(
        scenario_name=sc.name, algorithm=gp.algorithm.value, profile=gp.profile,
        exit_status=exit_status, trace=trace, safety_margin_m=gp.safety_margin_m,
        goal_tolerance_m=gp.goal_tolerance_m,
        goal_speed_mps=gp.goal_speed_mps,
        goal_ned_m=sc.uav.goal_ned_m, frame_period_s=sc.lidar.period_s, step_s=dt,
        obstacle_radius_m=obstacles[0].radius_m if obstacles else None,
        wall_time_s=time.perf_counter() - wall0, message="; ".join(notes),
    )  # fmt: skip
