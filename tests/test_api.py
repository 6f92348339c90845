"""The public Python API: ``import hexavoid`` and its lazily loaded names."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

import hexavoid
from hexavoid.sim.scenario import ScenarioError, load_scenario

GOLDEN = Path(__file__).parent / "data" / "golden"


@pytest.mark.slow
def test_the_one_liner_prints_the_golden_separation() -> None:
    code = ("import hexavoid; r = hexavoid.simulate(hexavoid.load_scenario('sim2')); "
            "print(r.summary['min_separation_m'])")  # fmt: skip
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300, check=True)  # fmt: skip
    golden = json.loads((GOLDEN / "sim2-proposed.json").read_text())["min_separation_m"]
    assert float(done.stdout.split()[-1]) == pytest.approx(golden, abs=1e-6)


def test_importing_the_package_loads_no_kernels_and_no_arrow() -> None:
    code = (
        "import sys, hexavoid; hexavoid.__version__; "
        "print(sorted(m for m in ('numba', 'pyarrow', 'matplotlib') if m in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, check=True)  # fmt: skip
    assert done.stdout.strip() == "[]"
    from importlib.metadata import version

    assert hexavoid.__version__ == version("hexavoid")
    assert all(getattr(hexavoid, name) is not None for name in hexavoid.__all__)  # each loads
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        hexavoid.nothing  # noqa: B018
    assert (Path(hexavoid.__file__).parent / "py.typed").is_file()


def test_with_changes_fields_as_set_does_and_refuses_what_it_refuses() -> None:
    sc = hexavoid.load_scenario("sim2")
    changed = sc.with_(**{"guidance.algorithm": "baseline", "obstacles.0.radius_m": 1.5,
                          "duration_s": 10.0})  # fmt: skip
    sets = ["guidance.algorithm=baseline", "obstacles.0.radius_m=1.5", "duration_s=10.0"]
    assert changed == load_scenario("sim2", sets)
    assert sc.guidance.algorithm == "proposed"  # the original is unchanged (frozen)
    for changes, needle in (
        ({"guidance.safety_margin_m": -1.0}, "guidance.safety_margin_m: Input should be greater"),
        ({"guidance.bogus": 1}, "guidance.bogus: no such field 'bogus'"),
        ({"obstacles.3.radius_m": 1.0}, "obstacles.3.radius_m: no element '3'"),
        ({"duration_s": 1e12}, "duration_s"),
    ):
        with pytest.raises(ScenarioError, match=needle):
            sc.with_(**changes)


@pytest.mark.slow
def test_the_readme_python_examples_run(tmp_path: Path) -> None:
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
    blocks = [b.split("```", 1)[0] for b in readme.split("```python\n")[1:]]
    assert len(blocks) >= 2
    for block in blocks:
        done = subprocess.run([sys.executable, "-c", block], cwd=tmp_path, capture_output=True,
                              text=True, timeout=300, check=False)  # fmt: skip
        assert done.returncode == 0, done.stderr
        assert done.stdout.strip(), block


def test_help_lists_each_command_by_its_own_first_line_and_loads_no_kernels() -> None:
    import importlib

    from hexavoid.cli import _COMMANDS

    for name, line in _COMMANDS.items():
        command = importlib.import_module(f"hexavoid.cli.{name}").command
        assert command.help is not None and command.help.split("\n")[0] == line
    code = ("import sys; from hexavoid.cli import main; main(['--help']); "
            "print(sorted(m for m in ('numba', 'pyarrow') if m in sys.modules))")  # fmt: skip
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, check=True)  # fmt: skip
    assert done.stdout.strip().endswith("[]") and "campaign" in done.stdout


def test_the_paper_profile_is_written_once_and_is_every_open_points_default() -> None:
    from hexavoid.guidance.options import PROFILES, GuidanceParams

    paper = PROFILES["paper"]
    assert {k: GuidanceParams.model_fields[k].default for k in paper} == paper
    assert GuidanceParams(profile="paper") == GuidanceParams.model_validate({})


def test_a_result_plots_each_kind_as_a_figure_it_does_not_save(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from matplotlib.figure import Figure

    monkeypatch.chdir(tmp_path)  # a figure saved under a relative name would land here
    result = hexavoid.simulate(hexavoid.load_scenario("sim2"))
    for kind, n_axes in (("trajectory", 2), ("states", 5), ("estimates", 9)):
        fig = result.plot(kind)
        assert isinstance(fig, Figure) and len(fig.axes) >= n_axes, kind
    assert list(tmp_path.iterdir()) == []  # nothing written
    with pytest.raises(ValueError, match="kind 'map': one of 'trajectory', 'states'"):
        result.plot("map")
    bare = hexavoid.simulate(hexavoid.load_scenario("sim2").with_(obstacles=[]))
    with pytest.raises(ValueError, match="no obstacle"):
        bare.plot("estimates")


def test_a_campaign_returns_its_summary_with_its_store_and_rows(tmp_path: Path) -> None:
    spec = hexavoid.load_campaign_spec("sim3", ["base.duration_s=12"])
    result = hexavoid.run_campaign(spec, n=3, workers=1, out=tmp_path, progress=False)
    assert dict(result) == json.loads((tmp_path / "summary.json").read_text())
    assert result.store.out == tmp_path
    rows = result.runs(["min_separation_m"])
    assert rows.num_rows == 3 * len(spec.algorithms)
    assert rows.column_names == ["index", "algorithm", "min_separation_m"]
    assert sorted(set(rows.column("algorithm").to_pylist())) == sorted(spec.algorithms)
    assert "bound_slack_s" in result.runs().column_names


def test_a_campaigns_rows_refuse_unknown_columns(tmp_path: Path) -> None:
    spec = hexavoid.load_campaign_spec("sim3", ["base.duration_s=12", 'algorithms=["none"]'])
    result = hexavoid.run_campaign(spec, n=1, workers=1, out=tmp_path, progress=False)
    with pytest.raises(ValueError, match="no column 'nope'"):
        result.runs(["min_separation_m", "nope"])
    with pytest.raises(ValueError, match="a list of column names"):
        result.runs("min_separation_m")  # type: ignore[arg-type]
    assert result.runs([]).column_names == ["index", "algorithm"]
