"""The frame loop driven from Python, one LiDAR frame a call: :class:`Stepper`.

It calls the compiled stages of :mod:`hexavoid.sim.frame` in the order
:func:`~hexavoid.sim.loop.run_frames` does and writes the same arrays, so a run decided by
the scenario's built-in algorithm (:meth:`Stepper.step_builtin`) is bit for bit the run of
:func:`~hexavoid.sim.loop.simulate`; between :meth:`~Stepper.observe` and
:meth:`~Stepper.step` anything may decide: a Python plugin (:mod:`hexavoid.guidance.plugin`),
a registered compiled decision, an agent::

    st = Stepper(scenario)
    while not st.done:
        view = st.observe()          # sense, perceive, track this frame; a contract View
        st.step(decision)            # record it, then fly the frame's 100 Hz steps
    result = st.result()             # the SimResult simulate would give
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from hexavoid.estimation.track import M_RADIUS, M_STARTED, track_ready
from hexavoid.estimation.tracker import CONFIRMED, DELETED, T_ID, T_STATUS
from hexavoid.guidance.command import AVOID, yaw_command
from hexavoid.guidance.contract import Decision, Mode, PluginError, Sphere, Track, View
from hexavoid.guidance.kernel import KERNEL_MEMORY
from hexavoid.guidance.plugin import as_plugin, command_of, decide
from hexavoid.guidance.registry import NONE, entry
from hexavoid.sim.frame import (
    S_POINTS,
    advance,
    decide_builtin,
    ends_at_goal,
    observe,
    primary_estimate,
    primary_track,
    record_frame,
    track_frame,
)
from hexavoid.sim.inputs import Nominal, Sighting, build_world, loop_inputs
from hexavoid.sim.loop import (
    RUN_DIVERGED,
    RUN_GOAL_REACHED,
    RUN_TIME_LIMIT,
    finish_run,
    start_notes,
)
from hexavoid.sim.result import ExitStatus, SimResult
from hexavoid.sim.scenario import Scenario
from hexavoid.vehicle.control import C_WH, C_WV, C_ZH, C_ZV
from hexavoid.vehicle.dynamics import velocity_ned

__all__ = ["Stepper", "fly_stepped", "KERNEL_MEMORY"]


def _frozen(a: np.ndarray) -> np.ndarray:
    out = np.array(a, dtype=np.float64)
    out.flags.writeable = False
    return out


class Stepper:
    """One run of ``scenario``, a frame at a time (see the module doc). ``nominal`` and
    ``sighting`` save time as in :func:`~hexavoid.sim.loop.simulate_sighted`; ``algorithm``
    names the run in its result (default: the scenario's)."""

    def __init__(
        self, scenario: Scenario, nominal: Nominal | None = None,
        sighting: Sighting | None = None, algorithm: str | None = None,
    ) -> None:  # fmt: skip
        self.scenario = scenario
        self.algorithm = algorithm or scenario.guidance.algorithm
        self._nominal, self._sighting = nominal, sighting
        self.reset()

    def reset(self) -> None:
        """Back to t = 0: the UAV at rest at its start, a fresh filter and guidance memory."""
        self._wall0 = time.perf_counter()
        sc = self.scenario
        self._world = build_world(sc) if self._sighting is None else self._sighting.world
        self._in = loop_inputs(sc, self._world, self._nominal, self._sighting)
        self._notes = start_notes(self._world, self._in)
        self._x = self._in.x
        self._f = 0
        self._seen: int | None = None  # this frame's points, once sensed and tracked
        self._end: tuple[int, int] | None = None
        self._flown: tuple[int, int] | None = None  # the steps [k0, k1) the last frame recorded
        ctl = self._in.vehicle.controller
        self._kp_h = ctl[C_WH] / (2.0 * ctl[C_ZH])  # eqs 8-9: v_cmd = K_p (r_cmd - r)
        self._kz = ctl[C_WV] / (2.0 * ctl[C_ZV])  # eq 7 as a velocity loop of that damping

    @property
    def done(self) -> bool:
        """Whether the run has ended (time limit, stop rule or divergence)."""
        return self._end is not None

    @property
    def exit_status(self) -> ExitStatus | None:
        """How the run ended (its result's ``exit_status``); None while it runs."""
        if self._end is None:
            return None
        return (ExitStatus.TIME_LIMIT, ExitStatus.GOAL_REACHED, ExitStatus.DIVERGED)[self._end[0]]

    @property
    def frame(self) -> int:
        """The frame the next :meth:`step` flies."""
        return self._f

    def _observed(self) -> int:
        """This frame's number of points, sensed and tracked once."""
        if self._end is not None:
            raise RuntimeError("the run has ended")
        if self._seen is None:
            a, f = self._in, self._f
            self._seen = observe(self._x, f, f * a.spf, a.sighted, a.surfaces, a.centres,
                                 a.radii, a.lid, a.enclose, a.perception, a.work,
                                 a.visible)  # fmt: skip
            track_frame(f, a.perception, a.tracker)
        return self._seen

    def observe(self) -> View:
        """Sense, perceive and track this frame (once, however often called) and return what
        guidance may see of it (:class:`~hexavoid.guidance.contract.View`)."""
        self._observed()
        p, f = self._in.perception, self._f
        spheres = tuple(Sphere(_frozen(p.spheres[f, c, 0:3]), float(p.spheres[f, c, 3]),
                               int(p.spheres[f, c, S_POINTS]))
                        for c in range(int(p.n_spheres[f])))  # fmt: skip
        return self._view(spheres or (None,))

    def known(self) -> View:
        """What guidance knows now, without sensing a frame: the UAV's present state and the
        tracks as last updated, with no measurement (``measured`` all None). Also after the
        run has ended (its last state: a gym environment's final observation)."""
        return self._view((None,))

    def _view(self, spheres: tuple[Sphere | None, ...]) -> View:
        a, x = self._in, self._x
        t, filt, use = a.tracker.tracks, a.tracker.filt, a.tracker.use
        d_sm = a.guidance.safety_margin_m
        sensed = spheres[0] is not None  # else no cluster fed any track
        tracks = tuple(
            Track(_frozen(t.x[k]), _frozen(t.P[k]), bool(t.meta[k, M_STARTED] > 0.0),
                  bool(track_ready(t.meta[k], filt.delay_steps)), float(t.meta[k, M_RADIUS]),
                  float(t.meta[k, M_RADIUS] + d_sm), int(t.info[k, T_ID]),
                  bool(t.info[k, T_STATUS] == CONFIRMED), bool(use[k]),
                  int(t.fed[k]) if sensed else -1)
            for k in np.argsort(t.info[:, T_ID], kind="stable")
            if t.info[k, T_STATUS] != DELETED
        )  # fmt: skip
        if not tracks:  # none live: the filter's prior, not started (as before the first one)
            tracks = (Track(_frozen(filt.x0), _frozen(filt.P0), False, False, 0.0, 0.0 + d_sm),)
        return View(
            frame=self._f, t_s=self._t_s(), r_ned=_frozen(x[0:3]),
            v_ned=_frozen(velocity_ned(x)), euler_rad=_frozen(x[6:9]),
            omega_body_radps=_frozen(x[9:12]), goal_ned=_frozen(a.guidance.goal_ned_m),
            tracks=tracks, measured=spheres, options=self.scenario.guidance,
            kp_h_per_s=float(self._kp_h), kz_per_s=float(self._kz),
        )  # fmt: skip

    def step(self, decision: Decision | tuple[int, np.ndarray, float]) -> None:
        """Fly this frame with ``decision`` (a contract Decision, or ``(mode, r_cmd_ned,
        psi_cmd)`` with psi NaN for hexavoid's yaw rule): the frame's row is recorded, then
        the stop rule, then its 100 Hz steps."""
        self._observed()
        if isinstance(decision, Decision):
            decision = command_of(decision, self.algorithm,
                                  f"(frame {self._f}, t = {self._t_s():.2f} s)")  # fmt: skip
        mode, r_cmd, psi = decision
        if psi != psi:  # NaN: hexavoid's rule, facing the primary track's estimate
            g, tr = self._in.guidance, self._in.tracker
            k = primary_track(tr)
            xh = tr.tracks.x[max(k, 0)]
            facing = mode == AVOID and k >= 0
            psi = yaw_command(mode, facing, xh[0], xh[3], self._x[0:3], g.goal_ned_m, g.memory)
        self._fly(mode, r_cmd, psi)

    def kernel_command(self, kernel: Any, memory: np.ndarray) -> tuple[int, np.ndarray, float]:
        """This frame's command by a compiled decision of the registry's
        :data:`~hexavoid.guidance.registry.KERNEL_SIGNATURE`, which keeps its state in
        ``memory`` (:data:`KERNEL_MEMORY` floats, zeros at the start)."""
        self._observed()
        a, x, f = self._in, self._x, self._f
        _, xh, P, ready, radius_max = primary_estimate(a.tracker)
        n = int(a.perception.n_spheres[f])
        sphere = a.perception.spheres[f, 0] if n > 0 else np.zeros(5)
        try:
            mode, aim = kernel(self._t_s(), x[0:3].copy(), velocity_ned(x), xh.copy(), P.copy(),
                               ready, radius_max + a.guidance.safety_margin_m, n > 0,
                               sphere[0:3].copy(), float(sphere[3]),
                               a.guidance.goal_ned_m.copy(), memory)  # fmt: skip
        except Exception as err:
            raise PluginError(f"{self.algorithm} raised {type(err).__name__}: {err} "
                              f"(frame {self._f}, t = {self._t_s():.2f} s)") from err  # fmt: skip
        where = f"(frame {self._f}, t = {self._t_s():.2f} s)"
        if mode not in (Mode.GOAL, Mode.AVOID):
            raise PluginError(f"{self.algorithm}: mode {mode!r}: 0 (GOAL) or 1 (AVOID) {where}")
        return command_of(Decision(Mode(mode), aim), self.algorithm, where)

    def _t_s(self) -> float:
        return float(self._f * self._in.spf * self._in.dt)

    def step_builtin(self) -> None:
        """Fly this frame as the scenario's built-in algorithm decides (as ``run_frames``)."""
        self._observed()
        a, x = self._in, self._x
        self._fly(*decide_builtin(self._f, x, velocity_ned(x), self._t_s(), a.perception,
                                  a.tracker, a.guidance))  # fmt: skip

    def _fly(self, mode: int, r_cmd: np.ndarray, psi_cmd: float) -> None:
        n_seen = self._observed()
        a, x, f = self._in, self._x, self._f
        k0 = f * a.spf
        record_frame(a.frames[f], mode, r_cmd, psi_cmd, n_seen, f, a.perception, a.tracker,
                     a.guidance.safety_margin_m)  # fmt: skip
        self._seen = None
        self._flown = (k0, k0 + 1)
        if ends_at_goal(a.stop, mode, f, k0, x, velocity_ned(x), a.guidance.goal_ned_m,
                        a.centres, a.velocities, a.states, a.wrenches,
                        a.velocities_ned):  # fmt: skip
            self._end = (RUN_GOAL_REACHED, k0 + 1)
            return
        self._x, ok = advance(x, f, k0, a.spf, a.dt, r_cmd, psi_cmd, a.vehicle, a.nominal,
                              a.states, a.wrenches, a.velocities_ned)  # fmt: skip
        self._f += 1
        self._flown = (k0, k0 + a.spf)
        if not ok:
            self._end = (RUN_DIVERGED, k0 + a.spf)
        elif self._f == a.frames.shape[0]:
            self._end = (RUN_TIME_LIMIT, self._f * a.spf)

    def frame_separation_m(self) -> float:
        """The least true distance [m] from the UAV to an obstacle's surface (0 at contact,
        inf with no obstacle) over the frame last flown: its recorded 100 Hz steps and the
        state it ended in, as the trace's ``separation_m`` (NaN if the state is). The truth:
        for a reward or a test, never for guidance."""
        if self._flown is None:
            raise RuntimeError("no frame has been flown")
        k0, k1 = self._flown
        a = self._in
        r = np.vstack((a.states[k0:k1, 0:3], self._x[None, 0:3]))
        t = np.append(np.arange(k0, k1) * a.dt, self._t_s())[:, None]
        least = math.inf
        for ob in self._world.obstacles:
            gap = float((np.sqrt(np.sum((r - ob.position(t)) ** 2, axis=1)) - ob.radius_m).min())
            if gap != gap:
                return math.nan
            least = min(least, max(0.0, gap))
        return least

    def result(self) -> SimResult:
        """The run's result, as :func:`~hexavoid.sim.loop.simulate` makes it."""
        return self._finished()[0]

    def sighting(self) -> Sighting:
        """What the run's LiDAR saw (:func:`~hexavoid.sim.loop.simulate_sighted`)."""
        return self._finished()[1]

    def _finished(self) -> tuple[SimResult, Sighting]:
        if self._end is None:
            raise RuntimeError(f"the run has not ended (frame {self._f})")
        return finish_run(self.scenario, self._world, self._in, *self._end, self._notes,
                          self._wall0, self.algorithm)  # fmt: skip


def fly_stepped(sc: Scenario, plugin: Any, nominal: Nominal | None = None,
                sighting: Sighting | None = None) -> tuple[SimResult, Sighting]:  # fmt: skip
    """The run of ``sc`` decided by ``plugin`` (:func:`~hexavoid.guidance.plugin.as_plugin`;
    it measures and tracks as ``none`` does, and names the result), or with ``plugin`` None
    by ``sc``'s algorithm's compiled decision (an entry point's); its result and sighting,
    as :func:`~hexavoid.sim.loop.simulate_sighted`. A plugin's error raises
    :class:`~hexavoid.guidance.contract.PluginError`."""
    if plugin is None:
        kernel = entry(sc.guidance.algorithm).kernel
        st = Stepper(sc, nominal, sighting)
        memory = np.zeros(KERNEL_MEMORY)
        while not st.done:
            st.step(st.kernel_command(kernel, memory))
    else:
        p = as_plugin(plugin)
        flown = sc.model_copy(update={"guidance": sc.guidance.model_copy(
            update={"algorithm": NONE})})  # fmt: skip
        st = Stepper(flown, nominal, sighting, p.name)
        obj = p.instance()
        while not st.done:
            st.step(decide(p, obj, st.observe()))
    return st.result(), st.sighting()
