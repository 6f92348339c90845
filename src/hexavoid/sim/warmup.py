"""Load (or compile) every compiled kernel of the closed loop once, in this process.

Numba compiles a kernel at its first call and caches the machine code on disk
(:mod:`hexavoid.jit`). Calling :func:`warm_up` in a parent process before it starts workers
means the workers load the cache instead of all compiling at once, and a benchmark that
calls it first times warm code only.

On a cold cache the compile is split over two cores (:func:`compile_part`): a helper process
compiles the perception kernels while this one compiles the filter and guidance, then the
helper compiles the frame on them while this one compiles the 100 Hz flight; the frame loop
comes last. Each caller loads what the other process compiled from the cache, which keeps
each kernel's LLVM bitcode, so that it inlines it as if it had been compiled here.
"""

from __future__ import annotations

import contextlib
import subprocess
import sys
import threading
from collections.abc import Iterator

import numpy as np

from hexavoid.estimation.tracker import tracker_step
from hexavoid.guidance.command import guidance_step
from hexavoid.guidance.options import GuidanceParams
from hexavoid.guidance.registry import BASELINE, PROPOSED
from hexavoid.jit import jit_enabled, load_numba_target
from hexavoid.sim.frame import frame_step, perceive, sense
from hexavoid.sim.inner_loop import fly
from hexavoid.sim.inputs import build_world, loop_inputs
from hexavoid.sim.loop import result_of, run_frames, simulate
from hexavoid.sim.result import ExitStatus
from hexavoid.sim.scenario import ObstacleConfig, Scenario, UavConfig
from hexavoid.vehicle.dynamics import velocity_ned

__all__ = [
    "warm_up", "warm_up_scenario", "compile_part", "COMPILE_PARTS", "notice_if_slow", "COLD_NOTICE",
]  # fmt: skip


def warm_up_scenario(algorithm: str) -> Scenario:
    """A hovering UAV and a sphere seen at once, then leaving the range: in under a second it
    calls the sensing, bounding, filter (with and without a measurement), guidance decision
    and 100 Hz kernels."""
    start = (0.0, 0.0, -3.0)
    return Scenario(
        name=f"warm-up-{algorithm}",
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
    "(12-30 s, once: later runs load them from the cache)"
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
        timer.join()  # campaign workers fork after a warm-up: no stray thread


COMPILE_PARTS = ("perception", "decision", "flight", "frame")


def compile_part(part: str) -> None:
    """Compile (or load) one part of the kernels of :func:`hexavoid.sim.loop.run_frames`,
    called with the argument types the loop calls them with: ``"perception"`` (sensing and
    :func:`~hexavoid.sim.frame.perceive`: clusters and their spheres),
    ``"decision"`` (filter, guidance), ``"flight"`` (the 100 Hz steps, their trace and its
    summary) or ``"frame"`` (:func:`~hexavoid.sim.frame.frame_step`, which calls
    the decision's). A call that drifted from the loop's would only make the loop compile that
    kernel again itself: a slower cold start, the same results."""
    if part not in COMPILE_PARTS:
        raise ValueError(f"unknown part {part!r}: one of {', '.join(COMPILE_PARTS)}")
    sc = warm_up_scenario(PROPOSED)
    world = build_world(sc)
    a = loop_inputs(sc, world)
    x, centre = a.x, np.zeros(3)
    if part == "perception":  # observe compiles with the loop
        pts = sense(x, 0, a.surfaces, a.centres, a.radii, a.lid, a.work, a.visible[0])
        perceive(pts, 0, a.enclose, a.perception, a.work)
    elif part == "frame":
        frame_step(0, x, velocity_ned(x), 0.0, a.perception, a.tracker, a.guidance)
    elif part == "decision":
        tr, spheres = a.tracker, a.perception.spheres[0]
        tracker_step(spheres, 0, tr.tracks, tr.filt, tr.params)
        g = a.guidance
        # guidance_over with the loop's argument types, through the one-track entry
        guidance_step(g.algorithm, 0.0, x[0:3], velocity_ned(x), tr.tracks.x[0], True, 1.0,
                      True, centre, 1.0, g.safety_margin_m, g.hold_s, g.opts, g.goal_ned_m,
                      g.memory)  # fmt: skip
    else:
        v = a.vehicle
        steps = slice(0, a.spf)
        fly(x, centre, 0.0, v.controller, v.vehicle, v.B, v.B_pinv, a.dt, a.states[steps],
            a.wrenches[steps], a.velocities_ned[steps])  # fmt: skip
        result_of(sc, world, a, a.spf, ExitStatus.TIME_LIMIT)  # compiles the summary's kernels


_HELPER = """
import sys
from hexavoid.sim.warmup import compile_part
compile_part("perception")
if sys.stdin.read(1):  # the decision part is in the cache: the frame can be compiled
    compile_part("frame")
"""


def _cache_is_cold() -> bool:
    """True when numba's on-disk cache holds no frame loop for the current source. It reads
    numba's (private) cache index; anything unexpected counts as warm, which costs only the
    two-core compile."""
    try:
        return not run_frames._cache._cache_file._load_index()  # type: ignore[attr-defined]
    except (AttributeError, OSError):
        return False


def _compile_on_two_cores() -> None:
    """A helper process compiles perception and then the frame; this one compiles the
    decision, tells the helper, and compiles the flight; the frame loop comes after both.
    The helper is silent: if it fails, the loop compiles what is missing here (slower only),
    and a user sees no traceback that is not theirs."""
    helper = subprocess.Popen([sys.executable, "-c", _HELPER], stdin=subprocess.PIPE,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    assert helper.stdin is not None
    try:
        compile_part("decision")
        with contextlib.suppress(BrokenPipeError):  # a helper that died: the loop compiles it
            helper.stdin.write(b"1")
            helper.stdin.close()
        compile_part("flight")
    finally:  # after a failure here the helper reads the end of its input and stops
        with contextlib.suppress(BrokenPipeError):
            helper.stdin.close()
        helper.wait()


def warm_up(notice_after_s: float = 3.0) -> None:
    """Run the warm-up scenario once per avoidance algorithm (0.23-0.27 s with a warm cache,
    nearly all of it numba loading its target, 0.18-0.2 s, and the kernels, 0.06 s).

    On a cold cache numba compiles the closed loop first, on two cores; when the warm-up is
    still running after ``notice_after_s`` it says so once on stderr, so that a first run
    does not look hung.
    """
    load_numba_target()
    with notice_if_slow(notice_after_s, COLD_NOTICE):
        if jit_enabled() and _cache_is_cold():
            _compile_on_two_cores()
        for algorithm in (PROPOSED, BASELINE):
            simulate(warm_up_scenario(algorithm))
