"""The cost of one LiDAR frame with clusters and the tracker wired in: ``observe`` (sense,
cluster, a sphere a cluster) then ``frame_step`` (tracker, guidance), for 1 and 5 obstacles
of the same size (the same points each), all in the field of view of a hovering UAV.

    .venv/bin/python tools/bench_wired.py [--algorithm proposed] [--rounds 9]
"""

from __future__ import annotations

import argparse
import statistics
import time

from hexavoid.sim.frame import frame_step, observe
from hexavoid.sim.inputs import build_world, loop_inputs
from hexavoid.sim.scenario import ObstacleConfig, load_scenario
from hexavoid.vehicle.dynamics import velocity_ned


def frame_ms(n_obstacles: int, algorithm: str, frames: int = 50) -> tuple[float, int]:
    """Median wall time [ms] of a frame, and the points a frame."""
    base = load_scenario("sim2", [f"guidance.algorithm={algorithm}", "duration_s=6.0",
                                  "uav.goal_ned_m=[0.0, 0.0, -3.0]"])  # fmt: skip
    obstacles = [ObstacleConfig(radius_m=1.0, position_ned_m=(7.0, -6.0 + 3.0 * i, -3.0),
                                velocity_ned_mps=(-0.5, 0.0, 0.0))
                 for i in range(n_obstacles)]  # fmt: skip
    sc = base.model_copy(update={"obstacles": obstacles})
    world = build_world(sc)
    a = loop_inputs(sc, world)
    x = a.x
    v = velocity_ned(x)
    times, points = [], 0
    for f in range(frames):
        t0 = time.perf_counter()
        points = observe(x, f, f * a.spf, a.sighted, a.surfaces, a.centres, a.radii, a.lid,
                         a.enclose, a.perception, a.work, a.visible)  # fmt: skip
        frame_step(f, x, v, f * a.spf * a.dt, a.perception, a.tracker, a.guidance)
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times[5:]), points


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--algorithm", default="proposed")
    ap.add_argument("--rounds", type=int, default=9)
    args = ap.parse_args()
    frame_ms(1, args.algorithm, 10)  # compile or load
    frame_ms(5, args.algorithm, 10)
    one, five = [], []
    for _ in range(args.rounds):
        m1, p1 = frame_ms(1, args.algorithm)
        m5, p5 = frame_ms(5, args.algorithm)
        one.append(m1)
        five.append(m5)
    r1, r5 = statistics.median(one), statistics.median(five)
    print(f"{args.algorithm}: 1 obstacle {r1:.3f} ms ({p1} points), 5 obstacles {r5:.3f} ms "
          f"({p5} points): {r5 / r1:.2f}x (medians of {args.rounds} rounds of 45 frames; "
          f"rounds 1: {min(one):.3f}-{max(one):.3f}, 5: {min(five):.3f}-{max(five):.3f})")


if __name__ == "__main__":
    main()
