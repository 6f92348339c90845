"""Every field of a campaign's ``summary.json`` (:func:`summarise`) against a reference written
out here in plain Python: the Wilson interval as the root of its score equation, quantiles by
linear interpolation between order statistics (numpy's default, Hyndman-Fan type 7, which the
summary uses), McNemar's exact p as a binomial sum in exact fractions. The tables are made by
hand (and one from a seeded stream), in scrambled row order, with collisions, margin
violations, failures, exclusions and null outcomes."""

from __future__ import annotations

import itertools
import math
import random
from fractions import Fraction
from statistics import NormalDist
from typing import Any

import pyarrow as pa
import pytest

from hexavoid.campaign.spec import CampaignSpec, load_campaign_spec
from hexavoid.campaign.store import SCHEMA
from hexavoid.campaign.summary import summarise

Row = dict[str, Any]
Z = NormalDist().inv_cdf(0.975)
ALGOS = ["proposed", "baseline", "none"]


def wilson(k: int, n: int) -> list[float] | None:
    """Both roots p of (p_hat - p)^2 = z^2 p (1 - p) / n, the score test at z, rounded."""
    if n == 0:
        return None
    ph = k / n
    a, b, c = 1.0 + Z * Z / n, -(2.0 * ph + Z * Z / n), ph * ph
    root = math.sqrt(b * b - 4.0 * a * c)
    low, high = (-b - root) / (2.0 * a), (-b + root) / (2.0 * a)
    return [round(max(low, 0.0), 6), round(min(high, 1.0), 6)]


def quantile(values: list[float], q: float) -> float:
    """Type 7: h = (n - 1) q, x[floor h] + (h - floor h) (x[floor h + 1] - x[floor h])."""
    x = sorted(values)
    h = (len(x) - 1) * q
    lo = math.floor(h)
    return x[lo] + (h - lo) * (x[min(lo + 1, len(x) - 1)] - x[lo])


def mcnemar(only_a: int, only_b: int) -> float:
    """2 P(X <= min(only_a, only_b)), X ~ Binomial(only_a + only_b, 1/2), at most 1."""
    n = only_a + only_b
    tail = sum(Fraction(math.comb(n, i), 2**n) for i in range(min(only_a, only_b) + 1))
    return float(f"{float(min(Fraction(1), 2 * tail)):.3g}")


def done(r: Row) -> bool:
    return not r["excluded"] and r.get("error") is None


def per_algorithm(rows: list[Row]) -> dict[str, Any]:
    fin = [r for r in rows if done(r)]
    n, n_coll = len(fin), sum(r["collided"] for r in fin)
    n_marg = sum(r["margin_violated"] for r in fin)
    seps = [r["min_separation_m"] for r in fin]
    status: dict[str, int] = {}
    for r in fin:
        status[r["exit_status"]] = status.get(r["exit_status"], 0) + 1
    return {
        "n_scenarios": sum(not r["excluded"] for r in rows),
        "n_rejected_draws": sum(r["rejected_draws"] for r in rows),
        "n_completed": n,
        "n_collided": n_coll,
        "n_margin_violated": n_marg,
        "n_failed": sum(not r["excluded"] and r.get("error") is not None for r in rows),
        "collision_free_rate": round((n - n_coll) / n, 6) if n else None,
        "collision_free_rate_ci95": wilson(n - n_coll, n),
        "margin_kept_rate": round((n - n_marg) / n, 6) if n else None,
        "margin_kept_rate_ci95": wilson(n - n_marg, n),
        "min_separation_m": {
            "min": round(min(seps), 6) if seps else None,
            **{
                k: round(quantile(seps, q), 6) if seps else None
                for k, q in (("p01", 0.01), ("p05", 0.05), ("median", 0.5))
            },
        },
        "n_goal_reached": sum(r.get("goal_reached_time_s") is not None for r in fin),
        "exit_status": status,
        "run_time_s": round(
            sum(r["wall_time_s"] for r in rows if r.get("wall_time_s") is not None), 3
        ),
        "tracking": pooled_tracking([r.get("tracking") or {} for r in fin]),
    }


TRACK_COUNTS = ("ground_truth", "matches", "misses", "false_positives", "id_switches",
                "fragmentations", "confirmed_tracks", "false_tracks")  # fmt: skip


def pooled_tracking(scores: list[dict[str, Any]]) -> dict[str, Any]:
    """The runs' counts summed, MOTA of the sums, the RMS over every match of every run."""
    counts = {f: sum(t.get(f) or 0 for t in scores) for f in TRACK_COUNTS}
    squares = sum((t.get("position_rmse_m") or 0.0) ** 2 * (t.get("matches") or 0)
                  for t in scores)  # fmt: skip
    gt, n_matched = counts["ground_truth"], counts["matches"]
    wrong = counts["misses"] + counts["false_positives"] + counts["id_switches"]
    return {
        **counts,
        "mota": round(1.0 - wrong / gt, 6) if gt else None,
        "position_rmse_m": round(math.sqrt(squares / n_matched), 6) if n_matched else None,
    }


def paired(ok_a: list[bool], ok_b: list[bool]) -> dict[str, Any]:
    only_a = sum(a and not b for a, b in zip(ok_a, ok_b, strict=True))
    only_b = sum(b and not a for a, b in zip(ok_a, ok_b, strict=True))
    return {
        "both": sum(a and b for a, b in zip(ok_a, ok_b, strict=True)),
        "neither": sum(not a and not b for a, b in zip(ok_a, ok_b, strict=True)),
        "only_a": only_a, "only_b": only_b, "mcnemar_p": mcnemar(only_a, only_b),
    }  # fmt: skip


def pair(a: str, b: str, by: dict[str, dict[int, Row]]) -> dict[str, Any]:
    common = sorted(i for i in by[a] if done(by[a][i]) and i in by[b] and done(by[b][i]))
    ra, rb = [by[a][i] for i in common], [by[b][i] for i in common]
    diff = [x["min_separation_m"] - y["min_separation_m"] for x, y in zip(ra, rb, strict=True)]
    return {
        "a": a, "b": b, "n": len(common),
        "collision_free": paired([not r["collided"] for r in ra], [not r["collided"] for r in rb]),
        "margin_kept": paired([not r["margin_violated"] for r in ra],
                              [not r["margin_violated"] for r in rb]),
        "min_separation": {
            "a_farther": sum(d > 1e-6 for d in diff), "b_farther": sum(d < -1e-6 for d in diff),
            "median_diff_m": round(quantile(diff, 0.5), 6) if diff else None,
        },
    }  # fmt: skip


def expected(rows: list[Row], spec: CampaignSpec, **call: Any) -> dict[str, Any]:
    names = list(spec.algorithms)
    by = {a: {r["index"]: r for r in rows if r["algorithm"] == a} for a in names}
    per = {a: per_algorithm(list(by[a].values())) for a in names}
    first = per[names[0]]
    # each kept scenario's obstacles (1 where a row does not say): a draw is an obstacle's
    kept = [r.get("n_obstacles") or 1 for r in by[names[0]].values() if not r.get("excluded")]
    if spec.draw.count == "drawn":  # every obstacle drawn once: an excluded encounter's all
        draws = sum(r.get("n_obstacles") or 1 for r in by[names[0]].values())
    else:
        draws = sum(kept) + first["n_rejected_draws"]
    return {
        "campaign": spec.name, "seed": call["seed"], "n_requested": call["n"],
        "count": spec.draw.count, "fov_exclusion": spec.draw.fov_exclusion,
        "acceptance_rate": round(sum(kept) / draws, 6) if draws else None,
        "n_obstacles": {"min": min(kept), "max": max(kept),
                        "mean": round(sum(kept) / len(kept), 6)} if kept else None,
        "primary_algorithm": names[0], "profile": spec.base.guidance.profile,
        "safety_margin_m": spec.base.guidance.safety_margin_m, **first,
        "n_resumed": call["n_resumed"], "wall_time_s": round(call["wall_time_s"], 3),
        "algorithms": per,
        "pairs": [pair(a, b, by) for a, b in itertools.combinations(names, 2)],
        "failures": [{"index": r["index"], "algorithm": r["algorithm"], "error": r["error"]}
                     for r in rows if r.get("error") is not None][:100],
    }  # fmt: skip


def same(got: Any, want: Any, path: str = "") -> None:
    """Equal, key for key; floats to the 1e-6 of the summary's rounding (McNemar's p to its
    three significant digits)."""
    assert type(got) is type(want) or {type(got), type(want)} <= {int, float}, path
    if isinstance(want, dict):
        assert set(got) == set(want), path
        for k in want:
            same(got[k], want[k], f"{path}.{k}")
    elif isinstance(want, list):
        assert len(got) == len(want), path
        for i, (g, w) in enumerate(zip(got, want, strict=True)):
            same(g, w, f"{path}.{i}")
    elif isinstance(want, float):
        tol = 0.006 * abs(want) if path.endswith("mcnemar_p") else 1.1e-6
        assert got == pytest.approx(want, abs=tol), path
    else:
        assert got == want, path


def run(rows: list[Row], spec: CampaignSpec, **call: Any) -> dict[str, Any]:
    got = summarise(pa.Table.from_pylist(rows, schema=SCHEMA), spec, **call)
    same(got, expected(rows, spec, **call))
    return got


def outcome(i: int, algo: str, sep: float, status: str = "goal_reached", *, coll: bool = False,
            wall: float | None = 0.25, rejected: int = 0) -> Row:  # fmt: skip
    return {
        "index": i, "algorithm": algo, "excluded": False, "rejected_draws": rejected,
        "min_separation_m": sep, "collided": coll, "margin_violated": sep < 2.0,
        "exit_status": status, "wall_time_s": wall,
        "goal_reached_time_s": 9.5 + i if status == "goal_reached" else None,
        "tracking": made_tracking(i, sep),
    }  # fmt: skip


def made_tracking(i: int, sep: float) -> dict[str, Any]:
    """A run's tracking score, made up (consistent counts); the first encounter's sees
    nothing (no match: no RMSE; nothing present: no MOTA)."""
    gt, matched = (0, 0) if i == 0 else (10 + i, 8 + i % 3)
    fp = i % 2
    return {"ground_truth": gt, "hypotheses": matched + fp, "matches": matched,
            "misses": gt - matched, "false_positives": fp, "dont_care": 0, "id_switches": i % 3,
            "fragmentations": i // 3, "confirmed_tracks": 1 + i % 2, "false_tracks": fp,
            "position_rmse_m": 0.1 * sep + 0.05 if matched else None,
            "mota": 1.0 - (gt - matched + fp + i % 3) / gt if gt else None}  # fmt: skip


def failed(i: int, algo: str, error: str, rejected: int = 0) -> Row:
    return {"index": i, "algorithm": algo, "excluded": False, "rejected_draws": rejected,
            "error": error, "wall_time_s": 0.125}  # fmt: skip


REJECTED = [0, 2, 1, 0, 3, 0, 1]  # per encounter, the same for every algorithm
# (separation, exit status, collided) per encounter; None: the run raised
MADE: dict[str, list[tuple[float, str, bool] | None]] = {
    "proposed": [(3.1, "goal_reached", False), (1.2, "goal_reached", False),
                 (0.0, "time_limit", True), None, (2.6, "goal_reached", False),
                 (0.4, "diverged", False), (5.0, "goal_reached", False)],
    "baseline": [(0.0, "goal_reached", True), (2.2, "goal_reached", False),
                 (0.0, "time_limit", True), (1.9, "goal_reached", False), None,
                 (0.7, "goal_reached", False), (4.0, "time_limit", False)],
    "none": [(0.0, "time_limit", True), (0.0, "time_limit", True), (0.0, "time_limit", True),
             (0.3, "goal_reached", False), (1.5, "goal_reached", False), None,
             (2.5, "goal_reached", False)],
}  # fmt: skip


def made_rows() -> list[Row]:
    rows = []
    for algo, runs in MADE.items():
        for i, res in enumerate(runs):
            if res is None:
                rows.append(failed(i, algo, f"RuntimeError: {algo} {i}", REJECTED[i]))
            else:
                sep, status, coll = res
                wall = None if status == "diverged" else 0.25 + 0.01 * i
                rows.append(outcome(i, algo, sep, status, coll=coll, wall=wall,
                                    rejected=REJECTED[i]))  # fmt: skip
    random.Random(0).shuffle(rows)  # summarise sorts by index; failures keep the table's order
    return rows


def test_a_made_table_field_by_field() -> None:
    spec = load_campaign_spec("sim3")
    rows = made_rows()
    assert len(rows) == 21 and len({(r["index"], r["algorithm"]) for r in rows}) == 21
    s = run(rows, spec, seed=11, n=7, wall_time_s=3.21987, n_resumed=2)
    # the numbers the table was made for, as a check on the reference itself
    assert (s["n_completed"], s["n_collided"], s["n_margin_violated"]) == (6, 1, 3)
    assert s["margin_kept_rate_ci95"] == wilson(3, 6) != wilson(5, 6)
    assert s["n_rejected_draws"] == 7 and s["acceptance_rate"] == 0.5
    assert s["exit_status"] == {"diverged": 1, "goal_reached": 4, "time_limit": 1}
    assert s["min_separation_m"]["p01"] == pytest.approx(0.02)  # 0 + 0.05 (0.4 - 0)
    assert s["run_time_s"] == round(0.25 + 0.26 + 0.27 + 0.125 + 0.29 + 0.31, 3)
    assert [p["n"] for p in s["pairs"]] == [5, 5, 5]


def test_a_drawn_campaign_with_exclusions_and_a_primary_that_never_finished() -> None:
    spec = load_campaign_spec("sim3", ['algorithms=["baseline", "proposed"]', "draw.count=drawn"])
    rows: list[Row] = []
    for i in range(6):
        for algo in ("baseline", "proposed"):
            if i in (1, 4):
                rows.append({"index": i, "algorithm": algo, "excluded": True,
                             "rejected_draws": 1})  # fmt: skip
            elif algo == "baseline":
                rows.append(failed(i, algo, "ValueError: x"))
            else:
                rows.append(outcome(i, algo, 0.5 * i, coll=i == 0))
    s = run(rows, spec, seed=0, n=6, wall_time_s=0.0, n_resumed=0)
    assert s["n_scenarios"] == 4 and s["n_completed"] == 0 and s["n_failed"] == 4
    assert s["collision_free_rate"] is None and s["margin_kept_rate_ci95"] is None
    assert s["acceptance_rate"] == round(4 / 6, 6) and s["pairs"][0]["n"] == 0


@pytest.mark.parametrize("stream", [1, 2])
def test_a_table_from_a_seeded_stream(stream: int) -> None:
    """Sixty encounters with chance outcomes: discordant pairs enough for McNemar's p to be
    far from 1, ties in separation, some failures and exclusions."""
    spec = load_campaign_spec("sim3", ["draw.count=drawn"])
    rng = random.Random(stream)
    rows: list[Row] = []
    skill = {"proposed": 0.1, "baseline": 0.45, "none": 0.7}
    for i in range(60):
        if rng.random() < 0.15:
            rows += [{"index": i, "algorithm": a, "excluded": True, "rejected_draws": 1}
                     for a in ALGOS]  # fmt: skip
            continue
        for a in ALGOS:
            if rng.random() < 0.05:
                rows.append(failed(i, a, f"E{i}"))
                continue
            sep = 0.0 if rng.random() < skill[a] else round(rng.choice([0.5, 1.0, 3.0]) *
                                                             rng.random() * 4, 1)  # fmt: skip
            rows.append(outcome(i, a, sep, rng.choice(["goal_reached", "time_limit"]),
                                coll=sep == 0.0, wall=rng.choice([None, 0.5, 1.5])))  # fmt: skip
    rng.shuffle(rows)
    s = run(rows, spec, seed=5, n=60, wall_time_s=12.3456, n_resumed=60)
    assert s["pairs"][1]["collision_free"]["mcnemar_p"] < 0.01  # proposed against none


def test_the_failures_list_holds_the_first_hundred_in_table_order() -> None:
    spec = load_campaign_spec("sim3", ['algorithms=["none"]'])
    rows = [failed(i, "none", f"E{i}") for i in range(130, 0, -1)]
    s = run(rows, spec, seed=1, n=130, wall_time_s=1.0, n_resumed=0)
    assert [f["index"] for f in s["failures"]] == list(range(130, 30, -1))


def test_a_drawn_campaign_of_several_obstacles_counts_every_obstacle_drawn() -> None:
    """count = "drawn": an encounter is excluded when any of its obstacles is; its kept
    obstacles were drawn too, so the acceptance rate is the kept encounters' obstacles over
    every obstacle drawn (here 2 + 3 kept of 2 + 3 + 3 + 2)."""
    spec = load_campaign_spec("sim3", ['algorithms=["none"]', "draw.count=drawn",
                                       "draw.n_obstacles={low=2, high=3}"])  # fmt: skip
    rows: list[Row] = []
    for i, (n_obs, excluded, rejected) in enumerate([(2, False, 0), (3, False, 0), (3, True, 1),
                                                     (2, True, 2)]):  # fmt: skip
        if excluded:
            rows.append({"index": i, "algorithm": "none", "excluded": True, "n_obstacles": n_obs,
                         "rejected_draws": rejected})  # fmt: skip
        else:
            rows.append({**outcome(i, "none", 1.0), "n_obstacles": n_obs})
    s = run(rows, spec, seed=0, n=4, wall_time_s=0.0, n_resumed=0)
    assert s["acceptance_rate"] == round(5 / 10, 6)
    assert s["n_obstacles"] == {"min": 2, "max": 3, "mean": 2.5}
