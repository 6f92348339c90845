"""Benchmark of :func:`hexavoid.perception.clusters.clusters_into` on a LiDAR frame, and of
:func:`hexavoid.estimation.tracker.tracker_step` with 16 tracks and 16 clusters.

Five spheres (radius 2.2 m, 5 m apart, Table 1's point spacing of 0.1 m) in front of a UAV hovering
at 5 m, all inside the default LiDAR's field of view: about 30 000 visible points; or, with
``--sphere R``, one sphere of radius R m ``--distance`` m ahead (a one-obstacle frame). Prints the
median and quartiles of ``--repeat`` timed calls from Python in each of ``--rounds`` rounds (the
first call, which loads or compiles the kernel, is not timed), and the median of the rounds of as
many calls in a compiled loop (as the frame loop calls it: without Python's call), per call and
per point. Usage::

    .venv/bin/python tools/bench_clusters.py [--repeat 200] [--rounds 5] [--tol 0.25]
    .venv/bin/python tools/bench_clusters.py --sphere 1.0 --distance 8 --repeat 2000
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np

from hexavoid.estimation.tracker import (
    TrackerParams,
    new_tracks,
    pack_tracker,
    tracker_filter,
    tracker_step,
)
from hexavoid.params import EstimatorParams, LidarParams
from hexavoid.perception.clusters import cluster_work, clusters_into
from hexavoid.sensing.lidar import pack_lidar, visible_points
from hexavoid.world.obstacles import sphere_surface_points

CENTRES_NED = tuple((7.5, y, -5.0) for y in (-10.0, -5.0, 0.0, 5.0, 10.0))


def frame_cloud(radius_m: float = 2.2, spacing_m: float = 0.1) -> np.ndarray:
    """The points (n, 3) [m, NED] the LiDAR returns of the five spheres."""
    x_uav = np.zeros(12)
    x_uav[2] = -5.0
    lid = pack_lidar(LidarParams(vfov_deg=60.0))
    surface = sphere_surface_points(radius_m, spacing_m)
    return np.concatenate([visible_points(surface + np.array(c), x_uav, lid) for c in CENTRES_NED])


def sphere_cloud(radius_m: float, distance_m: float, spacing_m: float = 0.1) -> np.ndarray:
    """The points (n, 3) [m, NED] the LiDAR returns of one sphere ``distance_m`` ahead."""
    x_uav = np.zeros(12)
    x_uav[2] = -5.0
    lid = pack_lidar(LidarParams(vfov_deg=60.0))
    surface = sphere_surface_points(radius_m, spacing_m) + np.array([distance_m, 0.0, -5.0])
    return visible_points(surface, x_uav, lid)


@numba.njit
def _calls(pts: np.ndarray, tol: float, min_points: int, work: tuple, repeat: int) -> int:
    total = 0
    for _ in range(repeat):
        total += clusters_into(pts, tol, min_points, work)
    return total


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=200)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--tol", type=float, default=0.25)
    ap.add_argument("--min-points", type=int, default=3)
    ap.add_argument("--sphere", type=float, default=None, help="one sphere of this radius [m]")
    ap.add_argument("--distance", type=float, default=8.0, help="its distance ahead [m]")
    args = ap.parse_args()
    pts = frame_cloud() if args.sphere is None else sphere_cloud(args.sphere, args.distance)
    work = cluster_work(pts.shape[0])
    n_clusters = clusters_into(pts, args.tol, args.min_points, work)
    print(f"{pts.shape[0]} points, {n_clusters} clusters (tol {args.tol} m)")
    for r in range(args.rounds):
        times = np.empty(args.repeat)
        for k in range(args.repeat):
            t0 = time.perf_counter()
            clusters_into(pts, args.tol, args.min_points, work)
            times[k] = time.perf_counter() - t0
        q1, med, q3 = np.percentile(times * 1e3, [25, 50, 75])
        print(f"round {r}: median {med:.3f} ms (quartiles {q1:.3f}-{q3:.3f})")
    _calls(pts, args.tol, args.min_points, work, 1)
    rounds = np.empty(args.rounds)
    for r in range(args.rounds):
        t0 = time.perf_counter()
        _calls(pts, args.tol, args.min_points, work, args.repeat)
        rounds[r] = (time.perf_counter() - t0) / args.repeat
    med = np.median(rounds)
    print(f"compiled loop: median of {args.rounds} rounds {med * 1e3:.4f} ms a call, "
          f"{med / pts.shape[0] * 1e9:.1f} ns a point")  # fmt: skip
    tracks, meas = new_tracks(16, 16), np.zeros((16, 4))
    filt, params = tracker_filter(EstimatorParams(), 0.1, False), pack_tracker(TrackerParams())
    meas[:, 1], meas[:, 3] = np.arange(16) * 3.0, 0.5  # 16 spheres 3 m apart, moving at 2 m/s
    times = np.empty(2000)
    for k in range(times.shape[0]):
        meas[:, 0] += 0.2
        t0 = time.perf_counter()
        tracker_step(meas, 16, tracks, filt, params)
        times[k] = time.perf_counter() - t0
    print(f"tracker_step, 16 tracks x 16 clusters: median {np.median(times[1:]) * 1e6:.1f} us")


if __name__ == "__main__":
    main()
