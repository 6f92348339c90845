"""``hexavoid campaign ... --bound``: every row carries its encounter's avoidability bound, the
summary scores each algorithm against it, and a figure shows it."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pyarrow.dataset as ds
import pytest

from hexavoid.campaign.summary import wilson_interval
from hexavoid.cli import main
from pngcheck import assert_png

N = 12
ARGS = ["campaign", "sim3", "--n", str(N), "--seed", "4", "--workers", "2", "--no-progress",
        "--set", "base.duration_s=12", "--set", "base.guidance.speed_limit_mps=3.5"]  # fmt: skip


def _rows(out: Path) -> list[dict[str, object]]:
    table = ds.dataset(out / "runs.parquet", format="parquet").to_table()
    table = table.sort_by([("index", "ascending"), ("algorithm", "ascending")])
    rows: list[dict[str, object]] = table.to_pylist()
    return rows


@pytest.fixture(scope="module")
def bounded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("bound") / "c"
    assert main([*ARGS, "--out", str(out), "--bound"]) == 0
    return out


def test_every_row_of_an_encounter_carries_the_same_bound(bounded: Path) -> None:
    rows = _rows(bounded)
    assert len(rows) == 3 * N
    for index in range(N):
        mine = [r for r in rows if r["index"] == index]
        values = {(r["bound_min_separation_m"], str(r["bound_slack_s"])) for r in mine}
        assert len(values) == 1
        unavoided = next(r for r in mine if r["algorithm"] == "none")
        bound = mine[0]["bound_min_separation_m"]
        assert isinstance(bound, float) and bound >= unavoided["min_separation_m"] - 1e-6
        slack = mine[0]["bound_slack_s"]
        assert isinstance(slack, float) and (math.isnan(slack) or 0.0 <= slack <= 2.0)


def test_the_bound_needs_no_run_without_avoidance(bounded: Path, tmp_path: Path) -> None:
    """Without ``none`` in the campaign the bound flies it itself: the same numbers."""
    out = tmp_path / "c"
    assert main([*ARGS, "--out", str(out), "--bound", "--no-plots",
                 "--set", 'algorithms=["proposed"]']) == 0  # fmt: skip
    alone = {r["index"]: (r["bound_min_separation_m"], str(r["bound_slack_s"])) for r in _rows(out)}
    withnone = {r["index"]: (r["bound_min_separation_m"], str(r["bound_slack_s"]))
                for r in _rows(bounded)}  # fmt: skip
    assert alone == withnone


def test_the_summary_scores_each_algorithm_against_the_bound(bounded: Path) -> None:
    summary = json.loads((bounded / "summary.json").read_text())
    rows = _rows(bounded)
    d_sm = summary["safety_margin_m"]
    b = np.array([r["bound_min_separation_m"] for r in rows if r["algorithm"] == "proposed"])
    slack = np.array([r["bound_slack_s"] for r in rows if r["algorithm"] == "proposed"])
    free, kept = int((b > 0).sum()), int((b >= d_sm).sum())
    assert summary["bound"] == {
        "n_scenarios": N,
        "collision_free_rate": round(free / N, 6),
        "collision_free_rate_ci95": wilson_interval(free, N),
        "margin_kept_rate": round(kept / N, 6),
        "margin_kept_rate_ci95": wilson_interval(kept, N),
        "n_slack_at_least_1s": int((slack >= 1.0).sum()),
    }
    for algo, per in summary["algorithms"].items():
        mine = [r for r in rows if r["algorithm"] == algo]
        avoidable = [r for r in mine if r["bound_min_separation_m"] > 0]
        avoided = sum(not r["collided"] for r in avoidable)
        assert per["n_avoidable"] == len(avoidable)
        assert per["avoided_of_avoidable"] == round(avoided / len(avoidable), 6)
        assert per["avoided_of_avoidable_ci95"] == wilson_interval(avoided, len(avoidable))
        late = [r for r in mine if r["collided"] and r["bound_slack_s"] >= 1.0]
        assert per["collided_with_slack_1s"] == len(late)


def test_the_bound_has_a_figure_and_a_campaign_without_it_is_as_before(
    bounded: Path, tmp_path: Path
) -> None:
    assert_png(bounded / "figures" / "bound.png", min_width_px=1200, min_height_px=500)
    out = tmp_path / "c"
    assert main([*ARGS, "--out", str(out), "--no-plots", "--n", "2"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert "bound" not in summary and "avoided_of_avoidable" not in summary["algorithms"]["none"]
    assert "bound" not in json.loads((out / "manifest.json").read_text())["spec"]
    assert all(r["bound_min_separation_m"] is None for r in _rows(out))
