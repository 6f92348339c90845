"""The stages of one LiDAR frame, compiled, shared by the compiled loop
(:func:`hexavoid.sim.loop.run_frames`) and the Python-driven one
(:class:`hexavoid.sim.stepper.Stepper`), which call them in the same order:

``observe`` (sense, cluster and measure a sphere a cluster, or copy a sighting) ->
``track_frame`` (the multi-target tracker) ->
a decision (``decide_builtin``, an entry point's ``decide_kernel`` or a plugin's) ->
``record_frame`` -> ``ends_at_goal`` (the stop rule) -> ``advance`` (the frame's 100 Hz steps,
flown or copied from a nominal flight).
"""

from __future__ import annotations

import math

import numpy as np

from hexavoid.estimation.track import M_RADIUS, M_STARTED, track_ready
from hexavoid.estimation.tracker import (
    CONFIRMED,
    DELETED,
    T_ID,
    T_STATUS,
    live_tracks,
    tracker_step,
)
from hexavoid.guidance.command import AVOID, GOAL, guidance_over, yaw_command
from hexavoid.jit import copy_into, fill_nan, njit
from hexavoid.perception.cluster_spheres import measure_clusters
from hexavoid.perception.clusters import clusters_into
from hexavoid.perception.same_sphere import join_same_spheres
from hexavoid.sensing.lidar import could_see_sphere, visible_points_into
from hexavoid.sim.inner_loop import fly
from hexavoid.sim.stages import (
    FlightParams,
    FrameWork,
    GuidanceInputs,
    NominalFlight,
    Perception,
    SightedFrames,
    StopRule,
    TrackerInputs,
)
from hexavoid.sim.trace import (
    FRAME_CMD,
    FRAME_EST,
    FRAME_MEAS,
    FRAME_MEAS_R,
    FRAME_MODE,
    FRAME_N_VISIBLE,
    FRAME_R_S,
)

__all__ = ["sense", "perceive", "observe", "track_frame", "usable", "primary_track",
           "primary_estimate",
           "decide_builtin", "decide_kernel", "frame_step", "record_frame", "ends_at_goal",
           "advance", "S_POINTS", "TL_FRAME", "TL_ID", "TL_STATUS", "TL_CLUSTER", "TL_RADIUS",
           "TL_USED", "TL_EST", "TL_VAR", "TRACK_LOG_COLUMNS"]  # fmt: skip

S_POINTS = 4  # the column of a measured sphere's point count (after cx, cy, cz, r)
# a row of the track log: a live track in a frame
TL_FRAME, TL_ID, TL_STATUS, TL_CLUSTER, TL_RADIUS, TL_USED, TL_EST = 0, 1, 2, 3, 4, 5, 6
TL_VAR = TL_EST + 9  # the estimate's covariance diagonal, in eq 19's order as the estimate
TRACK_LOG_COLUMNS = TL_VAR + 9


@njit
def sense(x: np.ndarray, f: int, surfaces: tuple, centres: np.ndarray, radii: np.ndarray,
          lid: np.ndarray, work: FrameWork, counts: np.ndarray) -> np.ndarray:  # fmt: skip
    """All points the LiDAR returns in frame ``f`` (n, 3), a view of ``work.points`` (``work``
    of :func:`~hexavoid.sim.inputs.frame_work`); spheres out of reach are skipped. ``counts``
    (obstacles,) gets how many of them are each obstacle's (the truth, never perceived)."""
    points, inside = work.points, work.inside
    total = 0
    for i in range(radii.shape[0]):
        n = 0
        if could_see_sphere(centres[i, f], radii[i], x, lid):
            n = visible_points_into(surfaces[i], centres[i, f], x, lid, points[total:], inside)
        counts[i] = n
        total += n
    return points[:total]


@njit
def perceive(pts: np.ndarray, f: int, enclose: int, perception: Perception,
             work: FrameWork) -> int:  # fmt: skip
    """Split the frame's points ``pts`` (n, 3) into objects and measure each: clusters
    (:func:`~hexavoid.perception.clusters.clusters_into`), those on one sphere joined
    (:func:`~hexavoid.perception.same_sphere.join_same_spheres`), one sphere a cluster by the
    model ``enclose`` (:func:`~hexavoid.perception.cluster_spheres.measure_clusters`), into
    row ``f`` of ``perception``: ``[cx, cy, cz, r, points]`` and their number, returned."""
    n = 0
    if pts.shape[0] > 0:
        cw = work.clusters
        n = clusters_into(pts, perception.tol_m, perception.min_points, cw)
        n = join_same_spheres(pts, cw, n, perception.same_sphere_m, work.union)
        n = measure_clusters(cw, n, enclose, work.farthest_pair, perception.spheres[f])
        for c in range(n):
            perception.spheres[f, c, S_POINTS] = cw.starts[c + 1] - cw.starts[c]
    perception.n_spheres[f] = n
    return n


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
def _seen_before(sighted: SightedFrames, f: int, k0: int, x: np.ndarray) -> bool:
    """Whether ``sighted`` (a :class:`~hexavoid.sim.inputs.Sighting`'s frames) started frame
    ``f`` (first step ``k0``) in the state ``x``, and so saw what this run sees in it."""
    return f < sighted.n_frames and _same_state(x, sighted.states, k0)


@njit
def observe(
    x: np.ndarray, f: int, k0: int, sighted: SightedFrames, surfaces: tuple,
    centres: np.ndarray, radii: np.ndarray, lid: np.ndarray, enclose: int,
    perception: Perception, work: FrameWork, visible: np.ndarray,
) -> int:  # fmt: skip
    """What the LiDAR saw in frame ``f`` (first step ``k0``) from state ``x``: returns the
    number of points, writes row ``f`` of ``perception`` (a
    :class:`~hexavoid.sim.stages.Perception`: the objects' spheres, :func:`perceive`) and
    row ``f`` of ``visible`` (frames, obstacles): each obstacle's count of returned points.
    All of it is copied from ``sighted`` (its spheres: ``perception.sighted``) when it
    started the frame in the same state."""
    spheres, n_spheres, seen = perception.spheres, perception.n_spheres, perception.sighted
    if _seen_before(sighted, f, k0, x):
        copy_into(visible[f], sighted.visible[f])
        n = seen.n_spheres[f]
        for c in range(n):
            copy_into(spheres[f, c], seen.spheres[f, c])
        n_spheres[f] = n
        return int(sighted.frames[f, FRAME_N_VISIBLE])
    pts = sense(x, f, surfaces, centres, radii, lid, work, visible[f])
    perceive(pts, f, enclose, perception, work)
    return pts.shape[0]


@njit
def usable(tracker: TrackerInputs) -> None:
    """Mark in ``tracker.use`` the tracks guidance may use: live and ready (``track_ready``:
    the filter's delay after its start), and confirmed unless it is the only live track (the
    paper's single track is used once ready, whatever its M-of-N status)."""
    t, delay, use = tracker.tracks, tracker.filt.delay_steps, tracker.use
    n_live = live_tracks(t)
    for k in range(t.info.shape[0]):
        status = t.info[k, T_STATUS]
        use[k] = (status != DELETED and track_ready(t.meta[k], delay)
                  and (status == CONFIRMED or n_live == 1))  # fmt: skip


@njit
def primary_track(tracker: TrackerInputs) -> int:
    """The slot of the live track of the least id (the oldest): the one the frame's row
    records, an entry point's kernel sees and the yaw of a plugin's decision faces; -1 when
    none is live."""
    t = tracker.tracks
    best = -1
    for k in range(t.info.shape[0]):
        if t.info[k, T_STATUS] != DELETED and (best < 0 or t.info[k, T_ID] < t.info[best, T_ID]):
            best = k
    return best


@njit
def primary_estimate(tracker: TrackerInputs) -> tuple[int, np.ndarray, np.ndarray, bool, float]:
    """What an entry point's kernel is given of the tracks: ``(slot, estimate, covariance,
    ready, running max radius)`` of the primary track (:func:`primary_track`), or with none
    live ``(-1, x0, P0, False, 0.0)``, the filter's prior, not ready."""
    t, filt = tracker.tracks, tracker.filt
    k = primary_track(tracker)
    if k < 0:
        return k, filt.x0, filt.P0, False, 0.0
    return k, t.x[k], t.P[k], track_ready(t.meta[k], filt.delay_steps), t.meta[k, M_RADIUS]


@njit
def track_frame(f: int, perception: Perception, tracker: TrackerInputs) -> None:
    """Advance the tracker (``tracker``, a :class:`~hexavoid.sim.stages.TrackerInputs`) one
    frame with row ``f`` of ``perception``'s spheres, mark the tracks guidance may use
    (:func:`usable`) and write the frame's rows of the track log."""
    spheres, n = perception.spheres[f], perception.n_spheres[f]
    t, filt, params, use, log = tracker.tracks, tracker.filt, tracker.params, tracker.use, \
        tracker.log  # fmt: skip
    tracker_step(spheres, n, t, filt, params)
    usable(tracker)
    for k in range(t.info.shape[0]):
        if t.info[k, T_STATUS] != DELETED:
            row = log[tracker.n_log[0]]
            tracker.n_log[0] += 1
            row[TL_FRAME], row[TL_ID], row[TL_STATUS] = f, t.info[k, T_ID], t.info[k, T_STATUS]
            row[TL_CLUSTER], row[TL_USED] = t.fed[k], 1.0 if use[k] else 0.0
            row[TL_RADIUS] = t.meta[k, M_RADIUS]
            copy_into(row[TL_EST : TL_EST + 9], t.x[k])
            for i in range(9):
                row[TL_VAR + i] = t.P[k, i, i]


@njit
def decide_builtin(
    f: int, x: np.ndarray, v_ned: np.ndarray, t_s: float, perception: Perception,
    tracker: TrackerInputs, guidance: GuidanceInputs,
) -> tuple[int, np.ndarray, float]:  # fmt: skip
    """The built-in algorithm's decision (``guidance.algorithm``) on the tracked frame ``f``:
    ``(mode, r_cmd_ned, psi_cmd)``."""
    t, delay, use, g = tracker.tracks, tracker.filt.delay_steps, tracker.use, guidance
    return guidance_over(
        g.algorithm, t_s, x[0:3], v_ned, t.x, t.meta, use, delay, perception.spheres[f],
        perception.n_spheres[f], g.safety_margin_m, g.hold_s, g.opts, g.goal_ned_m, g.memory,
    )  # fmt: skip


@njit
def decide_kernel(
    f: int, x: np.ndarray, v_ned: np.ndarray, t_s: float, perception: Perception,
    tracker: TrackerInputs, guidance: GuidanceInputs, kernel: tuple,
) -> tuple[int, np.ndarray, float, bool]:  # fmt: skip
    """An entry point's decision on the tracked frame ``f`` (``kernel`` = (decide, memory):
    :mod:`hexavoid.guidance.kernel`): ``(mode, r_cmd_ned, psi_cmd, valid)``, the yaw by
    hexavoid's rule (facing the track's estimate while avoiding). ``decide`` gets copies of
    the state, of the primary track (:func:`primary_track`; the prior, not ready, when none is
    live) and of the first cluster's sphere; ``valid`` is False when it returned a mode other
    than GOAL (0) or AVOID (1), or an aiming point other than 3 finite floats."""
    decide, kernel_memory = kernel
    goal, d_sm, memory = guidance.goal_ned_m, guidance.safety_margin_m, guidance.memory
    k, xh, P, ready, radius_max = primary_estimate(tracker)
    n = perception.n_spheres[f]
    centre, radius = np.zeros(3), 0.0
    if n > 0:
        sphere = perception.spheres[f, 0]
        centre[0], centre[1], centre[2], radius = sphere[0], sphere[1], sphere[2], sphere[3]
    mode, aim = decide(t_s, x[0:3].copy(), v_ned.copy(), xh.copy(), P.copy(), ready,
                       radius_max + d_sm, n > 0, centre, radius, goal.copy(),
                       kernel_memory)  # fmt: skip
    r_cmd = np.zeros(3)
    if (mode != GOAL and mode != AVOID) or aim.shape[0] != 3:
        return mode, r_cmd, 0.0, False
    for i in range(3):
        if not math.isfinite(aim[i]):
            return mode, r_cmd, 0.0, False
        r_cmd[i] = aim[i]
    facing = mode == AVOID and k >= 0
    return mode, r_cmd, yaw_command(mode, facing, xh[0], xh[3], x[0:3], goal, memory), True


@njit
def frame_step(
    f: int, x: np.ndarray, v_ned: np.ndarray, t_s: float, perception: Perception,
    tracker: TrackerInputs, guidance: GuidanceInputs,
) -> tuple[int, np.ndarray, float]:  # fmt: skip
    """One LiDAR frame ``f`` after perception (:func:`observe`): track, decide. Returns the
    guidance mode, r_cmd_ned and psi_cmd."""
    track_frame(f, perception, tracker)
    return decide_builtin(f, x, v_ned, t_s, perception, tracker, guidance)


@njit
def record_frame(
    row: np.ndarray, mode: int, r_cmd: np.ndarray, psi_cmd: float, n_seen: int, f: int,
    perception: Perception, tracker: TrackerInputs, safety_margin_m: float,
) -> None:  # fmt: skip
    """Write the frame's row (:mod:`hexavoid.sim.trace`'s ``FRAME_*`` columns): the command,
    the primary track's estimate and r_s (:func:`primary_track`, when one is live), the first
    cluster's sphere when points were seen."""
    copy_into(row[FRAME_CMD : FRAME_CMD + 3], r_cmd)
    row[FRAME_CMD + 3] = psi_cmd
    k = primary_track(tracker)
    t = tracker.tracks
    if k >= 0 and t.meta[k, M_STARTED] > 0.0:
        copy_into(row[FRAME_EST:FRAME_MEAS], t.x[k])
        row[FRAME_R_S] = t.meta[k, M_RADIUS] + safety_margin_m
    if perception.n_spheres[f] > 0:
        sphere = perception.spheres[f, 0]
        copy_into(row[FRAME_MEAS : FRAME_MEAS + 3], sphere[0:3])
        row[FRAME_MEAS_R] = sphere[3]
    row[FRAME_N_VISIBLE], row[FRAME_MODE] = n_seen, mode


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
def ends_at_goal(
    stop: StopRule, mode: int, f: int, k0: int, x: np.ndarray, v_ned: np.ndarray,
    goal: np.ndarray,
    centres: np.ndarray, velocities: np.ndarray, states: np.ndarray, wrenches: np.ndarray,
    velocities_ned: np.ndarray,
) -> bool:  # fmt: skip
    """The stop rule ``goal_and_clear`` (``stop.at_goal``): within ``stop.tolerance_m`` of
    the goal [m, NED], slower than ``stop.speed_mps``, not avoiding, every range opening. When
    it holds, step ``k0`` is recorded as the run's last (it flies no wrench) and True is
    returned."""
    if (
        stop.at_goal and mode != AVOID and f > 0
        and math.sqrt((x[0] - goal[0]) ** 2 + (x[1] - goal[1]) ** 2 + (x[2] - goal[2]) ** 2)
        <= stop.tolerance_m
        and math.sqrt(v_ned[0] ** 2 + v_ned[1] ** 2 + v_ned[2] ** 2) < stop.speed_mps
        and _clear(x, v_ned, f, centres, velocities)
    ):  # fmt: skip
        copy_into(states[k0], x)
        copy_into(velocities_ned[k0], v_ned)
        fill_nan(wrenches[k0 : k0 + 1])  # the step the stop rule ended on flies no wrench
        return True
    return False


@njit
def _follows(nominal: NominalFlight, f: int, k0: int, x: np.ndarray, r_cmd: np.ndarray,
             psi_cmd: float) -> bool:  # fmt: skip
    """Whether frame ``f`` (first step ``k0``) starts in the state and with the command of
    ``nominal`` (:func:`~hexavoid.sim.loop.nominal_flight`), and ``nominal`` holds the state
    after it."""
    frames = nominal.frames
    if f + 1 >= nominal.n_frames or not _same(psi_cmd, frames[f, FRAME_CMD + 3]):
        return False
    for i in range(3):
        if not _same(r_cmd[i], frames[f, FRAME_CMD + i]):
            return False
    return _same_state(x, nominal.states, k0)


@njit
def advance(
    x: np.ndarray, f: int, k0: int, spf: int, dt: float, r_cmd: np.ndarray, psi_cmd: float,
    vehicle: FlightParams, nominal: NominalFlight, states: np.ndarray, wrenches: np.ndarray,
    velocities_ned: np.ndarray,
) -> tuple[np.ndarray, bool]:  # fmt: skip
    """The frame's ``spf`` steps of ``dt`` [s] from state ``x`` holding the command, recorded
    from row ``k0``: copied from ``nominal`` when it flew them from the same state with the
    same command, else flown. Returns the state after them and False on divergence."""
    if _follows(nominal, f, k0, x, r_cmd, psi_cmd):
        for k in range(k0, k0 + spf):
            copy_into(states[k], nominal.states[k])
            copy_into(wrenches[k], nominal.wrenches[k])
            copy_into(velocities_ned[k], nominal.velocities_ned[k])
        return nominal.states[k0 + spf].copy(), True
    v = vehicle
    steps = slice(k0, k0 + spf)
    return fly(x, r_cmd, psi_cmd, v.controller, v.vehicle, v.B, v.B_pinv, dt, states[steps],
               wrenches[steps], velocities_ned[steps])  # fmt: skip
