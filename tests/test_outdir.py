"""Output stays where the user said: default folders from names stay under runs/, --force
deletes only what hexavoid wrote, links are never followed, and a run's folder and a
campaign's are not mistaken for each other."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from hexavoid.cli import main
from hexavoid.outdir import LOCK_NAME, MAX_COMPONENT_CHARS, safe_component

CAMPAIGN = ["--n", "1", "--workers", "1", "--no-plots", "--no-progress",
            "--set", "base.duration_s=2"]  # fmt: skip
RUN = ["--no-plots", "--set", "duration_s=0.5", "--set", "guidance.algorithm=none"]


def _one_line_error(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("hexavoid: error: "), err
    return err


def _tree(root: Path) -> dict[str, bytes | str]:
    """Every path under ``root`` with its bytes (a link: where it points), without following;
    not the lock file, which names its latest holder."""
    found: dict[str, bytes | str] = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in [*dirnames, *filenames]:
            path = Path(dirpath) / name
            rel = str(path.relative_to(root))
            if rel == LOCK_NAME:
                continue
            if path.is_symlink():
                found[rel] = "-> " + os.readlink(path)
            elif path.is_file():
                found[rel] = path.read_bytes()
    return found


@given(st.text(max_size=300))
def test_a_safe_component_is_one_harmless_path_component(name: str) -> None:
    safe = safe_component(name)
    assert safe and len(safe) <= MAX_COMPONENT_CHARS
    assert Path(safe).name == safe and safe not in (".", "..") and not safe.startswith(".")
    assert "/" not in safe and "\\" not in safe and "\0" not in safe and safe.isascii()


@pytest.mark.parametrize("command", ["run", "campaign"])
@pytest.mark.parametrize("name", ["../../victim", "/tmp/abs", "a/b", "..", ".", "x\\..\\y"])
def test_names_that_try_to_escape_runs_stay_inside_it(tmp_path, monkeypatch, command, name):  # type: ignore[no-untyped-def]
    work = tmp_path / "deep" / "cwd"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    source = work / "evil.toml"
    if command == "run":
        source.write_text(f"name = {json.dumps(name)}\nduration_s = 0.5\n"
                          '[guidance]\nalgorithm = "none"\n')  # fmt: skip
        assert main(["run", str(source), "--no-plots"]) == 0
    else:
        source.write_text(f"name = {json.dumps(name)}\n[base]\nduration_s = 2.0\n"
                          "[base.uav]\ngoal_ned_m = [25.0, 0.0, -3.0]\n")  # fmt: skip
        assert main(["campaign", str(source), *CAMPAIGN]) == 0
    (folder,) = (work / "runs").iterdir()
    assert folder.name == safe_component(name) and (folder / "summary.json").is_file()
    assert sorted(os.listdir(work)) == ["evil.toml", "runs"]
    assert os.listdir(tmp_path) == ["deep"] and os.listdir(tmp_path / "deep") == ["cwd"]


def test_force_on_a_folder_of_someone_elses_files_deletes_nothing(capsys, tmp_path):  # type: ignore[no-untyped-def]
    theirs = tmp_path / "theirs"
    (theirs / "figures").mkdir(parents=True)
    (theirs / "summary.json").write_text('{"mine": true}\n')
    (theirs / "figures" / "separation_all.png").write_bytes(b"not a hexavoid figure")
    (theirs / "runs.parquet").mkdir()
    (theirs / "runs.parquet" / "data.parquet").write_bytes(b"my data")
    before = _tree(theirs)
    err = _one_line_error(capsys, ["campaign", "sim3", "--out", str(theirs), "--force", *CAMPAIGN])
    assert "not a hexavoid campaign" in err and "nothing deleted" in err
    err = _one_line_error(capsys, ["campaign", "sim3", "--out", str(theirs), *CAMPAIGN])
    assert "that no hexavoid campaign wrote" in err
    assert _tree(theirs) == before


def test_force_deletes_only_what_the_campaign_wrote(capsys, tmp_path):  # type: ignore[no-untyped-def]
    out = tmp_path / "c"
    assert main(["campaign", "sim3", "--out", str(out), *CAMPAIGN]) == 0
    (out / "notes.txt").write_text("mine\n")
    (out / "runs.parquet" / "stray.bin").write_bytes(b"mine too")
    before = _tree(out)
    err = _one_line_error(capsys, ["campaign", "sim3", "--out", str(out), "--force", *CAMPAIGN])
    assert "hexavoid did not write (stray.bin" in err and "nothing deleted" in err
    assert _tree(out) == before
    (out / "runs.parquet" / "stray.bin").unlink()
    assert main(["campaign", "sim3", "--out", str(out), "--force", *CAMPAIGN]) == 0
    assert (out / "notes.txt").read_text() == "mine\n"
    assert json.loads((out / "summary.json").read_text())["n_resumed"] == 0


def test_links_are_never_followed(capsys, tmp_path):  # type: ignore[no-untyped-def]
    out, elsewhere = tmp_path / "c", tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "separation_all.png").write_bytes(b"precious")
    assert main(["campaign", "sim3", "--out", str(out), *CAMPAIGN]) == 0
    (out / "figures").symlink_to(elsewhere)
    before, outside = _tree(out), _tree(elsewhere)
    for extra in ([], ["--force"]):
        err = _one_line_error(capsys, ["campaign", "sim3", "--out", str(out), *extra, *CAMPAIGN])
        assert "figures is a symbolic link" in err
    run_out = tmp_path / "r"
    run_out.mkdir()
    (run_out / "trace.parquet").symlink_to(elsewhere / "separation_all.png")
    assert "trace.parquet is a symbolic link" in _one_line_error(
        capsys, ["run", "sim2", "--out", str(run_out), *RUN]
    )
    assert _tree(out) == before and _tree(elsewhere) == outside


def test_a_run_folder_and_a_campaign_folder_are_not_mistaken(capsys, tmp_path):  # type: ignore[no-untyped-def]
    run_out, campaign_out = tmp_path / "r", tmp_path / "c"
    assert main(["run", "sim2", "--out", str(run_out), *RUN]) == 0
    assert main(["campaign", "sim3", "--out", str(campaign_out), *CAMPAIGN]) == 0
    runs, campaigns = _tree(run_out), _tree(campaign_out)
    for argv in (["campaign", "sim3", "--out", str(run_out), *CAMPAIGN],
                 ["campaign", "sim3", "--out", str(run_out), "--force", *CAMPAIGN]):  # fmt: skip
        assert "holds a hexavoid run" in _one_line_error(capsys, argv)
    err = _one_line_error(capsys, ["run", "sim2", "--out", str(campaign_out), *RUN])
    assert "holds a hexavoid campaign" in err
    assert _tree(run_out) == runs and _tree(campaign_out) == campaigns
