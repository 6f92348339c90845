"""Bad input through the real CLI: exit code 2, one short line on stderr naming the field,
never a traceback (issue 14: no tracebacks, bounded resources); and strict JSON out."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

import pytest

from hexavoid.cli import MAX_ERROR_CHARS, main
from hexavoid.errors import UserError
from hexavoid.sim.loop import simulate
from hexavoid.sim.output import write_json, write_trace
from hexavoid.sim.scenario import load_scenario

DEEP = "[" * 10_000 + "]" * 10_000  # tomllib answers this with RecursionError


def run_cli(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    code = main(args)
    return code, capsys.readouterr().err


def assert_one_line(code: int, err: str, named: str) -> None:
    assert code == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert len(err) <= MAX_ERROR_CHARS + 1, len(err)
    assert named in err, err


BAD_SETS = [
    ("obstacles.0.point_spacing_m=1e-3", "obstacles.0.point_spacing_m"),
    ("obstacles.0.radius_m=1e3", "obstacles.0.radius_m"),
    ("obstacles.0.point_spacing_m=1e-300", "obstacles.0.point_spacing_m"),
    ("duration_s=1e9", "duration_s"),
    ("duration_s=1e300", "duration_s"),
    ("duration_s=1e-300", "duration_s"),
    ("duration_s=1" + "0" * 400, "duration_s"),  # an integer past the floats
    ("controller.dt_s=1e-300", "controller.dt_s"),
    ("controller.dt_s=1e300", "controller.dt_s"),
    ("lidar.period_s=1e300", "lidar.period_s"),
    ("vehicle.mass_kg=0", "vehicle.mass_kg"),
    ("vehicle.mass_kg=-1", "vehicle.mass_kg"),
    ("vehicle.inertia_kgm2=[0.1, 0.0, 0.3]", "vehicle.inertia_kgm2"),
    ("vehicle.inertia_kgm2=[-1.0, 1.0, 1.0]", "vehicle.inertia_kgm2"),
    (f"estimator.delay_steps={10**30}", "estimator.delay_steps"),
    (f"estimator.delay_steps={2**63}", "estimator.delay_steps"),
    (f"guidance.n_candidates={10**12}", "guidance.n_candidates"),
    ("guidance.detect_step_s=1e-300", "guidance.detect_horizon_s"),
    ("guidance.prune_horizon_s=1e300", "guidance.prune_horizon_s"),
    ('name="a\\u0000b"', "name"),
    ('name="a\\u001b[31m"', "name"),
    ("name=" + "x" * 101, "name"),
    ('name=""', "name"),
    ("name=a\nb", "--set name: the value holds a newline"),
    ("obstacles.²=1", "obstacles.²"),
    ("uav.position_ned_m=" + DEEP, "nested too deeply"),
]


@pytest.mark.parametrize(("item", "named"), BAD_SETS, ids=[s[0][:40] for s in BAD_SETS])
def test_a_bad_set_is_one_line(
    item: str, named: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, err = run_cli(["run", "sim2", "--no-plots", "--out", str(tmp_path), "--set", item],
                        capsys)  # fmt: skip
    assert_one_line(code, err, named)


def test_both_rates_past_the_floats(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    sets = ["--set", "lidar.period_s=1e300", "--set", "controller.dt_s=1e-300"]
    code, err = run_cli(["run", "sim2", "--no-plots", "--out", str(tmp_path), *sets], capsys)
    assert_one_line(code, err, "lidar.period_s")


@pytest.mark.parametrize(
    "sets", [["obstacles.0.point_spacing_m=1e300"], ["obstacles.0.radius_m=1e-300"]]
)
def test_extreme_but_affordable_obstacles_run(
    sets: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Four surface points (the lattice's least): a run, not a refusal."""
    args = ["run", "sim2", "--no-plots", "--out", str(tmp_path), "--set", *sets]
    code, err = run_cli(args, capsys)
    assert code == 0, err


@pytest.mark.parametrize(
    "text",
    [
        f'name = "x"\nduration_s = 1.0\na = {DEEP}\n',
        'name = "x"\nduration_s = 1.0\na = ' + "{b = " * 10_000 + "}" * 10_000 + "\n",
        "[" * 10_000 + "\n",
    ],
    ids=["arrays", "inline tables", "table headers"],
)
def test_deeply_nested_toml_is_one_line(
    text: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "deep.toml"
    path.write_text(text)
    code, err = run_cli(["run", str(path), "--no-plots", "--out", str(tmp_path / "o")], capsys)
    assert_one_line(code, err, "deep.toml: not valid TOML")


def test_a_set_into_a_scalar_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "s.toml"
    path.write_text('name = "s"\nduration_s = 1.0\nuav = 5\n')
    args = ["run", str(path), "--no-plots", "--out", str(tmp_path / "o"), "--set", "uav.yaw_deg=1"]
    code, err = run_cli(args, capsys)
    assert_one_line(code, err, "--set uav.yaw_deg: uav is not a table")


@pytest.mark.parametrize(
    "args",
    [
        ["run", "sim2", "--set", "duration_s=[" + "1.0, " * 200_000 + "1.0]"],
        ["run", "sim2", "--set", "name=" + "n" * 1_000_000],
        ["run", "sim2", "--set", "guidance." + "k" * 1_000_000 + "=1"],
        ["run", "sim2", "--set", "k" * 1_000_000],
        ["paper", "--n", "x" * 1_000_000],
    ],
    ids=["list", "name", "key", "no value", "usage error"],
)
def test_a_huge_input_gives_a_short_line(
    args: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, err = run_cli([*args, "--out", str(tmp_path)], capsys)
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert len(err) <= MAX_ERROR_CHARS + 1 and "…" in err, err


CAMPAIGN_SETS = [
    ("base.duration_s=1e12", "base.duration_s"),
    ("draw.radius_m.high=1e3", "draw.radius_m.high"),
    (f"n_scenarios={10**30}", "n_scenarios"),
    (f"seed={2**63}", "seed"),
    ("seed=-1", "seed"),
    ('name="a\\u0000"', "name"),
    ("base.controller.dt_s=1e-300", "base.duration_s"),
]


@pytest.mark.parametrize(("item", "named"), CAMPAIGN_SETS, ids=[s[0] for s in CAMPAIGN_SETS])
def test_a_campaign_beyond_a_limit_is_refused_before_it_runs(
    item: str, named: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "c"
    code, err = run_cli(["campaign", "sim3", "--no-plots", "--no-progress", "--out", str(out),
                         "--set", item], capsys)  # fmt: skip
    assert_one_line(code, err, named)
    assert not out.exists()


@pytest.mark.parametrize(
    ("options", "named"),
    [
        (["--workers", "0"], "--workers"),
        (["--workers", str(10**30)], "--workers"),
        (["--n", "-1"], "--n"),
        (["--n", str(10**9)], "--n"),
        (["--n", str(2**64)], "--n"),
    ],
)
def test_paper_checks_its_options_before_it_runs_anything(
    options: list[str], named: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "paper"
    code, err = run_cli(["paper", "--no-plots", "--out", str(out), *options], capsys)
    assert_one_line(code, err, named)
    assert not out.exists()


def test_paper_refuses_an_unwritable_out(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code, err = run_cli(["paper", "--no-plots", "--out", str(blocker / "sub")], capsys)
    assert_one_line(code, err, "--out")


_TMP_NAME = re.compile(r"\.(summary\.json|trace\.parquet)\.\d+-[0-9a-f]+\.tmp")


def test_a_failed_trace_write_names_the_file_and_leaves_nothing(tmp_path: Path) -> None:
    result = simulate(load_scenario("sim1", ["duration_s=0.5"]))
    (tmp_path / "trace.parquet" / "held").mkdir(parents=True)  # a folder where the file goes
    with pytest.raises(UserError, match=re.escape(f"{tmp_path / 'trace.parquet'}: cannot write")):
        write_trace(tmp_path / "trace.parquet", result)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trace.parquet"]
    write_trace(tmp_path / "trace2.parquet", result)  # and a write that works leaves one file
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trace.parquet", "trace2.parquet"]


def test_the_temporary_name_carries_the_writer_and_is_removed_on_failure(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    seen = []

    def refuse(self: Path, target: Path) -> Path:
        seen.append(self.name)
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Path, "replace", refuse)
    with pytest.raises(UserError, match="summary.json: cannot write \\(No space left on device"):
        write_json(tmp_path / "summary.json", {"a": 1})
    assert len(seen) == 1 and _TMP_NAME.fullmatch(seen[0]), seen
    assert list(tmp_path.iterdir()) == []


def _strict(text: str) -> Any:
    def refuse(name: str) -> None:
        raise ValueError(f"not strict JSON: {name}")

    return json.loads(text, parse_constant=refuse)


def test_json_is_strict_and_lists_what_was_not_finite(tmp_path: Path) -> None:
    data = {"a": math.inf, "b": {"c": [1.0, -math.inf, {"d": math.nan}]}, "e": None, "f": 2}
    write_json(tmp_path / "s.json", data)
    got = _strict((tmp_path / "s.json").read_text())
    assert got == {"a": None, "b": {"c": [1.0, None, {"d": None}]}, "e": None, "f": 2,
                   "non_finite": {"a": "inf", "b.c.1": "-inf", "b.c.2.d": "nan"}}  # fmt: skip
    write_json(tmp_path / "t.json", {"a": 1.5})
    assert _strict((tmp_path / "t.json").read_text()) == {"a": 1.5}  # no non_finite when none


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
@pytest.mark.parametrize(
    ("sets", "non_finite"),
    [
        # the obstacle so far away that the distance overflows: an infinite separation
        (
            ["obstacles.0.position_ned_m=[1e300, 0.0, 0.0]"],
            {"min_separation_m": "inf", "obstacles.0.min_separation_m": "inf"},
        ),
        # a diverged run (tests/test_faults.py): its summary holds no non-finite value
        (["controller.dt_s=0.5", "lidar.period_s=0.5", "duration_s=60"], None),
    ],
    ids=["infinite separation", "diverged"],
)
def test_a_run_summary_is_strict_json(
    sets: list[str], non_finite: dict[str, str] | None, tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:  # fmt: skip
    args = ["run", "sim2", "--no-plots", "--out", str(tmp_path)]
    code, err = run_cli([*args, *(a for s in sets for a in ("--set", s))], capsys)
    assert code == 0, err
    summary = _strict((tmp_path / "summary.json").read_text())
    assert summary.get("non_finite") == non_finite
    if non_finite:
        for key in non_finite:  # a dotted path: obstacles.0.min_separation_m
            node = summary
            for part in key.split("."):
                node = node[int(part)] if isinstance(node, list) else node[part]
            assert node is None, key


def test_a_campaign_summary_is_strict_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "c"
    code, err = run_cli(["campaign", "sim3", "--n", "2", "--workers", "1", "--no-plots",
                         "--no-progress", "--out", str(out)], capsys)  # fmt: skip
    assert code == 0, err
    _strict((out / "summary.json").read_text())
