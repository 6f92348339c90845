"""A campaign's ``summary.json``: rates with Wilson intervals, per algorithm, and pairs.

Rates are over the runs that completed (a run that raised is counted in ``n_failed`` and
listed under ``failures``, not guessed). The pairs compare two algorithms on the same
encounters: how many each keeps collision-free (or beyond ``d_sm``) where the other does not,
with McNemar's exact test on those discordant encounters.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from hexavoid.campaign.spec import CampaignSpec

__all__ = ["wilson_interval", "mcnemar_p", "summarise", "SUMMARY_COLUMNS"]

SUMMARY_COLUMNS = [
    "excluded", "rejected_draws", "collided", "margin_violated", "min_separation_m",
    "exit_status", "goal_reached_time_s", "error", "wall_time_s", "bound_min_separation_m",
    "bound_slack_s", "n_obstacles", "tracking",
]  # fmt: skip
SLACK_AVOIDABLE_S = 1.0  # an encounter whose bound has this much slack should never collide
_Z95 = 1.959963984540054  # scipy.stats.norm.ppf(0.975)
_MAX_LISTED_FAILURES = 100
_SAME_M = 1e-6  # run summaries round separations to 1e-6 m


def wilson_interval(k: int, n: int, z: float = _Z95) -> list[float] | None:
    """Wilson score interval [low, high] of a proportion ``k / n`` (None when ``n == 0``)."""
    if n == 0:
        return None
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return [round(max(0.0, centre - half), 6), round(min(1.0, centre + half), 6)]


def mcnemar_p(only_a: int, only_b: int) -> float:
    """Exact two-sided McNemar p-value of ``only_a`` against ``only_b`` discordant pairs:
    ``2 P(X <= min)`` for ``X ~ Binomial(n, 1/2)``, ``n = only_a + only_b``, capped at 1 (the
    value of ``scipy.stats.binomtest``). Summed from the largest term down, each term from the
    one above (``C(n, k - 1) = C(n, k) k / (n - k + 1)``) until the rest cannot show. Written
    out because scipy.special brings in scipy's array-API layer, which with
    :func:`hexavoid.jit.load_numba_target` cost a campaign 0.1-0.2 s of its start."""
    n, m = only_a + only_b, min(only_a, only_b)
    if 2 * m >= n:  # n = 0, or a tie: P(X <= n / 2) >= 1 / 2
        return 1.0
    term = math.exp(math.lgamma(n + 1) - math.lgamma(m + 1) - math.lgamma(n - m + 1)
                    - n * math.log(2.0))  # fmt: skip
    total = 0.0
    while term > 1e-17 * total:
        total += term
        term *= m / (n - m + 1)
        m -= 1
    return min(1.0, 2.0 * total)


def _rate(k: int, n: int) -> float | None:
    return round(k / n, 6) if n else None


def _columns(sub: pa.Table) -> dict[str, np.ndarray]:
    """One algorithm's rows as plain numpy arrays, nulls filled, sorted by index."""
    sub = sub.sort_by("index")

    def filled(name: str, value: Any) -> np.ndarray:
        return sub.column(name).fill_null(value).to_numpy()

    return {
        "index": filled("index", -1), "excluded": filled("excluded", False),
        "failed": pc.is_valid(sub.column("error")).to_numpy(zero_copy_only=False),
        "rejected_draws": filled("rejected_draws", 0), "collided": filled("collided", False),
        "n_obstacles": filled("n_obstacles", 1),
        "margin_violated": filled("margin_violated", False),
        "min_separation_m": filled("min_separation_m", math.nan),
        "goal_reached": pc.is_valid(sub.column("goal_reached_time_s")).to_numpy(
            zero_copy_only=False),
        "exit_status": filled("exit_status", "").astype(str),
        "wall_time_s": filled("wall_time_s", math.nan),
        "bound_min_separation_m": filled("bound_min_separation_m", math.nan),
        "bound_slack_s": filled("bound_slack_s", math.nan),
        **{f"tracking.{f}": pc.struct_field(sub.column("tracking"), f).fill_null(0).to_numpy()
           for f in _TRACK_COUNTS + ("position_rmse_m",)},
    }  # fmt: skip


_TRACK_COUNTS = ("ground_truth", "matches", "misses", "false_positives", "id_switches",
                 "fragmentations", "confirmed_tracks", "false_tracks")  # fmt: skip


def _tracking(cols: dict[str, np.ndarray], done: np.ndarray) -> dict[str, Any]:
    """The completed runs' tracking scores pooled: their counts summed, MOTA of the sums, the
    RMS position error over all their matches."""
    total = {f: int(cols[f"tracking.{f}"][done].sum()) for f in _TRACK_COUNTS}
    matches = cols["tracking.matches"][done]
    squares = float(np.sum(cols["tracking.position_rmse_m"][done] ** 2 * matches))
    gt = total["ground_truth"]
    errors = total["misses"] + total["false_positives"] + total["id_switches"]
    return {**total, "mota": round(1.0 - errors / gt, 6) if gt else None,
            "position_rmse_m": round(math.sqrt(squares / total["matches"]), 6)
            if total["matches"] else None}  # fmt: skip


def _algorithm(cols: dict[str, np.ndarray]) -> dict[str, Any]:
    kept = ~cols["excluded"]
    failed = kept & cols["failed"]
    done = kept & ~failed
    n_done = int(done.sum())
    n_coll = int(cols["collided"][done].sum())
    n_marg = int(cols["margin_violated"][done].sum())
    sep = cols["min_separation_m"][done]
    status, counts = np.unique(cols["exit_status"][done], return_counts=True)
    quant = np.quantile(sep, [0.01, 0.05, 0.5]) if sep.size else [None] * 3
    return {
        "n_scenarios": int(kept.sum()),
        "n_rejected_draws": int(cols["rejected_draws"].sum()),
        "n_completed": n_done,
        "n_collided": n_coll,
        "n_margin_violated": n_marg,
        "n_failed": int(failed.sum()),
        "collision_free_rate": _rate(n_done - n_coll, n_done),
        "collision_free_rate_ci95": wilson_interval(n_done - n_coll, n_done),
        "margin_kept_rate": _rate(n_done - n_marg, n_done),
        "margin_kept_rate_ci95": wilson_interval(n_done - n_marg, n_done),
        "min_separation_m": {
            "min": round(float(sep.min()), 6) if sep.size else None,
            **{
                k: None if q is None else round(float(q), 6)
                for k, q in zip(("p01", "p05", "median"), quant, strict=True)
            },
        },  # fmt: skip
        "n_goal_reached": int(cols["goal_reached"][done].sum()),
        "exit_status": {str(s): int(c) for s, c in zip(status, counts, strict=True)},
        "run_time_s": round(float(np.nansum(cols["wall_time_s"])), 3),
        "tracking": _tracking(cols, done),
    }


def _bound(cols: dict[str, np.ndarray], d_sm: float) -> dict[str, Any]:
    """The avoidability bound's rates over the encounters it was computed for (not excluded,
    not failed): contact-free where its separation is > 0, margin kept where >= d_sm."""
    b = cols["bound_min_separation_m"][~cols["excluded"]]
    slack = cols["bound_slack_s"][~cols["excluded"]][~np.isnan(b)]
    b = b[~np.isnan(b)]
    free, kept = int((b > 0.0).sum()), int((b >= d_sm).sum())
    return {
        "n_scenarios": int(b.size),
        "collision_free_rate": _rate(free, b.size),
        "collision_free_rate_ci95": wilson_interval(free, b.size),
        "margin_kept_rate": _rate(kept, b.size),
        "margin_kept_rate_ci95": wilson_interval(kept, b.size),
        "n_slack_at_least_1s": int((slack >= SLACK_AVOIDABLE_S).sum()),
    }


def _against_bound(cols: dict[str, np.ndarray]) -> dict[str, Any]:
    """One algorithm's runs on the encounters the bound keeps contact-free: the share it
    keeps contact-free too, and its collisions where the bound had a second of slack."""
    done = ~cols["excluded"] & ~cols["failed"]
    avoidable = done & (cols["bound_min_separation_m"] > 0.0)
    n, free = int(avoidable.sum()), int((avoidable & ~cols["collided"]).sum())
    slack = done & (cols["bound_slack_s"] >= SLACK_AVOIDABLE_S)
    return {
        "n_avoidable": n,
        "avoided_of_avoidable": _rate(free, n),
        "avoided_of_avoidable_ci95": wilson_interval(free, n),
        "collided_with_slack_1s": int((slack & cols["collided"]).sum()),
    }


def _paired(ok_a: np.ndarray, ok_b: np.ndarray) -> dict[str, Any]:
    only_a, only_b = int((ok_a & ~ok_b).sum()), int((ok_b & ~ok_a).sum())
    return {
        "both": int((ok_a & ok_b).sum()), "neither": int((~ok_a & ~ok_b).sum()),
        "only_a": only_a, "only_b": only_b, "mcnemar_p": float(f"{mcnemar_p(only_a, only_b):.3g}"),
    }  # fmt: skip


def _pair(a: str, b: str, ca: dict[str, np.ndarray], cb: dict[str, np.ndarray]) -> dict[str, Any]:
    """Algorithms ``a`` and ``b`` on the encounters both completed."""

    def done(c: dict[str, np.ndarray]) -> np.ndarray:
        return c["index"][~c["excluded"] & ~c["failed"]]

    common = np.intersect1d(done(ca), done(cb))
    pick_a, pick_b = np.isin(ca["index"], common), np.isin(cb["index"], common)
    sep_a, sep_b = ca["min_separation_m"][pick_a], cb["min_separation_m"][pick_b]
    return {
        "a": a, "b": b, "n": int(common.size),
        "collision_free": _paired(~ca["collided"][pick_a], ~cb["collided"][pick_b]),
        "margin_kept": _paired(~ca["margin_violated"][pick_a], ~cb["margin_violated"][pick_b]),
        "min_separation": {
            "a_farther": int((sep_a > sep_b + _SAME_M).sum()),
            "b_farther": int((sep_b > sep_a + _SAME_M).sum()),
            "median_diff_m": round(float(np.median(sep_a - sep_b)), 6) if common.size else None,
        },
    }  # fmt: skip


def _failures(table: pa.Table) -> list[dict[str, Any]]:
    rows = table.filter(pc.is_valid(table.column("error")))
    return rows.select(["index", "algorithm", "error"]).slice(0, _MAX_LISTED_FAILURES).to_pylist()


def summarise(
    table: pa.Table, spec: CampaignSpec, *, seed: int, n: int, wall_time_s: float,
    n_resumed: int,
) -> dict[str, Any]:  # fmt: skip
    """``summary.json`` of the rows in ``table`` (:data:`SUMMARY_COLUMNS`, index, algorithm).

    The top level repeats the primary (first) algorithm's figures; ``algorithms`` holds each
    one's, ``pairs`` every pair's paired comparison.
    """
    names = spec.flown
    cols = {a: _columns(table.filter(pc.equal(table.column("algorithm"), a))) for a in names}
    per = {name: _algorithm(cols[name]) for name in names}
    if spec.bound:
        for name in names:
            per[name].update(_against_bound(cols[name]))
    primary = per[names[0]]
    obstacles, excluded = cols[names[0]]["n_obstacles"], cols[names[0]]["excluded"]
    kept = obstacles[~excluded]
    n_kept = int(kept.sum())  # obstacles drawn and kept: each draw is one obstacle's
    if spec.draw is not None and spec.draw.count == "drawn":  # every obstacle drawn once, an
        n_draws = int(obstacles.sum())  # excluded encounter's kept ones included
    else:  # each obstacle drawn again until kept
        n_draws = n_kept + primary["n_rejected_draws"]
    return {
        "campaign": spec.name,
        "seed": seed,
        "n_requested": n,
        "count": spec.draw.count if spec.draw else None,  # None: an encounter table's
        "fov_exclusion": spec.draw.fov_exclusion if spec.draw else None,
        **({} if spec.encounters is None else {"encounters": spec.encounters.model_dump()}),
        "acceptance_rate": _rate(n_kept, n_draws),
        "n_obstacles": {"min": int(kept.min()), "max": int(kept.max()),
                        "mean": round(float(kept.mean()), 6)} if kept.size else None,
        "primary_algorithm": names[0],
        "profile": spec.base.guidance.profile,
        "safety_margin_m": spec.base.guidance.safety_margin_m,
        **primary,
        "n_resumed": n_resumed,
        "wall_time_s": round(wall_time_s, 3),
        "algorithms": per,
        "pairs": [_pair(a, b, cols[a], cols[b]) for a, b in itertools.combinations(names, 2)],
        "failures": _failures(table),
        **({"bound": _bound(cols[names[0]], spec.base.guidance.safety_margin_m)}
           if spec.bound else {}),
    }  # fmt: skip
