"""The figures of one run, the equivalents of the paper's Figures 6-8 (Sim I) and 9-11 (Sim II).

``plot_run(result, out_dir)`` writes ``trajectory_3d.png`` (trajectories, Fig. 6/9),
``uav_states.png`` (attitude, rates, separation, speed, body velocity, Fig. 7/10) and, when the
run has an obstacle, ``estimates.png`` (the nine filter estimates against truth, Fig. 8/11).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from hexavoid.estimation.tracker import CONFIRMED
from hexavoid.plots.render import render
from hexavoid.plots.style import (
    AVOID_COLOR,
    OBSTACLE_COLOR,
    UAV_COLOR,
    apply_view,
    clip_to_box,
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
    mark_events,
    ned_to_map,
    new_figure,
    save_figure,
    set_title,
    trajectory_figure,
    view_box,
)
from hexavoid.sim.result import SimResult

__all__ = ["plot_run", "run_figure"]

# (panel name, column infix, column unit suffix, unit label, symbol, smallest y half-window)
_KINEMATICS = (
    ("position", "", "m", "m", "{a}", 5.0),
    ("velocity", "v", "mps", "m/s", r"\dot{{{a}}}", 2.0),
    ("acceleration", "a", "mps2", "m/s$^2$", r"\ddot{{{a}}}", 1.0),
)


def run_figure(result: SimResult, kind: str = "trajectory") -> Figure:
    """One of the run's figures, not saved: ``"trajectory"`` (3-D view and map, Fig. 6/9),
    ``"states"`` (attitude, rates, separation, speed, body velocity, Fig. 7/10) or
    ``"estimates"`` (the filter's nine estimates against the truth, Fig. 8/11; only for a run
    with an obstacle). Raises ``ValueError`` for any other kind."""
    if kind not in _KINDS:
        raise ValueError(f"kind {kind!r}: one of {', '.join(map(repr, _KINDS))}")
    if kind == "estimates" and not has_obstacle(result.trace):
        raise ValueError("kind 'estimates': the run has no obstacle")
    return _KINDS[kind][0](result)


def plot_run(result: SimResult, out_dir: Path) -> list[Path]:
    """Write the run's figures under ``out_dir`` (created) and return their paths."""
    kinds = [k for k in _KINDS if k != "estimates" or has_obstacle(result.trace)]
    return render([(partial(_save, _KINDS[k][0], result), Path(out_dir) / _KINDS[k][1])
                   for k in kinds], costs=[_KINDS[k][2] for k in kinds])  # fmt: skip


def _save(draw: Callable[[SimResult], Figure], result: SimResult, path: Path) -> Path:
    return save_figure(draw(result), path)


def _title(result: SimResult, what: str) -> str:
    return f"{result.scenario_name} ({result.algorithm}): {what} - {result.exit_status.value}"


def _trajectory(result: SimResult) -> Figure:
    tr, s = result.trace, result.summary
    t_s = tr["t_s"]
    uav = map_of(tr)
    goal = ned_to_map(result.goal_ned_m)
    fig, axes = trajectory_figure()
    scene = [uav, goal]
    obstacles = getattr(tr, "obstacles", [])
    if len(obstacles) > 1:
        box = _draw_obstacles(axes, result, uav, scene)
    elif has_obstacle(tr):
        obs = map_of(tr, "obs_")
        radius_m = float(result.obstacle_radius_m or 0.0)
        i_min = index_at(t_s, s["min_separation_time_s"])
        scene += [obs[i_min] - radius_m, obs[i_min] + radius_m]
        box = view_box(scene)
        draw_obstacle_track(axes, obs, box)
        draw_obstacle(
            axes,
            obs[i_min],
            radius_m,
            OBSTACLE_COLOR,
            f"obstacle at min. separation ({t_s[i_min]:.2f} s)",
        )
        draw_points(
            axes,
            uav[i_min],
            marker="X",
            color=UAV_COLOR,
            label=f"UAV at min. separation ({s['min_separation_m']:.2f} m)",
        )
    else:
        box = view_box(scene)
    _draw_estimates(axes, result, box)
    draw_path(axes, uav, color=UAV_COLOR, linewidth=1.8, label="UAV")
    draw_start_and_goal(axes, uav[0], goal)
    if s["first_detection_time_s"] is not None:
        t_det = s["first_detection_time_s"]
        draw_points(
            axes,
            uav[index_at(t_s, t_det)],
            marker="D",
            color="k",
            markersize=7,
            label=f"first detection ({t_det:.2f} s)",
        )
    intervals = s["avoidance_intervals_s"]
    if intervals:
        starts = uav[[index_at(t_s, a) for a, _ in intervals]]
        ends = uav[[index_at(t_s, b) for _, b in intervals]]
        draw_points(
            axes,
            starts,
            marker="^",
            color=AVOID_COLOR,
            markeredgecolor="k",
            label="avoidance starts",
        )
        draw_points(
            axes, ends, marker="v", color=AVOID_COLOR, markeredgecolor="k", label="avoidance ends"
        )
    apply_view(axes, box)
    fig.suptitle(_title(result, "trajectories"))
    return fig


def _draw_obstacles(axes: Any, result: SimResult, uav: np.ndarray, scene: list) -> tuple:
    """Every obstacle's track, and its sphere at its own closest approach (numbered in the
    scenario's order); the UAV where the least separation over all is. Returns the box."""
    tr, s = result.trace, result.summary
    t_s = tr["t_s"]
    tracks, closest = [], []
    for i, (ob, own) in enumerate(zip(tr.obstacles, result.obstacles, strict=True)):
        track = ned_to_map(ob.position_rows(t_s).T)
        k = index_at(t_s, own["min_separation_time_s"]) if own["min_separation_m"] is not None \
            else 0  # fmt: skip
        tracks.append(track)
        closest.append((i, k, own))
        scene += [track[k] - ob.radius_m, track[k] + ob.radius_m]
    box = view_box(scene)
    for i, track in enumerate(tracks):
        draw_obstacle_track(axes, track, box, "obstacle centres" if i == 0 else "_nolegend_")
    for (i, k, own), track, ob in zip(closest, tracks, tr.obstacles, strict=True):
        sep = "" if own["min_separation_m"] is None else f", {own['min_separation_m']:.2f} m"
        draw_obstacle(axes, track[k], ob.radius_m, OBSTACLE_COLOR,
                      f"obstacle {i} at its min. separation ({t_s[k]:.2f} s{sep})")  # fmt: skip
    if s["min_separation_time_s"] is not None:
        i_min = index_at(t_s, s["min_separation_time_s"])
        draw_points(axes, uav[i_min], marker="X", color=UAV_COLOR,
                    label=f"UAV at min. separation ({s['min_separation_m']:.2f} m)")  # fmt: skip
    return box


_TRACK_COLORS = ("C2", "C4", "C6", "C8", "C9", "C5")  # not the UAV's C0, avoidance's C1


def _draw_estimates(axes: Any, result: SimResult, box: tuple) -> None:
    """Each confirmed track's estimated centre, frame by frame, a colour a track id."""
    if getattr(result.trace, "track_log", None) is None:
        return
    from hexavoid.sim.track_table import track_columns  # the kernels' module: when drawn

    cols = track_columns(result.trace, result.frame_period_s)
    confirmed = cols["status"] == CONFIRMED
    for n, track_id in enumerate(np.unique(cols["track_id"][confirmed])):
        rows = confirmed & (cols["track_id"] == track_id)
        est = ned_to_map(np.column_stack([cols[f"est_{a}_ned_m"][rows] for a in "xyz"]))
        draw_path(axes, clip_to_box(est, box), color=_TRACK_COLORS[n % len(_TRACK_COLORS)],
                  linestyle=":", marker=".",
                  markersize=3, linewidth=1.0,
                  label="confirmed tracks' estimates" if n == 0 else "_nolegend_")  # fmt: skip


def _lines(ax: Axes, t_s: np.ndarray, series: dict[str, np.ndarray], unit: str) -> None:
    for label, y in series.items():
        ax.plot(t_s, y, label=label)
    ax.set_ylabel(unit)
    ax.grid(True, alpha=0.3)
    legend_outside(ax)


def _states(result: SimResult) -> Figure:
    tr, s = result.trace, result.summary
    t_s = tr["t_s"]
    deg = np.degrees
    fig = new_figure(10.0, 14.0, right_in=2.5, top_in=0.85, hspace=0.25)
    ax_att, ax_rate, ax_sep, ax_speed, ax_vel = fig.subplots(5, 1, sharex=True)
    _lines(
        ax_att,
        t_s,
        {
            r"$\phi$": deg(tr["phi_rad"]),
            r"$\theta$": deg(tr["theta_rad"]),
            r"$\psi$ (unwrapped)": deg(np.unwrap(tr["psi_rad"])),
        },
        "angle [deg]",
    )
    set_title(ax_att, "(a) attitude")
    _lines(
        ax_rate,
        t_s,
        {
            "$p$": deg(tr["p_body_radps"]),
            "$q$": deg(tr["q_body_radps"]),
            "$r$": deg(tr["r_body_radps"]),
        },
        "body rate [deg/s]",
    )
    set_title(ax_rate, "(b) body rates")
    if has_obstacle(tr):
        draw_separation(ax_sep, result, UAV_COLOR, "separation from obstacle surface")
        draw_safety_margin(ax_sep, result.safety_margin_m)
    else:
        ax_sep.text(
            0.5,
            0.5,
            "no obstacle in this scenario",
            ha="center",
            va="center",
            transform=ax_sep.transAxes,
        )
    set_title(ax_sep, "(c) minimum distance between UAV and obstacle surface")
    _lines(ax_speed, t_s, {"$|v|$": tr["speed_mps"]}, "speed [m/s]")
    set_title(ax_speed, "(d) absolute speed")
    _lines(
        ax_vel,
        t_s,
        {"$u$": tr["u_body_mps"], "$v$": tr["v_body_mps"], "$w$": tr["w_body_mps"]},
        "body velocity [m/s]",
    )
    set_title(ax_vel, "(e) velocity, body frame")
    for ax in (ax_att, ax_rate, ax_sep, ax_speed, ax_vel):
        mark_events(ax, s, label=ax is ax_sep)
    ax_sep.set_ylabel("separation [m]")
    ax_sep.set_xlabel("")
    legend_outside(ax_sep)
    ax_vel.set_xlabel("time [s]")
    fig.suptitle(_title(result, "UAV states"))
    return fig


def _estimates(result: SimResult) -> Figure:
    tr, s = result.trace, result.summary
    t_s = tr["t_s"]
    fig = new_figure(15.0, 10.0, bottom_in=0.95, top_in=0.65, wspace=0.25, hspace=0.22)
    grid = fig.subplots(3, 3, sharex=True)
    letters = iter("abcdefghi")
    for row, axis in zip(grid, "xyz", strict=True):
        for ax, (name, infix, suffix, unit, sym, half_min) in zip(row, _KINEMATICS, strict=True):
            col = f"{infix}{axis}_ned_{suffix}"
            truth, est = tr[f"obs_{col}"], tr[f"est_{col}"]
            ax.plot(t_s, truth, color="k", linewidth=1.5, label="truth")
            ax.plot(t_s, est, color=UAV_COLOR, linestyle="--", label="estimate")
            reference = [truth]
            if not infix:
                meas = tr[f"meas_{axis}_ned_m"]
                ax.plot(
                    t_s,
                    meas,
                    color=OBSTACLE_COLOR,
                    linestyle="none",
                    marker=".",
                    markersize=2,
                    label="measured centre",
                )
                reference.append(meas)
            _limit_to_reference(ax, np.concatenate(reference), est, half_min)
            mark_events(ax, s, label=ax is grid[0, 0])
            symbol = f"${sym.format(a=axis)}$"
            set_title(ax, f"({next(letters)}) {name} {symbol}")
            ax.set_ylabel(f"{symbol} [{unit}]")
            ax.grid(True, alpha=0.3)
    for ax in grid[-1]:
        ax.set_xlabel("time [s]")
    fig.legend(*grid[0, 0].get_legend_handles_labels(), loc="lower center", ncol=5)
    fig.suptitle(_title(result, "obstacle state estimates (NED)"))
    return fig


def _limit_to_reference(ax: Axes, reference: np.ndarray, est: np.ndarray, half_min: float) -> None:
    """Keep truth readable when the estimate runs away: clip the y range and say so."""
    lo, hi = float(np.nanmin(reference)), float(np.nanmax(reference))
    pad = max(hi - lo, half_min)
    window = (lo - pad, hi + pad)
    e = est[np.isfinite(est)]
    if e.size and (e.min() < window[0] or e.max() > window[1]):
        ax.set_ylim(*window)
        ax.text(
            0.02,
            0.04,
            f"estimate off scale: {e.min():.3g} to {e.max():.3g}",
            transform=ax.transAxes,
            fontsize="small",
            color=UAV_COLOR,
            bbox={"facecolor": "white", "edgecolor": UAV_COLOR, "alpha": 0.9},
        )


# kind -> (drawing, file name, drawing time relative to the first's, measured on sim2)
_KINDS: dict[str, tuple[Callable[[SimResult], Figure], str, float]] = {
    "trajectory": (_trajectory, "trajectory_3d.png", 1.0),
    "states": (_states, "uav_states.png", 1.5),
    "estimates": (_estimates, "estimates.png", 2.5),
}
