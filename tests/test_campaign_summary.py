"""Campaign summaries: Wilson intervals, per-algorithm counts and the paired comparison."""

from __future__ import annotations

import math

import pyarrow as pa
import pytest
from scipy.stats import binomtest

from hexavoid.campaign.spec import load_campaign_spec
from hexavoid.campaign.store import SCHEMA
from hexavoid.campaign.summary import mcnemar_p, summarise, wilson_interval

Z = 1.959963984540054


@pytest.mark.parametrize(("k", "n"), [(0, 10), (3, 10), (10, 10), (412, 500), (1, 1)])
def test_wilson_bounds_are_where_the_score_test_is_at_z(k, n):
    low, high = wilson_interval(k, n)
    p_hat = k / n
    for p in (low, high):
        if 0.0 < p < 1.0:  # the bounds solve |p_hat - p| = z sqrt(p (1 - p) / n)
            assert abs(p_hat - p) == pytest.approx(Z * math.sqrt(p * (1 - p) / n), abs=2e-6)
    assert low <= p_hat <= high


@pytest.mark.parametrize(
    ("only_a", "only_b"),
    [(0, 0), (0, 1), (1, 0), (3, 3), (2, 5), (0, 30), (17, 40), (40, 17), (480, 520),
     (4_900, 5_100), (49_800, 50_200), (0, 2_000), (123_456, 124_000)],
)  # fmt: skip
def test_mcnemar_p_is_scipys_exact_binomial_test(only_a, only_b):
    n = only_a + only_b
    expected = binomtest(min(only_a, only_b), n, 0.5).pvalue if n else 1.0
    assert mcnemar_p(only_a, only_b) == pytest.approx(expected, rel=1e-8, abs=1e-300)


def test_wilson_of_none_of_ten():
    assert wilson_interval(0, 10) == [0.0, round(Z * Z / (10 + Z * Z), 6)]
    assert wilson_interval(0, 0) is None


def _row(index, algo, *, collided=False, sep=5.0, error=None, excluded=False, rejected=0):
    row = {"index": index, "algorithm": algo, "excluded": excluded, "rejected_draws": rejected}
    if error is not None:
        row["error"] = error
    elif not excluded:
        row.update(
            collided=collided,
            margin_violated=sep < 2.0,
            min_separation_m=sep,
            exit_status="goal_reached",
            goal_reached_time_s=9.0,
            wall_time_s=0.01,
        )
    return row


def test_counts_rates_and_pairs():
    spec = load_campaign_spec("sim3", ['algorithms=["proposed", "baseline"]'])
    # proposed: 5 encounters, 1 collided, 2 inside d_sm, 1 failed; baseline: the same ones
    prop = [(0.0, True), (1.0, False), (3.0, False), (4.0, False)]
    base = [(0.0, True), (0.0, True), (0.5, False), (6.0, False)]
    rows = []
    for i, ((sp, cp), (sb, cb)) in enumerate(zip(prop, base, strict=True)):
        rows.append(_row(i, "proposed", collided=cp, sep=sp, rejected=2))
        rows.append(_row(i, "baseline", collided=cb, sep=sb, rejected=2))
    rows.append(_row(4, "proposed", error="LinAlgError: singular", rejected=1))
    rows.append(_row(4, "baseline", sep=9.0, rejected=1))
    table = pa.Table.from_pylist(rows, schema=SCHEMA)
    s = summarise(table, spec, seed=3, n=5, wall_time_s=1.0, n_resumed=0)
    assert s["n_scenarios"] == 5 and s["n_rejected_draws"] == 9 and s["n_failed"] == 1
    assert s["n_completed"] == 4 and s["n_collided"] == 1 and s["n_margin_violated"] == 2
    assert s["collision_free_rate"] == 0.75 and s["margin_kept_rate"] == 0.5
    assert s["collision_free_rate_ci95"] == wilson_interval(3, 4)
    assert s["min_separation_m"]["min"] == 0.0 and s["min_separation_m"]["median"] == 2.0
    assert s["acceptance_rate"] == round(5 / 14, 6)
    assert s["failures"] == [
        {"index": 4, "algorithm": "proposed", "error": "LinAlgError: singular"}
    ]
    b = s["algorithms"]["baseline"]
    assert b["n_collided"] == 2 and b["n_failed"] == 0 and b["n_completed"] == 5
    (pair,) = s["pairs"]
    assert (pair["a"], pair["b"], pair["n"]) == ("proposed", "baseline", 4)  # both completed
    assert pair["collision_free"] == {"both": 2, "neither": 1, "only_a": 1, "only_b": 0,
                                      "mcnemar_p": 1.0}  # fmt: skip
    assert pair["margin_kept"] == {"both": 1, "neither": 2, "only_a": 1, "only_b": 0,
                                   "mcnemar_p": 1.0}  # fmt: skip
    # differences a - b: 0, 1, 2.5, -2
    assert pair["min_separation"] == {"a_farther": 2, "b_farther": 1, "median_diff_m": 0.5}


def test_drawn_mode_counts_excluded_draws():
    spec = load_campaign_spec("sim3", ['algorithms=["none"]', "draw.count=drawn"])
    rows = [_row(i, "none", excluded=i % 3 != 0, rejected=int(i % 3 != 0)) for i in range(9)]
    s = summarise(pa.Table.from_pylist(rows, schema=SCHEMA), spec, seed=0, n=9,
                  wall_time_s=0.0, n_resumed=0)  # fmt: skip
    assert s["n_scenarios"] == 3 and s["n_rejected_draws"] == 6 and s["n_completed"] == 3
    assert s["pairs"] == []
