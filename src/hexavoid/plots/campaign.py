"""Figures of a campaign, drawn from its folder: Figure 13's equivalent and the distribution
of minimum separation, per algorithm (figures as in :mod:`hexavoid.plots.style`: no pyplot).
"""

from __future__ import annotations

import json
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
from matplotlib.collections import LineCollection

from hexavoid.campaign.store import FIGURES, CampaignStore
from hexavoid.errors import UserError
from hexavoid.plots.render import render
from hexavoid.plots.style import (
    OBSTACLE_COLOR,
    RUN_COLORS,
    UAV_COLOR,
    draw_safety_margin,
    new_figure,
    save_figure,
    set_title,
)

__all__ = ["plot_campaign", "MAX_LINES"]

MAX_LINES = 1000  # Figure 13 draws the cases with index below this (all of the paper's 500)


def _series_segments(series: pa.ChunkedArray, dt_s: float) -> list[np.ndarray]:
    """The separation series (list<float32>, none null) as (m, 2) arrays of [t, distance],
    views of one array: no Python float per sample."""
    lists = series.combine_chunks()
    if len(lists) == 0:
        return []
    lengths = lists.value_lengths().to_numpy()
    ends = np.cumsum(lengths)
    xy = np.empty((int(ends[-1]), 2))
    xy[:, 1] = lists.flatten().to_numpy()
    xy[:, 0] = (np.arange(xy.shape[0]) - np.repeat(ends - lengths, lengths)) * dt_s
    return np.split(xy, ends[:-1])


def _separation_vs_time(store: CampaignStore, n: int, path: Path) -> None:
    """Figure 13: separation from the obstacle's surface against time, every case, and d_sm."""
    spec = store.spec
    shown = min(n, MAX_LINES)
    table = store.read(["separation_m", "collided"], shown)
    algos = spec.flown
    fig = new_figure(5.0 * len(algos), 4.0, left_in=0.75, wspace=0.08)
    axes = fig.subplots(1, len(algos), sharex=True, sharey=True, squeeze=False)[0]
    d_sm = spec.base.guidance.safety_margin_m
    for ax, algo in zip(axes, algos, strict=True):
        sub = table.filter(pc.equal(table.column("algorithm"), algo))
        sub = sub.filter(pc.is_valid(sub.column("separation_m")))  # the runs that flew
        segs = _series_segments(sub.column("separation_m"), spec.series_period_s)
        hit = sub.column("collided").fill_null(False).to_numpy()
        colours = np.where(hit, OBSTACLE_COLOR, UAV_COLOR)
        ax.add_collection(LineCollection(segs, colors=colours, linewidths=0.5, alpha=0.5))
        draw_safety_margin(ax, d_sm)
        ax.autoscale()
        ax.set_ylim(0.0, spec.base.lidar.range_m)  # the part of each encounter in sensing range
        set_title(ax, f"{algo}: {len(segs)} cases" + (f" (index < {shown})" if n > shown else ""))
        ax.set_xlabel("t [s]")
        ax.legend(loc="upper right")
    axes[0].set_ylabel("distance to obstacle surface [m] (red: contact)")
    save_figure(fig, path)


def _min_separation(store: CampaignStore, n: int, path: Path) -> None:
    """Empirical CDF of each run's minimum separation, one curve per algorithm."""
    spec = store.spec
    table = store.read(["min_separation_m"], n)
    fig = new_figure(6.0, 4.0, top_in=0.2)
    ax = fig.subplots()
    for k, algo in enumerate(spec.flown):
        sub = table.filter(pc.equal(table.column("algorithm"), algo))
        sep = np.sort(sub.column("min_separation_m").drop_null().to_numpy())
        if sep.size:  # widths and dashes keep identical curves apart
            style: dict[str, Any] = {"color": RUN_COLORS[k % len(RUN_COLORS)],
                                     "linewidth": 3.0 - 0.8 * (k % 3),
                                     "linestyle": ("-", "--", ":")[k % 3]}  # fmt: skip
            ax.step(sep, np.arange(1, sep.size + 1) / sep.size, where="post",
                    label=f"{algo} (n = {sep.size})", **style)  # fmt: skip
    d_sm = spec.base.guidance.safety_margin_m
    ax.axvline(d_sm, color="k", linestyle="--", linewidth=1.0,
               label=f"safety margin $d_{{sm}}$ = {d_sm:g} m")  # fmt: skip
    ax.set_xlabel("minimum distance to obstacle surface [m]")
    ax.set_ylabel("fraction of runs at or below")
    ax.set_ylim(0.0, 1.0)
    ax.legend(loc="lower right")
    save_figure(fig, path)


SLACK_BINS_S = (0.0, 0.5, 1.0, 1.5, 2.0)  # the bins of the slack; 2.0 (the most) is its own


def _bound(store: CampaignStore, n: int, path: Path) -> None:
    """Against the avoidability bound: each algorithm's contact-free share by the bound's slack
    (NaN: nothing escapes; 2 s: the most it says, the flight without avoidance never touching
    among them), and each run's minimum separation against the bound's."""
    spec = store.spec
    table = store.read(["collided", "min_separation_m", "bound_min_separation_m",
                        "bound_slack_s", "excluded", "error"], n)  # fmt: skip
    fig = new_figure(12.0, 4.2, left_in=0.75, wspace=0.25, top_in=0.45)
    share_ax, sep_ax = fig.subplots(1, 2)
    ranges = [f"[{a:g}, {b:g})" for a, b in zip(SLACK_BINS_S[:-1], SLACK_BINS_S[1:], strict=True)]
    labels = ["none escapes", *ranges, "2 or more"]
    width = 0.8 / len(spec.flown)
    top = 0.0
    for k, algo in enumerate(spec.flown):
        sub = table.filter(pc.equal(table.column("algorithm"), algo))
        sub = sub.filter(pc.and_(pc.invert(sub.column("excluded").fill_null(False)),
                                 pc.is_null(sub.column("error"))))  # fmt: skip
        slack = sub.column("bound_slack_s").to_numpy(zero_copy_only=False)
        free = ~sub.column("collided").fill_null(True).to_numpy(zero_copy_only=False)
        which = np.where(np.isnan(slack), 0, np.searchsorted(SLACK_BINS_S, slack, "right"))
        which = np.where(slack >= SLACK_BINS_S[-1], len(labels) - 1, which)
        counts = np.bincount(which, minlength=len(labels))
        shares = np.bincount(which, weights=free, minlength=len(labels)) / np.maximum(counts, 1)
        colour = RUN_COLORS[k % len(RUN_COLORS)]
        share_ax.bar(np.arange(len(labels)) + (k - (len(spec.flown) - 1) / 2) * width,
                     shares, width, color=colour, label=algo)  # fmt: skip
        bound = sub.column("bound_min_separation_m").to_numpy(zero_copy_only=False)
        achieved = sub.column("min_separation_m").to_numpy(zero_copy_only=False)
        sep_ax.scatter(bound, achieved, s=6, color=colour, alpha=0.5, label=algo)
        top = max(top, float(np.nanmax(bound, initial=0.0)))
    share_ax.set_xticks(np.arange(len(labels)), labels, fontsize=8)
    share_ax.set_xlabel("bound's slack [s]")
    share_ax.set_ylabel("contact-free share")
    share_ax.set_ylim(0.0, 1.0)
    share_ax.legend(loc="upper left")
    sep_ax.plot([0.0, top], [0.0, top], color="k", linewidth=1.0, label="the bound")
    draw_safety_margin(sep_ax, spec.base.guidance.safety_margin_m)
    sep_ax.set_xlabel("bound's minimum distance [m]")
    sep_ax.set_ylabel("achieved minimum distance [m]")
    sep_ax.legend(loc="upper left")
    save_figure(fig, path)


def plot_campaign(out: Path) -> list[Path]:
    """Write ``out/figures/separation_all.png`` and ``min_separation.png`` (and ``bound.png``
    when the campaign has the bound) for the campaign in ``out`` (after
    :func:`hexavoid.campaign.runner.run_campaign`)."""
    store = CampaignStore.existing(out)
    try:
        n = int(json.loads((out / "summary.json").read_text(encoding="utf-8"))["n_requested"])
    except (OSError, ValueError, KeyError) as err:
        raise UserError(f"{out}: no readable summary.json ({err})") from None
    fig_dir = out / "figures"
    jobs = [
        (partial(_separation_vs_time, store, n), fig_dir / FIGURES[0]),
        (partial(_min_separation, store, n), fig_dir / FIGURES[1]),
    ]
    if store.spec.bound:
        jobs.append((partial(_bound, store, n), fig_dir / FIGURES[2]))
    costs = [2.5, 1.0, 1.0][: len(jobs)]  # drawing times relative to each other, on sim3
    return render(jobs, costs=costs)
