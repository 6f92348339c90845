"""What a run costs, known before it runs: its steps, its obstacles' surface points and the
bytes it allocates, against the documented limits (README, "Bad input").

A scenario beyond a limit is refused when it is validated, with a message that names the field
and the estimate; a campaign is costed the same way from its distributions' upper bounds.

The bytes are ``BYTES_PER_STEP`` per controller step, ``BYTES_PER_FRAME`` per LiDAR frame (and
``BYTES_PER_CLUSTER_FRAME`` and ``BYTES_PER_TRACK_FRAME`` per cluster measured and track slot)
and ``BYTES_PER_POINT`` per surface point, each what the code allocates for it (below). Checked by
measuring ``hexavoid run sim2 --no-plots`` (``guidance.stop_rule=duration``, so that every step
is flown) in a fresh process, with ``tracemalloc`` (numpy's arrays) and ``ru_maxrss``: per step
577 B (tracemalloc) and 572 B (maxrss) from 2e5 to 2e6 steps; per frame 168 B and 218 B
(``lidar.period_s`` 0.01 against 0.1 s, 5e5 steps); per point 183 B (tracemalloc, from 6.1e5
to 2.4e6 points; the LiDAR's and the farthest pair's scratch space is allocated for every point
but touched only for those seen, so maxrss grew less). tests/test_budget.py measures it again.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from hexavoid.world.obstacles import surface_point_count

if TYPE_CHECKING:  # the scenario's validator calls this module
    from hexavoid.sim.scenario import Scenario

__all__ = [
    "MAX_STEPS",
    "MAX_SURFACE_POINTS",
    "MAX_RUN_BYTES",
    "MAX_OBSTACLES",
    "BYTES_PER_OBSTACLE_FRAME",
    "BYTES_PER_STEP",
    "BYTES_PER_FRAME",
    "BYTES_PER_CLUSTER_FRAME",
    "BYTES_PER_TRACK_FRAME",
    "BYTES_PER_POINT",
    "run_bytes",
    "check_scenario",
    "check_drawn_obstacle",
    "check_obstacle_count",
]

MAX_STEPS = 5_000_000  # controller steps of one run: 13.9 h at 100 Hz (the paper's: 2 500)
MAX_SURFACE_POINTS = 2_000_000  # per obstacle (the paper's, 0.1 m apart: 1 257 to 11 310),
# and in all: the frame's scratch space (the LiDAR's buffer, the farthest pair's) holds every
# point of every obstacle, so several obstacles may cost a frame what one largest one may
MAX_RUN_BYTES = 4 * 2**30  # allocated by one run (the paper's: at most 4 MB)
# Obstacles of one run (a scenario's [[obstacles]], one encounter's rows of a table, a
# generator's draw.n_obstacles.high). Each costs every frame a culling test in the LiDAR and
# every step of the avoidability bound's ~26 escape flights a distance (campaign.bound), and
# gives summary.json an entry and the trajectory figure a track: at 64 the bound's escape
# flights cost 1.6 times what they cost with one (652 against 402 ns a step, measured
# 2026-12-17), and the figure is still readable (the paper's: 1).
MAX_OBSTACLES = 64

# states 96, wrenches 32 and NED velocities 24 (sim.inputs.loop_inputs), the trace's 51
# columns 408 (sim.trace, all read when the trace is written), the summary's scan 8, and
# the columns' temporaries
BYTES_PER_STEP = 600
# the frames' 20 columns 160 (sim.trace.FRAME_COLUMNS), the obstacles' centres and
# velocities 48 (sim.inputs.build_world), the clusters' count 8, and their temporaries
BYTES_PER_FRAME = 250
# each cluster a frame may measure: its sphere's 5 columns (sim.inputs.perception_state)
BYTES_PER_CLUSTER_FRAME = 40
# each track slot: its row of the track log's 24 columns (sim.inputs.tracker_state)
BYTES_PER_TRACK_FRAME = 192
# the lattice 24 (cached), the obstacle's copy 24 and its x, y, z rows 24
# (world.obstacles, sim.inputs.build_world), the LiDAR's buffer 25 (sim.inputs.frame_work),
# the farthest pair's 48 a point and 76 a cell at 2 points a cell
# (perception.farthest_pair.farthest_pair_work), the clustering's 209
# (perception.clusters.cluster_work) and the joined patches' 24 (sim.inputs.frame_work)
BYTES_PER_POINT = 445
# each obstacle beyond the first (BYTES_PER_FRAME counts one): its centres and velocities 48
# (sim.inputs.build_world) and its count of returned points 8 (the loop's ``visible``)
BYTES_PER_OBSTACLE_FRAME = 56


def run_bytes(steps: int, frames: int, points: float, obstacles: int = 1,
              clusters: int = 16, tracks: int = 8) -> float:  # fmt: skip
    """Bytes a run of ``steps`` controller steps, ``frames`` LiDAR frames, ``obstacles``
    obstacles, ``points`` surface points in all, ``clusters`` measured a frame at most and
    ``tracks`` track slots allocates (the interpreter and its imports aside)."""
    per_frame = (BYTES_PER_FRAME + BYTES_PER_OBSTACLE_FRAME * max(0, obstacles - 1)
                 + BYTES_PER_CLUSTER_FRAME * clusters + BYTES_PER_TRACK_FRAME * tracks)  # fmt: skip
    return float(BYTES_PER_STEP * steps + per_frame * frames) + BYTES_PER_POINT * points


def _count(n: float) -> str:
    """A count: in full below 10^9, else in scientific notation (inf past the floats)."""
    return str(int(n)) if n < 1e9 else f"{float(n) if n < 1e308 else math.inf:.2e}"


def _steps(sc: Scenario) -> tuple[int, int]:
    """The steps and frames of ``sc``; ValueError naming the field when it flies less than one
    step or more than :data:`MAX_STEPS`."""
    dt = sc.controller.dt_s
    of_dt = f"steps of controller.dt_s = {dt:g} s (limit {MAX_STEPS})"
    steps = sc.duration_s / dt  # inf when past the floats
    if steps < 1.0:
        raise ValueError(f"duration_s: {sc.duration_s:g} s is less than one step of "
                         f"controller.dt_s = {dt:g} s")  # fmt: skip
    if steps > MAX_STEPS:
        raise ValueError(f"duration_s: {sc.duration_s:g} s is {_count(steps)} {of_dt}")
    spf = sc.steps_per_frame
    if spf > MAX_STEPS:  # a run flies whole frames, at least one
        raise ValueError(f"lidar.period_s: {sc.lidar.period_s:g} s is {_count(spf)} {of_dt}")
    n = sc.n_steps
    if n > MAX_STEPS:
        raise ValueError(f"duration_s: {sc.duration_s:g} s in whole frames of lidar.period_s = "
                         f"{sc.lidar.period_s:g} s is {_count(n)} {of_dt}")  # fmt: skip
    return n, n // spf


def _check(sc: Scenario, obstacles: list[tuple[str, str, float]], prefix: str,
           remedy: str) -> None:  # fmt: skip
    """ValueError when an obstacle of ``obstacles`` (the field to name, what it is, its
    surface points) has more than :data:`MAX_SURFACE_POINTS`, or a run of ``sc`` with them
    needs more than :data:`MAX_RUN_BYTES`: then ``prefix`` + ``duration_s`` is named when
    the steps cost more than the points, else the obstacle with the most points."""
    steps, frames = _steps(sc)
    for field, what, points in obstacles:
        if points > MAX_SURFACE_POINTS:
            raise ValueError(f"{field}: {what} gives {_count(points)} surface points (limit "
                             f"{MAX_SURFACE_POINTS}); {remedy}")  # fmt: skip
    points = sum(p for _, _, p in obstacles)
    if points > MAX_SURFACE_POINTS:  # several obstacles, each within the limit
        field, what, most = max(obstacles, key=lambda o: o[2])
        raise ValueError(f"{field}: {what} gives {_count(most)} surface points, and the "
                         f"{len(obstacles)} obstacles {_count(points)} in all (limit "
                         f"{MAX_SURFACE_POINTS}); {remedy}")  # fmt: skip
    need = run_bytes(steps, frames, points, len(obstacles), sc.perception.max_clusters,
                     sc.tracker.capacity)  # fmt: skip
    if need > MAX_RUN_BYTES:
        they = f"they need about {need / 2**30:.1f} GiB (limit {MAX_RUN_BYTES // 2**30} GiB)"
        if need - BYTES_PER_POINT * points >= BYTES_PER_POINT * points:
            raise ValueError(f"{prefix}duration_s: {sc.duration_s:g} s is {steps} steps; with "
                             f"{_count(points)} surface points {they}")  # fmt: skip
        field, what, most = max(obstacles, key=lambda o: o[2])
        raise ValueError(f"{field}: {what} gives {_count(most)} surface points; with {steps} "
                         f"steps {they}")  # fmt: skip


def check_obstacle_count(n: int, field: str) -> None:
    """ValueError naming ``field`` when ``n`` obstacles are more than :data:`MAX_OBSTACLES`."""
    if n > MAX_OBSTACLES:
        raise ValueError(f"{field}: {_count(n)} obstacles (limit {MAX_OBSTACLES} a run)")


def check_scenario(sc: Scenario, default_spacing_m: float) -> None:
    """ValueError naming the field when ``sc`` is beyond a limit: more than
    :data:`MAX_OBSTACLES` obstacles; an obstacle's ``point_spacing_m`` when it is below
    ``default_spacing_m``, else its ``radius_m``."""
    check_obstacle_count(len(sc.obstacles), "obstacles")
    obstacles = []
    for i, o in enumerate(sc.obstacles):
        r, s = o.radius_m, o.point_spacing_m
        if s < default_spacing_m:
            field, what = "point_spacing_m", f"{s:g} m on a sphere of radius_m = {r:g} m"
        else:
            field, what = "radius_m", f"{r:g} m at point_spacing_m = {s:g} m"
        obstacles.append((f"obstacles.{i}.{field}", what, surface_point_count(r, s)))
    _check(sc, obstacles, "", "use a larger point_spacing_m")


def check_table_encounter(base: Scenario, radii_m: list[float], fields: list[str],
                          spacing_m: float) -> None:  # fmt: skip
    """ValueError naming the row (``fields``) when a run of ``base`` with one encounter
    table's obstacles of ``radii_m``, their surface points ``spacing_m`` apart, is beyond a
    limit."""
    obstacles = [(field, f"{r:g} m at the default point spacing of {spacing_m:g} m",
                  surface_point_count(r, spacing_m)) for r, field in zip(radii_m, fields,
                                                                          strict=True)]  # fmt: skip
    _check(base, obstacles, "base.", "use smaller radii")


def check_drawn_obstacle(
    base: Scenario, radius_m: float, spacing_m: float, field: str = "draw.radius_m.high",
    remedy: str = "use a smaller draw.radius_m.high", count: int = 1,
) -> None:  # fmt: skip
    """ValueError naming the field when a campaign's run of ``base`` with ``count`` drawn
    obstacles of radius up to ``radius_m`` (``field``: ``draw.radius_m.high``, or an
    encounter table's largest radius), their surface points ``spacing_m`` apart, is beyond a
    limit."""
    what = f"{radius_m:g} m at the drawn obstacle's point spacing of {spacing_m:g} m"
    points = surface_point_count(radius_m, spacing_m)
    _check(base, [(field, what, points)] * count, "base.", remedy)
