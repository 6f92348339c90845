"""``hexavoid bench`` at tiny sizes: every figure is there, with its type and its meaning.

No timing is asserted: the numbers depend on the machine. What is asserted is what they are
made of (a real-time factor is simulated over wall time, a p99 is at least the median, the
frame cloud is wholly visible) and the document the CLI prints.
"""

from __future__ import annotations

import importlib.util
import json
import math

import numpy as np
import pytest

from hexavoid.bench import (
    _frame_times_s,
    closed_loop,
    command_walls,
    frame_latency,
    machine,
    rotorpy_dynamics,
)
from hexavoid.cli import main
from hexavoid.cli.bench import _table
from hexavoid.params import LidarParams
from hexavoid.sensing.lidar import pack_lidar, visible_points_of
from hexavoid.world.obstacles import sphere_surface_points


def test_machine_names_the_cpu_cores_and_versions() -> None:
    m = machine()
    assert {"cpu", "cores", "platform", "python", "numpy", "numba"} <= m.keys()
    assert isinstance(m["cpu"], str) and m["cpu"]
    assert isinstance(m["cores"], int) and m["cores"] >= 1
    assert m["numpy"] == np.__version__


def test_closed_loop_factor_is_simulated_over_wall_time() -> None:
    r = closed_loop("sim1", repeats=1, sets=("duration_s=0.5", "guidance.stop_rule=duration"))
    assert r["simulated_s"] == pytest.approx(0.5)  # 50 steps of 10 ms
    assert r["wall_s"] > 0.0
    assert r["realtime_factor"] == r["simulated_s"] / r["wall_s"]


def test_frame_latency_is_keyed_by_point_count() -> None:
    r = frame_latency(points=(150, 400), frames=4)
    assert set(r) == {"150", "400"}
    for lat in r.values():
        assert set(lat) == {"median", "p99", "sensing_p99", "with_sensing_p99"}
        # the p99 of a sum of positive times is at least the p99 of either
        assert 0.0 < lat["median"] <= lat["p99"] <= lat["with_sensing_p99"]
        assert 0.0 < lat["sensing_p99"] <= lat["with_sensing_p99"]


def test_the_frame_cloud_is_a_whole_sphere_inside_the_fov() -> None:
    n = 5000
    surface = sphere_surface_points(1.0, float(np.sqrt(4.0 * np.pi / n)))
    assert len(surface) == n
    for centre in ([5.5, -0.3, 0.0], [4.5, -0.1, 0.0]):  # the first and last frames
        seen = visible_points_of(surface, np.array(centre), np.zeros(12), pack_lidar(LidarParams()))
        assert len(seen) == n
    assert _frame_times_s(n, 2).shape == (2, 2)


def test_rotorpy_comparison_is_null_without_the_extra() -> None:
    r = rotorpy_dynamics(sim_s=0.05, repeats=1)
    if importlib.util.find_spec("rotorpy") is None:
        assert r is None
    else:
        assert r is not None and r["rotorpy_s_per_sim_s"] > 0.0


@pytest.mark.slow
def test_bench_json_document_and_table(capsys: pytest.CaptureFixture[str]) -> None:
    """The whole bench at tiny sizes: a fresh 2-scenario campaign on the process pool and the
    reference path in a NUMBA_DISABLE_JIT=1 subprocess included."""
    argv = [
        "bench",
        "--json",
        "--points",
        "150",
        "--frames",
        "2",
        "--mc-n",
        "2",
        "--repeats",
        "1",
        "--no-commands",
    ]
    assert main(argv) == 0
    doc = json.loads(capsys.readouterr().out)
    assert {"machine", "closed_loop_realtime_factor", "frame_latency_ms", "mc500_wall_s",
            "reference_speedup", "dynamics_vs_rotorpy", "notes"} <= doc.keys()  # fmt: skip
    assert math.isfinite(doc["closed_loop_realtime_factor"])
    assert set(doc["frame_latency_ms"]) == {"150"}
    assert doc["campaign"]["n"] == 2 and doc["mc500_wall_s"] == doc["campaign"]["wall_s"]
    assert doc["campaign"]["workers_fork_from"] in ("this process", "the fork server")
    scaling = doc["campaign_scaling"]
    assert scaling["speedup"] == scaling["one_worker_wall_s"] / scaling["all_workers_wall_s"]
    ref = doc["reference_speedup"]
    assert ref["closed_loop"] == ref["reference_s"]["closed_loop_s"] / ref["compiled_s"][
        "closed_loop_s"]  # fmt: skip
    assert ref["frames"] > 0.0
    if doc["dynamics_vs_rotorpy"] is None:
        assert "dynamics_vs_rotorpy" in doc["notes"]
    assert doc["commands_wall_s"] is None
    text = _table(doc)
    assert doc["machine"]["cpu"] in text and "150 points" in text and "not timed" in text


@pytest.mark.slow
def test_the_commands_are_timed_in_fresh_processes() -> None:
    """Real ``python -m hexavoid.cli`` processes; the cold run is left out (it compiles)."""
    walls = command_walls(mc_n=2, cold=False)
    assert set(walls) == {"run_sim2_warm", "run_sim2_warm_no_plots", "campaign_sim3",
                          "campaign_sim3_no_plots"}  # fmt: skip
    assert all(w > 0.0 for w in walls.values())
