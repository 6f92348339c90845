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

import time
from typing import Any

import numpy as np
from numba import types
from numba.core.typing.typeof import Purpose, typeof

from hexavoid.guidance.contract import PluginError
from hexavoid.guidance.kernel import KERNEL_TYPE, quiet_first_class
from hexavoid.guidance.registry import A_KERNEL, NONE, entry
from hexavoid.jit import jit_enabled, njit
from hexavoid.sim.frame import (
    advance,
    decide_kernel,
    ends_at_goal,
    frame_step,
    observe,
    record_frame,
    track_frame,
)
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
from hexavoid.sim.trace import FRAME_MODE, Trace
from hexavoid.vehicle.dynamics import velocity_ned

__all__ = ["simulate", "simulate_sighted", "result_of", "run_frames", "fly_frames",
           "nominal_flight", "start_notes", "finish_run", "RUN_TIME_LIMIT", "RUN_GOAL_REACHED",
           "RUN_DIVERGED", "RUN_KERNEL_REFUSED"]  # fmt: skip

RUN_TIME_LIMIT, RUN_GOAL_REACHED, RUN_DIVERGED, RUN_KERNEL_REFUSED = 0, 1, 2, 3


@njit
def run_frames(
    x: np.ndarray, spf: int, dt: float, vehicle: FlightParams, lid: np.ndarray,
    surfaces: tuple, centres: np.ndarray, velocities: np.ndarray, radii: np.ndarray,
    enclose: int, perception: Perception, tracker: TrackerInputs, guidance: GuidanceInputs,
    kernel: tuple, stop: StopRule, nominal: NominalFlight, sighted: SightedFrames,
    states: np.ndarray, wrenches: np.ndarray, velocities_ned: np.ndarray, frames: np.ndarray,
    visible: np.ndarray, work: FrameWork,
) -> tuple[int, int]:  # fmt: skip
    """Fly every frame; returns (RUN_* status, number of 100 Hz steps recorded).

    The NamedTuple arguments are :mod:`hexavoid.sim.stages`'; ``kernel`` = (decide, memory)
    of an entry point (:mod:`hexavoid.guidance.kernel`; called when ``guidance.algorithm`` is
    ``A_KERNEL``; an invalid decision ends the run with ``RUN_KERNEL_REFUSED`` at its frame's
    first step); ``nominal`` a nominal flight's frames (``n_frames`` 0: none), ``sighted`` a
    :class:`~hexavoid.sim.inputs.Sighting`'s (its spheres in ``perception.sighted``);
    ``visible`` (frames, obstacles) gets each obstacle's count of returned points in each
    frame sensed or copied.
    """
    goal, d_sm = guidance.goal_ned_m, guidance.safety_margin_m
    for f in range(frames.shape[0]):
        k0 = f * spf
        t_s = k0 * dt
        v_ned = velocity_ned(x)
        n_seen = observe(x, f, k0, sighted, surfaces, centres, radii, lid, enclose, perception,
                         work, visible)  # fmt: skip
        if guidance.algorithm == A_KERNEL:
            track_frame(f, perception, tracker)
            mode, r_cmd, psi_cmd, valid = decide_kernel(f, x, v_ned, t_s, perception, tracker,
                                                        guidance, kernel)  # fmt: skip
            if not valid:
                return RUN_KERNEL_REFUSED, k0
        else:
            mode, r_cmd, psi_cmd = frame_step(f, x, v_ned, t_s, perception, tracker, guidance)
        record_frame(frames[f], mode, r_cmd, psi_cmd, n_seen, f, perception, tracker, d_sm)
        if ends_at_goal(stop, mode, f, k0, x, v_ned, goal, centres, velocities, states, wrenches,
                        velocities_ned):  # fmt: skip
            return RUN_GOAL_REACHED, k0 + 1
        x, ok = advance(x, f, k0, spf, dt, r_cmd, psi_cmd, vehicle, nominal, states, wrenches,
                        velocities_ned)  # fmt: skip
        if not ok:
            return RUN_DIVERGED, k0 + spf
    return RUN_TIME_LIMIT, frames.shape[0] * spf


try:  # numba's own key of an argument's type (its dispatcher's), ~0.4 us a tuple
    from numba._dispatcher import compute_fingerprint
except ImportError:  # pragma: no cover - then every call types its arguments (~0.75 ms)
    compute_fingerprint = None  # type: ignore[assignment]
_fingerprint: Any = compute_fingerprint

_KERNEL_AT = LoopInputs._fields.index("kernel")
with quiet_first_class():  # a tuple type unifies its items' types, which warns of them
    _KERNEL_SLOT = types.Tuple((KERNEL_TYPE, types.float64[::1]))
_ENTRIES: dict[tuple, Any] = {}  # the arguments' fingerprints -> run_frames' compiled entry


def fly_frames(inputs: LoopInputs) -> tuple[int, int]:
    """``run_frames(*inputs)`` with its ``kernel`` argument typed as the kernel slot
    (:data:`~hexavoid.guidance.kernel.KERNEL_TYPE`): the dispatcher would type a kernel by its
    identity, which numba's on-disk cache cannot key. The entry is compiled (or loaded from the
    cache) once a process for each set of argument types, found again by their fingerprints."""
    if not jit_enabled():
        return run_frames(*inputs)  # type: ignore[no-any-return]
    key = None
    if _fingerprint is not None:
        key = tuple(_fingerprint(v) for i, v in enumerate(inputs) if i != _KERNEL_AT)
    found = _ENTRIES.get(key) if key is not None else None
    if found is None:
        sig = tuple(_KERNEL_SLOT if i == _KERNEL_AT else typeof(v, Purpose.argument)
                    for i, v in enumerate(inputs))  # fmt: skip
        with quiet_first_class():
            found = run_frames.compile(sig)  # type: ignore[attr-defined]
        if key is not None:
            _ENTRIES[key] = found
    return found(*inputs)  # type: ignore[no-any-return]


def _kernel_failed(sc: Scenario, inputs: LoopInputs, why: str) -> PluginError:
    """The error of an entry point's run that ``why`` ended in its first unrecorded frame."""
    f = int(np.argmax(np.isnan(inputs.frames[:, FRAME_MODE])))
    return PluginError(f"{sc.guidance.algorithm} {why} (frame {f}, "
                       f"t = {f * inputs.spf * inputs.dt:.2f} s)")  # fmt: skip


def nominal_flight(sc: Scenario) -> Nominal:
    """``sc`` flown with no obstacle and no avoidance, for its whole duration (see the module
    doc): the flight that runs of ``sc``'s vehicle from ``sc``'s start follow until they avoid."""
    free = sc.model_copy(update={
        "obstacles": [],
        "guidance": sc.guidance.model_copy(update={"algorithm": NONE,
                                                   "stop_rule": "duration"}),
    })  # fmt: skip
    inputs = loop_inputs(free, build_world(free))
    status, k_end = fly_frames(inputs)
    n_frames = k_end // inputs.spf if status == RUN_TIME_LIMIT else 0
    return nominal_of(inputs, n_frames)


def result_of(
    sc: Scenario, world: World, inputs: LoopInputs, k_end: int, exit_status: ExitStatus,
    message: str = "", wall_time_s: float = 0.0, algorithm: str | None = None,
) -> SimResult:  # fmt: skip
    """The result of the first ``k_end`` steps that :func:`run_frames` recorded into
    ``inputs`` for ``sc`` in ``world``, by ``algorithm`` (default: ``sc``'s)."""
    gp = sc.guidance
    # the obstacle's columns are those of the first obstacle, the separation the least of all
    trace = Trace(world.obstacles, inputs.states[:k_end], inputs.wrenches[:k_end],
                  inputs.velocities_ned[:k_end], inputs.frames, inputs.spf, inputs.dt,
                  inputs.visible, inputs.tracker.log[: inputs.tracker.n_log[0]])  # fmt: skip
    return SimResult(
        scenario_name=sc.name, algorithm=algorithm or gp.algorithm, profile=gp.profile,
        exit_status=exit_status, trace=trace, safety_margin_m=gp.safety_margin_m,
        goal_tolerance_m=gp.goal_tolerance_m, goal_speed_mps=gp.goal_speed_mps,
        goal_ned_m=sc.uav.goal_ned_m, frame_period_s=sc.lidar.period_s, step_s=inputs.dt,
        obstacle_radius_m=world.obstacles[0].radius_m if world.obstacles else None,
        wall_time_s=wall_time_s, message=message,
    )  # fmt: skip


def start_notes(world: World, inputs: LoopInputs) -> list[str]:
    """What a run's message says of its start (before the loop overwrites ``inputs.x``): a UAV
    that starts inside an obstacle is a valid scenario, in contact from t = 0."""
    return [
        f"the UAV starts inside obstacle {i}: contact from t = 0"
        for i, ob in enumerate(world.obstacles)
        if ob.surface_distance(inputs.x[0:3], 0.0) == 0.0
    ]


def finish_run(
    sc: Scenario, world: World, inputs: LoopInputs, status: int, k_end: int, notes: list[str],
    wall0: float, algorithm: str | None = None,
) -> tuple[SimResult, Sighting]:  # fmt: skip
    """The result and the sighting of a run that ended with ``(status, k_end)`` (RUN_*, the
    steps recorded), its wall time counted from ``wall0`` (``time.perf_counter``)."""
    exit_status = (ExitStatus.TIME_LIMIT, ExitStatus.GOAL_REACHED, ExitStatus.DIVERGED)[status]
    if exit_status is ExitStatus.DIVERGED:
        dt = inputs.dt
        notes = [*notes, f"state diverged between t={(k_end - inputs.spf) * dt:.2f} s and "
                         f"t={k_end * dt:.2f} s"]  # fmt: skip
    result = result_of(sc, world, inputs, k_end, exit_status, "; ".join(notes),
                       time.perf_counter() - wall0, algorithm)  # fmt: skip
    return result, sighting_of(sc, world, inputs, k_end)


def simulate(sc: Scenario, nominal: Nominal | None = None, plugin: Any = None) -> SimResult:
    """Run one scenario to its stop rule, its duration, or divergence; ``nominal`` (of
    :func:`nominal_flight`) only saves time, the result is the same with it or without.
    ``plugin``: a guidance plugin (``docs/plugins.md``: a class, an instance or a
    :class:`~hexavoid.guidance.plugin.Plugin`) that flies instead of the scenario's
    algorithm, with ``none``'s measurement and filter."""
    return simulate_sighted(sc, nominal, None, plugin)[0]


def simulate_sighted(
    sc: Scenario, nominal: Nominal | None = None, sighting: Sighting | None = None,
    plugin: Any = None,
) -> tuple[SimResult, Sighting]:  # fmt: skip
    """:func:`simulate`, and what the run's LiDAR saw. Given the ``sighting`` of a run of
    another algorithm on the same encounter, each frame that starts in the state that one
    started it in is not sensed and bounded again but copied: the same numbers, since what
    the LiDAR returns depends only on the UAV's state and the obstacles at the frame."""
    if plugin is not None:
        from hexavoid.sim.stepper import fly_stepped  # it builds on this module

        return fly_stepped(sc, plugin, nominal, sighting)
    wall0 = time.perf_counter()
    world = build_world(sc) if sighting is None else sighting.world
    inputs = loop_inputs(sc, world, nominal, sighting)
    notes = start_notes(world, inputs)
    if entry(sc.guidance.algorithm).kernel is None:
        status, k_end = fly_frames(inputs)
    else:  # an entry point's kernel, in the same compiled loop
        try:
            status, k_end = fly_frames(inputs)
        except Exception as err:
            raise _kernel_failed(sc, inputs, f"raised {type(err).__name__}: {err}") from err
        if status == RUN_KERNEL_REFUSED:
            raise _kernel_failed(sc, inputs, "returned a mode other than 0 (GOAL) or 1 (AVOID), "
                                 "or an r_cmd_ned other than 3 finite floats")  # fmt: skip
    return finish_run(sc, world, inputs, status, k_end, notes, wall0)
