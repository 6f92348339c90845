"""The performance figures of ``hexavoid bench``, each measured here and returned as a dict.

Every timing is taken after :func:`hexavoid.sim.warmup.warm_up` (compiled code loaded), as the
best or a percentile of several repeats, on this machine, whose description comes with them.
The reference path is the same source with ``NUMBA_DISABLE_JIT=1``, timed in a subprocess on
the same workloads.
"""

from __future__ import annotations

import contextlib
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numba
import numpy as np

from hexavoid.estimation.tracker import TrackerParams
from hexavoid.forking import usable_cores
from hexavoid.guidance.options import GuidanceParams
from hexavoid.jit import njit
from hexavoid.params import ControllerParams, EstimatorParams, LidarParams, VehicleParams
from hexavoid.perception.bounding import ENCLOSE_FARTHEST_PAIR
from hexavoid.perception.params import PerceptionParams
from hexavoid.sensing.lidar import pack_lidar, xyz_rows
from hexavoid.sim.frame import frame_step, perceive, sense
from hexavoid.sim.inputs import frame_work, guidance_state, perception_state, tracker_state
from hexavoid.sim.loop import simulate
from hexavoid.sim.scenario import load_scenario
from hexavoid.sim.warmup import warm_up
from hexavoid.vehicle.dynamics import N_STATE, pack_vehicle, rk4_step, velocity_ned
from hexavoid.world.obstacles import sphere_surface_points

__all__ = ["machine", "closed_loop", "frame_latency", "campaign_wall", "reference_speedup",
           "rotorpy_dynamics", "command_walls", "run_all", "FRAME_CLOUD"]  # fmt: skip

FRAME_POINTS = (1000, 10000, 100000)  # cloud sizes of the frame latency
FRAME_CLOUD = (
    "the whole surface of a 1 m sphere (Fibonacci lattice, spacing chosen for the count) 4.5 to "
    "5.5 m ahead of a level UAV, all of it inside the eq-16 FoV (no occlusion: the back side "
    "is returned too); a frame: bounding sphere, Kalman step, proposed guidance; timed apart "
    "before it: the FoV test that returns the points (sensing)"
)


def machine() -> dict[str, Any]:
    """CPU model, cores and the versions that the figures depend on."""
    cpu = platform.processor() or platform.machine()
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    return {
        "cpu": cpu, "cores": usable_cores(), "platform": platform.platform(),
        "python": platform.python_version(), "numpy": np.__version__, "numba": numba.__version__,
    }  # fmt: skip


def _best_wall_s(fn: Any, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def closed_loop(
    scenario: str = "sim2", repeats: int = 7, sets: tuple[str, ...] = ()
) -> dict[str, Any]:
    """Real-time factor of ``simulate(load_scenario(scenario))`` (one thread, so one core):
    simulated seconds over the best wall time of ``repeats`` runs."""
    sc = load_scenario(scenario, list(sets))
    warm_up()
    simulated_s = len(simulate(sc).trace["t_s"]) * sc.controller.dt_s
    wall_s = _best_wall_s(lambda: simulate(sc), repeats)
    return {"scenario": scenario, "simulated_s": simulated_s, "wall_s": wall_s,
            "realtime_factor": simulated_s / wall_s}  # fmt: skip


def _frame_times_s(n_points: int, frames: int) -> np.ndarray:
    """Wall times (frames, 2) of the sensing (:func:`~hexavoid.sim.frame.sense`) and of the
    perception + tracker + guidance (:func:`~hexavoid.sim.frame.perceive`: clusters and their
    spheres, then :func:`~hexavoid.sim.frame.frame_step`), as the loop runs them, for each
    of ``frames`` LiDAR frames on a cloud of ``n_points`` (see :data:`FRAME_CLOUD`)."""
    surface = xyz_rows(sphere_surface_points(1.0, float(np.sqrt(4.0 * np.pi / n_points))))
    lp, gp = LidarParams(), GuidanceParams()
    lid = pack_lidar(lp)
    x = np.zeros(N_STATE)
    v_ned = velocity_ned(x)
    f_s = np.arange(frames) / frames
    centres = np.column_stack((5.5 - f_s, -0.3 + 0.2 * f_s, np.zeros(frames)))[None]
    pp = PerceptionParams()
    tracker = tracker_state(EstimatorParams(), TrackerParams(), pp.max_clusters, lp.period_s,
                            gp.exact_transition, frames)  # fmt: skip
    perception = perception_state(pp, frames)
    guidance = guidance_state(gp, np.zeros(3), 0.0)
    radii = np.array([1.0])
    work = frame_work((surface,))
    counts = np.empty(1)
    out = np.empty((frames, 2))
    for f in range(frames):
        t0 = time.perf_counter()
        pts = sense(x, f, (surface,), centres, radii, lid, work, counts)
        t1 = time.perf_counter()
        perceive(pts, f, ENCLOSE_FARTHEST_PAIR, perception, work)
        frame_step(f, x, v_ned, f * lp.period_s, perception, tracker, guidance)
        out[f] = t1 - t0, time.perf_counter() - t1
    return out


def frame_latency(points: tuple[int, ...] = FRAME_POINTS, frames: int = 200) -> dict[str, Any]:
    """Per-frame latency [ms] of perception + filter + guidance, median and p99, keyed by the
    point count as a string; with the p99 of the sensing before it and of both together."""
    warm_up()
    _frame_times_s(min(points), 3)
    result: dict[str, Any] = {}
    for n in points:
        ms = 1e3 * _frame_times_s(n, frames)
        sensing, frame = ms[:, 0], ms[:, 1]
        result[str(n)] = {
            "median": float(np.median(frame)), "p99": float(np.percentile(frame, 99)),
            "sensing_p99": float(np.percentile(sensing, 99)),
            "with_sensing_p99": float(np.percentile(sensing + frame, 99)),
        }  # fmt: skip
    return result


def campaign_wall(n: int = 500, workers: int | None = None, spec: str = "sim3") -> dict[str, Any]:
    """Wall time [s] of a fresh ``n``-scenario campaign on ``workers`` processes (all cores),
    and where the workers fork from (see :mod:`hexavoid.campaign.pool`): this process, which
    has the kernels loaded then, or the fork server."""
    from hexavoid.campaign.pool import forks_here
    from hexavoid.campaign.runner import run_campaign

    workers = workers or usable_cores()
    fork_from = "this process" if forks_here() else "the fork server"
    with tempfile.TemporaryDirectory(prefix="hexavoid-bench-") as out:
        t0 = time.perf_counter()
        run_campaign(spec, n=n, workers=workers, out=Path(out), force=True, progress=False)
        wall_s = time.perf_counter() - t0
    return {"spec": spec, "n": n, "workers": workers, "wall_s": wall_s,
            "workers_fork_from": fork_from}  # fmt: skip


def command_walls(mc_n: int = 500, cold: bool = True) -> dict[str, float]:
    """Wall time [s] of the goals' commands, each in a fresh ``python -m hexavoid.cli``
    process: ``run sim2`` from a cold JIT cache (an empty ``NUMBA_CACHE_DIR``, when ``cold``)
    and warm, with and without its figures, and ``campaign sim3 --n mc_n`` on all cores, with
    and without its figures."""
    walls: dict[str, float] = {}
    with tempfile.TemporaryDirectory(prefix="hexavoid-bench-") as tmp:

        def wall(name: str, args: list[str], env: dict[str, str] | None = None) -> None:
            argv = [*args, "--out", f"{tmp}/{name}"]
            t0 = time.perf_counter()
            run = subprocess.run([sys.executable, "-m", "hexavoid.cli", *argv], env=env,
                                 capture_output=True, text=True)  # fmt: skip
            walls[name] = time.perf_counter() - t0
            if run.returncode != 0:
                raise RuntimeError(f"hexavoid {' '.join(argv)}: exit {run.returncode}: "
                                   f"{run.stderr.strip()[-400:]}")  # fmt: skip

        if cold:
            wall("run_sim2_cold", ["run", "sim2"], {**os.environ, "NUMBA_CACHE_DIR": f"{tmp}/jit"})
        wall("run_sim2_warm", ["run", "sim2"])
        wall("run_sim2_warm_no_plots", ["run", "sim2", "--no-plots"])
        campaign = ["campaign", "sim3", "--n", str(mc_n), "--no-progress"]
        wall("campaign_sim3", campaign)
        wall("campaign_sim3_no_plots", [*campaign, "--no-plots"])
    return walls


def _workloads(duration_s: float, frame_points: int, frames: int, repeats: int) -> dict[str, Any]:
    """Best wall times [s] of the short Sim II and of the frame pipeline, whichever path."""
    sc = load_scenario("sim2", [f"duration_s={duration_s}", "guidance.stop_rule=duration"])
    closed_loop_s = _best_wall_s(lambda: simulate(sc), repeats)
    frames_s = _best_wall_s(lambda: _frame_times_s(frame_points, frames), repeats)
    return {"closed_loop_s": closed_loop_s, "frames_s": frames_s}


def reference_speedup(duration_s: float = 3.0, frame_points: int = 1000, frames: int = 20,
                      repeats: int = 3) -> dict[str, Any]:  # fmt: skip
    """Compiled over reference (``NUMBA_DISABLE_JIT=1``, a subprocess) wall time of the same
    Sim II cut to ``duration_s`` and of ``frames`` frames of ``frame_points`` points."""
    warm_up()
    compiled = _workloads(duration_s, frame_points, frames, repeats)
    args = f"{duration_s!r}, {frame_points}, {frames}, 1"
    code = f"import json, hexavoid.bench as b; print(json.dumps(b._workloads({args})))"
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    run = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True)  # fmt: skip
    reference = json.loads(run.stdout.strip().splitlines()[-1])
    return {
        "workload": f"sim2 cut to {duration_s} s; {frames} frames of {frame_points} points",
        "compiled_s": compiled, "reference_s": reference,
        "closed_loop": reference["closed_loop_s"] / compiled["closed_loop_s"],
        "frames": reference["frames_s"] / compiled["frames_s"],
    }  # fmt: skip


@njit
def _integrate(x: np.ndarray, u: np.ndarray, veh: np.ndarray, dt: float, n: int) -> np.ndarray:
    for _ in range(n):
        x = rk4_step(x, u, veh, dt)
    return x


def rotorpy_dynamics(sim_s: float = 2.0, repeats: int = 3) -> dict[str, Any] | None:
    """Dynamics-only wall time per simulated second, ours (eqs 1-5, RK4 at 100 Hz, hover
    wrench) against RotorPy's Multirotor (its default scipy RK45 per 0.01 s step, hover rotor
    speeds); None when RotorPy (the ``bench`` extra) is not installed."""
    try:
        from rotorpy.vehicles.hummingbird_params import quad_params
        from rotorpy.vehicles.multirotor import Multirotor
    except ImportError:
        return None
    from importlib.metadata import version

    dt, steps = ControllerParams().dt_s, round(sim_s / ControllerParams().dt_s)
    vp = VehicleParams()
    veh, u = pack_vehicle(vp), np.array([vp.mass_kg * vp.gravity_mps2, 0.0, 0.0, 0.0])
    x0 = np.zeros(N_STATE)
    _integrate(x0, u, veh, dt, 1)
    ours = _best_wall_s(lambda: _integrate(x0, u, veh, dt, steps), repeats) / sim_s
    quad = Multirotor(quad_params)
    hover = np.sqrt(quad_params["mass"] * 9.81 / (quad_params["num_rotors"] * quad_params["k_eta"]))
    control = {"cmd_motor_speeds": np.full(quad_params["num_rotors"], hover)}

    def fly_rotorpy() -> None:
        state = {k: np.array(v, dtype=float) for k, v in quad.initial_state.items()}
        for _ in range(steps):
            state = quad.step(state, control, dt)

    theirs = _best_wall_s(fly_rotorpy, repeats) / sim_s
    return {"hexavoid_s_per_sim_s": ours, "rotorpy_s_per_sim_s": theirs,
            "rotorpy_over_hexavoid": theirs / ours, "rotorpy": version("rotorpy")}  # fmt: skip


def run_all(points: tuple[int, ...] = FRAME_POINTS, frames: int = 200, mc_n: int = 500,
            repeats: int = 7, commands: bool = True) -> dict[str, Any]:  # fmt: skip
    """Every figure of ``hexavoid bench`` in one dict (the ``--json`` document); the commands'
    wall times (:func:`command_walls`, half a minute) only with ``commands``."""
    notes: dict[str, str] = {}
    loop = closed_loop(repeats=repeats)
    # throughput scaling, one worker against all, both with the kernels loaded before (the
    # first run also starts the fork server, where the workers fork from one)
    mc_one = campaign_wall(n=mc_n, workers=1)
    mc = campaign_wall(n=mc_n) if usable_cores() > 1 else mc_one
    rotor = rotorpy_dynamics()
    if rotor is None:
        notes["dynamics_vs_rotorpy"] = "RotorPy not installed (pip install 'hexavoid[bench]')"
    return {
        "machine": machine(),
        "closed_loop_realtime_factor": loop["realtime_factor"],
        "closed_loop": loop,
        "frame_latency_ms": frame_latency(points, frames),
        "frame_cloud": FRAME_CLOUD,
        "mc500_wall_s": mc["wall_s"],
        "campaign": mc,
        "campaign_scaling": {"one_worker_wall_s": mc_one["wall_s"],
                             "all_workers_wall_s": mc["wall_s"],
                             "speedup": mc_one["wall_s"] / mc["wall_s"]},
        "reference_speedup": reference_speedup(repeats=max(1, repeats // 2)),
        "dynamics_vs_rotorpy": rotor,
        "commands_wall_s": command_walls(mc_n) if commands else None,
        "notes": notes,
    }  # fmt: skip
