"""`hexavoid run`: outputs, the paper's Sim I detection time, and every bad-input class.

Bad input ends with exit code 2 and one line on stderr that names the field (issue: bad input).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from hexavoid.cli import main
from hexavoid.sim.result import TRACE_COLUMNS

SUMMARY_FIELDS = {
    "scenario", "algorithm", "profile", "exit_status", "min_separation_m",
    "min_separation_time_s", "collided", "margin_violated", "safety_margin_m",
    "first_detection_time_s", "avoidance_intervals_s", "goal_reached_time_s", "max_speed_mps",
    "duration_s", "wall_time_s",
}  # fmt: skip

GOOD = """
name = "t"
duration_s = 3.0
[uav]
position_ned_m = [0.0, 0.0, -3.0]
goal_ned_m = [5.0, 0.0, -3.0]
[[obstacles]]
radius_m = 1.0
position_ned_m = [12.0, 0.0, -3.0]
velocity_ned_mps = [-2.0, 0.0, 0.0]
[guidance]
algorithm = "proposed"
"""


def run_cli(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(args)
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def test_sim1_writes_summary_trace_and_detects_at_2_4_s(tmp_path: Path) -> None:
    """A real subprocess of the console entry point, as a user runs it."""
    out = tmp_path / "sim1"
    proc = subprocess.run(
        [sys.executable, "-m", "hexavoid.cli", "run", "sim1", "--out", str(out), "--no-plots"],
        capture_output=True, text=True, timeout=300, check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert SUMMARY_FIELDS <= summary.keys()
    assert summary["first_detection_time_s"] == pytest.approx(2.4)  # paper, Section 6.1
    table = pq.read_table(out / "trace.parquet")
    assert tuple(table.column_names) == TRACE_COLUMNS
    assert table.num_rows == round(summary["duration_s"] / 0.01)


@pytest.mark.parametrize("algorithm", ["baseline", "none"])
def test_sim2_other_algorithms_run(
    algorithm: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, err = run_cli(
        ["run", "sim2", "--set", f"guidance.algorithm={algorithm}", "--out", str(tmp_path),
         "--no-plots"], capsys,
    )  # fmt: skip
    assert code == 0, err
    assert json.loads((tmp_path / "summary.json").read_text())["algorithm"] == algorithm


def _bad(tmp_path: Path, text: str) -> str:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    return str(path)


BAD_FILES = [
    ("syntax", GOOD.replace("duration_s = 3.0", "duration_s = = 3"), "not valid TOML"),
    ("unknown top key", GOOD + "\nspeed = 3\n", "speed: unknown key"),
    ("unknown nested key", GOOD.replace("[guidance]", "[guidance]\nfoo = 1"), "guidance.foo"),
    ("unknown obstacle key", GOOD.replace("radius_m = 1.0", "radius_m = 1.0\nmass = 2"),
     "obstacles.0.mass"),
    ("wrong type", GOOD.replace("duration_s = 3.0", 'duration_s = "long"'), "duration_s"),
    ("vector length", GOOD.replace("goal_ned_m = [5.0, 0.0, -3.0]", "goal_ned_m = [5.0, 0.0]"),
     "uav.goal_ned_m"),
    ("non-positive radius", GOOD.replace("radius_m = 1.0", "radius_m = 0.0"),
     "obstacles.0.radius_m"),
    ("negative duration", GOOD.replace("duration_s = 3.0", "duration_s = -1.0"), "duration_s"),
    ("nan", GOOD.replace("radius_m = 1.0", "radius_m = nan"), "obstacles.0.radius_m"),
    ("inf in vector", GOOD.replace("[12.0, 0.0, -3.0]", "[inf, 0.0, -3.0]"),
     "obstacles.0.position_ned_m"),
    ("unknown algorithm", GOOD.replace('"proposed"', '"magic"'), "guidance.algorithm"),
    ("unknown profile", GOOD.replace('algorithm = "proposed"', 'profile = "fast"'),
     "guidance.profile"),
    ("bool for a number", GOOD.replace("radius_m = 1.0", "radius_m = true"),
     "obstacles.0.radius_m"),
    ("string in a vector", GOOD.replace("[-2.0, 0.0, 0.0]", '["a", 0.0, 0.0]'),
     "obstacles.0.velocity_ned_mps"),
    ("missing required", GOOD.replace("duration_s = 3.0", ""), "duration_s"),
    ("zero measurement noise", GOOD + "[estimator]\nr_diag_m2 = [0.0, 1e-8, 1e-8]\n",
     "estimator.r_diag_m2"),
    ("tilt out of range", GOOD + "[controller]\ntilt_limit_deg = 95.0\n",
     "controller.tilt_limit_deg"),
    ("lidar rate mismatch", GOOD + "[lidar]\nperiod_s = 0.015\n", "lidar.period_s"),
]  # fmt: skip


@pytest.mark.parametrize(("case", "text", "named"), BAD_FILES, ids=[c[0] for c in BAD_FILES])
def test_bad_scenario_file_exits_2_with_one_line(
    case: str, text: str, named: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, err = run_cli(["run", _bad(tmp_path, text), "--out", str(tmp_path / "o")], capsys)
    assert code == 2
    assert err.count("\n") == 1 and "Traceback" not in err
    assert named in err


BAD_SETS = [
    (["--set", "guidance.nothing=1"], "guidance.nothing"),
    (["--set", "no_such_section.x=1"], "no_such_section"),
    (["--set", "duration_s"], "expected KEY=VALUE"),
    (["--set", "duration_s=[1, 2"], "duration_s"),
    (["--set", "obstacles.3.radius_m=1"], "obstacles.3"),
    (["--set", "guidance.algorithm=warp"], "guidance.algorithm"),
    (["--set", "uav.goal_ned_m=[1, 2]"], "uav.goal_ned_m"),
]


@pytest.mark.parametrize(("sets", "named"), BAD_SETS, ids=[s[1][0] for s in BAD_SETS])
def test_bad_set_exits_2(
    sets: list[str], named: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, err = run_cli(["run", "sim1", *sets, "--out", str(tmp_path)], capsys)
    assert code == 2
    assert err.count("\n") == 1 and named in err


def test_unknown_builtin_name_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run_cli(["run", "sim9", "--out", str(tmp_path)], capsys)
    assert code == 2 and "sim9" in err and "built-in" in err


def test_unwritable_out_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code, _, err = run_cli(["run", "sim1", "--out", str(blocker / "sub")], capsys)
    assert code == 2 and "--out" in err


def test_unknown_option_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run_cli(["run", "sim1", "--fast"], capsys)
    assert code == 2 and "--fast" in err and err.count("\n") == 1


def test_start_inside_obstacle_is_a_result_said_once(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = GOOD.replace("[12.0, 0.0, -3.0]", "[0.5, 0.0, -3.0]").replace(
        "[-2.0, 0.0, 0.0]", "[0.0, 0.0, 0.0]"
    )
    code, _, err = run_cli(["run", _bad(tmp_path, text), "--out", str(tmp_path / "o"),
                            "--no-plots"], capsys)  # fmt: skip
    assert code == 0
    assert err.count("starts inside obstacle 0") == 1
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["collided"] is True and summary["min_separation_time_s"] == 0.0
