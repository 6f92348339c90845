"""``hexavoid campaign``: its outputs, its progress lines, and one-line errors (exit 2)."""

from __future__ import annotations

import json
import subprocess
import sys

import pyarrow.dataset as ds
import pytest
from tqdm import tqdm

from hexavoid.campaign.progress import _clock
from hexavoid.cli import main
from pngcheck import assert_png

SETS = ["--set", "base.duration_s=12"]


def test_campaign_writes_summary_runs_and_figures(tmp_path):
    out = tmp_path / "d"
    cmd = [sys.executable, "-m", "hexavoid.cli", "campaign", "sim3", "--n", "6",
           "--workers", "2", "--out", str(out), *SETS]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["n_scenarios"] == 6 and summary["n_rejected_draws"] > 0
    assert summary["n_scenarios"] == summary["n_completed"] + summary["n_failed"]
    for key in ("n_collided", "n_margin_violated", "collision_free_rate_ci95",
                "margin_kept_rate_ci95", "wall_time_s", "seed"):  # fmt: skip
        assert key in summary
    assert set(summary["min_separation_m"]) == {"min", "p01", "p05", "median"}
    rows = ds.dataset(out / "runs.parquet", format="parquet").to_table()
    assert rows.num_rows == 6 * 3  # one per scenario and algorithm
    assert json.loads(done.stdout.splitlines()[0])["n_scenarios"] == 6
    for name in ("separation_all.png", "min_separation.png"):
        assert_png(out / "figures" / name, min_width_px=800, min_height_px=500)
    # not a terminal: plain progress lines, no bar
    assert "sim3: 6/6 scenarios (100.0 %)" in done.stderr and "\r" not in done.stderr


@pytest.mark.parametrize("seconds", [0.0, 5.7, 59.9, 60.0, 3599.2, 3600.0, 86399.0, 90061.5])
def test_plain_progress_lines_show_the_eta_as_tqdm_does(seconds: float) -> None:
    assert _clock(seconds) == tqdm.format_interval(seconds)


def _error(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("hexavoid: error: "), err
    return err


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--n", "0"], "--n 0"),
        (["--workers", "0"], "--workers 0"),
        (["--seed", "-1"], "--seed -1"),
        (["--n", "many"], "'--n'"),
        (["--set", "draw.bogus=1"], "draw.bogus"),
        (["--set", "draw.speed_mps.low=nan"], "draw.speed_mps.low"),
    ],
)
def test_bad_options_are_one_line(capsys, tmp_path, args, needle):
    assert needle in _error(capsys, ["campaign", "sim3", "--out", str(tmp_path), *args])


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("[base]\nduration_s = 10.0\nwhat = 1\n", "base.what: unknown key"),
        ("[base]\nduration_s = 10.0\n[base.lidar]\nrange_m = nan\n", "base.lidar.range_m"),
        ('seed = "one"\n[base]\nduration_s = 10.0\n', "seed"),
        ("[draw]\nradius_m = 2.0\n[base]\nduration_s = 10.0\n", "draw.radius_m"),
        ("[base\n", "not valid TOML"),
    ],
)
def test_bad_spec_files_are_one_line(capsys, tmp_path, text, needle):
    spec = tmp_path / "bad.toml"
    spec.write_text(text, encoding="utf-8")
    assert needle in _error(capsys, ["campaign", str(spec), "--out", str(tmp_path / "o")])


def test_unwritable_out_and_other_campaign_are_one_line(capsys, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert "cannot write" in _error(capsys, ["campaign", "sim3", "--out", str(blocker / "d")])
    out = tmp_path / "d"
    assert main(["campaign", "sim3", "--n", "1", "--workers", "1", "--no-plots",
                 "--no-progress", "--out", str(out), *SETS]) == 0  # fmt: skip
    capsys.readouterr()
    err = _error(capsys, ["campaign", "sim3", "--n", "1", "--out", str(out)])
    assert "spec.base.duration_s: 12.0 != 25.0" in err and "--force" in err
