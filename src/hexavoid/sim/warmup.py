"""Load (or compile) every compiled kernel of the closed loop once, in this process.

Numba compiles a kernel at its first call and caches the machine code on disk
(:mod:`hexavoid.jit`). Calling :func:`warm_up` in a parent process before it starts workers
means the workers load the cache instead of all compiling at once, and a benchmark that
calls it first times warm code only.
"""

from __future__ import annotations

import contextlib
import sys
import threading
from collections.abc import Iterator

from hexavoid.guidance.options import Algorithm, GuidanceParams
from hexavoid.sim.loop import simulate
from hexavoid.sim.scenario import ObstacleConfig, Scenario, UavConfig

__all__ = ["warm_up", "warm_up_scenario", "notice_if_slow", "COLD_NOTICE"]


def warm_up_scenario(algorithm: Algorithm) -> Scenario:
    """A hovering UAV and a sphere seen at once, then leaving the range: in under a second it
    calls the sensing, bounding, filter (with and without a measurement), guidance decision
    and 100 Hz kernels."""
    start = (0.0, 0.0, -3.0)
    return Scenario(
        name=f"warm-up-{algorithm.value}",
        duration_s=1.0,
        uav=UavConfig(position_ned_m=start, goal_ned_m=start),
        obstacles=[
            ObstacleConfig(
                radius_m=1.0, position_ned_m=(9.5, 0.0, -3.0), velocity_ned_mps=(3.0, 0.0, 0.0)
            )
        ],  # fmt: skip
        guidance=GuidanceParams(algorithm=algorithm, stop_rule="duration"),
    )


COLD_NOTICE = (
    "hexavoid: compiling the simulation kernels on first use "
    "(about half a minute, once: later runs load them from the cache)"
)


@contextlib.contextmanager
def notice_if_slow(after_s: float, message: str) -> Iterator[None]:
    """Print ``message`` once on stderr if the block is still running after ``after_s`` [s];
    no thread is left behind when the block ends."""
    timer = threading.Timer(after_s, print, (message,), {"file": sys.stderr, "flush": True})
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()
        timer.join()  # the campaign's fork server forks after a warm-up: no stray thread


def warm_up(notice_after_s: float = 3.0) -> None:
    """Run the warm-up scenario once per avoidance algorithm (about 0.1 s with a warm cache).

    On a cold cache numba compiles the closed loop first; when the warm-up is still running
    after ``notice_after_s`` it says so once on stderr, so that a first run does not look hung.
    """
    with notice_if_slow(notice_after_s, COLD_NOTICE):
        for algorithm in (Algorithm.PROPOSED, Algorithm.BASELINE):
            simulate(warm_up_scenario(algorithm))
