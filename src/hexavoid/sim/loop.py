"""``simulate(scenario) -> SimResult``: the one place where the rates meet.

Dynamics and control run at 1/dt (100 Hz); LiDAR, filter and guidance once per LiDAR period
(10 Hz). Time is the integer step count ``k``; ``t = k * dt`` is derived, never accumulated.
Data flows one way each frame: world -> sensing -> perception -> estimation -> guidance ->
control -> vehicle.
"""

from __future__ import annotations

import math
import time

import numpy as np

from hexavoid.estimation.track import Track
from hexavoid.guidance.command import AVOID, Guidance
from hexavoid.perception.bounding import ENCLOSE_ALL, ENCLOSE_FARTHEST_PAIR, bounding_sphere
from hexavoid.sensing.lidar import could_see_sphere, pack_lidar, visible_points_of
from hexavoid.sim.inner_loop import fly
from hexavoid.sim.result import TRACE_COLUMNS, ExitStatus, SimResult
from hexavoid.sim.scenario import Scenario
from hexavoid.vehicle.control import pack_controller
from hexavoid.vehicle.dynamics import N_STATE, pack_vehicle, velocity_ned
from hexavoid.vehicle.mixer import allocation_matrix, allocation_pinv
from hexavoid.world.obstacles import Obstacle, sphere_surface_points

__all__ = ["simulate", "build_obstacles"]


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


def _sense(
    obstacles: list[Obstacle], centres: list[np.ndarray], x: np.ndarray, lid: np.ndarray
) -> np.ndarray:
    """All points the LiDAR returns this frame (n, 3); spheres out of reach are skipped."""
    clouds = [
        visible_points_of(ob.surface_body, c, x, lid)
        for ob, c in zip(obstacles, centres, strict=True)
        if could_see_sphere(c, ob.radius_m, x, lid)
    ]
    if len(clouds) == 1:
        return clouds[0]
    return np.concatenate(clouds) if clouds else np.empty((0, 3))


def _clear(
    obstacles: list[Obstacle], centres: list[np.ndarray], t_s: float, r: np.ndarray, v: np.ndarray
) -> bool:
    """True when every obstacle is moving away from the UAV (its range is opening)."""
    return all(
        float((c - r) @ (ob.velocity(t_s) - v)) > 0.0
        for ob, c in zip(obstacles, centres, strict=True)
    )


def simulate(sc: Scenario) -> SimResult:
    """Run one scenario to its stop rule, its duration, or divergence."""
    wall0 = time.perf_counter()
    gp = sc.guidance
    dt, spf, n_total = sc.controller.dt_s, sc.steps_per_frame, sc.n_steps
    veh, ctl = pack_vehicle(sc.vehicle), pack_controller(sc.controller, gp.speed_limit_mps)
    B, B_pinv = allocation_matrix(sc.vehicle), allocation_pinv(sc.vehicle)
    lid = pack_lidar(sc.lidar)
    enclose = ENCLOSE_ALL if gp.bounding == "enclose_all" else ENCLOSE_FARTHEST_PAIR
    obstacles = build_obstacles(sc)
    goal = np.array(sc.uav.goal_ned_m)
    x = np.zeros(N_STATE)
    x[0:3] = sc.uav.position_ned_m
    x[8] = math.radians(sc.uav.yaw_deg)
    track = Track(sc.estimator, sc.lidar.period_s, gp.exact_transition)
    guidance = Guidance(gp, goal, x[8])

    states = np.full((n_total, N_STATE), np.nan)
    wrenches = np.full((n_total, 4), np.nan)
    n_frames = n_total // spf
    frame = np.full((n_frames, 4 + 9 + 3 + 3), np.nan)  # cmd, est, meas, r_s/n_visible/mode
    # a UAV that starts inside an obstacle is a valid scenario: contact from t = 0
    notes = [
        f"the UAV starts inside obstacle {i}: contact from t = 0"
        for i, ob in enumerate(obstacles)
        if ob.surface_distance(x[0:3], 0.0) == 0.0
    ]
    status, k_end = ExitStatus.TIME_LIMIT, n_total
    stop_at_goal = gp.stop_rule == "goal_and_clear"
    t_frames_s = (np.arange(n_frames) * spf * dt)[:, None]
    obstacle_tracks = [ob.position(t_frames_s) for ob in obstacles]  # centres at every frame
    for f in range(n_frames):
        k0 = f * spf
        t_s = k0 * dt
        centres = [track_f[f] for track_f in obstacle_tracks]
        pts = _sense(obstacles, centres, x, lid)
        centre, radius = (None, 0.0)
        if pts.shape[0] > 0:
            centre, radius = bounding_sphere(pts, enclose)
        track.step(centre, radius)
        v_ned = velocity_ned(x)
        mode, r_cmd, psi_cmd = guidance.step(t_s, x[0:3], v_ned, track, centre, radius)
        row = frame[f]
        row[0:3], row[3] = r_cmd, psi_cmd
        if track.started:
            row[4:13] = track.x
        if centre is not None:
            row[13:16] = centre
        row[16] = track.radius_max_m + gp.safety_margin_m if track.started else np.nan
        row[17], row[18] = pts.shape[0], mode
        if (
            stop_at_goal and mode != AVOID and f > 0
            and math.dist(x[0:3], goal) <= gp.goal_tolerance_m
            and math.hypot(*v_ned) < gp.goal_speed_mps
            and _clear(obstacles, centres, t_s, x[0:3], v_ned)
        ):  # fmt: skip
            status, k_end = ExitStatus.GOAL_REACHED, k0 + 1
            states[k0] = x
            break
        x, ok = fly(x, r_cmd, psi_cmd, ctl, veh, B, B_pinv, dt, states[k0 : k0 + spf],
                    wrenches[k0 : k0 + spf])  # fmt: skip
        if not ok:
            status, k_end = ExitStatus.DIVERGED, k0 + spf
            notes.append(f"state diverged between t={t_s:.2f} s and t={(k0 + spf) * dt:.2f} s")
            break
    trace = _assemble(sc, obstacles, states[:k_end], wrenches[:k_end], frame, spf, dt)
    return SimResult(
        scenario_name=sc.name, algorithm=gp.algorithm.value, profile=gp.profile,
        exit_status=status, trace=trace, safety_margin_m=gp.safety_margin_m,
        duration_s=sc.duration_s, goal_tolerance_m=gp.goal_tolerance_m,
        goal_speed_mps=gp.goal_speed_mps,
        goal_ned_m=sc.uav.goal_ned_m, frame_period_s=sc.lidar.period_s, step_s=dt,
        obstacle_radius_m=obstacles[0].radius_m if obstacles else None,
        wall_time_s=time.perf_counter() - wall0, message="; ".join(notes),
    )  # fmt: skip


def _assemble(
    sc: Scenario, obstacles: list[Obstacle], states: np.ndarray, wrenches: np.ndarray,
    frame: np.ndarray, spf: int, dt: float,
) -> dict[str, np.ndarray]:  # fmt: skip
    """The 100 Hz trace as columns named by :data:`TRACE_COLUMNS`."""
    n = states.shape[0]
    t = np.arange(n) * dt
    per_step = np.repeat(frame, spf, axis=0)[:n]
    phi, theta, psi = states[:, 6], states[:, 7], states[:, 8]
    # v_ned = C_bn^T v_body, vectorised (eq 1)
    cf, sf, ct, st, cp, sp = (
        np.cos(phi),
        np.sin(phi),
        np.cos(theta),
        np.sin(theta),
        np.cos(psi),
        np.sin(psi),
    )
    u, v, w = states[:, 3], states[:, 4], states[:, 5]
    vn = ct * cp * u + (-cf * sp + sf * st * cp) * v + (sf * sp + cf * st * cp) * w
    ve = ct * sp * u + (cf * cp + sf * st * sp) * v + (-sf * cp + cf * st * sp) * w
    vd = -st * u + sf * ct * v + cf * ct * w
    if obstacles:
        ob = obstacles[0]
        r_obs = ob.position(t[:, None])
        v_obs = ob.velocity(t[:, None])
        a_obs = np.tile(ob.a_ned, (n, 1))
        sep = np.maximum(0.0, np.linalg.norm(states[:, 0:3] - r_obs, axis=1) - ob.radius_m)
    else:
        r_obs = v_obs = a_obs = np.full((n, 3), np.nan)
        sep = np.full(n, np.nan)
    cols = np.column_stack(
        (t, states, vn, ve, vd, np.sqrt(vn**2 + ve**2 + vd**2), per_step[:, 0:4], wrenches,
         r_obs, v_obs, a_obs, per_step[:, 4:13], per_step[:, 13:16], per_step[:, 16:19], sep)
    )  # fmt: skip
    return {name: cols[:, i].copy() for i, name in enumerate(TRACE_COLUMNS)}
