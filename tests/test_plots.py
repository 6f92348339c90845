"""The run and comparison figures: real simulations drawn to real PNG files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hexavoid.plots.compare import plot_compare_separation, plot_compare_trajectories
from hexavoid.plots.run import plot_run
from hexavoid.sim.loop import simulate
from hexavoid.sim.result import SimResult
from hexavoid.sim.scenario import load_scenario
from pngcheck import assert_png


@pytest.fixture(scope="module")
def runs() -> dict[str, SimResult]:
    return {
        "sim1": simulate(load_scenario("sim1")),
        "sim2": simulate(load_scenario("sim2")),
        "sim2_baseline": simulate(load_scenario("sim2", ["guidance.algorithm=baseline"])),
    }


@pytest.mark.parametrize("name", ["sim1", "sim2_baseline"])
def test_plot_run_writes_the_three_figures(
    runs: dict[str, SimResult], tmp_path: Path, name: str
) -> None:
    out = tmp_path / "nested" / "figures"  # created with its parents
    paths = plot_run(runs[name], out)
    assert paths == [out / "trajectory_3d.png", out / "uav_states.png", out / "estimates.png"]
    assert sorted(out.iterdir()) == sorted(paths)
    for path in paths:
        assert_png(path)


def test_plot_run_without_obstacle_skips_estimates(tmp_path: Path) -> None:
    toml = tmp_path / "empty.toml"
    toml.write_text('name = "empty"\nduration_s = 2.0\n', encoding="utf-8")
    result = simulate(load_scenario(toml))
    assert np.isnan(result.trace["obs_x_ned_m"]).all()
    out = tmp_path / "figures"
    paths = plot_run(result, out)
    assert paths == [out / "trajectory_3d.png", out / "uav_states.png"]
    assert not (out / "estimates.png").exists()
    for path in paths:
        assert_png(path)


@pytest.mark.parametrize("name", ["sim1", "sim2"])
def test_result_carries_the_obstacle_radius(runs: dict[str, SimResult], name: str) -> None:
    """The sphere drawn in the figures is the obstacle's true size; the trace agrees."""
    radius_m = load_scenario(name).obstacles[0].radius_m
    result = runs[name]
    assert result.obstacle_radius_m == radius_m
    tr = result.trace
    dist_m = np.hypot(
        np.hypot(tr["x_ned_m"] - tr["obs_x_ned_m"], tr["y_ned_m"] - tr["obs_y_ned_m"]),
        tr["z_ned_m"] - tr["obs_z_ned_m"],
    )
    outside = tr["separation_m"] > 0
    assert np.allclose(dist_m[outside] - tr["separation_m"][outside], radius_m, atol=1e-9)


def test_compare_figures(runs: dict[str, SimResult], tmp_path: Path) -> None:
    pair = [runs["sim2"], runs["sim2_baseline"]]
    traj = tmp_path / "cmp" / "trajectories.png"
    sep = tmp_path / "cmp" / "separation.png"
    assert plot_compare_trajectories(pair, traj) == traj
    assert plot_compare_separation(pair, sep) == sep
    assert_png(traj)
    assert_png(sep)


def test_compare_refuses_mixed_scenarios_and_empty_lists(
    runs: dict[str, SimResult], tmp_path: Path
) -> None:
    path = tmp_path / "x.png"
    with pytest.raises(ValueError, match="sim1.*sim2"):
        plot_compare_trajectories([runs["sim1"], runs["sim2"]], path)
    with pytest.raises(ValueError, match="empty"):
        plot_compare_separation([], path)
    assert not path.exists()


def test_campaign_series_segments_are_each_series_against_its_time() -> None:
    """Figure 13's lines from the stored list column: a sliced, chunked column gives, per row,
    [k dt, s_k] for its own samples only, as a per-row loop makes them."""
    import pyarrow as pa

    from hexavoid.plots.campaign import _series_segments

    rows = [[3.0, 2.5, 2.0], [1.0], [4.0, 3.5], [0.5, 0.25, 0.0, 0.125]]
    column = pa.chunked_array(
        [pa.array(rows[:2], pa.list_(pa.float32())), pa.array(rows[2:], pa.list_(pa.float32()))]
    ).slice(1)  # the first row dropped: offsets no longer start at 0
    segments = _series_segments(column, 0.1)
    assert len(segments) == 3
    for seg, series in zip(segments, rows[1:], strict=True):
        expected = np.column_stack((np.arange(len(series)) * 0.1, np.float32(series)))
        np.testing.assert_array_equal(seg, expected)
    assert _series_segments(column.slice(0, 0), 0.1) == []  # an algorithm with no run flown
