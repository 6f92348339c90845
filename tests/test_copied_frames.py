"""Frames copied from another flight, the nominal one or another run's sighting: the runs that
copy them come out bit for bit the same."""

from __future__ import annotations

import numpy as np
import pytest

from hexavoid.campaign.montecarlo import draw_encounter, encounter_scenario, scenario_rng
from hexavoid.campaign.spec import load_campaign_spec
from hexavoid.guidance.registry import names
from hexavoid.sim.inputs import Nominal, Sighting
from hexavoid.sim.loop import nominal_flight, simulate, simulate_sighted
from hexavoid.sim.result import SimResult
from hexavoid.sim.scenario import load_scenario
from hexavoid.sim.trace import FRAME_N_VISIBLE


def _same_run(a: SimResult, b: SimResult) -> None:
    assert a.trace.keys() == b.trace.keys()
    for name, column in a.trace.items():
        assert np.array_equal(column, b.trace[name], equal_nan=True), name
    assert {**a.summary, "wall_time_s": 0} == {**b.summary, "wall_time_s": 0}


def _encounters(n: int) -> list:
    spec = load_campaign_spec("sim3")
    scenarios = []
    for index in range(n):
        enc = draw_encounter(scenario_rng(spec.seed, index), spec)
        scenarios += [encounter_scenario(spec, index, enc, a) for a in spec.algorithms]
    return scenarios


@pytest.fixture(scope="module")
def sim3_nominal() -> Nominal:
    return nominal_flight(load_campaign_spec("sim3").base)


@pytest.mark.parametrize("sc", _encounters(6), ids=lambda sc: f"{sc.name}-{sc.guidance.algorithm}")
def test_a_campaign_run_is_the_same_with_the_nominal_flight(sc, sim3_nominal) -> None:
    _same_run(simulate(sc), simulate(sc, sim3_nominal))


@pytest.mark.parametrize("name", ["sim1", "sim2"])
@pytest.mark.parametrize("algorithm", names())
def test_the_paper_runs_are_the_same_with_their_nominal_flight(name, algorithm) -> None:
    sc = load_scenario(name, [f"guidance.algorithm={algorithm}"])
    _same_run(simulate(sc), simulate(sc, nominal_flight(sc)))


def _marked(nominal: Nominal) -> Nominal:
    """``nominal`` with every wrench of its flight set to a value no run makes."""
    flight = nominal.flight
    return nominal._replace(flight=flight._replace(wrenches=np.full_like(flight.wrenches, 1234.5)))


def test_frames_are_copied_until_the_run_avoids(sim3_nominal) -> None:
    proposed, _, none = _encounters(1)
    run = simulate(none, _marked(sim3_nominal))
    # every step but the one the stop rule ended on, which has no wrench
    assert run.exit_status == "goal_reached" and (run.trace["thrust_N"][:-1] == 1234.5).all()
    assert np.isnan(run.trace["thrust_N"][-1])
    run = simulate(proposed, _marked(sim3_nominal)).trace
    copied = run["thrust_N"] == 1234.5
    first_avoid = int(np.argmax(run["mode"] == 1))
    assert 0 < first_avoid and copied[:first_avoid].all() and not copied[first_avoid:].any()


def test_a_nominal_flight_of_another_vehicle_is_refused(sim3_nominal) -> None:
    sc = _encounters(1)[0].model_copy(update={"controller": load_scenario(
        "sim1", ["controller.omega_h_radps=1.5"]).controller})  # fmt: skip
    with pytest.raises(ValueError, match="another vehicle or controller"):
        simulate(sc, sim3_nominal)


@pytest.mark.parametrize("index", range(6))
def test_campaign_runs_are_the_same_with_another_runs_sighting(index, sim3_nominal) -> None:
    runs = _encounters(index + 1)[-3:]  # proposed, baseline, none on one encounter
    for source in runs:
        _, sighting = simulate_sighted(source)
        for sc in runs:
            _same_run(simulate(sc), simulate_sighted(sc, sim3_nominal, sighting)[0])


def _marked_sighting(sighting: Sighting) -> Sighting:
    """``sighting`` with the point count of every frame that saw points set to one no frame
    of the encounter has (it feeds nothing back: only whether any point was seen does)."""
    states, frames, n_frames = sighting.flight
    frames = frames.copy()
    frames[frames[:, FRAME_N_VISIBLE] > 0, FRAME_N_VISIBLE] = 123456.0
    return sighting._replace(flight=(states, frames, n_frames))


def test_what_the_lidar_saw_is_copied_until_the_run_avoids() -> None:
    proposed, _, none = _encounters(1)
    _, sighting = simulate_sighted(none)
    marked = _marked_sighting(sighting)
    run = simulate_sighted(proposed, None, marked)[0].trace
    seen, copied = run["n_visible"] > 0, run["n_visible"] == 123456.0
    first_avoid = int(np.argmax(run["mode"] == 1))
    assert 0 < first_avoid and seen[:first_avoid].any()
    assert np.array_equal(copied[:first_avoid], seen[:first_avoid])
    assert seen[first_avoid:].any() and not copied[first_avoid + 10 :].any()


def test_a_sighting_of_another_encounter_is_refused() -> None:
    first, second = _encounters(2)[0], _encounters(2)[3]
    _, sighting = simulate_sighted(first)
    with pytest.raises(ValueError, match="other obstacles, or by another LiDAR"):
        simulate_sighted(second, None, sighting)
