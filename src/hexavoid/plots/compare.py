"""Several runs of one scenario side by side (the paper's Figure 9: proposed vs. baseline).

``plot_compare_trajectories`` draws each run's UAV path, the obstacle track and where each run
came closest; ``plot_compare_separation`` draws each run's separation against time with d_sm.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from hexavoid.plots.style import (
    RUN_COLORS,
    apply_view,
    draw_obstacle,
    draw_obstacle_track,
    draw_path,
    draw_points,
    draw_safety_margin,
    draw_separation,
    draw_start_and_goal,
    has_obstacle,
    index_at,
    legend_outside,
    map_of,
    ned_to_map,
    new_figure,
    save_figure,
    set_title,
    trajectory_figure,
    view_box,
)
from hexavoid.sim.result import SimResult

__all__ = ["plot_compare_trajectories", "plot_compare_separation"]


def _checked(results: Sequence[SimResult]) -> str:
    """The common scenario name; ValueError for no runs, too many, or mixed scenarios."""
    if not results:
        raise ValueError("no results to compare: got an empty list")
    if len(results) > len(RUN_COLORS):
        raise ValueError(f"at most {len(RUN_COLORS)} runs can be compared, got {len(results)}")
    names = sorted({r.scenario_name for r in results})
    if len(names) > 1:
        raise ValueError(f"results must share one scenario, got {names}")
    return names[0]


def _label(result: SimResult) -> str:
    return f"{result.algorithm} ({result.exit_status.value})"


def plot_compare_trajectories(results: list[SimResult], path: Path) -> Path:
    """3-D view and map of every run's UAV path, the obstacle track and closest approaches."""
    name = _checked(results)
    fig, axes = trajectory_figure()
    scene = [map_of(r.trace) for r in results]
    goal = ned_to_map(results[0].goal_ned_m)
    scene.append(goal)
    # the obstacle moves the same way in every run; the longest trace shows most of its track
    longest = max(results, key=lambda r: r.trace["t_s"].size)
    closest: list[tuple[SimResult, str, int]] = []
    if has_obstacle(longest.trace):
        radius_m = float(longest.obstacle_radius_m or 0.0)
        for r, color in zip(results, RUN_COLORS, strict=False):
            i_min = index_at(r.trace["t_s"], r.summary["min_separation_time_s"])
            closest.append((r, color, i_min))
            centre = map_of(r.trace, "obs_")[i_min]
            scene += [centre - radius_m, centre + radius_m]
    box = view_box(scene)
    if closest:
        draw_obstacle_track(axes, map_of(longest.trace, "obs_"), box)
    for r, color, i_min in closest:
        s = r.summary
        when = f"obstacle at {r.algorithm}'s closest approach ({s['min_separation_time_s']:.2f} s)"
        draw_obstacle(axes, map_of(r.trace, "obs_")[i_min], radius_m, color, when)
        draw_points(
            axes,
            map_of(r.trace)[i_min],
            marker="X",
            color=color,
            markeredgecolor="k",
            label=f"{r.algorithm}: min. separation {s['min_separation_m']:.2f} m",
        )
    for r, color in zip(results, RUN_COLORS, strict=False):
        draw_path(axes, map_of(r.trace), color=color, linewidth=1.8, label=_label(r))
    draw_start_and_goal(axes, scene[0][0], goal)
    apply_view(axes, box)
    fig.suptitle(f"{name}: UAV trajectories by algorithm")
    return save_figure(fig, path)


def plot_compare_separation(results: list[SimResult], path: Path) -> Path:
    """Separation from the obstacle surface against time for every run, with d_sm."""
    name = _checked(results)
    fig = new_figure(11.0, 5.5, right_in=2.9)
    ax = fig.subplots()
    for r, color in zip(results, RUN_COLORS, strict=False):
        draw_separation(ax, r, color, _label(r))
    for margin_m in sorted({r.safety_margin_m for r in results}):
        draw_safety_margin(ax, margin_m)
    legend_outside(ax)
    set_title(ax, f"{name}: minimum distance between UAV and obstacle surface")
    return save_figure(fig, path)
