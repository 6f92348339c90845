"""Encounter tables (issue 15, item 3): a campaign flies the rows of a CSV or Parquet file
instead of the paper's generator; a campaign's runs.parquet flies again as such a table; a
hovering UAV flies crossing traffic; a bad table is one line and exit 2, never a traceback."""

from __future__ import annotations

import hashlib
import json
import pickle
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.csv as pacsv
import pyarrow.dataset as ds
import pyarrow.parquet as pq
import pytest

from hexavoid.campaign import encounters
from hexavoid.campaign.encounters import COLUMNS, OBSTACLE_COLUMNS
from hexavoid.campaign.runner import run_campaign
from hexavoid.campaign.spec import load_campaign_spec
from hexavoid.campaign.store import SCHEMA, CampaignStore
from hexavoid.cli import MAX_ERROR_CHARS, main
from hexavoid.errors import UserError
from hexavoid.sim.budget import MAX_OBSTACLES
from hexavoid.sim.scenario import ScenarioError

SETS = ["base.duration_s=12"]  # as tests/test_campaign_runs.py: the encounters are over by then
DRAW_ONLY = ["l_p_m", "t_go_s", "v_o_mps", "a_o_mps2", "theta_p_rad", "varphi_p_rad"]
EXAMPLE = Path(__file__).resolve().parents[1] / "scenarios" / "examples" / "hover_crossing.toml"
HEADER = ",".join(COLUMNS)
ROW = "1,1.0,18.0,0.0,-3.0,-3.0,0.0,0.0,0.0,0.0,0.0"  # Simulation I's sphere
HOVER_SPEC = """
name = "t"
algorithms = ["none"]
[base]
duration_s = 8.0
[base.uav]
goal_ned_m = [0.0, 0.0, -3.0]
[encounters]
file = "{file}"
"""


def _rows(out: Path) -> list[dict]:
    table = ds.dataset(out / "runs.parquet", format="parquet").to_table()
    return table.sort_by([("index", "ascending"), ("algorithm", "ascending")]).to_pylist()


def _same(rows_a: list[dict], rows_b: list[dict], columns: list[str]) -> None:
    """Every row equal on ``columns`` (as JSON text: NaN equals NaN, -0.0 differs from 0.0)."""
    assert len(rows_a) == len(rows_b) > 0
    for a, b in zip(rows_a, rows_b, strict=True):
        pick_a, pick_b = ({c: r[c] for c in columns} for r in (a, b))
        assert json.dumps(pick_a) == json.dumps(pick_b), (a["index"], a["algorithm"])


def _csv(tmp_path: Path, lines: list[str], name: str = "table.csv") -> Path:
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def _hover_spec(tmp_path: Path, file: str, extra: str = "", tail: str = "") -> Path:
    path = tmp_path / "spec.toml"
    path.write_text(extra + HOVER_SPEC.format(file=file) + tail, encoding="utf-8")
    return path


def _cli(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    if "--out" not in args:  # never the default runs/<name> of the current directory
        args = [*args, "--out", str(Path(args[1]).parent / "out")]
    code = main(args)
    return code, capsys.readouterr().err


def _refused(code: int, err: str, named: str) -> None:
    assert code == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert len(err) <= MAX_ERROR_CHARS + 1, err
    assert named in err, err


def test_the_columns_are_those_of_runs_parquet() -> None:
    assert COLUMNS[0] == "encounter"
    for name in OBSTACLE_COLUMNS:
        assert SCHEMA.field(name).type == pa.float64(), name


# ---- a campaign's encounters, flown again ----


@pytest.fixture(scope="module")
def original(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Four drawn encounters of sim3, three algorithms."""
    out = tmp_path_factory.mktemp("original")
    run_campaign(load_campaign_spec("sim3", SETS), n=4, seed=11, workers=1, out=out,
                 progress=False)  # fmt: skip
    return out


def _table_of(out: Path) -> pa.Table:
    """The encounters of a campaign folder: one algorithm's obstacle columns, encounter = index."""
    runs = ds.dataset(out / "runs.parquet", format="parquet").to_table()
    runs = runs.filter(pc.equal(runs.column("algorithm"), "proposed")).sort_by("index")
    return runs.select(list(OBSTACLE_COLUMNS)).append_column("encounter", runs.column("index"))


@pytest.mark.parametrize("fmt", ["parquet", "csv"])
def test_a_campaigns_encounters_fly_again(original: Path, tmp_path: Path, fmt: str) -> None:
    table, path = _table_of(original), tmp_path / f"encounters.{fmt}"
    pq.write_table(table, path) if fmt == "parquet" else pacsv.write_csv(table, path)
    spec = load_campaign_spec("sim3", [*SETS, f"encounters.file={path}"])  # absolute path
    assert spec.draw is None and spec.n_scenarios == 4  # the table's size, not sim3's 500
    out = tmp_path / "replay"
    summary = run_campaign(spec, workers=2, out=out, progress=False)
    before, after = _rows(original), _rows(out)
    outcome = [c for c in SCHEMA.names if c not in {*DRAW_ONLY, "rejected_draws", "wall_time_s"}]
    _same(before, after, outcome)  # index, algorithm, the obstacle, every outcome, the series
    assert all(r[c] is None for r in after for c in DRAW_ONLY)
    assert all(r["rejected_draws"] == 0 and r["excluded"] is False for r in after)
    assert summary["n_scenarios"] == 4 and summary["n_rejected_draws"] == 0
    assert summary["count"] is None and summary["acceptance_rate"] == 1.0
    assert summary["encounters"]["sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
    orig = json.loads((original / "summary.json").read_text())
    for key in ("n_collided", "n_margin_violated", "min_separation_m", "pairs"):
        assert summary[key] == orig[key], key


@pytest.fixture(scope="module")
def original_many(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Four drawn encounters of sim3 with 2 to 4 obstacles each, three algorithms."""
    out = tmp_path_factory.mktemp("original_many")
    sets = [*SETS, "draw.n_obstacles={low=2, high=4}"]
    run_campaign(load_campaign_spec("sim3", sets), n=4, seed=11, workers=1, out=out,
                 progress=False)  # fmt: skip
    return out


@pytest.mark.parametrize("fmt", ["parquet", "csv"])
def test_a_campaigns_encounters_of_several_obstacles_fly_again(
    original_many: Path, tmp_path: Path, fmt: str
) -> None:
    runs = ds.dataset(original_many / "runs.parquet", format="parquet").to_table()
    table, path = encounters.table_of_runs(runs), tmp_path / f"encounters.{fmt}"
    assert table.column_names == list(COLUMNS)
    n_obstacles = runs.filter(pc.equal(runs.column("algorithm"), "proposed")).sort_by("index")
    assert table.num_rows == sum(n_obstacles.column("n_obstacles").to_pylist()) > 4
    pq.write_table(table, path) if fmt == "parquet" else pacsv.write_csv(table, path)
    spec = load_campaign_spec("sim3", [*SETS, f"encounters.file={path}"])
    assert spec.n_scenarios == 4 and spec.encounters.table.most_obstacles >= 2
    out = tmp_path / "replay"
    summary = run_campaign(spec, workers=2, out=out, progress=False)
    before, after = _rows(original_many), _rows(out)
    outcome = [c for c in SCHEMA.names if c not in {*DRAW_ONLY, "rejected_draws", "wall_time_s"}]
    _same(before, after, outcome)  # every obstacle and its own outcome, every run's outcome
    assert all(r["n_obstacles"] >= 2 for r in after)
    assert summary["n_obstacles"] == json.loads((original_many / "summary.json").read_text())[
        "n_obstacles"]  # fmt: skip


def test_rows_of_one_id_are_one_encounters_obstacles(tmp_path: Path) -> None:
    crossing = ROW.replace("1,1.0,18.0,0.0", "1,0.8,30.0,5.0", 1)
    _csv(tmp_path, [HEADER, ROW.replace("1,", "07,", 1), crossing.replace("1,", "7,", 1),
                    ROW.replace("1,", "2,", 1)])  # fmt: skip
    spec = load_campaign_spec(_hover_spec(tmp_path, "table.csv"))
    table = spec.encounters.table
    assert len(table) == spec.n_scenarios == 2 and table.most_obstacles == 2
    assert [o["radius_m"] for o in table.obstacles(0)] == [1.0, 0.8]  # "07" is 7, file order
    summary = run_campaign(spec, workers=1, out=tmp_path / "out", progress=False)
    rows = _rows(tmp_path / "out")
    assert [r["n_obstacles"] for r in rows] == [2, 1]
    assert [o["obs_x0_ned_m"] for o in rows[0]["obstacles"]] == [18.0, 30.0]
    assert rows[0]["obs_x0_ned_m"] == 18.0  # the obs_* columns: the first obstacle's
    assert summary["n_obstacles"] == {"min": 1, "max": 2, "mean": 1.5}


def test_workers_get_the_rows_not_the_path(original: Path, tmp_path: Path) -> None:
    path = tmp_path / "encounters.parquet"
    pq.write_table(_table_of(original).slice(0, 2), path)
    spec = load_campaign_spec("sim3", [*SETS, f"encounters.file={path}", 'algorithms=["none"]'])
    assert pickle.loads(pickle.dumps(spec)) == spec
    path.unlink()  # read once, when the spec was loaded
    out = tmp_path / "out"
    summary = run_campaign(spec, workers=2, out=out, progress=False, batch_size=1)
    assert summary["n_completed"] == 2 and summary["n_failed"] == 0
    _same([r for r in _rows(original) if r["algorithm"] == "none"][:2], _rows(out),
          ["index", *OBSTACLE_COLUMNS, "min_separation_m", "collided", "separation_m"])  # fmt: skip


@pytest.mark.slow
def test_dask_workers_get_the_rows_not_the_path(original: Path, tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    path = tmp_path / "encounters.parquet"
    pq.write_table(_table_of(original).slice(0, 2), path)
    spec = load_campaign_spec("sim3", [*SETS, f"encounters.file={path}", 'algorithms=["none"]'])
    path.unlink()
    cluster = distributed.LocalCluster(host="127.0.0.1", processes=True, n_workers=1,
                                       threads_per_worker=1, dashboard_address=None)  # fmt: skip
    with cluster:
        summary = run_campaign(spec, scheduler=cluster.scheduler_address, out=tmp_path / "out",
                               progress=False)  # fmt: skip
    assert summary["n_completed"] == 2 and summary["n_failed"] == 0


def test_a_changed_table_is_not_resumed(tmp_path: Path) -> None:
    table = _csv(tmp_path, [HEADER, ROW, ROW.replace("1,1.0,18.0", "2,1.0,17.0")])
    spec = _hover_spec(tmp_path, "table.csv")
    first = run_campaign(spec, n=1, workers=1, out=tmp_path / "out", progress=False)
    again = run_campaign(spec, workers=1, out=tmp_path / "out", progress=False)  # n: the table's
    assert first["n_resumed"] == 0 and again["n_resumed"] == 1 and again["n_scenarios"] == 2
    table.write_text(table.read_text().replace("2,1.0,17.0", "2,1.5,17.0"))
    with pytest.raises(UserError, match=r"another campaign \(spec\.encounters\.sha256"):
        run_campaign(spec, workers=1, out=tmp_path / "out", progress=False)
    held = json.loads((tmp_path / "out" / "manifest.json").read_text())["spec"]
    assert "draw" not in held and set(held["encounters"]) == {"file", "sha256", "n_encounters"}
    assert CampaignStore.existing(tmp_path / "out").spec.encounters.table is None  # no rows


# ---- a hovering UAV and crossing traffic ----


@pytest.fixture(scope="module")
def hover(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict, list[dict]]:
    out = tmp_path_factory.mktemp("hover")
    spec = load_campaign_spec(EXAMPLE, ['algorithms=["proposed", "none"]'])
    summary = run_campaign(spec, workers=2, out=out, progress=False)
    return out, summary, _rows(out)


def test_a_hover_campaign_flies_crossing_traffic(hover: tuple[Path, dict, list[dict]]) -> None:
    out, summary, rows = hover
    table = pacsv.read_csv(EXAMPLE.with_suffix(".csv")).to_pylist()
    assert summary["n_scenarios"] == len(table) == 8 and summary["n_failed"] == 0
    by = {(r["index"], r["algorithm"]): r for r in rows}
    for i, enc in enumerate(table):  # scenario i is the table's i-th row
        for algo in ("proposed", "none"):
            row = by[i, algo]
            assert all(row[c] == enc[c] for c in OBSTACLE_COLUMNS), (i, algo)
            assert row["excluded"] is False and row["l_p_m"] is None and row["error"] is None
    # without avoidance the hovering UAV stays put: what flies at it hits it, what passes
    # by misses it by its offset less its radius (encounters 6 and 8: 1.5 m and 6 m aside)
    none = [by[i, "none"] for i in range(8)]
    assert [r["collided"] for r in none] == [True] * 5 + [False, True, False]
    assert none[5]["min_separation_m"] == pytest.approx(0.5, abs=0.05)
    assert none[7]["min_separation_m"] == pytest.approx(5.0, abs=0.05)
    # the proposed method avoids the spheres that come at it from ahead (Simulation I's too)
    for i in range(3):
        assert not by[i, "proposed"]["collided"], i
        assert by[i, "proposed"]["first_detection_time_s"] is not None
    assert by[7, "proposed"]["min_separation_m"] == pytest.approx(5.0, abs=0.05)
    assert summary["algorithms"]["proposed"]["n_collided"] < summary["algorithms"]["none"][
        "n_collided"]  # fmt: skip


def test_a_hover_campaigns_figures_are_drawn(hover: tuple[Path, dict, list[dict]]) -> None:
    from hexavoid.plots.campaign import plot_campaign

    out = hover[0]
    paths = plot_campaign(out)
    assert sorted(p.name for p in paths) == ["min_separation.png", "separation_all.png"]
    assert all(p.stat().st_size > 1000 for p in paths)


def test_the_generator_refuses_a_hovering_uav(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, err = _cli(["campaign", "sim3", "--set", "base.uav.goal_ned_m=[0.0, 0.0, -3.0]",
                      "--out", str(tmp_path / "out")], capsys)  # fmt: skip
    _refused(code, err, "base.uav.goal_ned_m: must differ from the start")
    assert "[encounters]" in err and "generator" in err


# ---- paths, sizes and what may be given together ----


def test_a_set_path_is_relative_to_the_spec_file_or_the_current_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "specs").mkdir()
    _csv(tmp_path / "specs", [HEADER, ROW])
    spec = tmp_path / "specs" / "spec.toml"
    spec.write_text(HOVER_SPEC.format(file="elsewhere.csv"), encoding="utf-8")
    monkeypatch.chdir(tmp_path)  # not where the spec file is
    loaded = load_campaign_spec(spec, ["encounters.file=table.csv"])
    assert loaded.encounters is not None and loaded.encounters.n_encounters == 1
    with pytest.raises(UserError, match="table.csv: no such file"):
        load_campaign_spec("sim3", ["encounters.file=table.csv"])  # a built-in: from here
    monkeypatch.chdir(tmp_path / "specs")
    assert load_campaign_spec("sim3", ["encounters.file=table.csv"]).n_scenarios == 1


def test_n_takes_the_first_encounters(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    lines = [HEADER] + [ROW.replace("1,1.0,18.0", f"{k},1.0,{18 + k}.0", 1) for k in (7, 3, 9)]
    _csv(tmp_path, lines)
    spec = _hover_spec(tmp_path, "table.csv")
    summary = run_campaign(spec, n=2, workers=1, out=tmp_path / "out", progress=False)
    rows = _rows(tmp_path / "out")
    assert summary["n_scenarios"] == 2 and [r["index"] for r in rows] == [0, 1]
    assert [r["obs_x0_ned_m"] for r in rows] == [25.0, 21.0]  # file order, not id order
    code, err = _cli(["campaign", str(spec), "--n", "4", "--out", str(tmp_path / "o")], capsys)
    _refused(code, err, "--n 4: the encounter table table.csv holds only 3 encounters")
    _hover_spec(tmp_path, "table.csv", extra="n_scenarios = 4\n")
    code, err = _cli(["campaign", str(spec), "--out", str(tmp_path / "o")], capsys)
    _refused(code, err, "n_scenarios: 4 is more than the 3 encounters of table.csv")


def test_the_table_size_is_capped(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                  capsys: pytest.CaptureFixture[str]) -> None:  # fmt: skip
    monkeypatch.setattr(encounters, "MAX_ENCOUNTERS", 2)
    _csv(tmp_path, [HEADER] + [ROW.replace("1,", f"{k},", 1) for k in range(3)])
    pq.write_table(pacsv.read_csv(tmp_path / "table.csv"), tmp_path / "table.parquet")
    for name in ("table.csv", "table.parquet"):
        code, err = _cli(["campaign", str(_hover_spec(tmp_path, name))], capsys)
        _refused(code, err, f"{name}: more than 2 rows")
    assert encounters.MAX_ENCOUNTERS <= 10**8  # spec.MAX_SCENARIOS: every row can be flown


def _bad_parquet(kind: str) -> pa.Table:
    good = pacsv.read_csv(pa.BufferReader(f"{HEADER}\n{ROW}\n{ROW.replace('1,', '2,', 1)}\n"
                                          .encode()))  # fmt: skip
    i = good.schema.get_field_index
    if kind == "float_id":
        return good.set_column(i("encounter"), "encounter", pa.array([1.0, 2.5]))
    if kind == "null":
        return good.set_column(i("obs_y0_ned_m"), "obs_y0_ned_m", pa.array([0.0, None]))
    if kind == "text":
        return good.set_column(i("radius_m"), "radius_m", pa.array(["1.0", "big"]))
    if kind == "bool":
        return good.set_column(i("obs_z0_ned_m"), "obs_z0_ned_m", pa.array([True, False]))
    if kind == "nan":
        return good.set_column(i("obs_ax_ned_mps2"), "obs_ax_ned_mps2", pa.array([0.0, np.nan]))
    if kind == "empty":
        return good.slice(0, 0)
    return good.drop_columns(["obs_vz0_ned_mps"])  # "missing"


BAD_CSV = [
    ([HEADER, ROW, ROW.replace("1,", "2,", 1), ROW], "table.csv row 3, column encounter: "
     "encounter 1 is also row 1, with other encounters between: the rows of an encounter"),
    ([HEADER, ROW, ROW.replace("1,1.0", "2,1.0", 1), ROW.replace("1,1.0", "3,-1", 1)],
     "table.csv row 3, column radius_m: must be > 0, got -1.0"),
    ([HEADER, ROW.replace("1,1.0", "1,0", 1)], "table.csv row 1, column radius_m: must be > 0"),
    ([HEADER, ROW, ROW.replace("1,1.0", "2,nan", 1)], "row 2, column radius_m: must be finite"),
    ([HEADER, ROW.replace("18.0", "inf")], "row 1, column obs_x0_ned_m: must be finite, got inf"),
    ([HEADER, ROW.replace("18.0", "-inf")], "row 1, column obs_x0_ned_m: must be finite"),
    ([HEADER, ROW.replace("18.0", "1e400")], "row 1, column obs_x0_ned_m: must be finite"),
    ([HEADER, ROW, ROW.replace("1,1.0,18.0,0.0,-3.0,-3.0", "2,1.0,18.0,0.0,-3.0,fast", 1)],
     "table.csv row 2, column obs_vx0_ned_mps: must be a number, got 'fast'"),
    ([HEADER, ROW, ROW.replace("1,", "1.5,", 1)],
     "table.csv row 2, column encounter: must be an integer, got '1.5'"),
    ([HEADER, ROW.replace("1,", "x,", 1)], "row 1, column encounter: must be an integer"),
    ([HEADER, ROW.replace("0.0,-3.0,-3.0", ",-3.0,-3.0", 1)],
     "row 1, column obs_y0_ned_m: missing value"),
    ([HEADER, ROW, "2,1.0,3.0"], "table.csv line 3: expected 11 values, got 3"),
    ([HEADER.replace(",obs_az_ned_mps2", ""), ROW.rsplit(",", 1)[0]],
     "table.csv: missing column obs_az_ned_mps2"),
    ([HEADER.replace("obs_", "o_"), ROW], "table.csv: unknown column 'o_x0_ned_m'"),
    ([HEADER + ",note", ROW + ",hi"], "table.csv: unknown column 'note'"),
    ([HEADER + ",radius_m", ROW + ",1.0"], "table.csv: column 'radius_m' appears twice"),
    ([HEADER], "table.csv: no rows"),
    ([""], "table.csv: empty file"),
    # several obstacles an encounter (issue 16): rows of one id adjacent, an integer id in
    # every row, at most MAX_OBSTACLES of them
    ([HEADER, ROW, ROW.replace("1,", "2,", 1), ROW.replace("1,", "3,", 1), ROW],
     "table.csv row 4, column encounter: encounter 1 is also row 1, with other encounters"),
    ([HEADER, ROW, ROW.replace("1,", "1.0,", 1)],
     "table.csv row 2, column encounter: must be an integer, got '1.0'"),
    ([HEADER, *[ROW] * (MAX_OBSTACLES + 1)], f"table.csv row {MAX_OBSTACLES + 1}, column "
     f"encounter: encounter 1 has {MAX_OBSTACLES + 1} rows (obstacles), more than "
     f"{MAX_OBSTACLES}"),
]  # fmt: skip


@pytest.mark.parametrize(("lines", "named"), BAD_CSV)
def test_a_bad_csv_table_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                     lines: list[str], named: str) -> None:  # fmt: skip
    _csv(tmp_path, lines)
    spec = _hover_spec(tmp_path, "table.csv")
    code, err = _cli(["campaign", str(spec), "--out", str(tmp_path / "out")], capsys)
    _refused(code, err, named)
    assert not (tmp_path / "out").exists()  # refused before anything is written


@pytest.mark.parametrize(
    ("kind", "named"),
    [
        ("float_id", "table.parquet row 2, column encounter: must be an integer, got 2.5"),
        ("null", "table.parquet row 2, column obs_y0_ned_m: missing value"),
        ("text", "table.parquet row 2, column radius_m: must be a number, got 'big'"),
        ("bool", "table.parquet column obs_z0_ned_m: must hold numbers, got type bool"),
        ("nan", "table.parquet row 2, column obs_ax_ned_mps2: must be finite, got nan"),
        ("empty", "table.parquet: no rows"),
        ("missing", "table.parquet: missing column obs_vz0_ned_mps"),
    ],
)
def test_a_bad_parquet_table_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                         kind: str, named: str) -> None:  # fmt: skip
    pq.write_table(_bad_parquet(kind), tmp_path / "table.parquet")
    code, err = _cli(["campaign", str(_hover_spec(tmp_path, "table.parquet"))], capsys)
    _refused(code, err, named)


@pytest.mark.parametrize(
    ("name", "content", "named"),
    [
        ("missing.csv", None, "missing.csv: no such file"),
        ("folder.csv", "dir", "folder.csv: not a regular file"),
        ("table.txt", HEADER + "\n" + ROW + "\n", "table.txt: an encounter table must be a .csv"),
        ("table.json", "[]", "must be a .csv, .parquet or .pq file"),
        ("table.parquet", b"PAR1 not really \x00\xff parquet", "table.parquet: not a readable "
         "Parquet file"),
        ("table.pq", b"", "table.pq: not a readable Parquet file"),
        ("table.csv", bytes(range(256)) * 4, "table.csv"),
        ("table.csv", b"\xff\xfe\x00garbage\n\x00\x01,\x02\n", "table.csv"),
        ("table.csv", b"\xff\xfeencounter\n1\n", "table.csv: not a readable CSV file (its header"),
        ("table.csv", f"{HEADER}\n{ROW[:-3]}".encode() + b"\xff\n",
         "table.csv line 2, column 11 (from 1): not UTF-8 text"),
    ],
)  # fmt: skip
def test_an_unreadable_table_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                         name: str, content: str | bytes | None,
                                         named: str) -> None:  # fmt: skip
    path = tmp_path / name
    if content == "dir":
        path.mkdir()
    elif isinstance(content, bytes):
        path.write_bytes(content)
    elif content is not None:
        path.write_text(content, encoding="utf-8")
    code, err = _cli(["campaign", str(_hover_spec(tmp_path, name))], capsys)
    _refused(code, err, named)


@pytest.mark.parametrize(
    ("extra", "sets", "named"),
    [
        ("", ["draw.count=drawn"], "draw: give [draw] (the paper's generator) or [encounters]"),
        ("", ["encounters.sha256=abc"], "encounters.sha256: unknown key"),
        ("", ["encounters.file=1"], "encounters.file: expected a path (a string), got 1"),
        ("", ["n_scenarios=0"], "spec.toml: n_scenarios"),
        ("[draw]\ncount = 'drawn'\n", [], "draw: give [draw] (the paper's generator) or "),
    ],
)
def test_a_bad_encounters_table_of_the_spec_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: str, sets: list[str], named: str
) -> None:
    _csv(tmp_path, [HEADER, ROW])
    spec = _hover_spec(tmp_path, "table.csv", tail=extra)
    args = ["campaign", str(spec)] + [a for s in sets for a in ("--set", s)]
    _refused(*_cli(args, capsys), named)


def test_a_radius_beyond_the_budget_names_its_row(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _csv(tmp_path, [HEADER, ROW, ROW.replace("1,1.0", "2,50.0", 1)])
    code, err = _cli(["campaign", str(_hover_spec(tmp_path, "table.csv"))], capsys)
    _refused(code, err, "table.csv row 2, column radius_m: 50 m")
    assert "surface points" in err


def test_the_budget_is_each_encounters_own(tmp_path: Path) -> None:
    """40 small obstacles in one encounter and one large in another each fit the point
    limit; only an encounter whose own obstacles exceed it is refused, naming its row."""
    small = [ROW.replace("1,1.0", "1,0.5", 1)] * 40
    big = ROW.replace("1,1.0", "2,10.0", 1)
    _csv(tmp_path, [HEADER, *small, big])
    spec = load_campaign_spec(str(_hover_spec(tmp_path, "table.csv")))
    assert spec.encounters is not None and spec.encounters.table.most_obstacles == 40
    heavy = [ROW.replace("1,1.0", "3,9.0", 1)] * 20  # 20 x ~102 000 points in one encounter
    _csv(tmp_path, [HEADER, *small, big, *heavy])
    with pytest.raises(ScenarioError, match=r"table.csv row 42, column radius_m: 9 m .* the "
                                            r"20 obstacles .* in all"):  # fmt: skip
        load_campaign_spec(str(_hover_spec(tmp_path, "table.csv")))
