"""Shared figure plumbing of :mod:`hexavoid.plots`: figures, the map frame, common artists.

Figures are built as :class:`matplotlib.figure.Figure` objects (no pyplot, no global state,
rendered by Agg when saved), so plotting never needs a display.

Trajectories are drawn in a *map frame* (East, North, Up) = (y_ned, x_ned, -z_ned): right-handed,
altitude up, and a map when seen from above. Axis labels name the NED quantity each axis shows.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle
from matplotlib.ticker import MaxNLocator
from mpl_toolkits.mplot3d import Axes3D

if TYPE_CHECKING:  # a campaign's figures need no kernels
    from hexavoid.sim.result import SimResult

__all__ = [
    "DPI", "PNG_COMPRESS_LEVEL", "UAV_COLOR", "OBSTACLE_COLOR", "AVOID_COLOR", "RUN_COLORS",
    "TrajectoryAxes",
    "new_figure", "save_figure", "has_obstacle", "ned_to_map", "map_of",
    "index_at", "trajectory_figure", "draw_path", "draw_points", "draw_obstacle", "view_box",
    "draw_obstacle_track", "draw_start_and_goal",
    "apply_view", "clip_to_box", "set_title", "legend_outside", "mark_events", "draw_separation",
    "draw_safety_margin",
]  # fmt: skip

DPI = 150
PNG_COMPRESS_LEVEL = 1  # zlib's fastest: half the time of its default 6; files 8-16 % larger
UAV_COLOR = "tab:blue"
OBSTACLE_COLOR = "tab:red"
AVOID_COLOR = "tab:orange"
RUN_COLORS = ("tab:blue", "tab:green", "tab:purple", "tab:brown", "tab:olive", "tab:cyan")

_PAD_M = 1.5  # margin around the drawn scene
# each extent of the scene box is at least this fraction of its largest horizontal extent,
# so that a straight flight does not squeeze the views into a sliver (East, North, Up)
_MIN_EXTENT_FRACTION = np.array([0.6, 0.6, 0.25])

TrajectoryAxes = tuple[Axes3D, Axes]  # (3-D view, top-down map)


def new_figure(
    width_in: float,
    height_in: float,
    *,
    left_in: float = 0.85,
    right_in: float = 0.3,
    bottom_in: float = 0.6,
    top_in: float = 0.45,
    wspace: float = 0.2,
    hspace: float = 0.2,
) -> Figure:
    """A figure whose subplots fill it less fixed margins [in]; ``wspace`` and ``hspace`` are
    the gaps between subplots as fractions of their mean width and height.

    A fixed layout, not matplotlib's constrained one, which draws every figure twice to measure
    it. Each figure sets its margins for what stands outside its axes (titles, labels,
    legends); the tests check that nothing reaches a figure's edge."""
    fig = Figure(figsize=(width_in, height_in))
    fig.subplots_adjust(
        left=left_in / width_in,
        right=1.0 - right_in / width_in,
        bottom=bottom_in / height_in,
        top=1.0 - top_in / height_in,
        wspace=wspace,
        hspace=hspace,
    )
    return fig


def save_figure(fig: Figure, path: Path) -> Path:
    """Write ``fig`` as a PNG at :data:`DPI`; returns ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI, format="png", pil_kwargs={"compress_level": PNG_COMPRESS_LEVEL})
    return path


def has_obstacle(trace: Mapping[str, np.ndarray]) -> bool:
    return bool(np.isfinite(trace["obs_x_ned_m"]).any())


def ned_to_map(r_ned: np.ndarray | Sequence[float]) -> np.ndarray:
    """(..., 3) NED positions [m] as (East, North, Up) [m]."""
    return np.asarray(r_ned, dtype=float)[..., [1, 0, 2]] * np.array([1.0, 1.0, -1.0])


def map_of(trace: Mapping[str, np.ndarray], prefix: str = "") -> np.ndarray:
    """(n, 3) East, North, Up [m] of the UAV (``prefix=""``) or obstacle (``"obs_"``)."""
    return ned_to_map(np.column_stack([trace[f"{prefix}{a}_ned_m"] for a in "xyz"]))


def index_at(t_s: np.ndarray, time_s: float) -> int:
    """Index of the first sample at or after ``time_s``, clipped to the trace."""
    return int(np.clip(np.searchsorted(t_s, time_s - 1e-9), 0, t_s.size - 1))


def trajectory_figure() -> tuple[Figure, TrajectoryAxes]:
    """A 3-D view (azimuth -60 deg, elevation 30 deg as the paper's Figure 9) and a map, whose
    legend stands right of it."""
    fig = new_figure(14.0, 6.5, left_in=0.2, right_in=3.4, top_in=0.6, wspace=0.15)
    grid = fig.add_gridspec(1, 2, width_ratios=(1.5, 1.0))
    ax3: Axes3D = fig.add_subplot(grid[0], projection="3d")
    ax2 = fig.add_subplot(grid[1])
    ax3.view_init(elev=30.0, azim=-60.0)
    ax3.set_xlabel("East $y_{ned}$ [m]")
    ax3.set_ylabel("North $x_{ned}$ [m]")
    ax3.set_zlabel("Altitude $-z_{ned}$ [m]")
    set_title(ax3, "3-D view")
    ax2.set_xlabel("East $y_{ned}$ [m]")
    ax2.set_ylabel("North $x_{ned}$ [m]")
    set_title(ax2, "Top-down view")
    ax2.grid(True, alpha=0.3)
    ax2.set_anchor("E")  # an equal-aspect map narrower than its slot stays by its legend
    return fig, (ax3, ax2)


def draw_path(axes: TrajectoryAxes, xyz_map: np.ndarray, **style: Any) -> None:
    """A line in both views; ``label`` goes on the map only (whose legend is shown)."""
    label = style.pop("label", None)
    axes[0].plot(xyz_map[:, 0], xyz_map[:, 1], xyz_map[:, 2], **style)
    axes[1].plot(xyz_map[:, 0], xyz_map[:, 1], label=label, **style)


def draw_points(axes: TrajectoryAxes, xyz_map: np.ndarray, **style: Any) -> None:
    """Markers at the (n, 3) map points in both views."""
    pts = np.atleast_2d(xyz_map)
    draw_path(axes, pts, **{"linestyle": "none", "markersize": 9, **style})


def draw_obstacle_track(axes: TrajectoryAxes, obs_map: np.ndarray, box: tuple,
                        label: str = "obstacle centre") -> None:  # fmt: skip
    """The obstacle centre's path, dashed, clipped to the scene ``box`` of :func:`view_box`."""
    draw_path(axes, clip_to_box(obs_map, box), color=OBSTACLE_COLOR, linestyle="--",
              linewidth=1.2, label=label)  # fmt: skip


def draw_start_and_goal(axes: TrajectoryAxes, start_map: np.ndarray, goal_map: np.ndarray) -> None:
    draw_points(axes, start_map, marker="o", color="k", label="start")
    draw_points(axes, goal_map, marker="*", color="gold", markeredgecolor="k", markersize=14,
                label="goal")  # fmt: skip


def draw_obstacle(
    axes: TrajectoryAxes, centre_map: np.ndarray, radius_m: float, color: str, label: str
) -> None:
    """A translucent sphere in the 3-D view and its outline circle on the map."""
    lon, lat = np.meshgrid(np.linspace(0.0, 2.0 * np.pi, 25), np.linspace(0.0, np.pi, 13))
    axes[0].plot_surface(
        centre_map[0] + radius_m * np.cos(lon) * np.sin(lat),
        centre_map[1] + radius_m * np.sin(lon) * np.sin(lat),
        centre_map[2] + radius_m * np.cos(lat),
        color=color,
        alpha=0.18,
        edgecolor=color,
        linewidth=0.3,
    )
    circle = Circle(
        (centre_map[0], centre_map[1]),
        radius_m,
        facecolor=color,
        alpha=0.15,
        edgecolor=color,
        linewidth=1.2,
        label=label,
    )
    axes[1].add_patch(circle)


def view_box(points_map: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) corners [m] of the scene holding every (n, 3) point set, padded."""
    allpts = np.vstack([np.atleast_2d(p) for p in points_map])
    lo = np.nanmin(allpts, axis=0) - _PAD_M
    hi = np.nanmax(allpts, axis=0) + _PAD_M
    min_extent = _MIN_EXTENT_FRACTION * float(np.max(hi[:2] - lo[:2]))
    grow = np.maximum(0.0, min_extent - (hi - lo)) / 2.0
    return lo - grow, hi + grow


def apply_view(axes: TrajectoryAxes, box: tuple[np.ndarray, np.ndarray]) -> None:
    """Both views to ``box``, at equal scale on every axis; legend on the map."""
    lo, hi = box
    ax3, ax2 = axes
    ax3.set_xlim(lo[0], hi[0])
    ax3.set_ylim(lo[1], hi[1])
    ax3.set_zlim(lo[2], hi[2])
    ax3.set_box_aspect(tuple(hi - lo))
    ax2.set_xlim(lo[0], hi[0])
    ax2.set_ylim(lo[1], hi[1])
    ax2.set_aspect("equal")
    for ax in (ax3.xaxis, ax3.yaxis, ax3.zaxis, ax2.xaxis, ax2.yaxis):
        ax.set_major_locator(MaxNLocator(nbins=6))
    legend_outside(ax2)


def set_title(ax: Axes, title: str) -> None:
    """``title`` at the top of ``ax``. Its height is given, which turns off matplotlib's search
    for a place above any top-side tick labels (these figures have none); that search measures
    every axis of the figure and took a sixth of the drawing time."""
    ax.set_title(title, y=1.0)


def legend_outside(ax: Axes) -> None:
    """A legend right of the axes, where it cannot hide data; none if nothing has a label."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small", borderaxespad=0)


def clip_to_box(xyz_map: np.ndarray, box: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """A copy with the points outside ``box`` set to NaN (3-D axes do not clip lines)."""
    lo, hi = box
    out = xyz_map.copy()
    out[~np.all((xyz_map >= lo) & (xyz_map <= hi), axis=1)] = np.nan
    return out


def mark_events(ax: Axes, summary: dict[str, Any], label: bool) -> None:
    """Shade the avoidance intervals and mark the first detection on a time axis [s]."""
    for n, (start_s, end_s) in enumerate(summary["avoidance_intervals_s"]):
        ax.axvspan(
            start_s,
            end_s,
            color=AVOID_COLOR,
            alpha=0.15,
            linewidth=0,
            label="avoidance mode" if label and n == 0 else None,
        )
    t_det = summary["first_detection_time_s"]
    if t_det is not None:
        ax.axvline(
            t_det,
            color="k",
            linestyle=":",
            linewidth=1.0,
            label=f"first detection ({t_det:.2f} s)" if label else None,
        )


def draw_separation(ax: Axes, result: SimResult, color: str, label: str) -> None:
    """Separation from the obstacle surface [m] against time [s], its minimum marked."""
    tr, s = result.trace, result.summary
    ax.plot(tr["t_s"], tr["separation_m"], color=color, label=label)
    if s["min_separation_time_s"] is not None:
        ax.plot(
            s["min_separation_time_s"],
            s["min_separation_m"],
            marker="X",
            color=color,
            markersize=9,
            linestyle="none",
            label=f"min {s['min_separation_m']:.2f} m at {s['min_separation_time_s']:.2f} s",
        )
    ax.set_xlabel("time [s]")
    ax.set_ylabel("separation [m]")
    ax.set_ylim(bottom=0.0)
    ax.grid(True, alpha=0.3)


def draw_safety_margin(ax: Axes, safety_margin_m: float) -> None:
    ax.axhline(
        safety_margin_m,
        color="k",
        linestyle="--",
        linewidth=1.0,
        label=f"safety margin $d_{{sm}}$ = {safety_margin_m:g} m",
    )
