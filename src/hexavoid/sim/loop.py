"""``simulate(scenario) -> SimResult``: the one place where the rates meet.

Dynamics and control run at 1/dt (100 Hz); LiDAR, filter and guidance once per LiDAR period
(10 Hz). Time is the integer step count ``k``; ``t = k * dt`` is derived, never accumulated.
Data flows one way each frame: world -> sensing -> perception -> estimation -> guidance ->
control -> vehicle. The frames run in one compiled function, :func:`run_frames`.

A campaign flies thousands of encounters from one start. Until a run's guidance first turns
away from the goal, it flies the flight it would fly with no obstacle at all, and a run that
never avoids flies it throughout. :func:`nominal_flight` flies that once; given to
:func:`simulate`, each frame whose state and command are bit for bit the nominal flight's is
copied from it instead of flown: the same numbers, since the 100 Hz part depends on nothing else.
Likewise, it flies every encounter with each algorithm, and until they turn away the runs see
the same: :func:`simulate_sighted` copies what another run's LiDAR saw in each frame that it
starts in the same state, instead of sensing and bounding it again.
"""

from __future__ import annotations

import math
import time

import numpy as np

from hexavoid.estimation.track import M_RADIUS, M_STARTED, track_ready, track_step
from hexavoid.guidance.command import AVOID, guidance_step
from hexavoid.guidance.options import Algorithm
from hexavoid.jit import copy_into, fill_nan, njit, njit_inline
from hexavoid.perception.bounding import bounding_sphere
from hexavoid.perception.sphere_fit import ENCLOSE_SPHERE_FIT, sphere_fit
from hexavoid.sensing.lidar import could_see_sphere, visible_points_into
from hexavoid.sim.inner_loop import fly
from hexavoid.sim.inputs import (
    LoopInputs,
    Nominal,
    Sighting,
    World,
    build_world,
    loop_inputs,
    nominal_of,
    sighting_of,
)
from hexavoid.sim.result import ExitStatus, SimResult
from hexavoid.sim.scenario import Scenario
from hexavoid.sim.trace import (
    FRAME_CMD,
    FRAME_EST,
    FRAME_MEAS,
    FRAME_MEAS_R,
    FRAME_MODE,
    FRAME_N_VISIBLE,
    FRAME_R_S,
    Trace,
)
from hexavoid.vehicle.dynamics import velocity_ned

__all__ = ["simulate", "simulate_sighted", "result_of", "run_frames", "sense", "perceive",
           "frame_step", "nominal_flight"]  # fmt: skip

RUN_TIME_LIMIT, RUN_GOAL_REACHED, RUN_DIVERGED = 0, 1, 2


@njit
def sense(x: np.ndarray, f: int, surfaces: tuple, centres: np.ndarray, radii: np.ndarray,
          lid: np.ndarray, buf: tuple) -> np.ndarray:  # fmt: skip
    """All points the LiDAR returns in frame ``f`` (n, 3), a view of ``buf[0]`` (``buf`` of
    :func:`~hexavoid.sim.inputs.frame_work`); spheres out of reach are skipped."""
    points, inside = buf
    total = 0
    for i in range(radii.shape[0]):
        if could_see_sphere(centres[i, f], radii[i], x, lid):
            total += visible_points_into(surfaces[i], centres[i, f], x, lid, points[total:],
                                         inside)  # fmt: skip
    return points[:total]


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


@njit_inline
def perceive(pts: np.ndarray, enclose: int, fp_work: tuple) -> tuple[bool, np.ndarray, float]:
    """Whether the LiDAR returned any of the points ``pts`` (n, 3), and their bounding
    sphere's centre [m, NED] and radius [m] (zeros when none), or with ``ENCLOSE_SPHERE_FIT``
    the fitted sphere's (``robust``). ``fp_work`` is :func:`farthest_pair_work` of enough
    points."""
    if pts.shape[0] == 0:
        return False, np.zeros(3), 0.0
    if enclose == ENCLOSE_SPHERE_FIT:
        centre, radius = sphere_fit(pts, fp_work)
    else:
        centre, radius = bounding_sphere(pts, enclose, fp_work)
    return True, centre, radius


@njit
def frame_step(
    seen: bool, centre: np.ndarray, radius: float, x: np.ndarray, v_ned: np.ndarray, t_s: float,
    track: tuple, guidance: tuple,
) -> tuple[int, np.ndarray, float]:  # fmt: skip
    """One LiDAR frame after perception (:func:`perceive`): estimate, decide. Returns the
    guidance mode, r_cmd_ned and psi_cmd."""
    xh, P, meta, F, Q, R, period_s, init_first, update_first, delay = track
    algorithm, opts, goal, d_sm, hold_s, memory = guidance
    track_step(xh, P, meta, centre, seen, radius, F, Q, R, period_s, init_first,
               update_first)  # fmt: skip
    return guidance_step(
        algorithm, t_s, x[0:3], v_ned, xh, track_ready(meta, delay), meta[M_RADIUS],
        seen, centre, radius, d_sm, hold_s, opts, goal, memory,
    )  # fmt: skip


@njit
def _same(a: float, b: float) -> bool:
    """``a`` and ``b`` are the same number, the sign of a zero included (NaN never is)."""
    return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)


@njit
def _same_state(x: np.ndarray, states: np.ndarray, k: int) -> bool:
    for i in range(x.shape[0]):
        if not _same(x[i], states[k, i]):
            return False
    return True


@njit
def _seen_before(sighted: tuple, f: int, k0: int, x: np.ndarray) -> bool:
    """Whether ``sighted`` (a :class:`~hexavoid.sim.inputs.Sighting`'s frames) started frame
    ``f`` (first step ``k0``) in the state ``x``, and so saw what this run sees in it."""
    states, _, n_frames = sighted
    return f < n_frames and _same_state(x, states, k0)


@njit
def _follows(nominal: tuple, f: int, k0: int, x: np.ndarray, r_cmd: np.ndarray,
             psi_cmd: float) -> bool:  # fmt: skip
    """Whether frame ``f`` (first step ``k0``) starts in the state and with the command of
    ``nominal`` (:func:`nominal_flight`), and ``nominal`` holds the state after it."""
    states, _, _, frames, n_frames = nominal
    if f + 1 >= n_frames or not _same(psi_cmd, frames[f, FRAME_CMD + 3]):
        return False
    for i in range(3):
        if not _same(r_cmd[i], frames[f, FRAME_CMD + i]):
            return False
    return _same_state(x, states, k0)


@njit
def run_frames(
    x: np.ndarray, spf: int, dt: float, vehicle: tuple, lid: np.ndarray, surfaces: tuple,
    centres: np.ndarray, velocities: np.ndarray, radii: np.ndarray, enclose: int,
    track: tuple, guidance: tuple, stop: tuple, nominal: tuple, sighted: tuple,
    states: np.ndarray, wrenches: np.ndarray, velocities_ned: np.ndarray, frames: np.ndarray,
    work: tuple,
) -> tuple[int, int]:  # fmt: skip
    """Fly every frame; returns (RUN_* status, number of 100 Hz steps recorded).

    ``vehicle`` = (veh, ctl, B, B_pinv); ``track`` = (x, P, meta, F, Q, R, period_s,
    init_at_first, update_at_first, delay_steps); ``guidance`` = (algorithm, opts, goal,
    safety_margin_m, hold_s, memory); ``stop`` = (stop_at_goal, tolerance_m, speed_mps);
    ``nominal`` = (states, wrenches, velocities_ned, frames, n_frames) of a nominal flight
    (n_frames 0: none);
    ``sighted`` = (states, frames, n_frames) of a :class:`~hexavoid.sim.inputs.Sighting`.
    """
    veh, ctl, B, B_pinv = vehicle
    xh, meta, d_sm, goal = track[0], track[2], guidance[3], guidance[2]
    stop_at_goal, tol_m, speed_mps = stop
    for f in range(frames.shape[0]):
        k0 = f * spf
        t_s = k0 * dt
        v_ned = velocity_ned(x)
        if _seen_before(sighted, f, k0, x):
            saw = sighted[1][f]
            n_seen = int(saw[FRAME_N_VISIBLE])
            seen, centre, radius = n_seen > 0, np.zeros(3), 0.0
            if seen:
                centre, radius = saw[FRAME_MEAS : FRAME_MEAS + 3].copy(), saw[FRAME_MEAS_R]
        else:
            pts = sense(x, f, surfaces, centres, radii, lid, work[0])
            n_seen = pts.shape[0]
            seen, centre, radius = perceive(pts, enclose, work[1])
        mode, r_cmd, psi_cmd = frame_step(seen, centre, radius, x, v_ned, t_s, track, guidance)
        row = frames[f]
        copy_into(row[FRAME_CMD : FRAME_CMD + 3], r_cmd)
        row[FRAME_CMD + 3] = psi_cmd
        if meta[M_STARTED] > 0.0:
            copy_into(row[FRAME_EST:FRAME_MEAS], xh)
            row[FRAME_R_S] = meta[M_RADIUS] + d_sm
        if seen:
            copy_into(row[FRAME_MEAS : FRAME_MEAS + 3], centre)
            row[FRAME_MEAS_R] = radius
        row[FRAME_N_VISIBLE], row[FRAME_MODE] = n_seen, mode
        if (
            stop_at_goal and mode != AVOID and f > 0
            and math.sqrt((x[0] - goal[0]) ** 2 + (x[1] - goal[1]) ** 2 + (x[2] - goal[2]) ** 2)
            <= tol_m
            and math.sqrt(v_ned[0] ** 2 + v_ned[1] ** 2 + v_ned[2] ** 2) < speed_mps
            and _clear(x, v_ned, f, centres, velocities)
        ):  # fmt: skip
            copy_into(states[k0], x)
            copy_into(velocities_ned[k0], v_ned)
            fill_nan(wrenches[k0 : k0 + 1])  # the step the stop rule ended on flies no wrench
            return RUN_GOAL_REACHED, k0 + 1
        if _follows(nominal, f, k0, x, r_cmd, psi_cmd):
            for k in range(k0, k0 + spf):
                copy_into(states[k], nominal[0][k])
                copy_into(wrenches[k], nominal[1][k])
                copy_into(velocities_ned[k], nominal[2][k])
            x = nominal[0][k0 + spf].copy()
            continue
        steps = slice(k0, k0 + spf)
        x, ok = fly(x, r_cmd, psi_cmd, ctl, veh, B, B_pinv, dt, states[steps], wrenches[steps],
                    velocities_ned[steps])  # fmt: skip
        if not ok:
            return RUN_DIVERGED, k0 + spf
    return RUN_TIME_LIMIT, frames.shape[0] * spf


def nominal_flight(sc: Scenario) -> Nominal:
    """``sc`` flown with no obstacle and no avoidance, for its whole duration (see the module
    doc): the flight that runs of ``sc``'s vehicle from ``sc``'s start follow until they avoid."""
    free = sc.model_copy(update={
        "obstacles": [],
        "guidance": sc.guidance.model_copy(update={"algorithm": Algorithm.NONE,
                                                   "stop_rule": "duration"}),
    })  # fmt: skip
    inputs = loop_inputs(free, build_world(free))
    status, k_end = run_frames(*inputs)
    n_frames = k_end // inputs.spf if status == RUN_TIME_LIMIT else 0
    return nominal_of(inputs, n_frames)


def result_of(
    sc: Scenario, world: World, inputs: LoopInputs, k_end: int, exit_status: ExitStatus,
    message: str = "", wall_time_s: float = 0.0,
) -> SimResult:  # fmt: skip
    """The result of the first ``k_end`` steps that :func:`run_frames` recorded into
    ``inputs`` for ``sc`` in ``world``."""
    gp = sc.guidance
    # the obstacle's columns are those of the first obstacle
    trace = Trace(world.obstacles[0] if world.obstacles else None, inputs.states[:k_end],
                  inputs.wrenches[:k_end], inputs.velocities_ned[:k_end], inputs.frames,
                  inputs.spf, inputs.dt)  # fmt: skip
    return SimResult(
        scenario_name=sc.name, algorithm=gp.algorithm.value, profile=gp.profile,
        exit_status=exit_status, trace=trace, safety_margin_m=gp.safety_margin_m,
        goal_tolerance_m=gp.goal_tolerance_m, goal_speed_mps=gp.goal_speed_mps,
        goal_ned_m=sc.uav.goal_ned_m, frame_period_s=sc.lidar.period_s, step_s=inputs.dt,
        obstacle_radius_m=world.obstacles[0].radius_m if world.obstacles else None,
        wall_time_s=wall_time_s, message=message,
    )  # fmt: skip


def simulate(sc: Scenario, nominal: Nominal | None = None) -> SimResult:
    """Run one scenario to its stop rule, its duration, or divergence; ``nominal`` (of
    :func:`nominal_flight`) only saves time, the result is the same with it or without."""
    return simulate_sighted(sc, nominal)[0]


def simulate_sighted(
    sc: Scenario, nominal: Nominal | None = None, sighting: Sighting | None = None
) -> tuple[SimResult, Sighting]:
    """:func:`simulate`, and what the run's LiDAR saw. Given the ``sighting`` of a run of
    another algorithm on the same encounter, each frame that starts in the state that one
    started it in is not sensed and bounded again but copied: the same numbers, since what
    the LiDAR returns depends only on the UAV's state and the obstacles at the frame."""
    wall0 = time.perf_counter()
    dt, spf = sc.controller.dt_s, sc.steps_per_frame
    world = build_world(sc) if sighting is None else sighting.world
    inputs = loop_inputs(sc, world, nominal, sighting)
    # a UAV that starts inside an obstacle is a valid scenario: contact from t = 0
    notes = [
        f"the UAV starts inside obstacle {i}: contact from t = 0"
        for i, ob in enumerate(world.obstacles)
        if ob.surface_distance(inputs.x[0:3], 0.0) == 0.0
    ]
    status, k_end = run_frames(*inputs)
    exit_status = (ExitStatus.TIME_LIMIT, ExitStatus.GOAL_REACHED, ExitStatus.DIVERGED)[status]
    if exit_status is ExitStatus.DIVERGED:
        t_div = (k_end - spf) * dt
        notes.append(f"state diverged between t={t_div:.2f} s and t={k_end * dt:.2f} s")
    result = result_of(sc, world, inputs, k_end, exit_status, "; ".join(notes),
                       time.perf_counter() - wall0)  # fmt: skip
    return result, sighting_of(sc, world, inputs, k_end)
