"""The cost of a run, known before it runs (hexavoid.sim.budget): the estimate against the
memory a real run allocates, the limits far from the paper's runs, and the refusals."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from pydantic import ValidationError

from hexavoid.campaign.spec import load_campaign_spec
from hexavoid.errors import UserError
from hexavoid.sim.budget import MAX_RUN_BYTES, MAX_STEPS, MAX_SURFACE_POINTS, run_bytes
from hexavoid.sim.scenario import Scenario, load_scenario
from hexavoid.world.obstacles import sphere_surface_points, surface_point_count

# One run in a fresh process, as `hexavoid run sim2 --no-plots` makes it (the trace written
# too): the peak of what numpy allocates (tracemalloc) from the scenario to the written files.
_MEASURE = """
import json, sys, tempfile, tracemalloc
from pathlib import Path
import pyarrow.parquet  # imported before the measurement, as a warm command has it
from hexavoid.sim.loop import simulate
from hexavoid.sim.output import write_run
from hexavoid.sim.scenario import load_scenario
from hexavoid.sim.warmup import warm_up
from hexavoid.world.obstacles import surface_point_count

sc = load_scenario("sim2", sys.argv[1:])
warm_up()
with tempfile.TemporaryDirectory() as out:
    tracemalloc.start()
    write_run(simulate(sc), Path(out))
    peak = tracemalloc.get_traced_memory()[1]
points = sum(surface_point_count(o.radius_m, o.point_spacing_m) for o in sc.obstacles)
print(json.dumps({"steps": sc.n_steps, "frames": sc.n_steps // sc.steps_per_frame,
                  "points": points, "peak": peak}))
"""


def _measured(sets: list[str]) -> dict[str, int]:
    proc = subprocess.run([sys.executable, "-c", _MEASURE, *sets], capture_output=True,
                          text=True, timeout=300, check=True)  # fmt: skip
    return json.loads(proc.stdout.splitlines()[-1])


@pytest.mark.parametrize(
    "sets",
    [
        # every step flown: the 100 Hz arrays and the trace dominate (1e5 steps, 6 082 points)
        ["guidance.stop_rule=duration", "duration_s=1000"],
        # the surface points dominate (4.0e5 points, 100 steps); a spacing no other run uses,
        # so that the lattice is built here, not taken from a cache
        ["guidance.stop_rule=duration", "duration_s=1", "obstacles.0.point_spacing_m=0.01231"],
    ],
    ids=["steps", "points"],
)
@pytest.mark.slow
def test_the_estimate_is_within_a_factor_2_of_what_a_run_allocates(sets: list[str]) -> None:
    m = _measured(sets)
    estimate = run_bytes(m["steps"], m["frames"], m["points"])
    assert 0.5 <= m["peak"] / estimate <= 2.0, (m, estimate)


def test_the_paper_runs_are_far_inside_the_limits() -> None:
    for name in ("sim1", "sim2"):
        sc = load_scenario(name)
        points = sum(surface_point_count(o.radius_m, o.point_spacing_m) for o in sc.obstacles)
        assert sc.n_steps * 100 < MAX_STEPS and points * 100 < MAX_SURFACE_POINTS
        assert run_bytes(sc.n_steps, sc.n_steps // sc.steps_per_frame, points) * 100 < MAX_RUN_BYTES
    spec = load_campaign_spec("sim3")  # its largest drawn obstacle: radius 3 m, 0.1 m apart
    base = spec.base
    points = surface_point_count(spec.draw.radius_m.high, 0.1)
    assert points == 11310 and points * 100 < MAX_SURFACE_POINTS
    assert run_bytes(base.n_steps, base.n_steps // base.steps_per_frame, points) * 100 < (
        MAX_RUN_BYTES
    )


def test_surface_point_count_is_the_lattice_size_and_never_overflows() -> None:
    for radius, spacing in ((1.0, 0.1), (2.2, 0.1), (3.0, 0.07), (1e-300, 0.1), (0.5, 10.0)):
        assert surface_point_count(radius, spacing) == len(sphere_surface_points(radius, spacing))
    assert surface_point_count(1e200, 0.1) == float("inf")  # R^2 past the floats
    assert surface_point_count(1.0, 1e300) == 4  # spacing^2 past the floats
    assert surface_point_count(1e160, 1e-160) == float("inf")
    assert surface_point_count(1.0, 1e-300) == float("inf")  # spacing^2 below the floats
    assert surface_point_count(1e-300, 1e-300) == 13  # both squares below the floats


@pytest.mark.parametrize(
    ("sets", "message"),
    [
        (["obstacles.0.point_spacing_m=1e-6"],
         "obstacles.0.point_spacing_m: 1e-06 m on a sphere of radius_m = 2.2 m gives 6.08e+13 "
         "surface points (limit 2000000)"),
        (["obstacles.0.radius_m=1e3"], "obstacles.0.radius_m: 1000 m at point_spacing_m = 0.1 m"),
        (["duration_s=1e9"], "duration_s: 1e+09 s is 1.00e+11 steps of controller.dt_s = 0.01 s "
                             "(limit 5000000)"),
        (["controller.dt_s=1e-300"], "duration_s: 20 s is 2.00e+301 steps of controller.dt_s"),
        (["lidar.period_s=1e300"], "lidar.period_s: 1e+300 s is 1.00e+302 steps"),
        (["lidar.period_s=30000", "duration_s=40000"], "in whole frames of lidar.period_s"),
        (["duration_s=1e-300"], "duration_s: 1e-300 s is less than one step of controller.dt_s"),
        (["lidar.period_s=0.01", "duration_s=11600", "obstacles.0.point_spacing_m=0.0056"],
         "duration_s: 11600 s is 1160000 steps; with 1939453 surface points they need about "
         "4.1 GiB (limit 4 GiB)"),
    ],
)  # fmt: skip
def test_a_scenario_beyond_a_limit_is_refused_naming_the_field(
    sets: list[str], message: str
) -> None:
    with pytest.raises(UserError) as err:
        load_scenario("sim2", sets)
    assert message in str(err.value)


def test_the_python_api_refuses_it_too() -> None:
    raw = load_scenario("sim2").model_dump(mode="json")
    with pytest.raises(ValidationError, match="obstacles.0.point_spacing_m"):
        Scenario.model_validate({**raw, "obstacles": [{**raw["obstacles"][0],
                                                       "point_spacing_m": 1e-4}]})  # fmt: skip


@pytest.mark.parametrize(
    ("sets", "message"),
    [
        (["base.duration_s=1e12"], "base.duration_s: 1e+12 s is 1.00e+14 steps"),
        (["draw.radius_m.high=1e3"],
         "draw.radius_m.high: 1000 m at the drawn obstacle's point spacing of 0.1 m gives "
         "1.26e+09 surface points (limit 2000000)"),
        (["base.lidar.period_s=1e300"], "base.lidar.period_s: 1e+300 s"),
    ],
)  # fmt: skip
def test_a_campaign_is_costed_from_its_upper_bounds(sets: list[str], message: str) -> None:
    with pytest.raises(UserError) as err:
        load_campaign_spec("sim3", sets)
    assert message in str(err.value)
