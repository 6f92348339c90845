"""The Python-driven frame loop (sim/stepper.py) calls the compiled stages as run_frames
does: driven by the built-in decision, it flies simulate's run bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from hexavoid.campaign.montecarlo import draw_encounter, encounter_scenario, scenario_rng
from hexavoid.campaign.spec import load_campaign_spec
from hexavoid.guidance.contract import Decision, Mode
from hexavoid.sim.loop import nominal_flight, simulate, simulate_sighted
from hexavoid.sim.result import SimResult
from hexavoid.sim.scenario import load_scenario
from hexavoid.sim.stepper import Stepper

BUILTINS = ("proposed", "baseline", "none", "robust")


def same_run(a: SimResult, b: SimResult, *ignored: str) -> None:
    """Every trace column bit for bit, and the summary but for ``ignored`` and wall time."""
    assert a.trace.keys() == b.trace.keys()
    for name, column in a.trace.items():
        assert np.array_equal(column, b.trace[name], equal_nan=True), name
    drop = {"wall_time_s", *ignored}
    assert {k: v for k, v in a.summary.items() if k not in drop} == {
        k: v for k, v in b.summary.items() if k not in drop
    }


def _stepped(st: Stepper) -> SimResult:
    while not st.done:
        st.step_builtin()
    return st.result()


@pytest.mark.parametrize("algorithm", BUILTINS)
@pytest.mark.parametrize("name", ["sim1", "sim2"])
def test_the_stepper_flies_simulates_run(name: str, algorithm: str) -> None:
    sc = load_scenario(name, [f"guidance.algorithm={algorithm}"])
    same_run(simulate(sc), _stepped(Stepper(sc)))


def test_the_stepper_copies_what_the_compiled_loop_copies() -> None:
    """With a nominal flight and another run's sighting (a campaign's), as run_frames."""
    spec = load_campaign_spec("sim3")
    nominal = nominal_flight(spec.base)
    for index in range(3):
        enc = draw_encounter(scenario_rng(spec.seed, index), spec)
        _, seen = simulate_sighted(encounter_scenario(spec, index, enc, "none"), nominal)
        sc = encounter_scenario(spec, index, enc, "proposed")
        same_run(simulate_sighted(sc, nominal, seen)[0], _stepped(Stepper(sc, nominal, seen)))


def test_observing_twice_tracks_the_frame_once() -> None:
    sc = load_scenario("sim1", ["guidance.algorithm=none"])
    st = Stepper(sc)
    first = None
    while not st.done:
        view = st.observe()
        again = st.observe()
        assert np.array_equal(view.tracks[0].estimate, again.tracks[0].estimate)
        first = first or (view if view.measured[0] is not None else None)
        st.step(Decision(Mode.GOAL, view.goal_ned))
    same_run(simulate(sc), st.result(), "algorithm")
    assert first is not None and first.tracks[0].started
    assert first.t_s == pytest.approx(2.4)  # the paper's Sim I first detection
    assert not first.tracks[0].estimate.flags.writeable  # a view cannot change the filter


def test_a_run_not_ended_has_no_result_and_an_ended_one_no_step() -> None:
    st = Stepper(load_scenario("sim2", ["duration_s=0.2"]))
    with pytest.raises(RuntimeError, match="not ended"):
        st.result()
    st.step_builtin()
    st.step_builtin()
    assert st.done and st.result().trace["t_s"].shape == (20,)
    with pytest.raises(RuntimeError, match="ended"):
        st.observe()


def test_the_frame_separation_is_the_traces_over_each_frame_flown() -> None:
    """frame_separation_m (a gym reward's truth) covers each frame's recorded steps and the
    state it ended in: over a run, the least is the trace's least or the final state's."""
    sc = load_scenario("sim1", ["guidance.algorithm=proposed"])
    st = Stepper(sc)
    with pytest.raises(RuntimeError, match="no frame"):
        st.frame_separation_m()
    assert st.exit_status is None
    per_frame = []
    while not st.done:
        st.step_builtin()
        per_frame.append(st.frame_separation_m())
    result = st.result()
    assert st.exit_status is result.exit_status
    sep = result.trace["separation_m"]
    spf = sc.steps_per_frame
    for f in range(len(per_frame) - 1):  # each frame: its steps and the next frame's first
        assert per_frame[f] == pytest.approx(sep[f * spf : (f + 1) * spf + 1].min(), abs=1e-12)
    assert min(per_frame) <= result.summary["min_separation_m"] + 1e-6


def test_known_is_the_state_and_tracks_without_sensing_also_after_the_end() -> None:
    st = Stepper(load_scenario("sim1", ["guidance.algorithm=none", "duration_s=3.0"]))
    while not st.done:
        view = st.observe()
        known = st.known()
        assert known.measured == (None,)
        assert np.array_equal(known.tracks[0].estimate, view.tracks[0].estimate)
        assert np.array_equal(known.r_ned, view.r_ned)
        st.step(Decision(Mode.GOAL, view.goal_ned))
    end = st.known()  # the run's last state: the trace's last row flown one frame on
    assert end.t_s == pytest.approx(3.0) and end.tracks[0].started
    assert not np.array_equal(end.r_ned, view.r_ned)
    assert st.exit_status == "time_limit"
